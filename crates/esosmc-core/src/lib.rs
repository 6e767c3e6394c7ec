//! `esosmc-core`: extended-state observers and sliding-mode control laws for
//! second-order channels, after Abbasi & Lee, "Enhanced Trajectory Tracking via
//! Disturbance-Observer-Based Modified Sliding Mode Control", Appl. Sci. 2023,
//! 13(14), 8027.
//!
//! The crate is `no_std`, never allocates, and is generic over [`f32`] and [`f64`]
//! (any [`num_traits::Float`]). It builds for `thumbv7em-none-eabihf`.
//!
//! # Organisation
//!
//! * [`law`]: the interface every law shares ([`ControlLaw`]), the reference,
//!   and the forward-Euler step of the discrete face.
//! * [`sat`]: the saturation with a boundary layer (eqs 9 and 28).
//! * [`eso`]: the saturation-based extended-state observer (eqs 6-8, 21).
//! * [`surface`]: the PD and PID sliding surfaces (eqs 22-25).
//! * [`smc`]: the ESO-based SMC and ESO-based PIDSMC laws (eqs 27, 35-37).
//! * [`zoh`]: the exact zero-order-hold discretisation of the observer.
//! * Baselines: [`pid`] (PID with filtered derivative and anti-windup) and
//!   [`adrc`] (second-order linear ADRC).
//!
//! Configuration (gains, validated once by a fallible constructor) is kept apart
//! from state (the integrator values of one channel), so one configuration can
//! drive many channels. Every law implements [`ControlLaw`] ([`law`]), with its
//! two faces:
//!
//! * a continuous-time face, [`ControlLaw::output`] and
//!   [`ControlLaw::derivative`], for a simulator that integrates the
//!   controller states together with the plant;
//! * a discrete-time face, [`ControlLaw::update`] and [`ControlLaw::advance`]
//!   (forward Euler), for deployment; the observer-based laws also step their
//!   observer exactly for a zero-order hold
//!   ([`SlidingModeConfig::advance_zoh`], [`AdrcConfig::advance_zoh`]).
//!
//! Every evaluation returns the terms it computed, its own per law
//! ([`SlidingModeTerms`]: u, ū, ŝ, σ, ê, z, x̂; [`PidTerms`]: u, v, ε, P, I, D;
//! [`AdrcTerms`]: u, u0, y - x̂1, x̂), not only the control input.
//!
//! # Deployment
//!
//! A PIDSMC channel in `f32`, as on a Cortex-M4F, sampled at 1 kHz: build the
//! configuration once, keep one state per channel, call
//! [`ControlLaw::update`] every sample, and hold the last input on a
//! [`Fault`]:
//!
//! ```
//! use esosmc_core::{
//!     ControlLaw, EsoGains, Fault, Reference, SlidingModeConfig, SlidingModeState, Surface,
//! };
//!
//! # fn main() -> Result<(), Box<dyn core::error::Error>> {
//! // Table 1 of the paper: a = 15 rad/s, εo = 1, c1 = 5, c2 = 2.5, K = 50, εc = 1, b0 = 1.
//! let law = SlidingModeConfig::new(
//!     EsoGains::from_bandwidth(15.0_f32, 1.0)?,
//!     Surface::pid(5.0, 2.5)?,
//!     50.0,
//!     1.0,
//!     1.0,
//! )?;
//! let mut state = SlidingModeState::zero();
//! let (dt, mut u, mut held) = (1e-3_f32, 0.0_f32, 0);
//! // A double integrator `x'' = u` stands in for the plant; the sensor drops
//! // out at sample 500.
//! let (mut x, mut v) = (0.0_f32, 0.0_f32);
//! for k in 0..10_000 {
//!     let y = if k == 500 { f32::NAN } else { x };
//!     match law.update(&mut state, y, &Reference::constant(1.0), dt) {
//!         Ok(terms) => u = terms.u,
//!         // The state is left as it was: hold the last input.
//!         Err(Fault::NonFiniteMeasurement) => held += 1,
//!         // Anything else: stop, to a safe state.
//!         Err(fault) => return Err(fault.into()),
//!     }
//!     v += dt * u;
//!     x += dt * v;
//! }
//! assert_eq!(held, 1);
//! assert!((x - 1.0).abs() < 1e-2, "tracks the set-point: x = {x}");
//! # Ok(())
//! # }
//! ```
//!
//! # Failure
//!
//! Nothing in this crate panics. Constructors refuse gains that are not finite
//! and positive ([`ConfigError`]). The discrete update refuses non-finite
//! measurements and references, and any step whose result would not be finite,
//! with a [`Fault`]; the state is then left exactly as it was, so the caller can
//! hold the last output (see [`ControlLaw::update`]). Both error types
//! implement [`core::error::Error`].
#![no_std]
#![deny(missing_docs)]
// The deployed code may not panic; tests may unwrap.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented
    )
)]

