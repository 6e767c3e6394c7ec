//! Dormand–Prince 5(4) on four lanes in lockstep: each attempt computes the
//! seven stages of four runs at once ([`Kernel::evaluate`] on [`V4`]); each
//! run then keeps its own time, step, error controller, accepted and rejected
//! steps and samples, exactly as the scalar method
//! ([`crate::solve::dopri5`], whose tableau and constants this file shares)
//! and the runner's adaptive loop do for one run. A run that ends (or fails)
//! frees its lane for the next run waiting, so the lanes stay full.
//!
//! What a run gives does not depend on which runs share its lanes: each lane
//! is its own computation.

use super::kernel::{Kernel, Shape, State, STATE};
use super::tracked::{lane, sample_time, set_lane, Job, Outcome, TrackedRun};
use super::v4::{self, each, LANES, V4};
use super::{run_fastest, LaneLoop};
use crate::model::signal::Signal;
use crate::sim::runner::continuous::{budget_used, failed_step, min_step, step_budget};
use crate::sim::runner::RunStats;
use crate::solve::dopri5::{
    accepted_exponent, factor_of, retried_step_of, retry_exponent, Dopri5, A2, A3, A4, A5, A6, A7,
    C2, C3, C4, C5, D, E, LN_ERR_FLOOR,
};
use crate::solve::{end_exactly, Adaptive, StepError, Stepper, Tolerances, Trial};

/// Most output samples handed to the sink in one call (as the runner).
const BATCH: usize = 64;

/// A run on a lane: everything the scalar method and loop keep, but the
/// state (which lives in the lanes' arrays): its time, steps and counters in
/// a [`Stepper`] with no state of its own, as the scalar method's.
struct Lane<'a> {
    tracked: TrackedRun<'a>,
    stepper: Stepper<0>,
    ln_err_prev: f64,
    /// Whether the step under way has been rejected.
    rejected: bool,
    budget: u64,
    t_end: f64,
    dt: f64,
    per_output: usize,
    samples: usize,
    /// The next output sample.
    next: usize,
    /// The position's dense-output coefficients over the last step.
    rcont: [f64; 5],
    /// The attempt under way.
    trial: Trial,
}

