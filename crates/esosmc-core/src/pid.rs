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

use crate::smc::{Reference, Terms};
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

impl<T: Float> PidConfig<T> {
    /// Gains `kp, ki, kd ≥ 0`, derivative filter time constant `tf > 0`,
    /// anti-windup tracking gain `kt ≥ 0` and output limits `u_min < u_max`
    /// (use ±∞ for none).
    pub fn new(kp: T, ki: T, kd: T, tf: T, kt: T, u_min: T, u_max: T) -> Result<Self, ConfigError> {
        let kp = non_negative(kp, "kp")?;
        let ki = non_negative(ki, "ki")?;
        let kd = non_negative(kd, "kd")?;
        let tf = positive(tf, "tf")?;
        let kt = non_negative(kt, "kt")?;
        if u_min.is_nan() || u_max.is_nan() || u_min >= u_max {
            return Err(ConfigError::NotPositive("u_max - u_min"));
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

    /// The output for state `s`, measurement `y` and reference `r`. In the
    /// returned [`Terms`]: `u` the limited output, `u_bar` the unlimited `v`,
    /// `e_hat = y - r` (the project's error sign), `z` the integral `I`,
    /// `sigma` the filtered derivative `d̂`; `s_hat` and `xhat` are NaN (no
    /// sliding variable, no observer).
    #[inline]
    pub fn output(&self, s: &PidState<T>, y: T, r: &Reference<T>) -> Terms<T> {
        let err = r.r - y;
        let d = (err - s.filter) / self.tf;
        let v = self.kp * err + s.integral + self.kd * d;
        let u = if v > self.u_max {
            self.u_max
        } else if v < self.u_min {
            self.u_min
        } else {
            v
        };
        Terms {
            u,
            u_bar: v,
            s_hat: T::nan(),
            sigma: d,
            e_hat: -err,
            z: s.integral,
            xhat: crate::EsoState {
                x1: T::nan(),
                x2: T::nan(),
                x3: T::nan(),
            },
        }
    }

    /// Continuous-time face: `(I', f')` for the applied input `u_applied`.
    #[inline]
    pub fn derivative(&self, s: &PidState<T>, terms: &Terms<T>, u_applied: T) -> PidState<T> {
        let err = -terms.e_hat;
        PidState {
            integral: self.ki * err + self.kt * (u_applied - terms.u_bar),
            filter: (err - s.filter) / self.tf,
        }
    }

    /// Discrete face: output, then one forward-Euler step of period `dt` with
    /// the computed input applied. Faults as
    /// [`crate::SlidingModeConfig::update`]: the state is unchanged on `Err`.
    pub fn update(
        &self,
        s: &mut PidState<T>,
        y: T,
        r: &Reference<T>,
        dt: T,
    ) -> Result<Terms<T>, Fault> {
        crate::check_sample(y, r)?;
        let t = self.output(s, y, r);
        self.advance(s, &t, t.u, dt)?;
        Ok(t)
    }

    /// One forward-Euler step with the applied input (see [`Self::update`]).
    pub fn advance(
        &self,
        s: &mut PidState<T>,
        terms: &Terms<T>,
        u_applied: T,
        dt: T,
    ) -> Result<(), Fault> {
        crate::check_step(dt, u_applied)?;
        if !(terms.u.is_finite() && terms.u_bar.is_finite() && terms.e_hat.is_finite()) {
            return Err(Fault::Overflow);
        }
        let d = self.derivative(s, terms, u_applied);
        let next = PidState {
            integral: s.integral + dt * d.integral,
            filter: s.filter + dt * d.filter,
        };
        if next.integral.is_finite() && next.filter.is_finite() {
            *s = next;
            Ok(())
        } else {
            Err(Fault::Overflow)
        }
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
        assert_eq!((t.u, t.u_bar), (1.0, 10.0));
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
        assert!(PidConfig::new(1.0, 1.0, 1.0, 0.1, 0.0, 1.0, 1.0).is_err());
        assert!(PidConfig::new(1.0, 1.0, 1.0, 0.1, 0.0, f64::NEG_INFINITY, f64::INFINITY).is_ok());
    }
}
