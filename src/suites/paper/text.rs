//! The report's text: tables and discussion, every number formatted from the
//! runs and the analysis (the paper's values come from [`PAPER_TABLES`]).

use super::evidence::{
    error_split, gains, loop_params, recording, replay_channel, sine_amplitude, step_evidence,
    surface_step, x3_rms, Replay, StepEvidence, SurfaceStep,
};
use super::{Difference, ScenarioRun, SineProbe, FIG5_PARAMS, PAPER_TABLES, SINE_AMPLITUDE};
use crate::lti::paper::{crossover, exact_linearisation, LinearPlant, LoopParams, PaperModel};
use crate::model::plant::Plant;
use crate::model::signal::Signal;
use crate::render::plot::Figure;
use crate::render::report::Document;
use crate::scenario::{Mode, Scenario};
use crate::sim::simulate::ControllerResult;

/// A ratio PIDSMC/SMC counts as "similar" within this band.
const SIMILAR: f64 = 0.02;

/// Relative gap between this run's value and the paper's (a ratio PIDSMC/SMC
/// or an error) beyond which the two differ.
pub const DIFFERENCE: f64 = 0.10;

/// The heading of the report's section on the differences from the paper.
pub const DIFFERENCES_HEADING: &str = "Where this run and the paper disagree, and why";

fn f6(v: f64) -> String {
    format!("{v:.6}")
}

fn f0(v: f64) -> String {
    format!("{v:.0}")
}

fn f1(v: f64) -> String {
    format!("{v:.1}")
}

/// A fraction as a percentage: two decimals, or two significant digits when
/// below 0.01 %.
fn pct(v: f64) -> String {
    let x = 100.0 * v;
    if x > 0.0 && x < 0.01 {
        format!("{x:.1e}")
    } else {
        format!("{x:.2}")
    }
}

fn f3(v: f64) -> String {
    format!("{v:.3}")
}

fn f4(v: f64) -> String {
    format!("{v:.4}")
}

/// A parameter value: shortest decimal form, with π fractions named.
pub fn fmt_num(v: f64) -> String {
    let pi = std::f64::consts::PI;
    for den in [1.0, 2.0, 3.0, 4.0, 6.0] {
        let num = v / pi * den;
        if v != 0.0 && (num - num.round()).abs() < 1e-12 && num.round().abs() <= 12.0 {
            let n = num.round() as i64;
            let head = match n {
                1 => "π".to_string(),
                -1 => "-π".to_string(),
                _ => format!("{n}π"),
            };
            return if den == 1.0 {
                head
            } else {
                format!("{head}/{den}")
            };
        }
    }
    if v != 0.0 && v.abs() < 1e-3 {
        return format!("{v:e}");
    }
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// A signal as a formula of t.
pub fn describe(sig: &Signal) -> String {
    match sig {
        Signal::Constant { value } => fmt_num(*value),
        Signal::Step {
            time,
            before,
            after,
        } => format!(
            "{} for t < {} s, {} after",
            fmt_num(*before),
            fmt_num(*time),
            fmt_num(*after)
        ),
        Signal::Ramp {
            slope,
            start,
            offset,
        } => {
            let t = if *start == 0.0 {
                "t".to_string()
            } else {
                format!("(t − {})", fmt_num(*start))
            };
            let base = if *slope == 1.0 {
                t
            } else {
                format!("{} {t}", fmt_num(*slope))
            };
            if *offset == 0.0 {
                base
            } else {
                format!("{} + {base}", fmt_num(*offset))
            }
        }
        Signal::Sine {
            amplitude,
            omega,
            phase,
            offset,
        } => {
            let coef = |v: f64| {
                if v == 1.0 {
                    String::new()
                } else {
                    format!("{} ", fmt_num(v))
                }
            };
            let mut s = format!("{}sin({}t", coef(*amplitude), coef(*omega));
            if *phase != 0.0 {
                s += &format!(" + {}", fmt_num(*phase));
            }
            s.push(')');
            if *offset != 0.0 {
                s = format!("{} + {s}", fmt_num(*offset));
            }
            s
        }
        Signal::Sum(terms) => terms.iter().map(describe).collect::<Vec<_>>().join(" + "),
        Signal::Piecewise { breaks, pieces } => {
            let mut parts = Vec::new();
            for (i, p) in pieces.iter().enumerate() {
                let when = match (i.checked_sub(1).map(|j| breaks[j]), breaks.get(i)) {
                    (None, Some(b)) => format!("t < {} s", fmt_num(*b)),
                    (Some(a), Some(b)) => format!("{} ≤ t < {} s", fmt_num(a), fmt_num(*b)),
                    (Some(a), None) => format!("t ≥ {} s", fmt_num(a)),
                    (None, None) => "all t".into(),
                };
                parts.push(format!("{} for {when}", describe(p)));
            }
            parts.join("; ")
        }
        Signal::Quintic {
            start,
            duration,
            from,
            to,
        } => format!(
            "quintic from {} to {} over {} ≤ t ≤ {} s, then held",
            fmt_num(*from),
            fmt_num(*to),
            fmt_num(*start),
            fmt_num(start + duration)
        ),
    }
}

/// The step response of case 1, simulated and on the ideal surfaces.
struct Case1 {
    smc: StepEvidence,
    pid: StepEvidence,
    ideal_pd: SurfaceStep,
    ideal_pid: SurfaceStep,
    step: f64,
}

fn run<'a>(runs: &'a [ScenarioRun], name: &str) -> &'a ScenarioRun {
    runs.iter()
        .find(|r| r.scenario.name == name)
        .expect("the paper scenarios are all run")
}

/// The SMC and PIDSMC results of a run.
fn pair(run: &ScenarioRun) -> (&ControllerResult, &ControllerResult) {
    (
        run.by_kind("eso-smc").expect("the paper runs have an SMC"),
        run.by_kind("eso-pidsmc")
            .expect("the paper runs have a PIDSMC"),
    )
}

fn mean(r: &ControllerResult, ch: usize) -> f64 {
    r.metrics[ch].mean_abs_error_deg
}

fn verdict(ratio: f64) -> &'static str {
    if ratio < 1.0 - SIMILAR {
        "smaller"
    } else if ratio > 1.0 + SIMILAR {
        "larger"
    } else {
        "similar"
    }
}

/// The known dynamics f of a second-order plant, as a formula.
fn dynamics(s: &Scenario) -> String {
    s.plant.dynamics_formula(&fmt_num)
}

fn integration(s: &Scenario) -> String {
    match s.mode {
        Mode::Continuous => format!(
            "continuous time: plant, observer and integral states integrated together by \
             fixed-step RK4, dt = {} s",
            fmt_num(s.step)
        ),
        _ => "sampled-data controller".into(),
    }
}