pub mod adrc;
pub mod eso;
pub mod law;
pub mod pid;
pub mod smc;
pub mod surface;
pub mod zoh;

pub use adrc::{AdrcConfig, AdrcTerms};
pub use eso::{EsoGains, EsoState};
pub use law::{euler_step, ControlLaw, LawTerms, Reference, StateVector};
pub use num_traits::Float;
pub use pid::{PidConfig, PidState, PidTerms};
pub use smc::{SlidingModeConfig, SlidingModeState, SlidingModeTerms};
pub use surface::Surface;
pub use zoh::ZohObserver;

/// Saturation with boundary layer `eps` (eqs 9 and 28 of the paper):
///
/// ```text
/// sat(z, ε) = clamp(z / ε, -1, 1)
/// ```
///
/// Linear with slope `1/ε` inside `|z| ≤ ε`, `±1` outside. Configurations
/// guarantee `ε > 0`. For robustness the function is total: a NaN `z` gives NaN
/// (the fault is visible, not hidden), `ε ≤ 0` or NaN `ε` degrades to the sign
/// function (`sat(0, ·) = 0`), and `z = ±∞` gives `±1`.
#[inline]
pub fn sat<T: Float>(z: T, eps: T) -> T {
    // `eps > 0` is false for NaN, so both NaN and non-positive widths fall back.
    if eps > T::zero() {
        let q = z / eps;
        // Written as two comparisons (not `clamp`) so NaN propagates and no
        // assertion on the bounds can ever fire.
        if q > T::one() {
            T::one()
        } else if q < -T::one() {
            -T::one()
        } else {
            q
        }
    } else if z > T::zero() {
        T::one()
    } else if z < T::zero() {
        -T::one()
    } else {
        z
    }
}

/// [`sat`] of a width given by its reciprocal: `clamp(z · inv_eps, -1, 1)`,
/// NaN propagating. The laws store `1/ε` when they are built and saturate with
/// a multiplication: a division is the slowest arithmetic operation on the
/// targets (14 cycles for `VDIV.F32` on a Cortex-M4F against 1 for `VMUL.F32`;
/// on the benchmark host it halves the latency of one update). The product
/// rounds twice (`1/ε`, then `z · (1/ε)`), so it can differ from the correctly
/// rounded `z / ε` by an ulp or so; it is exact when `ε` is a power of two.
#[inline]
pub(crate) fn sat_scaled<T: Float>(z: T, inv_eps: T) -> T {
    let q = z * inv_eps;
    if q > T::one() {
        T::one()
    } else if q < -T::one() {
        -T::one()
    } else {
        q
    }
}

/// A refused configuration: which parameter, and why.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConfigError {
    /// The named parameter is NaN or infinite.
    NotFinite(&'static str),
    /// The named parameter must be strictly positive.
    NotPositive(&'static str),
    /// The named parameter must be zero or positive.
    Negative(&'static str),
    /// The lower bound of a range is not below its upper bound (or one of
    /// them is NaN).
    InvertedRange {
        /// The lower bound's name.
        lower: &'static str,
        /// The upper bound's name.
        upper: &'static str,
    },
    /// The named parameter is so close to zero that its reciprocal, which the
    /// law multiplies by in place of dividing, is not finite.
    TooSmall(&'static str),
    /// The explicit observer gains give an error polynomial
    /// `λ³ + (l1/εo) λ² + (l2/εo) λ + l3/εo` that is not Hurwitz
    /// (Routh: all coefficients positive and `l1 l2 > l3 εo`).
    ObserverNotHurwitz,
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ConfigError::NotFinite(p) => write!(f, "{p} must be a finite number"),
            ConfigError::NotPositive(p) => write!(f, "{p} must be greater than zero"),
            ConfigError::Negative(p) => write!(f, "{p} must not be negative"),
            ConfigError::InvertedRange { lower, upper } => {
                write!(f, "{lower} must be less than {upper}")
            }
            ConfigError::TooSmall(p) => {
                write!(f, "{p} is too close to zero (its reciprocal overflows)")
            }
            ConfigError::ObserverNotHurwitz => write!(
                f,
                "observer gains are not stable: need l1, l2, l3 > 0 and l1*l2 > l3*eps_o"
            ),
        }
    }
}

impl core::error::Error for ConfigError {}

/// A refused discrete update. The controller state is unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// The measurement `y` is NaN or infinite.
    NonFiniteMeasurement,
    /// One of `r`, `ṙ`, `r̈` is NaN or infinite.
    NonFiniteReference,
    /// The sample period is not finite and positive.
    InvalidPeriod,
    /// The applied input passed to the observer is NaN or infinite.
    NonFiniteInput,
    /// The computed output or the next state would not be finite (overflow).
    Overflow,
}

