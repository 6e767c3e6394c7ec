//! Lockstep lanes: runs of the continuous-mode loop integrated four at a time,
//! one per `f64` lane ([`v4`]), for the studies that make many runs of one
//! scenario (Monte Carlo, and sweeps without `--full`).
//!
//! The lanes run the loops they support ([`supports`]: the second-order
//! plant under an ESO-based sliding-mode law, constant or sine signals,
//! continuous mode, Dormand–Prince 5(4), tracking metrics); any other run
//! takes the scalar path ([`crate::sim::simulate::run_controller_tracking`]).
//! A lane computes what the scalar run computes, operation for operation,
//! but for the sine and cosine (within one ulp, [`v4`]): its metrics agree
//! with the scalar run's to within 1e-12 (relative), tested on case 2 under
//! uncertainty, and do not depend on which runs share its lanes, on the
//! thread count or on the machine (AVX2 is used when the processor has it,
//! chosen at run time, with the same arithmetic: no fused multiply-add).

pub(crate) mod dopri5;
pub(crate) mod kernel;
pub mod v4;

use crate::analysis::metrics::TrackingMetrics;
use crate::scenario::Scenario;
use crate::sim::runner::Divergence;
use crate::sim::simulate::{run_controller_tracking, ControllerResult};
use dopri5::{run_lanes, Job, Outcome};
use kernel::Shape;

/// Runs controller `c` of scenario `s` for every `(s, c)` of `runs`, with
/// the tracking-error metrics only: on the lanes where they support the
/// run, else one by one. The results come in the order of `runs`.
pub fn run_tracking(
    runs: &[(&Scenario, usize)],
) -> Vec<Result<ControllerResult<TrackingMetrics>, Divergence>> {
    let mut out: Vec<Option<Outcome>> = (0..runs.len()).map(|_| None).collect();
    let mut groups: Vec<(Shape, Vec<Job>)> = Vec::new();
    for (slot, &(scenario, controller)) in runs.iter().enumerate() {
        let Some((shape, numbers, tol)) = kernel::plan(scenario, controller) else {
            out[slot] = Some(run_controller_tracking(scenario, controller));
            continue;
        };
        let job = Job {
            slot,
            scenario,
            controller,
            numbers,
            tol,
        };
        match groups.iter_mut().find(|(s, _)| *s == shape) {
            Some((_, jobs)) => jobs.push(job),
            None => groups.push((shape, vec![job])),
        }
    }
    for (shape, jobs) in &groups {
        for (slot, outcome) in run_lanes(*shape, jobs) {
            out[slot] = Some(outcome);
        }
    }
    out.into_iter()
        .map(|o| o.expect("every run has an outcome"))
        .collect()
}

/// Whether the lanes run controller `c` of `scenario`: continuous mode,
/// Dormand–Prince 5(4), the second-order plant, a sliding-mode law, constant
/// or sine signals;
/// [`run_tracking`] runs any other one by one.
pub fn supports(scenario: &Scenario, c: usize) -> bool {
    kernel::plan(scenario, c).is_some()
}