/// Builds the report.
pub fn report(runs: &[ScenarioRun], probes: &[SineProbe], figures: &[Figure]) -> Document {
    let c1 = run(runs, "case1");
    let c2 = run(runs, "case2");
    let c3 = run(runs, "case3");
    let c4 = run(runs, "case4");
    let arm = run(runs, "manipulator");
    let table1 = loop_params(pair(c2).0, 0);
    let table1_pid = loop_params(pair(c2).1, 0);
    let replays: Vec<(&ScenarioRun, usize, Replay, Replay)> =
        [(c1, 0), (c2, 0), (c3, 0), (c4, 0), (arm, 0), (arm, 1)]
            .into_iter()
            .map(|(r, ch)| {
                let (smc, pid) = pair(r);
                (
                    r,
                    ch,
                    replay_channel(&r.scenario, smc, ch),
                    replay_channel(&r.scenario, pid, ch),
                )
            })
            .collect();
    let step_size = c1.scenario.references[0].value(c1.scenario.duration);
    let (smc1, pid1) = (loop_params(pair(c1).0, 0), loop_params(pair(c1).1, 0));
    let (t_end, dt) = (c1.scenario.duration, c1.scenario.output_step);
    let case1 = Case1 {
        smc: step_evidence(pair(c1).0, step_size),
        pid: step_evidence(pair(c1).1, step_size),
        ideal_pd: surface_step(smc1.c1, None, -step_size, t_end, dt),
        ideal_pid: surface_step(pid1.c1, pid1.c2, -step_size, t_end, dt),
        step: step_size,
    };

    let mut d =
        Document::new("Reproduction of Abbasi & Lee (2023): ESO-based SMC vs ESO-based PIDSMC");
    intro(&mut d, runs);
    summary(&mut d, runs, &replays, &case1);
    tables_2_to_4(&mut d, runs);
    section_31(&mut d, runs);
    manipulator(&mut d, arm);
    table6(&mut d, runs, &table1, &table1_pid);
    frequency(&mut d, &table1, &table1_pid, probes);
    disagreements(&mut d, runs, &replays, &case1, &table1, &table1_pid);
    chosen_values(&mut d, runs);
    files(&mut d, figures);
    d
}

fn intro(d: &mut Document, runs: &[ScenarioRun]) {
    let s = &runs[0].scenario;
    d.para(format!(
        "This report is written by `esosmc reproduce`. It runs the paper's five simulations \
         from the scenario files of `scenarios/paper/` (compiled into the binary), {}. \
         Output samples every {} s over 0 ≤ t ≤ {} s ({} samples); the absolute average \
         error is the mean of |e| over those samples, in degrees. Every number below was \
         computed in this run; the paper's values are quoted from its Tables 2-4. Values \
         the paper does not give were chosen by this project and are listed, marked as \
         ours, in the last section.",
        integration(s),
        fmt_num(s.output_step),
        fmt_num(s.duration),
        s.output_samples()
    ));
    d.table(
        &["scenario", "description", "controllers", "wall time (s)"],
        runs.iter()
            .map(|r| {
                vec![
                    format!("`{}`", r.scenario.name),
                    r.scenario.description.clone(),
                    r.results
                        .iter()
                        .map(|c| c.name.clone())
                        .collect::<Vec<_>>()
                        .join(", "),
                    format!("{:.2}", r.seconds),
                ]
            })
            .collect(),
    );
}

fn summary(
    d: &mut Document,
    runs: &[ScenarioRun],
    replays: &[(&ScenarioRun, usize, Replay, Replay)],
    c1e: &Case1,
) {
    d.heading(1, "Summary");
    let mut items = Vec::new();
    for (name, table, ps, pp) in PAPER_TABLES {
        let (smc, pid) = pair(run(runs, name));
        let ours = mean(pid, 0) / mean(smc, 0);
        items.push(format!(
            "**{name}** ({table}): SMC {}°, PIDSMC {}° (paper {}° / {}°). PIDSMC/SMC = {} \
             here, {} in the paper: the PIDSMC's error is {} here.",
            f6(mean(smc, 0)),
            f6(mean(pid, 0)),
            f6(ps),
            f6(pp),
            f3(ours),
            f3(pp / ps),
            verdict(ours)
        ));
    }
    let (smc, pid) = pair(run(runs, "case4"));
    items.push(format!(
        "**case4** (not tabulated; the paper calls the two \"similar\"): SMC {}°, PIDSMC {}°, \
         ratio {} ({}).",
        f6(mean(smc, 0)),
        f6(mean(pid, 0)),
        f3(mean(pid, 0) / mean(smc, 0)),
        verdict(mean(pid, 0) / mean(smc, 0))
    ));
    let arm = run(runs, "manipulator");
    let (smc, pid) = pair(arm);
    for ch in 0..smc.metrics.len() {
        items.push(format!(
            "**manipulator {}**: SMC {}°, PIDSMC {}°, ratio {} ({}); the paper says the \
             PIDSMC's error is \"much smaller\".",
            smc.metrics[ch].channel,
            f6(mean(smc, ch)),
            f6(mean(pid, ch)),
            f3(mean(pid, ch) / mean(smc, ch)),
            verdict(mean(pid, ch) / mean(smc, ch))
        ));
    }
    d.bullets(items);
    let mismatch = |name: &str, ch: usize| {
        replays
            .iter()
            .filter(|(r, c, ..)| r.scenario.name == name && *c == ch)
            .flat_map(|(_, _, a, b)| [a.relative_exact_mismatch(), b.relative_exact_mismatch()])
            .fold(0.0, f64::max)
    };
    let saturated = replays
        .iter()
        .filter(|(r, ..)| r.scenario.name == "case4")
        .map(|(_, _, a, _)| 100.0 * (1.0 - a.linear_fraction))
        .fold(0.0, f64::max);
    d.para(format!(
        "**Why.** Case 1 is decided by the sliding surfaces themselves. On the PD surface a \
         step error decays as exp(−c1 t); on the PID surface of Table 1 the integral state \
         accumulates while the error is negative and then drives it through zero. Even on the \
         ideal surfaces (true states, s = 0 from t = 0) the PID surface overshoots by {}° and \
         its mean |e| over {} s is {}° against {}° for the PD surface, a ratio of {}; the \
         simulation gives {}. In the other runs the loop follows the **exact linearisation** \
         of the implemented controller, not the paper's eqs 60/61: driven by the recorded \
         perturbation x₃(t), the linearised loop reproduces the simulated error to within {} % \
         (RMS) in case 2, {} % and {} % on the arm's joints, {} % in case 3 (whose start \
         saturates the reaching law briefly) and {} % in case 4 (saturations active in {:.0} % \
         of the samples). In that model the error is e = ê + x̃₁, and the observer's position \
         error x̃₁ = εo p/Po(p)·x₃ does not depend on the sliding surface at all, so the PID \
         surface's extra zero at p = 0 (eq 60) shrinks only the part ê; at low frequency x̃₁ \
         dominates and the two controllers nearly coincide. The paper's magnitudes also depend \
         on disturbance amplitudes and reference slopes it does not give (ours are listed at \
         the end); those scale both controllers alike and cannot change a ratio.",
        f3(c1e.ideal_pid.overshoot_deg),
        fmt_num(runs[0].scenario.duration),
        f3(c1e.ideal_pid.mean_abs_deg),
        f3(c1e.ideal_pd.mean_abs_deg),
        f3(c1e.ideal_pid.mean_abs_deg / c1e.ideal_pd.mean_abs_deg),
        f3(mean(pair(&runs[0]).1, 0) / mean(pair(&runs[0]).0, 0)),
        pct(mismatch("case2", 0)),
        pct(mismatch("manipulator", 0)),
        pct(mismatch("manipulator", 1)),
        pct(mismatch("case3", 0)),
        pct(mismatch("case4", 0)),
        saturated,
    ));
}

