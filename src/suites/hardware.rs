//! The hardware suite (`esosmc reproduce --suite hardware`): the four
//! controllers (ESO-based SMC and PIDSMC, PID, linear ADRC) on the paper's
//! plants under the conditions of real hardware, and the discretisation study,
//! with their tables, figures and report.
//!
//! Every number in the report comes from the run that writes it.

use crate::render::output::{metrics_document, StagedDir};
use crate::render::plot::{controller_color, Bars, Content, Figure, Legend, Panel, Series};
use crate::render::report::Document;
use crate::scenario::{ChannelParams, Scenario};
use crate::sim::simulate::{run_all, ControllerResult, Keep};
use crate::studies::study::{study, StudyDocument};
use crate::suites::paper::ReproduceError;
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::Path;

/// The embedded hardware scenarios and the study scenario, with their paths.
pub const HARDWARE_SCENARIOS: [(&str, &str); 2] = [
    (
        "scenarios/hardware/second_order.toml",
        include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/hardware/second_order.toml"
        )),
    ),
    (
        "scenarios/hardware/arm.toml",
        include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/hardware/arm.toml"
        )),
    ),
];

/// The scenario of the discretisation study.
pub const STUDY_SCENARIO: (&str, &str) = (
    "scenarios/study/case2_four_controllers.toml",
    include_str!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/study/case2_four_controllers.toml"
    )),
);

/// One hardware scenario and its results.
#[derive(Clone, Debug)]
pub struct HardwareRun {
    /// The scenario.
    pub scenario: Scenario,
    /// One result per controller, time series kept.
    pub results: Vec<ControllerResult>,
}

/// What the suite produced.
#[derive(Clone, Debug)]
pub struct HardwareReport {
    /// The two hardware runs.
    pub runs: Vec<HardwareRun>,
    /// The discretisation study.
    pub study: StudyDocument,
    /// Files written (relative to the output folder), sorted.
    pub files: Vec<String>,
}

fn parse(path: &str, text: &str) -> Result<Scenario, ReproduceError> {
    Scenario::from_toml(text, &format!("{path} (embedded)"))
        .map_err(|e| ReproduceError::Failed(e.to_string()))
}

