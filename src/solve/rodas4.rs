//! Adaptive Rosenbrock integration for stiff loops: RODAS4, L-stable, order
//! 4(3), with error control and dense output.
//!
//! Why a second adaptive method: a sliding-mode loop with a boundary layer is
//! stiff wherever the state sits inside the layer. There the law is linear with
//! the gain `K/εc` (50 rad/s for the paper's case 1), the observer adds its
//! triple pole at `-ωo`, and on the arm the true input gain of a joint can be
//! tens of times the nominal `b0`. An explicit method such as Dormand–Prince
//! cannot take a step much longer than `3.3/|λ|` for the fastest of those
//! eigenvalues `λ`, whatever the tolerance, even when the solution has settled
//! and changes no more; an L-stable method has no such bound, its steps follow
//! the accuracy asked for.
//!
//! Written here rather than taken from a crate for the reasons of
//! [`crate::solve`] (fixed-size stack arrays, steps that end where the
//! simulator says, samples at exact times). The Jacobian is a forward
//! difference (`N` evaluations per step) and the `N × N` solve a small LU
//! factorisation with partial pivoting, both below: a linear-algebra crate
//! would add a dependency for two dozen lines.
//!
//! The method (Hairer & Wanner, *Solving ODEs II*, §IV.7, code RODAS,
//! coefficient set 1): with `E = I/(γh) - J`, `J = ∂f/∂x (t, x)`,
//! `f_t = ∂f/∂t (t, x)`, six stages
//!
//! ```text
//! E k_i = f(t + c_i h, x + Σ_{j<i} a_ij k_j) + Σ_{j<i} (c_ij / h) k_j + h d_i f_t
//! x_new = x + Σ_{j<6} a_6j k_j + k_6         (a_6j = a_5j, a_65 = 1)
//! ```
//!
//! (`c_5 = c_6 = 1`, `d_5 = d_6 = 0`); the method is stiffly accurate, and the
//! last stage `k_6` is the difference between the fourth-order solution and the
//! embedded third-order one: the local error estimate is
//! `err = ‖k_6 / sc‖_rms`, `sc_i = atol + rtol · max(|x_i|, |x_new,i|)`, a step
//! accepted when `err ≤ 1`. The next step is `h / fac`, `fac = clamp(err^¼ /
//! 0.9, 1/6, 5)`, with Gustafsson's predictive correction after an accepted
//! step and no growth right after a rejection. The third-order dense output is
//!
//! ```text
//! x(t_prev + θ h) = (1-θ) x_prev + θ (x_new + (1-θ) (q_1 + θ q_2)),
//! q_1 = Σ_{j≤5} d_2j k_j,  q_2 = Σ_{j≤5} d_3j k_j.
//! ```
//!
//! A step costs one evaluation at its start, `N` for the Jacobian, one for
//! `f_t` (none when the right-hand side does not depend on time), five for the
//! stages 2 to 6, an `N × N` factorisation and six solves. Jumps in time are the
//! caller's, as for [`crate::solve::dopri5::Dopri5`]: end a step on the jump with a
//! right-hand side evaluated from the left; the next step's first evaluation,
//! at its start, is then from the right.

// The coefficients are written as published (16 significant digits); the
// compiler rounds each to the nearest f64.
#![allow(clippy::excessive_precision)]

use crate::solve::{check_finite, weighted, Adaptive, Rhs, StepError, Stepper, Tolerances};