fn tables_2_to_4(d: &mut Document, runs: &[ScenarioRun]) {
    d.heading(1, "Tables 2-4: absolute average error (degrees)");
    let mut rows = Vec::new();
    for name in ["case1", "case2", "case3", "case4"] {
        let (smc, pid) = pair(run(runs, name));
        let paper = PAPER_TABLES.iter().find(|t| t.0 == name);
        let ours = mean(pid, 0) / mean(smc, 0);
        rows.push(vec![
            name.to_string(),
            paper.map_or("not tabulated".into(), |t| t.1.to_string()),
            f6(mean(smc, 0)),
            paper.map_or("—".into(), |t| f6(t.2)),
            f6(mean(pid, 0)),
            paper.map_or("—".into(), |t| f6(t.3)),
            f3(ours),
            paper.map_or("\"similar\"".into(), |t| f3(t.3 / t.2)),
        ]);
    }
    d.table(
        &[
            "case",
            "paper",
            "SMC (ours)",
            "SMC (paper)",
            "PIDSMC (ours)",
            "PIDSMC (paper)",
            "PIDSMC/SMC (ours)",
            "PIDSMC/SMC (paper)",
        ],
        rows,
    );
    d.figure(
        "fig22_average_errors",
        "Figure 22: absolute average errors of this run beside the paper's",
    );
}

fn metrics_table(d: &mut Document, run: &ScenarioRun, unit: &str) {
    let mut rows = Vec::new();
    for r in &run.results {
        for m in &r.metrics {
            rows.push(vec![
                r.name.clone(),
                m.channel.clone(),
                f6(m.mean_abs_error_deg),
                f6(m.rms_error_deg),
                f6(m.max_abs_error_deg),
                f3(m.max_abs_control),
                f3(m.control_tv),
                f3(m.control_energy),
                f4(m.x3_rms_estimation_error),
                m.stability_margin.map_or("—".into(), f3),
            ]);
        }
    }
    let max_u = format!("max |u| ({unit})");
    let energy = format!("∫u² dt (({unit})²·s)");
    d.table(
        &[
            "controller",
            "channel",
            "mean |e| (°)",
            "RMS e (°)",
            "max |e| (°)",
            &max_u,
            "Σ|Δu| (control TV)",
            &energy,
            "RMS x₃ − x̂₃",
            "eq 44 margin K − (l1/εo)·max|x̃₂|",
        ],
        rows,
    );
}

fn section_31(d: &mut Document, runs: &[ScenarioRun]) {
    d.heading(1, "Section 3.1: the second-order plant, cases 1-4");
    let figs: [(&str, &[(&str, &str)]); 4] = [
        (
            "case1",
            &[
                ("fig07_case1_error", "Figure 7: tracking error, case 1"),
                ("fig08_case1_control", "Figure 8: control inputs, case 1"),
                (
                    "fig09_case1_states",
                    "Figure 9: actual and ESO-estimated states, case 1",
                ),
                (
                    "extra_case1_reaching",
                    "Case 1: the reaching phase (ŝ) and the PID surface's integral state z",
                ),
            ],
        ),
        (
            "case2",
            &[
                ("fig10_case2_disturbance", "Figure 10: disturbance, case 2"),
                ("fig11_case2_error", "Figure 11: tracking error, case 2"),
                ("fig12_case2_control", "Figure 12: control inputs, case 2"),
                (
                    "fig13_case2_states",
                    "Figure 13: actual and estimated states and perturbation, case 2",
                ),
            ],
        ),
        (
            "case3",
            &[
                ("fig14_case3_reference", "Figure 14: reference, case 3"),
                ("fig15_case3_disturbance", "Figure 15: disturbance, case 3"),
                ("fig16_case3_error", "Figure 16: tracking error, case 3"),
                ("fig17_case3_control", "Figure 17: control inputs, case 3"),
                (
                    "fig18_case3_states",
                    "Figure 18: actual and estimated states and perturbation, case 3",
                ),
            ],
        ),
        (
            "case4",
            &[
                ("fig19_case4_disturbance", "Figure 19: disturbance, case 4"),
                ("fig20_case4_error", "Figure 20: tracking error, case 4"),
                (
                    "fig21_case4_states",
                    "Figure 21: actual and estimated states and perturbation, case 4",
                ),
            ],
        ),
    ];
    for (name, list) in figs {
        let r = run(runs, name);
        d.heading(2, format!("{name}: {}", r.scenario.description));
        d.para(format!(
            "Reference r(t) = {}; disturbance d(t) = {}.",
            describe(&r.scenario.references[0]),
            describe(&r.scenario.disturbances[0])
        ));
        metrics_table(d, r, "rad/s²");
        for (fig, caption) in list.iter() {
            d.figure(*fig, *caption);
        }
    }
}

fn manipulator(d: &mut Document, arm: &ScenarioRun) {
    d.heading(1, "Section 3.2: the two-link manipulator");
    d.para(format!(
        "References: joint 1 {}; joint 2 {}. One ESO and one sliding-mode law per joint, \
         b0 = 1 (Table 5). The control input of each joint is its torque (N·m).",
        describe(&arm.scenario.references[0]),
        describe(&arm.scenario.references[1])
    ));
    let mut rows = Vec::new();
    for r in &arm.results {
        for m in &r.metrics {
            rows.push(vec![
                r.name.clone(),
                m.channel.clone(),
                f6(m.mean_abs_error_deg),
                f6(m.max_abs_error_deg),
                f3(m.max_abs_control),
                f3(m.control_tv),
                f3(m.control_energy),
                m.stability_margin.map_or("—".into(), f3),
            ]);
        }
    }
    d.table(
        &[
            "controller",
            "joint",
            "mean |e| (°)",
            "max |e| (°)",
            "max |τ| (N·m)",
            "Σ|Δτ| (control TV, N·m)",
            "∫τ² dt (N²·m²·s)",
            "eq 44 margin",
        ],
        rows,
    );
    let (smc, pid) = pair(arm);
    let rows = (0..smc.metrics.len())
        .map(|ch| {
            let (a, b) = (&smc.metrics[ch], &pid.metrics[ch]);
            vec![
                a.channel.clone(),
                f4(b.mean_abs_error_deg / a.mean_abs_error_deg),
                f4(b.max_abs_error_deg / a.max_abs_error_deg),
                f4(b.max_abs_control / a.max_abs_control),
                f4(b.control_tv / a.control_tv),
                f4(b.control_energy / a.control_energy),
            ]
        })
        .collect();
    d.para("PIDSMC relative to SMC, joint by joint:");
    d.table(
        &[
            "joint",
            "mean |e|",
            "max |e|",
            "max |τ|",
            "control TV",
            "control energy",
        ],
        rows,
    );
    d.figure(
        "fig24_arm_reference",
        "Figure 24: reference trajectory of each joint",
    );
    d.figure(
        "fig25_arm_q1_error",
        "Figure 25: tracking error of joint 1, with the average errors",
    );
    d.figure("fig26_arm_q1_torque", "Figure 26: torque of joint 1");
    d.figure(
        "fig27_arm_q2_error",
        "Figure 27: tracking error of joint 2, with the average errors",
    );
    d.figure("fig28_arm_q2_torque", "Figure 28: torque of joint 2");
}

/// The range of M11(q) and the largest |G1(q)| along a run of the arm.
fn arm_ranges(arm: &ScenarioRun, r: &ControllerResult) -> Option<(f64, f64, f64)> {
    let Plant::TwoLinkArm(a) = arm.scenario.plant else {
        return None;
    };
    let rec = recording(r);
    let (mut lo, mut hi, mut g) = (f64::INFINITY, 0.0f64, 0.0f64);
    for (s1, s2) in rec.channels[0].iter().zip(&rec.channels[1]) {
        let q = [s1.y, s2.y];
        let m11 = a.mass_matrix(q)[0];
        lo = lo.min(m11);
        hi = hi.max(m11);
        g = g.max(a.gravity_torque(q)[0].abs());
    }
    Some((lo, hi, g))
}

