//! ESO-based sliding-mode control: the ESO-based SMC (PD surface, the paper's
//! baseline, its ref. \[38\]) and the ESO-based PIDSMC (PID surface, the paper's
//! proposal).
//!
//! With the observer of [`crate::eso`], the estimated error `ê = x̂1 - r`, its
//! integral `z` (`z' = ê`, PID surface only) and the reaching law
//! `ŝ' = -K sat(ŝ, εc)` (eq 27), solving for the input under Assumption 3
//! (`x̃2 = 0`) gives (eqs 25, 35-37):
//!
//! ```text
//! σ = sat(y - x̂1, εo)
//! ŝ = x̂2 + l1 σ - ṙ + c1 ê + c2 z
//! ū = -K sat(ŝ, εc) - (l2 + c1 l1) σ + r̈ - c1 (x̂2 - ṙ) - c2 ê
//! u = (ū - x̂3) / b0
//! ```
//!
//! The PD surface is the same law with `c2 = 0` and no integral state.
//! The three divisions (by `εo`, `εc`, `b0`) are multiplications by reciprocals
//! computed once in [`SlidingModeConfig::new`] and [`EsoGains`]' constructors:
//! the same law to within an ulp or so per term (exactly the same when the
//! three are powers of two, as the paper's 1 are), at half the latency of one
//! update (a division costs 14 cycles on a Cortex-M4F, a multiplication 1).
//! The paper writes the σ terms as `(l/εo) x̃1` (Assumption 2); the two forms agree
//! inside the boundary layer, and σ is what the running observer uses.
//!
//! Stability (eq 44): `ŝ ŝ' ≤ 0` requires `K > (l1/εo) |x̃2|`.

use crate::eso::{EsoGains, EsoState};
use crate::law::{
    check_start, check_zoh_step, finite, ControlLaw, LawTerms, Reference, StateVector,
};
use crate::surface::Surface;
use crate::zoh::ZohObserver;
use crate::{input_gain, positive, positive_invertible, sat_scaled, ConfigError, Fault, Float};

/// Gains of one ESO-based sliding-mode controller, validated. One configuration
/// can drive any number of channels, each with its own [`SlidingModeState`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlidingModeConfig<T> {
    observer: EsoGains<T>,
    surface: Surface<T>,
    k: T,
    eps_c: T,
    b0: T,
    /// `1/εc` and `1/b0`, computed once: the law multiplies by them.
    inv_eps_c: T,
    inv_b0: T,
}

/// The state of one channel: the observer estimates and the integral `z` of the
/// estimated error (stays zero for the PD surface).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlidingModeState<T> {
    /// Observer estimates `x̂1, x̂2, x̂3`.
    pub xhat: EsoState<T>,
    /// Integral of the estimated error, `z = ∫ ê dt`.
    pub z: T,
}

impl<T: Float> SlidingModeState<T> {
    /// All states zero (the paper's initial condition).
    pub fn zero() -> Self {
        SlidingModeState {
            xhat: EsoState::zero(),
            z: T::zero(),
        }
    }

    /// True when every state is finite.
    pub fn is_finite(&self) -> bool {
        let x = &self.xhat;
        crate::all_finite([x.x1, x.x2, x.x3, self.z])
    }
}

impl<T: Float> StateVector<T> for SlidingModeState<T> {
    #[inline]
    fn zip_map(&self, other: &Self, f: impl Fn(T, T) -> T) -> Self {
        SlidingModeState {
            xhat: self.xhat.zip_map(&other.xhat, &f),
            z: f(self.z, other.z),
        }
    }

    #[inline]
    fn is_finite(&self) -> bool {
        SlidingModeState::is_finite(self)
    }
}

