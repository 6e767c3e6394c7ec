//! What a run writes: the metrics document (JSON), the time series (CSV) and the
//! text table. Where they are written: [`crate::files::destination`].

use crate::analysis::metrics::{ChannelMetrics, Tracked, TrackingMetrics};
pub use crate::files::destination::{OutputError, StagedDir, StagedFiles};
use crate::scenario::{ChannelParams, Scenario};
use crate::sim::runner::{ChannelSample, RunStats};
use crate::sim::simulate::ControllerResult;
use serde::Serialize;
use std::fmt::Write as _;

/// The metrics document of one scenario (`esosmc run --json`; with
/// `--tracking-only`, `M` is [`TrackingMetrics`]).
#[derive(Clone, Debug, Serialize)]
pub struct MetricsDocument<'a, M = ChannelMetrics> {
    /// Scenario name.
    pub scenario: &'a str,
    /// How the runs were integrated.
    pub integrator: IntegratorEntry,
    /// One entry per controller, in the scenario's order.
    pub results: Vec<ControllerEntry<'a, M>>,
}

/// One controller in a [`MetricsDocument`].
#[derive(Clone, Debug, Serialize)]
pub struct ControllerEntry<'a, M = ChannelMetrics> {
    /// Display name.
    pub controller: &'a str,
    /// Kind.
    pub kind: &'a str,
    /// Parameters per channel.
    pub parameters: &'a [ChannelParams],
    /// Metrics per channel.
    pub channels: &'a [M],
    /// The integrator's work in this run.
    pub work: RunStats,
}

/// The integrator of a [`MetricsDocument`]: `simulation.integrator` and its
/// settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct IntegratorEntry {
    /// `rk4`, `dopri5`, `dop853`, `rodas4` or `auto` (sampled mode: `rk4`, the plant
    /// between samples).
    pub method: &'static str,
    /// RK4's step, or the adaptive methods' first trial step (s).
    pub step_s: f64,
    /// Relative tolerance (the adaptive methods).
    pub rtol: Option<f64>,
    /// Absolute tolerance (the adaptive methods).
    pub atol: Option<f64>,
}

impl IntegratorEntry {
    /// The integrator of `scenario`.
    pub fn of(scenario: &Scenario) -> Self {
        let (method, tol) = (scenario.integrator.name(), scenario.integrator.tolerances());
        IntegratorEntry {
            method,
            step_s: scenario.step,
            rtol: tol.map(|t| t.rtol),
            atol: tol.map(|t| t.atol),
        }
    }
}

/// Builds the metrics document.
pub fn metrics_document<'a, M>(
    scenario: &'a Scenario,
    results: &'a [ControllerResult<M>],
) -> MetricsDocument<'a, M> {
    MetricsDocument {
        scenario: &scenario.name,
        integrator: IntegratorEntry::of(scenario),
        results: results
            .iter()
            .map(|r| ControllerEntry {
                controller: &r.name,
                kind: r.kind,
                parameters: &r.params,
                channels: &r.metrics,
                work: r.work,
            })
            .collect(),
    }
}

/// A column-name prefix from a controller name: lower case, runs of other
/// characters as one `-` (`ESO-based SMC` → `eso-based-smc`).
pub fn slug(name: &str) -> String {
    let mut out = String::new();
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    out.trim_matches('-').to_string()
}

/// The quantities of a channel sample the time series holds, in column
/// order: `y, e, u, xhat1, xhat2, xhat3, x3, s_hat`.
pub const TIMESERIES_FIELDS: [&str; 8] = ["y", "e", "u", "xhat1", "xhat2", "xhat3", "x3", "s_hat"];

/// The values of [`TIMESERIES_FIELDS`] of one channel sample.
pub fn timeseries_values(s: &ChannelSample) -> [f64; 8] {
    let x = &s.terms.xhat;
    [s.y, s.e, s.u, x.x1, x.x2, x.x3, s.x3, s.terms.s_hat]
}

/// The time-series CSV, written row by row: `t`, `r.<ch>` per channel, then
/// per controller and channel `<controller>.<ch>.<field>` for each of
/// [`TIMESERIES_FIELDS`].
pub struct TimeseriesCsv<W: std::io::Write> {
    w: csv::Writer<W>,
    row: Vec<String>,
}