// RODAS coefficient set 1 (Hairer & Wanner).
const GAMMA: f64 = 0.25;
const C2: f64 = 0.386;
const C3: f64 = 0.21;
const C4: f64 = 0.63;
// The coefficients of `h f_t` in stages 1 to 4 (the γ_i of the method).
const D1: f64 = 0.25;
const D2: f64 = -0.1043;
const D3: f64 = 0.1035;
const D4: f64 = -0.3620000000000023e-01;
/// `a_2j`, over `k1`.
const A2: [f64; 1] = [0.1544000000000000e+01];
/// `a_3j`, over `k1, k2`.
const A3: [f64; 2] = [0.9466785280815826e+00, 0.2557011698983284e+00];
/// `a_4j`, over `k1 .. k3`.
const A4: [f64; 3] = [
    0.3314825187068521e+01,
    0.2896124015972201e+01,
    0.9986419139977817e+00,
];
/// `a_5j` (= `a_6j`), over `k1 .. k4`.
const A5: [f64; 4] = [
    0.1221224509226641e+01,
    0.6019134481288629e+01,
    0.1253708332932087e+02,
    -0.6878860361058950e+00,
];
/// `c_2j`, over `k1`.
const CK2: [f64; 1] = [-0.5668800000000000e+01];
/// `c_3j`, over `k1, k2`.
const CK3: [f64; 2] = [-0.2430093356833875e+01, -0.2063599157091915e+00];
/// `c_4j`, over `k1 .. k3`.
const CK4: [f64; 3] = [
    -0.1073529058151375e+00,
    -0.9594562251023355e+01,
    -0.2047028614809616e+02,
];
/// `c_5j`, over `k1 .. k4`.
const CK5: [f64; 4] = [
    0.7496443313967647e+01,
    -0.1024680431464352e+02,
    -0.3399990352819905e+02,
    0.1170890893206160e+02,
];
/// `c_6j`, over `k1 .. k5`.
const CK6: [f64; 5] = [
    0.8083246795921522e+01,
    -0.7981132988064893e+01,
    -0.3152159432874371e+02,
    0.1631930543123136e+02,
    -0.6058818238834054e+01,
];
// Dense output.
/// `d_2j` of `q_1`, over `k1 .. k5`.
const DQ1: [f64; 5] = [
    0.1012623508344586e+02,
    -0.7487995877610167e+01,
    -0.3480091861555747e+02,
    -0.7992771707568823e+01,
    0.1025137723295662e+01,
];
/// `d_3j` of `q_2`, over `k1 .. k5`.
const DQ2: [f64; 5] = [
    -0.6762803392801253e+00,
    0.6087714651680015e+01,
    0.1643084320892478e+02,
    0.2476722511418386e+02,
    -0.6594389125716872e+01,
];

// Step-size control (RODAS defaults).
const SAFETY: f64 = 0.9;
/// `h_new ≤ 6 h`.
const FAC_MIN: f64 = 1.0 / 6.0;
/// `h_new ≥ h / 5`.
const FAC_MAX: f64 = 5.0;

/// An `N × N` LU factorisation with partial pivoting, in place: `P a = L U`,
/// `a` holding `L - I` below the diagonal and `U` above it.
struct Lu<const N: usize> {
    a: [[f64; N]; N],
    /// Row order: row `i` of `P a` is row `perm[i]` of `a`.
    perm: [usize; N],
    /// `1 / U_ii`, so that a solve multiplies instead of dividing.
    inv_diag: [f64; N],
}

// Index loops: the recurrences read as written in any linear-algebra text.
#[allow(clippy::needless_range_loop)]
impl<const N: usize> Lu<N> {
    /// `None` when a pivot is zero or not finite.
    fn factor(mut a: [[f64; N]; N]) -> Option<Self> {
        let mut perm: [usize; N] = std::array::from_fn(|i| i);
        let mut inv_diag = [0.0; N];
        for k in 0..N {
            let mut p = k;
            for i in k + 1..N {
                if a[i][k].abs() > a[p][k].abs() {
                    p = i;
                }
            }
            let pivot = a[p][k];
            if !(pivot.is_finite() && pivot != 0.0) {
                return None;
            }
            a.swap(k, p);
            perm.swap(k, p);
            let inv = 1.0 / pivot;
            inv_diag[k] = inv;
            for i in k + 1..N {
                let m = a[i][k] * inv;
                a[i][k] = m;
                for j in k + 1..N {
                    a[i][j] -= m * a[k][j];
                }
            }
        }
        Some(Lu { a, perm, inv_diag })
    }

    /// Solves `A x = b`, column by column: each solved component is removed
    /// from all the rows below (above) it at once, so that the chain of
    /// dependent operations is one multiply-subtract per column, not one per
    /// matrix entry.
    #[inline]
    fn solve(&self, b: &[f64; N]) -> [f64; N] {
        let mut x: [f64; N] = std::array::from_fn(|i| b[self.perm[i]]);
        for j in 0..N {
            let xj = x[j];
            for i in j + 1..N {
                x[i] -= self.a[i][j] * xj;
            }
        }
        for j in (0..N).rev() {
            let xj = x[j] * self.inv_diag[j];
            x[j] = xj;
            for i in 0..j {
                x[i] -= self.a[i][j] * xj;
            }
        }
        x
    }
}

