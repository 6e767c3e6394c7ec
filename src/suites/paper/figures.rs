//! Every figure of the reproduction, built from the runs and the analysis.
//! Names follow the paper's figure numbers (`fig07_case1_error`); the
//! analysis figures start with `extra_`.
//!
//! Each figure is one [`FigureDef`] constant (its name, its caption, how it is
//! drawn) listed once in [`FIGURES`]; the report places it by that constant.

use super::evidence::{recording, replay_channel};
use super::{PaperResults, ScenarioRun, SineProbe, FIG5_PARAMS, PAPER_TABLES};
use crate::lti::paper::{
    exact_linearisation, logspace, Bode, LinearPlant, LoopParams, PaperModel, StateSpace,
};
use crate::render::plot::{
    controller_color, darken, lighten, Bars, Content, Figure, Legend, LineKind, Panel, Series,
    ACCENT_COLOR, SIGNAL_COLOR,
};
use crate::sim::runner::ChannelSample;
use crate::sim::simulate::ControllerResult;
use crate::suites::figure::FigureDef;
use num_complex::Complex64;
use plotters::style::RGBColor;

/// A figure of the paper suite.
pub type PaperFigure = FigureDef<PaperResults>;

/// Every figure of the paper suite, in the order they are built.
pub const FIGURES: &[&PaperFigure] = &[
    &FIG03,
    &FIG05,
    &FIG07,
    &FIG08,
    &FIG09,
    &FIG10,
    &FIG11,
    &FIG12,
    &FIG13,
    &FIG14,
    &FIG15,
    &FIG16,
    &FIG17,
    &FIG18,
    &FIG19,
    &FIG20,
    &FIG21,
    &FIG22,
    &FIG24,
    &FIG25,
    &FIG26,
    &FIG27,
    &FIG28,
    &EXTRA_EXACT_VS_PAPER,
    &EXTRA_THEORY_VS_SIMULATION,
    &EXTRA_CASE1_REACHING,
    &EXTRA_LINEAR_REPLAY,
];

/// Every figure of [`FIGURES`], built from the runs and the probes.
pub fn all(results: &PaperResults) -> Vec<Figure> {
    FIGURES.iter().map(|f| f.build(results)).collect()
}

/// Figure 3: s/x₃ (eq 53) with the paper's parameters.
pub const FIG03: PaperFigure = FigureDef {
    name: "fig03_bode_s_over_x3",
    caption: "Figure 3: s/x₃ (eq 53), the paper's parameters",
    title: "Figure 3: s/x₃ (eq 53)",
    draw: |name, title, _| fig03(name, title),
};

/// Figure 5: e/x₃ of both controllers (eqs 60, 61).
pub const FIG05: PaperFigure = FigureDef {
    name: "fig05_bode_e_over_x3",
    caption: "Figure 5: e/x₃ of both controllers (eqs 60, 61), the paper's parameters",
    title: "Figure 5: e/x₃ (eqs 60, 61)",
    draw: |name, title, _| fig05(name, title),
};

/// Figure 7: tracking error, case 1.
pub const FIG07: PaperFigure = FigureDef {
    name: "fig07_case1_error",
    caption: "Figure 7: tracking error, case 1",
    title: "Figure 7: tracking error, case 1 (1 rad step)",
    draw: |name, title, r| error_fig(name, title, r.run("case1"), 0, 1.0),
};

/// Figure 8: control inputs, case 1.
pub const FIG08: PaperFigure = FigureDef {
    name: "fig08_case1_control",
    caption: "Figure 8: control inputs, case 1",
    title: "Figure 8: control input, case 1",
    draw: |name, title, r| control_fig(name, title, r.run("case1")),
};

/// Figure 9: states and estimates, case 1.
pub const FIG09: PaperFigure = FigureDef {
    name: "fig09_case1_states",
    caption: "Figure 9: actual and ESO-estimated states, case 1",
    title: "Figure 9: actual vs ESO-estimated states, case 1",
    draw: |name, title, r| states_fig(name, title, r.run("case1")),
};