fn table6(d: &mut Document, runs: &[ScenarioRun], smc_p: &LoopParams, pid_p: &LoopParams) {
    d.heading(1, "Table 6 restated from this run");
    d.para(
        "The paper's Table 6 summarises the PIDSMC as having a small tracking error, being \
         effective against perturbation and model-free. Here each property is judged from \
         this run's numbers, for both controllers.",
    );
    // Small tracking error.
    let mut smc_errs = Vec::new();
    let mut pid_cmp = Vec::new();
    let (mut smaller, mut larger, mut similar) = (0, 0, 0);
    for r in runs {
        let (smc, pid) = pair(r);
        for ch in 0..smc.metrics.len() {
            let label = if smc.metrics.len() > 1 {
                format!("{} {}", r.scenario.name, smc.metrics[ch].channel)
            } else {
                r.scenario.name.clone()
            };
            let ratio = mean(pid, ch) / mean(smc, ch);
            match verdict(ratio) {
                "smaller" => smaller += 1,
                "larger" => larger += 1,
                _ => similar += 1,
            }
            smc_errs.push(format!("{label} {}°", f4(mean(smc, ch))));
            pid_cmp.push(format!("{label} {} ({})", f3(ratio), verdict(ratio)));
        }
    }
    let small = vec![
        "Small tracking error".to_string(),
        format!("mean |e|: {}", smc_errs.join(", ")),
        format!(
            "PIDSMC/SMC: {}. Smaller in {smaller}, larger in {larger}, within ±{} % in {similar} \
             of {} runs.",
            pid_cmp.join(", "),
            (SIMILAR * 100.0).round(),
            smaller + larger + similar
        ),
    ];
    // Effective against perturbation.
    let c2 = run(runs, "case2");
    let c4 = run(runs, "case4");
    let perturbation = |r: &ControllerResult, p: &LoopParams| {
        let (x3_c2, err_c2) = x3_rms(r, 0);
        let r4 = c4.by_kind(r.kind).expect("case 4 runs both controllers");
        let (x3_c4, err_c4) = x3_rms(r4, 0);
        format!(
            "RMS(x₃ − x̂₃)/RMS(x₃) = {} % in case 2 (0.9 rad/s), {} % in case 4 (9 and \
             24 rad/s); |e/d| of the linearised loop: {} dB at 0.9 rad/s, {} dB \
             at 9 rad/s, {} dB at 24 rad/s; max |e| in case 2: {}°",
            f1(100.0 * err_c2 / x3_c2),
            f1(100.0 * err_c4 / x3_c4),
            f1(20.0 * gains(p, 0.9).exact.log10()),
            f1(20.0 * gains(p, 9.0).exact.log10()),
            f1(20.0 * gains(p, 24.0).exact.log10()),
            f4(r.metrics[0].max_abs_error_deg)
        )
    };
    let (smc2, pid2) = pair(c2);
    let effective = vec![
        "Effective against perturbation".to_string(),
        perturbation(smc2, smc_p),
        format!(
            "{}. Relative to the SMC: ×{} at 0.9 rad/s, ×{} at 9 rad/s, ×{} at 24 rad/s \
             (exact linearisation).",
            perturbation(pid2, pid_p),
            f3(gains(pid_p, 0.9).exact / gains(smc_p, 0.9).exact),
            f3(gains(pid_p, 9.0).exact / gains(smc_p, 9.0).exact),
            f3(gains(pid_p, 24.0).exact / gains(smc_p, 24.0).exact)
        ),
    ];
    // Model-free.
    let arm = run(runs, "manipulator");
    let model_free = |r: &ControllerResult| {
        let mut b0: Vec<String> = r
            .params
            .iter()
            .filter_map(|p| p.sliding_mode().map(|s| fmt_num(s.b0)))
            .collect();
        b0.dedup();
        let max_e: Vec<String> = r.metrics.iter().map(|m| f4(m.max_abs_error_deg)).collect();
        match arm_ranges(arm, r) {
            Some((lo, hi, g)) => format!(
                "yes: the law knows only b0 = {} on each joint; along this run the arm's true M11(q) \
                 ranged over {}-{} kg·m² and the gravity torque on joint 1 reached {} N·m, all \
                 lumped into x₃; max |e| per joint {}°",
                b0.join(", "),
                f4(lo),
                f4(hi),
                f3(g),
                max_e.join(", ")
            ),
            None => format!("b0 = {}", b0.join(", ")),
        }
    };
    let (asmc, apid) = pair(arm);
    let mf = vec!["Model-free".to_string(), model_free(asmc), model_free(apid)];
    d.table(
        &["property", "ESO-based SMC", "ESO-based PIDSMC"],
        vec![small, effective, mf],
    );
}