impl<W: std::io::Write> TimeseriesCsv<W> {
    /// Writes the header for `scenario`'s channels and the controllers
    /// `controllers` (display names), in that order.
    pub fn new(out: W, scenario: &Scenario, controllers: &[&str]) -> std::io::Result<Self> {
        let names = crate::sim::simulate::channel_names(scenario);
        let mut w = csv::Writer::from_writer(out);
        let mut header = vec!["t".to_string()];
        header.extend(names.iter().map(|n| format!("r.{n}")));
        for c in controllers {
            for n in &names {
                header.extend(
                    TIMESERIES_FIELDS
                        .iter()
                        .map(|f| format!("{}.{n}.{f}", slug(c))),
                );
            }
        }
        w.write_record(&header).map_err(std::io::Error::from)?;
        let row = Vec::with_capacity(header.len());
        Ok(TimeseriesCsv { w, row })
    }

    /// One row: the time, the reference of each channel, and the
    /// [`timeseries_values`] of each controller's channels in header order.
    pub fn row(&mut self, t: f64, references: &[f64], values: &[[f64; 8]]) -> std::io::Result<()> {
        self.row.clear();
        self.row.push(t.to_string());
        self.row.extend(references.iter().map(f64::to_string));
        for v in values {
            self.row.extend(v.iter().map(f64::to_string));
        }
        self.w.write_record(&self.row).map_err(std::io::Error::from)
    }

    /// Flushes and returns the writer.
    pub fn finish(self) -> std::io::Result<W> {
        self.w.into_inner().map_err(|e| e.into_error())
    }
}

/// Writes the time series as CSV ([`TimeseriesCsv`]) from recorded runs.
/// Every controller must have been run with its time series kept.
pub fn write_timeseries<W: std::io::Write>(
    out: W,
    scenario: &Scenario,
    results: &[ControllerResult],
) -> std::io::Result<()> {
    let controllers: Vec<&str> = results.iter().map(|r| r.name.as_str()).collect();
    let mut csv = TimeseriesCsv::new(out, scenario, &controllers)?;
    let recs: Vec<_> = results
        .iter()
        .map(|r| {
            r.recording
                .as_ref()
                .ok_or_else(|| std::io::Error::other("time series not kept"))
        })
        .collect::<Result<_, _>>()?;
    let Some(first) = recs.first() else {
        return csv.finish().map(drop);
    };
    let mut refs = Vec::new();
    let mut values = Vec::new();
    for (k, t) in first.times.iter().enumerate() {
        refs.clear();
        refs.extend(first.channels.iter().map(|ch| ch[k].r));
        values.clear();
        for rec in &recs {
            values.extend(rec.channels.iter().map(|ch| timeseries_values(&ch[k])));
        }
        csv.row(*t, &refs, &values)?;
    }
    csv.finish().map(drop)
}

/// A number for a table: `-` when undefined (`None` or NaN), else `prec`
/// decimals.
fn cell(v: Option<f64>, prec: usize) -> String {
    match v {
        Some(v) if !v.is_nan() => format!("{v:.prec$}"),
        _ => "-".to_string(),
    }
}

/// What the tables show of one channel of one run.
struct Row<'a> {
    controller: &'a str,
    m: &'a TrackingMetrics,
}

impl Row<'_> {
    /// mean, RMS and max |e| in the display unit (degrees for an angle).
    fn errors(&self) -> [String; 3] {
        self.m
            .errors()
            .map(|v| format!("{:.6}", self.m.unit.to_display(v)))
    }
}

