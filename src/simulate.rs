//! Runs every controller of a scenario, in parallel, and collects the results in
//! the scenario's order (so the output does not depend on the thread count).

use crate::metrics::{ChannelMetrics, TrackingMetrics};
use crate::record::{MetricsSink, Recording, TrackingSink};
use crate::runner::{run_counted, Divergence, RunStats};
use crate::scenario::{ChannelParams, Scenario};
use rayon::prelude::*;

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
    let spec = &scenario.controllers[index];
    let names = channel_names(scenario);
    let metrics = MetricsSink::new(spec);
    let (metrics, recording, work) = match keep {
        Keep::MetricsOnly => {
            let mut sink = metrics;
            let work = run_counted(scenario, index, &mut sink)?;
            (sink, None, work)
        }
        Keep::TimeSeries => {
            let rec = Recording::with_capacity(names.len(), scenario.output_samples());
            let mut sink = (metrics, rec);
            let work = run_counted(scenario, index, &mut sink)?;
            (sink.0, Some(sink.1), work)
        }
    };
    Ok(ControllerResult {
        name: spec.name.clone(),
        kind: spec.kind.as_str(),
        params: spec.params.clone(),
        metrics: metrics.finish(&names),
        recording,
        work,
    })
}

/// Runs every controller of `scenario` (in parallel), in the scenario's order.
/// The first divergence, in the scenario's order, is returned as the error.
pub fn run_all(scenario: &Scenario, keep: Keep) -> Result<Vec<ControllerResult>, Divergence> {
    each_controller(scenario, |i| run_controller(scenario, i, keep))
}

/// `run` for every controller of `scenario`, in parallel, collected in the
/// scenario's order; the first divergence in that order is the error.
fn each_controller<M: Send>(
    scenario: &Scenario,
    run: impl Fn(usize) -> Result<ControllerResult<M>, Divergence> + Sync + Send,
) -> Result<Vec<ControllerResult<M>>, Divergence> {
    (0..scenario.controllers.len())
        .into_par_iter()
        .map(run)
        .collect::<Vec<_>>()
        .into_iter()
        .collect()
}

/// Runs controller `index` of `scenario` computing the tracking-error metrics
/// only: in continuous mode the law and the plant are not evaluated at the
/// output samples ([`TrackingSink`]). Equal, bit for bit, to the same fields of
/// [`run_controller`]'s metrics.
pub fn run_controller_tracking(
    scenario: &Scenario,
    index: usize,
) -> Result<ControllerResult<TrackingMetrics>, Divergence> {
    let spec = &scenario.controllers[index];
    let names = channel_names(scenario);
    let mut sink = TrackingSink::new(names.len());
    let work = run_counted(scenario, index, &mut sink)?;
    Ok(ControllerResult {
        name: spec.name.clone(),
        kind: spec.kind.as_str(),
        params: spec.params.clone(),
        metrics: sink.finish(&names),
        recording: None,
        work,
    })
}

/// [`run_all`] with the tracking-error metrics only ([`run_controller_tracking`]).
pub fn run_all_tracking(
    scenario: &Scenario,
) -> Result<Vec<ControllerResult<TrackingMetrics>>, Divergence> {
    each_controller(scenario, |i| run_controller_tracking(scenario, i))
}