/// Figure 10: disturbance, case 2.
pub const FIG10: PaperFigure = FigureDef {
    name: "fig10_case2_disturbance",
    caption: "Figure 10: disturbance, case 2",
    title: "Figure 10: disturbance d(t), case 2",
    draw: |name, title, r| signal_fig(name, title, r.run("case2"), false),
};

/// Figure 11: tracking error, case 2.
pub const FIG11: PaperFigure = FigureDef {
    name: "fig11_case2_error",
    caption: "Figure 11: tracking error, case 2",
    title: "Figure 11: tracking error, case 2",
    draw: |name, title, r| error_fig(name, title, r.run("case2"), 0, 1.0),
};

/// Figure 12: control inputs, case 2.
pub const FIG12: PaperFigure = FigureDef {
    name: "fig12_case2_control",
    caption: "Figure 12: control inputs, case 2",
    title: "Figure 12: control input, case 2",
    draw: |name, title, r| control_fig(name, title, r.run("case2")),
};

/// Figure 13: states, estimates and perturbation, case 2.
pub const FIG13: PaperFigure = FigureDef {
    name: "fig13_case2_states",
    caption: "Figure 13: actual and estimated states and perturbation, case 2",
    title: "Figure 13: actual vs estimated states and perturbation x₃, case 2",
    draw: |name, title, r| states_fig(name, title, r.run("case2")),
};

/// Figure 14: reference, case 3.
pub const FIG14: PaperFigure = FigureDef {
    name: "fig14_case3_reference",
    caption: "Figure 14: reference, case 3",
    title: "Figure 14: reference r(t), case 3",
    draw: |name, title, r| signal_fig(name, title, r.run("case3"), true),
};

/// Figure 15: disturbance, case 3.
pub const FIG15: PaperFigure = FigureDef {
    name: "fig15_case3_disturbance",
    caption: "Figure 15: disturbance, case 3",
    title: "Figure 15: disturbance d(t), case 3",
    draw: |name, title, r| signal_fig(name, title, r.run("case3"), false),
};

/// Figure 16: tracking error, case 3.
pub const FIG16: PaperFigure = FigureDef {
    name: "fig16_case3_error",
    caption: "Figure 16: tracking error, case 3",
    title: "Figure 16: tracking error, case 3",
    draw: |name, title, r| error_fig(name, title, r.run("case3"), 0, 1.0),
};

/// Figure 17: control inputs, case 3.
pub const FIG17: PaperFigure = FigureDef {
    name: "fig17_case3_control",
    caption: "Figure 17: control inputs, case 3",
    title: "Figure 17: control input, case 3",
    draw: |name, title, r| control_fig(name, title, r.run("case3")),
};

/// Figure 18: states, estimates and perturbation, case 3.
pub const FIG18: PaperFigure = FigureDef {
    name: "fig18_case3_states",
    caption: "Figure 18: actual and estimated states and perturbation, case 3",
    title: "Figure 18: actual vs estimated states and perturbation x₃, case 3",
    draw: |name, title, r| states_fig(name, title, r.run("case3")),
};

/// Figure 19: disturbance, case 4.
pub const FIG19: PaperFigure = FigureDef {
    name: "fig19_case4_disturbance",
    caption: "Figure 19: disturbance, case 4",
    title: "Figure 19: disturbance d(t), case 4 (9 rad/s, then 24 rad/s)",
    draw: |name, title, r| signal_fig(name, title, r.run("case4"), false),
};

/// Figure 20: tracking error, case 4.
pub const FIG20: PaperFigure = FigureDef {
    name: "fig20_case4_error",
    caption: "Figure 20: tracking error, case 4",
    title: "Figure 20: tracking error, case 4",
    draw: |name, title, r| error_fig(name, title, r.run("case4"), 0, 1.0),
};

/// Figure 21: states, estimates and perturbation, case 4.
pub const FIG21: PaperFigure = FigureDef {
    name: "fig21_case4_states",
    caption: "Figure 21: actual and estimated states and perturbation, case 4",
    title: "Figure 21: actual vs estimated states and perturbation x₃, case 4",
    draw: |name, title, r| states_fig(name, title, r.run("case4")),
};

