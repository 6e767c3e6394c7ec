//! What every method on the lanes keeps of a run, apart from its state
//! (which lives in the lanes' arrays) and its method's own bookkeeping: the
//! job it came from, its loop (bounds, names), its tracking-error sink, and
//! how it starts, checks its state and ends, as the scalar runner does.

use super::kernel::{Numbers, State, STATE};
use super::v4::each;
use crate::analysis::metrics::TrackingMetrics;
use crate::scenario::Scenario;
use crate::sim::record::TrackingSink;
use crate::sim::runner::{ChannelSample, Divergence, Loop, RunStats, Sink};
use crate::sim::simulate::{channel_names, finished, ControllerResult};

/// One run waiting for a lane: its scenario, controller and numbers, and what
/// its method reads of it (`M`: the tolerances of an adaptive method, nothing
/// for a fixed-step one).
pub(crate) struct Job<'a, M> {
    /// Where its result goes.
    pub(crate) slot: usize,
    pub(crate) scenario: &'a Scenario,
    pub(crate) controller: usize,
    pub(crate) numbers: Numbers,
    pub(crate) method: M,
}

/// A run's result.
pub(crate) type Outcome = Result<ControllerResult<TrackingMetrics>, Divergence>;

/// A run on a lane, as every method keeps it.
pub(crate) struct TrackedRun<'a> {
    pub(crate) slot: usize,
    pub(crate) scenario: &'a Scenario,
    controller: usize,
    pub(crate) lp: Loop<'a>,
    sink: TrackingSink,
}

impl<'a> TrackedRun<'a> {
    /// The run of `job` at `t = 0`: its initial state, with the laws started,
    /// into `x0`; its first output sample taken (as the runner's
    /// `tracking_sample`).
    pub(crate) fn start<M>(job: &Job<'a, M>, x0: &mut [f64; STATE]) -> TrackedRun<'a> {
        let s = job.scenario;
        let lp = Loop::new(s, &s.controllers[job.controller]);
        let mut x = [0.0; STATE];
        x[0] = s.initial_position[0];
        x[1] = s.initial_velocity[0];
        let y0 = [x[0]];
        lp.start_laws(0.0, &y0, &mut x);
        *x0 = x;
        let mut run = TrackedRun {
            slot: job.slot,
            scenario: s,
            controller: job.controller,
            lp,
            sink: TrackingSink::new(s),
        };
        run.sample(0.0, &x);
        run
    }

    /// The controller's name.
    pub(crate) fn name(&self) -> &'a str {
        &self.scenario.controllers[self.controller].name
    }

    /// The divergence of a state `x` at `t` beyond its bounds or not finite.
    #[inline(always)]
    pub(crate) fn check(&self, t: f64, x: &[f64; STATE]) -> Result<(), Divergence> {
        if x.iter()
            .zip(&self.lp.bounds)
            .fold(true, |ok, (v, b)| ok & (v.abs() <= *b))
        {
            Ok(())
        } else {
            self.lp.check(t, x, self.name())
        }
    }

    /// The output sample at `(t, x)`: the tracking error `x1 − r(t)`.
    #[inline(always)]
    pub(crate) fn sample(&mut self, t: f64, x: &[f64; STATE]) {
        let r = self.scenario.references[0].value(t);
        let sample = ChannelSample {
            r,
            y: x[0],
            velocity: x[1],
            e: x[0] - r,
            ..ChannelSample::NAN
        };
        self.sink.sample(t, &[sample]);
    }

    /// Hands the tracking errors `e` at the times `t` to the sink.
    #[inline(always)]
    pub(crate) fn tracking_errors(&mut self, t: &[f64], e: &[f64]) {
        self.sink.tracking_errors(t, &[e]);
    }

    /// The result of the run that reached its end, with the `work` it did.
    pub(crate) fn finish(self, work: RunStats) -> Outcome {
        let names = channel_names(self.scenario);
        finished(
            self.scenario,
            self.controller,
            self.sink.finish(&names),
            None,
            work,
        )
    }
}

/// The time of output sample `k`, `per_output` steps of `dt` apart, as the
/// runner's (through `i64`: the same value below 2^53).
#[inline(always)]
pub(crate) fn sample_time(k: usize, per_output: usize, dt: f64) -> f64 {
    (k * per_output) as i64 as f64 * dt
}

/// Lane `l` of `x` as an array.
#[inline(always)]
pub(crate) fn lane(x: &State, l: usize) -> [f64; STATE] {
    each(|i| x[i].0[l])
}

/// Writes `v` into lane `l` of `x`.
#[inline(always)]
pub(crate) fn set_lane(x: &mut State, l: usize, v: &[f64; STATE]) {
    for i in 0..STATE {
        x[i].0[l] = v[i];
    }
}