/// A RODAS4 integration of `x' = f(t, x)` in progress, on a fixed-size state:
/// the current point, the next trial step, and the dense output of the last
/// accepted step. Uses only its own fields (no heap).
#[derive(Clone, Debug)]
pub struct Rodas4<const N: usize> {
    stepper: Stepper<N>,
    time_dependent: bool,
    /// The last accepted step and its error (at least 0.01), for the
    /// predictive controller; `h_old = 0` before the first.
    h_old: f64,
    err_old: f64,
    /// Dense-output coefficients of the last accepted step:
    /// `x_prev, x_new, q_1, q_2`.
    cont: [[f64; N]; 4],
}

/// The linearisation of `f` at the start of a step: `f(t, x)`, the Jacobian
/// `J` and `∂f/∂t` (zero for a right-hand side that does not depend on time).
struct Linearisation<const N: usize> {
    f0: [f64; N],
    jac: [[f64; N]; N],
    ft: [f64; N],
}

impl<const N: usize> Rodas4<N> {
    /// Starts at `(t0, x0)` with a first trial step `h0 > 0`. With
    /// `time_dependent = false` the caller promises that `f` does not depend on
    /// `t`, and the method skips the evaluation for `∂f/∂t` (then zero).
    pub fn new(t0: f64, x0: [f64; N], tol: Tolerances, h0: f64, time_dependent: bool) -> Self {
        Self::from_stepper(Stepper::new(t0, x0, tol, h0), time_dependent)
    }

    /// Starts from `stepper` (no evaluation: every step evaluates `f` at its
    /// own start).
    fn from_stepper(stepper: Stepper<N>, time_dependent: bool) -> Self {
        Rodas4 {
            cont: [stepper.x, stepper.x, [0.0; N], [0.0; N]],
            stepper,
            time_dependent,
            h_old: 0.0,
            err_old: 1.0,
        }
    }

    /// `f`, its forward-difference Jacobian (column by column, `jac[i][j] =
    /// ∂f_i/∂x_j`) and `∂f/∂t` at the current point: `1 + N` evaluations, one
    /// more when `f` depends on time.
    fn linearise<F: Rhs<N>>(&mut self, f: &mut F) -> Linearisation<N> {
        let (t, x) = (self.stepper.t, self.stepper.x);
        let mut f0 = [0.0; N];
        f.eval(t, &x, &mut f0);
        let mut jac = [[0.0; N]; N];
        for j in 0..N {
            let mut xp = x;
            xp[j] += (f64::EPSILON * x[j].abs().max(1e-5)).sqrt();
            // The increment as represented, so that the quotient is consistent.
            let inv = 1.0 / (xp[j] - x[j]);
            let mut fp = [0.0; N];
            f.eval(t, &xp, &mut fp);
            for i in 0..N {
                jac[i][j] = (fp[i] - f0[i]) * inv;
            }
        }
        let mut ft = [0.0; N];
        if self.time_dependent {
            let tp = t + (f64::EPSILON * t.abs().max(1e-5)).sqrt();
            let inv = 1.0 / (tp - t);
            let mut fp = [0.0; N];
            f.eval(tp, &x, &mut fp);
            for i in 0..N {
                ft[i] = (fp[i] - f0[i]) * inv;
            }
        }
        self.stepper.stats.evaluations += 1 + N as u64 + u64::from(self.time_dependent);
        Linearisation { f0, jac, ft }
    }

