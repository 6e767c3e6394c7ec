//! Adaptive Dormand–Prince 5(4) integration with error control and dense output.
//!
//! Written here rather than taken from a crate for the reasons of
//! [`crate::solve`]. The method (Dormand & Prince 1980; coefficients and
//! step-size control as in Hairer, Nørsett & Wanner, *Solving ODEs I*, code
//! DOPRI5):
//!
//! * seven stages, the last evaluated at the new point and reused as the first
//!   stage of the next step (FSAL: six evaluations per accepted step);
//! * the fifth-order solution is propagated; the embedded fourth-order one gives
//!   the local error estimate `err = ‖(x5 - x4) / sc‖_rms` with
//!   `sc_i = atol + rtol · max(|x_i|, |x_new,i|)`; a step is accepted when
//!   `err ≤ 1`;
//! * the next step is `h_new = h / fac` with the PI controller
//!   `fac = clamp(err^0.17 / err_prev^0.04 / 0.9, 1/10, 5)`, never growing right
//!   after a rejection; a rejected step is retried with `h · max(0.2, 0.9 /
//!   err^0.17)`; the powers are taken as `exp(0.17 ln err - 0.04 ln err_prev)`
//!   with `ln err_prev` kept from the previous step (one logarithm and one
//!   exponential per step instead of two general powers);
//! * the fourth-order continuous extension (dense output) gives the solution
//!   anywhere inside the last step from five coefficient vectors.
//!
//! Kinks of the right-hand side (the saturations of the control law) need no
//! special treatment: the error estimate shrinks the steps that cross them.
//! Jumps in time (a step signal, the switch of a piecewise disturbance) are the
//! caller's: end a step on the jump with [`Adaptive::step`]'s `t_stop`,
//! evaluating the right-hand side there from the left, then call
//! [`Adaptive::restart`].

use crate::solve::{
    check_finite, explicit_stage, weighted, Adaptive, Rhs, StepError, Stepper, Tolerances,
};

