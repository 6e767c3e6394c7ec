//! PID with a filtered derivative, output limits and back-calculation
//! anti-windup: the baseline a practitioner compares against.
//!
//! With the tracking error `ε = r - y` (note the sign: positive when the output
//! is below the reference, the PID convention):
//!
//! ```text
//! d̂  = (ε - f) / Tf                       filtered derivative of ε
//! f'  = (ε - f) / Tf                       first-order filter state
//! v   = kp ε + I + kd d̂                    unlimited output
//! u   = clamp(v, u_min, u_max)
//! I'  = ki ε + kt (u_applied - v)          back-calculation anti-windup
//! ```
//!
//! `u_applied` is the input really applied (equal to `u` unless an actuator
//! limits it further): when the output saturates, the integrator is pulled
//! back at rate `kt` so it does not wind up. `kt = 0` disables anti-windup.

use crate::law::{check_start, ControlLaw, LawTerms, Reference, StateVector};
use crate::{non_negative, positive, ConfigError, Fault, Float};

/// PID gains, validated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidConfig<T> {
    kp: T,
    ki: T,
    kd: T,
    tf: T,
    kt: T,
    u_min: T,
    u_max: T,
}

/// PID state of one channel: the integral `I` and the derivative filter `f`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidState<T> {
    /// Integral term `I` (in output units).
    pub integral: T,
    /// Derivative filter state `f` (in error units).
    pub filter: T,
}

impl<T: Float> PidState<T> {
    /// Zero state.
    pub fn zero() -> Self {
        PidState {
            integral: T::zero(),
            filter: T::zero(),
        }
    }
}

impl<T: Float> StateVector<T> for PidState<T> {
    #[inline]
    fn zip_map(&self, other: &Self, f: impl Fn(T, T) -> T) -> Self {
        PidState {
            integral: f(self.integral, other.integral),
            filter: f(self.filter, other.filter),
        }
    }

    #[inline]
    fn is_finite(&self) -> bool {
        crate::all_finite([self.integral, self.filter])
    }
}

/// What one evaluation of the PID law computed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidTerms<T> {
    /// The limited output `u = clamp(v, u_min, u_max)`.
    pub u: T,
    /// The unlimited output `v = P + I + D`.
    pub unlimited: T,
    /// The tracking error `ε = r - y` (the PID sign convention).
    pub error: T,
    /// The proportional part `P = kp ε`.
    pub proportional: T,
    /// The integral part `I` (the state it was computed from).
    pub integral: T,
    /// The derivative part `D = kd d̂`, `d̂ = (ε - f) / Tf`.
    pub derivative: T,
}

impl<T: Float> LawTerms<T> for PidTerms<T> {
    #[inline]
    fn u(&self) -> T {
        self.u
    }

    /// `u`, `v` and `ε` (the terms the step uses; `P`, `I`, `D` sum to `v`).
    #[inline]
    fn is_finite(&self) -> bool {
        crate::all_finite([self.u, self.unlimited, self.error])
    }
}

impl<T: Float> PidConfig<T> {
    /// Gains `kp, ki, kd ≥ 0`, derivative filter time constant `tf > 0`,
    /// anti-windup tracking gain `kt ≥ 0` and output limits `u_min < u_max`
    /// (use ±∞ for none; refused with [`ConfigError::InvertedRange`]
    /// otherwise).
    pub fn new(kp: T, ki: T, kd: T, tf: T, kt: T, u_min: T, u_max: T) -> Result<Self, ConfigError> {
        let kp = non_negative(kp, "kp")?;
        let ki = non_negative(ki, "ki")?;
        let kd = non_negative(kd, "kd")?;
        let tf = positive(tf, "tf")?;
        let kt = non_negative(kt, "kt")?;
        if u_min.is_nan() || u_max.is_nan() || u_min >= u_max {
            return Err(ConfigError::InvertedRange {
                lower: "u_min",
                upper: "u_max",
            });
        }
        Ok(PidConfig {
            kp,
            ki,
            kd,
            tf,
            kt,
            u_min,
            u_max,
        })
    }

    /// Proportional gain.
    pub fn kp(&self) -> T {
        self.kp
    }
    /// Integral gain.
    pub fn ki(&self) -> T {
        self.ki
    }
    /// Derivative gain.
    pub fn kd(&self) -> T {
        self.kd
    }
    /// Derivative filter time constant.
    pub fn tf(&self) -> T {
        self.tf
    }
    /// Anti-windup (back-calculation) tracking gain `kt`.
    pub fn kt(&self) -> T {
        self.kt
    }
    /// Lower output limit (`-∞` for none).
    pub fn u_min(&self) -> T {
        self.u_min
    }
    /// Upper output limit (`+∞` for none).
    pub fn u_max(&self) -> T {
        self.u_max
    }
}

