//! Second-order linear active disturbance rejection control (Gao's bandwidth
//! parameterisation): a linear ESO and a PD law on the estimated states with
//! reference feedforward.
//!
//! ```text
//! x̂1' = x̂2 + β1 (y - x̂1)
//! x̂2' = x̂3 + β2 (y - x̂1) + b0 u          β = (3 ωo, 3 ωo², ωo³)
//! x̂3' = β3 (y - x̂1)
//! u0  = kp (r - x̂1) + kd (ṙ - x̂2) + r̈     kp = ωc², kd = 2 ωc
//! u   = (u0 - x̂3) / b0
//! ```
//!
//! With a perfect estimate the tracking error obeys `e'' + 2ωc e' + ωc² e = 0`.
//! The observer is the saturation ESO of [`crate::eso`] without the saturation
//! (its linear region with `εo = 1`).

use crate::eso::{EsoGains, EsoState};
use crate::smc::{Reference, Terms};
use crate::{input_gain, positive, ConfigError, Fault, Float};

/// Linear ADRC gains, validated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdrcConfig<T> {
    observer: EsoGains<T>,
    kp: T,
    kd: T,
    b0: T,
    /// `1/b0`, computed once.
    inv_b0: T,
}

impl<T: Float> AdrcConfig<T> {
    /// From the observer bandwidth `ωo`, the controller bandwidth `ωc`
    /// (both rad/s, positive) and the nominal input gain `b0 ≠ 0`.
    pub fn from_bandwidths(
        observer_bandwidth: T,
        controller_bandwidth: T,
        b0: T,
    ) -> Result<Self, ConfigError> {
        let observer = EsoGains::from_bandwidth(observer_bandwidth, T::one())?;
        let wc = positive(controller_bandwidth, "controller_bandwidth")?;
        let (b0, inv_b0) = input_gain(b0)?;
        Ok(AdrcConfig {
            observer,
            kp: wc * wc,
            kd: (T::one() + T::one()) * wc,
            b0,
            inv_b0,
        })
    }

    /// The observer gains (`εo = 1`, used without saturation).
    pub fn observer(&self) -> &EsoGains<T> {
        &self.observer
    }
    /// `kp = ωc²`.
    pub fn kp(&self) -> T {
        self.kp
    }
    /// `kd = 2 ωc`.
    pub fn kd(&self) -> T {
        self.kd
    }
    /// Nominal input gain.
    pub fn b0(&self) -> T {
        self.b0
    }

    /// The output. In the returned [`Terms`]: `u_bar = u0`, `sigma = y - x̂1`
    /// (the unsaturated innovation), `e_hat = x̂1 - r`; `s_hat` is NaN (no
    /// sliding variable) and `z` zero.
    #[inline]
    pub fn output(&self, x: &EsoState<T>, y: T, r: &Reference<T>) -> Terms<T> {
        let u0 = self.kp * (r.r - x.x1) + self.kd * (r.dr - x.x2) + r.ddr;
        Terms {
            u: (u0 - x.x3) * self.inv_b0,
            u_bar: u0,
            s_hat: T::nan(),
            sigma: y - x.x1,
            e_hat: x.x1 - r.r,
            z: T::zero(),
            xhat: *x,
        }
    }

    /// Continuous-time face: the observer derivative for the applied input.
    #[inline]
    pub fn derivative(&self, x: &EsoState<T>, terms: &Terms<T>, u_applied: T) -> EsoState<T> {
        self.observer.derivative(x, terms.sigma, self.b0, u_applied)
    }

    /// Discrete face: output, then one forward-Euler step of the observer.
    /// Faults as [`crate::SlidingModeConfig::update`].
    pub fn update(
        &self,
        x: &mut EsoState<T>,
        y: T,
        r: &Reference<T>,
        dt: T,
    ) -> Result<Terms<T>, Fault> {
        crate::check_sample(y, r)?;
        let t = self.output(x, y, r);
        self.advance(x, &t, t.u, dt)?;
        Ok(t)
    }

    /// One forward-Euler step with the applied input.
    pub fn advance(
        &self,
        x: &mut EsoState<T>,
        terms: &Terms<T>,
        u_applied: T,
        dt: T,
    ) -> Result<(), Fault> {
        crate::check_step(dt, u_applied)?;
        if !(terms.u.is_finite() && terms.sigma.is_finite()) {
            return Err(Fault::Overflow);
        }
        let d = self.derivative(x, terms, u_applied);
        let next = EsoState {
            x1: x.x1 + dt * d.x1,
            x2: x.x2 + dt * d.x2,
            x3: x.x3 + dt * d.x3,
        };
        if next.is_finite() {
            *x = next;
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
    fn with_a_perfect_estimate_the_law_is_pd_plus_feedforward() {
        let c = AdrcConfig::from_bandwidths(20.0_f64, 4.0, 2.0).unwrap();
        let x = EsoState {
            x1: 0.5,
            x2: 0.1,
            x3: 3.0,
        };
        let r = Reference {
            r: 1.0,
            dr: 0.2,
            ddr: -0.3,
        };
        let t = c.output(&x, 0.5, &r);
        let u0 = 16.0 * 0.5 + 8.0 * 0.1 - 0.3;
        assert!((t.u_bar - u0).abs() < 1e-14);
        assert!((t.u - (u0 - 3.0) / 2.0).abs() < 1e-14);
        assert_eq!(t.sigma, 0.0);
    }
}
