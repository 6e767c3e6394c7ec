//! Report suites of `esosmc reproduce`: the paper's ([`paper`]), the
//! hardware suite ([`hardware`]), the embedded and fair suites and the robots
//! suite ([`robots`]), each writing one output [`bundle`].

pub mod bundle;
pub mod embedded;
pub mod fair;
pub mod figure;
pub mod hardware;
pub mod paper;
pub mod robots;