fn frequency(d: &mut Document, smc_p: &LoopParams, pid_p: &LoopParams, probes: &[SineProbe]) {
    d.heading(1, "Frequency analysis");
    let (a, k, eps_o, eps_c, c1, c2) = FIG5_PARAMS;
    d.para(format!(
        "Figures 3 and 5 are the paper's formulas (eqs 53, 60, 61) with its parameters a = {a}, \
         K = {k}, c1 = {c1}, c2 = {c2}, εo = {eps_o}, εc = {eps_c}. The paper derives them \
         assuming the controller sees the true sliding variable (its Appendix C). The loop \
         actually simulated uses the estimates ŝ, x̂₂ and σ; its exact small-signal model is \
         the linearisation of plant + observer + integral state + law with both saturations \
         in their linear region (`esosmc::lti::paper::exact_linearisation`)."
    ));
    d.figure(
        "fig03_bode_s_over_x3",
        "Figure 3: s/x₃ (eq 53), the paper's parameters",
    );
    d.figure(
        "fig05_bode_e_over_x3",
        "Figure 5: e/x₃ of both controllers (eqs 60, 61), the paper's parameters",
    );
    let fig5_smc = LoopParams::from_bandwidth(a, k, eps_o, eps_c, c1, None);
    let fig5_pid = LoopParams::from_bandwidth(a, k, eps_o, eps_c, c1, Some(c2));
    let cross = |h1: &dyn Fn(f64) -> f64, h2: &dyn Fn(f64) -> f64| {
        crossover(h1, h2, 1e-3, 1e3).map_or("none in 10⁻³-10³ rad/s".into(), |w| {
            format!("{} rad/s", f3(w))
        })
    };
    let paper_mag = |p: LoopParams| move |w: f64| PaperModel::new(p).e_over_x3(w).norm();
    let exact_mag = |p: LoopParams| {
        let ss = exact_linearisation(&p, &LinearPlant::nominal(p.b0));
        move |w: f64| ss.response(w).norm()
    };
    d.para(format!(
        "Where the two controllers' |e/x₃| curves meet (below it the PID surface gives the \
         smaller error): eqs 60/61 with the Figure 5 parameters at {}; with Table 1's \
         parameters at {} (the ratio of eq 60 to eq 61 is p(p + c1)/(p² + c1 p + c2), free of \
         a and K, equal to 1 at ω = √(c2/2) = {} rad/s); the exact linearisation with Table \
         1's parameters at {}.",
        cross(&paper_mag(fig5_pid), &paper_mag(fig5_smc)),
        cross(&paper_mag(*pid_p), &paper_mag(*smc_p)),
        f3((pid_p.c2.unwrap_or(0.0) / 2.0).sqrt()),
        cross(&exact_mag(*pid_p), &exact_mag(*smc_p)),
    ));
    let mut rows = Vec::new();
    for w in [0.1, 0.9, 9.0, 24.0] {
        let (es, obs, _) = error_split(smc_p, w);
        let (ep, _, _) = error_split(pid_p, w);
        let (gs, gp) = (gains(smc_p, w), gains(pid_p, w));
        let db = |v: f64| format!("{:.2}", 20.0 * v.log10());
        rows.push(vec![
            fmt_num(w),
            db(es.norm()),
            db(ep.norm()),
            f3(ep.norm() / es.norm()),
            db(obs.norm()),
            db(gs.paper),
            db(gp.paper),
            f3(gp.paper / gs.paper),
        ]);
    }
    d.para(
        "Table 1's parameters at the cases' frequencies (gains in dB; x̃₁ = x₁ − x̂₁ is the \
         observer's part of the error, the same for both controllers):",
    );
    d.table(
        &[
            "ω (rad/s)",
            "SMC exact |e/d|",
            "PIDSMC exact |e/d|",
            "ratio (exact)",
            "|x̃₁/d|",
            "SMC eq 61",
            "PIDSMC eq 60",
            "ratio (eqs 60/61)",
        ],
        rows,
    );
    d.figure(
        "extra_exact_vs_paper",
        "Exact linearisation of the implemented loop (lines) vs the paper's eqs 60/61 (dashed), Table 1 parameters",
    );
    let mut rows = Vec::new();
    for probe in probes {
        let p = probe.params;
        for f in &probe.fits {
            let g = gains(&p, f.omega);
            rows.push(vec![
                if p.c2.is_some() { "PIDSMC" } else { "SMC" }.to_string(),
                fmt_num(f.omega),
                format!("{:.3e}", f.gain),
                format!("{:.3e}", g.exact),
                format!("{:+.2}", 100.0 * (f.gain / g.exact - 1.0)),
                format!("{:.3e}", g.paper),
                if f.linear { "yes" } else { "no" }.to_string(),
            ]);
        }
    }
    d.para(format!(
        "Theory against simulation: the nominal loop (f = 0, b = b0) with the full nonlinear \
         controller, driven by d = {} sin(ω t) and fitted at ω over whole periods after the \
         transient (`esosmc::studies::sine_probe::sine_response`):",
        fmt_num(SINE_AMPLITUDE)
    ));
    d.table(
        &[
            "controller",
            "ω (rad/s)",
            "simulated |e/d|",
            "exact linearisation",
            "difference (%)",
            "paper eq 60/61",
            "saturations linear throughout",
        ],
        rows,
    );
    d.figure(
        "extra_theory_vs_simulation",
        "|e/d| simulated (markers) vs the exact linearisation (lines) and eqs 60/61 (dashed)",
    );
}

/// Where this run's results differ from the paper's, from the same numbers as
/// the report's tables: for each of Tables 2-4, the ratio PIDSMC/SMC when its
/// verdict (smaller, similar, larger) or its value (by more than
/// [`DIFFERENCE`]) differs from the paper's, else the errors when they differ
/// by more than [`DIFFERENCE`]; case 4 and the arm against the paper's words
/// ("similar"; "much smaller", taken as a ratio below 1 − [`DIFFERENCE`]).
pub fn differences(runs: &[ScenarioRun]) -> Vec<Difference> {
    let far = |ours: f64, paper: f64| (ours / paper - 1.0).abs() > DIFFERENCE;
    let mut out = Vec::new();
    for (name, table, ps, pp) in PAPER_TABLES {
        let Some(r) = runs.iter().find(|r| r.scenario.name == name) else {
            continue;
        };
        let (smc, pid) = pair(r);
        let (ours, paper) = (mean(pid, 0) / mean(smc, 0), pp / ps);
        let errors = format!(
            "SMC {}° and PIDSMC {}° against the paper's {}° and {}°",
            f6(mean(smc, 0)),
            f6(mean(pid, 0)),
            f6(ps),
            f6(pp)
        );
        let what = format!("{name} ({table})");
        if verdict(ours) != verdict(paper) || far(ours, paper) {
            let how = if verdict(ours) == verdict(paper) {
                format!(
                    "the PIDSMC's error is {} in both, by {} here",
                    verdict(ours),
                    if (ours - 1.0).abs() < (paper - 1.0).abs() {
                        "less"
                    } else {
                        "more"
                    }
                )
            } else {
                format!(
                    "the PIDSMC's error is {} here, {} in the paper",
                    verdict(ours),
                    verdict(paper)
                )
            };
            out.push(Difference {
                short: format!("{what} PIDSMC/SMC {}, paper {}", f3(ours), f3(paper)),
                long: format!(
                    "**{what}**: PIDSMC/SMC = {} against the paper's {}: {how}; {errors}.",
                    f3(ours),
                    f3(paper)
                ),
            });
        } else if far(mean(smc, 0), ps) || far(mean(pid, 0), pp) {
            out.push(Difference {
                short: format!(
                    "{what} errors {}× and {}× the paper's",
                    f3(mean(smc, 0) / ps),
                    f3(mean(pid, 0) / pp)
                ),
                long: format!(
                    "**{what}**: the ratio PIDSMC/SMC agrees ({} against {}), the errors do \
                     not: {errors}.",
                    f3(ours),
                    f3(paper)
                ),
            });
        }
    }
    if let Some(r) = runs.iter().find(|r| r.scenario.name == "case4") {
        let (smc, pid) = pair(r);
        let ours = mean(pid, 0) / mean(smc, 0);
        if verdict(ours) != "similar" {
            out.push(Difference {
                short: format!("case4 PIDSMC/SMC {}, paper \"similar\"", f3(ours)),
                long: format!(
                    "**case4**: PIDSMC/SMC = {}, the PIDSMC's error {}; the paper calls the \
                     two similar.",
                    f3(ours),
                    verdict(ours)
                ),
            });
        }
    }
    if let Some(arm) = runs.iter().find(|r| r.scenario.name == "manipulator") {
        let (smc, pid) = pair(arm);
        let joints: Vec<(String, f64)> = (0..smc.metrics.len())
            .map(|ch| {
                (
                    smc.metrics[ch].channel.clone(),
                    mean(pid, ch) / mean(smc, ch),
                )
            })
            // "Much smaller": by more than DIFFERENCE.
            .filter(|(_, ratio)| *ratio > 1.0 - DIFFERENCE)
            .collect();
        if !joints.is_empty() {
            let names: Vec<&str> = joints.iter().map(|(n, _)| n.as_str()).collect();
            let ratios: Vec<String> = joints.iter().map(|(_, r)| f3(*r)).collect();
            out.push(Difference {
                short: format!(
                    "manipulator {} PIDSMC/SMC {}, paper \"much smaller\"",
                    names.join(", "),
                    ratios.join(", ")
                ),
                long: format!(
                    "**manipulator** ({}): PIDSMC/SMC = {}; the paper says the PIDSMC's error \
                     is much smaller.",
                    names.join(", "),
                    ratios.join(", ")
                ),
            });
        }
    }
    out
}

