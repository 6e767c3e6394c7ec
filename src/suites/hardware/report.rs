//! The hardware suite's report: one section per hardware run (conditions,
//! tuning rule and parameters, results, notes, figures), then the
//! discretisation study.

use super::figures::{stem, RUN_FIGURES, STUDY_CONVERGENCE, STUDY_STABILITY};
use super::tuning::{full_stop, per_channel, sentence, tuning_rule};
use super::{HardwareRun, HARDWARE_SCENARIOS, STUDY_SCENARIO};
use crate::model::controller::KindParams;
use crate::model::plant::Plant;
use crate::render::report::Document;
use crate::render::table::channel_rows;
use crate::scenario::{Mode, Scenario};
use crate::sim::simulate::ControllerResult;
use crate::studies::study::{StudyDocument, CONVERGENCE_PERIODS};

/// A value in four decimals, or in scientific notation when very large or
/// very small.
pub(crate) fn fmt(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-3 {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// The report of the runs and of the study.
pub(super) fn report(
    runs: &[HardwareRun],
    doc: &StudyDocument,
    study_scenario: &Scenario,
) -> Document {
    let mut d = Document::new(
        "esosmc hardware suite: four controllers under the conditions of real hardware",
    );
    d.para(
        "The paper compares two controllers on ideal continuous-time plants. This suite asks two \
         further questions: how do the ESO-based laws compare with PID and linear ADRC, and does \
         their advantage survive sampling, sensor noise, encoder quantisation, actuator limits and \
         delay? Every number below was computed by the run that wrote this report.",
    );
    for (run, (path, text)) in runs.iter().zip(HARDWARE_SCENARIOS) {
        d.heading(1, format!("{} (`{path}`)", run.scenario.description));
        conditions(&mut d, &run.scenario);
        tuning(&mut d, run, text);
        results(&mut d, run);
        for f in RUN_FIGURES {
            f.show_as(&stem(run, f), &mut d);
        }
    }
    study_section(&mut d, doc, study_scenario);
    d
}

/// The controller's time base, in words.
fn mode_text(s: &Scenario) -> String {
    match s.mode {
        Mode::Sampled {
            period,
            discretisation,
        } => format!(
            "sampled data, Ts = {} ms, zero-order hold, {} discretisation",
            period * 1e3,
            discretisation.as_str()
        ),
        Mode::Continuous => "continuous time".into(),
    }
}

/// The hardware effects of the run, one bullet each.
pub(crate) fn conditions(d: &mut Document, s: &Scenario) {
    d.heading(2, "Conditions");
    let fx = &s.effects;
    let names: Vec<String> = (0..s.plant.channels())
        .map(|c| s.plant.channel_name(c))
        .collect();
    let (unit, rate_unit) = s.plant.disturbance_units();
    let delay = match fx.delay_samples {
        0 => "none".to_string(),
        1 => "1 sample".to_string(),
        n => format!("{n} samples"),
    };
    d.bullets(vec![
        format!(
            "Controller: {}; plant integrated by RK4 at {} s.",
            mode_text(s),
            s.step
        ),
        if fx.noise_std > 0.0 {
            format!(
                "Measurement noise: Gaussian, σ = {} rad (seed {}).",
                fx.noise_std, fx.noise_seed
            )
        } else {
            "Measurement noise: none.".to_string()
        },
        if fx.quantisation_step > 0.0 {
            format!("Quantisation: {:.6e} rad per count.", fx.quantisation_step)
        } else {
            "Quantisation: none.".to_string()
        },
        match &fx.input_limit {
            Some(l) => format!("Actuator limit: |u| ≤ {}.", per_channel(l, &names, unit)),
            None => "Actuator limit: none.".to_string(),
        },
        match &fx.rate_limit {
            Some(l) => format!(
                "Actuator rate limit: |du/dt| ≤ {}.",
                per_channel(l, &names, rate_unit)
            ),
            None => "Actuator rate limit: none.".to_string(),
        },
        format!("Input delay: {delay}."),
    ]);
}

/// The scenario's stated tuning rule (from the file's comments `text`) and
/// each controller's parameters.
pub(crate) fn tuning(d: &mut Document, run: &HardwareRun, text: &str) {
    d.heading(2, "Tuning rule and parameters");
    let rule = tuning_rule(text);
    if !rule.rule.is_empty() {
        d.para(sentence(&rule.rule));
    }
    if !rule.items.is_empty() {
        d.bullets(
            rule.items
                .iter()
                .map(|(kinds, how)| {
                    let kinds: Vec<String> = kinds
                        .split(" / ")
                        .map(|k| format!("`{}`", k.trim()))
                        .collect();
                    format!("{}: {}", kinds.join(" and "), full_stop(how))
                })
                .collect(),
        );
    }
    for p in &rule.after {
        d.para(sentence(p));
    }
    let mut rows = Vec::new();
    for r in &run.results {
        for (c, p) in r.params.iter().enumerate() {
            rows.push(vec![
                r.name.clone(),
                run.scenario.plant.channel_name(c),
                p.text(),
            ]);
        }
    }
    d.table(&["controller", "channel", "parameters"], rows);
}

/// The metrics table of the run and the notes on it.
pub(crate) fn results(d: &mut Document, run: &HardwareRun) {
    d.heading(2, "Results");
    let rows = channel_rows(&run.results, |m| {
        let errors = [m.mean_abs_error_deg, m.rms_error_deg, m.max_abs_error_deg];
        let effort = [m.control_tv, m.control_energy, m.max_abs_control];
        errors.into_iter().chain(effort).map(fmt).collect()
    });
    d.table(
        &[
            "controller",
            "channel",
            "mean |e| (deg)",
            "rms e (deg)",
            "max |e| (deg)",
            "control_tv",
            "control energy",
            "max |u|",
        ],
        rows,
    );
    let mut notes = ranking_notes(run);
    if let Plant::TwoLinkArm(arm) = &run.scenario.plant {
        notes.push(arm_gain_note(run, arm));
    }
    d.bullets(notes);
}

/// For each channel: the controllers by mean |e|, best first, and the one
/// that chatters least.
fn ranking_notes(run: &HardwareRun) -> Vec<String> {
    let s = &run.scenario;
    let mut notes = Vec::new();
    for c in 0..s.plant.channels() {
        let mut order: Vec<&ControllerResult> = run.results.iter().collect();
        order.sort_by(|a, b| {
            a.metrics[c]
                .mean_abs_error_deg
                .total_cmp(&b.metrics[c].mean_abs_error_deg)
        });
        let ranking: Vec<String> = order
            .iter()
            .map(|r| format!("{} ({}°)", r.name, fmt(r.metrics[c].mean_abs_error_deg)))
            .collect();
        notes.push(format!(
            "Channel {}, by mean |e|, best first: {}.",
            s.plant.channel_name(c),
            ranking.join(", ")
        ));
        let calm = order
            .iter()
            .min_by(|a, b| a.metrics[c].control_tv.total_cmp(&b.metrics[c].control_tv));
        if let Some(r) = calm {
            notes.push(format!(
                "Channel {}, least chattering (smallest Σ|Δu|): {} ({}).",
                s.plant.channel_name(c),
                r.name,
                fmt(r.metrics[c].control_tv)
            ));
        }
    }
    notes
}

/// The arm's true input gain at the start pose against the controllers'
/// nominal b0, and the worst law where they differ most.
fn arm_gain_note(run: &HardwareRun, arm: &crate::model::plant::TwoLinkArm) -> String {
    let s = &run.scenario;
    // The input gain each joint really has at the start pose: diag(M⁻¹).
    let q0 = [s.initial_position[0], s.initial_position[1]];
    let [m11, m12, m22] = arm.mass_matrix(q0);
    let det = m11 * m22 - m12 * m12;
    let b_true = [m22 / det, m11 / det];
    let b0: Vec<String> = run.results[0]
        .params
        .iter()
        .map(|p| p.b0().map_or("-".into(), |b0| b0.to_string()))
        .collect();
    let worst_joint = if b_true[1] >= b_true[0] { 1 } else { 0 };
    let worst = run
        .results
        .iter()
        .max_by(|a, b| {
            a.metrics[worst_joint]
                .mean_abs_error_deg
                .total_cmp(&b.metrics[worst_joint].mean_abs_error_deg)
        })
        .map_or(String::new(), |r| {
            format!(
                "{} ({}°)",
                r.name,
                fmt(r.metrics[worst_joint].mean_abs_error_deg)
            )
        });
    format!(
        "The true input gain of each joint at the start pose, diag(M⁻¹) = ({}, {}) rad/s² per N·m, \
         against the nominal b0 = ({}) of the controllers; the coupling term (M⁻¹)₁₂ = {} is of the \
         same size. Where the mismatch is largest (joint {}), the worst law is {}.",
        fmt(b_true[0]),
        fmt(b_true[1]),
        b0.join(", "),
        fmt(-m12 / det),
        s.plant.channel_name(worst_joint),
        worst
    )
}

/// The discretisation study: convergence as Ts → 0, then the largest
/// working sample period of each law.
fn study_section(d: &mut Document, doc: &StudyDocument, study_scenario: &Scenario) {
    d.heading(1, format!("Discretisation study (`{}`)", STUDY_SCENARIO.0));
    d.para(format!(
        "{}: each controller's discrete update runs at period Ts with zero-order hold, against the \
         same law in continuous time. Forward Euler is the core's `update`; the exact ZOH \
         discretises the observers' linear part exactly (esosmc_core::zoh). PID has no observer, \
         so its two rows coincide.",
        study_scenario.description
    ));
    convergence_table(d, doc);
    STUDY_CONVERGENCE.show(d);
    stability_table(d, doc);
    d.bullets(stability_notes(doc));
    STUDY_STABILITY.show(d);
}

/// The largest deviation from the continuous-time loop at each period, and
/// the observed order.
fn convergence_table(d: &mut Document, doc: &StudyDocument) {
    let mut rows = Vec::new();
    for c in &doc.convergence {
        let mut row = vec![c.controller.clone(), c.discretisation.to_string()];
        row.extend(c.points.iter().map(|p| format!("{:.3e}", p.max_deviation)));
        let first = c.points.first().map_or(f64::NAN, |p| p.max_deviation);
        let last = c.points.last().map_or(f64::NAN, |p| p.max_deviation);
        let halvings = (c.points.len().max(2) - 1) as f64;
        row.push(format!("{:.2}", (first / last).log2() / halvings));
        rows.push(row);
    }
    let mut header: Vec<String> = vec!["controller".into(), "discretisation".into()];
    header.extend(
        CONVERGENCE_PERIODS
            .iter()
            .map(|ts| format!("Ts = {} ms", ts * 1e3)),
    );
    header.push("observed order".into());
    let header_refs: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
    d.para("Largest deviation of the position from the continuous-time loop, max |y_Ts − y| (rad), over 4 s:");
    d.table(&header_refs, rows);
}

/// The largest working and the smallest failing period of each law.
fn stability_table(d: &mut Document, doc: &StudyDocument) {
    let ms = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{:.2}", x * 1e3));
    let rows = doc
        .stability
        .iter()
        .map(|l| {
            vec![
                l.controller.clone(),
                l.discretisation.to_string(),
                ms(l.largest_stable_ts),
                ms(l.smallest_failing_ts),
            ]
        })
        .collect();
    d.para(
        "Largest working sample period: the 20 s run stays bounded (every state below 1e4) and its \
         largest |e| over the last quarter is at most ten times the continuous-time law's (plus 1 \
         mrad). A logarithmic scan from 0.1 ms to 0.5 s finds the first failure; bisection refines \
         it to 1 %.",
    );
    d.table(
        &[
            "controller",
            "discretisation",
            "works up to Ts (ms)",
            "fails from Ts (ms)",
        ],
        rows,
    );
}

/// For each law, whether the exact ZOH observer extends its usable period.
fn stability_notes(doc: &StudyDocument) -> Vec<String> {
    let mut notes = Vec::new();
    for name in doc
        .stability
        .iter()
        .map(|l| &l.controller)
        .collect::<std::collections::BTreeSet<_>>()
    {
        let get = |disc: &str| {
            doc.stability
                .iter()
                .find(|l| &l.controller == name && l.discretisation == disc)
                .and_then(|l| l.largest_stable_ts)
        };
        if let (Some(fe), Some(zoh)) = (get("forward-euler"), get("zoh")) {
            let verdict = if zoh > fe * 1.02 {
                "the exact ZOH observer extends the usable period"
            } else if zoh < fe / 1.02 {
                "the exact ZOH observer shortens the usable period on this loop: exact for the observer \
                 alone, it is not the better choice for the closed loop here"
            } else {
                "both discretisations reach the same period"
            };
            notes.push(format!(
                "{name}: forward Euler up to {:.2} ms, exact ZOH up to {:.2} ms: {verdict}.",
                fe * 1e3,
                zoh * 1e3
            ));
        }
    }
    notes
}
