//! Runs every controller of a scenario (in parallel when it pays) and collects the results in
//! the scenario's order (so the output does not depend on the thread count).

use crate::analysis::metrics::{ChannelMetrics, TrackingMetrics};
use crate::scenario::{ChannelParams, ControllerSpec, Scenario};
use crate::sim::finite::non_finite;
use crate::sim::record::{MetricsSink, Recording, TrackingSink};
use crate::sim::runner::{run_counted, Cause, ChannelSample, Divergence, RunStats, Sink};
use rayon::prelude::*;
use serde::Serialize;

/// Told how many more output samples the runs have produced (a progress bar's
/// `inc`); called from the runs' threads, every few thousand samples and at
/// the end of each run.
pub type Progress<'a> = &'a (dyn Fn(u64) + Sync);

/// Samples between two [`Progress`] calls.
const PROGRESS_EVERY: u64 = 4096;

/// `inner`, counting the samples it is given for a [`Progress`].
pub(crate) struct Counted<'s, 'p, S> {
    inner: &'s mut S,
    pending: u64,
    progress: Progress<'p>,
}

impl<'s, 'p, S: Sink> Counted<'s, 'p, S> {
    pub(crate) fn new(inner: &'s mut S, progress: Progress<'p>) -> Self {
        Counted {
            inner,
            pending: 0,
            progress,
        }
    }

    #[inline]
    fn tick(&mut self, n: u64) {
        self.pending += n;
        if self.pending >= PROGRESS_EVERY {
            (self.progress)(self.pending);
            self.pending = 0;
        }
    }
}

impl<S> Drop for Counted<'_, '_, S> {
    /// The samples not yet reported, when the run ends or fails.
    fn drop(&mut self) {
        if self.pending > 0 {
            (self.progress)(self.pending);
        }
    }
}

impl<S: Sink> Sink for Counted<'_, '_, S> {
    const TRACKING_ONLY: bool = S::TRACKING_ONLY;

    #[inline]
    fn sample(&mut self, t: f64, channels: &[ChannelSample]) {
        self.inner.sample(t, channels);
        self.tick(1);
    }

    #[inline]
    fn tracking_errors(&mut self, t: &[f64], e: &[&[f64]]) {
        self.inner.tracking_errors(t, e);
        self.tick(t.len() as u64);
    }
}

/// A [`Progress`] that ignores what it is told.
pub(crate) fn silent(_: u64) {}

/// The output samples all the controllers of `scenario` produce: the total of
/// what a [`Progress`] is told over a run that does not diverge.
pub fn total_samples(scenario: &Scenario) -> u64 {
    scenario.output_samples() as u64 * scenario.controllers.len() as u64
}

/// Whether to keep the time series.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keep {
    /// Record every output sample.
    TimeSeries,
    /// Compute the metrics on the fly and keep nothing else.
    MetricsOnly,
}

/// The outcome of one controller on a scenario, with every metric
/// ([`ChannelMetrics`]) or the tracking-error ones only ([`TrackingMetrics`]).
#[derive(Clone, Debug)]
pub struct ControllerResult<M = ChannelMetrics> {
    /// Controller name.
    pub name: String,
    /// Kind (`eso-smc`, `eso-pidsmc`).
    pub kind: &'static str,
    /// The parameters per channel.
    pub params: Vec<ChannelParams>,
    /// Metrics per channel.
    pub metrics: Vec<M>,
    /// The samples, unless the run was metrics-only.
    pub recording: Option<Recording>,
    /// The integrator's work.
    pub work: RunStats,
}

/// Channel names of the scenario's plant.
pub fn channel_names(scenario: &Scenario) -> Vec<String> {
    (0..scenario.plant.channels())
        .map(|c| scenario.plant.channel_name(c))
        .collect()
}

/// Runs controller `index` of `scenario`.
pub fn run_controller(
    scenario: &Scenario,
    index: usize,
    keep: Keep,
) -> Result<ControllerResult, Divergence> {
    run_controller_with(scenario, index, keep, &silent)
}

/// [`run_controller`], telling `progress` of the samples as they come.
pub fn run_controller_with(
    scenario: &Scenario,
    index: usize,
    keep: Keep,
    progress: Progress<'_>,
) -> Result<ControllerResult, Divergence> {
    let names = channel_names(scenario);
    let metrics = MetricsSink::new(scenario, index);
    let (metrics, recording, work) = match keep {
        Keep::MetricsOnly => {
            let mut sink = metrics;
            let work = run_counted(scenario, index, &mut Counted::new(&mut sink, progress))?;
            (sink, None, work)
        }
        Keep::TimeSeries => {
            let rec = Recording::with_capacity(names.len(), scenario.output_samples());
            let mut sink = (metrics, rec);
            let work = run_counted(scenario, index, &mut Counted::new(&mut sink, progress))?;
            (sink.0, Some(sink.1), work)
        }
    };
    finished(scenario, index, metrics.finish(&names), recording, work)
}

/// The result of controller `index` of `scenario` from its run that ended:
/// its `metrics`, all finite ([`finite`]), its `recording` if one was kept and
/// its `work`.
pub(crate) fn finished<M: Serialize>(
    scenario: &Scenario,
    index: usize,
    metrics: Vec<M>,
    recording: Option<Recording>,
    work: RunStats,
) -> Result<ControllerResult<M>, Divergence> {
    let spec = &scenario.controllers[index];
    finite(scenario, spec, &metrics)?;
    Ok(ControllerResult {
        name: spec.name.clone(),
        kind: spec.kind.as_str(),
        params: spec.params.clone(),
        metrics,
        recording,
        work,
    })
}

