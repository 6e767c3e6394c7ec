//! The files of a Monte Carlo study: a part of a sharded run (`part.json`,
//! `samples.csv`) and the whole study (`samples.csv`, `summary.csv`,
//! `summary.json`, `report.md`, `histogram` and `ecdf` figures), which the
//! unsharded run and `esosmc merge` write from the same rows.

use super::montecarlo::MonteCarloError;
use super::montecarlo::{
    read_samples_csv, samples_csv, summarise, summary_csv, ControllerSummary, Meta, Row,
    PERCENTILES,
};
use super::shard::Shard;
use crate::files::destination::StagedDir;
use crate::render::plot::{Figure, Panel, Series};
use std::path::Path;

/// A failure to write a study's file.
fn failed(e: impl std::fmt::Display) -> MonteCarloError {
    MonteCarloError::Write(e.to_string())
}

/// Writes `f` as `NAME.png` and `NAME.svg` into `staged`.
pub(crate) fn write_figure(staged: &StagedDir, f: &Figure) -> Result<(), MonteCarloError> {
    f.write_png(&staged.path(&format!("{}.png", f.name)))
        .map_err(failed)?;
    let svg = f.to_svg().map_err(failed)?;
    Ok(staged.write(&format!("{}.svg", f.name), svg.as_bytes())?)
}

/// The metrics the figures draw, when the study has them.
const DRAWN: [&str; 4] = ["mean_abs_error", "itae", "control_tv", "max_abs_control"];

/// `part.json`: the study and the shard.
#[derive(serde::Serialize, serde::Deserialize)]
struct PartFile {
    study: Meta,
    shard_index: usize,
    shard_count: usize,
}

/// Writes one part of a sharded study into `staged`.
pub fn write_part(
    staged: &StagedDir,
    meta: &Meta,
    shard: Shard,
    rows: &[Row],
) -> Result<(), MonteCarloError> {
    let part = PartFile {
        study: meta.clone(),
        shard_index: shard.index,
        shard_count: shard.count,
    };
    let json = serde_json::to_string_pretty(&part).map_err(failed)?;
    staged.write("part.json", format!("{json}\n").as_bytes())?;
    let csv = samples_csv(meta, rows).map_err(failed)?;
    Ok(staged.write("samples.csv", &csv)?)
}

/// Reads the part in folder `dir`.
pub fn read_part(dir: &Path) -> Result<(String, Meta, Shard, Vec<Row>), String> {
    let name = dir.display().to_string();
    let read = |f: &str| {
        std::fs::read(dir.join(f))
            .map_err(|e| format!("{name}: {f}: {e} (is it a part written by montecarlo --shard?)"))
    };
    let part: PartFile = serde_json::from_slice(&read("part.json")?)
        .map_err(|e| format!("{name}: part.json: {e}"))?;
    let shard = Shard::parse(&format!("{}/{}", part.shard_index, part.shard_count))
        .map_err(|e| format!("{name}: part.json: {e}"))?;
    let rows = read_samples_csv(&part.study, &read("samples.csv")?, &name)?;
    let want = shard.range(part.study.samples);
    let controllers = part.study.controllers.len();
    let ok = rows.iter().all(|r| want.contains(&r.sample))
        && (rows.is_empty() || rows.len() % controllers.max(1) == 0);
    if !ok {
        return Err(format!(
            "{name}: samples.csv does not hold the samples of shard {shard}"
        ));
    }
    Ok((name, part.study, shard, rows))
}

/// Writes the whole study into `staged`; returns its summary.
pub fn write_study(
    staged: &StagedDir,
    meta: &Meta,
    rows: &[Row],
) -> Result<Vec<ControllerSummary>, MonteCarloError> {
    let summary = summarise(meta, rows);
    let csv = samples_csv(meta, rows).map_err(failed)?;
    staged.write("samples.csv", &csv)?;
    let csv = summary_csv(&summary).map_err(failed)?;
    staged.write("summary.csv", &csv)?;
    let doc =
        serde_json::json!({ "study": meta, "percentiles": PERCENTILES, "controllers": summary });
    let json = serde_json::to_string_pretty(&doc).map_err(failed)?;
    staged.write("summary.json", format!("{json}\n").as_bytes())?;
    crate::render::plot::register_fonts().map_err(failed)?;
    for f in figures(meta, &summary) {
        write_figure(staged, &f)?;
    }
    staged.write("report.md", report(meta, &summary).as_bytes())?;
    Ok(summary)
}