/// What one evaluation of a sliding-mode law used and produced.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlidingModeTerms<T> {
    /// Control input `u = (ū - x̂3) / b0` (eq 37).
    pub u: T,
    /// Virtual input `ū` (eq 36): the acceleration the law asks for.
    pub u_bar: T,
    /// Estimated sliding variable `ŝ` (eq 25).
    pub s_hat: T,
    /// Observer innovation `σ = sat(y - x̂1, εo)`.
    pub sigma: T,
    /// Estimated tracking error `ê = x̂1 - r`.
    pub e_hat: T,
    /// Integral state `z` used (zero for the PD surface).
    pub z: T,
    /// Observer estimates `x̂1, x̂2, x̂3` used.
    pub xhat: EsoState<T>,
}

impl<T: Float> LawTerms<T> for SlidingModeTerms<T> {
    #[inline]
    fn u(&self) -> T {
        self.u
    }

    /// The computed terms `u, ū, ŝ, σ, ê` (not `z` and `x̂`, which are the
    /// state the terms were computed from).
    #[inline]
    fn is_finite(&self) -> bool {
        crate::all_finite([self.u, self.u_bar, self.s_hat, self.sigma, self.e_hat])
    }
}

impl<T: Float> SlidingModeConfig<T> {
    /// A controller from observer gains, a surface, the switching gain `K > 0`,
    /// the boundary layer `εc > 0` of the reaching law, and the nominal input
    /// gain `b0 ≠ 0` (the paper: `b0 = 1`).
    pub fn new(
        observer: EsoGains<T>,
        surface: Surface<T>,
        k: T,
        eps_c: T,
        b0: T,
    ) -> Result<Self, ConfigError> {
        let k = positive(k, "k")?;
        let (eps_c, inv_eps_c) = positive_invertible(eps_c, "eps_c")?;
        let (b0, inv_b0) = input_gain(b0)?;
        Ok(SlidingModeConfig {
            observer,
            surface,
            k,
            eps_c,
            b0,
            inv_eps_c,
            inv_b0,
        })
    }

    /// The observer gains.
    pub fn observer(&self) -> &EsoGains<T> {
        &self.observer
    }
    /// The sliding surface.
    pub fn surface(&self) -> &Surface<T> {
        &self.surface
    }
    /// Switching gain `K`.
    pub fn k(&self) -> T {
        self.k
    }
    /// Reaching-law boundary layer `εc`.
    pub fn eps_c(&self) -> T {
        self.eps_c
    }
    /// Nominal input gain `b0`.
    pub fn b0(&self) -> T {
        self.b0
    }
    /// `1/εc`, as stored at construction and used by [`ControlLaw::output`].
    pub fn inv_eps_c(&self) -> T {
        self.inv_eps_c
    }
    /// `1/b0`, as stored at construction and used by [`ControlLaw::output`].
    pub fn inv_b0(&self) -> T {
        self.inv_b0
    }
}

/// The ESO-based SMC and PIDSMC laws (eqs 25, 27, 35-37; see the module
/// documentation), discretised by forward Euler in [`ControlLaw::update`].
impl<T: Float> ControlLaw<T> for SlidingModeConfig<T> {
    type State = SlidingModeState<T>;
    type Terms = SlidingModeTerms<T>;

    /// `σ`, `ŝ` (eq 25), `ū` (eq 36) and `u` (eq 37) for the state, the
    /// measurement and the reference.
    #[inline]
    fn output(
        &self,
        state: &SlidingModeState<T>,
        y: T,
        reference: &Reference<T>,
    ) -> SlidingModeTerms<T> {
        let g = &self.observer;
        let x = &state.xhat;
        let c1 = self.surface.c1();
        let c2 = self.surface.c2();
        let z = if self.surface.has_integral() {
            state.z
        } else {
            T::zero()
        };
        let sigma = g.innovation(x, y);
        let e_hat = x.x1 - reference.r;
        let s_hat = self
            .surface
            .value(x.x2 + g.l1() * sigma - reference.dr, e_hat, z);
        let u_bar = -self.k * sat_scaled(s_hat, self.inv_eps_c) - (g.l2() + c1 * g.l1()) * sigma
            + reference.ddr
            - c1 * (x.x2 - reference.dr)
            - c2 * e_hat;
        let u = (u_bar - x.x3) * self.inv_b0;
        SlidingModeTerms {
            u,
            u_bar,
            s_hat,
            sigma,
            e_hat,
            z,
            xhat: *x,
        }
    }

