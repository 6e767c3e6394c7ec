//! What a run yields: tracking metrics ([`metrics`]) and step-response
//! metrics ([`step`]).

pub mod metrics;
pub mod step;
