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
use crate::law::{check_start, check_zoh_step, finite, ControlLaw, LawTerms, Reference};
use crate::zoh::ZohObserver;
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

/// What one evaluation of the ADRC law computed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AdrcTerms<T> {
    /// Control input `u = (u0 - x̂3) / b0`.
    pub u: T,
    /// The PD law with feedforward, `u0 = kp (r - x̂1) + kd (ṙ - x̂2) + r̈`:
    /// the acceleration the law asks for.
    pub u0: T,
    /// The (unsaturated) observer innovation `y - x̂1`.
    pub innovation: T,
    /// Observer estimates `x̂1, x̂2, x̂3` used.
    pub xhat: EsoState<T>,
}

impl<T: Float> LawTerms<T> for AdrcTerms<T> {
    #[inline]
    fn u(&self) -> T {
        self.u
    }

    /// `u` and the innovation (the terms the step uses; a non-finite `u0`
    /// makes `u` non-finite).
    #[inline]
    fn is_finite(&self) -> bool {
        crate::all_finite([self.u, self.innovation])
    }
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

    /// Like [`ControlLaw::advance`], with the linear observer stepped by its
    /// exact zero-order-hold discretisation `zoh` (built for this
    /// configuration's observer and `b0`, [`ZohObserver::step_linear`]:
    /// `x̂[k+1] = Φ x̂[k] + γ_y y[k] + γ_u u[k]`) instead of forward Euler,
    /// from the measurement `y` the terms were computed from.
    ///
    /// # Faults
    ///
    /// In this order: a non-finite `y` ([`Fault::NonFiniteMeasurement`]), a
    /// non-finite term ([`Fault::Overflow`]), a non-finite `u_applied`
    /// ([`Fault::NonFiniteInput`]), a new state that would not be finite
    /// ([`Fault::Overflow`]). The state is unchanged on `Err`.
    pub fn advance_zoh(
        &self,
        zoh: &ZohObserver<T>,
        state: &mut EsoState<T>,
        terms: &AdrcTerms<T>,
        y: T,
        u_applied: T,
    ) -> Result<(), Fault> {
        check_zoh_step(terms, y, u_applied)?;
        *state = finite(zoh.step_linear(state, y, u_applied))?;
        Ok(())
    }
}

/// The linear ADRC of the module documentation, discretised by forward Euler
/// in [`ControlLaw::update`].
impl<T: Float> ControlLaw<T> for AdrcConfig<T> {
    type State = EsoState<T>;
    type Terms = AdrcTerms<T>;

    /// `u0 = kp (r - x̂1) + kd (ṙ - x̂2) + r̈`, `u = (u0 - x̂3) / b0`.
    #[inline]
    fn output(&self, x: &EsoState<T>, y: T, r: &Reference<T>) -> AdrcTerms<T> {
        let u0 = self.kp * (r.r - x.x1) + self.kd * (r.dr - x.x2) + r.ddr;
        AdrcTerms {
            u: (u0 - x.x3) * self.inv_b0,
            u0,
            innovation: y - x.x1,
            xhat: *x,
        }
    }

    /// The linear observer: `(x̂2 + β1 (y - x̂1), x̂3 + β2 (y - x̂1) + b0 u,
    /// β3 (y - x̂1))`.
    #[inline]
    fn derivative(&self, x: &EsoState<T>, terms: &AdrcTerms<T>, u_applied: T) -> EsoState<T> {
        self.observer
            .derivative(x, terms.innovation, self.b0, u_applied)
    }

    /// `x̂ = (y, 0, 0)`.
    #[inline]
    fn measured_start(&self, y: T, reference: &Reference<T>) -> Result<EsoState<T>, Fault> {
        check_start(y, reference)?;
        Ok(EsoState::at(y))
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
        assert!((t.u0 - u0).abs() < 1e-14);
        assert!((t.u - (u0 - 3.0) / 2.0).abs() < 1e-14);
        assert_eq!(t.innovation, 0.0);
        assert_eq!(t.xhat, x);
    }

    #[test]
    fn advance_zoh_is_the_exact_linear_step_and_holds_on_fault() {
        let c = AdrcConfig::from_bandwidths(20.0_f64, 4.0, 2.0).unwrap();
        let zoh = ZohObserver::new(*c.observer(), c.b0(), 1e-2).unwrap();
        let x = EsoState {
            x1: 0.5,
            x2: 0.1,
            x3: 3.0,
        };
        let r = Reference::constant(1.0);
        // Outside the saturated observer's layer (|y - x̂1| = 2.5 > εo = 1):
        // the linear step all the same.
        let y = 3.0;
        let t = c.output(&x, y, &r);
        let mut s = x;
        c.advance_zoh(&zoh, &mut s, &t, y, 0.25).unwrap();
        assert_eq!(s, zoh.step_linear(&x, y, 0.25));
        let mut s = x;
        assert_eq!(
            c.advance_zoh(&zoh, &mut s, &t, f64::NAN, 0.25),
            Err(Fault::NonFiniteMeasurement)
        );
        assert_eq!(
            c.advance_zoh(&zoh, &mut s, &t, y, f64::INFINITY),
            Err(Fault::NonFiniteInput)
        );
        assert_eq!(s, x);
    }
}
