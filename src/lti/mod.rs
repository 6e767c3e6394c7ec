//! Linear models: the paper's transfer functions and exact linearisation
//! ([`paper`]), the scenario's loop linearised at an operating point ([`loops`]),
//! gain and phase margins ([`margins`]).

pub mod loops;
pub mod margins;
pub mod paper;
