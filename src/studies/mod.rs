//! Studies over many runs or frequencies: sweeps ([`sweep`]), the sampling
//! study ([`study`]), Bode documents ([`bode`]), the loop under a sinusoidal
//! disturbance ([`sine_probe`]); the study tables `[uncertainty]` and
//! `[tune]` ([`tables`]), one controller run for a study ([`evaluate`]),
//! Monte Carlo studies ([`montecarlo`], their files [`montecarlo_files`]),
//! tuning ([`tune`]) and the shards of a study ([`shard`]).

pub mod bode;
pub mod evaluate;
pub mod montecarlo;
pub mod montecarlo_files;
pub mod shard;
pub mod sine_probe;
pub mod study;
pub mod sweep;
pub mod tables;
pub mod tune;
pub mod tune_files;