impl<'a> Lane<'a> {
    /// A run starting at `t = 0`: its initial state, with the laws started,
    /// into `x0`; the first output sample taken.
    fn start(job: &Job<'a, Tolerances>, x0: &mut [f64; STATE]) -> Lane<'a> {
        let tracked = TrackedRun::start(job, x0);
        let s = job.scenario;
        let (dt, per_output) = (s.step, s.steps_per_output());
        let samples = s.output_samples();
        let time = (samples - 1) * per_output;
        // (The error norm is the lanes', with their tolerances.)
        let mut stepper = Stepper::new(0.0, [], job.method, s.step);
        stepper.min_step = min_step(s);
        // The first stage, evaluated when the lanes start the run.
        stepper.stats.evaluations = 1;
        Lane {
            tracked,
            stepper,
            ln_err_prev: LN_ERR_FLOOR,
            rejected: false,
            budget: step_budget(s),
            t_end: time as i64 as f64 * dt,
            dt,
            per_output,
            samples,
            next: 1,
            rcont: [x0[0], 0.0, 0.0, 0.0, 0.0],
            trial: Trial {
                h: 0.0,
                t_new: 0.0,
                last: false,
            },
        }
    }

    /// Hands the output samples inside the step just accepted (ending in
    /// `x_end`) to the sink, as the runner's `track_step`.
    #[inline(always)]
    fn track(&mut self, x_end: f64, (ts, es): &mut ([f64; BATCH], [f64; BATCH])) {
        let end = self.stepper.t;
        let reference = &self.tracked.scenario.references[0];
        // In locals, not read through `self` per sample (which the stores
        // into the batch could alias): the loops below then vectorise.
        let (t_prev, inv_h, r) = (self.stepper.t_prev, self.stepper.inv_h_prev, self.rcont);
        let (samples, mut next) = (self.samples, self.next);
        let (per_output, dt) = (self.per_output, self.dt);
        let time = |k: usize| sample_time(k, per_output, dt);
        let mut t_next = time(next);
        while next < samples && t_next <= end {
            let mut m = 0;
            while m < BATCH && next < samples && t_next <= end {
                ts[m] = t_next;
                m += 1;
                next += 1;
                t_next = time(next);
            }
            for (e, &t) in es[..m].iter_mut().zip(&ts[..m]) {
                let theta = (t - t_prev) * inv_h;
                *e = <Dopri5<STATE> as Adaptive<STATE>>::interpolate(&r, theta);
            }
            end_exactly(&ts[..m], &mut es[..m], end, x_end);
            match *reference {
                Signal::Constant { value } => es[..m].iter_mut().for_each(|e| *e -= value),
                _ => {
                    for (e, &t) in es[..m].iter_mut().zip(&ts[..m]) {
                        *e -= reference.value(t);
                    }
                }
            }
            self.tracked.tracking_errors(&ts[..m], &es[..m]);
        }
        self.next = next;
    }

    /// The result of the run that reached its end.
    fn finish(self) -> Outcome {
        let stats = self.stepper.stats;
        self.tracked.finish(RunStats {
            steps: stats.accepted,
            rejected: stats.rejected,
            evaluations: stats.evaluations,
            samples: self.next as u64,
        })
    }
}

/// `Σ_j a_j k_j` per entry, left to right, as [`crate::solve::weighted`].
#[inline(always)]
fn weighted<const S: usize>(a: &[f64; S], k: [&State; S], i: usize) -> V4 {
    let mut sum = a[0] * k[0][i];
    for j in 1..S {
        sum = sum + a[j] * k[j][i];
    }
    sum
}

/// A stage `f(t, x + h Σ a_j k_j)`, as [`crate::solve::explicit_stage`].
#[inline(always)]
fn stage<const S: usize>(
    kernel: &Kernel,
    shape: &Shape,
    t: V4,
    x: &State,
    h: V4,
    a: &[f64; S],
    k: [&State; S],
) -> State {
    let y: State = each(|i| x[i] + h * weighted(a, k, i));
    let mut dk = [V4::splat(0.0); STATE];
    kernel.evaluate(shape, t, &y, &mut dk);
    dk
}

/// One attempt of every lane: the new state, the last stage (the next step's
/// first), the position's dense coefficient `r4`, and the error norms.
struct Attempt {
    x_new: State,
    k7: State,
    r4: V4,
    err: V4,
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn attempt(
    kernel: &Kernel,
    shape: &Shape,
    tol: &[Tolerances; LANES],
    t: V4,
    h: V4,
    t_new: V4,
    x: &State,
    k1: &State,
) -> Attempt {
    let k2 = stage(kernel, shape, t + C2 * h, x, h, &A2, [k1]);
    let k3 = stage(kernel, shape, t + C3 * h, x, h, &A3, [k1, &k2]);
    let k4 = stage(kernel, shape, t + C4 * h, x, h, &A4, [k1, &k2, &k3]);
    let k5 = stage(kernel, shape, t + C5 * h, x, h, &A5, [k1, &k2, &k3, &k4]);
    let k6 = stage(kernel, shape, t_new, x, h, &A6, [k1, &k2, &k3, &k4, &k5]);
    let ks = [k1, &k3, &k4, &k5, &k6];
    let x_new: State = each(|i| x[i] + h * weighted(&A7, ks, i));
    let mut k7 = [V4::splat(0.0); STATE];
    kernel.evaluate(shape, t_new, &x_new, &mut k7);
    let ks = [k1, &k3, &k4, &k5, &k6, &k7];
    let rtol = V4(each(|l| tol[l].rtol));
    let atol = V4(each(|l| tol[l].atol));
    // `Tolerances::rms`, per lane.
    let mut sum = V4::splat(0.0);
    for i in 0..STATE {
        let e = h * weighted(&E, ks, i);
        let sc = atol + rtol * x[i].abs().zip(x_new[i].abs(), f64::max);
        sum = sum + (e / sc) * (e / sc);
    }
    let err = (sum / STATE as f64).map(f64::sqrt);
    let r4 = h * weighted(&D, ks, 0);
    Attempt { x_new, k7, r4, err }
}

/// The step-size controller's functions of one attempt's errors, per lane.
struct Control {
    /// Whether the lane's step is rejected (`err > 1`).
    rejected: [bool; LANES],
    /// `ln err`.
    ln_err: V4,
    /// `e^a` of the lane's exponent: [`retry_exponent`] when rejected,
    /// [`accepted_exponent`] when accepted.
    exp_a: V4,
}

/// The lanes and the runs on them.
struct Lanes<'a, 'j> {
    /// The sample times and errors of one batch (kept, not zeroed per step).
    batch: ([f64; BATCH], [f64; BATCH]),
    kernel: Kernel,
    shape: Shape,
    runs: [Option<Lane<'a>>; LANES],
    tol: [Tolerances; LANES],
    x: State,
    /// The first stage of each lane's next step.
    f0: State,
    queue: std::slice::Iter<'j, Job<'a, Tolerances>>,
    out: Vec<(usize, Outcome)>,
}

impl<'a> Lanes<'a, '_> {
    /// Starts waiting runs on the free lanes, their first stages evaluated.
    fn refill(&mut self) {
        let mut started = [false; LANES];
        for (l, run) in self.runs.iter_mut().enumerate() {
            if run.is_some() {
                continue;
            }
            let Some(job) = self.queue.next() else {
                break;
            };
            let mut x0 = [0.0; STATE];
            *run = Some(Lane::start(job, &mut x0));
            self.kernel.set(l, &job.numbers);
            self.tol[l] = job.method;
            set_lane(&mut self.x, l, &x0);
            started[l] = true;
        }
        if started.iter().any(|&s| s) {
            let mut f = [V4::splat(0.0); STATE];
            self.kernel
                .evaluate(&self.shape, V4::splat(0.0), &self.x, &mut f);
            for l in (0..LANES).filter(|&l| started[l]) {
                set_lane(&mut self.f0, l, &lane(&f, l));
            }
        }
    }

