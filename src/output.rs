//! What a run writes: the metrics document (JSON), the time series (CSV) and the
//! text table, and the all-or-nothing output folder.

use crate::metrics::{ChannelMetrics, TrackingMetrics, Unit};
use crate::runner::RunStats;
use crate::scenario::{ChannelParams, Integrator, Scenario};
use crate::simulate::ControllerResult;
use crate::step::StepMetrics;
use serde::Serialize;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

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
    /// `rk4`, `dopri5`, `dop853` or `rodas4` (sampled mode: `rk4`, the plant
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
        let (method, tol) = match scenario.integrator {
            Integrator::Rk4 => ("rk4", None),
            Integrator::Dopri5(t) => ("dopri5", Some(t)),
            Integrator::Dop853(t) => ("dop853", Some(t)),
            Integrator::Rodas4(t) => ("rodas4", Some(t)),
        };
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

/// Writes the time series as CSV: `t`, `r.<ch>` per channel, then per controller
/// and channel `<controller>.<ch>.{y,e,u,xhat1,xhat2,xhat3,x3,s_hat}`.
/// Every controller must have been run with its time series kept.
pub fn write_timeseries<W: std::io::Write>(
    out: W,
    scenario: &Scenario,
    results: &[ControllerResult],
) -> std::io::Result<()> {
    let names = crate::simulate::channel_names(scenario);
    let mut w = csv::Writer::from_writer(out);
    let mut header = vec!["t".to_string()];
    header.extend(names.iter().map(|n| format!("r.{n}")));
    const FIELDS: [&str; 8] = ["y", "e", "u", "xhat1", "xhat2", "xhat3", "x3", "s_hat"];
    for r in results {
        for n in &names {
            header.extend(FIELDS.iter().map(|f| format!("{}.{n}.{f}", slug(&r.name))));
        }
    }
    w.write_record(&header)?;
    let recs: Vec<_> = results
        .iter()
        .map(|r| {
            r.recording
                .as_ref()
                .ok_or_else(|| std::io::Error::other("time series not kept"))
        })
        .collect::<Result<_, _>>()?;
    let Some(first) = recs.first() else {
        return w.flush();
    };
    let mut row: Vec<String> = Vec::with_capacity(header.len());
    for (k, t) in first.times.iter().enumerate() {
        row.clear();
        row.push(t.to_string());
        for ch in &first.channels {
            row.push(ch[k].r.to_string());
        }
        for rec in &recs {
            for ch in &rec.channels {
                let s = &ch[k];
                let x = &s.terms.xhat;
                for v in [s.y, s.e, s.u, x.x1, x.x2, x.x3, s.x3, s.terms.s_hat] {
                    row.push(v.to_string());
                }
            }
        }
        w.write_record(&row)?;
    }
    w.flush()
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
    channel: &'a str,
    unit: Unit,
    errors: [f64; 3],
    step: &'a StepMetrics,
}

impl<'a> Row<'a> {
    fn full(controller: &'a str, m: &'a ChannelMetrics) -> Self {
        Row {
            controller,
            channel: &m.channel,
            unit: m.unit,
            errors: [m.mean_abs_error, m.rms_error, m.max_abs_error],
            step: &m.step,
        }
    }

    fn tracking(controller: &'a str, m: &'a TrackingMetrics) -> Self {
        Row {
            controller,
            channel: &m.channel,
            unit: m.unit,
            errors: [m.mean_abs_error, m.rms_error, m.max_abs_error],
            step: &m.step,
        }
    }