fn disagreements(
    d: &mut Document,
    runs: &[ScenarioRun],
    replays: &[(&ScenarioRun, usize, Replay, Replay)],
    c1e: &Case1,
    smc_p: &LoopParams,
    pid_p: &LoopParams,
) {
    d.heading(1, DIFFERENCES_HEADING);
    let found = differences(runs);
    if found.is_empty() {
        d.para(format!(
            "Every ratio and error of Tables 2-4 is within {} % of the paper's, and case 4 and \
             the arm agree with its words.",
            f0(100.0 * DIFFERENCE)
        ));
    } else {
        d.para(format!(
            "In short (a ratio PIDSMC/SMC differs when its verdict does, or when it is more than \
             {} % from the paper's; an error, when it is more than {} % from the paper's; a \
             ratio within ±{} % counts as similar):",
            f0(100.0 * DIFFERENCE),
            f0(100.0 * DIFFERENCE),
            f0(100.0 * SIMILAR)
        ));
        d.bullets(found.into_iter().map(|x| x.long).collect());
    }

    // The linear replay, the evidence for everything after case 1.
    d.heading(2, "The loop follows its exact linearisation");
    d.para(
        "With b = b0 the plant is x₂' = b0 u + x₃ by the definition of x₃, and in error \
         coordinates the linearised loop does not depend on the reference (the law's ṙ and \
         r̈ terms cancel it). So the recorded x₃(t) through the exact linearisation, started \
         from the recorded initial error state, must give back the simulated e(t) wherever \
         both saturations stay linear. The paper's eq 60/61 can be driven the same way when \
         the run starts at rest in error coordinates (it has no state to hold an initial \
         error).",
    );
    let mut rows = Vec::new();
    for (r, ch, a, b) in replays {
        let (smc, pid) = pair(r);
        for (res, rep) in [(smc, a), (pid, b)] {
            rows.push(vec![
                format!("{} {}", r.scenario.name, res.metrics[*ch].channel),
                res.name.clone(),
                f6(Replay::mean_abs_deg(&rep.simulated)),
                f6(Replay::mean_abs_deg(&rep.exact)),
                pct(rep.relative_exact_mismatch()),
                rep.paper
                    .as_ref()
                    .map_or("— (not at rest)".into(), |p| f6(Replay::mean_abs_deg(p))),
                f1(100.0 * rep.linear_fraction),
            ]);
        }
    }
    d.table(
        &[
            "run",
            "controller",
            "simulated mean |e| (°)",
            "exact linearisation (°)",
            "RMS mismatch (%)",
            "eqs 60/61 driven by x₃ (°)",
            "samples in the linear region (%)",
        ],
        rows,
    );
    d.figure(
        "extra_linear_replay",
        "Simulated error (wide lines) and the exact linearisation driven by the recorded x₃ (dashed)",
    );

    // Case 1.
    let (s, p) = (&c1e.smc, &c1e.pid);
    let (smc1, pid1) = pair(run(runs, "case1"));
    let c2v = pid_p.c2.unwrap_or(0.0);
    let disc = (pid_p.c1 * pid_p.c1 - 4.0 * c2v).max(0.0).sqrt();
    let (root_slow, root_fast) = (-(pid_p.c1 - disc) / 2.0, -(pid_p.c1 + disc) / 2.0);
    let opt = |v: Option<f64>| v.map_or("—".into(), f3);
    d.heading(2, "Case 1: the PIDSMC's error is larger, not smaller");
    d.para(format!(
        "The paper reports PIDSMC/SMC = {} and says the integral term speeds up convergence. \
         Here the ratio is {}. The reference steps by {} rad at t = 0, so ŝ starts at \
         c1·ê = {} and the reaching law saturates until t = {} s (SMC) and t = {} s (PIDSMC), \
         a short phase that contributes {}° and {}° of the mean |e|. After it the error \
         follows the surface. On the PD surface ė = −c1 e: the SMC does not overshoot \
         ({}°) and is within 2 % of the step from t = {} s on. On the PID surface ê = z' and \
         z'' + c1 z' + c2 z = 0, roots {} and {} 1/s: the integral state grows while the \
         error is negative (z = {} rad·s when e first reaches 0 at t = {} s; {} rad·s of it \
         during the reaching phase), and at e = 0 the surface still asks for ė = −c2 z = {} \
         rad/s (simulated: {} rad/s). The error overshoots by {}° at t = {} s and returns \
         with the slow root (time constant {} s); it is within 2 % of the step from t = {} s \
         on. Of the mean |e|, {}° (SMC) and {}° (PIDSMC) accrue after the reaching phase: \
         the difference is the overshoot and its slow tail (Figure 7, and the reaching-phase \
         figure).",
        f3(PAPER_TABLES[0].3 / PAPER_TABLES[0].2),
        f3(mean(pid1, 0) / mean(smc1, 0)),
        fmt_num(c1e.step),
        fmt_num(-pid_p.c1 * c1e.step),
        opt(s.reach_time),
        opt(p.reach_time),
        f4(s.mean_before_reach_deg),
        f4(p.mean_before_reach_deg),
        f3(s.overshoot_deg),
        f3(s.settling_2pct),
        f3(root_slow),
        f3(root_fast),
        f3(p.z_at_zero),
        opt(p.first_zero),
        f3(p.z_at_reach),
        f3(-c2v * p.z_at_zero),
        f3(p.slope_at_zero),
        f3(p.overshoot_deg),
        f3(p.overshoot_time),
        f3(-1.0 / root_slow),
        f3(p.settling_2pct),
        f4(s.mean_after_reach_deg),
        f4(p.mean_after_reach_deg),
    ));
    d.para(format!(
        "The ideal surfaces alone, started on s = 0 from e(0) = −{} rad with true states and \
         sampled like the simulation, give mean |e| = {}° (PD) and {}° (PID) over {} s, a \
         ratio of {}, the PID surface crossing zero at t = {} s and overshooting by {}° at \
         t = {} s. The reversal of Table 2 is therefore a property of Table 1's surfaces \
         (c1 = {}, c2 = {}), not of the observer or of any value we chose: the PID surface's \
         slow root is {}× slower than the PD surface's −c1, so the PIDSMC cannot converge \
         faster with these gains. (The paper notes that a larger c2 creates overshoot.) The \
         linear replay gives the same ratio ({}), and misses about {} % of each error because \
         the first {} s saturate. The paper's SMC value ({}°) is {}× the ideal PD surface's \
         {}°, while this run's SMC ({}°) adds only the short reaching phase and the observer \
         lag: the paper's loop converged more slowly than its PD surface allows, for a reason \
         it does not report (initial observer or integral states, the shape of the step, the \
         Simulink solver). Nothing in case 1 was chosen by us except the initial state (at \
         rest, observer and integral states zero) and the integration.",
        fmt_num(c1e.step),
        f3(c1e.ideal_pd.mean_abs_deg),
        f3(c1e.ideal_pid.mean_abs_deg),
        fmt_num(run(runs, "case1").scenario.duration),
        f3(c1e.ideal_pid.mean_abs_deg / c1e.ideal_pd.mean_abs_deg),
        opt(c1e.ideal_pid.first_zero),
        f3(c1e.ideal_pid.overshoot_deg),
        f3(c1e.ideal_pid.overshoot_time),
        fmt_num(pid_p.c1),
        fmt_num(c2v),
        f1(pid_p.c1 / root_slow.abs()),
        replays
            .iter()
            .find(|(r, ..)| r.scenario.name == "case1")
            .map_or("—".into(), |(_, _, a, b)| {
                f3(Replay::mean_abs_deg(&b.exact) / Replay::mean_abs_deg(&a.exact))
            }),
        replays
            .iter()
            .find(|(r, ..)| r.scenario.name == "case1")
            .map_or("—".into(), |(_, _, a, _)| f0(
                100.0 * a.relative_exact_mismatch()
            )),
        opt(s.reach_time),
        f6(PAPER_TABLES[0].2),
        f3(PAPER_TABLES[0].2 / c1e.ideal_pd.mean_abs_deg),
        f3(c1e.ideal_pd.mean_abs_deg),
        f6(mean(smc1, 0)),
    ));

    // Cases 2 and 3.
    d.heading(
        2,
        "Cases 2 and 3: a smaller PIDSMC advantage, and smaller errors",
    );
    let (es, obs, ests) = error_split(smc_p, 0.9);
    let (ep, _, estp) = error_split(pid_p, 0.9);
    let gs = gains(smc_p, 0.9);
    let gp = gains(pid_p, 0.9);
    let mut txt = format!(
        "At the disturbance frequency 0.9 rad/s the exact linearisation gives \
         |e/d|_PIDSMC / |e/d|_SMC = {}; the paper's eqs 60/61 give {} with the same \
         parameters. Split e = ê + x̃₁: |x̃₁/d| = {:.3e} for both controllers, while the part \
         the surface shapes is |ê/d| = {:.3e} (SMC) and {:.3e} (PIDSMC), against \
         |e/d| = {:.3e} and {:.3e}. The observer's error, which no sliding surface acts on, \
         sets the floor, so the PID surface's extra zero at p = 0 removes little of the error \
         (eq 60 attributes the zero to the whole e because it assumes the true s is known).",
        f3(ep.norm() / es.norm()),
        f3(gp.paper / gs.paper),
        obs.norm(),
        ests.norm(),
        estp.norm(),
        es.norm(),
        ep.norm(),
    );
    for name in ["case2", "case3"] {
        let (smc, pid) = pair(run(runs, name));
        let t = PAPER_TABLES
            .iter()
            .find(|t| t.0 == name)
            .expect("cases 2 and 3 are tabulated");
        let rep = replays
            .iter()
            .find(|(r, ..)| r.scenario.name == name)
            .expect("replayed");
        let paper_model = match (&rep.2.paper, &rep.3.paper) {
            (Some(a), Some(b)) => format!(
                "; eqs 60/61 driven by the same x₃ give {}",
                f3(Replay::mean_abs_deg(b) / Replay::mean_abs_deg(a))
            ),
            _ => String::new(),
        };
        let why = if name == "case2" {
            format!(
                "The small difference from the steady-state {} is the start-up transient, \
                 which the {} s window includes.",
                f3(ep.norm() / es.norm()),
                fmt_num(run(runs, name).scenario.duration)
            )
        } else {
            format!(
                "Here x₃ = f + d also carries the reference through {}, so the perturbation \
                 is spread over several frequencies rather than one 0.9 rad/s sine.",
                dynamics(&run(runs, name).scenario)
            )
        };
        txt += &format!(
            " In {name} the simulated ratio is {} (exact linearisation driven by the recorded \
             x₃: {}{paper_model}); the paper's is {}. {why}",
            f3(mean(pid, 0) / mean(smc, 0)),
            f3(Replay::mean_abs_deg(&rep.3.exact) / Replay::mean_abs_deg(&rep.2.exact)),
            f3(t.3 / t.2),
        );
    }
    d.para(txt);
    let c2 = run(runs, "case2");
    let (smc2, pid2) = pair(c2);
    let amp = match &c2.scenario.disturbances[0] {
        Signal::Sine { amplitude, .. } => Some(*amplitude),
        _ => None,
    };
    if let Some(a) = amp {
        let t = PAPER_TABLES[1];
        d.para(format!(
            "Magnitudes: the disturbance amplitude ({} rad/s² in case 2) is ours; the paper \
             does not give it. Inside the linear region e scales with x₃, so a different \
             amplitude multiplies both controllers' errors by the same factor and leaves the \
             ratio unchanged. Matching the paper's case-2 values would need an amplitude of \
             {} for the SMC but {} for the PIDSMC: no single amplitude explains both, so the \
             paper's simulation must differ from these equations in some other respect it \
             does not report. Case 3 adds a reference whose slope and sine amplitude are also ours; \
             through x₃ = f + d with {} the reference enters the perturbation \
             (RMS x₃ = {} rad/s² in case 3 against {} in case 2).",
            fmt_num(a),
            f3(a * t.2 / mean(smc2, 0)),
            f3(a * t.3 / mean(pid2, 0)),
            dynamics(&run(runs, "case3").scenario),
            f3(x3_rms(pair(run(runs, "case3")).0, 0).0),
            f3(x3_rms(smc2, 0).0),
        ));
    }

    // Case 4.
    d.heading(2, "Case 4: agreement");
    let c4 = run(runs, "case4");
    let (smc4, pid4) = pair(c4);
    let rep4 = replays
        .iter()
        .find(|(r, ..)| r.scenario.name == "case4")
        .expect("replayed");
    let mut fits = Vec::new();
    if let Signal::Piecewise { breaks, pieces } = &c4.scenario.disturbances[0] {
        let t_end = c4.scenario.duration;
        let mut t0 = 0.0;
        for (i, piece) in pieces.iter().enumerate() {
            let t1 = breaks.get(i).copied().unwrap_or(t_end);
            if let Signal::Sine {
                amplitude, omega, ..
            } = piece
            {
                // Skip the first 40 % of each stretch (the switching transient).
                let from = t0 + 0.4 * (t1 - t0);
                let fit = |r: &ControllerResult| {
                    let rec = recording(r);
                    let e: Vec<f64> = rec.channels[0].iter().map(|s| s.e).collect();
                    sine_amplitude(&rec.times, &e, *omega, from, t1).to_degrees()
                };
                let predicted = |p: &LoopParams| (amplitude * gains(p, *omega).exact).to_degrees();
                fits.push(format!(
                    "at {} rad/s the error amplitude is {}° (SMC) and {}° (PIDSMC), against {}° \
                     and {}° predicted by the exact linearisation for d = {} sin({} t)",
                    fmt_num(*omega),
                    f3(fit(smc4)),
                    f3(fit(pid4)),
                    f3(predicted(smc_p)),
                    f3(predicted(pid_p)),
                    fmt_num(*amplitude),
                    fmt_num(*omega)
                ));
            }
            t0 = t1;
        }
    }
    d.para(format!(
        "The paper calls the two controllers similar at 9 and 24 rad/s (its MF and HF \
         regions). Here PIDSMC/SMC = {}; the exact linearisation gives ratios {} at 9 rad/s \
         and {} at 24 rad/s (eqs 60/61: {} and {}). Fitted over the second part of each \
         stretch, {}. The ESO passes x₃ through a³/(p + a)³ (A31): |x̂₃/x₃| = {} at 9 rad/s and \
         {} at 24 rad/s, so x̂₃ lags and misses most of the 24 rad/s disturbance, as the paper \
         says (Figure 21). With a disturbance of this size the loop leaves its linear \
         region: the reaching law is saturated in {} % of the samples and the observer in {} % \
         (SMC; PIDSMC {} % and {} %), which is why the linear predictions above are only \
         approximate (the error at 24 rad/s is larger than predicted, for both controllers \
         alike). The eq 44 margin is negative ({} and {}): the velocity-estimation error \
         exceeds what K covers, so the reaching condition is not guaranteed, yet the loop \
         stays bounded and the two controllers stay within {} % of each other.",
        f3(mean(pid4, 0) / mean(smc4, 0)),
        f3(gains(pid_p, 9.0).exact / gains(smc_p, 9.0).exact),
        f3(gains(pid_p, 24.0).exact / gains(smc_p, 24.0).exact),
        f3(gains(pid_p, 9.0).paper / gains(smc_p, 9.0).paper),
        f3(gains(pid_p, 24.0).paper / gains(smc_p, 24.0).paper),
        fits.join("; "),
        f3(PaperModel::new(*smc_p).x3hat_over_x3(9.0).norm()),
        f3(PaperModel::new(*smc_p).x3hat_over_x3(24.0).norm()),
        f1(100.0 * rep4.2.reaching_saturated),
        f1(100.0 * rep4.2.observer_saturated),
        f1(100.0 * rep4.3.reaching_saturated),
        f1(100.0 * rep4.3.observer_saturated),
        smc4.metrics[0].stability_margin.map_or("—".into(), f3),
        pid4.metrics[0].stability_margin.map_or("—".into(), f3),
        f1(100.0 * (mean(pid4, 0) / mean(smc4, 0) - 1.0).abs().max(0.001)),
    ));

    // Manipulator.
    d.heading(2, "Manipulator: the PIDSMC is only marginally better");
    let arm = run(runs, "manipulator");
    let (asmc, apid) = pair(arm);
    let mut parts = Vec::new();
    for ch in 0..asmc.metrics.len() {
        let ps = loop_params(asmc, ch);
        let pp = loop_params(apid, ch);
        let rep = replays
            .iter()
            .find(|(r, c, ..)| r.scenario.name == "manipulator" && *c == ch)
            .expect("replayed");
        parts.push(format!(
            "joint {}: PIDSMC/SMC = {} simulated, {} from the exact linearisation driven by the \
             recorded x₃, and |e/d| ratios {} at 0.5 rad/s and {} at 2 rad/s (eqs 60/61: {} and \
             {})",
            ch + 1,
            f4(mean(apid, ch) / mean(asmc, ch)),
            f4(Replay::mean_abs_deg(&rep.3.exact) / Replay::mean_abs_deg(&rep.2.exact)),
            f3(gains(&pp, 0.5).exact / gains(&ps, 0.5).exact),
            f3(gains(&pp, 2.0).exact / gains(&ps, 2.0).exact),
            f3(gains(&pp, 0.5).paper / gains(&ps, 0.5).paper),
            f3(gains(&pp, 2.0).paper / gains(&ps, 2.0).paper),
        ));
    }
    d.para(format!(
        "The paper says the PIDSMC's average error is much smaller on the arm; it gives no \
         numbers, trajectory, link lengths or inertias (ours are listed below). Here: {}. \
         The joint errors come from the part of x₃ (coupling, gravity, the true inverse \
         inertia) that the observer has not yet estimated during the 4 s move, a band of low \
         to middle frequencies where, in the implemented loop, the two surfaces differ by a \
         few per cent at most.",
        parts.join("; ")
    ));
}