    /// Ends the run on lane `l` with `outcome`, freeing the lane (its state
    /// zeroed: a free lane computes on zeros, never on what a failed run
    /// left).
    fn end(&mut self, l: usize, outcome: impl FnOnce(Lane<'a>) -> Outcome) {
        if let Some(run) = self.runs[l].take() {
            let slot = run.tracked.slot;
            self.out.push((slot, outcome(run)));
        }
        set_lane(&mut self.x, l, &[0.0; STATE]);
        set_lane(&mut self.f0, l, &[0.0; STATE]);
    }

    /// Each run's next trial step; a run whose step is too small ends.
    /// Returns whether a lane was freed.
    #[inline(always)]
    fn trials(&mut self) -> bool {
        let mut freed = false;
        for l in 0..LANES {
            let Some(run) = &mut self.runs[l] else {
                continue;
            };
            match run.stepper.trial(run.t_end) {
                Ok(t) => run.trial = t,
                Err(StepError::StepSizeUnderflow { t, h, min }) => {
                    let x = lane(&self.x, l);
                    self.end(l, |run| {
                        let name = run.tracked.name();
                        Err(match run.tracked.check(t, &x) {
                            Err(d) => d,
                            Ok(()) => {
                                failed_step(&run.tracked.lp, "dopri5", t, Some((h, min)), name)
                            }
                        })
                    });
                    freed = true;
                }
                Err(StepError::NonFinite { .. }) => unreachable!("a trial is finite"),
            }
        }
        freed
    }

    /// One attempt on every lane, and what each run makes of it.
    #[inline(always)]
    fn step(&mut self) {
        let (mut t, mut h, mut t_new) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for (l, run) in self.runs.iter().enumerate() {
            if let Some(run) = run {
                (t[l], h[l], t_new[l]) = (run.stepper.t, run.trial.h, run.trial.t_new);
            }
        }
        let a = attempt(
            &self.kernel,
            &self.shape,
            &self.tol,
            V4(t),
            V4(h),
            V4(t_new),
            &self.x,
            &self.f0,
        );
        let control = self.control(&a.err);
        for l in 0..LANES {
            if self.runs[l].is_some() {
                self.after(l, &a, &control);
            }
        }
    }

    /// The step-size controller's logarithm and exponential for the errors
    /// `err` of every lane at once ([`v4::ln`], [`v4::exp`]: within one ulp
    /// of the platform's `ln` and `exp` the scalar method calls): a rejected
    /// lane's retry exponent, an accepted lane's PI exponent. A free lane
    /// takes `err = 1`, off the functions' slow paths.
    #[inline(always)]
    fn control(&self, err: &V4) -> Control {
        let active: [bool; LANES] = each(|l| self.runs[l].is_some());
        let ln_err = v4::ln(V4(each(|l| if active[l] { err.0[l] } else { 1.0 })));
        let ln_prev: [f64; LANES] = each(|l| self.runs[l].as_ref().map_or(0.0, |r| r.ln_err_prev));
        let rejected: [bool; LANES] = each(|l| err.0[l] > 1.0);
        let exponent = V4(each(|l| {
            if rejected[l] {
                retry_exponent(ln_err.0[l])
            } else {
                accepted_exponent(ln_err.0[l], ln_prev[l])
            }
        }));
        Control {
            rejected,
            ln_err,
            exp_a: v4::exp(exponent),
        }
    }

    /// What the run on lane `l` makes of attempt `a`: accept or reject,
    /// check, sample, end.
    #[inline(always)]
    fn after(&mut self, l: usize, a: &Attempt, control: &Control) {
        let x = lane(&self.x, l);
        let x_new = lane(&a.x_new, l);
        let Some(run) = &mut self.runs[l] else {
            return;
        };
        run.stepper.stats.evaluations += 6;
        let (h, t_new, err) = (run.trial.h, run.trial.t_new, a.err.0[l]);
        if !err.is_finite() || x_new.iter().any(|v| !v.is_finite()) {
            self.end(l, |run| {
                Err(match run.tracked.check(t_new, &x_new) {
                    Err(d) => d,
                    Ok(()) => {
                        failed_step(&run.tracked.lp, "dopri5", t_new, None, run.tracked.name())
                    }
                })
            });
            return;
        }
        let (ln_err, exp_a) = (control.ln_err.0[l], control.exp_a.0[l]);
        if control.rejected[l] {
            run.stepper.reject(retried_step_of(h, exp_a));
            run.rejected = true;
            return;
        }
        let fac = factor_of(exp_a);
        run.ln_err_prev = ln_err.max(LN_ERR_FLOOR);
        let (k1, k7) = (self.f0[0].0[l], a.k7[0].0[l]);
        let dx = x_new[0] - x[0];
        let b = h * k1 - dx;
        run.rcont = [x[0], dx, b, dx - h * k7 - b, a.r4.0[l]];
        run.stepper.accept(run.trial, [], h / fac, run.rejected);
        run.rejected = false;
        set_lane(&mut self.x, l, &x_new);
        set_lane(&mut self.f0, l, &lane(&a.k7, l));
        let t = run.stepper.t;
        if let Err(d) = run.tracked.check(t, &x_new) {
            self.end(l, |_| Err(d));
            return;
        }
        let work = run.stepper.stats;
        if work.accepted + work.rejected >= run.budget {
            let steps = work.accepted + work.rejected;
            self.end(l, |run| {
                Err(budget_used(
                    &run.tracked.lp,
                    "dopri5",
                    t,
                    steps,
                    run.budget,
                    run.tracked.name(),
                ))
            });
            return;
        }
        run.track(x_new[0], &mut self.batch);
        if t >= run.t_end {
            self.end(l, Lane::finish);
        }
    }
}

/// Runs `jobs` (all of shape `shape`) on four lanes; returns each job's slot
/// with its outcome, in the order the runs end. The lanes' loop is
/// compiled for AVX2 when the processor has it ([`run_fastest`]).
pub(crate) fn run_lanes<'a>(shape: Shape, jobs: &[Job<'a, Tolerances>]) -> Vec<(usize, Outcome)> {
    let lanes = Lanes {
        batch: ([0.0; BATCH], [0.0; BATCH]),
        kernel: Kernel::default(),
        shape,
        runs: [None, None, None, None],
        tol: [Tolerances {
            rtol: 0.0,
            atol: 1.0,
        }; LANES],
        x: [V4::splat(0.0); STATE],
        f0: [V4::splat(0.0); STATE],
        queue: jobs.iter(),
        out: Vec::with_capacity(jobs.len()),
    };
    run_fastest(lanes)
}

impl LaneLoop for Lanes<'_, '_> {
    #[inline(always)]
    fn run_to_end(mut self) -> Vec<(usize, Outcome)> {
        loop {
            loop {
                self.refill();
                if !self.trials() || self.queue.len() == 0 {
                    break;
                }
            }
            if self.runs.iter().all(Option::is_none) {
                return self.out;
            }
            self.step();
        }
    }
}