/// Figure 22: the average errors beside the paper's.
pub const FIG22: PaperFigure = FigureDef {
    name: "fig22_average_errors",
    caption: "Figure 22: absolute average errors of this run beside the paper's",
    title: "Figure 22: absolute average error, this reproduction beside the paper",
    draw: fig22,
};

/// Figure 24: the arm's references.
pub const FIG24: PaperFigure = FigureDef {
    name: "fig24_arm_reference",
    caption: "Figure 24: reference trajectory of each joint",
    title: "Figure 24: reference trajectory of each joint (quintic, then held)",
    draw: |name, title, r| fig24(name, title, r.run("manipulator")),
};

/// Figure 25: tracking error of joint 1.
pub const FIG25: PaperFigure = FigureDef {
    name: "fig25_arm_q1_error",
    caption: "Figure 25: tracking error of joint 1, with the average errors",
    title: "Figure 25: tracking error of joint 1 (manipulator)",
    draw: |name, title, r| error_fig(name, title, r.run("manipulator"), 0, 0.5),
};

/// Figure 26: torque of joint 1.
pub const FIG26: PaperFigure = FigureDef {
    name: "fig26_arm_q1_torque",
    caption: "Figure 26: torque of joint 1",
    title: "Figure 26: torque of joint 1",
    draw: |name, title, r| torque_fig(name, title, r.run("manipulator"), 0),
};

/// Figure 27: tracking error of joint 2.
pub const FIG27: PaperFigure = FigureDef {
    name: "fig27_arm_q2_error",
    caption: "Figure 27: tracking error of joint 2, with the average errors",
    title: "Figure 27: tracking error of joint 2 (manipulator)",
    draw: |name, title, r| error_fig(name, title, r.run("manipulator"), 1, 0.5),
};

/// Figure 28: torque of joint 2.
pub const FIG28: PaperFigure = FigureDef {
    name: "fig28_arm_q2_torque",
    caption: "Figure 28: torque of joint 2",
    title: "Figure 28: torque of joint 2",
    draw: |name, title, r| torque_fig(name, title, r.run("manipulator"), 1),
};

/// The exact linearisation against the paper's eqs 60/61.
pub const EXTRA_EXACT_VS_PAPER: PaperFigure = FigureDef {
    name: "extra_exact_vs_paper",
    caption: "Exact linearisation of the implemented loop (lines) vs the paper's eqs 60/61 (dashed), Table 1 parameters",
    title: "Exact linearisation vs the paper's eqs 60/61 (Table 1: a = 15, K = 50, c1 = 5, c2 = 2.5)",
    draw: |name, title, r| extra_exact_vs_paper(name, title, r.run("case2")),
};

/// The sine probes against theory.
pub const EXTRA_THEORY_VS_SIMULATION: PaperFigure = FigureDef {
    name: "extra_theory_vs_simulation",
    caption: "|e/d| simulated (markers) vs the exact linearisation (lines) and eqs 60/61 (dashed)",
    title: "Theory vs simulation: the loop's response to a small sine disturbance",
    draw: |name, title, r| extra_theory_vs_simulation(name, title, &r.probes),
};

/// Case 1's reaching phase.
pub const EXTRA_CASE1_REACHING: PaperFigure = FigureDef {
    name: "extra_case1_reaching",
    caption: "Case 1: the reaching phase (ŝ) and the PID surface's integral state z",
    title: "Case 1: reaching phase and the PID surface's integral state",
    draw: |name, title, r| extra_case1_reaching(name, title, r.run("case1")),
};

/// The simulated error against the linear replay.
pub const EXTRA_LINEAR_REPLAY: PaperFigure = FigureDef {
    name: "extra_linear_replay",
    caption: "Simulated error (wide lines) and the exact linearisation driven by the recorded x₃ (dashed)",
    title: "Simulated error vs the exact linearisation driven by the recorded x₃(t)",
    draw: extra_linear_replay,
};

const T_LABEL: &str = "time t (s)";
const W_LABEL: &str = "angular frequency ω (rad/s)";

/// A short name for legends: `SMC` or `PIDSMC` by kind, else the name.
pub fn short(r: &ControllerResult) -> String {
    match r.kind {
        "eso-smc" => "ESO-based SMC".into(),
        "eso-pidsmc" => "ESO-based PIDSMC".into(),
        _ => r.name.clone(),
    }
}

