//! The integrators of `x' = f(t, x)` on fixed-size state arrays, and what they
//! share: the right-hand side ([`Rhs`]), the two kinds of method ([`FixedStep`]
//! and [`Adaptive`]), tolerances, work counters, step errors, the step-size
//! bookkeeping of the adaptive methods ([`Stepper`]), and [`Method`], the one
//! list of methods a scenario file may name.
//!
//! One file per method: fixed-step RK4 ([`rk4`]), Dormand–Prince 5(4)
//! ([`dopri5`]), Dormand–Prince 8(5,3) ([`dop853`]), RODAS4 for stiff loops
//! ([`rodas4`]), and the two adaptive 5(4)/4(3) methods switching on stiffness
//! ([`auto`]). A new method is one new file implementing [`FixedStep`] or
//! [`Adaptive`] plus one variant of [`Method`] (with its arm in
//! [`Method::integrate`] and its entry in [`Method::all`]).
//!
//! Written here rather than taken from a crate: each method is a page of
//! coefficients; the closed loop needs it on fixed-size stack arrays with no
//! allocation in a step; and the simulator must decide exactly where steps end
//! — on every known discontinuity of the signals, where the derivative is
//! re-evaluated from the right — and sample the solution at exact output
//! times, which general-purpose ODE crates hide behind their own stepping.

pub mod auto;
pub mod dop853;
pub mod dopri5;
pub mod rk4;
pub mod rodas4;

use std::fmt;

/// The right-hand side of `x' = f(t, x)` on a fixed-size state: `eval(t, x,
/// dx)` writes the derivative into `dx`.
///
/// Every closure `FnMut(f64, &[f64; N], &mut [f64; N])` is one. A type of its
/// own whose `eval` is `#[inline(always)]` is inlined into each stage of the
/// step functions ([`rk4::rk4_step`], [`Adaptive::step`]), which a closure
/// with a large body may not be.
pub trait Rhs<const N: usize> {
    /// Writes `f(t, x)` into `dx`.
    fn eval(&mut self, t: f64, x: &[f64; N], dx: &mut [f64; N]);
}

impl<const N: usize, F: FnMut(f64, &[f64; N], &mut [f64; N])> Rhs<N> for F {
    #[inline(always)]
    fn eval(&mut self, t: f64, x: &[f64; N], dx: &mut [f64; N]) {
        self(t, x, dx)
    }
}

/// Error tolerances: a step is accepted when every component's local error is
/// about `atol + rtol |x_i|` or less (in the RMS sense).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
}

impl Tolerances {
    /// The error scale of one component over a step from `x` to `x_new`:
    /// `sc = atol + rtol · max(|x|, |x_new|)`.
    #[inline(always)]
    pub fn scale(&self, x: f64, x_new: f64) -> f64 {
        self.atol + self.rtol * x.abs().max(x_new.abs())
    }

    /// The RMS norm of a local error estimate `e` over a step from `x` to
    /// `x_new`: `‖e / sc‖_rms = sqrt(Σ (e_i / sc_i)² / N)`.
    #[inline(always)]
    pub fn rms<const N: usize>(&self, e: &[f64; N], x: &[f64; N], x_new: &[f64; N]) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            let sc = self.scale(x[i], x_new[i]);
            sum += (e[i] / sc) * (e[i] / sc);
        }
        (sum / N as f64).sqrt()
    }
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
    /// ([`Stepper::min_step`]) or below what the time resolution allows.
    StepSizeUnderflow {
        /// Time reached.
        t: f64,
        /// The step size that was too small.
        h: f64,
        /// The minimum it fell below.
        min: f64,
    },
}

/// A fixed-step method: `step` advances `x` from `t` to `t + dt` in place,
/// with [`Self::EVALUATIONS`] evaluations of `f`.
pub trait FixedStep {
    /// The method's name in scenario files and messages.
    const NAME: &'static str;
    /// Right-hand-side evaluations per step.
    const EVALUATIONS: u64;

    /// One step of `x' = f(t, x)` from `t` to `t + dt`, in place.
    fn step<const N: usize, F: Rhs<N>>(f: &mut F, t: f64, dt: f64, x: &mut [f64; N]);
}

