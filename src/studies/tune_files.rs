//! The files of a tune: `tuned.toml` (the scenario with the tuned keys set in
//! place, comments kept: `esosmc run` runs it), `tune.json` (each
//! controller's start, best values, objective and convergence), `gains.csv`
//! (the table of tuned gains), `report.md` and the `convergence` figure.

use super::montecarlo::MonteCarloError;
use super::montecarlo_files::write_figure;
use super::tune::{tuned_text, TuneError, TuneResult, Tuning, VIOLATED};
use crate::files::destination::StagedDir;
use crate::render::plot::{Figure, Panel, Series};

fn failed(e: impl std::fmt::Display) -> TuneError {
    TuneError::Edit(e.to_string())
}

/// Writes every file of the tune of `t` into `staged`.
pub fn write_tune(staged: &StagedDir, t: &Tuning, results: &[TuneResult]) -> Result<(), TuneError> {
    let pairs: Vec<_> = t.tune.controllers.iter().zip(results).collect();
    staged
        .write("tuned.toml", tuned_text(t, &pairs)?.as_bytes())
        .map_err(failed)?;
    let doc = serde_json::json!({
        "file": t.file,
        "budget": t.tune.budget,
        "seed": t.tune.seed,
        "controllers": results,
    });
    let json = serde_json::to_string_pretty(&doc).map_err(failed)?;
    staged
        .write("tune.json", format!("{json}\n").as_bytes())
        .map_err(failed)?;
    staged
        .write("gains.csv", &gains_csv(results)?)
        .map_err(failed)?;
    staged
        .write("report.md", report(t, results).as_bytes())
        .map_err(failed)?;
    crate::render::plot::register_fonts().map_err(failed)?;
    write_figure(staged, &convergence(results)).map_err(|e: MonteCarloError| failed(e))
}

/// `gains.csv`: controller, key, start, tuned.
fn gains_csv(results: &[TuneResult]) -> Result<Vec<u8>, TuneError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["controller", "key", "start", "tuned"])
        .map_err(failed)?;
    for r in results {
        for ((k, s), b) in r.keys.iter().zip(&r.start).zip(&r.best) {
            w.write_record([
                r.controller.clone(),
                k.clone(),
                s.to_string(),
                b.to_string(),
            ])
            .map_err(failed)?;
        }
    }
    w.into_inner().map_err(failed)
}

/// The best score so far against the evaluations, one line per controller
/// (log y; infeasible scores left out).
fn convergence(results: &[TuneResult]) -> Figure {
    let series = results
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let points = r
                .history
                .iter()
                .filter(|(_, v)| *v < VIOLATED && *v > 0.0)
                .map(|&(n, v)| (n as f64, v.log10()))
                .collect();
            Series::line(
                r.controller.clone(),
                super::sweep::PALETTE[k % super::sweep::PALETTE.len()],
                points,
            )
        })
        .collect();
    let panel = Panel::lines(
        "best objective so far",
        "evaluations",
        "log10 objective",
        series,
    );
    Figure::grid("convergence", "Tune: convergence", vec![panel], 1)
}

/// `report.md`: the objective and the table of tuned gains.
fn report(t: &Tuning, results: &[TuneResult]) -> String {
    let objective: Vec<String> = t
        .tune
        .objective
        .iter()
        .map(|(m, w)| format!("{w} · {}", m.name()))
        .collect();
    let mut s = format!(
        "# Tune of {}\n\nObjective: {} (summed over channels){}; budget {} evaluations per \
         controller, seed {}.\n\n| controller | key | start | tuned |\n|---|---|---|---|\n",
        t.scenario.name,
        objective.join(" + "),
        match &t.tune.robust {
            Some(r) => format!(
                ", robust over {} plants of [uncertainty] ({:?})",
                r.samples, r.form
            ),
            None => String::new(),
        },
        t.tune.budget,
        t.tune.seed
    );
    for r in results {
        for ((k, a), b) in r.keys.iter().zip(&r.start).zip(&r.best) {
            s += &format!("| {} | `{k}` | {a:.6} | {b:.6} |\n", r.controller);
        }
    }
    s += "\n| controller | start objective | tuned objective | feasible | evaluations |\n|---|---|---|---|---|\n";
    for r in results {
        s += &format!(
            "| {} | {:.6e} | {:.6e} | {} | {} |\n",
            r.controller, r.start_objective, r.objective, r.feasible, r.evaluations
        );
    }
    s += "\n![convergence](convergence.png)\n";
    s
}