fn color(r: &ControllerResult) -> RGBColor {
    controller_color(r.kind)
}

/// Line width by controller kind: the SMC wider, so that it shows where the
/// PIDSMC's curve lies on top of it.
fn width(kind: &str) -> u32 {
    if kind == "eso-smc" {
        6
    } else {
        3
    }
}

/// `(t, f(sample))` over the recording of channel `ch`.
fn ts(r: &ControllerResult, ch: usize, f: impl Fn(&ChannelSample) -> f64) -> Vec<(f64, f64)> {
    let rec = recording(r);
    rec.times
        .iter()
        .zip(&rec.channels[ch])
        .map(|(t, s)| (*t, f(s)))
        .collect()
}

fn db(z: Complex64) -> f64 {
    20.0 * z.norm().log10()
}

/// The y span of series restricted to `t ≥ from`.
fn span(series: &[Series], from: f64) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in series {
        for p in s.points.iter().filter(|p| p.0 >= from && p.1.is_finite()) {
            lo = lo.min(p.1);
            hi = hi.max(p.1);
        }
    }
    (lo, hi)
}

/// The panel, and a detail panel for `t ≥ from` when that part spans less
/// than 40 % of the whole.
fn with_detail(panel: Panel, from: f64) -> Vec<Panel> {
    let Content::Lines(series) = &panel.content else {
        return vec![panel];
    };
    let (lo, hi) = span(series, f64::NEG_INFINITY);
    let (dlo, dhi) = span(series, from);
    if dhi.partial_cmp(&dlo) != Some(std::cmp::Ordering::Greater) || (dhi - dlo) >= 0.4 * (hi - lo)
    {
        return vec![panel];
    }
    let pad = 0.08 * (dhi - dlo);
    let t_end = series
        .iter()
        .flat_map(|s| s.points.last().map(|p| p.0))
        .fold(from, f64::max);
    let mut detail = panel.clone();
    detail.title = format!("Detail, t ≥ {from} s");
    detail = detail.x_range(from, t_end).y_range(dlo - pad, dhi + pad);
    vec![panel, detail]
}

fn fig5_params(c2: Option<f64>) -> LoopParams {
    let (a, k, eps_o, eps_c, c1, c2v) = FIG5_PARAMS;
    LoopParams::from_bandwidth(a, k, eps_o, eps_c, c1, c2.map(|_| c2v))
}

/// Bode magnitude (dB) and phase panels of labelled responses.
fn bode_panels(
    omega: &[f64],
    curves: Vec<(String, RGBColor, LineKind, u32, Vec<Complex64>)>,
    what: &str,
) -> Vec<Panel> {
    let mut mag = Vec::new();
    let mut phase = Vec::new();
    for (label, color, kind, width, h) in curves {
        let bode = Bode::from_response(&h);
        let m: Vec<(f64, f64)> = omega.iter().zip(&h).map(|(w, z)| (*w, db(*z))).collect();
        let p: Vec<(f64, f64)> = omega.iter().copied().zip(bode.phase_deg).collect();
        let mk = |label: &str, pts| Series {
            kind,
            width,
            ..Series::line(label, color, pts)
        };
        mag.push(mk(&label, m));
        phase.push(mk(&label, p));
    }
    vec![
        Panel::lines(
            format!("Magnitude of {what}"),
            W_LABEL,
            "magnitude (dB)",
            mag,
        )
        .log_x(),
        Panel::lines(format!("Phase of {what}"), W_LABEL, "phase (deg)", phase).log_x(),
    ]
}

fn fig03(name: &str, title: &str) -> Figure {
    let omega = logspace(1e-2, 1e4, 400);
    let m = PaperModel::new(fig5_params(Some(2.5)));
    let h: Vec<Complex64> = omega.iter().map(|&w| m.s_over_x3(w)).collect();
    let (a, k, eps_o, eps_c, _, _) = FIG5_PARAMS;
    Figure::stacked(
        name,
        format!("{title}, a = {a}, K = {k}, εo = {eps_o}, εc = {eps_c}"),
        bode_panels(
            &omega,
            vec![("s/x₃, eq 53".into(), SIGNAL_COLOR, LineKind::Solid, 3, h)],
            "s/x₃",
        ),
    )
}

