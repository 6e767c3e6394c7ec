//! One controller of one scenario run for a study (`tune`, `montecarlo`):
//! its metrics per channel ([`Metric`]), its status and, under
//! `[tune.constraints]`, whether it violates one.

use super::tables::{Constraints, Metric};
use crate::analysis::metrics::TrackingMetrics;
use crate::lti::loops::{ControllerModel, Loop, OperatingPoint, PlantModel};
use crate::scenario::Scenario;
use crate::sim::runner::Divergence;
use crate::sim::simulate::{run_controller, run_controller_tracking, ControllerResult, Keep};

/// The values of [`Metric::ALL`] of one channel, `None` where undefined (a
/// step metric of a reference that is not a step, a control metric of a
/// tracking-only run).
pub type Values = [Option<f64>; Metric::ALL.len()];

/// What one run gave.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Finished, every constraint met.
    Ok,
    /// Finished, a constraint violated (the message says which).
    Violated(String),
    /// No result: the status word of [`crate::sim::runner::Cause::status`]
    /// and where and why.
    Failed(&'static str, String),
}

impl Status {
    /// Its word in CSV files: `ok`, `violated`, `diverged`, `stopped`,
    /// `not-finite`.
    pub fn word(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Violated(_) => "violated",
            Status::Failed(w, _) => w,
        }
    }

    /// Its detail (empty when ok).
    pub fn detail(&self) -> &str {
        match self {
            Status::Ok => "",
            Status::Violated(d) | Status::Failed(_, d) => d,
        }
    }
}

/// One controller's run: per channel its values, and its status.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// Per channel (empty when the run failed).
    pub channels: Vec<Values>,
    /// The status.
    pub status: Status,
}

fn tracking_values(t: &TrackingMetrics) -> Values {
    let deg = t.unit.is_angle().then_some(t.mean_abs_error_deg);
    [
        Some(t.mean_abs_error),
        deg,
        Some(t.rms_error),
        Some(t.max_abs_error),
        Some(t.iae),
        Some(t.itae),
        t.step.settling_time_s,
        t.step.overshoot_percent,
        None,
        None,
        None,
    ]
}

/// What a run gave: per channel its values and eq 44 margins, or why it
/// failed.
type RunValues = Result<(Vec<Values>, Vec<Option<f64>>), Divergence>;

/// Runs controller `c` of `s` (every metric when `full`, else the
/// tracking-error ones) and checks `constraints`.
pub fn evaluate(s: &Scenario, c: usize, full: bool, constraints: &Constraints) -> Evaluation {
    let run = if full {
        run_controller(s, c, Keep::MetricsOnly).map(|r| {
            let values: Vec<Values> = r
                .metrics
                .iter()
                .map(|m| {
                    let mut v = tracking_values(&m.tracking);
                    v[8] = Some(m.control_tv);
                    v[9] = Some(m.control_energy);
                    v[10] = Some(m.max_abs_control);
                    v
                })
                .collect();
            let margins: Vec<Option<f64>> = r.metrics.iter().map(|m| m.stability_margin).collect();
            (values, margins)
        })
    } else {
        tracking_run(run_controller_tracking(s, c))
    };
    judge(s, c, run, constraints)
}

/// [`evaluate`] with the tracking-error metrics, from the run's result
/// (`run_controller_tracking`'s, or the lanes', [`crate::sim::lanes`]).
pub fn evaluate_tracking(
    s: &Scenario,
    c: usize,
    run: Result<ControllerResult<TrackingMetrics>, Divergence>,
    constraints: &Constraints,
) -> Evaluation {
    judge(s, c, tracking_run(run), constraints)
}

fn tracking_run(run: Result<ControllerResult<TrackingMetrics>, Divergence>) -> RunValues {
    run.map(|r| {
        let values = r.metrics.iter().map(tracking_values).collect();
        (values, vec![None; r.metrics.len()])
    })
}

/// The evaluation of a run of controller `c` of `s`: its status under
/// `constraints`.
fn judge(s: &Scenario, c: usize, run: RunValues, constraints: &Constraints) -> Evaluation {
    match run {
        Err(d) => Evaluation {
            channels: Vec::new(),
            status: Status::Failed(d.cause.status(), d.to_string()),
        },
        Ok((channels, margins)) => {
            let status = match violation(s, c, &channels, &margins, constraints) {
                Some(why) => Status::Violated(why),
                None => Status::Ok,
            };
            Evaluation { channels, status }
        }
    }
}

/// The first constraint the run violates, in words.
fn violation(
    s: &Scenario,
    c: usize,
    channels: &[Values],
    margins: &[Option<f64>],
    k: &Constraints,
) -> Option<String> {
    let bounds = [
        (Metric::MaxAbsControl, k.max_abs_control, "max |u|"),
        (Metric::ControlTv, k.max_control_tv, "control TV"),
        (Metric::Overshoot, k.max_overshoot_percent, "overshoot (%)"),
    ];
    for (ch, v) in channels.iter().enumerate() {
        let name = s.plant.channel_name(ch);
        for (m, bound, words) in bounds {
            let (Some(bound), Some(x)) = (bound, v[m as usize]) else {
                continue;
            };
            if x > bound {
                return Some(format!("channel {name}: {words} {x} above {bound}"));
            }
        }
        if let Some(margin) = margins[ch].filter(|m| k.stability_margin && *m < 0.0) {
            return Some(format!("channel {name}: eq 44 margin {margin} below 0"));
        }
    }
    if k.stable_linearisation {
        return unstable_linearisation(s, c);
    }
    None
}

/// Why the loop of controller `c` linearised at the initial positions is not
/// stable (the largest real part of its poles), or `None` when it is.
pub fn unstable_linearisation(s: &Scenario, c: usize) -> Option<String> {
    let op = match OperatingPoint::at(&s.plant, &s.initial_position) {
        Ok(op) => op,
        Err(e) => return Some(format!("no linearisation: {e}")),
    };
    let l = Loop {
        plant: PlantModel::linearise(&s.plant, &op),
        controllers: s.controllers[c]
            .channels
            .iter()
            .map(ControllerModel::of)
            .collect(),
    };
    let poles = l.disturbance_to_error(0).poles();
    let tol = 1e-9 * poles.iter().map(|p| p.norm()).fold(1.0, f64::max);
    let max = poles.iter().map(|p| p.re).fold(f64::NEG_INFINITY, f64::max);
    (max >= -tol).then(|| format!("linearised loop unstable: a pole with real part {max}"))
}
