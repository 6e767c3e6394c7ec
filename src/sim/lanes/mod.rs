//! Lockstep lanes: four runs of the continuous-mode loop integrated side by
//! side, one per `f64` lane ([`v4`]).
pub mod v4;
