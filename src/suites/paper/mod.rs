//! `esosmc reproduce`: the paper's five simulations end to end.
//!
//! The scenario files of `scenarios/paper/` are compiled into the binary, so
//! the command works from any folder and runs exactly those files. It runs the
//! five scenarios in parallel, probes the nominal linear loop with small
//! sinusoids ([`crate::studies::sine_probe::sine_response`]), draws every figure of
//! docs/scenarios.md §2 and §3 (PNG and SVG) plus the analysis figures, and writes
//! `report.md`, a self-contained `report.html` and `metrics.json` into one
//! output folder, all or nothing ([`StagedDir`]).
//!
//! Every number in the report is computed in the run; the paper's values
//! ([`PAPER_TABLES`]) are the only constants.

mod evidence;
mod figures;
mod text;

use crate::lti::paper::{LinearPlant, LoopParams};
use crate::render::output::{metrics_document, StagedDir};
use crate::render::plot::Figure;
use crate::scenario::{Scenario, ScenarioError};
use crate::sim::simulate::{run_all, ControllerResult, Keep};
use crate::studies::sine_probe::{sine_response, SineFit};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The paper's scenario files, embedded: (path in the repository, text).
pub const PAPER_SCENARIOS: [(&str, &str); 5] = [
    (
        "scenarios/paper/case1.toml",
        include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/paper/case1.toml"
        )),
    ),
    (
        "scenarios/paper/case2.toml",
        include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/paper/case2.toml"
        )),
    ),
    (
        "scenarios/paper/case3.toml",
        include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/paper/case3.toml"
        )),
    ),
    (
        "scenarios/paper/case4.toml",
        include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/paper/case4.toml"
        )),
    ),
    (
        "scenarios/paper/manipulator.toml",
        include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/paper/manipulator.toml"
        )),
    ),
];

/// The paper's absolute average errors in degrees (Tables 2-4):
/// (scenario name, ESO-based SMC, ESO-based PIDSMC).
pub const PAPER_TABLES: [(&str, &str, f64, f64); 3] = [
    ("case1", "Table 2", 2.404196, 1.547471),
    ("case2", "Table 3", 0.279947, 0.182187),
    ("case3", "Table 4", 0.212769, 0.139154),
];

/// The parameters of the paper's Figures 3 and 5: (a, K, εo, εc, c1, c2).
pub const FIG5_PARAMS: (f64, f64, f64, f64, f64, f64) = (30.0, 20.0, 1.0, 1.0, 5.0, 2.5);

/// The scenario names the report expects, in order.
pub const SCENARIO_NAMES: [&str; 5] = ["case1", "case2", "case3", "case4", "manipulator"];

/// Disturbance frequencies probed for the theory-vs-simulation figure (rad/s).
pub const SINE_FREQUENCIES: [f64; 10] = [0.1, 0.2, 0.5, 0.9, 2.0, 5.0, 9.0, 24.0, 50.0, 100.0];

/// Amplitude of the probing disturbance: small enough for both saturations
/// to stay linear.
pub const SINE_AMPLITUDE: f64 = 1e-3;

/// Parses the embedded paper scenarios, in [`SCENARIO_NAMES`] order.
pub fn paper_scenarios() -> Result<Vec<Scenario>, ScenarioError> {
    PAPER_SCENARIOS
        .iter()
        .map(|(path, text)| Scenario::from_toml(text, &format!("{path} (embedded)")))
        .collect()
}

/// How to reproduce.
#[derive(Clone, Debug)]
pub struct Options {
    /// Output folder (replaced as a whole).
    pub out: PathBuf,
    /// Show progress bars on stderr (drawn only when it is a terminal).
    pub progress: bool,
    /// Frequencies of the sine probes (rad/s).
    pub sine_frequencies: Vec<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            out: PathBuf::from("results/paper"),
            progress: true,
            sine_frequencies: SINE_FREQUENCIES.to_vec(),
        }
    }
}

/// One scenario and what its controllers produced.
#[derive(Clone, Debug)]
pub struct ScenarioRun {
    /// The scenario.
    pub scenario: Scenario,
    /// One result per controller, in the scenario's order, time series kept.
    pub results: Vec<ControllerResult>,
    /// Wall time of the run (s).
    pub seconds: f64,
}

impl ScenarioRun {
    /// The result of the first controller of `kind` (`eso-smc`, `eso-pidsmc`).
    pub fn by_kind(&self, kind: &str) -> Option<&ControllerResult> {
        self.results.iter().find(|r| r.kind == kind)
    }
}