fn fig05(name: &str, title: &str) -> Figure {
    let omega = logspace(1e-2, 1e4, 400);
    let curves = [
        ("eso-smc", None, "eq 61"),
        ("eso-pidsmc", Some(2.5), "eq 60"),
    ]
    .into_iter()
    .map(|(kind, c2, eq)| {
        let m = PaperModel::new(fig5_params(c2));
        let name = if c2.is_some() {
            "ESO-based PIDSMC"
        } else {
            "ESO-based SMC"
        };
        (
            format!("{name}, {eq}"),
            controller_color(kind),
            if c2.is_some() {
                LineKind::Dashed
            } else {
                LineKind::Solid
            },
            width(kind),
            omega.iter().map(|&w| m.e_over_x3(w)).collect(),
        )
    })
    .collect();
    let (a, k, eps_o, eps_c, c1, c2) = FIG5_PARAMS;
    Figure::stacked(
        name,
        format!("{title}, a = {a}, K = {k}, c1 = {c1}, c2 = {c2}, εo = {eps_o}, εc = {eps_c}"),
        bode_panels(&omega, curves, "e/x₃"),
    )
}

fn error_fig(name: &str, title: &str, run: &ScenarioRun, ch: usize, detail_from: f64) -> Figure {
    let series = run
        .results
        .iter()
        .map(|r| {
            Series::line(
                format!(
                    "{}: mean |e| = {:.6}°",
                    short(r),
                    r.metrics[ch].mean_abs_error_deg
                ),
                color(r),
                ts(r, ch, |s| s.e.to_degrees()),
            )
            .width(width(r.kind))
        })
        .collect();
    let ch_name = &run.results[0].metrics[ch].channel;
    let panel = Panel::lines(
        format!("Tracking error of {ch_name}, both controllers"),
        T_LABEL,
        format!("error e = {ch_name} − r (deg)"),
        series,
    );
    Figure::stacked(name, title, with_detail(panel, detail_from))
}

fn control_fig(name: &str, title: &str, run: &ScenarioRun) -> Figure {
    let series = run
        .results
        .iter()
        .map(|r| {
            Series::line(
                format!(
                    "{}: max |u| = {:.3}",
                    short(r),
                    r.metrics[0].max_abs_control
                ),
                color(r),
                ts(r, 0, |s| s.u),
            )
            .width(width(r.kind))
        })
        .collect();
    let panel = Panel::lines(
        "Control input of both controllers",
        T_LABEL,
        "control input u (rad/s², b = 1)",
        series,
    );
    Figure::stacked(name, title, with_detail(panel, 0.5))
}

fn torque_fig(name: &str, title: &str, run: &ScenarioRun, ch: usize) -> Figure {
    let series = run
        .results
        .iter()
        .map(|r| {
            Series::line(
                format!(
                    "{}: max |τ| = {:.3} N·m",
                    short(r),
                    r.metrics[ch].max_abs_control
                ),
                color(r),
                ts(r, ch, |s| s.u),
            )
            .width(width(r.kind))
        })
        .collect();
    let panel = Panel::lines(
        format!("Torque τ{} of both controllers", ch + 1),
        T_LABEL,
        format!("joint torque τ{} (N·m)", ch + 1),
        series,
    );
    Figure::stacked(name, title, with_detail(panel, 0.5))
}

fn states_fig(name: &str, title: &str, run: &ScenarioRun) -> Figure {
    type Pick = fn(&ChannelSample) -> (f64, f64);
    let rows: [(&str, &str, Pick); 3] = [
        ("x₁ and its estimate", "position x₁ (rad)", |s| {
            (s.y, s.terms.xhat.x1)
        }),
        ("x₂ and its estimate", "velocity x₂ (rad/s)", |s| {
            (s.velocity, s.terms.xhat.x2)
        }),
        (
            "perturbation x₃ and its estimate",
            "perturbation x₃ (rad/s²)",
            |s| (s.x3, s.terms.xhat.x3),
        ),
    ];
    let mut panels = Vec::new();
    for (what, y_label, pick) in rows {
        for r in &run.results {
            let c = color(r);
            let actual = ts(r, 0, |s| pick(s).0);
            let est = ts(r, 0, |s| pick(s).1);
            panels.push(Panel::lines(
                format!("{}: {what}", short(r)),
                T_LABEL,
                y_label,
                vec![
                    Series::line(
                        format!("{}: actual state", short(r)),
                        lighten(c, 0.25),
                        actual,
                    )
                    .width(4),
                    Series::dashed(format!("{}: ESO estimate", short(r)), darken(c, 0.55), est)
                        .width(2),
                ],
            ));
        }
    }
    let mut f = Figure::grid(name, title, panels, 2);
    f.size.1 = 1500;
    f
}