fn chosen_values(d: &mut Document, runs: &[ScenarioRun]) {
    d.heading(1, "Values chosen by this project (not in the paper)");
    d.para(
        "Every value below is **ours**; the repository's `docs/choices.md` §1 gives the reason \
         for each. The column \"in this run\" is read from the scenarios that were run. No value \
         was tuned towards the paper's tables.",
    );
    let c1 = &run(runs, "case1").scenario;
    let c2 = &run(runs, "case2").scenario;
    let c3 = &run(runs, "case3").scenario;
    let c4 = &run(runs, "case4").scenario;
    let arm = &run(runs, "manipulator").scenario;
    let mut rows = Vec::new();
    if let Plant::SecondOrder(p) = &c1.plant {
        let f = dynamics(c1);
        rows.push(vec![
            "uncertainty Δf, cases 1-4".into(),
            format!("Δf = 0 (b = {}, {f} as printed)", fmt_num(p.input_gain)),
            "ours: the paper gives no uncertainty model".into(),
        ]);
    }
    let init = |s: &Scenario| {
        let list = |v: &[f64]| v.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>().join(", ");
        format!(
            "positions ({}), velocities ({}); observer and integral states 0",
            list(&s.initial_position),
            list(&s.initial_velocity)
        )
    };
    rows.push(vec![
        "initial state, cases 1-4".into(),
        init(c1),
        "ours".into(),
    ]);
    rows.push(vec![
        "simulation".into(),
        format!(
            "{}; T = {} s; output every {} s",
            integration(c1),
            fmt_num(c1.duration),
            fmt_num(c1.output_step)
        ),
        "ours: the paper's Simulink solver is not reported".into(),
    ]);
    rows.push(vec![
        "case 2 reference".into(),
        describe(&c2.references[0]),
        "ours".into(),
    ]);
    rows.push(vec![
        "case 2 disturbance".into(),
        describe(&c2.disturbances[0]),
        "amplitude ours; 0.9 rad/s sine from the paper".into(),
    ]);
    rows.push(vec![
        "case 3 reference".into(),
        describe(&c3.references[0]),
        "slope and amplitude ours; ramp + 1 rad/s sine from the paper".into(),
    ]);
    rows.push(vec![
        "case 3 disturbance".into(),
        describe(&c3.disturbances[0]),
        "ours".into(),
    ]);
    rows.push(vec![
        "case 4 reference".into(),
        describe(&c4.references[0]),
        "ours".into(),
    ]);
    rows.push(vec![
        "case 4 disturbance".into(),
        describe(&c4.disturbances[0]),
        "amplitude ours; 9 then 24 rad/s, switching at 5 s, from the paper".into(),
    ]);
    if let Plant::TwoLinkArm(a) = &arm.plant {
        rows.push(vec![
            "arm geometry".into(),
            format!(
                "L = ({}) m, lc = ({}) m, I = ({}, {}) kg·m², g = {} m/s², viscous friction \
                 ({}) N·m·s/rad (masses ({}) kg from the paper)",
                pair_text(a.length),
                pair_text(a.com),
                f6(a.inertia[0]),
                f6(a.inertia[1]),
                fmt_num(a.gravity),
                pair_text(a.viscous_friction),
                pair_text(a.mass)
            ),
            "ours (uniform rods)".into(),
        ]);
    }
    for (i, r) in arm.references.iter().enumerate() {
        rows.push(vec![
            format!("arm reference, joint {}", i + 1),
            describe(r),
            "ours: the paper shows a \"polynomial\" (Figure 24)".into(),
        ]);
    }
    rows.push(vec!["arm initial state".into(), init(arm), "ours".into()]);
    d.table(&["item", "in this run", "source"], rows);
}

/// Two values, `0.5, 0.4`.
fn pair_text(v: [f64; 2]) -> String {
    format!("{}, {}", fmt_num(v[0]), fmt_num(v[1]))
}

fn files(d: &mut Document, figures: &[Figure]) {
    d.heading(1, "Files");
    let mut items: Vec<String> = figures
        .iter()
        .map(|f| format!("`{}.png`, `{}.svg`: {}", f.name, f.name, f.title))
        .collect();
    items.push(
        "`metrics.json`: the metrics document of each scenario (`esosmc reproduce --json`)".into(),
    );
    items.push("`report.md`, `report.html`: this report (the HTML embeds the PNG figures)".into());
    d.bullets(items);
}