/// The sine probes of one controller of Table 1.
#[derive(Clone, Debug)]
pub struct SineProbe {
    /// Controller kind.
    pub kind: &'static str,
    /// Loop parameters.
    pub params: LoopParams,
    /// One fit per frequency.
    pub fits: Vec<SineFit>,
}

/// One way a reproduction's results differ from the paper's: a ratio
/// PIDSMC/SMC whose verdict or value differs from the paper's, errors more
/// than 10 % from the paper's, or a claim of the paper (case 4 "similar", the
/// arm "much smaller") that the run does not bear out.
#[derive(Clone, Debug, PartialEq)]
pub struct Difference {
    /// A few words for the terminal (`case1 (Table 2) PIDSMC/SMC 1.655,
    /// paper 0.644`).
    pub short: String,
    /// A sentence for the report.
    pub long: String,
}

/// What a reproduction produced.
#[derive(Clone, Debug)]
pub struct Reproduction {
    /// The runs, in [`SCENARIO_NAMES`] order.
    pub runs: Vec<ScenarioRun>,
    /// The sine probes (SMC then PIDSMC, Table 1 parameters).
    pub probes: Vec<SineProbe>,
    /// The files written, relative to the output folder, sorted.
    pub files: Vec<String>,
    /// The output folder.
    pub out: PathBuf,
    /// Where the results differ from the paper's, as the report lists them.
    pub differences: Vec<Difference>,
}

/// `{"scenarios": [<metrics document of each scenario>]}`.
pub fn json_document(runs: &[ScenarioRun]) -> serde_json::Value {
    let docs: Vec<serde_json::Value> = runs
        .iter()
        .map(|r| {
            serde_json::to_value(metrics_document(&r.scenario, &r.results))
                .expect("metrics serialise")
        })
        .collect();
    serde_json::json!({ "scenarios": docs })
}

/// Why a reproduction failed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ReproduceError {
    /// The output folder cannot be written (bad input).
    Output(String),
    /// A run, a probe or writing a file failed.
    Failed(String),
}

impl std::fmt::Display for ReproduceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReproduceError::Output(m) | ReproduceError::Failed(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for ReproduceError {}

impl From<crate::files::destination::OutputError> for ReproduceError {
    fn from(e: crate::files::destination::OutputError) -> Self {
        if e.exit_code() == 2 {
            ReproduceError::Output(e.to_string())
        } else {
            ReproduceError::Failed(e.to_string())
        }
    }
}

impl From<String> for ReproduceError {
    fn from(m: String) -> Self {
        ReproduceError::Failed(m)
    }
}

/// A plain-text summary: mean |e| (deg) of each controller and channel, with
/// the paper's value where it has one, then one line saying where the results
/// differ from the paper and where the report explains it.
pub fn summary(rep: &Reproduction) -> String {
    use std::fmt::Write as _;
    let mut s = format!(
        "{:<12} {:<18} {:<4} {:>14} {:>14}\n",
        "scenario", "controller", "ch", "mean|e| (deg)", "paper (deg)"
    );
    for run in &rep.runs {
        let paper = PAPER_TABLES.iter().find(|t| t.0 == run.scenario.name);
        for r in &run.results {
            for m in &r.metrics {
                let pv = paper.and_then(|t| match r.kind {
                    "eso-smc" => Some(t.2),
                    "eso-pidsmc" => Some(t.3),
                    _ => None,
                });
                let _ = writeln!(
                    s,
                    "{:<12} {:<18} {:<4} {:>14.6} {:>14}",
                    run.scenario.name,
                    r.name,
                    m.channel,
                    m.mean_abs_error_deg,
                    pv.map_or("-".to_string(), |v| format!("{v:.6}"))
                );
            }
        }
    }
    s.push_str(&differences_line(rep));
    s.push('\n');
    s
}

/// `Differs from the paper: …; see DIR/report.md §…` (or that nothing does).
pub fn differences_line(rep: &Reproduction) -> String {
    let report = rep.out.join("report.md");
    let section = text::DIFFERENCES_HEADING;
    if rep.differences.is_empty() {
        return format!(
            "Agrees with the paper (every ratio and error within {:.0} %); see {} §{section}",
            100.0 * text::DIFFERENCE,
            report.display()
        );
    }
    let list: Vec<&str> = rep.differences.iter().map(|d| d.short.as_str()).collect();
    format!(
        "Differs from the paper: {}; see {} §{section}",
        list.join("; "),
        report.display()
    )
}

fn progress_style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_spinner())
}