/// What the simulator needs of an adaptive integrator
/// ([`dopri5::Dopri5`], [`dop853::Dop853`], [`rodas4::Rodas4`],
/// [`auto::Auto`]): steps that
/// end where it says, and dense output inside the last one.
///
/// A method keeps its point, step size and counters in a [`Stepper`]
/// ([`Self::stepper`]); the accessors and the dense output over the last step
/// are provided from it and from the method's interpolant
/// ([`Self::dense_coefficients`], [`Self::interpolate`]).
pub trait Adaptive<const N: usize>: Sized {
    /// The method's name in scenario files and messages (`dopri5`, `dop853`,
    /// `rodas4`, `auto`).
    const NAME: &'static str;

    /// The dense-output coefficients of one component over the last step.
    type Dense: Copy;

    /// Starts from `stepper`: its point, tolerances, first trial step `h > 0`
    /// and shortest step ([`Stepper::min_step`]). With `time_dependent =
    /// false` the caller promises that `f` does not depend on `t` (a method
    /// may then skip evaluations for `∂f/∂t`).
    fn start<F: Rhs<N>>(f: &mut F, stepper: Stepper<N>, time_dependent: bool) -> Self;

    /// The point, step size and counters of the integration.
    fn stepper(&self) -> &Stepper<N>;

    /// One accepted step ending at or before `t_stop` (on it when within 1% of
    /// a step), retrying with smaller steps until the error estimate passes.
    fn step<F: Rhs<N>>(&mut self, f: &mut F, t_stop: f64) -> Result<(), StepError<N>>;

    /// Readies the dense output of the last accepted step, with that step's
    /// right-hand side (for a method whose interpolant needs evaluations of
    /// its own, taken only for steps that are sampled); a no-op by default.
    #[inline]
    fn prepare_dense<F: Rhs<N>>(&mut self, _f: &mut F) {}

    /// Called after a step that ended on a jump of the right-hand side in
    /// time, before the next step: whatever the method keeps of `f` at the
    /// current point is re-evaluated from the right.
    fn restart<F: Rhs<N>>(&mut self, f: &mut F);

    /// The coefficients of component `i` of the dense output over the last
    /// accepted step (after [`Self::prepare_dense`]).
    fn dense_coefficients(&self, i: usize) -> Self::Dense;

    /// The interpolant at `θ = (t - t_prev) / h` inside the last step, from the
    /// coefficients of one component.
    fn interpolate(c: &Self::Dense, theta: f64) -> f64;

    /// The current time.
    #[inline]
    fn t(&self) -> f64 {
        self.stepper().t
    }

    /// The current state.
    #[inline]
    fn x(&self) -> &[f64; N] {
        &self.stepper().x
    }

    /// The work done so far.
    #[inline]
    fn stats(&self) -> Stats {
        self.stepper().stats
    }

    /// Component `i` of the dense output at `t` inside the last accepted step
    /// (after [`Self::prepare_dense`]), exactly the state at its end.
    #[inline(always)]
    fn dense_component(&self, t: f64, i: usize) -> f64 {
        let s = self.stepper();
        if t == s.t {
            return s.x[i];
        }
        let theta = (t - s.t_prev) * s.inv_h_prev;
        Self::interpolate(&self.dense_coefficients(i), theta)
    }

    /// [`Self::dense_component`] `i` at every time of `ts` (increasing, inside
    /// the last step) into `out`: the same values bit for bit, in a loop the
    /// compiler can vectorise.
    #[inline]
    fn dense_batch(&self, ts: &[f64], i: usize, out: &mut [f64]) {
        let s = self.stepper();
        let (t_prev, inv_h) = (s.t_prev, s.inv_h_prev);
        let c = self.dense_coefficients(i);
        for (o, &t) in out.iter_mut().zip(ts) {
            *o = Self::interpolate(&c, (t - t_prev) * inv_h);
        }
        // Of increasing times inside the step only the last can be its end.
        end_exactly(ts, out, s.t, s.x[i]);
    }

    /// The dense output at `t`, every component.
    #[inline]
    fn dense(&self, t: f64) -> [f64; N] {
        std::array::from_fn(|i| self.dense_component(t, i))
    }
}

