//! The fair comparison (`esosmc reproduce --suite fair`): ESO-based SMC,
//! ESO-based PIDSMC, PID and linear ADRC on the paper's cases 1-4 and the
//! two-link arm, each under the hardware suite's conditions (1 kHz
//! zero-order hold, encoder noise and quantisation, the actuator limit, a
//! rate limit, one sample of delay), each tuned by the same optimiser
//! (CMA-ES, [`crate::studies::tune`]) with the same budget, objective (mean
//! |e| in degrees, summed over the channels) and constraints (|u| within the
//! actuator limit, control TV within a chattering bound, no divergence),
//! then a Monte Carlo of each tuned controller under ±30 % plant
//! uncertainty. Every controller tunes its own `b0` (the arm's second joint
//! has a true input gain about 44 times the hand-picked `b0 = 1`). The
//! hand-picked gains (the paper's Table 1 and the hardware suite's
//! bandwidth rule) are scored in the same setting.
//!
//! A URDF arm is not among the cases: plants from URDF are not available.

use crate::files::destination::StagedDir;
use crate::studies::montecarlo::{summarise, MonteCarlo};
use crate::studies::tune::{tuned_text, Start, TuneResult, Tuning, VIOLATED};
use crate::suites::bundle::ReproduceError;
use std::path::Path;

/// The budgets of the suite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FairOptions {
    /// Evaluations per controller and case.
    pub budget: usize,
    /// Monte Carlo samples per case.
    pub samples: usize,
}

impl Default for FairOptions {
    fn default() -> Self {
        FairOptions {
            budget: 160,
            samples: 100,
        }
    }
}

/// The chattering bound: control TV per channel over the run.
const MAX_CONTROL_TV: f64 = 2000.0;

/// One controller of one case.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FairRow {
    /// The case.
    pub case: String,
    /// The controller.
    pub controller: String,
    /// The hand-picked gains' score (mean |e| in degrees, summed over the
    /// channels; [`VIOLATED`] and above: a constraint violated).
    pub hand_picked: f64,
    /// The tuned score.
    pub tuned: f64,
    /// Its keys and tuned values.
    pub gains: Vec<(String, f64)>,
    /// Monte Carlo of the tuned controller: median and 95th percentile of
    /// the score, and the probability of failure.
    pub mc_p50: f64,
    /// 95th percentile.
    pub mc_p95: f64,
    /// Probability of failure.
    pub mc_failure: f64,
}

/// The scenario text of case `case` (a paper case's plant, signals and
/// duration under the hardware conditions), with its `[tune]` and
/// `[uncertainty]` tables.
fn case_text(case: &str, paper: &str, hardware: &str) -> Result<String, ReproduceError> {
    let parse = |t: &str| toml::from_str::<toml::Table>(t).map_err(ReproduceError::failed);
    let mut doc = parse(hardware)?;
    if !paper.is_empty() {
        let p = parse(paper)?;
        for key in ["plant", "reference", "disturbance", "initial"] {
            match p.get(key) {
                Some(v) => doc.insert(key.to_string(), v.clone()),
                None => doc.remove(key),
            };
        }
        if let (Some(d), Some(toml::Value::Table(sim))) = (
            p.get("simulation").and_then(|s| s.get("duration_s")),
            doc.get_mut("simulation"),
        ) {
            sim.insert("duration_s".into(), d.clone());
        }
    }
    doc.insert("name".into(), toml::Value::String(case.to_string()));
    let body = toml::to_string(&doc).map_err(ReproduceError::failed)?;
    let channels = match doc
        .get("plant")
        .and_then(|p| p.get("kind"))
        .and_then(|k| k.as_str())
    {
        Some("two-link-arm") => 2,
        _ => 1,
    };
    let dynamics = doc
        .get("plant")
        .and_then(|p| p.get("dynamics"))
        .and_then(|d| d.get("gain"))
        .is_some();
    Ok(body + &tables(&doc, channels, dynamics))
}

