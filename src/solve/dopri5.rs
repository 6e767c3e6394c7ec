//! Adaptive Dormand–Prince 5(4) integration with error control and dense output,
//! and [`Adaptive`], what the simulator asks of every adaptive method (this one,
//! [`crate::solve::dop853::Dop853`] and [`crate::solve::rodas4::Rodas4`]).
//!
//! Written here rather than taken from a crate, for the same reasons as
//! [`crate::solve::rk4`]: the method is a page of coefficients; the closed loop
//! needs it on fixed-size stack arrays with no allocation in a step; and the
//! simulator must decide exactly where steps end — on every known discontinuity
//! of the signals, where the derivative is re-evaluated from the right — and
//! sample the solution at exact output times, which general-purpose ODE crates
//! hide behind their own stepping.
//!
//! The method (Dormand & Prince 1980; coefficients and step-size control as in
//! Hairer, Nørsett & Wanner, *Solving ODEs I*, code DOPRI5):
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
//! caller's: end a step on the jump with [`Dopri5::step`]'s `t_stop`, evaluating
//! the right-hand side there from the left, then call [`Dopri5::restart`].

use crate::solve::rk4::Rhs;

/// Error tolerances: a step is accepted when every component's local error is
/// about `atol + rtol |x_i|` or less (in the RMS sense).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
}

/// Work counters of an integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected step attempts.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
}

/// Why a step could not be taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepError<const N: usize> {
    /// A trial step produced a non-finite state or error: `x` is that state at
    /// time `t`, for the caller to name the offending component.
    NonFinite {
        /// End time of the trial step.
        t: f64,
        /// The trial state.
        x: [f64; N],
    },
    /// The step size needed fell below the integrator's minimum
    /// ([`Adaptive::set_min_step`]) or below what the time resolution
    /// allows.
    StepSizeUnderflow {
        /// Time reached.
        t: f64,
        /// The step size that was too small.
        h: f64,
        /// The minimum it fell below.
        min: f64,
    },
}

// Dormand–Prince 5(4) tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// x5 - x4 per unit step.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Shampine's continuous extension, as in DOPRI5's CONTD5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

// Step-size control (DOPRI5 defaults).
const SAFETY: f64 = 0.9;
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;
/// Largest growth of the step from one step to the next.
const GROW_MAX: f64 = 10.0;
/// Smallest ratio of a new step to the previous one.
const SHRINK_MAX: f64 = 0.2;
/// `ln 1e-4`: the previous error enters the controller as at least 1e-4.
const LN_ERR_FLOOR: f64 = -9.210340371976182;

/// A Dormand–Prince 5(4) integration of `x' = f(t, x)` in progress, on a
/// fixed-size state: the current point, the next trial step, and the dense
/// output of the last accepted step. Uses only its own fields (no heap).
#[derive(Clone, Debug)]
pub struct Dopri5<const N: usize> {
    tol: Tolerances,
    t: f64,
    x: [f64; N],
    /// `f(t, x)`, the first stage of the next step (FSAL).
    f0: [f64; N],
    h: f64,
    /// The shortest step allowed ([`Adaptive::set_min_step`]).
    min_step: f64,
    /// `ln max(err, 1e-4)` of the last accepted step.
    ln_err_prev: f64,
    /// Start and reciprocal length of the last accepted step, for dense output.
    t_prev: f64,
    inv_h_prev: f64,
    /// Dense-output coefficients of the last accepted step.
    rcont: [[f64; N]; 5],
    stats: Stats,
}

impl<const N: usize> Dopri5<N> {
    /// Starts at `(t0, x0)` with a first trial step `h0 > 0` (the controller
    /// adapts it from the first step on). Evaluates `f` once.
    pub fn new<F>(f: &mut F, t0: f64, x0: [f64; N], tol: Tolerances, h0: f64) -> Self
    where
        F: Rhs<N>,
    {
        let mut f0 = [0.0; N];
        f.eval(t0, &x0, &mut f0);
        Dopri5 {
            tol,
            t: t0,
            x: x0,
            f0,
            h: h0,
            min_step: 0.0,
            ln_err_prev: LN_ERR_FLOOR,
            t_prev: t0,
            inv_h_prev: 0.0,
            rcont: [x0, [0.0; N], [0.0; N], [0.0; N], [0.0; N]],
            stats: Stats {
                evaluations: 1,
                ..Stats::default()
            },
        }
    }

