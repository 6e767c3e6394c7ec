//! The discretisation study: how each controller's discrete `update` (sampled
//! data, zero-order hold) compares with its continuous-time law.
//!
//! * [`sampled_deviation`]: the largest deviation of the sampled-data output
//!   from the continuous-time output, at common sample times, for a sample
//!   period `Ts`. It goes to zero as `Ts → 0` (first order for forward Euler).
//! * [`largest_stable_period`]: the largest `Ts` at which the sampled loop stays
//!   bounded and keeps doing its job, by a logarithmic scan refined by bisection.

use crate::model::controller::Discretisation;
use crate::scenario::{Mode, Scenario};
use crate::sim::record::Recording;
use crate::sim::runner::{run, Divergence};
use esosmc_core::ConfigError;
use serde::Serialize;

/// Why a run of the study could not be made.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A law could not be discretised at a sample period.
    #[error("{0}")]
    Discretise(ConfigError),
    /// A continuous-time reference run diverged.
    #[error(transparent)]
    Run(#[from] Divergence),
}

impl From<ConfigError> for StudyError {
    fn from(e: ConfigError) -> Self {
        StudyError::Discretise(e)
    }
}

/// `scenario` restricted to controller `index`, run at sample period `ts`
/// (`None`: continuous) with plant step `step`, output every `output_step`,
/// for `duration` seconds. The duration is rounded up to whole output steps.
pub fn variant(
    scenario: &Scenario,
    index: usize,
    ts: Option<(f64, Discretisation)>,
    step: f64,
    output_step: f64,
    duration: f64,
) -> Result<Scenario, StudyError> {
    let mut s = scenario.clone();
    let mut spec = s.controllers[index].clone();
    s.mode = match ts {
        None => Mode::Continuous,
        Some((period, d)) => {
            for law in spec.channels.iter_mut() {
                *law = law.discretised(d, period)?;
            }
            Mode::Sampled {
                period,
                discretisation: d,
            }
        }
    };
    s.controllers = vec![spec];
    s.step = step;
    s.output_step = output_step;
    s.duration = (duration / output_step).ceil() * output_step;
    Ok(s)
}

fn positions(s: &Scenario) -> Result<Recording, Divergence> {
    let mut rec = Recording::with_capacity(s.plant.channels(), s.output_samples());
    run(s, 0, &mut rec)?;
    Ok(rec)
}

/// `max_k |y_Ts(t_k) - y_cont(t_k)|` over all channels, at common samples
/// every `output_step`, with the plant integrated at `step` in both runs.
pub fn sampled_deviation(
    scenario: &Scenario,
    index: usize,
    ts: f64,
    d: Discretisation,
    step: f64,
    output_step: f64,
    duration: f64,
) -> Result<f64, StudyError> {
    let cont = variant(scenario, index, None, step, output_step, duration)?;
    let samp = variant(scenario, index, Some((ts, d)), step, output_step, duration)?;
    let a = positions(&cont)?;
    let b = positions(&samp)?;
    let mut worst: f64 = 0.0;
    for (ca, cb) in a.channels.iter().zip(&b.channels) {
        for (x, y) in ca.iter().zip(cb) {
            worst = worst.max((x.y - y.y).abs());
        }
    }
    Ok(worst)
}

/// The result of a stability search for one controller and discretisation.
#[derive(Clone, Debug, Serialize)]
pub struct StableLimit {
    /// Controller name.
    pub controller: String,
    /// `forward-euler` or `zoh`.
    pub discretisation: &'static str,
    /// Largest sample period found to work (s); `None` if even the smallest
    /// tried failed.
    pub largest_stable_ts: Option<f64>,
    /// Smallest sample period found to fail (s); `None` if none failed.
    pub smallest_failing_ts: Option<f64>,
}