// Dormand–Prince 5(4) tableau: stage times `C_i` and rows `A_i` (the
// coefficients of `k_1 ..` in stage `i`; `A7` gives the fifth-order solution).
pub(crate) const C2: f64 = 1.0 / 5.0;
pub(crate) const C3: f64 = 3.0 / 10.0;
pub(crate) const C4: f64 = 4.0 / 5.0;
pub(crate) const C5: f64 = 8.0 / 9.0;
pub(crate) const A2: [f64; 1] = [1.0 / 5.0];
pub(crate) const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
pub(crate) const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
pub(crate) const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
pub(crate) const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// Over `k1, k3, k4, k5, k6` (`a72 = 0`).
pub(crate) const A7: [f64; 5] = [
    35.0 / 384.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// `x5 - x4` per unit step, over `k1, k3, .., k7`.
pub(crate) const E: [f64; 6] = [
    71.0 / 57600.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Dense output (Shampine's continuous extension, as in DOPRI5's CONTD5),
/// over `k1, k3, .., k7`.
pub(crate) const D: [f64; 6] = [
    -12715105075.0 / 11282082432.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

// Step-size control (DOPRI5 defaults).
const SAFETY: f64 = 0.9;
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;
/// Largest growth of the step from one step to the next.
const GROW_MAX: f64 = 10.0;
/// Smallest ratio of a new step to the previous one.
const SHRINK_MAX: f64 = 0.2;
/// `ln 1e-4`: the previous error enters the controller as at least 1e-4.
pub(crate) const LN_ERR_FLOOR: f64 = -9.210340371976182;

/// The PI controller's `fac` after an accepted step with error `exp(ln_err)`
/// (the previous accepted step's `ln max(err, 1e-4)` is `ln_err_prev`): the
/// next step is `h / fac`.
#[inline(always)]
pub(crate) fn accepted_factor(ln_err: f64, ln_err_prev: f64) -> f64 {
    factor_of(accepted_exponent(ln_err, ln_err_prev).exp())
}

/// The exponent of [`accepted_factor`]: `fac = clamp(e^a / 0.9)` with this
/// `a`.
#[inline(always)]
pub(crate) fn accepted_exponent(ln_err: f64, ln_err_prev: f64) -> f64 {
    EXPO1 * ln_err - BETA * ln_err_prev
}

/// [`accepted_factor`] from its exponential `e^a`.
#[inline(always)]
pub(crate) fn factor_of(exp_a: f64) -> f64 {
    (exp_a / SAFETY).clamp(1.0 / GROW_MAX, 1.0 / SHRINK_MAX)
}

/// The step to retry after rejecting the step `h` with error `exp(ln_err)`.
#[inline(always)]
pub(crate) fn retried_step(h: f64, ln_err: f64) -> f64 {
    retried_step_of(h, retry_exponent(ln_err).exp())
}

/// The exponent of [`retried_step`]: `e^a` with this `a` divides the step.
#[inline(always)]
pub(crate) fn retry_exponent(ln_err: f64) -> f64 {
    EXPO1 * ln_err
}

/// [`retried_step`] from its exponential `e^a`.
#[inline(always)]
pub(crate) fn retried_step_of(h: f64, exp_a: f64) -> f64 {
    h * (SAFETY / exp_a).max(SHRINK_MAX)
}

/// A Dormand–Prince 5(4) integration of `x' = f(t, x)` in progress, on a
/// fixed-size state: the current point, the next trial step, and the dense
/// output of the last accepted step. Uses only its own fields (no heap).
#[derive(Clone, Debug)]
pub struct Dopri5<const N: usize> {
    stepper: Stepper<N>,
    /// `f(t, x)`, the first stage of the next step (FSAL).
    f0: [f64; N],
    /// `ln max(err, 1e-4)` of the last accepted step.
    ln_err_prev: f64,
    /// Dense-output coefficients of the last accepted step.
    rcont: [[f64; N]; 5],
}

impl<const N: usize> Dopri5<N> {
    /// Starts at `(t0, x0)` with a first trial step `h0 > 0` (the controller
    /// adapts it from the first step on). Evaluates `f` once.
    pub fn new<F>(f: &mut F, t0: f64, x0: [f64; N], tol: Tolerances, h0: f64) -> Self
    where
        F: Rhs<N>,
    {
        Self::start(f, Stepper::new(t0, x0, tol, h0), false)
    }
}

impl<const N: usize> Adaptive<N> for Dopri5<N> {
    const NAME: &'static str = "dopri5";

    /// `r0 .. r4` of [`Self::interpolate`].
    type Dense = [f64; 5];

    /// Evaluates `f` once, the first stage.
    fn start<F: Rhs<N>>(f: &mut F, mut stepper: Stepper<N>, _time_dependent: bool) -> Self {
        let mut f0 = [0.0; N];
        stepper.evaluate_here(f, &mut f0);
        Dopri5 {
            rcont: [stepper.x, [0.0; N], [0.0; N], [0.0; N], [0.0; N]],
            stepper,
            f0,
            ln_err_prev: LN_ERR_FLOOR,
        }
    }

    #[inline(always)]
    fn stepper(&self) -> &Stepper<N> {
        &self.stepper
    }

    /// Re-evaluates the first stage `f(t, x)` at the current point, so that
    /// the next step starts from the right-hand value of a jump.
    fn restart<F: Rhs<N>>(&mut self, f: &mut F) {
        self.stepper.evaluate_here(f, &mut self.f0);
    }

    /// Takes one accepted step, retrying with smaller steps until the error
    /// estimate passes, without passing `t_stop`: a step that would reach within
    /// 1% of a step of `t_stop` is stretched or shortened to end exactly on it
    /// (and its last two stages are evaluated at time `t_stop` itself). The
    /// dense output then covers the step just taken.
    fn step<F: Rhs<N>>(&mut self, f: &mut F, t_stop: f64) -> Result<(), StepError<N>> {
        self.advance::<F, false>(f, t_stop).map(|_| ())
    }

    #[inline(always)]
    fn dense_coefficients(&self, i: usize) -> [f64; 5] {
        self.rcont.map(|r| r[i])
    }

    /// The fourth-order dense output at `θ` inside the last accepted step:
    ///
    /// ```text
    /// x(t_prev + θ h) = r0 + θ (r1 + (1-θ) (r2 + θ (r3 + (1-θ) r4)))
    /// ```
    #[inline(always)]
    fn interpolate(r: &[f64; 5], theta: f64) -> f64 {
        let theta1 = 1.0 - theta;
        r[0] + theta * (r[1] + theta1 * (r[2] + theta * (r[3] + theta1 * r[4])))
    }
}

impl<const N: usize> Dopri5<N> {
    /// [`Adaptive::step`], returning Hairer's stiffness estimate of the
    /// accepted step (DOPRI5's test):
    ///
    /// ```text
    /// h|λ| ≈ h ‖k7 − k6‖ / ‖x_new − y6‖
    /// ```
    ///
    /// where `k6 = f(t + h, y6)` is the sixth stage and `k7 = f(t + h, x_new)`
    /// the seventh, both at the step's end: the quotient estimates the largest
    /// eigenvalue of the Jacobian along `x_new − y6`. Where stability, not
    /// accuracy, limits the step it stays near 3.3, the edge of the method's
    /// stability region on the negative real axis. 0 when the two points
    /// coincide.
    pub fn step_with_stiffness<F: Rhs<N>>(
        &mut self,
        f: &mut F,
        t_stop: f64,
    ) -> Result<f64, StepError<N>> {
        self.advance::<F, true>(f, t_stop)
    }

    /// One accepted step; with `STIFFNESS` its stiffness estimate (see
    /// [`Self::step_with_stiffness`]), else 0.
    #[inline(always)]
    fn advance<F: Rhs<N>, const STIFFNESS: bool>(
        &mut self,
        f: &mut F,
        t_stop: f64,
    ) -> Result<f64, StepError<N>> {
        let (t, x) = (self.stepper.t, self.stepper.x);
        let k1 = self.f0;
        let mut rejected = false;
        loop {
            let step = self.stepper.trial(t_stop)?;
            let (h, t_new) = (step.h, step.t_new);

            let k2 = explicit_stage(f, t + C2 * h, &x, h, &A2, [&k1]);
            let k3 = explicit_stage(f, t + C3 * h, &x, h, &A3, [&k1, &k2]);
            let k4 = explicit_stage(f, t + C4 * h, &x, h, &A4, [&k1, &k2, &k3]);
            let k5 = explicit_stage(f, t + C5 * h, &x, h, &A5, [&k1, &k2, &k3, &k4]);
            let k6 = explicit_stage(f, t_new, &x, h, &A6, [&k1, &k2, &k3, &k4, &k5]);
            let ks = [&k1, &k3, &k4, &k5, &k6];
            let x_new: [f64; N] = std::array::from_fn(|i| x[i] + h * weighted(&A7, &ks, i));
            let mut k7 = [0.0; N];
            f.eval(t_new, &x_new, &mut k7);
            self.stepper.stats.evaluations += 6;

            let ks = [&k1, &k3, &k4, &k5, &k6, &k7];
            let e: [f64; N] = std::array::from_fn(|i| h * weighted(&E, &ks, i));
            let err = self.stepper.tol.rms(&e, &x, &x_new);
            check_finite(err, t_new, &x_new)?;

            // `err = 0` (a step integrated exactly) gives ln = -inf: the
            // clamps below then take the largest growth, as err^0.17 = 0 would.
            let ln_err = err.ln();
            if err <= 1.0 {
                let fac = accepted_factor(ln_err, self.ln_err_prev);
                self.ln_err_prev = ln_err.max(LN_ERR_FLOOR);
                for i in 0..N {
                    let dx = x_new[i] - x[i];
                    let b = h * k1[i] - dx;
                    self.rcont[0][i] = x[i];
                    self.rcont[1][i] = dx;
                    self.rcont[2][i] = b;
                    self.rcont[3][i] = dx - h * k7[i] - b;
                    self.rcont[4][i] = h * weighted(&D, &ks, i);
                }
                let stiffness = if STIFFNESS {
                    let stages = [&k1, &k2, &k3, &k4, &k5];
                    let (mut num, mut den) = (0.0, 0.0);
                    for i in 0..N {
                        let y6 = x[i] + h * weighted(&A6, &stages, i);
                        num += (k7[i] - k6[i]) * (k7[i] - k6[i]);
                        den += (x_new[i] - y6) * (x_new[i] - y6);
                    }
                    if den > 0.0 {
                        h * (num / den).sqrt()
                    } else {
                        0.0
                    }
                } else {
                    0.0
                };
                self.f0 = k7;
                self.stepper.accept(step, x_new, h / fac, rejected);
                return Ok(stiffness);
            }
            self.stepper.reject(retried_step(h, ln_err));
            rejected = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solve::test_problems::{exact, oscillator};
    use crate::solve::Stats;

    fn solve(rtol: f64) -> (f64, Stats) {
        let tol = Tolerances {
            rtol,
            atol: rtol * 1e-3,
        };
        let mut f = oscillator;
        let mut s = Dopri5::new(&mut f, 0.0, [1.0, 0.0], tol, 1e-3);
        while s.t() < 2.0 {
            s.step(&mut f, 2.0).unwrap();
        }
        assert_eq!(s.t(), 2.0, "lands exactly on t_stop");
        ((s.x()[0] - exact(2.0)).abs(), s.stats())
    }

    #[test]
    fn error_follows_the_tolerance() {
        let mut prev = f64::INFINITY;
        for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
            let (err, stats) = solve(rtol);
            assert!(err < 50.0 * rtol, "rtol {rtol}: error {err}");
            assert!(err < prev);
            prev = err;
            // FSAL: one evaluation to start, six per attempted step.
            assert_eq!(
                stats.evaluations,
                1 + 6 * (stats.accepted + stats.rejected),
                "{stats:?}"
            );
        }
    }

    #[test]
    fn dense_output_is_accurate_inside_steps() {
        let tol = Tolerances {
            rtol: 1e-10,
            atol: 1e-13,
        };
        let mut f = oscillator;
        let mut s = Dopri5::new(&mut f, 0.0, [1.0, 0.0], tol, 1e-3);
        let mut worst = 0.0_f64;
        while s.t() < 2.0 {
            let t0 = s.t();
            s.step(&mut f, 2.0).unwrap();
            for j in 1..10 {
                let t = t0 + (s.t() - t0) * j as f64 / 10.0;
                worst = worst.max((s.dense(t)[0] - exact(t)).abs());
            }
            assert_eq!(s.dense(s.t()), *s.x());
        }
        assert!(worst < 1e-8, "dense output error {worst}");
    }

    #[test]
    fn the_stiffness_estimate_is_h_lambda_on_a_linear_problem() {
        // x' = λ x: k7 − k6 = λ (x_new − y6) exactly, so the estimate is h|λ|.
        let lambda = -250.0;
        let mut f = move |_t: f64, x: &[f64; 1], dx: &mut [f64; 1]| dx[0] = lambda * x[0];
        let tol = Tolerances {
            rtol: 1e-6,
            atol: 1e-9,
        };
        let mut s = Dopri5::new(&mut f, 0.0, [1.0], tol, 1e-4);
        for _ in 0..50 {
            let t0 = s.t();
            let h_lambda = s.step_with_stiffness(&mut f, 1.0).unwrap();
            let h = s.t() - t0;
            assert!(
                (h_lambda / (h * lambda.abs()) - 1.0).abs() < 1e-9,
                "{h_lambda} against h|λ| = {}",
                h * lambda.abs()
            );
        }
    }

    #[test]
    fn a_blow_up_is_reported_with_its_state() {
        // x' = x² from x(0) = 1 blows up at t = 1.
        let mut f = |_t: f64, x: &[f64; 1], dx: &mut [f64; 1]| dx[0] = x[0] * x[0];
        let tol = Tolerances {
            rtol: 1e-6,
            atol: 1e-9,
        };
        let mut s = Dopri5::new(&mut f, 0.0, [1.0], tol, 0.1);
        let e = loop {
            if let Err(e) = s.step(&mut f, 2.0) {
                break e;
            }
        };
        match e {
            StepError::StepSizeUnderflow { t, .. } => assert!((t - 1.0).abs() < 1e-3),
            StepError::NonFinite { t, .. } => assert!(t > 0.99),
        }
    }
}