    /// The six stages of a trial step of length `h` from `(t, x)` to `t_new`
    /// with the factorised `E = I/(γh) - J`; returns `[k1, .., k6]` and the
    /// point `x + Σ_{j<6} a_6j k_j` the last stage was evaluated at.
    #[inline(always)]
    fn stages<F: Rhs<N>>(
        f: &mut F,
        lin: &Linearisation<N>,
        lu: &Lu<N>,
        (t, x): (f64, &[f64; N]),
        h: f64,
        t_new: f64,
    ) -> ([[f64; N]; 6], [f64; N]) {
        let (f0, ft) = (&lin.f0, &lin.ft);
        let inv_h = 1.0 / h;
        let mut rhs = [0.0; N];
        let mut y = [0.0; N];
        let mut fy = [0.0; N];

        for i in 0..N {
            rhs[i] = f0[i] + h * D1 * ft[i];
        }
        let k1 = lu.solve(&rhs);

        for i in 0..N {
            y[i] = x[i] + weighted(&A2, &[&k1], i);
        }
        f.eval(t + C2 * h, &y, &mut fy);
        for i in 0..N {
            rhs[i] = fy[i] + h * D2 * ft[i] + weighted(&CK2, &[&k1], i) * inv_h;
        }
        let k2 = lu.solve(&rhs);

        for i in 0..N {
            y[i] = x[i] + weighted(&A3, &[&k1, &k2], i);
        }
        f.eval(t + C3 * h, &y, &mut fy);
        for i in 0..N {
            rhs[i] = fy[i] + h * D3 * ft[i] + weighted(&CK3, &[&k1, &k2], i) * inv_h;
        }
        let k3 = lu.solve(&rhs);

        for i in 0..N {
            y[i] = x[i] + weighted(&A4, &[&k1, &k2, &k3], i);
        }
        f.eval(t + C4 * h, &y, &mut fy);
        for i in 0..N {
            rhs[i] = fy[i] + h * D4 * ft[i] + weighted(&CK4, &[&k1, &k2, &k3], i) * inv_h;
        }
        let k4 = lu.solve(&rhs);

        let ks = [&k1, &k2, &k3, &k4];
        for i in 0..N {
            y[i] = x[i] + weighted(&A5, &ks, i);
        }
        f.eval(t_new, &y, &mut fy);
        for i in 0..N {
            rhs[i] = fy[i] + weighted(&CK5, &ks, i) * inv_h;
        }
        let k5 = lu.solve(&rhs);

        for i in 0..N {
            y[i] += k5[i];
        }
        f.eval(t_new, &y, &mut fy);
        let ks = [&k1, &k2, &k3, &k4, &k5];
        for i in 0..N {
            rhs[i] = fy[i] + weighted(&CK6, &ks, i) * inv_h;
        }
        let k6 = lu.solve(&rhs);
        ([k1, k2, k3, k4, k5, k6], y)
    }

    /// The step-size factor `h / h_new` after a step of length `h` with the
    /// error `err`: `clamp(err^¼ / 0.9, 1/6, 5)`, after an accepted step at
    /// least Gustafsson's prediction `(h_old / h) (err² / err_old)^¼ / 0.9`.
    #[inline(always)]
    fn factor(&self, h: f64, err: f64) -> f64 {
        // err^(1/4) by two square roots.
        let fac = (err.sqrt().sqrt() / SAFETY).clamp(FAC_MIN, FAC_MAX);
        if err <= 1.0 && self.h_old > 0.0 {
            let pred = (self.h_old * (1.0 / h) * (err * err / self.err_old).sqrt().sqrt() / SAFETY)
                .clamp(FAC_MIN, FAC_MAX);
            return fac.max(pred);
        }
        fac
    }
}

impl<const N: usize> Adaptive<N> for Rodas4<N> {
    const NAME: &'static str = "rodas4";

    /// `x_prev, x_new, q_1, q_2` of [`Self::interpolate`].
    type Dense = [f64; 4];

    /// No evaluation at the start: every step evaluates `f` at its own.
    fn start<F: Rhs<N>>(_f: &mut F, stepper: Stepper<N>, time_dependent: bool) -> Self {
        Self::from_stepper(stepper, time_dependent)
    }

    #[inline(always)]
    fn stepper(&self) -> &Stepper<N> {
        &self.stepper
    }