/// Largest `Ts` in `[lo, hi]` at which controller `index` of `scenario`,
/// sampled with discretisation `d`, works: the run of `duration` seconds stays
/// bounded (every state below `1e4`) and its largest |e| over the last quarter
/// is at most ten times that of the continuous-time law (plus 1 mrad).
/// A logarithmic scan finds the first failure; bisection refines it to 1 %.
pub fn largest_stable_period(
    scenario: &Scenario,
    index: usize,
    d: Discretisation,
    lo: f64,
    hi: f64,
    duration: f64,
) -> Result<StableLimit, StudyError> {
    let late_max = |rec: &Recording| -> f64 {
        let n = rec.times.len();
        rec.channels
            .iter()
            .flat_map(|c| c[n - n / 4..].iter().map(|s| s.e.abs()))
            .fold(0.0, f64::max)
    };
    let cont_step = (lo / 4.0).min(1e-4);
    let cont = variant(scenario, index, None, cont_step, cont_step * 10.0, duration)?;
    let reference = late_max(&positions(&cont)?);
    let works = |ts: f64| -> Result<bool, StudyError> {
        // Plant steps of at most Ts/4 and 1e-4 s; output at every sample.
        let sub = ((ts / 1e-4).ceil() as usize).max(4);
        let mut s = variant(
            scenario,
            index,
            Some((ts, d)),
            ts / sub as f64,
            ts,
            duration,
        )?;
        s.divergence_bound = Some(1e4);
        Ok(match positions(&s) {
            Err(_) => false,
            Ok(rec) => late_max(&rec) <= 10.0 * reference + 1e-3,
        })
    };
    let grid = crate::lti::paper::logspace(lo, hi, 25);
    let mut good = None;
    let mut bad = None;
    for &ts in &grid {
        if works(ts)? {
            good = Some(ts);
        } else {
            bad = Some(ts);
            break;
        }
    }
    if let (Some(mut g), Some(mut b)) = (good, bad) {
        while b / g > 1.01 {
            let m = (g * b).sqrt();
            if works(m)? {
                g = m;
            } else {
                b = m;
            }
        }
        good = Some(g);
        bad = Some(b);
    }
    Ok(StableLimit {
        controller: scenario.controllers[index].name.clone(),
        discretisation: d.as_str(),
        largest_stable_ts: good,
        smallest_failing_ts: bad,
    })
}

/// Deviation from the continuous-time loop at one sample period.
#[derive(Clone, Debug, Serialize)]
pub struct Deviation {
    /// Sample period (s).
    pub ts: f64,
    /// `max |y_Ts - y_cont|` (position units).
    pub max_deviation: f64,
}

/// One controller's convergence series for one discretisation.
#[derive(Clone, Debug, Serialize)]
pub struct Convergence {
    /// Controller name.
    pub controller: String,
    /// Kind.
    pub kind: &'static str,
    /// `forward-euler` or `zoh`.
    pub discretisation: &'static str,
    /// Deviations at decreasing sample periods.
    pub points: Vec<Deviation>,
}

/// The whole study of a scenario (`esosmc study --json`).
#[derive(Clone, Debug, Serialize)]
pub struct StudyDocument {
    /// Scenario name.
    pub scenario: String,
    /// Convergence of each controller and discretisation as `Ts → 0`.
    pub convergence: Vec<Convergence>,
    /// Largest working sample period of each controller and discretisation.
    pub stability: Vec<StableLimit>,
}

/// Sample periods of the convergence series (s).
pub const CONVERGENCE_PERIODS: [f64; 6] = [8e-3, 4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4];

/// Runs the study on every controller of `scenario`: convergence over
/// [`CONVERGENCE_PERIODS`] (4 s, plant step 1e-4 s... compared every 8 ms) and
/// the largest working period between 0.1 ms and 0.5 s (20 s runs). Controllers
/// run in parallel; the result is in the scenario's order.
pub fn study(scenario: &Scenario) -> Result<StudyDocument, StudyError> {
    use rayon::prelude::*;
    let discs = [Discretisation::ForwardEuler, Discretisation::ZeroOrderHold];
    let jobs: Vec<(usize, Discretisation)> = (0..scenario.controllers.len())
        .flat_map(|i| discs.iter().map(move |&d| (i, d)))
        .collect();
    let results: Vec<Result<(Convergence, StableLimit), StudyError>> = jobs
        .par_iter()
        .map(|&(i, d)| {
            let points = CONVERGENCE_PERIODS
                .iter()
                .map(|&ts| {
                    Ok(Deviation {
                        ts,
                        max_deviation: sampled_deviation(scenario, i, ts, d, 2.5e-5, 8e-3, 4.0)?,
                    })
                })
                .collect::<Result<Vec<_>, StudyError>>()?;
            let spec = &scenario.controllers[i];
            let conv = Convergence {
                controller: spec.name.clone(),
                kind: spec.kind.as_str(),
                discretisation: d.as_str(),
                points,
            };
            let limit = largest_stable_period(scenario, i, d, 1e-4, 0.5, 20.0)?;
            Ok((conv, limit))
        })
        .collect();
    let mut convergence = Vec::new();
    let mut stability = Vec::new();
    for r in results {
        let (c, l) = r?;
        convergence.push(c);
        stability.push(l);
    }
    Ok(StudyDocument {
        scenario: scenario.name.clone(),
        convergence,
        stability,
    })
}