/// The histogram and ECDF figures: a panel per drawn metric and channel, a
/// line per controller.
fn figures(meta: &Meta, summary: &[ControllerSummary]) -> Vec<Figure> {
    let mut hist = Vec::new();
    let mut ecdf = Vec::new();
    let Some(first) = summary.first() else {
        return Vec::new();
    };
    for (ch, (channel, metrics)) in first.channels.iter().enumerate() {
        for m in metrics.iter().filter(|m| DRAWN.contains(&m.metric)) {
            let mut h = Vec::new();
            let mut e = Vec::new();
            for (k, c) in summary.iter().enumerate() {
                let Some(s) = c
                    .channels
                    .get(ch)
                    .and_then(|(_, ms)| ms.iter().find(|x| x.metric == m.metric))
                else {
                    continue;
                };
                let color = super::sweep::PALETTE[k % super::sweep::PALETTE.len()];
                h.push(Series::line(
                    c.controller.clone(),
                    color,
                    histogram(&s.sorted, 30),
                ));
                let n = s.sorted.len() as f64;
                let points = s
                    .sorted
                    .iter()
                    .enumerate()
                    .map(|(i, &x)| (x, (i + 1) as f64 / n))
                    .collect();
                e.push(Series::line(c.controller.clone(), color, points));
            }
            let title = format!("{} ({channel})", m.metric);
            hist.push(Panel::lines(title.clone(), m.metric, "samples", h));
            ecdf.push(Panel::lines(title, m.metric, "fraction ≤ x", e));
        }
    }
    let what = format!("{} samples of {}", meta.samples, meta.scenario);
    vec![
        Figure::grid("histogram", format!("Histograms, {what}"), hist, 2),
        Figure::grid("ecdf", format!("Empirical CDFs, {what}"), ecdf, 2),
    ]
}

/// A histogram of `sorted` in `bins` equal bins, as a step line.
fn histogram(sorted: &[f64], bins: usize) -> Vec<(f64, f64)> {
    let (Some(&lo), Some(&hi)) = (sorted.first(), sorted.last()) else {
        return Vec::new();
    };
    let width = if hi > lo {
        (hi - lo) / bins as f64
    } else {
        1.0
    };
    let mut counts = vec![0usize; bins];
    for &x in sorted {
        let b = (((x - lo) / width) as usize).min(bins - 1);
        counts[b] += 1;
    }
    let mut out = vec![(lo, 0.0)];
    for (b, &c) in counts.iter().enumerate() {
        let (a, z) = (lo + b as f64 * width, lo + (b + 1) as f64 * width);
        out.extend([(a, c as f64), (z, c as f64)]);
    }
    out.push((lo + bins as f64 * width, 0.0));
    out
}

/// `report.md`: per controller the probability of failure and the
/// percentiles of each metric.
fn report(meta: &Meta, summary: &[ControllerSummary]) -> String {
    let mut t = format!(
        "# Monte Carlo: {}\n\n{} samples of `{}` (seed {}), drawn keys: {}.\n\n",
        meta.scenario,
        meta.samples,
        meta.file,
        meta.seed,
        meta.keys
            .iter()
            .map(|k| format!("`{k}`"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for c in summary {
        t += &format!(
            "## {}\n\nProbability of failure: {} ({} of {} samples).\n\n\
             | channel | metric | count | p5 | p50 | p95 | p99 |\n|---|---|---|---|---|---|---|\n",
            c.controller, c.probability_of_failure, c.failures, c.samples
        );
        for (ch, metrics) in &c.channels {
            for m in metrics {
                let p = m.percentiles.map(|v| format!("{v:.6}"));
                t += &format!(
                    "| {ch} | {} | {} | {} | {} | {} | {} |\n",
                    m.metric, m.count, p[0], p[1], p[2], p[3]
                );
            }
        }
        t += "\n";
    }
    t += "![histograms](histogram.png)\n\n![ECDFs](ecdf.png)\n";
    t
}

/// The summary as a text table for the terminal.
pub fn summary_text(summary: &[ControllerSummary]) -> String {
    let mut t = String::new();
    for c in summary {
        t += &format!(
            "{}: probability of failure {:.4} ({} of {})\n",
            c.controller, c.probability_of_failure, c.failures, c.samples
        );
        for (ch, metrics) in &c.channels {
            for m in metrics {
                let p = m.percentiles.map(|v| format!("{v:.6e}"));
                t += &format!(
                    "  {ch} {:<20} p5 {}  p50 {}  p95 {}  p99 {}\n",
                    m.metric, p[0], p[1], p[2], p[3]
                );
            }
        }
    }
    t
}