/// What every adaptive integration carries: its tolerances, the current point,
/// the next trial step, the shortest step allowed, the span of the last
/// accepted step (for dense output) and the work counters.
#[derive(Clone, Debug)]
pub struct Stepper<const N: usize> {
    /// The error tolerances.
    pub tol: Tolerances,
    /// The current time.
    pub t: f64,
    /// The current state.
    pub x: [f64; N],
    /// The next trial step.
    pub h: f64,
    /// The shortest step allowed (0 from [`Stepper::new`]: only the
    /// resolution of time limits it). A step that lands on `t_stop` may be
    /// shorter; any other step that would be is an error,
    /// [`StepError::StepSizeUnderflow`].
    pub min_step: f64,
    /// Start of the last accepted step.
    pub t_prev: f64,
    /// `1 / h` of the last accepted step (0 before the first).
    pub inv_h_prev: f64,
    /// The work done so far.
    pub stats: Stats,
}

/// A trial step: its length, its end, and whether it was stretched or cut to
/// end on `t_stop`.
#[derive(Clone, Copy, Debug)]
pub struct Trial {
    /// The step's length.
    pub h: f64,
    /// The step's end time.
    pub t_new: f64,
    /// Whether the step ends exactly on `t_stop`.
    pub last: bool,
}

impl<const N: usize> Stepper<N> {
    /// At `(t0, x0)` with the first trial step `h0`, no shortest step and no
    /// work done.
    pub fn new(t0: f64, x0: [f64; N], tol: Tolerances, h0: f64) -> Self {
        Stepper {
            tol,
            t: t0,
            x: x0,
            h: h0,
            min_step: 0.0,
            t_prev: t0,
            inv_h_prev: 0.0,
            stats: Stats::default(),
        }
    }

    /// The next trial step toward `t_stop`, by [`trial`].
    #[inline(always)]
    pub fn trial(&self, t_stop: f64) -> Result<Trial, StepError<N>> {
        trial(self.t, self.h, t_stop, self.min_step)
    }

    /// Accepts the trial step `step` (taken from the current point) to
    /// `x_new`, the controller proposing `h_next` for the next one: never
    /// longer than this one right after a rejection, and a step stretched or
    /// cut to land on `t_stop`, which says little about the next one, keeps
    /// the proposal for the full step.
    #[inline(always)]
    pub fn accept(&mut self, step: Trial, x_new: [f64; N], mut h_next: f64, rejected: bool) {
        if rejected {
            h_next = h_next.min(step.h);
        }
        self.t_prev = self.t;
        self.inv_h_prev = 1.0 / step.h;
        self.t = step.t_new;
        self.x = x_new;
        self.h = if step.last {
            h_next.max(self.h)
        } else {
            h_next
        };
        self.stats.accepted += 1;
    }

    /// Rejects a trial step; the next trial is `h`.
    #[inline(always)]
    pub fn reject(&mut self, h: f64) {
        self.h = h;
        self.stats.rejected += 1;
    }

    /// Re-evaluates `f` at the current point into `k` (the first stage of a
    /// method whose last stage is the next step's first, after a jump).
    pub fn evaluate_here<F: Rhs<N>>(&mut self, f: &mut F, k: &mut [f64; N]) {
        f.eval(self.t, &self.x, k);
        self.stats.evaluations += 1;
    }
}

/// The trial step from `t` with the proposed length `h` toward `t_stop`, the
/// step stretched or cut to end exactly on `t_stop` (`last`) when it would
/// reach within 1% of a step of it. A step too small for the time resolution
/// at `t` (or zero, or NaN), or one not `last` and shorter than `min_step`, is
/// an error.
#[inline(always)]
pub fn trial<const N: usize>(
    t: f64,
    h: f64,
    t_stop: f64,
    min_step: f64,
) -> Result<Trial, StepError<N>> {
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
    Ok(Trial {
        h,
        t_new: if last { t_stop } else { t + h },
        last,
    })
}

/// The error of a trial step that produced a non-finite error estimate `err`
/// or state `x_new` at `t_new`. (A non-finite state can come with a finite
/// estimate: an overflowed component scales its own error to zero.)
#[inline(always)]
pub fn check_finite<const N: usize>(
    err: f64,
    t_new: f64,
    x_new: &[f64; N],
) -> Result<(), StepError<N>> {
    if !err.is_finite() || x_new.iter().any(|v| !v.is_finite()) {
        return Err(StepError::NonFinite {
            t: t_new,
            x: *x_new,
        });
    }
    Ok(())
}