/// The reference (`reference = true`) or disturbance of channel 0.
fn signal_fig(name: &str, title: &str, run: &ScenarioRun, reference: bool) -> Figure {
    let s = &run.scenario;
    let sig = if reference {
        &s.references[0]
    } else {
        &s.disturbances[0]
    };
    let times = &recording(&run.results[0]).times;
    let pts: Vec<(f64, f64)> = times.iter().map(|&t| (t, sig.value(t))).collect();
    let (label, y_label, c) = if reference {
        ("reference r(t)", "reference r (rad)", SIGNAL_COLOR)
    } else {
        ("disturbance d(t)", "disturbance d (rad/s²)", ACCENT_COLOR)
    };
    Figure::stacked(
        name,
        title,
        vec![Panel::lines(
            format!("{}: {}", s.name, s.description),
            T_LABEL,
            y_label,
            vec![Series::line(label, c, pts)],
        )],
    )
}

fn fig22(name: &str, title: &str, results: &PaperResults) -> Figure {
    let mut panels = Vec::new();
    for case in ["case1", "case2", "case3", "case4"] {
        let r = results.run(case);
        let paper = PAPER_TABLES.iter().find(|t| t.0 == case);
        let mut bars = Vec::new();
        for (kind, idx) in [("eso-smc", 0), ("eso-pidsmc", 1)] {
            let Some(res) = r.by_kind(kind) else { continue };
            let pv = paper.map(|t| if idx == 0 { t.2 } else { t.3 });
            bars.push(Bars {
                label: short(res),
                color: controller_color(kind),
                values: vec![Some(res.metrics[0].mean_abs_error_deg), pv],
            });
        }
        let title = match paper {
            Some(t) => format!("{case} ({})", t.1),
            None => format!("{case} (paper: not tabulated)"),
        };
        panels.push(Panel {
            title,
            x_label: "source".into(),
            y_label: "absolute average error (deg)".into(),
            x_axis: crate::render::plot::Axis::Linear,
            x_range: None,
            y_range: None,
            legend: Legend::Auto,
            content: Content::Bars {
                categories: vec!["this reproduction".into(), "paper".into()],
                bars,
            },
        });
    }
    let mut f = Figure::grid(name, title, panels, 2);
    f.size.1 = 1200;
    f
}

fn fig24(name: &str, title: &str, arm: &ScenarioRun) -> Figure {
    let times = &recording(&arm.results[0]).times;
    let colors = [SIGNAL_COLOR, ACCENT_COLOR];
    let series = arm
        .scenario
        .references
        .iter()
        .enumerate()
        .map(|(i, sig)| {
            Series::line(
                format!("joint {}: r{}(t)", i + 1, i + 1),
                colors[i % 2],
                times.iter().map(|&t| (t, sig.value(t))).collect(),
            )
        })
        .collect();
    Figure::stacked(
        name,
        title,
        vec![Panel::lines(
            "Joint references",
            T_LABEL,
            "joint angle reference (rad)",
            series,
        )],
    )
}