    /// Takes one accepted step, retrying with smaller steps until the error
    /// estimate passes, without passing `t_stop`: a step that would reach within
    /// 1% of a step of `t_stop` is stretched or shortened to end exactly on it
    /// (its last two stages evaluated at `t_stop` itself). The Jacobian is
    /// evaluated once per call, at the step's start, and kept for its retries.
    fn step<F>(&mut self, f: &mut F, t_stop: f64) -> Result<(), StepError<N>>
    where
        F: Rhs<N>,
    {
        let (t, x) = (self.stepper.t, self.stepper.x);
        let lin = self.linearise(f);
        let mut rejected = false;
        loop {
            let step = self.stepper.trial(t_stop)?;
            let (h, t_new) = (step.h, step.t_new);

            let diag = 1.0 / (GAMMA * h);
            let mut e = lin.jac.map(|row| row.map(|v| -v));
            for (i, row) in e.iter_mut().enumerate() {
                row[i] += diag;
            }
            let Some(lu) = Lu::factor(e) else {
                if !lin.jac.iter().flatten().all(|v| v.is_finite()) {
                    return Err(StepError::NonFinite { t, x });
                }
                // `1/(γh)` hit an eigenvalue of `J`: try a shorter step.
                self.stepper.reject(0.5 * h);
                rejected = true;
                continue;
            };
            let (k, y) = Self::stages(f, &lin, &lu, (t, &x), h, t_new);
            self.stepper.stats.evaluations += 5;

            let x_new: [f64; N] = std::array::from_fn(|i| y[i] + k[5][i]);
            let err = self.stepper.tol.rms(&k[5], &x, &x_new);
            check_finite(err, t_new, &x_new)?;
            let fac = self.factor(h, err);
            if err <= 1.0 {
                self.h_old = h;
                self.err_old = err.max(0.01);
                let ks = [&k[0], &k[1], &k[2], &k[3], &k[4]];
                for i in 0..N {
                    self.cont[0][i] = x[i];
                    self.cont[1][i] = x_new[i];
                    self.cont[2][i] = weighted(&DQ1, &ks, i);
                    self.cont[3][i] = weighted(&DQ2, &ks, i);
                }
                self.stepper.accept(step, x_new, h / fac, rejected);
                return Ok(());
            }
            self.stepper.reject(h / fac);
            rejected = true;
        }
    }

    /// Nothing to do: every step evaluates `f` at its start.
    fn restart<F: Rhs<N>>(&mut self, _f: &mut F) {}

    #[inline(always)]
    fn dense_coefficients(&self, i: usize) -> [f64; 4] {
        self.cont.map(|c| c[i])
    }

