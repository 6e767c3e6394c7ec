//! Simulation: the closed loop ([`runner`]), every controller of a scenario
//! ([`simulate`]), what a run records ([`record`]), the divergence bound
//! ([`scale`]), non-finite results ([`finite`]) and the thread pool ([`threads`]).

pub mod finite;
pub mod lanes;
pub mod record;
pub mod runner;
pub mod scale;
pub mod simulate;
pub mod threads;