fn extra_exact_vs_paper(name: &str, title: &str, case: &ScenarioRun) -> Figure {
    let omega = logspace(1e-2, 1e3, 400);
    let mut curves = Vec::new();
    for r in &case.results {
        let Some(sm) = r.params[0].sliding_mode() else {
            continue;
        };
        let p = LoopParams::from_channel(sm);
        let ss = exact_linearisation(&p, &LinearPlant::nominal(p.b0));
        let m = PaperModel::new(p);
        let c = color(r);
        curves.push((
            format!("{}: e/d exact linearisation", short(r)),
            c,
            LineKind::Solid,
            width(r.kind),
            omega.iter().map(|&w| ss.response(w)).collect(),
        ));
        curves.push((
            format!(
                "{}: e/x₃ paper (eq {})",
                short(r),
                if p.c2.is_some() { 60 } else { 61 }
            ),
            darken(c, 0.45),
            LineKind::Dashed,
            3,
            omega.iter().map(|&w| m.e_over_x3(w)).collect(),
        ));
    }
    let mut panels = bode_panels(&omega, curves, "e/x₃ (Table 1 parameters)");
    // The cases' disturbance frequencies as vertical guides.
    for panel in &mut panels {
        if let Content::Lines(series) = &mut panel.content {
            let (lo, hi) = span(series, f64::NEG_INFINITY);
            for (i, w) in [0.9, 9.0, 24.0].into_iter().enumerate() {
                series.push(Series {
                    label: (i == 0).then(|| "case frequencies 0.9, 9, 24 rad/s".to_string()),
                    width: 2,
                    ..Series::dashed("", RGBColor(150, 150, 150), vec![(w, lo), (w, hi)])
                });
            }
        }
    }
    Figure::stacked(name, title, panels)
}

fn extra_theory_vs_simulation(name: &str, title: &str, probes: &[SineProbe]) -> Figure {
    let omega = logspace(5e-2, 2e2, 300);
    let mut mag = Vec::new();
    let mut phase = Vec::new();
    for probe in probes {
        let (m, p) = probe_series(probe, &omega);
        mag.extend(m);
        phase.extend(p);
    }
    Figure::stacked(
        name,
        title,
        vec![
            Panel::lines("Gain |e/d| (Table 1 parameters)", W_LABEL, "gain (dB)", mag).log_x(),
            Panel::lines("Phase of e relative to d", W_LABEL, "phase (deg)", phase).log_x(),
        ],
    )
}

/// The gain and phase series of one probed controller: the exact
/// linearisation, the paper's eq 60/61 and the simulated points.
fn probe_series(probe: &SineProbe, omega: &[f64]) -> (Vec<Series>, Vec<Series>) {
    let mut mag = Vec::new();
    let mut phase = Vec::new();
    let p = probe.params;
    let c = controller_color(probe.kind);
    let name = if p.c2.is_some() {
        "ESO-based PIDSMC"
    } else {
        "ESO-based SMC"
    };
    let ss = exact_linearisation(&p, &LinearPlant::nominal(p.b0));
    let m = PaperModel::new(p);
    let exact: Vec<Complex64> = omega.iter().map(|&w| ss.response(w)).collect();
    let paper: Vec<Complex64> = omega.iter().map(|&w| m.e_over_x3(w)).collect();
    let be = Bode::from_response(&exact);
    let bp = Bode::from_response(&paper);
    mag.push(Series::line(
        format!("{name}: exact linearisation"),
        c,
        omega
            .iter()
            .zip(&exact)
            .map(|(w, z)| (*w, db(*z)))
            .collect(),
    ));
    mag.push(Series::dashed(
        format!("{name}: paper eq {}", if p.c2.is_some() { 60 } else { 61 }),
        darken(c, 0.45),
        omega
            .iter()
            .zip(&paper)
            .map(|(w, z)| (*w, db(*z)))
            .collect(),
    ));
    phase.push(Series::line(
        format!("{name}: exact linearisation"),
        c,
        omega
            .iter()
            .copied()
            .zip(be.phase_deg.iter().copied())
            .collect(),
    ));
    phase.push(Series::dashed(
        format!("{name}: paper eq {}", if p.c2.is_some() { 60 } else { 61 }),
        darken(c, 0.45),
        omega
            .iter()
            .copied()
            .zip(bp.phase_deg.iter().copied())
            .collect(),
    ));
    let sim_mag: Vec<(f64, f64)> = probe
        .fits
        .iter()
        .map(|f| (f.omega, 20.0 * f.gain.log10()))
        .collect();
    // The fitted phase, shifted by whole turns next to the exact curve.
    let sim_phase: Vec<(f64, f64)> = probe
        .fits
        .iter()
        .map(|f| (f.omega, unwrapped_phase(&ss, omega, f.omega, f.phase_deg)))
        .collect();
    let radius = if p.c2.is_some() { 7 } else { 13 };
    mag.push(Series::markers(format!("{name}: simulated (sine fit)"), c, sim_mag).width(radius));
    phase
        .push(Series::markers(format!("{name}: simulated (sine fit)"), c, sim_phase).width(radius));
    (mag, phase)
}