    /// The observer (eqs 6-8) and the integral of the estimated error:
    ///
    /// ```text
    /// x̂' = (x̂2 + l1 σ, x̂3 + l2 σ + b0 u_applied, l3 σ),   z' = ê (PID only)
    /// ```
    #[inline]
    fn derivative(
        &self,
        state: &SlidingModeState<T>,
        terms: &SlidingModeTerms<T>,
        u_applied: T,
    ) -> SlidingModeState<T> {
        SlidingModeState {
            xhat: self
                .observer
                .derivative(&state.xhat, terms.sigma, self.b0, u_applied),
            z: if self.surface.has_integral() {
                terms.e_hat
            } else {
                T::zero()
            },
        }
    }

    /// `x̂ = (y, 0, 0)`, `z = 0`.
    #[inline]
    fn measured_start(&self, y: T, reference: &Reference<T>) -> Result<SlidingModeState<T>, Fault> {
        check_start(y, reference)?;
        Ok(SlidingModeState {
            xhat: EsoState::at(y),
            z: T::zero(),
        })
    }
}

impl<T: Float> SlidingModeConfig<T> {
    /// Like [`ControlLaw::advance`], with the observer stepped by its exact
    /// zero-order-hold discretisation `zoh` (built for this configuration's
    /// observer and `b0`, [`ZohObserver::step`]) instead of forward Euler,
    /// from the measurement `y` the terms were computed from; the integral
    /// state still takes the Euler step `z += Ts ê`.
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
        state: &mut SlidingModeState<T>,
        terms: &SlidingModeTerms<T>,
        y: T,
        u_applied: T,
    ) -> Result<(), Fault> {
        check_zoh_step(terms, y, u_applied)?;
        *state = finite(SlidingModeState {
            xhat: zoh.step(&state.xhat, y, u_applied),
            z: if self.surface.has_integral() {
                state.z + zoh.period() * terms.e_hat
            } else {
                state.z
            },
        })?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table1(pid: bool) -> SlidingModeConfig<f64> {
        let obs = EsoGains::from_bandwidth(15.0, 1.0).unwrap();
        let surf = if pid {
            Surface::pid(5.0, 2.5).unwrap()
        } else {
            Surface::pd(5.0).unwrap()
        };
        SlidingModeConfig::new(obs, surf, 50.0, 1.0, 1.0).unwrap()
    }

    #[test]
    fn law_matches_eqs_35_to_37_term_by_term() {
        let c = table1(true);
        let s = SlidingModeState {
            xhat: EsoState {
                x1: 0.1,
                x2: -0.2,
                x3: 0.7,
            },
            z: 0.05,
        };
        let rf = Reference {
            r: 0.3,
            dr: 0.4,
            ddr: -0.5,
        };
        let y = 0.6; // y - x̂1 = 0.5, inside εo = 1
        let t = c.output(&s, y, &rf);
        let sigma = 0.5;
        let e = 0.1 - 0.3;
        let s_hat = -0.2 + 45.0 * sigma - 0.4 + 5.0 * e + 2.5 * 0.05;
        let sat_s = s_hat.clamp(-1.0, 1.0);
        let u_bar =
            -50.0 * sat_s - (675.0 + 5.0 * 45.0) * sigma + (-0.5) - 5.0 * (-0.2 - 0.4) - 2.5 * e;
        assert_eq!(t.sigma, sigma);
        assert!((t.s_hat - s_hat).abs() < 1e-14);
        assert!((t.u_bar - u_bar).abs() < 1e-12);
        assert!((t.u - (u_bar - 0.7)).abs() < 1e-12);
    }

    #[test]
    fn pd_surface_ignores_integral_state() {
        let c = table1(false);
        let mut s = SlidingModeState::zero();
        s.z = 123.0;
        let t = c.output(&s, 0.2, &Reference::constant(1.0));
        assert_eq!(t.z, 0.0);
        let d = c.derivative(&s, &t, t.u);
        assert_eq!(d.z, 0.0);
        let p = table1(true);
        let tp = p.output(&SlidingModeState::zero(), 0.2, &Reference::constant(1.0));
        // With z = 0 both surfaces give the same ŝ; ū differs by -c2 ê.
        assert_eq!(
            tp.s_hat,
            c.output(&SlidingModeState::zero(), 0.2, &Reference::constant(1.0))
                .s_hat
        );
        assert_eq!(
            p.derivative(&SlidingModeState::zero(), &tp, tp.u).z,
            tp.e_hat
        );
    }

    #[test]
    fn update_is_forward_euler_of_the_continuous_face() {
        let c = table1(true);
        let mut s = SlidingModeState::zero();
        let rf = Reference::constant(1.0);
        let dt = 1e-3;
        let t0 = c.output(&s, 0.01, &rf);
        let d = c.derivative(&s, &t0, t0.u);
        let before = s;
        let t = c.update(&mut s, 0.01, &rf, dt).unwrap();
        assert_eq!(t, t0);
        assert_eq!(s.xhat.x1, before.xhat.x1 + dt * d.xhat.x1);
        assert_eq!(s.xhat.x2, before.xhat.x2 + dt * d.xhat.x2);
        assert_eq!(s.xhat.x3, before.xhat.x3 + dt * d.xhat.x3);
        assert_eq!(s.z, before.z + dt * d.z);
    }

    #[test]
    fn faults_leave_state_unchanged() {
        let c = table1(true);
        let mut s = SlidingModeState::zero();
        s.xhat.x2 = 0.3;
        let keep = s;
        let rf = Reference::constant(1.0);
        assert_eq!(
            c.update(&mut s, f64::NAN, &rf, 1e-3),
            Err(Fault::NonFiniteMeasurement)
        );
        assert_eq!(
            c.update(&mut s, 0.0, &Reference::constant(f64::INFINITY), 1e-3),
            Err(Fault::NonFiniteReference)
        );
        assert_eq!(c.update(&mut s, 0.0, &rf, 0.0), Err(Fault::InvalidPeriod));
        assert_eq!(c.update(&mut s, 0.0, &rf, f64::MAX), Err(Fault::Overflow));
        assert_eq!(s, keep);
    }

    #[test]
    fn f32_and_f64_agree() {
        let c64 = table1(true);
        let c32 = SlidingModeConfig::new(
            EsoGains::from_bandwidth(15.0_f32, 1.0).unwrap(),
            Surface::pid(5.0_f32, 2.5).unwrap(),
            50.0,
            1.0,
            1.0,
        )
        .unwrap();
        let (mut s64, mut s32) = (SlidingModeState::zero(), SlidingModeState::<f32>::zero());
        let mut y = 0.0_f64;
        for k in 0..200 {
            let t = k as f64 * 1e-3;
            let r = (t).sin();
            let a = c64
                .update(&mut s64, y, &Reference::constant(r), 1e-3)
                .unwrap();
            let b = c32
                .update(&mut s32, y as f32, &Reference::constant(r as f32), 1e-3)
                .unwrap();
            assert!((a.u - b.u as f64).abs() < 1e-3 * (1.0 + a.u.abs()), "k={k}");
            y += 1e-3 * 0.5;
        }
    }

    #[test]
    fn refuses_bad_configuration() {
        let obs = EsoGains::from_bandwidth(15.0, 1.0).unwrap();
        let surf = Surface::pd(5.0).unwrap();
        assert_eq!(
            SlidingModeConfig::new(obs, surf, 0.0, 1.0, 1.0),
            Err(ConfigError::NotPositive("k"))
        );
        assert_eq!(
            SlidingModeConfig::new(obs, surf, 1.0, -1.0, 1.0),
            Err(ConfigError::NotPositive("eps_c"))
        );
        assert!(SlidingModeConfig::new(obs, surf, 1.0, 1.0, 0.0).is_err());
        assert_eq!(Surface::pid(5.0, -1.0), Err(ConfigError::Negative("c2")));
    }
}