    /// The third-order dense output at `θ`:
    /// `(1-θ) x_prev + θ (x_new + (1-θ) (q_1 + θ q_2))`.
    #[inline(always)]
    fn interpolate(c: &[f64; 4], theta: f64) -> f64 {
        let theta1 = 1.0 - theta;
        theta1 * c[0] + theta * (c[1] + theta1 * (c[2] + theta * c[3]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solve::test_problems::{exact, oscillator};

    /// Prothero–Robinson: `x' = λ (x - g(t)) + g'(t)`, `g = sin`, exact
    /// solution `x = sin t` from `x(0) = 0` for any `λ`; stiff for `λ ≪ 0`.
    fn prothero_robinson(lambda: f64) -> impl FnMut(f64, &[f64; 1], &mut [f64; 1]) {
        move |t, x, dx| dx[0] = lambda * (x[0] - t.sin()) + t.cos()
    }

    /// Fixed steps of `h` (a tolerance no step can fail; every step lands on
    /// the next multiple of `h`) to `t_end`; the final state and the largest
    /// dense-output error against `exact` at nine points inside every step.
    fn fixed<F: Rhs<N>, const N: usize>(
        f: &mut F,
        x0: [f64; N],
        h: f64,
        t_end: f64,
        time_dependent: bool,
        exact: impl Fn(f64) -> f64,
    ) -> ([f64; N], f64) {
        let tol = Tolerances {
            rtol: 1e10,
            atol: 1e10,
        };
        let mut s = Rodas4::new(0.0, x0, tol, h, time_dependent);
        let n = (t_end / h).round() as usize;
        let mut dense_err = 0.0_f64;
        for k in 1..=n {
            let t0 = s.t();
            s.step(f, k as f64 * h).unwrap();
            assert_eq!(s.t(), k as f64 * h);
            for j in 1..10 {
                let t = t0 + (s.t() - t0) * j as f64 / 10.0;
                dense_err = dense_err.max((s.dense(t)[0] - exact(t)).abs());
            }
        }
        assert_eq!(s.stats().accepted, n as u64);
        (*s.x(), dense_err)
    }

    #[test]
    fn fourth_order_on_an_autonomous_and_a_time_dependent_problem() {
        // Global error at t = 2 for h and h/2: the ratio is 2^4 for a
        // fourth-order method (any wrong coefficient drops the order).
        let err = |h: f64| {
            let (x, _) = fixed(&mut oscillator, [1.0, 0.0], h, 2.0, false, exact);
            (x[0] - exact(2.0)).abs()
        };
        let (e1, e2) = (err(0.05), err(0.025));
        let order = (e1 / e2).log2();
        assert!((3.7..4.5).contains(&order), "oscillator: order {order}");

        let err = |h: f64| {
            let mut f = prothero_robinson(-1.0);
            let (x, _) = fixed(&mut f, [0.0], h, 2.0, true, f64::sin);
            (x[0] - 2.0_f64.sin()).abs()
        };
        let (e1, e2) = (err(0.1), err(0.05));
        let order = (e1 / e2).log2();
        assert!(
            (3.7..4.6).contains(&order),
            "Prothero–Robinson: order {order}"
        );
    }

    #[test]
    fn dense_output_is_third_order_and_exact_at_the_step_end() {
        let dense = |h: f64| fixed(&mut oscillator, [1.0, 0.0], h, 2.0, false, exact).1;
        let (d1, d2) = (dense(0.05), dense(0.025));
        // Third-order interpolation: local error O(h^4), global O(h^4).
        let order = (d1 / d2).log2();
        assert!(order > 3.5, "dense output order {order} ({d1:e}, {d2:e})");
        let tol = Tolerances {
            rtol: 1e-8,
            atol: 1e-11,
        };
        let mut s = Rodas4::new(0.0, [1.0, 0.0], tol, 1e-3, false);
        while s.t() < 1.0 {
            s.step(&mut oscillator, 1.0).unwrap();
            assert_eq!(s.dense(s.t()), *s.x());
        }
    }

    #[test]
    fn error_follows_the_tolerance() {
        let mut prev = f64::INFINITY;
        for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
            let tol = Tolerances {
                rtol,
                atol: rtol * 1e-3,
            };
            let mut s = Rodas4::new(0.0, [1.0, 0.0], tol, 1e-3, false);
            while s.t() < 2.0 {
                s.step(&mut oscillator, 2.0).unwrap();
            }
            assert_eq!(s.t(), 2.0, "lands exactly on t_stop");
            let err = (s.x()[0] - exact(2.0)).abs();
            assert!(err < 50.0 * rtol, "rtol {rtol}: error {err}");
            assert!(err < prev);
            prev = err;
            // One evaluation at the start of each call, two for the Jacobian,
            // five per attempted step.
            let st = s.stats();
            assert_eq!(
                st.evaluations,
                3 * st.accepted + 5 * (st.accepted + st.rejected)
            );
        }
    }

    #[test]
    fn stiff_problem_takes_steps_set_by_accuracy_not_stability() {
        // λ = -1e6: an explicit method needs h < 3.3e-6, 3e6 steps to t = 10.
        let mut f = prothero_robinson(-1e6);
        let tol = Tolerances {
            rtol: 1e-6,
            atol: 1e-9,
        };
        let mut s = Rodas4::new(0.0, [0.0], tol, 1e-4, true);
        let mut worst = 0.0_f64;
        while s.t() < 10.0 {
            s.step(&mut f, 10.0).unwrap();
            worst = worst.max((s.x()[0] - s.t().sin()).abs());
        }
        assert!(worst < 1e-6, "error {worst}");
        assert!(s.stats().accepted < 400, "{:?}", s.stats());
    }

    #[test]
    fn a_blow_up_is_reported() {
        // x' = x² from x(0) = 1 blows up at t = 1.
        let mut f = |_t: f64, x: &[f64; 1], dx: &mut [f64; 1]| dx[0] = x[0] * x[0];
        let tol = Tolerances {
            rtol: 1e-6,
            atol: 1e-9,
        };
        let mut s = Rodas4::new(0.0, [1.0], tol, 0.1, false);
        let e = loop {
            if let Err(e) = s.step(&mut f, 2.0) {
                break e;
            }
        };
        match e {
            StepError::StepSizeUnderflow { t, .. } => assert!((t - 1.0).abs() < 1e-3, "{t}"),
            StepError::NonFinite { t, .. } => assert!(t > 0.99, "{t}"),
        }
    }

    #[test]
    fn lu_solves_a_permuted_system() {
        // A zero leading entry forces a row exchange.
        let a = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 4.0]];
        let x_true = [1.0, -2.0, 0.5];
        let b: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| a[i][j] * x_true[j]).sum());
        let x = Lu::factor(a).unwrap().solve(&b);
        for i in 0..3 {
            assert!((x[i] - x_true[i]).abs() < 1e-14, "{x:?}");
        }
        assert!(Lu::factor([[1.0, 2.0], [2.0, 4.0]]).is_none());
    }
}