/// Runs the scenarios (which must be the paper's five, in [`SCENARIO_NAMES`]
/// order; their durations and steps may be changed) and writes the output
/// folder `opts.out`.
pub fn reproduce(scenarios: Vec<Scenario>, opts: &Options) -> Result<Reproduction, ReproduceError> {
    let names: Vec<&str> = scenarios.iter().map(|s| s.name.as_str()).collect();
    if names != SCENARIO_NAMES {
        return Err(ReproduceError::Failed(format!(
            "reproduce needs the scenarios {SCENARIO_NAMES:?} in that order, got {names:?}"
        )));
    }
    crate::render::plot::register_fonts()?;
    // Prepare the output folder first, so an unwritable path fails before work.
    let staged = StagedDir::new(&opts.out)?;

    let multi = MultiProgress::with_draw_target(if opts.progress {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let spinner = |label: String| {
        let pb = multi.add(ProgressBar::new_spinner());
        pb.set_style(progress_style("{spinner} {prefix:<12} {msg}"));
        pb.set_prefix(label);
        pb.set_message("running");
        pb.enable_steady_tick(Duration::from_millis(120));
        pb
    };
    let bars: Vec<ProgressBar> = scenarios.iter().map(|s| spinner(s.name.clone())).collect();
    let probe_bar = spinner("sine probes".to_string());

    let table1 = table1_params(&scenarios[1]);
    let (runs, probes) = rayon::join(
        || {
            scenarios
                .into_par_iter()
                .zip(bars.par_iter())
                .map(|(scenario, pb)| {
                    let start = Instant::now();
                    let results = run_all(&scenario, Keep::TimeSeries)
                        .map_err(|e| format!("scenario {}: {e}", scenario.name))?;
                    let seconds = start.elapsed().as_secs_f64();
                    pb.finish_with_message(format!("done in {seconds:.2} s"));
                    Ok(ScenarioRun {
                        scenario,
                        results,
                        seconds,
                    })
                })
                .collect::<Result<Vec<_>, String>>()
        },
        || {
            let r = run_probes(&table1, &opts.sine_frequencies);
            probe_bar.finish_with_message(format!(
                "{} frequencies × {} controllers",
                opts.sine_frequencies.len(),
                table1.len()
            ));
            r
        },
    );
    let runs = runs?;
    let probes = probes?;

    let figures = figures::all(&runs, &probes);
    let draw_bar = multi.add(ProgressBar::new(figures.len() as u64));
    draw_bar.set_style(progress_style("  {prefix:<12} {bar:30} {pos}/{len} {msg}"));
    draw_bar.set_prefix("figures");
    figures
        .par_iter()
        .map(|f| {
            write_figure(&staged, f)?;
            draw_bar.inc(1);
            Ok(())
        })
        .collect::<Result<Vec<()>, String>>()?;
    draw_bar.finish_with_message("PNG + SVG");

    let doc = text::report(&runs, &probes, &figures);
    let differences = text::differences(&runs);
    staged.write("report.md", doc.to_markdown().as_bytes())?;
    let html = doc.to_html(|name| std::fs::read(staged.path(&format!("{name}.png"))).ok());
    staged.write("report.html", html.as_bytes())?;
    let json = serde_json::to_string_pretty(&json_document(&runs)).map_err(|e| e.to_string())?;
    staged.write("metrics.json", format!("{json}\n").as_bytes())?;

    let mut files: Vec<String> = figures
        .iter()
        .flat_map(|f| [format!("{}.png", f.name), format!("{}.svg", f.name)])
        .chain(["report.md", "report.html", "metrics.json"].map(String::from))
        .collect();
    files.sort();
    staged.commit()?;
    Ok(Reproduction {
        runs,
        probes,
        files,
        out: opts.out.clone(),
        differences,
    })
}

/// Table 1's loop parameters, SMC then PIDSMC, from a section 3.1 scenario.
fn table1_params(scenario: &Scenario) -> Vec<(&'static str, LoopParams)> {
    scenario
        .controllers
        .iter()
        .filter_map(|c| {
            Some((
                c.kind.as_str(),
                LoopParams::from_channel(c.params[0].sliding_mode()?),
            ))
        })
        .collect()
}

fn run_probes(
    params: &[(&'static str, LoopParams)],
    omegas: &[f64],
) -> Result<Vec<SineProbe>, String> {
    let jobs: Vec<(usize, f64)> = (0..params.len())
        .flat_map(|i| omegas.iter().map(move |&w| (i, w)))
        .collect();
    let fits: Vec<SineFit> = jobs
        .par_iter()
        .map(|&(i, w)| {
            let p = &params[i].1;
            sine_response(p, &LinearPlant::nominal(p.b0), w, SINE_AMPLITUDE)
                .map_err(|e| format!("sine probe at {w} rad/s: {e}"))
        })
        .collect::<Result<_, _>>()?;
    Ok(params
        .iter()
        .enumerate()
        .map(|(i, (kind, p))| SineProbe {
            kind,
            params: *p,
            fits: fits
                .iter()
                .zip(&jobs)
                .filter(|(_, j)| j.0 == i)
                .map(|(f, _)| *f)
                .collect(),
        })
        .collect())
}

fn write_figure(staged: &StagedDir, f: &Figure) -> Result<(), String> {
    f.write_png(&staged.path(&format!("{}.png", f.name)))?;
    staged
        .write(&format!("{}.svg", f.name), f.to_svg()?.as_bytes())
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn embedded_scenarios_equal_the_files() {
        for (path, text) in PAPER_SCENARIOS {
            let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
            let on_disk = std::fs::read_to_string(&file).unwrap();
            assert_eq!(text, on_disk, "{path} differs from the embedded copy");
        }
        let names: Vec<String> = paper_scenarios()
            .unwrap()
            .into_iter()
            .map(|s| s.name)
            .collect();
        assert_eq!(names, SCENARIO_NAMES);
    }

    #[test]
    fn reproduce_writes_every_file() {
        // Shortened runs (1 s, coarser step) and two probes keep this quick.
        let scenarios: Vec<Scenario> = paper_scenarios()
            .unwrap()
            .into_iter()
            .map(|mut s| {
                s.duration = 1.0;
                s.step = 1e-4;
                s
            })
            .collect();
        let out =
            std::env::temp_dir().join(format!("esosmc-reproduce-test-{}", std::process::id()));
        let opts = Options {
            out: out.clone(),
            progress: false,
            sine_frequencies: vec![20.0, 100.0],
        };
        let rep = reproduce(scenarios, &opts).unwrap();
        let mut expected: Vec<String> = Vec::new();
        for stem in figures::EXPECTED {
            expected.push(format!("{stem}.png"));
            expected.push(format!("{stem}.svg"));
        }
        expected.extend(["report.md", "report.html", "metrics.json"].map(String::from));
        expected.sort();
        assert_eq!(rep.files, expected);
        for f in &rep.files {
            let meta = std::fs::metadata(out.join(f)).unwrap();
            assert!(meta.len() > 100, "{f} is empty");
        }
        let png = std::fs::read(out.join("fig07_case1_error.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let width = u32::from_be_bytes([png[16], png[17], png[18], png[19]]);
        assert!(width >= 1200, "PNG width {width}");
        let html = std::fs::read_to_string(out.join("report.html")).unwrap();
        assert!(html.contains("data:image/png;base64,"));
        assert!(!html.contains("src=\"http"), "nothing fetched");
        let md = std::fs::read_to_string(out.join("report.md")).unwrap();
        for stem in figures::EXPECTED {
            assert!(
                md.contains(&format!("({stem}.png)")),
                "{stem} not in report.md"
            );
        }
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("metrics.json")).unwrap()).unwrap();
        assert_eq!(json["scenarios"].as_array().unwrap().len(), 5);
        // The summary's last line names each difference the report lists, and
        // the report's section.
        let summary = summary(&rep);
        let last = summary.lines().last().unwrap();
        assert_eq!(last, differences_line(&rep));
        let section = format!("## {}", text::DIFFERENCES_HEADING);
        assert!(md.contains(&section));
        assert!(last.ends_with(&format!(
            "see {} §{}",
            out.join("report.md").display(),
            text::DIFFERENCES_HEADING
        )));
        for d in &rep.differences {
            assert!(last.contains(&d.short), "{last}");
            assert!(md.contains(&d.long), "{} not in the report", d.long);
        }
        std::fs::remove_dir_all(&out).unwrap();
    }

    #[test]
    fn reproduce_refuses_other_scenarios() {
        let mut s = paper_scenarios().unwrap();
        s.swap(0, 1);
        let opts = Options {
            out: std::env::temp_dir().join("esosmc-never-written"),
            ..Options::default()
        };
        assert!(reproduce(s, &opts)
            .unwrap_err()
            .to_string()
            .contains("in that order"));
        assert!(!opts.out.exists());
    }
}
