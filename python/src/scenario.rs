//! Scenarios, runs, sweeps and Bode analyses: thin calls into the `esosmc`
//! library, with the command line's messages as the exceptions' text.

use crate::errors::{InputError, RunError};
use esosmc::render::output::{metrics_document, slug, timeseries_values, TIMESERIES_FIELDS};
use esosmc::scenario::{read_input, Scenario};
use esosmc::sim::simulate::{channel_names, run_all, run_all_tracking, ControllerResult, Keep};
use esosmc::studies::shard::Shard;
use esosmc::studies::sweep::{self, Grid};
use numpy::{IntoPyArray, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

/// Bad input, with the command line's `FILE:LINE: key` text.
fn input(e: impl ToString) -> PyErr {
    InputError::new_err(e.to_string())
}

/// A failed run, with the command line's text (when, where, why).
fn failed(e: impl ToString) -> PyErr {
    RunError::new_err(e.to_string())
}

/// A validated scenario and the TOML text it was read from.
#[pyclass(module = "esosmc._native", frozen)]
pub struct NativeScenario {
    text: String,
    name: String,
    scenario: Scenario,
}

impl NativeScenario {
    /// Validates `text`, named `name` in errors.
    fn parse(text: String, name: String) -> PyResult<Self> {
        let scenario = Scenario::from_toml(&text, &name).map_err(input)?;
        Ok(NativeScenario {
            text,
            name,
            scenario,
        })
    }

    /// Validates a table built in memory (its lines are not the user's: no
    /// line in errors).
    fn from_table(doc: &toml::Value, name: String) -> PyResult<Self> {
        let text = toml::to_string(doc).map_err(|e| input(format!("{name}: {e}")))?;
        let scenario = Scenario::from_toml(&text, &name).map_err(|mut e| {
            e.line = None;
            input(e)
        })?;
        Ok(NativeScenario {
            text,
            name,
            scenario,
        })
    }
}

/// A JSON value (what Python's `json.dumps` wrote) as a TOML value.
fn toml_of_json(json: &str, what: &str) -> PyResult<toml::Value> {
    serde_json::from_str::<toml::Value>(json)
        .map_err(|e| input(format!("{what}: not representable in TOML: {e}")))
}

/// The time series of `results` as one `(columns, samples)` array (each row
/// one column of the CSV, contiguous) and the column names: `t`, `r.<ch>`,
/// then `<controller>.<ch>.<field>`.
fn timeseries(scenario: &Scenario, results: &[ControllerResult]) -> (Vec<String>, Vec<f64>, usize) {
    let names = channel_names(scenario);
    let recs: Vec<_> = results
        .iter()
        .filter_map(|r| r.recording.as_ref())
        .collect();
    let samples = recs.first().map_or(0, |r| r.times.len());
    let mut columns = vec!["t".to_string()];
    columns.extend(names.iter().map(|n| format!("r.{n}")));
    let mut data = Vec::new();
    if let Some(first) = recs.first() {
        data.extend_from_slice(&first.times);
        for ch in &first.channels {
            data.extend(ch.iter().map(|s| s.r));
        }
    }
    for (result, rec) in results.iter().zip(&recs) {
        for (n, ch) in names.iter().zip(&rec.channels) {
            for (f, field) in TIMESERIES_FIELDS.iter().enumerate() {
                columns.push(format!("{}.{n}.{field}", slug(&result.name)));
                data.extend(ch.iter().map(|s| timeseries_values(s)[f]));
            }
        }
    }
    (columns, data, samples)
}

/// What a run returns to Python: the metrics document (JSON text, the bytes
/// of `esosmc run --json` without the final newline), the time-series column
/// names and the `(columns, samples)` array (`None` when not kept).
type RunOutput<'py> = (String, Vec<String>, Option<Bound<'py, PyArray2<f64>>>);

#[pymethods]
impl NativeScenario {
    /// Reads and validates the file `path` (as `esosmc run FILE`).
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<Self> {
        let text = read_input(&path).map_err(input)?;
        Self::parse(text, path.display().to_string())
    }

    /// Validates TOML text, named `name` in errors.
    #[staticmethod]
    fn from_toml(text: String, name: String) -> PyResult<Self> {
        Self::parse(text, name)
    }

    /// Validates a table given as JSON text.
    #[staticmethod]
    fn from_json(json: &str, name: String) -> PyResult<Self> {
        let doc = toml_of_json(json, &name)?;
        Self::from_table(&doc, name)
    }

