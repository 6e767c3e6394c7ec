//! Report suites of `esosmc reproduce`: the paper's ([`paper`]) and the
//! hardware suite ([`hardware`]), each writing one output [`bundle`].

pub mod bundle;
pub mod embedded;
pub mod fair;
pub mod figure;
pub mod hardware;
pub mod paper;
