//! Studies over many runs or frequencies: sweeps ([`sweep`]), the sampling
//! study ([`study`]), Bode documents ([`bode`]), the loop under a sinusoidal
//! disturbance ([`sine_probe`]).

pub mod bode;
pub mod sine_probe;
pub mod study;
pub mod sweep;