impl core::fmt::Display for Fault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Fault::NonFiniteMeasurement => "measurement is not finite",
            Fault::NonFiniteReference => "reference is not finite",
            Fault::InvalidPeriod => "sample period is not finite and positive",
            Fault::NonFiniteInput => "applied input is not finite",
            Fault::Overflow => "controller output or state overflowed",
        })
    }
}

impl core::error::Error for Fault {}

/// True when every value is finite, tested branch-free in one sum:
///
/// ```text
/// all_finite(v) ⇔ Σ 0·vᵢ = 0
/// ```
///
/// `0·v` is `±0` for a finite `v` and NaN for `±∞` or NaN, and a NaN makes
/// the sum NaN, which equals nothing: the same answer as testing each value,
/// in one multiply-accumulate per value instead of a compare and a branch
/// (a third of the instructions of a discrete update on a Cortex-M4F).
#[inline(always)]
pub fn all_finite<T: Float, const N: usize>(values: [T; N]) -> bool {
    let zero = T::zero();
    values.iter().fold(zero, |acc, &v| acc + v * zero) == zero
}

/// Checks that `v` is finite and strictly positive.
pub(crate) fn positive<T: Float>(v: T, name: &'static str) -> Result<T, ConfigError> {
    if !v.is_finite() {
        Err(ConfigError::NotFinite(name))
    } else if v > T::zero() {
        Ok(v)
    } else {
        Err(ConfigError::NotPositive(name))
    }
}

/// Checks that `v` is finite and strictly positive, and returns it with its
/// reciprocal, which must be finite too.
pub(crate) fn positive_invertible<T: Float>(
    v: T,
    name: &'static str,
) -> Result<(T, T), ConfigError> {
    let v = positive(v, name)?;
    let inv = v.recip();
    if inv.is_finite() {
        Ok((v, inv))
    } else {
        Err(ConfigError::TooSmall(name))
    }
}

/// Checks that the nominal input gain `b0` is finite and nonzero, and returns it
/// with its finite reciprocal.
pub(crate) fn input_gain<T: Float>(b0: T) -> Result<(T, T), ConfigError> {
    if !b0.is_finite() {
        return Err(ConfigError::NotFinite("b0"));
    }
    if b0 == T::zero() {
        return Err(ConfigError::NotPositive("|b0|"));
    }
    let inv = b0.recip();
    if inv.is_finite() {
        Ok((b0, inv))
    } else {
        Err(ConfigError::TooSmall("b0"))
    }
}

/// Checks that `v` is finite and not negative.
pub(crate) fn non_negative<T: Float>(v: T, name: &'static str) -> Result<T, ConfigError> {
    if !v.is_finite() {
        Err(ConfigError::NotFinite(name))
    } else if v >= T::zero() {
        Ok(v)
    } else {
        Err(ConfigError::Negative(name))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sat_is_linear_inside_and_clipped_outside() {
        assert_eq!(sat(0.5_f64, 2.0), 0.25);
        assert_eq!(sat(-1.0_f64, 2.0), -0.5);
        assert_eq!(sat(3.0_f64, 2.0), 1.0);
        assert_eq!(sat(-3.0_f64, 2.0), -1.0);
        assert_eq!(sat(2.0_f64, 2.0), 1.0);
        assert_eq!(sat(f64::INFINITY, 1.0), 1.0);
        assert_eq!(sat(f64::NEG_INFINITY, 1.0), -1.0);
        assert!(sat(f64::NAN, 1.0).is_nan());
        assert_eq!(sat(0.3_f32, 0.0), 1.0);
        assert_eq!(sat(-0.3_f32, f32::NAN), -1.0);
        assert_eq!(sat(0.0_f32, -1.0), 0.0);
    }

    #[test]
    fn sat_scaled_is_sat_to_an_ulp_and_exact_for_powers_of_two() {
        for eps in [0.3_f64, 1.0, 1.7, 2.0, 1e-3, 0.125, 37.0] {
            let inv = 1.0 / eps;
            for k in -400..=400 {
                let z = k as f64 * 0.01 * eps.max(1.0);
                let (a, b) = (sat_scaled(z, inv), sat(z, eps));
                if eps.log2().fract() == 0.0 {
                    assert_eq!(a.to_bits(), b.to_bits(), "z {z}, eps {eps}");
                } else {
                    assert!(
                        (a - b).abs() <= 2.0 * f64::EPSILON * b.abs(),
                        "z {z}, eps {eps}: {a} vs {b}"
                    );
                }
            }
        }
        assert!(sat_scaled(f64::NAN, 1.0).is_nan());
        assert_eq!(sat_scaled(f64::INFINITY, 0.5), 1.0);
        assert_eq!(sat_scaled(f64::NEG_INFINITY, 0.5), -1.0);
    }
}