/// The last of `out` set to `x_end` when the last of `ts` is the step's end
/// `t_end`: dense output gives the end state exactly there.
#[inline]
pub fn end_exactly(ts: &[f64], out: &mut [f64], t_end: f64, x_end: f64) {
    let n = ts.len().min(out.len());
    if n > 0 && ts[n - 1] == t_end {
        out[n - 1] = x_end;
    }
}

/// Component `i` of the weighted sum of stages `Σ_j a_j k_j`, summed left to
/// right (`a_1 k_1 + a_2 k_2 + …`, as the tableaus are written).
#[inline(always)]
pub fn weighted<const N: usize, const S: usize>(a: &[f64; S], k: &[&[f64; N]; S], i: usize) -> f64 {
    let mut sum = a[0] * k[0][i];
    for j in 1..S {
        sum += a[j] * k[j][i];
    }
    sum
}

/// The stage of an explicit Runge–Kutta method: `f(t, x + h Σ_j a_j k_j)`.
#[inline(always)]
pub fn explicit_stage<F: Rhs<N>, const N: usize, const S: usize>(
    f: &mut F,
    t: f64,
    x: &[f64; N],
    h: f64,
    a: &[f64; S],
    k: [&[f64; N]; S],
) -> [f64; N] {
    let y: [f64; N] = std::array::from_fn(|i| x[i] + h * weighted(a, &k, i));
    let mut dk = [0.0; N];
    f.eval(t, &y, &mut dk);
    dk
}

/// A method of integrating the loop (`simulation.integrator` in a scenario
/// file), with its settings: the one list of methods.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Fixed-step classical RK4 at `step_s` (the default).
    Rk4,
    /// Adaptive Dormand–Prince 5(4) with these tolerances; `step_s` is the
    /// first trial step.
    Dopri5(Tolerances),
    /// Adaptive Dormand–Prince 8(5,3) (DOP853, for tight tolerances) with
    /// these tolerances; `step_s` is the first trial step.
    Dop853(Tolerances),
    /// Adaptive RODAS4 (L-stable Rosenbrock, order 4(3), for stiff loops) with
    /// these tolerances; `step_s` is the first trial step.
    Rodas4(Tolerances),
    /// Dormand–Prince 5(4) switching to RODAS4 when the loop turns stiff
    /// ([`auto`]) with these tolerances; `step_s` is the first trial step.
    Auto(Tolerances),
}

/// What a caller does with a method of each kind: [`Method::integrate`] calls
/// [`Self::fixed`] or [`Self::adaptive`] with the method's type.
pub trait Integration<const N: usize> {
    /// What the integration gives.
    type Output;

    /// Integrates with the fixed-step method `M`.
    fn fixed<M: FixedStep>(self) -> Self::Output;

    /// Integrates with the adaptive method `A` at the tolerances `tol`.
    fn adaptive<A: Adaptive<N>>(self, tol: Tolerances) -> Self::Output;
}

impl Method {
    /// Every method, the adaptive ones with the tolerances `tol`, in the order
    /// messages list them (the default first).
    pub fn all(tol: Tolerances) -> [Method; 5] {
        [
            Method::Rk4,
            Method::Dopri5(tol),
            Method::Dop853(tol),
            Method::Rodas4(tol),
            Method::Auto(tol),
        ]
    }

    /// Runs `integration` with this method's type: the one place a method is
    /// mapped to its code.
    #[inline]
    pub fn integrate<const N: usize, I: Integration<N>>(self, integration: I) -> I::Output {
        match self {
            Method::Rk4 => integration.fixed::<rk4::Rk4>(),
            Method::Dopri5(tol) => integration.adaptive::<dopri5::Dopri5<N>>(tol),
            Method::Dop853(tol) => integration.adaptive::<dop853::Dop853<N>>(tol),
            Method::Rodas4(tol) => integration.adaptive::<rodas4::Rodas4<N>>(tol),
            Method::Auto(tol) => integration.adaptive::<auto::Auto<N>>(tol),
        }
    }