/// A tuned key of the suite: its name and bounds (searched on a log scale).
type TunedRange = (&'static str, f64, f64);

/// The `[tune]` and `[uncertainty]` tables: the same for every controller.
fn tables(doc: &toml::Table, channels: usize, dynamics: bool) -> String {
    let mut t = String::from(
        "\n[tune]\nseed = 1\nobjective = { mean_abs_error_deg = 1.0 }\n\n[tune.constraints]\n",
    );
    t += &format!("max_control_tv = {MAX_CONTROL_TV:?}\n");
    let limit = doc
        .get("effects")
        .and_then(|e| e.get("input_limit"))
        .and_then(|l| l.as_array())
        .and_then(|l| {
            l.iter()
                .filter_map(crate::studies::tables::number)
                .reduce(f64::max)
        });
    if let Some(l) = limit {
        t += &format!("max_abs_control = {l:?}\n");
    }
    let keys: &[(&str, &[TunedRange])] = &[
        (
            "ESO-based SMC",
            &[
                ("b0", 0.3, 100.0),
                ("observer_bandwidth", 2.0, 100.0),
                ("k", 1.0, 300.0),
                ("eps_c", 0.01, 10.0),
                ("c1", 0.5, 50.0),
            ],
        ),
        (
            "ESO-based PIDSMC",
            &[
                ("b0", 0.3, 100.0),
                ("observer_bandwidth", 2.0, 100.0),
                ("k", 1.0, 300.0),
                ("eps_c", 0.01, 10.0),
                ("c1", 0.5, 50.0),
                ("c2", 0.1, 500.0),
            ],
        ),
        (
            "PID",
            &[
                ("kp", 1.0, 5000.0),
                ("ki", 0.1, 20000.0),
                ("kd", 0.1, 500.0),
            ],
        ),
        (
            "Linear ADRC",
            &[
                ("b0", 0.3, 100.0),
                ("observer_bandwidth", 2.0, 200.0),
                ("controller_bandwidth", 0.5, 60.0),
            ],
        ),
    ];
    for (name, ks) in keys {
        t += &format!("\n[[tune.controller]]\nname = \"{name}\"\nkey = [\n");
        for ch in 0..channels {
            for (k, lo, hi) in *ks {
                t += &format!(
                    "  {{ key = \"channel[{ch}].{k}\", low = {lo:?}, high = {hi:?}, scale = \"log\" }},\n"
                );
            }
        }
        t += "]\n";
    }
    let mut scaled: Vec<String> = Vec::new();
    if channels == 2 {
        for k in [
            "masses_kg[0]",
            "masses_kg[1]",
            "inertias_kg_m2[0]",
            "inertias_kg_m2[1]",
        ] {
            scaled.push(format!("plant.{k}"));
        }
    } else {
        scaled.push("plant.input_gain".into());
        if dynamics {
            scaled.push("plant.dynamics.gain".into());
        }
    }
    for k in scaled {
        t += &format!(
            "\n[[uncertainty.parameter]]\nkey = \"{k}\"\ndistribution = \"uniform\"\nlow = 0.7\nhigh = 1.3\nscale = true\n"
        );
    }
    t
}

/// The cases: name, the paper scenario (empty: the hardware arm as it is)
/// and the hardware scenario of its plant.
fn cases() -> Vec<(&'static str, &'static str, &'static str)> {
    let so = include_str!("../../../scenarios/hardware/second_order.toml");
    vec![
        (
            "case1",
            include_str!("../../../scenarios/paper/case1.toml"),
            so,
        ),
        (
            "case2",
            include_str!("../../../scenarios/paper/case2.toml"),
            so,
        ),
        (
            "case3",
            include_str!("../../../scenarios/paper/case3.toml"),
            so,
        ),
        (
            "case4",
            include_str!("../../../scenarios/paper/case4.toml"),
            so,
        ),
        (
            "arm",
            "",
            include_str!("../../../scenarios/hardware/arm.toml"),
        ),
    ]
}

/// Runs one case: the hand-picked score, the tune and the Monte Carlo of
/// each controller.
fn run_case(
    case: &str,
    text: String,
    opts: FairOptions,
) -> Result<(Vec<FairRow>, String), ReproduceError> {
    let t = Tuning::from_text(text, format!("fair suite {case}"), Some(opts.budget), None)
        .map_err(ReproduceError::failed)?;
    let mut results: Vec<TuneResult> = Vec::new();
    for c in &t.tune.controllers {
        results.push(
            t.run(c, Start::File, &|| {})
                .map_err(ReproduceError::failed)?,
        );
    }
    let pairs: Vec<_> = t.tune.controllers.iter().zip(&results).collect();
    let tuned = tuned_text(&t, &pairs).map_err(ReproduceError::failed)?;
    let mc = MonteCarlo::from_text(
        &tuned,
        &format!("fair suite {case}, tuned"),
        opts.samples,
        1,
        true,
    )
    .map_err(ReproduceError::failed)?;
    let rows = mc.run(crate::studies::shard::Shard::WHOLE, || {});
    let summary = summarise(&mc.meta, &rows);
    let mut out = Vec::new();
    for ((c, r), s) in t.tune.controllers.iter().zip(&results).zip(&summary) {
        // The Monte Carlo score: mean |e| (deg) summed over the channels.
        let mut per_sample = vec![0.0; opts.samples];
        for row in rows.iter().filter(|row| row.controller == c.name) {
            per_sample[row.sample] += row.values[1].unwrap_or(f64::NAN);
        }
        let mut ok: Vec<f64> = per_sample.into_iter().filter(|v| v.is_finite()).collect();
        ok.sort_by(f64::total_cmp);
        out.push(FairRow {
            case: case.to_string(),
            controller: c.name.clone(),
            hand_picked: r.start_objective,
            tuned: r.objective,
            gains: r.keys.iter().cloned().zip(r.best.iter().copied()).collect(),
            mc_p50: crate::studies::montecarlo::percentile(&ok, 50.0),
            mc_p95: crate::studies::montecarlo::percentile(&ok, 95.0),
            mc_failure: s.probability_of_failure,
        });
    }
    Ok((out, tuned))
}

/// A score as text: the number, or why it is not one.
fn score(v: f64) -> String {
    if v >= 1e12 {
        "failed".into()
    } else if v >= VIOLATED {
        format!("violated ({:.4})", v - VIOLATED)
    } else {
        format!("{v:.4}")
    }
}

/// The report: per case a table and the winner with its margin and spread.
fn report(rows: &[FairRow], opts: FairOptions) -> String {
    let mut t = format!(
        "# The fair comparison\n\nEach controller tuned by CMA-ES, {} evaluations per \
         controller and case, for the smallest mean |e| (degrees, summed over the channels) \
         under the hardware conditions (1 kHz ZOH, noise, 12-bit encoder, rate limit, one \
         sample of delay), with |u| within the actuator limit and control TV at most {} per \
         channel; every controller tunes its own b0. Then {} Monte Carlo samples of each tuned \
         controller under ±30 % plant uncertainty (uniform scales of the input gain and f, or \
         of the arm's masses and inertias). A URDF arm is not among the cases: plants from \
         URDF are not available.\n\n",
        opts.budget, MAX_CONTROL_TV, opts.samples
    );
    let mut cases: Vec<&str> = Vec::new();
    for r in rows {
        if !cases.contains(&r.case.as_str()) {
            cases.push(&r.case);
        }
    }
    for case in cases {
        let mine: Vec<&FairRow> = rows.iter().filter(|r| r.case == case).collect();
        t += &format!(
            "## {case}\n\n| controller | hand-picked | tuned | MC median | MC p95 | P(failure) |\n\
             |---|---|---|---|---|---|\n"
        );
        for r in &mine {
            t += &format!(
                "| {} | {} | {} | {:.4} | {:.4} | {:.3} |\n",
                r.controller,
                score(r.hand_picked),
                score(r.tuned),
                r.mc_p50,
                r.mc_p95,
                r.mc_failure
            );
        }
        let mut ranked: Vec<&&FairRow> = mine.iter().filter(|r| r.tuned < VIOLATED).collect();
        ranked.sort_by(|a, b| a.tuned.total_cmp(&b.tuned));
        if let [first, second, ..] = ranked[..] {
            t += &format!(
                "\nTuned, {} wins: mean |e| {:.4}° against {:.4}° for {} ({:.2}× lower); under \
                 uncertainty its median is {:.4}° (p95 {:.4}°) against {:.4}° (p95 {:.4}°).\n\n",
                first.controller,
                first.tuned,
                second.tuned,
                second.controller,
                second.tuned / first.tuned,
                first.mc_p50,
                first.mc_p95,
                second.mc_p50,
                second.mc_p95
            );
        }
    }
    t
}

/// Runs the suite into `out`: `report.md`, `fair.json` and the tuned
/// scenario of each case.
pub fn fair(out: &Path, opts: FairOptions) -> Result<Vec<FairRow>, ReproduceError> {
    let staged = StagedDir::new(out)?;
    let mut rows = Vec::new();
    for (case, paper, hardware) in cases() {
        let text = case_text(case, paper, hardware)?;
        let (r, tuned) = run_case(case, text, opts)?;
        staged.write(&format!("{case}_tuned.toml"), tuned.as_bytes())?;
        rows.extend(r);
    }
    staged.write("report.md", report(&rows, opts).as_bytes())?;
    let json = serde_json::to_string_pretty(&rows).map_err(ReproduceError::failed)?;
    staged.write("fair.json", format!("{json}\n").as_bytes())?;
    staged.commit()?;
    Ok(rows)
}
