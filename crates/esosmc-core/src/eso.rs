//! The saturation-based extended-state observer (eqs 6-8 and 21 of the paper).
//!
//! For a channel `x1' = x2`, `x2' = b0 u + x3`, `x3' = G` (eq 2, with the nominal
//! input gain `b0`), the observer driven by the measurement `y = x1` and the
//! applied input `u` is
//!
//! ```text
//! σ    = sat(y - x̂1, εo)
//! x̂1' = x̂2 + l1 σ
//! x̂2' = x̂3 + l2 σ + b0 u
//! x̂3' = l3 σ
//! ```
//!
//! Inside the boundary layer (`|y - x̂1| ≤ εo`) the estimation error
//! `x̃ = x - x̂` obeys `x̃' = A x̃ + E G` with
//!
//! ```text
//!     | -l1/εo  1  0 |        |0|
//! A = | -l2/εo  0  1 |,   E = |0|        (eqs 17-18)
//!     | -l3/εo  0  0 |        |1|
//! ```
//!
//! and characteristic polynomial `λ³ + (l1/εo) λ² + (l2/εo) λ + l3/εo` (eq 19).

use crate::law::StateVector;
use crate::{positive, positive_invertible, sat_scaled, ConfigError, Float};

/// Observer gains `l1, l2, l3` and boundary layer `εo`, validated.
///
/// Built from the observer bandwidth with [`EsoGains::from_bandwidth`] (eq 21) or
/// from explicit gains with [`EsoGains::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EsoGains<T> {
    l1: T,
    l2: T,
    l3: T,
    eps_o: T,
    /// `1/εo`, computed once (the innovation multiplies by it).
    inv_eps_o: T,
}

/// The observer's estimates `x̂1` (position), `x̂2` (velocity), `x̂3` (extended
/// state: everything the channel's nominal model `x2' = b0 u` does not explain).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EsoState<T> {
    /// Estimated position `x̂1`.
    pub x1: T,
    /// Estimated velocity `x̂2`.
    pub x2: T,
    /// Estimated extended state (total perturbation) `x̂3`.
    pub x3: T,
}

impl<T: Float> EsoState<T> {
    /// All estimates zero.
    pub fn zero() -> Self {
        EsoState {
            x1: T::zero(),
            x2: T::zero(),
            x3: T::zero(),
        }
    }

    /// The position estimate at the measurement `y`, the velocity and
    /// extended-state estimates zero (the start of
    /// [`crate::ControlLaw::measured_start`]).
    pub fn at(y: T) -> Self {
        EsoState {
            x1: y,
            x2: T::zero(),
            x3: T::zero(),
        }
    }

    /// The estimates as `[x̂1, x̂2, x̂3]`.
    pub fn to_array(self) -> [T; 3] {
        [self.x1, self.x2, self.x3]
    }

    /// True when all three estimates are finite.
    pub fn is_finite(&self) -> bool {
        crate::all_finite([self.x1, self.x2, self.x3])
    }
}

impl<T: Float> StateVector<T> for EsoState<T> {
    #[inline]
    fn zip_map(&self, other: &Self, f: impl Fn(T, T) -> T) -> Self {
        EsoState {
            x1: f(self.x1, other.x1),
            x2: f(self.x2, other.x2),
            x3: f(self.x3, other.x3),
        }
    }

    #[inline]
    fn is_finite(&self) -> bool {
        EsoState::is_finite(self)
    }
}

impl<T: Float> EsoGains<T> {
    /// Gains placing all three error poles at `-a` (eq 21):
    ///
    /// ```text
    /// l1 = 3 a εo,   l2 = 3 a² εo,   l3 = a³ εo
    /// ```
    ///
    /// `a` is the observer bandwidth in rad/s (`a` in Tables 1 and 5). Both `a`
    /// and `εo` must be finite and positive, and the gains must neither overflow
    /// nor underflow to zero.
    pub fn from_bandwidth(observer_bandwidth: T, eps_o: T) -> Result<Self, ConfigError> {
        let a = positive(observer_bandwidth, "observer_bandwidth")?;
        let (eps_o, inv_eps_o) = positive_invertible(eps_o, "eps_o")?;
        let three = T::one() + T::one() + T::one();
        let g = EsoGains {
            l1: three * a * eps_o,
            l2: three * a * a * eps_o,
            l3: a * a * a * eps_o,
            eps_o,
            inv_eps_o,
        };
        if !(g.l1.is_finite() && g.l2.is_finite() && g.l3.is_finite()) {
            Err(ConfigError::NotFinite(
                "observer gains (from observer_bandwidth)",
            ))
        } else if g.l1 > T::zero() && g.l2 > T::zero() && g.l3 > T::zero() {
            Ok(g)
        } else {
            // So small that a gain underflows to zero: no observer at all.
            Err(ConfigError::NotPositive("observer_bandwidth"))
        }
    }