/// A fitted phase (deg) at `w`, shifted by whole turns next to the exact
/// linearisation's phase there (unwrapped along `omega` up to `w`).
fn unwrapped_phase(ss: &StateSpace, omega: &[f64], w: f64, phase_deg: f64) -> f64 {
    let reference = Bode::from_response(
        &omega
            .iter()
            .take_while(|&&v| v <= w)
            .map(|&v| ss.response(v))
            .chain(std::iter::once(ss.response(w)))
            .collect::<Vec<_>>(),
    )
    .phase_deg
    .last()
    .copied()
    .unwrap_or(0.0);
    let turns = ((reference - phase_deg) / 360.0).round();
    phase_deg + 360.0 * turns
}

fn extra_case1_reaching(name: &str, title: &str, case: &ScenarioRun) -> Figure {
    let s_hat = case
        .results
        .iter()
        .map(|r| Series::line(short(r), color(r), ts(r, 0, |s| s.terms.s_hat)).width(width(r.kind)))
        .collect();
    let z = case
        .results
        .iter()
        .filter(|r| r.params[0].sliding_mode().is_some_and(|p| p.c2.is_some()))
        .map(|r| Series::line(short(r), color(r), ts(r, 0, |s| s.terms.z)))
        .collect();
    let eps_c = case.results[0].params[0]
        .sliding_mode()
        .map_or(1.0, |p| p.eps_c);
    let mut s_panel = Panel::lines(
        format!("Estimated sliding variable ŝ, first 1.5 s (boundary layer |ŝ| < εc = {eps_c})"),
        T_LABEL,
        "ŝ (rad/s)",
        s_hat,
    )
    .x_range(0.0, 1.5);
    if let Content::Lines(series) = &mut s_panel.content {
        for (i, v) in [eps_c, -eps_c].into_iter().enumerate() {
            series.push(Series {
                label: (i == 0).then(|| "±εc".to_string()),
                width: 2,
                ..Series::dashed("", RGBColor(150, 150, 150), vec![(0.0, v), (10.0, v)])
            });
        }
    }
    Figure::stacked(
        name,
        title,
        vec![
            s_panel,
            Panel::lines(
                "Integral state z = ∫ê dt (PID surface only)",
                T_LABEL,
                "z (rad·s)",
                z,
            ),
        ],
    )
}

fn extra_linear_replay(name: &str, title: &str, results: &PaperResults) -> Figure {
    let mut panels = Vec::new();
    for case in ["case2", "case3", "case4", "manipulator"] {
        let (run, ch) = (results.run(case), 0);
        let mut series = Vec::new();
        for r in &run.results {
            let rep = replay_channel(&run.scenario, r, ch);
            let t = &recording(r).times;
            let c = color(r);
            let deg = |v: &[f64]| -> Vec<(f64, f64)> {
                t.iter().zip(v).map(|(t, e)| (*t, e.to_degrees())).collect()
            };
            series.push(
                Series::line(
                    format!("{}: simulated", short(r)),
                    lighten(c, 0.2),
                    deg(&rep.simulated),
                )
                .width(5),
            );
            series.push(
                Series::dashed(
                    format!("{}: exact linearisation", short(r)),
                    darken(c, 0.55),
                    deg(&rep.exact),
                )
                .width(2),
            );
        }
        let ch_name = &run.results[0].metrics[ch].channel;
        panels.push(Panel::lines(
            format!("{}, {ch_name}", run.scenario.name),
            T_LABEL,
            format!("error of {ch_name} (deg)"),
            series,
        ));
    }
    let mut f = Figure::grid(name, title, panels, 2);
    f.size.1 = 1200;
    f
}
