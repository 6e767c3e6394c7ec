//! Studies over many runs or frequencies: sweeps ([`sweep`]), the sampling
//! study ([`study`]), Bode documents ([`bode`]).

pub mod bode;
pub mod study;
pub mod sweep;