    /// A copy with `key` (a sweep key path) set to the JSON value `json`.
    fn with_key(&self, key: &str, json: &str) -> PyResult<Self> {
        let value = toml_of_json(json, key)?;
        let mut doc: toml::Value = toml::from_str::<toml::Table>(&self.text)
            .map(toml::Value::Table)
            .map_err(|e| input(format!("{}: {e}", self.name)))?;
        sweep::set_key(&mut doc, key, &value, &self.name).map_err(input)?;
        Self::from_table(&doc, self.name.clone())
    }

    /// The TOML text.
    #[getter]
    fn text(&self) -> &str {
        &self.text
    }

    /// The name errors give the scenario (the path, for a file).
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// The scenario's own `name`.
    #[getter]
    fn scenario_name(&self) -> &str {
        &self.scenario.name
    }

    /// Runs every controller: `mode` is `"all"` (metrics and time series),
    /// `"metrics"` (every metric, no time series) or `"tracking"` (the
    /// tracking metrics only).
    fn run<'py>(&self, py: Python<'py>, mode: &str) -> PyResult<RunOutput<'py>> {
        let s = &self.scenario;
        let document = |json: Result<String, serde_json::Error>| json.map_err(failed);
        if mode == "tracking" {
            let results = py.allow_threads(|| run_all_tracking(s)).map_err(failed)?;
            let json = document(serde_json::to_string_pretty(&metrics_document(s, &results)))?;
            return Ok((json, Vec::new(), None));
        }
        let keep = match mode {
            "all" => Keep::TimeSeries,
            "metrics" => Keep::MetricsOnly,
            other => return Err(input(format!("unknown run mode {other:?}"))),
        };
        let results = py.allow_threads(|| run_all(s, keep)).map_err(failed)?;
        let json = document(serde_json::to_string_pretty(&metrics_document(s, &results)))?;
        if keep == Keep::MetricsOnly {
            return Ok((json, Vec::new(), None));
        }
        let (columns, data, samples) = timeseries(s, &results);
        let array = data.into_pyarray(py).reshape([columns.len(), samples])?;
        Ok((json, columns, Some(array)))
    }

    /// The frequency analysis (the document of `esosmc bode --json`, as JSON
    /// text): at the frequencies `omega` (rad/s; `None`: the command's
    /// default), linearised at the positions `at` (`None`: the initial ones).
    #[pyo3(signature = (omega=None, at=None))]
    fn bode(
        &self,
        py: Python<'_>,
        omega: Option<Vec<f64>>,
        at: Option<Vec<f64>>,
    ) -> PyResult<String> {
        use esosmc::studies::bode;
        let omega = match omega {
            Some(list) => {
                bode::check_omega(&list).map_err(|e| input(format!("omega: {e}")))?;
                list
            }
            None => bode::default_omega(),
        };
        let s = &self.scenario;
        let doc = py.allow_threads(|| bode::analyse(s, &omega, at.as_deref()));
        let source = if at.is_some() { "at" } else { &self.name };
        let doc = doc.map_err(|e| input(format!("{source}: {e}")))?;
        bode::check_finite(&doc).map_err(failed)?;
        serde_json::to_string_pretty(&doc).map_err(failed)
    }
}

/// Builds and validates the grid of a sweep of `text` (named `name`) over
/// `specs` (`KEY=VALUES`, as `--set`): its number of points.
#[pyfunction]
pub fn sweep_points(py: Python<'_>, text: &str, name: &str, specs: Vec<String>) -> PyResult<usize> {
    let grid = py.allow_threads(|| Grid::from_text(text, name, &specs));
    Ok(grid.map_err(input)?.len())
}

/// Shard `index` of `count` of a sweep: the CSV of `esosmc sweep` (header,
/// then the rows of the points `Shard { index, count }.range(points)`, a
/// contiguous block). The shards' rows, concatenated in shard order under
/// one header, are the bytes of the whole sweep.
#[pyfunction]
pub fn sweep_shard(
    py: Python<'_>,
    text: &str,
    name: &str,
    specs: Vec<String>,
    full: bool,
    index: usize,
    count: usize,
) -> PyResult<String> {
    let csv = py.allow_threads(|| -> PyResult<Vec<u8>> {
        let grid = Grid::from_text(text, name, &specs).map_err(input)?;
        if index >= count {
            return Err(input(format!(
                "shard {index} of {count}: expected 0 ≤ index < count"
            )));
        }
        let points = Shard { index, count }.range(grid.len());
        let outcomes = sweep::run_points(&grid, full, points, || ());
        let mut buf = Vec::new();
        sweep::write_csv(&mut buf, &grid, &outcomes, full).map_err(failed)?;
        Ok(buf)
    })?;
    String::from_utf8(csv).map_err(failed)
}