    /// The method's name in scenario files (`rk4`, `dopri5`, `dop853`,
    /// `rodas4`, `auto`), as its type declares it.
    pub fn name(self) -> &'static str {
        /// Asks a method's type for its name.
        struct Name;
        impl Integration<1> for Name {
            type Output = &'static str;
            fn fixed<M: FixedStep>(self) -> &'static str {
                M::NAME
            }
            fn adaptive<A: Adaptive<1>>(self, _tol: Tolerances) -> &'static str {
                A::NAME
            }
        }
        self.integrate(Name)
    }

    /// The tolerances of an adaptive method; `None` for a fixed-step one.
    pub fn tolerances(self) -> Option<Tolerances> {
        /// Asks a method's type whether it is adaptive.
        struct Tol;
        impl Integration<1> for Tol {
            type Output = Option<Tolerances>;
            fn fixed<M: FixedStep>(self) -> Option<Tolerances> {
                None
            }
            fn adaptive<A: Adaptive<1>>(self, tol: Tolerances) -> Option<Tolerances> {
                Some(tol)
            }
        }
        self.integrate(Tol)
    }

    /// The method named `name` in a scenario file, an adaptive one with the
    /// tolerances `tol`; `None` for a name no method has.
    pub fn named(name: &str, tol: Tolerances) -> Option<Method> {
        Method::all(tol).into_iter().find(|m| m.name() == name)
    }

    /// The names of all methods, as a message lists the choices:
    /// `` `rk4`, `dopri5`, `dop853`, `rodas4` or `auto` ``.
    pub fn choices() -> impl fmt::Display {
        /// The list, formatted when shown.
        struct Choices;
        impl fmt::Display for Choices {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                let tol = Tolerances {
                    rtol: 0.0,
                    atol: 0.0,
                };
                let all = Method::all(tol);
                for (i, m) in all.iter().enumerate() {
                    let sep = match i {
                        0 => "",
                        _ if i + 1 == all.len() => " or ",
                        _ => ", ",
                    };
                    write!(f, "{sep}`{}`", m.name())?;
                }
                Ok(())
            }
        }
        Choices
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
    use super::*;

    const TOL: Tolerances = Tolerances {
        rtol: 1e-6,
        atol: 1e-9,
    };

    #[test]
    fn every_method_is_listed_once_by_name() {
        let all = Method::all(TOL);
        // Every variant is in the list (the match fails to compile when a
        // variant is added, the assertion when it is not listed).
        for m in all {
            let index = match m {
                Method::Rk4 => 0,
                Method::Dopri5(_) => 1,
                Method::Dop853(_) => 2,
                Method::Rodas4(_) => 3,
                Method::Auto(_) => 4,
            };
            assert_eq!(all[index], m);
            assert_eq!(Method::named(m.name(), TOL), Some(m));
        }
        let names: Vec<_> = all.iter().map(|m| m.name()).collect();
        assert_eq!(names, ["rk4", "dopri5", "dop853", "rodas4", "auto"]);
        assert_eq!(Method::named("euler", TOL), None);
        assert_eq!(
            Method::choices().to_string(),
            "`rk4`, `dopri5`, `dop853`, `rodas4` or `auto`"
        );
    }

    #[test]
    fn only_the_adaptive_methods_have_tolerances() {
        assert_eq!(Method::Rk4.tolerances(), None);
        assert_eq!(Method::Dop853(TOL).tolerances(), Some(TOL));
    }

    #[test]
    fn a_trial_step_lands_on_the_stop_within_one_percent() {
        let t = trial::<1>(0.0, 0.995, 1.0, 0.0).unwrap();
        assert!(t.last && t.h == 1.0 && t.t_new == 1.0);
        let t = trial::<1>(0.0, 0.5, 1.0, 0.0).unwrap();
        assert!(!t.last && t.h == 0.5 && t.t_new == 0.5);
        assert!(matches!(
            trial::<1>(0.0, 0.1, 1.0, 0.2),
            Err(StepError::StepSizeUnderflow { min, .. }) if min == 0.2
        ));
    }

    #[test]
    fn weighted_sums_left_to_right() {
        let (k1, k2, k3) = ([1.0], [1e16], [-1e16]);
        // (1 + 1e16) - 1e16 = 0 in f64; 1 + (1e16 - 1e16) would be 1.
        assert_eq!(weighted(&[1.0, 1.0, 1.0], &[&k1, &k2, &k3], 0), 0.0);
    }
}
