//! The report's text: tables and discussion, every number formatted from the
//! runs and the analysis (the paper's values come from [`PAPER_TABLES`]).
//! The parts: number and signal formatting (`format`), and where this run
//! and the paper disagree, with the section that explains it (`disagree`).

mod disagree;
mod format;

use super::evidence::{
    error_split, gains, loop_params, recording, replay_channel, sine_amplitude, step_evidence,
    surface_step, x3_rms, Replay, StepEvidence, SurfaceStep,
};
use super::figures::*;
use super::{Difference, ScenarioRun, SineProbe, FIG5_PARAMS, PAPER_TABLES, SINE_AMPLITUDE};
use crate::lti::paper::{crossover, exact_linearisation, LinearPlant, LoopParams, PaperModel};
use crate::model::plant::Plant;
use crate::model::signal::Signal;
use crate::render::plot::Figure;
use crate::render::report::Document;
use crate::render::table::channel_rows;
use crate::scenario::{Mode, Scenario};
use crate::sim::simulate::ControllerResult;
pub use disagree::differences;
use disagree::*;
use format::*;
pub use format::{describe, fmt_num};

/// A ratio PIDSMC/SMC counts as "similar" within this band.
const SIMILAR: f64 = 0.02;

/// Relative gap between this run's value and the paper's (a ratio PIDSMC/SMC
/// or an error) beyond which the two differ.
pub const DIFFERENCE: f64 = 0.10;

/// The heading of the report's section on the differences from the paper.
pub const DIFFERENCES_HEADING: &str = "Where this run and the paper disagree, and why";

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
    let replays: Vec<ReplayRow> = [(c1, 0), (c2, 0), (c3, 0), (c4, 0), (arm, 0), (arm, 1)]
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
    let evidence = Evidence {
        runs,
        replays: &replays,
        case1: &case1,
        smc_p: &table1,
        pid_p: &table1_pid,
    };
    disagreements(&mut d, &evidence);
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

fn summary(d: &mut Document, runs: &[ScenarioRun], replays: &[ReplayRow], c1e: &Case1) {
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
    summary_why(d, runs, replays, c1e);
}

/// The summary's "Why" paragraph: case 1 from the ideal surfaces, the other
/// runs from the exact linearisation.
fn summary_why(d: &mut Document, runs: &[ScenarioRun], replays: &[ReplayRow], c1e: &Case1) {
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
    FIG22.show(d);
}

