//! Report suites of `esosmc reproduce`: the paper's ([`paper`]) and the
//! hardware suite ([`hardware`]).

pub mod hardware;
pub mod paper;