/// The metrics of a run that ended, per channel, all finite: the first that
/// is not is the error ([`Cause::NonFiniteResult`]). A law without an
/// observer has no estimation error: its `x3_rms_estimation_error` is NaN by
/// definition and passes.
fn finite<M: Serialize>(
    scenario: &Scenario,
    spec: &ControllerSpec,
    metrics: &[M],
) -> Result<(), Divergence> {
    for (ch, m) in metrics.iter().enumerate() {
        let observer = spec.channels.get(ch).is_none_or(|l| l.has_observer());
        let bad = non_finite(m)
            .into_iter()
            .find(|n| !(n.value.is_nan() && !observer && n.path == "x3_rms_estimation_error"));
        if let Some(n) = bad {
            return Err(Divergence {
                cause: Cause::NonFiniteResult,
                time: scenario.duration,
                controller: spec.name.clone(),
                channel: scenario.plant.channel_name(ch),
                state: n.path,
                value: n.value,
                bound: f64::NAN,
                basis: Box::default(),
            });
        }
    }
    Ok(())
}

/// Runs every controller of `scenario` ([`map_controllers`]: in parallel when it pays), in the scenario's order.
/// The first divergence, in the scenario's order, is returned as the error:
/// a state beyond its bound or not finite, an integrator's work bound, or a
/// metric that is not finite ([`Cause`]).
pub fn run_all(scenario: &Scenario, keep: Keep) -> Result<Vec<ControllerResult>, Divergence> {
    run_all_with(scenario, keep, &silent)
}

/// [`run_all`], telling `progress` of the samples as they come (in all, over a
/// run that does not diverge, [`total_samples`]).
pub fn run_all_with(
    scenario: &Scenario,
    keep: Keep,
    progress: Progress<'_>,
) -> Result<Vec<ControllerResult>, Divergence> {
    each_controller(scenario, |i| {
        run_controller_with(scenario, i, keep, progress)
    })
}

/// `run` for every controller of `scenario` ([`map_controllers`]), collected in
/// the scenario's order; the first divergence in that order is the error.
fn each_controller<M: Send>(
    scenario: &Scenario,
    run: impl Fn(usize) -> Result<ControllerResult<M>, Divergence> + Sync + Send,
) -> Result<Vec<ControllerResult<M>>, Divergence> {
    map_controllers(scenario, run).into_iter().collect()
}

/// Integration steps (`T / dt`, all controllers together) from which the
/// controllers of one scenario run in parallel (chosen): below it, starting
/// the thread pool (about 0.5 ms of wall time on two cores, `bench/startup.sh`)
/// costs more than the runs gain from it.
pub const PARALLEL_MIN_STEPS: u64 = 50_000;

/// Whether [`map_controllers`] runs `scenario`'s controllers in parallel: more
/// than one, and at least [`PARALLEL_MIN_STEPS`] steps among them. The command
/// line starts its thread pool for `esosmc run` only then.
pub fn runs_in_parallel(scenario: &Scenario) -> bool {
    let n = scenario.controllers.len() as u64;
    n > 1 && (scenario.steps() as u64).saturating_mul(n) >= PARALLEL_MIN_STEPS
}

/// `run(i)` for every controller `i` of `scenario`, in the scenario's order:
/// in parallel when [`runs_in_parallel`], else one after the other on the
/// calling thread (the results are the same either way: the runs share
/// nothing).
pub fn map_controllers<T: Send>(
    scenario: &Scenario,
    run: impl Fn(usize) -> T + Sync + Send,
) -> Vec<T> {
    let n = scenario.controllers.len();
    if runs_in_parallel(scenario) {
        (0..n).into_par_iter().map(run).collect()
    } else {
        (0..n).map(run).collect()
    }
}

/// Runs controller `index` of `scenario` computing the tracking-error metrics
/// only: in continuous mode the law and the plant are not evaluated at the
/// output samples ([`TrackingSink`]). Equal, bit for bit, to the same fields of
/// [`run_controller`]'s metrics.
pub fn run_controller_tracking(
    scenario: &Scenario,
    index: usize,
) -> Result<ControllerResult<TrackingMetrics>, Divergence> {
    run_controller_tracking_with(scenario, index, &silent)
}

/// [`run_controller_tracking`], telling `progress` of the samples as they come.
pub fn run_controller_tracking_with(
    scenario: &Scenario,
    index: usize,
    progress: Progress<'_>,
) -> Result<ControllerResult<TrackingMetrics>, Divergence> {
    let names = channel_names(scenario);
    let mut sink = TrackingSink::new(scenario);
    let work = run_counted(scenario, index, &mut Counted::new(&mut sink, progress))?;
    finished(scenario, index, sink.finish(&names), None, work)
}

/// [`run_all`] with the tracking-error metrics only ([`run_controller_tracking`]).
pub fn run_all_tracking(
    scenario: &Scenario,
) -> Result<Vec<ControllerResult<TrackingMetrics>>, Divergence> {
    run_all_tracking_with(scenario, &silent)
}

/// [`run_all_tracking`], telling `progress` of the samples as they come.
pub fn run_all_tracking_with(
    scenario: &Scenario,
    progress: Progress<'_>,
) -> Result<Vec<ControllerResult<TrackingMetrics>>, Divergence> {
    each_controller(scenario, |i| {
        run_controller_tracking_with(scenario, i, progress)
    })
}
