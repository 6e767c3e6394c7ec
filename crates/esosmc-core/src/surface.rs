//! Sliding surfaces (eqs 22-25 of the paper).
//!
//! With the estimated tracking error `ê = x̂1 - r` and its integral `z`
//! (`z' = ê`, `z(0) = 0`):
//!
//! ```text
//! PD surface  (ESO-based SMC):     ŝ = ê' + c1 ê
//! PID surface (ESO-based PIDSMC):  ŝ = ê' + c1 ê + c2 z          (eq 22)
//! ```
//!
//! where the estimated error rate is taken from the observer,
//! `ê' = x̂1' - ṙ = x̂2 + l1 σ - ṙ` (eq 25).

use crate::{non_negative, positive, ConfigError, Float};

/// A sliding surface: PD (`c2 = 0`, no integral state) or PID.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface<T> {
    /// `ŝ = ê' + c1 ê`: the surface of the baseline ESO-based SMC.
    Pd {
        /// Proportional weight `c1` (1/s).
        c1: T,
    },
    /// `ŝ = ê' + c1 ê + c2 ∫ê`: the surface of the ESO-based PIDSMC.
    Pid {
        /// Proportional weight `c1` (1/s).
        c1: T,
        /// Integral weight `c2` (1/s²).
        c2: T,
    },
}

impl<T: Float> Surface<T> {
    /// A PD surface; `c1` must be finite and positive.
    pub fn pd(c1: T) -> Result<Self, ConfigError> {
        Ok(Surface::Pd {
            c1: positive(c1, "c1")?,
        })
    }

    /// A PID surface; `c1` finite and positive, `c2` finite and not negative.
    /// With `c1 > 0` and `c2 ≥ 0` the error dynamics on the surface,
    /// `e'' + c1 e' + c2 e = 0` (eq 57), are stable.
    pub fn pid(c1: T, c2: T) -> Result<Self, ConfigError> {
        Ok(Surface::Pid {
            c1: positive(c1, "c1")?,
            c2: non_negative(c2, "c2")?,
        })
    }

    /// The proportional weight `c1`.
    pub fn c1(&self) -> T {
        match *self {
            Surface::Pd { c1 } | Surface::Pid { c1, .. } => c1,
        }
    }

    /// The integral weight `c2` (zero for the PD surface).
    pub fn c2(&self) -> T {
        match *self {
            Surface::Pd { .. } => T::zero(),
            Surface::Pid { c2, .. } => c2,
        }
    }

    /// True for the PID surface, which carries the integral state `z`.
    pub fn has_integral(&self) -> bool {
        matches!(self, Surface::Pid { .. })
    }

    /// `ŝ = ė + c1 ê + c2 z`, given the error rate `ė`, the error `ê` and its
    /// integral `z` (`z` is ignored by the PD surface).
    #[inline]
    pub fn value(&self, e_rate: T, e: T, z: T) -> T {
        match *self {
            Surface::Pd { c1 } => e_rate + c1 * e,
            Surface::Pid { c1, c2 } => e_rate + c1 * e + c2 * z,
        }
    }
}