/// The PID law of the module documentation, discretised by forward Euler in
/// [`ControlLaw::update`].
impl<T: Float> ControlLaw<T> for PidConfig<T> {
    type State = PidState<T>;
    type Terms = PidTerms<T>;

    /// `ε = r - y`, `d̂ = (ε - f) / Tf`, `v = kp ε + I + kd d̂`,
    /// `u = clamp(v, u_min, u_max)`.
    #[inline]
    fn output(&self, s: &PidState<T>, y: T, r: &Reference<T>) -> PidTerms<T> {
        let error = r.r - y;
        let proportional = self.kp * error;
        let derivative = self.kd * ((error - s.filter) / self.tf);
        let v = proportional + s.integral + derivative;
        let u = if v > self.u_max {
            self.u_max
        } else if v < self.u_min {
            self.u_min
        } else {
            v
        };
        PidTerms {
            u,
            unlimited: v,
            error,
            proportional,
            integral: s.integral,
            derivative,
        }
    }

    /// `I' = ki ε + kt (u_applied - v)`, `f' = (ε - f) / Tf`.
    #[inline]
    fn derivative(&self, s: &PidState<T>, terms: &PidTerms<T>, u_applied: T) -> PidState<T> {
        let err = terms.error;
        PidState {
            integral: self.ki * err + self.kt * (u_applied - terms.unlimited),
            filter: (err - s.filter) / self.tf,
        }
    }

    /// `I = 0`, `f = ε = r - y`: the filtered derivative starts at zero
    /// instead of a kick `kd (r - y) / Tf`.
    #[inline]
    fn measured_start(&self, y: T, reference: &Reference<T>) -> Result<PidState<T>, Fault> {
        check_start(y, reference)?;
        Ok(PidState {
            integral: T::zero(),
            filter: reference.r - y,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportional_only_and_limits() {
        let c = PidConfig::new(2.0, 0.0, 0.0, 0.01, 0.0, -1.0, 1.0).unwrap();
        let t = c.output(&PidState::zero(), 0.2, &Reference::constant(0.5));
        assert!((t.u - 0.6).abs() < 1e-15);
        let t = c.output(&PidState::zero(), 0.0, &Reference::constant(5.0));
        assert_eq!((t.u, t.unlimited), (1.0, 10.0));
    }

    #[test]
    fn back_calculation_stops_windup() {
        // Saturated output: with kt the integral settles where v - u = ki ε / kt.
        let c = PidConfig::new(0.0, 1.0, 0.0, 0.01, 10.0, -1.0, 1.0).unwrap();
        let mut s = PidState::zero();
        for _ in 0..100_000 {
            c.update(&mut s, 0.0, &Reference::constant(1.0), 1e-3)
                .unwrap();
        }
        // Steady state: I' = 0 → ki·1 + kt (1 - I) = 0 → I = 1 + 0.1.
        assert!((s.integral - 1.1).abs() < 1e-9);
        let c0 = PidConfig::new(0.0, 1.0, 0.0, 0.01, 0.0, -1.0, 1.0).unwrap();
        let mut s0 = PidState::zero();
        for _ in 0..100_000 {
            c0.update(&mut s0, 0.0, &Reference::constant(1.0), 1e-3)
                .unwrap();
        }
        assert!(
            s0.integral > 99.0,
            "without anti-windup the integral winds up"
        );
    }

    #[test]
    fn refuses_bad_gains() {
        assert!(PidConfig::new(1.0, 1.0, 1.0, 0.0, 0.0, -1.0, 1.0).is_err());
        assert!(PidConfig::new(-1.0, 1.0, 1.0, 0.1, 0.0, -1.0, 1.0).is_err());
        let inverted = Err(ConfigError::InvertedRange {
            lower: "u_min",
            upper: "u_max",
        });
        assert_eq!(PidConfig::new(1.0, 1.0, 1.0, 0.1, 0.0, 1.0, 1.0), inverted);
        assert_eq!(
            PidConfig::new(1.0, 1.0, 1.0, 0.1, 0.0, f64::NAN, 1.0),
            inverted
        );
        assert!(PidConfig::new(1.0, 1.0, 1.0, 0.1, 0.0, f64::NEG_INFINITY, f64::INFINITY).is_ok());
    }
}
