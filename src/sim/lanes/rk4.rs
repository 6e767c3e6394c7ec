//! Fixed-step RK4 on four lanes in lockstep: each step computes the four
//! stages of four runs at once ([`Kernel::evaluate`] on [`V4`]), with the
//! operations of the scalar step ([`crate::solve::rk4::rk4_step`]) in the
//! same order; each run keeps its own step count, step `dt` and samples, as
//! the runner's fixed-step loop does for one run: step `n` starts at `n · dt`
//! (computed, not accumulated), the state is checked after every step and
//! sampled every `steps_per_output` steps. A run that ends (or fails) frees
//! its lane for the next run waiting, so the lanes stay full.
//!
//! The signals the lanes run (constant, sine) have no jumps, so no step is
//! split as the scalar loop splits a step across a jump.
//!
//! What a run gives does not depend on which runs share its lanes: each lane
//! is its own computation.

use super::kernel::{Kernel, Shape, State, STATE};
use super::tracked::{lane, set_lane, Job, Outcome, TrackedRun};
use super::v4::{each, LANES, V4};
use super::{run_fastest, LaneLoop};
use crate::sim::runner::RunStats;
use crate::solve::rk4::Rk4;
use crate::solve::FixedStep;

/// A run on a lane: what the scalar loop keeps, but the state (which lives
/// in the lanes' arrays).
struct Lane<'a> {
    tracked: TrackedRun<'a>,
    dt: f64,
    per_output: usize,
    samples: usize,
    /// The steps taken.
    steps: usize,
    /// The output samples taken.
    taken: usize,
}

impl<'a> Lane<'a> {
    /// A run starting at `t = 0`: its initial state, with the laws started,
    /// into `x0`; the first output sample taken.
    fn start(job: &Job<'a, ()>, x0: &mut [f64; STATE]) -> Lane<'a> {
        let s = job.scenario;
        Lane {
            tracked: TrackedRun::start(job, x0),
            dt: s.step,
            per_output: s.steps_per_output(),
            samples: s.output_samples(),
            steps: 0,
            taken: 1,
        }
    }

    /// The result of the run that took its last sample.
    fn finish(self) -> Outcome {
        let steps = self.steps as u64;
        self.tracked.finish(RunStats {
            steps,
            rejected: 0,
            evaluations: Rk4::EVALUATIONS * steps,
            samples: self.taken as u64,
        })
    }
}

/// One RK4 step of every lane from `t` by `dt`, in place, as
/// [`crate::solve::rk4::rk4_step`]:
///
/// ```text
/// k1 = f(t, x)
/// k2 = f(t + dt/2, x + dt/2 k1)
/// k3 = f(t + dt/2, x + dt/2 k2)
/// k4 = f(t + dt,   x + dt k3)
/// x ← x + dt/6 (k1 + 2 k2 + 2 k3 + k4)
/// ```
#[inline(always)]
fn rk4_step(kernel: &Kernel, shape: &Shape, t: V4, dt: V4, x: &mut State) {
    let zero = [V4::splat(0.0); STATE];
    let (mut k1, mut k2, mut k3, mut k4) = (zero, zero, zero, zero);
    let h2 = 0.5 * dt;
    kernel.evaluate(shape, t, x, &mut k1);
    let tmp: State = each(|i| x[i] + h2 * k1[i]);
    kernel.evaluate(shape, t + h2, &tmp, &mut k2);
    let tmp: State = each(|i| x[i] + h2 * k2[i]);
    kernel.evaluate(shape, t + h2, &tmp, &mut k3);
    let tmp: State = each(|i| x[i] + dt * k3[i]);
    kernel.evaluate(shape, t + dt, &tmp, &mut k4);
    let h6 = dt / 6.0;
    for i in 0..STATE {
        x[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// The lanes and the runs on them.
struct Lanes<'a, 'j> {
    kernel: Kernel,
    shape: Shape,
    runs: [Option<Lane<'a>>; LANES],
    x: State,
    queue: std::slice::Iter<'j, Job<'a, ()>>,
    out: Vec<(usize, Outcome)>,
}

impl<'a> Lanes<'a, '_> {
    /// Starts waiting runs on the free lanes.
    fn refill(&mut self) {
        for l in 0..LANES {
            while self.runs[l].is_none() {
                let Some(job) = self.queue.next() else {
                    return;
                };
                let mut x0 = [0.0; STATE];
                let run = Lane::start(job, &mut x0);
                if run.taken >= run.samples {
                    // (No step to take: a run of one sample.)
                    self.out.push((run.tracked.slot, run.finish()));
                    continue;
                }
                self.kernel.set(l, &job.numbers);
                set_lane(&mut self.x, l, &x0);
                self.runs[l] = Some(run);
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
    }

    /// One step on every lane, and what each run makes of it.
    #[inline(always)]
    fn step(&mut self) {
        let (mut t, mut dt) = ([0.0; LANES], [0.0; LANES]);
        for (l, run) in self.runs.iter().enumerate() {
            if let Some(run) = run {
                (t[l], dt[l]) = (run.steps as f64 * run.dt, run.dt);
            }
        }
        rk4_step(&self.kernel, &self.shape, V4(t), V4(dt), &mut self.x);
        for l in 0..LANES {
            self.after(l);
        }
    }

    /// What the run on lane `l` makes of its step: check, sample, end.
    #[inline(always)]
    fn after(&mut self, l: usize) {
        let x = lane(&self.x, l);
        let Some(run) = &mut self.runs[l] else {
            return;
        };
        run.steps += 1;
        let t = run.steps as f64 * run.dt;
        if let Err(d) = run.tracked.check(t, &x) {
            self.end(l, |_| Err(d));
            return;
        }
        if run.steps % run.per_output != 0 {
            return;
        }
        run.tracked.sample(t, &x);
        run.taken += 1;
        if run.taken >= run.samples {
            self.end(l, Lane::finish);
        }
    }
}

/// Runs `jobs` (all of shape `shape`) on four lanes; returns each job's slot
/// with its outcome, in the order the runs end. The lanes' loop is compiled
/// for AVX2 when the processor has it ([`run_fastest`]).
pub(crate) fn run_lanes<'a>(shape: Shape, jobs: &[Job<'a, ()>]) -> Vec<(usize, Outcome)> {
    let lanes = Lanes {
        kernel: Kernel::default(),
        shape,
        runs: [None, None, None, None],
        x: [V4::splat(0.0); STATE],
        queue: jobs.iter(),
        out: Vec::with_capacity(jobs.len()),
    };
    run_fastest(lanes)
}

impl LaneLoop for Lanes<'_, '_> {
    #[inline(always)]
    fn run_to_end(mut self) -> Vec<(usize, Outcome)> {
        loop {
            self.refill();
            if self.runs.iter().all(Option::is_none) {
                return self.out;
            }
            self.step();
        }
    }
}
