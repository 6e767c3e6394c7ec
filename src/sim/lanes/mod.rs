//! Lockstep lanes: runs of the continuous-mode loop integrated four at a time,
//! one per `f64` lane ([`v4`]), for the studies that make many runs of one
//! scenario (Monte Carlo, sweeps without `--full`, robust tunes on the
//! tracking error).
//!
//! The lanes run the loops they support ([`supports`]: the second-order
//! plant under an ESO-based sliding-mode law, constant or sine signals,
//! continuous mode, fixed-step RK4 or Dormand–Prince 5(4), tracking
//! metrics); any other run takes the scalar path
//! ([`crate::sim::simulate::run_controller_tracking`]).
//! A lane computes what the scalar run computes, operation for operation,
//! but for the sine and cosine (within one ulp, [`v4`]): its metrics agree
//! with the scalar run's to within 1e-12 (relative), tested on case 2 under
//! uncertainty, and do not depend on which runs share its lanes, on the
//! thread count or on the machine (AVX2 is used when the processor has it,
//! chosen at run time, with the same arithmetic: no fused multiply-add).

pub(crate) mod dopri5;
pub(crate) mod kernel;
pub(crate) mod rk4;
pub(crate) mod tracked;
pub mod v4;

use crate::analysis::metrics::TrackingMetrics;
use crate::scenario::Scenario;
use crate::sim::runner::Divergence;
use crate::sim::simulate::{run_controller_tracking, ControllerResult};
use crate::solve::Tolerances;
use kernel::{Shape, Stepping};
use tracked::{Job, Outcome};

/// The runs of one lane group: their shape and jobs.
type Group<'a, M> = (Shape, Vec<Job<'a, M>>);

/// Puts `job` into the group of its shape.
fn push<'a, M>(groups: &mut Vec<Group<'a, M>>, shape: Shape, job: Job<'a, M>) {
    match groups.iter_mut().find(|(s, _)| *s == shape) {
        Some((_, jobs)) => jobs.push(job),
        None => groups.push((shape, vec![job])),
    }
}

/// Runs controller `c` of scenario `s` for every `(s, c)` of `runs`, with
/// the tracking-error metrics only: on the lanes where they support the
/// run, else one by one. The results come in the order of `runs`.
pub fn run_tracking(
    runs: &[(&Scenario, usize)],
) -> Vec<Result<ControllerResult<TrackingMetrics>, Divergence>> {
    let mut out: Vec<Option<Outcome>> = (0..runs.len()).map(|_| None).collect();
    let mut fixed: Vec<Group<()>> = Vec::new();
    let mut adaptive: Vec<Group<Tolerances>> = Vec::new();
    for (slot, &(scenario, controller)) in runs.iter().enumerate() {
        let Some((shape, numbers, stepping)) = kernel::plan(scenario, controller) else {
            out[slot] = Some(run_controller_tracking(scenario, controller));
            continue;
        };
        // (A macro: the two jobs differ in type.)
        macro_rules! job {
            ($method:expr) => {
                Job {
                    slot,
                    scenario,
                    controller,
                    numbers,
                    method: $method,
                }
            };
        }
        match stepping {
            Stepping::Rk4 => push(&mut fixed, shape, job!(())),
            Stepping::Dopri5(tol) => push(&mut adaptive, shape, job!(tol)),
        }
    }
    let ended = fixed
        .iter()
        .flat_map(|(shape, jobs)| rk4::run_lanes(*shape, jobs))
        .chain(
            adaptive
                .iter()
                .flat_map(|(shape, jobs)| dopri5::run_lanes(*shape, jobs)),
        );
    for (slot, outcome) in ended {
        out[slot] = Some(outcome);
    }
    out.into_iter()
        .map(|o| o.expect("every run has an outcome"))
        .collect()
}

/// A lanes' loop ([`rk4`], [`dopri5`]): runs its jobs to their ends and
/// gives each job's slot with its outcome, in the order the runs end.
trait LaneLoop {
    /// Runs every job to its end.
    fn run_to_end(self) -> Vec<(usize, Outcome)>;
}

/// Runs `lanes`, the whole loop compiled for AVX2 when the processor has it
/// (checked here, once per call): the sampling and bookkeeping between
/// steps as well as the steps.
fn run_fastest<L: LaneLoop>(lanes: L) -> Vec<(usize, Outcome)> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2.
        return unsafe { run_avx2(lanes) };
    }
    lanes.run_to_end()
}

/// [`LaneLoop::run_to_end`] with AVX2 (and no FMA: the same arithmetic as
/// without; the loops are inlined here).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_avx2<L: LaneLoop>(lanes: L) -> Vec<(usize, Outcome)> {
    lanes.run_to_end()
}

/// Whether the lanes run controller `c` of `scenario`: continuous mode,
/// RK4 or Dormand–Prince 5(4), the second-order plant, a sliding-mode law,
/// constant or sine signals;
/// [`run_tracking`] runs any other one by one.
pub fn supports(scenario: &Scenario, c: usize) -> bool {
    kernel::plan(scenario, c).is_some()
}