    /// mean, RMS and max |e| in the display unit (degrees for an angle).
    fn errors(&self) -> [String; 3] {
        self.errors
            .map(|v| format!("{:.6}", self.unit.to_display(v)))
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
        let m = r.step;
        let shown = |v: Option<f64>| v.map(|v| r.unit.to_display(v));
        let _ = writeln!(
            s,
            "{:<22} {:<4} {:<4} {:>10} {:>10} {:>11} {:>12} {:>10} {:>12}",
            r.controller,
            r.channel,
            r.unit.display(),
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
        let Some(note) = r.step.note else { continue };
        let everyone = rows
            .iter()
            .filter(|o| o.channel == r.channel)
            .all(|o| o.step.note == Some(note));
        let text = if everyone {
            format!("  {}: {note}", r.channel)
        } else {
            format!("  {} {}: {note}", r.controller, r.channel)
        };
        if !notes.contains(&text) {
            notes.push(text);
        }
    }
    for n in notes {
        let _ = writeln!(s, "{n}");
    }
}

/// A plain-text table of the main metrics, then the step response. Errors in
/// degrees for an angle channel, in the channel's unit otherwise (the `unit`
/// column); `-` where a metric is undefined.
pub fn table(scenario: &Scenario, results: &[ControllerResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "scenario {}: {}", scenario.name, scenario.description);
    let _ = writeln!(
        s,
        "{:<22} {:<4} {:<4} {:>14} {:>12} {:>12} {:>12} {:>12} {:>10}",
        "controller", "ch", "unit", "mean|e|", "rms", "max", "control_tv", "max|u|", "margin"
    );
    let mut rows = Vec::new();
    for r in results {
        for m in &r.metrics {
            let row = Row::full(&r.name, m);
            let [mean, rms, max] = row.errors();
            let _ = writeln!(
                s,
                "{:<22} {:<4} {:<4} {:>14} {:>12} {:>12} {:>12} {:>12} {:>10}",
                r.name,
                m.channel,
                m.unit.display(),
                mean,
                rms,
                max,
                cell(Some(m.control_tv), 3),
                cell(Some(m.max_abs_control), 3),
                cell(m.stability_margin, 3)
            );
            rows.push(row);
        }
    }
    step_table(&mut s, &rows);
    s
}

/// A plain-text table of the tracking-error metrics (`esosmc run
/// --tracking-only`), then the step response; units as in [`table`].
pub fn tracking_table(
    scenario: &Scenario,
    results: &[ControllerResult<TrackingMetrics>],
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "scenario {}: {}", scenario.name, scenario.description);
    let _ = writeln!(
        s,
        "{:<22} {:<4} {:<4} {:>14} {:>12} {:>12} {:>12} {:>12}",
        "controller", "ch", "unit", "mean|e|", "rms", "max", "iae", "itae"
    );
    let mut rows = Vec::new();
    for r in results {
        for m in &r.metrics {
            let row = Row::tracking(&r.name, m);
            let [mean, rms, max] = row.errors();
            let _ = writeln!(
                s,
                "{:<22} {:<4} {:<4} {:>14} {:>12} {:>12} {:>12} {:>12}",
                r.name,
                m.channel,
                m.unit.display(),
                mean,
                rms,
                max,
                cell(Some(m.iae), 6),
                cell(Some(m.itae), 6)
            );
            rows.push(row);
        }
    }
    step_table(&mut s, &rows);
    s
}

/// An output folder written all or nothing: files go to a hidden sibling
/// folder, which replaces the target as a whole on [`StagedDir::commit`]. If
/// the staging is dropped without a commit, it is removed and the target is
/// untouched.
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Prepares to write `target`. Fails with a message naming the folder when
    /// its parent cannot be created or written.
    pub fn new(target: &Path) -> Result<Self, String> {
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if target.exists() && !target.is_dir() {
            return Err(format!("{}: exists and is not a folder", target.display()));
        }
        // The nearest existing ancestor must be a folder we can write into.
        if let Some(file) = parent.ancestors().find(|a| a.exists() && !a.is_dir()) {
            return Err(format!(
                "{}: cannot write the output folder: {} is a file, not a folder",
                target.display(),
                file.display()
            ));
        }
        std::fs::create_dir_all(&parent)
            .map_err(|e| format!("{}: cannot create the output folder: {e}", target.display()))?;
        let base = target
            .file_name()
            .map_or("out".into(), |n| n.to_string_lossy().into_owned());
        let staging = parent.join(format!(".{base}.partial-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&staging);
        std::fs::create_dir(&staging).map_err(|e| {
            format!(
                "{}: cannot write the output folder in {}: {e}",
                target.display(),
                parent.display()
            )
        })?;
        Ok(StagedDir {
            target: target.to_path_buf(),
            staging,
            committed: false,
        })
    }

    /// Path of a file inside the staging folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Writes `bytes` to `name` inside the staging folder.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), String> {
        let p = self.path(name);
        if let Some(dir) = p.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        let mut f = std::fs::File::create(&p).map_err(|e| format!("{}: {e}", p.display()))?;
        f.write_all(bytes)
            .map_err(|e| format!("{}: {e}", p.display()))
    }

    /// Replaces the target folder by the staged one.
    pub fn commit(mut self) -> Result<(), String> {
        if self.target.exists() {
            std::fs::remove_dir_all(&self.target)
                .map_err(|e| format!("{}: cannot replace: {e}", self.target.display()))?;
        }
        std::fs::rename(&self.staging, &self.target)
            .map_err(|e| format!("{}: cannot write: {e}", self.target.display()))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}
