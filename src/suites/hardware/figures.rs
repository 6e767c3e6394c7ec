//! The hardware suite's figures: three per hardware run ([`RUN_FIGURES`],
//! named `hw_<run>_<name>`) and two of the discretisation study
//! ([`STUDY_FIGURES`]). Each is one [`FigureDef`] listed once.

use super::HardwareRun;
use crate::analysis::metrics::ChannelMetrics;
use crate::render::plot::{
    controller_color, decimate, Axis, Bars, Content, Figure, Legend, Panel, Series, ACCENT_COLOR,
    SIGNAL_COLOR,
};
use crate::scenario::Scenario;
use crate::sim::runner::ChannelSample;
use crate::sim::simulate::ControllerResult;
use crate::studies::study::StudyDocument;
use crate::suites::figure::FigureDef;

/// A figure drawn once per hardware run.
pub type RunFigure = FigureDef<HardwareRun>;

/// A figure of the discretisation study.
pub type StudyFigure = FigureDef<StudyDocument>;

/// The figures of each hardware run, in the order they are built and shown.
pub const RUN_FIGURES: [&RunFigure; 3] = [&RUN_ERROR, &RUN_CONTROL, &RUN_SUMMARY];

/// The figures of the discretisation study, in the order they are built.
pub const STUDY_FIGURES: [&StudyFigure; 2] = [&STUDY_CONVERGENCE, &STUDY_STABILITY];

/// The tracking error of each channel.
pub const RUN_ERROR: RunFigure = FigureDef {
    name: "error",
    caption: "Tracking error of each channel, four controllers.",
    title: "Tracking error under hardware conditions",
    draw: |name, title, run| {
        let panels = per_channel(run, "tracking error e = y − r", "error (deg)", &|s| {
            s.e.to_degrees()
        });
        Figure::stacked(name, plant_title(title, run), panels)
    },
};

/// The applied input of each channel.
pub const RUN_CONTROL: RunFigure = FigureDef {
    name: "control",
    caption: "Applied input of each channel (after saturation, rate limit and delay).",
    title: "Applied input (after limits and delay)",
    draw: |name, title, run| {
        let unit = "u (input units; N·m for the arm)";
        let panels = per_channel(run, "applied input u", unit, &|s| s.u);
        Figure::stacked(name, plant_title(title, run), panels)
    },
};

/// Error, chattering and effort side by side.
pub const RUN_SUMMARY: RunFigure = FigureDef {
    name: "summary",
    caption: "Error, chattering (Σ|Δu|) and control energy side by side.",
    title: "Error, chattering and effort of the four controllers",
    draw: summary,
};

/// The sampled laws converging to their continuous-time loops.
pub const STUDY_CONVERGENCE: StudyFigure = FigureDef {
    name: "hw_study_convergence",
    caption: "Every sampled law converges to its continuous-time loop as Ts → 0.",
    title: "Discretisation study: sampled-data loop → continuous-time loop as Ts → 0 (case 2)",
    draw: convergence,
};

/// The largest working sample period of each law.
pub const STUDY_STABILITY: StudyFigure = FigureDef {
    name: "hw_study_stability",
    caption: "Largest working Ts of each law, forward Euler beside the exact ZOH observer.",
    title: "Discretisation study: largest sample period at which each law still works (case 2)",
    draw: stability,
};

/// The file stem of a run's figure: `hw_<run>_<name>`.
pub fn stem(run: &HardwareRun, f: &RunFigure) -> String {
    format!("hw_{}_{}", short_name(&run.scenario), f.name)
}

/// The scenario's name without its `hardware-` prefix.
fn short_name(s: &Scenario) -> &str {
    s.name.strip_prefix("hardware-").unwrap_or(&s.name)
}

/// The plant in a few words, for figure titles: the description up to its
/// first comma, its first letter in lower case (`second-order plant`,
/// `two-link arm`) unless it starts an acronym (`UR5 (URDF)`).
fn plant_label(s: &Scenario) -> String {
    let head = s.description.split(',').next().unwrap_or(&s.name).trim();
    let mut c = head.chars();
    match (c.next(), c.clone().next()) {
        (Some(first), Some(second)) if second.is_uppercase() || second.is_ascii_digit() => {
            std::iter::once(first).chain(c).collect()
        }
        (Some(first), _) => first.to_lowercase().chain(c).collect(),
        (None, _) => s.name.clone(),
    }
}

/// `title: <plant>`, the plant in a few words.
fn plant_title(title: &str, run: &HardwareRun) -> String {
    format!("{title}: {}", plant_label(&run.scenario))
}