/// The step-response block of a table: one row per channel of each run, and
/// why metrics are missing (`-`), once per channel and reason.
fn step_table(s: &mut String, rows: &[Row]) {
    let _ = writeln!(
        s,
        "step response (against the reference's final value; times from the step):"
    );
    let _ = writeln!(
        s,
        "{:<22} {:<4} {:<4} {:>10} {:>10} {:>11} {:>12} {:>10} {:>12}",
        "controller",
        "ch",
        "unit",
        "rise (s)",
        "settle (s)",
        "overshoot %",
        "peak",
        "t_peak (s)",
        "ss error"
    );
    for r in rows {
        let m = r.m.step;
        let shown = |v: Option<f64>| v.map(|v| r.m.unit.to_display(v));
        let _ = writeln!(
            s,
            "{:<22} {:<4} {:<4} {:>10} {:>10} {:>11} {:>12} {:>10} {:>12}",
            r.controller,
            r.m.channel,
            r.m.unit.display(),
            cell(m.rise_time_s, 4),
            cell(m.settling_time_s, 4),
            cell(m.overshoot_percent, 3),
            cell(shown(m.peak), 6),
            cell(m.peak_time_s, 4),
            shown(m.steady_state_error)
                .filter(|v| !v.is_nan())
                .map_or("-".to_string(), |v| format!("{v:.3e}")),
        );
    }
    // Each reason once: for the channel when every controller has it, else
    // for each controller that has it.
    let mut notes: Vec<String> = Vec::new();
    for r in rows {
        let Some(note) = r.m.step.note else { continue };
        let everyone = rows
            .iter()
            .filter(|o| o.m.channel == r.m.channel)
            .all(|o| o.m.step.note == Some(note));
        let text = if everyone {
            format!("  {}: {note}", r.m.channel)
        } else {
            format!("  {} {}: {note}", r.controller, r.m.channel)
        };
        if !notes.contains(&text) {
            notes.push(text);
        }
    }
    for n in notes {
        let _ = writeln!(s, "{n}");
    }
}

/// A plain-text table of one row per channel of each run (controller,
/// channel, unit, the errors in the display unit, then the `more` columns:
/// their headings and widths, their cells from `cells`), then the step
/// response.
fn metrics_table<M: Tracked>(
    scenario: &Scenario,
    results: &[ControllerResult<M>],
    more: &[(&str, usize)],
    cells: impl Fn(&M) -> Vec<String>,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "scenario {}: {}", scenario.name, scenario.description);
    let _ = write!(
        s,
        "{:<22} {:<4} {:<4} {:>14} {:>12} {:>12}",
        "controller", "ch", "unit", "mean|e|", "rms", "max"
    );
    for &(head, width) in more {
        let _ = write!(s, " {head:>width$}");
    }
    s.push('\n');
    let mut rows = Vec::new();
    for r in results {
        for m in &r.metrics {
            let row = Row {
                controller: &r.name,
                m: m.tracked(),
            };
            let [mean, rms, max] = row.errors();
            let _ = write!(
                s,
                "{:<22} {:<4} {:<4} {:>14} {:>12} {:>12}",
                r.name,
                row.m.channel,
                row.m.unit.display(),
                mean,
                rms,
                max
            );
            for (&(_, width), c) in more.iter().zip(cells(m)) {
                let _ = write!(s, " {c:>width$}");
            }
            s.push('\n');
            rows.push(row);
        }
    }
    step_table(&mut s, &rows);
    s
}

/// A plain-text table of the main metrics, then the step response. Errors in
/// degrees for an angle channel, in the channel's unit otherwise (the `unit`
/// column); `-` where a metric is undefined.
pub fn table(scenario: &Scenario, results: &[ControllerResult]) -> String {
    let more = [("control_tv", 12), ("max|u|", 12), ("margin", 10)];
    metrics_table(scenario, results, &more, |m: &ChannelMetrics| {
        vec![
            cell(Some(m.control_tv), 3),
            cell(Some(m.max_abs_control), 3),
            cell(m.stability_margin, 3),
        ]
    })
}

/// A plain-text table of the tracking-error metrics (`esosmc run
/// --tracking-only`), then the step response; units as in [`table`].
pub fn tracking_table(
    scenario: &Scenario,
    results: &[ControllerResult<TrackingMetrics>],
) -> String {
    let more = [("iae", 12), ("itae", 12)];
    metrics_table(scenario, results, &more, |m: &TrackingMetrics| {
        vec![cell(Some(m.iae), 6), cell(Some(m.itae), 6)]
    })
}