    /// Explicit gains. Refused unless all are finite and positive and the error
    /// polynomial of eq 19 is Hurwitz (Routh: `l1 l2 > l3 εo`).
    pub fn new(l1: T, l2: T, l3: T, eps_o: T) -> Result<Self, ConfigError> {
        let l1 = positive(l1, "l1")?;
        let l2 = positive(l2, "l2")?;
        let l3 = positive(l3, "l3")?;
        let (eps_o, inv_eps_o) = positive_invertible(eps_o, "eps_o")?;
        let lhs = l1 * l2;
        let rhs = l3 * eps_o;
        if lhs.is_finite() && rhs.is_finite() && lhs > rhs {
            Ok(EsoGains {
                l1,
                l2,
                l3,
                eps_o,
                inv_eps_o,
            })
        } else {
            Err(ConfigError::ObserverNotHurwitz)
        }
    }

    /// `l1`.
    pub fn l1(&self) -> T {
        self.l1
    }
    /// `l2`.
    pub fn l2(&self) -> T {
        self.l2
    }
    /// `l3`.
    pub fn l3(&self) -> T {
        self.l3
    }
    /// Boundary-layer width `εo`.
    pub fn eps_o(&self) -> T {
        self.eps_o
    }
    /// `1/εo`, as stored at construction and used by [`Self::innovation`].
    pub fn inv_eps_o(&self) -> T {
        self.inv_eps_o
    }

    /// The innovation `σ = sat(y - x̂1, εo)` (eq 9), computed as
    /// `clamp((y - x̂1) · (1/εo), -1, 1)` with `1/εo` stored at construction.
    #[inline]
    pub fn innovation(&self, state: &EsoState<T>, y: T) -> T {
        sat_scaled(y - state.x1, self.inv_eps_o)
    }

    /// Time derivative of the estimates (eqs 6-8), given the innovation `σ`,
    /// the nominal input gain `b0` and the applied input `u`:
    /// `(x̂2 + l1 σ, x̂3 + l2 σ + b0 u, l3 σ)`.
    #[inline]
    pub fn derivative(&self, state: &EsoState<T>, sigma: T, b0: T, u: T) -> EsoState<T> {
        EsoState {
            x1: state.x2 + self.l1 * sigma,
            x2: state.x3 + self.l2 * sigma + b0 * u,
            x3: self.l3 * sigma,
        }
    }

    /// One forward-Euler step of the observer, `x̂ ← x̂ + dt · x̂'`, with σ
    /// computed from the state before the step. Returns σ.
    ///
    /// This is the observer alone, unchecked (the state may become non-finite);
    /// the laws take the same step through [`crate::law::euler_step`], with
    /// their fault checks.
    #[inline]
    pub fn step(&self, state: &mut EsoState<T>, y: T, b0: T, u: T, dt: T) -> T {
        let sigma = self.innovation(state, y);
        let d = self.derivative(state, sigma, b0, u);
        *state = state.zip_map(&d, |x, dx| x + dt * dx);
        sigma
    }

    /// The error-dynamics matrix `A` of eqs 17-18 (inside the boundary layer),
    /// row-major.
    pub fn error_matrix(&self) -> [[T; 3]; 3] {
        let (o, z) = (T::one(), T::zero());
        [
            [-self.l1 / self.eps_o, o, z],
            [-self.l2 / self.eps_o, z, o],
            [-self.l3 / self.eps_o, z, z],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bandwidth_gains_match_eq21() {
        let g = EsoGains::from_bandwidth(15.0_f64, 1.0).unwrap();
        assert_eq!((g.l1(), g.l2(), g.l3()), (45.0, 675.0, 3375.0));
        let g = EsoGains::from_bandwidth(2.0_f32, 0.5).unwrap();
        assert_eq!((g.l1(), g.l2(), g.l3()), (3.0, 6.0, 4.0));
    }

    #[test]
    fn error_polynomial_has_triple_root_at_minus_a() {
        // det(λI - A) at λ = -a must vanish with its first two derivatives:
        // the coefficients of eq 19 must equal those of (λ + a)³.
        let (a, eps) = (7.0_f64, 0.25);
        let g = EsoGains::from_bandwidth(a, eps).unwrap();
        let m = g.error_matrix();
        assert_eq!(-m[0][0], 3.0 * a);
        assert_eq!(-m[1][0], 3.0 * a * a);
        assert_eq!(-m[2][0], a * a * a);
    }

    #[test]
    fn refuses_bad_gains() {
        assert_eq!(
            EsoGains::from_bandwidth(0.0_f64, 1.0),
            Err(ConfigError::NotPositive("observer_bandwidth"))
        );
        assert_eq!(
            EsoGains::from_bandwidth(1.0_f64, f64::NAN),
            Err(ConfigError::NotFinite("eps_o"))
        );
        assert!(EsoGains::from_bandwidth(1e200_f64, 1.0).is_err());
        // l1 l2 = 2 < l3 eps = 3: an unstable error polynomial.
        assert_eq!(
            EsoGains::new(1.0_f64, 2.0, 3.0, 1.0),
            Err(ConfigError::ObserverNotHurwitz)
        );
        assert!(EsoGains::new(3.0_f64, 3.0, 1.0, 1.0).is_ok());
    }
}