    /// The current time.
    #[inline]
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The current state.
    #[inline]
    pub fn x(&self) -> &[f64; N] {
        &self.x
    }

    /// The work done so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Re-evaluates the first stage `f(t, x)` at the current point: call it
    /// after a step that ended on a jump of the right-hand side in time, so that
    /// the next step starts from the right-hand value.
    pub fn restart<F>(&mut self, f: &mut F)
    where
        F: Rhs<N>,
    {
        f.eval(self.t, &self.x, &mut self.f0);
        self.stats.evaluations += 1;
    }

    /// Takes one accepted step, retrying with smaller steps until the error
    /// estimate passes, without passing `t_stop`: a step that would reach within
    /// 1% of a step of `t_stop` is stretched or shortened to end exactly on it
    /// (and its last two stages are evaluated at time `t_stop` itself). The
    /// dense output then covers the step just taken.
    pub fn step<F>(&mut self, f: &mut F, t_stop: f64) -> Result<(), StepError<N>>
    where
        F: Rhs<N>,
    {
        let (t, x) = (self.t, self.x);
        let k1 = self.f0;
        let mut rejected = false;
        loop {
            let (h, t_new, last) = trial(t, self.h, t_stop, self.min_step)?;

            let mut y = [0.0; N];
            let (mut k2, mut k3, mut k4, mut k5, mut k6, mut k7) =
                ([0.0; N], [0.0; N], [0.0; N], [0.0; N], [0.0; N], [0.0; N]);
            for i in 0..N {
                y[i] = x[i] + h * (A21 * k1[i]);
            }
            f.eval(t + C2 * h, &y, &mut k2);
            for i in 0..N {
                y[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
            }
            f.eval(t + C3 * h, &y, &mut k3);
            for i in 0..N {
                y[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
            }
            f.eval(t + C4 * h, &y, &mut k4);
            for i in 0..N {
                y[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
            }
            f.eval(t + C5 * h, &y, &mut k5);
            for i in 0..N {
                y[i] = x[i]
                    + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
            }
            f.eval(t_new, &y, &mut k6);
            let mut x_new = [0.0; N];
            for i in 0..N {
                x_new[i] = x[i]
                    + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
            }
            f.eval(t_new, &x_new, &mut k7);
            self.stats.evaluations += 6;

            let mut sum = 0.0;
            for i in 0..N {
                let e = h
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                let sc = self.tol.atol + self.tol.rtol * x[i].abs().max(x_new[i].abs());
                sum += (e / sc) * (e / sc);
            }
            let err = (sum / N as f64).sqrt();
            // (A non-finite state can come with a finite estimate: an
            // overflowed component scales its own error to zero.)
            if !err.is_finite() || x_new.iter().any(|v| !v.is_finite()) {
                return Err(StepError::NonFinite { t: t_new, x: x_new });
            }

            // `err = 0` (a step integrated exactly) gives ln = -inf: the
            // clamps below then take the largest growth, as err^0.17 = 0 would.
            let ln_err = err.ln();
            if err <= 1.0 {
                let fac = ((EXPO1 * ln_err - BETA * self.ln_err_prev).exp() / SAFETY)
                    .clamp(1.0 / GROW_MAX, 1.0 / SHRINK_MAX);
                let mut h_next = h / fac;
                if rejected {
                    h_next = h_next.min(h);
                }
                self.ln_err_prev = ln_err.max(LN_ERR_FLOOR);
                for i in 0..N {
                    let dx = x_new[i] - x[i];
                    let b = h * k1[i] - dx;
                    self.rcont[0][i] = x[i];
                    self.rcont[1][i] = dx;
                    self.rcont[2][i] = b;
                    self.rcont[3][i] = dx - h * k7[i] - b;
                    self.rcont[4][i] = h
                        * (D1 * k1[i]
                            + D3 * k3[i]
                            + D4 * k4[i]
                            + D5 * k5[i]
                            + D6 * k6[i]
                            + D7 * k7[i]);
                }
                self.t_prev = t;
                self.inv_h_prev = 1.0 / h;
                self.t = t_new;
                self.x = x_new;
                self.f0 = k7;
                // A step stretched or cut to land on `t_stop` says little about
                // the next one: keep the controller's proposal for the full step.
                self.h = if last { h_next.max(self.h) } else { h_next };
                self.stats.accepted += 1;
                return Ok(());
            }
            self.h = h * (SAFETY / (EXPO1 * ln_err).exp()).max(SHRINK_MAX);
            rejected = true;
            self.stats.rejected += 1;
        }
    }

    /// The solution at `t` inside the last accepted step (`t_prev ≤ t ≤ t`), by
    /// the fourth-order dense output
    ///
    /// ```text
    /// x(t_prev + θ h) = r0 + θ (r1 + (1-θ) (r2 + θ (r3 + (1-θ) r4)))
    /// ```
    ///
    /// exactly the step's end state at its end.
    #[inline]
    pub fn dense(&self, t: f64) -> [f64; N] {
        std::array::from_fn(|i| self.dense_component(t, i))
    }

    /// Component `i < N` of [`Self::dense`] (the same value, bit for bit): what
    /// a caller that samples only some states needs.
    #[inline(always)]
    pub fn dense_component(&self, t: f64, i: usize) -> f64 {
        if t == self.t {
            return self.x[i];
        }
        let theta = (t - self.t_prev) * self.inv_h_prev;
        let theta1 = 1.0 - theta;
        let r = &self.rcont;
        r[0][i] + theta * (r[1][i] + theta1 * (r[2][i] + theta * (r[3][i] + theta1 * r[4][i])))
    }
}

/// What the simulator needs of an adaptive integrator ([`Dopri5`],
/// [`crate::solve::dop853::Dop853`], [`crate::solve::rodas4::Rodas4`]): steps that end where it says, and dense
/// output inside the last one.
pub trait Adaptive<const N: usize> {
    /// The method's name in messages (`dopri5`, `dop853`, `rodas4`).
    const NAME: &'static str;

    /// The current time.
    fn t(&self) -> f64;

    /// The current state.
    fn x(&self) -> &[f64; N];

    /// One accepted step ending at or before `t_stop` (on it when within 1% of
    /// a step).
    fn step<F: Rhs<N>>(&mut self, f: &mut F, t_stop: f64) -> Result<(), StepError<N>>;

    /// Readies the dense output of the last accepted step, with that step's
    /// right-hand side (for a method whose interpolant needs evaluations of
    /// its own, taken only for steps that are sampled); a no-op by default.
    #[inline]
    fn prepare_dense<F: Rhs<N>>(&mut self, _f: &mut F) {}

    /// Component `i` of the dense output at `t` inside the last accepted step
    /// (after [`Self::prepare_dense`]), exactly the state at its end.
    fn dense_component(&self, t: f64, i: usize) -> f64;

    /// Called after a step that ended on a jump of the right-hand side in
    /// time, before the next step: whatever the method keeps of `f` at the
    /// current point is re-evaluated from the right.
    fn restart<F: Rhs<N>>(&mut self, f: &mut F);

    /// The work done so far.
    fn stats(&self) -> Stats;

    /// Sets the shortest step the method may take (0 at the start: only the
    /// resolution of time limits it). A step that lands on `t_stop` may be
    /// shorter; any other step that would be is an error,
    /// [`StepError::StepSizeUnderflow`].
    fn set_min_step(&mut self, h: f64);

    /// [`Self::dense_component`] `i` at every time of `ts` (increasing, inside
    /// the last step) into `out`: the same values bit for bit, in a loop the
    /// compiler can vectorise.
    fn dense_batch(&self, ts: &[f64], i: usize, out: &mut [f64]);

    /// The dense output at `t`, every component.
    #[inline]
    fn dense(&self, t: f64) -> [f64; N] {
        std::array::from_fn(|i| self.dense_component(t, i))
    }
}

impl<const N: usize> Adaptive<N> for Dopri5<N> {
    const NAME: &'static str = "dopri5";

    #[inline]
    fn t(&self) -> f64 {
        Dopri5::t(self)
    }

    #[inline]
    fn x(&self) -> &[f64; N] {
        Dopri5::x(self)
    }

    #[inline]
    fn step<F: Rhs<N>>(&mut self, f: &mut F, t_stop: f64) -> Result<(), StepError<N>> {
        Dopri5::step(self, f, t_stop)
    }

    #[inline(always)]
    fn dense_component(&self, t: f64, i: usize) -> f64 {
        Dopri5::dense_component(self, t, i)
    }

    fn restart<F: Rhs<N>>(&mut self, f: &mut F) {
        Dopri5::restart(self, f);
    }

    #[inline]
    fn dense_batch(&self, ts: &[f64], i: usize, out: &mut [f64]) {
        let (t_prev, inv_h) = (self.t_prev, self.inv_h_prev);
        let [r0, r1, r2, r3, r4] = self.rcont.map(|r| r[i]);
        for (o, &t) in out.iter_mut().zip(ts) {
            let theta = (t - t_prev) * inv_h;
            let theta1 = 1.0 - theta;
            *o = r0 + theta * (r1 + theta1 * (r2 + theta * (r3 + theta1 * r4)));
        }
        // Of increasing times inside the step only the last can be its end.
        end_exactly(ts, out, self.t, self.x[i]);
    }

    fn stats(&self) -> Stats {
        Dopri5::stats(self)
    }

    fn set_min_step(&mut self, h: f64) {
        self.min_step = h;
    }
}

/// The trial step from `t` with the proposed length `h` toward `t_stop`:
/// `(h, t_new, last)`, the step stretched or cut to end exactly on `t_stop`
/// (`last`) when it would reach within 1% of a step of it. A step too small for
/// the time resolution at `t` (or zero, or NaN), or one not `last` and shorter
/// than `min_step`, is an error.
#[inline(always)]
pub(crate) fn trial<const N: usize>(
    t: f64,
    h: f64,
    t_stop: f64,
    min_step: f64,
) -> Result<(f64, f64, bool), StepError<N>> {
    let last = t + 1.01 * h >= t_stop;
    let h = if last { t_stop - t } else { h };
    let resolution = (10.0 * f64::EPSILON * t.abs()).max(f64::MIN_POSITIVE);
    if h.is_nan() || h <= resolution {
        return Err(StepError::StepSizeUnderflow {
            t,
            h,
            min: resolution,
        });
    }
    if !last && h < min_step {
        return Err(StepError::StepSizeUnderflow {
            t,
            h,
            min: min_step,
        });
    }
    Ok((h, if last { t_stop } else { t + h }, last))
}

/// The last of `out` set to `x_end` when the last of `ts` is the step's end
/// `t_end`: dense output gives the end state exactly there.
#[inline]
pub(crate) fn end_exactly(ts: &[f64], out: &mut [f64], t_end: f64, x_end: f64) {
    let n = ts.len().min(out.len());
    if n > 0 && ts[n - 1] == t_end {
        out[n - 1] = x_end;
    }
}

/// Test problems shared by the integrators' unit tests.
#[cfg(test)]
pub(crate) mod test_problems {
    /// A damped oscillator, ω = 3, ζ = 0.2, from x = (1, 0).
    pub(crate) fn oscillator(_t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
        let (w, z) = (3.0_f64, 0.2_f64);
        dx[0] = x[1];
        dx[1] = -2.0 * z * w * x[1] - w * w * x[0];
    }

    /// Its exact position.
    pub(crate) fn exact(t: f64) -> f64 {
        let (w, z) = (3.0_f64, 0.2_f64);
        let wd = w * (1.0 - z * z).sqrt();
        (-z * w * t).exp() * ((wd * t).cos() + z * w / wd * (wd * t).sin())
    }
}

#[cfg(test)]
mod tests {
    use super::test_problems::{exact, oscillator};
    use super::*;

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
