//! `esosmc sweep`.

use super::common::{emit, input_error, output_error, progress_bar, run_error, Failure};
use esosmc::render::output::StagedFiles;
use esosmc::studies::sweep::{self, Grid, Outcome};
use std::path::{Path, PathBuf};

// The command's doc comment, its help text, is on [`super::Command`].
#[derive(clap::Args)]
pub struct SweepArgs {
    /// The scenario file (TOML).
    pub file: PathBuf,
    /// An axis of the grid, `KEY=VALUES` (repeatable; the first varies
    /// slowest). KEY as errors name it, `[*]` for every element:
    /// `controller[*].channel[0].k`. VALUES: `v1,v2,…`, `start:stop:count`
    /// (both ends included) or `start:stop:count:log`.
    #[arg(long = "set", value_name = "KEY=VALUES", required = true)]
    pub set: Vec<String>,
    /// Write the CSV to FILE (replaced only when the sweep succeeds) and
    /// print the best point of each controller; without it the CSV goes to
    /// stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Every metric (the law and plant evaluated at the output samples), not
    /// only the tracking-error ones.
    #[arg(long)]
    pub full: bool,
    /// Also draw FILE's stem .png and .svg (needs --out): mean |e| against
    /// the first axis with several values, one panel per controller, one
    /// line per value of the second such axis (log x for a `:log` range).
    #[arg(long, requires = "out")]
    pub plot: bool,
    /// Run part I of K of the grid's points (I from 0; needs --out): the
    /// CSV of those points, for `esosmc merge`.
    #[arg(long, value_name = "I/K", requires = "out", conflicts_with = "plot")]
    pub shard: Option<String>,
}

/// `FILE`'s stem with the extension `ext`, beside it: `a/exp.v1.csv` →
/// `a/exp.v1.png`.
fn beside_stem(file: &Path, ext: &str) -> PathBuf {
    let stem = file.file_stem().unwrap_or_default().to_string_lossy();
    file.with_file_name(format!("{stem}.{ext}"))
}

/// `esosmc sweep FILE --set KEY=VALUES …`: the grid's runs as CSV, on stdout
/// or to `--out` (with `--plot`, its figure beside it).
pub(crate) fn sweep(args: SweepArgs) -> Result<(), Failure> {
    let SweepArgs {
        file,
        set,
        out,
        full,
        plot,
        shard,
    } = args;
    let shard = super::common::shard(shard.as_deref())?;
    let grid = Grid::new(&file, &set).map_err(input_error)?;
    let points = shard.map_or(0..grid.len(), |s| s.range(grid.len()));
    if plot {
        sweep::plot_axes(&grid).map_err(input_error)?;
        esosmc::render::plot::register_fonts().map_err(run_error)?;
    }
    // The CSV (and the figure's files) are staged beside their targets and
    // renamed into place at the end: every refusal comes before any work, a
    // failed sweep leaves no partial file.
    let targets = out.as_deref().map(|p| targets(p, plot)).transpose()?;
    let staged = targets
        .as_deref()
        .map(StagedFiles::new)
        .transpose()
        .map_err(output_error)?;
    let runs: u64 = grid.scenarios[points.clone()]
        .iter()
        .map(|s| s.controllers.len() as u64)
        .sum();
    let bar = progress_bar(runs, "sweep {bar:30} {pos}/{len} runs, {eta} left");
    let outcomes = sweep::run_points(&grid, full, points.clone(), || bar.inc(1));
    bar.finish_and_clear();
    let (Some(staged), Some(targets)) = (staged, targets) else {
        let mut buf = Vec::new();
        sweep::write_csv(&mut buf, &grid, &outcomes, full).map_err(run_error)?;
        return emit(&String::from_utf8_lossy(&buf));
    };
    let target = &targets[0];
    let csv = staged.file(0).map_err(output_error)?;
    sweep::write_csv(std::io::BufWriter::new(csv), &grid, &outcomes, full)
        .map_err(|e| run_error(format!("{}: {e}", target.display())))?;
    if plot {
        write_figure(&file, &grid, &outcomes, &staged, &targets)?;
    }
    staged.commit().map_err(output_error)?;
    let also: String = targets[1..]
        .iter()
        .map(|f| format!(" and {}", f.display()))
        .collect();
    emit(&format!(
        "{}wrote {} points, {runs} runs ({}) to {}{also}\n",
        sweep::summary(&grid, &outcomes),
        points.len(),
        if full {
            "every metric"
        } else {
            "tracking metrics"
        },
        target.display()
    ))
}

/// The files a sweep with `--out out` writes: the CSV, and with `--plot` the
/// figure's PNG and SVG beside it (refused when the CSV itself is named as a
/// figure).
fn targets(out: &Path, plot: bool) -> Result<Vec<PathBuf>, Failure> {
    let mut t = vec![out.to_path_buf()];
    if !plot {
        return Ok(t);
    }
    let ext = out.extension().map(|e| e.to_ascii_lowercase());
    if ext.as_deref().is_some_and(|e| e == "png" || e == "svg") {
        return Err(input_error(format!(
            "{}: refused: --plot writes the figure beside the CSV as {} and {}, \
             so the CSV cannot be named .{}: give --out a .csv name",
            out.display(),
            beside_stem(out, "png").display(),
            beside_stem(out, "svg").display(),
            ext.unwrap_or_default().to_string_lossy()
        )));
    }
    t.extend(["png", "svg"].map(|ext| beside_stem(out, ext)));
    Ok(t)
}

/// Draws the sweep's figure into the staged PNG and SVG (`targets[1..]`).
fn write_figure(
    file: &Path,
    grid: &Grid,
    outcomes: &[Outcome],
    staged: &StagedFiles,
    targets: &[PathBuf],
) -> Result<(), Failure> {
    let name = targets[0]
        .with_extension("")
        .file_name()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned();
    let axis = sweep::plot_axes(grid).map_err(run_error)?.0;
    let title = format!(
        "Sweep of {}: mean |e| by {}",
        file.display(),
        grid.axes[axis].key
    );
    let fig = sweep::figure(grid, outcomes, &name, &title).map_err(run_error)?;
    let (png, svg) = (staged.path(1), staged.path(2));
    let (Some(png), Some(svg)) = (png, svg) else {
        return Err(run_error("the staged figures are missing"));
    };
    fig.write_png(png).map_err(run_error)?;
    let text = fig.to_svg().map_err(run_error)?;
    std::fs::write(svg, text).map_err(|e| run_error(format!("{}: {e}", targets[2].display())))
}