/// The metrics of each controller and channel of a run of section 3.1.
fn metrics_table(d: &mut Document, run: &ScenarioRun, unit: &str) {
    let rows = channel_rows(&run.results, |m| {
        let errors = [m.mean_abs_error_deg, m.rms_error_deg, m.max_abs_error_deg];
        let effort = [m.max_abs_control, m.control_tv, m.control_energy];
        let mut cells: Vec<String> = errors.map(f6).into_iter().collect();
        cells.extend(effort.map(f3));
        cells.push(f4(m.x3_rms_estimation_error));
        cells.push(m.stability_margin.map_or("—".into(), f3));
        cells
    });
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
    let figs: [(&str, &[&PaperFigure]); 4] = [
        ("case1", &[&FIG07, &FIG08, &FIG09, &EXTRA_CASE1_REACHING]),
        ("case2", &[&FIG10, &FIG11, &FIG12, &FIG13]),
        ("case3", &[&FIG14, &FIG15, &FIG16, &FIG17, &FIG18]),
        ("case4", &[&FIG19, &FIG20, &FIG21]),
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
        for fig in list {
            fig.show(d);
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
    let rows = channel_rows(&arm.results, |m| {
        let effort = [m.max_abs_control, m.control_tv, m.control_energy];
        let mut cells = vec![f6(m.mean_abs_error_deg), f6(m.max_abs_error_deg)];
        cells.extend(effort.map(f3));
        cells.push(m.stability_margin.map_or("—".into(), f3));
        cells
    });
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
    FIG24.show(d);
    FIG25.show(d);
    FIG26.show(d);
    FIG27.show(d);
    FIG28.show(d);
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
    let rows = vec![
        small_error_row(runs),
        perturbation_row(runs, smc_p, pid_p),
        model_free_row(runs),
    ];
    d.table(&["property", "ESO-based SMC", "ESO-based PIDSMC"], rows);
}

/// Table 6's "small tracking error", judged from every run's mean |e|.
fn small_error_row(runs: &[ScenarioRun]) -> Vec<String> {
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
    vec![
        "Small tracking error".to_string(),
        format!("mean |e|: {}", smc_errs.join(", ")),
        format!(
            "PIDSMC/SMC: {}. Smaller in {smaller}, larger in {larger}, within ±{} % in {similar} \
             of {} runs.",
            pid_cmp.join(", "),
            (SIMILAR * 100.0).round(),
            smaller + larger + similar
        ),
    ]
}

/// Table 6's "effective against perturbation": the observer's error on x₃
/// and the linearised gains at the cases' frequencies.
fn perturbation_row(runs: &[ScenarioRun], smc_p: &LoopParams, pid_p: &LoopParams) -> Vec<String> {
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
    vec![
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
    ]
}

/// Table 6's "model-free": the arm's true inertia and gravity against the
/// one b0 each law knows.
fn model_free_row(runs: &[ScenarioRun]) -> Vec<String> {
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
    vec!["Model-free".to_string(), model_free(asmc), model_free(apid)]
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
    FIG03.show(d);
    FIG05.show(d);
    crossovers(d, smc_p, pid_p);
    gains_table(d, smc_p, pid_p);
    EXTRA_EXACT_VS_PAPER.show(d);
    probes_table(d, probes);
    EXTRA_THEORY_VS_SIMULATION.show(d);
}

/// Where the two controllers' |e/x₃| curves meet, by eqs 60/61 and by the
/// exact linearisation.
fn crossovers(d: &mut Document, smc_p: &LoopParams, pid_p: &LoopParams) {
    let (a, k, eps_o, eps_c, c1, c2) = FIG5_PARAMS;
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
}

/// Table 1's loops at the cases' frequencies: exact and eqs 60/61.
fn gains_table(d: &mut Document, smc_p: &LoopParams, pid_p: &LoopParams) {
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
}

/// The sine probes against the exact linearisation and eqs 60/61.
fn probes_table(d: &mut Document, probes: &[SineProbe]) {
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
    rows.push(vec![
        "initial state, cases 1-4".into(),
        initial_state(c1),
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
    // (item, signal, where its values come from)
    let signals: [(&str, &Signal, &str); 6] = [
        ("case 2 reference", &c2.references[0], "ours"),
        (
            "case 2 disturbance",
            &c2.disturbances[0],
            "amplitude ours; 0.9 rad/s sine from the paper",
        ),
        (
            "case 3 reference",
            &c3.references[0],
            "slope and amplitude ours; ramp + 1 rad/s sine from the paper",
        ),
        ("case 3 disturbance", &c3.disturbances[0], "ours"),
        ("case 4 reference", &c4.references[0], "ours"),
        (
            "case 4 disturbance",
            &c4.disturbances[0],
            "amplitude ours; 9 then 24 rad/s, switching at 5 s, from the paper",
        ),
    ];
    rows.extend(
        signals
            .into_iter()
            .map(|(item, sig, source)| vec![item.into(), describe(sig), source.into()]),
    );
    rows.extend(arm_rows(arm));
    d.table(&["item", "in this run", "source"], rows);
}

/// A scenario's initial state, in words.
fn initial_state(s: &Scenario) -> String {
    let list = |v: &[f64]| v.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>().join(", ");
    format!(
        "positions ({}), velocities ({}); observer and integral states 0",
        list(&s.initial_position),
        list(&s.initial_velocity)
    )
}

/// The rows of [`chosen_values`] for the arm: geometry, references, initial
/// state.
fn arm_rows(arm: &Scenario) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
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
    rows.push(vec![
        "arm initial state".into(),
        initial_state(arm),
        "ours".into(),
    ]);
    rows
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
