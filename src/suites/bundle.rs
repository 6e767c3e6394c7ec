//! The output bundle every report suite writes, all or nothing: its figures
//! (`NAME.png` and `NAME.svg`), `report.md`, a self-contained `report.html`
//! (the PNG figures embedded) and `metrics.json`, in one staged folder
//! ([`StagedDir`]) that replaces the output folder only when every file is
//! written.
//!
//! A suite opens the bundle first ([`Bundle::open`], so that an unwritable
//! path fails before any work), draws its figures into it
//! ([`Bundle::figures`]), then hands it the report and the metrics
//! ([`Bundle::commit`]).

use crate::files::destination::{OutputError, StagedDir};
use crate::render::output::metrics_document;
use crate::render::plot::{register_fonts, Figure, FontError, PlotError};
use crate::render::report::Document;
use crate::scenario::Scenario;
use crate::sim::simulate::ControllerResult;
use rayon::prelude::*;
use std::path::Path;

/// Why a report suite failed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ReproduceError {
    /// The output folder cannot be written (bad input).
    Output(String),
    /// A run, a probe or writing a file failed.
    Failed(String),
}

impl ReproduceError {
    /// A failure of the run (not of its input), from any error.
    pub fn failed(e: impl std::fmt::Display) -> Self {
        ReproduceError::Failed(e.to_string())
    }
}

impl std::fmt::Display for ReproduceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReproduceError::Output(m) | ReproduceError::Failed(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for ReproduceError {}

impl From<OutputError> for ReproduceError {
    fn from(e: OutputError) -> Self {
        if e.exit_code() == 2 {
            ReproduceError::Output(e.to_string())
        } else {
            ReproduceError::Failed(e.to_string())
        }
    }
}

impl From<PlotError> for ReproduceError {
    fn from(e: PlotError) -> Self {
        ReproduceError::failed(e)
    }
}

impl From<FontError> for ReproduceError {
    fn from(e: FontError) -> Self {
        ReproduceError::failed(e)
    }
}

/// The files every bundle holds besides its figures.
const DOCUMENTS: [&str; 3] = ["report.md", "report.html", "metrics.json"];

/// An output folder being written.
pub struct Bundle {
    staged: StagedDir,
    /// The figures written, by name.
    figures: Vec<String>,
}

impl Bundle {
    /// Registers the figures' font and stages the output folder `out`.
    pub fn open(out: &Path) -> Result<Bundle, ReproduceError> {
        register_fonts()?;
        Ok(Bundle {
            staged: StagedDir::new(out)?,
            figures: Vec::new(),
        })
    }

    /// Writes every figure as PNG and SVG, in parallel, calling `done`
    /// after each.
    pub fn figures(
        &mut self,
        figures: &[Figure],
        done: impl Fn() + Sync,
    ) -> Result<(), ReproduceError> {
        figures
            .par_iter()
            .map(|f| {
                write_figure(&self.staged, f)?;
                done();
                Ok(())
            })
            .collect::<Result<Vec<()>, ReproduceError>>()?;
        self.figures.extend(figures.iter().map(|f| f.name.clone()));
        Ok(())
    }

    /// Writes `report.md`, `report.html` (with the figures written so far
    /// embedded) and `metrics.json` (`metrics`, pretty-printed), then
    /// replaces the output folder; returns the files written, sorted.
    pub fn commit(
        self,
        report: &Document,
        metrics: &serde_json::Value,
    ) -> Result<Vec<String>, ReproduceError> {
        let staged = &self.staged;
        staged.write("report.md", report.to_markdown().as_bytes())?;
        let html = report.to_html(|name| std::fs::read(staged.path(&format!("{name}.png"))).ok());
        staged.write("report.html", html.as_bytes())?;
        let json = serde_json::to_string_pretty(metrics).map_err(ReproduceError::failed)?;
        staged.write("metrics.json", format!("{json}\n").as_bytes())?;
        let mut files: Vec<String> = self
            .figures
            .iter()
            .flat_map(|name| [format!("{name}.png"), format!("{name}.svg")])
            .chain(DOCUMENTS.map(String::from))
            .collect();
        files.sort();
        self.staged.commit()?;
        Ok(files)
    }
}

/// Writes `f` as `NAME.png` and `NAME.svg` into `staged`.
pub fn write_figure(staged: &StagedDir, f: &Figure) -> Result<(), ReproduceError> {
    f.write_png(&staged.path(&format!("{}.png", f.name)))?;
    staged
        .write(&format!("{}.svg", f.name), f.to_svg()?.as_bytes())
        .map_err(ReproduceError::failed)
}

/// The metrics document of each run, as JSON values, in order.
pub fn metrics_documents<'a>(
    runs: impl IntoIterator<Item = (&'a Scenario, &'a [ControllerResult])>,
) -> Result<Vec<serde_json::Value>, ReproduceError> {
    runs.into_iter()
        .map(|(scenario, results)| {
            serde_json::to_value(metrics_document(scenario, results))
                .map_err(ReproduceError::failed)
        })
        .collect()
}