/// Decimated `(t, f(sample))` points of one channel.
fn trace(r: &ControllerResult, ch: usize, f: impl Fn(&ChannelSample) -> f64) -> Vec<(f64, f64)> {
    let Some(rec) = &r.recording else {
        return Vec::new();
    };
    let pts: Vec<(f64, f64)> = rec
        .times
        .iter()
        .zip(&rec.channels[ch])
        .map(|(t, s)| (*t, f(s)))
        .collect();
    decimate(&pts, 2000)
}

/// One panel per channel of `f(sample)` against time, a line per controller.
fn per_channel(
    run: &HardwareRun,
    what: &str,
    unit: &str,
    f: &dyn Fn(&ChannelSample) -> f64,
) -> Vec<Panel> {
    let plant = &run.scenario.plant;
    (0..plant.channels())
        .map(|c| {
            let series = run
                .results
                .iter()
                .map(|r| {
                    Series::line(r.name.clone(), controller_color(r.kind), trace(r, c, f)).width(2)
                })
                .collect();
            Panel::lines(
                format!("{what}, channel {}", plant.channel_name(c)),
                "time t (s)",
                unit,
                series,
            )
        })
        .collect()
}

/// A bar panel with the default axes and legend.
fn bar_panel(
    title: &str,
    x_label: &str,
    y_label: &str,
    categories: Vec<String>,
    bars: Vec<Bars>,
) -> Panel {
    Panel {
        title: title.to_string(),
        x_label: x_label.into(),
        y_label: y_label.to_string(),
        x_axis: Axis::Linear,
        x_range: None,
        y_range: None,
        legend: Legend::Auto,
        content: Content::Bars { categories, bars },
    }
}

/// One bar per controller and channel of a metric.
fn metric_panel(
    run: &HardwareRun,
    title: &str,
    unit: &str,
    f: &dyn Fn(&ChannelMetrics) -> f64,
) -> Panel {
    let plant = &run.scenario.plant;
    let bars = run
        .results
        .iter()
        .map(|r| Bars {
            label: r.name.clone(),
            color: controller_color(r.kind),
            values: r.metrics.iter().map(|m| Some(f(m))).collect(),
        })
        .collect();
    let categories = (0..plant.channels())
        .map(|c| plant.channel_name(c))
        .collect();
    bar_panel(title, "channel", unit, categories, bars)
}

fn summary(name: &str, title: &str, run: &HardwareRun) -> Figure {
    Figure::grid(
        name,
        plant_title(title, run),
        vec![
            metric_panel(run, "mean |e|", "mean |e| (deg)", &|m| m.mean_abs_error_deg),
            metric_panel(run, "max |e|", "max |e| (deg)", &|m| m.max_abs_error_deg),
            metric_panel(
                run,
                "chattering: Σ|Δu|",
                "control_tv (input units)",
                &|m| m.control_tv,
            ),
            metric_panel(
                run,
                "control energy ∫u² dt",
                "control_energy (input² · s)",
                &|m| m.control_energy,
            ),
        ],
        2,
    )
}

fn convergence(name: &str, title: &str, doc: &StudyDocument) -> Figure {
    // Log-log: plot log10 of the deviation against a log x axis.
    let series = doc
        .convergence
        .iter()
        .map(|c| {
            let pts: Vec<(f64, f64)> = c
                .points
                .iter()
                .map(|p| (p.ts * 1e3, p.max_deviation.to_degrees().log10()))
                .collect();
            let label = format!("{} ({})", c.controller, c.discretisation);
            if c.discretisation == "zoh" {
                Series::dashed(label, controller_color(c.kind), pts)
            } else {
                Series::line(label, controller_color(c.kind), pts)
            }
        })
        .collect();
    Figure::stacked(
        name,
        title,
        vec![Panel::lines(
            "max |y_Ts − y_continuous| (solid: forward Euler, dashed: exact ZOH observer)",
            "sample period Ts (ms)",
            "log10 of the deviation (deg)",
            series,
        )
        .log_x()],
    )
}

fn stability(name: &str, title: &str, doc: &StudyDocument) -> Figure {
    let controllers: Vec<String> = doc
        .stability
        .iter()
        .filter(|l| l.discretisation == "forward-euler")
        .map(|l| l.controller.clone())
        .collect();
    let bars = [
        ("forward-euler", "forward Euler", SIGNAL_COLOR),
        ("zoh", "exact ZOH observer", ACCENT_COLOR),
    ]
    .into_iter()
    .map(|(d, label, color)| Bars {
        label: label.into(),
        color,
        values: controllers
            .iter()
            .map(|name| {
                doc.stability
                    .iter()
                    .find(|l| &l.controller == name && l.discretisation == d)
                    .and_then(|l| l.largest_stable_ts)
                    .map(|v| v * 1e3)
            })
            .collect(),
    })
    .collect();
    Figure::stacked(
        name,
        title,
        vec![bar_panel(
            "largest working Ts",
            "controller",
            "Ts (ms)",
            controllers,
            bars,
        )],
    )
}