/// Runs the suite and writes `out` (replaced as a whole).
pub fn hardware(out: &Path) -> Result<HardwareReport, ReproduceError> {
    crate::render::plot::register_fonts()?;
    let staged = StagedDir::new(out)?;
    let scenarios = HARDWARE_SCENARIOS
        .iter()
        .map(|(p, t)| parse(p, t))
        .collect::<Result<Vec<_>, _>>()?;
    let study_scenario = parse(STUDY_SCENARIO.0, STUDY_SCENARIO.1)?;
    // What is running, on a terminal only: redirected, stderr carries errors.
    if std::io::stderr().is_terminal() {
        eprintln!(
            "esosmc: hardware suite: 2 scenarios × 4 controllers, and the discretisation study …"
        );
    }
    let (runs, study_doc) = rayon::join(
        || {
            scenarios
                .into_par_iter()
                .map(|scenario| {
                    let results = run_all(&scenario, Keep::TimeSeries)
                        .map_err(|e| format!("scenario {}: {e}", scenario.name))?;
                    Ok(HardwareRun { scenario, results })
                })
                .collect::<Result<Vec<_>, String>>()
        },
        || study(&study_scenario),
    );
    let runs = runs?;
    let study_doc = study_doc?;

    let mut figures = Vec::new();
    for run in &runs {
        figures.extend(run_figures(run));
    }
    figures.extend(study_figures(&study_doc));
    figures
        .par_iter()
        .map(|f| {
            f.write_png(&staged.path(&format!("{}.png", f.name)))?;
            staged
                .write(&format!("{}.svg", f.name), f.to_svg()?.as_bytes())
                .map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<()>, String>>()?;

    let doc = report(&runs, &study_doc, &study_scenario);
    staged.write("report.md", doc.to_markdown().as_bytes())?;
    let html = doc.to_html(|name| std::fs::read(staged.path(&format!("{name}.png"))).ok());
    staged.write("report.html", html.as_bytes())?;
    let docs: Vec<serde_json::Value> = runs
        .iter()
        .map(|r| serde_json::to_value(metrics_document(&r.scenario, &r.results)))
        .collect::<Result<_, _>>()
        .map_err(|e| e.to_string())?;
    let json = serde_json::json!({ "scenarios": docs, "study": study_doc });
    let text = serde_json::to_string_pretty(&json).map_err(|e| e.to_string())?;
    staged.write("metrics.json", format!("{text}\n").as_bytes())?;
    let mut files: Vec<String> = figures
        .iter()
        .flat_map(|f| [format!("{}.png", f.name), format!("{}.svg", f.name)])
        .chain(["report.md", "report.html", "metrics.json"].map(String::from))
        .collect();
    files.sort();
    staged.commit()?;
    Ok(HardwareReport {
        runs,
        study: study_doc,
        files,
    })
}

fn short_name(s: &Scenario) -> &str {
    s.name.strip_prefix("hardware-").unwrap_or(&s.name)
}

/// The plant in a few words, for figure titles: the description up to its
/// first comma, in lower case (`second-order plant`, `two-link arm`).
fn plant_label(s: &Scenario) -> String {
    let head = s.description.split(',').next().unwrap_or(&s.name).trim();
    let mut c = head.chars();
    match c.next() {
        Some(first) => first.to_lowercase().chain(c).collect(),
        None => s.name.clone(),
    }
}

/// Decimated `(t, f(sample))` points of one channel.
fn trace(
    r: &ControllerResult,
    ch: usize,
    f: impl Fn(&crate::sim::runner::ChannelSample) -> f64,
) -> Vec<(f64, f64)> {
    let Some(rec) = &r.recording else {
        return Vec::new();
    };
    let pts: Vec<(f64, f64)> = rec
        .times
        .iter()
        .zip(&rec.channels[ch])
        .map(|(t, s)| (*t, f(s)))
        .collect();
    crate::render::plot::decimate(&pts, 2000)
}

fn run_figures(run: &HardwareRun) -> Vec<Figure> {
    let name = short_name(&run.scenario);
    let channels = run.scenario.plant.channels();
    let ch_name = |c: usize| run.scenario.plant.channel_name(c);
    let per_channel = |what: &str,
                       unit: &str,
                       f: &dyn Fn(&crate::sim::runner::ChannelSample) -> f64|
     -> Vec<Panel> {
        (0..channels)
            .map(|c| {
                let series = run
                    .results
                    .iter()
                    .map(|r| {
                        Series::line(r.name.clone(), controller_color(r.kind), trace(r, c, f))
                            .width(2)
                    })
                    .collect();
                Panel::lines(
                    format!("{what}, channel {}", ch_name(c)),
                    "time t (s)",
                    unit,
                    series,
                )
            })
            .collect()
    };
    let label = plant_label(&run.scenario);
    let error = Figure::stacked(
        format!("hw_{name}_error"),
        format!("Tracking error under hardware conditions: {label}"),
        per_channel("tracking error e = y − r", "error (deg)", &|s| {
            s.e.to_degrees()
        }),
    );
    let control = Figure::stacked(
        format!("hw_{name}_control"),
        format!("Applied input (after limits and delay): {label}"),
        per_channel(
            "applied input u",
            "u (input units; N·m for the arm)",
            &|s| s.u,
        ),
    );
    let metric_panel =
        |title: &str, unit: &str, f: &dyn Fn(&crate::analysis::metrics::ChannelMetrics) -> f64| {
            Panel {
                title: title.to_string(),
                x_label: "channel".into(),
                y_label: unit.to_string(),
                x_axis: crate::render::plot::Axis::Linear,
                x_range: None,
                y_range: None,
                legend: Legend::Auto,
                content: Content::Bars {
                    categories: (0..channels).map(ch_name).collect(),
                    bars: run
                        .results
                        .iter()
                        .map(|r| Bars {
                            label: r.name.clone(),
                            color: controller_color(r.kind),
                            values: r.metrics.iter().map(|m| Some(f(m))).collect(),
                        })
                        .collect(),
                },
            }
        };
    let summary = Figure::grid(
        format!("hw_{name}_summary"),
        format!("Error, chattering and effort of the four controllers: {label}"),
        vec![
            metric_panel("mean |e|", "mean |e| (deg)", &|m| m.mean_abs_error_deg),
            metric_panel("max |e|", "max |e| (deg)", &|m| m.max_abs_error_deg),
            metric_panel("chattering: Σ|Δu|", "control_tv (input units)", &|m| {
                m.control_tv
            }),
            metric_panel(
                "control energy ∫u² dt",
                "control_energy (input² · s)",
                &|m| m.control_energy,
            ),
        ],
        2,
    );
    vec![error, control, summary]
}

fn study_figures(doc: &StudyDocument) -> Vec<Figure> {
    let series = doc
        .convergence
        .iter()
        .map(|c| {
            let pts: Vec<(f64, f64)> = c
                .points
                .iter()
                .map(|p| (p.ts * 1e3, p.max_deviation.to_degrees()))
                .collect();
            let label = format!("{} ({})", c.controller, c.discretisation);
            if c.discretisation == "zoh" {
                Series::dashed(label, controller_color(c.kind), pts)
            } else {
                Series::line(label, controller_color(c.kind), pts)
            }
        })
        .collect();
    // Log-log: plot log10 of the deviation against a log x axis.
    let log_series: Vec<Series> = {
        let s: Vec<Series> = series;
        s.into_iter()
            .map(|mut x| {
                x.points = x.points.into_iter().map(|(t, d)| (t, d.log10())).collect();
                x
            })
            .collect()
    };
    let convergence = Figure::stacked(
        "hw_study_convergence",
        "Discretisation study: sampled-data loop → continuous-time loop as Ts → 0 (case 2)",
        vec![Panel::lines(
            "max |y_Ts − y_continuous| (solid: forward Euler, dashed: exact ZOH observer)",
            "sample period Ts (ms)",
            "log10 of the deviation (deg)",
            log_series,
        )
        .log_x()],
    );
    let kinds: Vec<(String, &'static str)> = doc
        .stability
        .iter()
        .filter(|l| l.discretisation == "forward-euler")
        .map(|l| {
            let kind = doc
                .convergence
                .iter()
                .find(|c| c.controller == l.controller)
                .map_or("", |c| c.kind);
            (l.controller.clone(), kind)
        })
        .collect();
    let bars = ["forward-euler", "zoh"]
        .iter()
        .enumerate()
        .map(|(i, d)| Bars {
            label: if i == 0 {
                "forward Euler".into()
            } else {
                "exact ZOH observer".into()
            },
            color: if i == 0 {
                crate::render::plot::SIGNAL_COLOR
            } else {
                crate::render::plot::ACCENT_COLOR
            },
            values: kinds
                .iter()
                .map(|(name, _)| {
                    doc.stability
                        .iter()
                        .find(|l| &l.controller == name && l.discretisation == *d)
                        .and_then(|l| l.largest_stable_ts)
                        .map(|v| v * 1e3)
                })
                .collect(),
        })
        .collect();
    let stability = Figure::stacked(
        "hw_study_stability",
        "Discretisation study: largest sample period at which each law still works (case 2)",
        vec![Panel {
            title: "largest working Ts".into(),
            x_label: "controller".into(),
            y_label: "Ts (ms)".into(),
            x_axis: crate::render::plot::Axis::Linear,
            x_range: None,
            y_range: None,
            legend: Legend::Auto,
            content: Content::Bars {
                categories: kinds.iter().map(|(n, _)| n.clone()).collect(),
                bars,
            },
        }],
    );
    vec![convergence, stability]
}

fn fmt(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-3 {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

fn params_text(p: &ChannelParams) -> String {
    match p {
        ChannelParams::SlidingMode(s) => format!(
            "b0 = {}, a = {}, εo = {}, K = {}, εc = {}, c1 = {}{}",
            s.b0,
            s.observer_bandwidth.map_or("-".into(), |a| a.to_string()),
            s.eps_o,
            s.k,
            s.eps_c,
            s.c1,
            s.c2.map_or(String::new(), |c| format!(", c2 = {c}"))
        ),
        ChannelParams::Pid(p) => format!(
            "kp = {}, ki = {}, kd = {}, Tf = {:.4} s, kt = {}, |u| ≤ {}",
            p.kp,
            p.ki,
            p.kd,
            p.derivative_filter_s,
            p.anti_windup_gain,
            p.output_limit.map_or("∞".into(), |l| l.to_string())
        ),
        ChannelParams::Adrc(a) => format!(
            "b0 = {}, ωo = {}, ωc = {}",
            a.b0, a.observer_bandwidth, a.controller_bandwidth
        ),
    }
}

/// The stated tuning rule of an embedded scenario, from its leading comment
/// block: the paragraph that starts with "Tuning rule", then one item per
/// controller kind (an indented line `kind  text`, continued by the more
/// indented lines under it), then any closing paragraph.
#[derive(Clone, Debug, Default, PartialEq)]
struct TuningRule {
    /// The rule, as one paragraph.
    rule: String,
    /// (controller kinds, how the rule sets them), in file order.
    items: Vec<(String, String)>,
    /// Paragraphs after the items.
    after: Vec<String>,
}

fn tuning_rule(text: &str) -> TuningRule {
    let mut out = TuningRule::default();
    let mut started = false;
    for line in text.lines().take_while(|l| l.starts_with('#')) {
        let body = line.trim_start_matches('#');
        let trimmed = body.trim();
        if !started {
            started = trimmed.starts_with("Tuning rule");
            if !started {
                continue;
            }
        }
        let indent = body.len() - body.trim_start().len();
        let join = |to: &mut String, more: &str| {
            if !to.is_empty() && !more.is_empty() {
                to.push(' ');
            }
            to.push_str(more);
        };
        if trimmed.is_empty() {
            if !out.items.is_empty() || !out.after.is_empty() {
                out.after.push(String::new());
            }
        } else if indent <= 1 {
            // A paragraph line: the rule, or text after the items.
            if out.items.is_empty() && out.after.is_empty() {
                join(&mut out.rule, trimmed);
            } else {
                if out.after.is_empty() {
                    out.after.push(String::new());
                }
                let last = out.after.last_mut().expect("pushed");
                join(last, trimmed);
            }
        } else if let (Some((kinds, rest)), true) = (trimmed.split_once("  "), indent <= 3) {
            // `kind  text`: a new item.
            out.items
                .push((kinds.trim().to_string(), rest.trim().to_string()));
        } else if let Some(last) = out.items.last_mut() {
            join(&mut last.1, trimmed);
        } else {
            join(&mut out.rule, trimmed);
        }
    }
    out.after.retain(|p| !p.is_empty());
    out
}

/// `text` as a sentence: a capital first letter and a closing full stop.
fn sentence(text: &str) -> String {
    let text = text.trim();
    let mut c = text.chars();
    let mut s: String = match c.next() {
        Some(first) => first.to_uppercase().chain(c).collect(),
        None => return String::new(),
    };
    if !s.ends_with(['.', '!', '?', ':']) {
        s.push('.');
    }
    s
}

/// `text` ending with a full stop (as it is, otherwise).
fn full_stop(text: &str) -> String {
    let text = text.trim();
    if text.ends_with(['.', '!', '?']) {
        text.to_string()
    } else {
        format!("{text}.")
    }
}

/// Per-channel values with their unit, as `30` or `25 N·m (q1), 8 N·m (q2)`.
fn per_channel(values: &[f64], names: &[String], unit: &str) -> String {
    if values.len() == 1 {
        return format!("{}{unit}", values[0]);
    }
    values
        .iter()
        .zip(names)
        .map(|(v, n)| format!("{v}{unit} ({n})"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn report(runs: &[HardwareRun], doc: &StudyDocument, study_scenario: &Scenario) -> Document {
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
        let s = &run.scenario;
        d.heading(1, format!("{} (`{path}`)", s.description));
        d.heading(2, "Conditions");
        let fx = &s.effects;
        let mode = match s.mode {
            crate::scenario::Mode::Sampled {
                period,
                discretisation,
            } => format!(
                "sampled data, Ts = {} ms, zero-order hold, {} discretisation",
                period * 1e3,
                discretisation.as_str()
            ),
            crate::scenario::Mode::Continuous => "continuous time".into(),
        };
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
                "Controller: {mode}; plant integrated by RK4 at {} s.",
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
                    s.plant.channel_name(c),
                    params_text(p),
                ]);
            }
        }
        d.table(&["controller", "channel", "parameters"], rows);
        d.heading(2, "Results");
        let mut rows = Vec::new();
        for r in &run.results {
            for m in &r.metrics {
                rows.push(vec![
                    r.name.clone(),
                    m.channel.clone(),
                    fmt(m.mean_abs_error_deg),
                    fmt(m.rms_error_deg),
                    fmt(m.max_abs_error_deg),
                    fmt(m.control_tv),
                    fmt(m.control_energy),
                    fmt(m.max_abs_control),
                ]);
            }
        }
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
        if let crate::model::plant::Plant::TwoLinkArm(arm) = &s.plant {
            // The input gain each joint really has at the start pose: diag(M⁻¹).
            let q0 = [s.initial_position[0], s.initial_position[1]];
            let [m11, m12, m22] = arm.mass_matrix(q0);
            let det = m11 * m22 - m12 * m12;
            let b_true = [m22 / det, m11 / det];
            let b0: Vec<String> = run.results[0]
                .params
                .iter()
                .map(|p| match p {
                    ChannelParams::SlidingMode(x) => x.b0.to_string(),
                    ChannelParams::Adrc(x) => x.b0.to_string(),
                    ChannelParams::Pid(_) => "-".into(),
                })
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
            notes.push(format!(
                "The true input gain of each joint at the start pose, diag(M⁻¹) = ({}, {}) rad/s² per N·m, \
                 against the nominal b0 = ({}) of the controllers; the coupling term (M⁻¹)₁₂ = {} is of the \
                 same size. Where the mismatch is largest (joint {}), the worst law is {}.",
                fmt(b_true[0]),
                fmt(b_true[1]),
                b0.join(", "),
                fmt(-m12 / det),
                s.plant.channel_name(worst_joint),
                worst
            ));
        }
        d.bullets(notes);
        let name = short_name(s);
        d.figure(
            format!("hw_{name}_error"),
            "Tracking error of each channel, four controllers.",
        );
        d.figure(
            format!("hw_{name}_control"),
            "Applied input of each channel (after saturation, rate limit and delay).",
        );
        d.figure(
            format!("hw_{name}_summary"),
            "Error, chattering (Σ|Δu|) and control energy side by side.",
        );
    }

    d.heading(1, format!("Discretisation study (`{}`)", STUDY_SCENARIO.0));
    d.para(format!(
        "{}: each controller's discrete update runs at period Ts with zero-order hold, against the \
         same law in continuous time. Forward Euler is the core's `update`; the exact ZOH \
         discretises the observers' linear part exactly (esosmc_core::zoh). PID has no observer, \
         so its two rows coincide.",
        study_scenario.description
    ));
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
        crate::studies::study::CONVERGENCE_PERIODS
            .iter()
            .map(|ts| format!("Ts = {} ms", ts * 1e3)),
    );
    header.push("observed order".into());
    let header_refs: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
    d.para("Largest deviation of the position from the continuous-time loop, max |y_Ts − y| (rad), over 4 s:");
    d.table(&header_refs, rows);
    d.figure(
        "hw_study_convergence",
        "Every sampled law converges to its continuous-time loop as Ts → 0.",
    );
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
    d.bullets(notes);
    d.figure(
        "hw_study_stability",
        "Largest working Ts of each law, forward Euler beside the exact ZOH observer.",
    );
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tuning_rule_is_read_as_a_paragraph_and_one_item_per_kind() {
        let rule = tuning_rule(HARDWARE_SCENARIOS[0].1);
        assert!(rule.rule.starts_with("Tuning rule, the same for all four"));
        assert!(rule.rule.ends_with("(c1 = 5, a = 15)."), "{}", rule.rule);
        let kinds: Vec<&str> = rule.items.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(kinds, ["eso-smc / eso-pidsmc", "adrc", "pid"]);
        assert!(rule.items[2].1.ends_with("output limit = actuator limit"));
        assert!(rule.after.is_empty());
        let arm = tuning_rule(HARDWARE_SCENARIOS[1].1);
        assert_eq!(arm.items.len(), 3);
        assert_eq!(arm.after.len(), 1);
        assert!(arm.after[0].starts_with("The true input gain of joint 2"));
    }

    #[test]
    fn sentences_and_channel_lists() {
        assert_eq!(sentence("table 1 as published"), "Table 1 as published.");
        assert_eq!(sentence("Done."), "Done.");
        assert_eq!(full_stop("ωc = 5"), "ωc = 5.");
        assert_eq!(sentence("the rule, per joint:"), "The rule, per joint:");
        assert_eq!(per_channel(&[30.0], &["x".into()], ""), "30");
        assert_eq!(
            per_channel(&[25.0, 8.0], &["q1".into(), "q2".into()], " N·m"),
            "25 N·m (q1), 8 N·m (q2)"
        );
    }
}
