//! The files of a tune: `tuned.toml` (the scenario with the tuned keys set in
//! place, comments kept: `esosmc run` runs it), `tune.json` (each
//! controller's start, best values, objective and convergence), `gains.csv`
//! (the table of tuned gains), `report.md` and the `convergence` figure; and
//! the part a `tune --shard I/K` writes (`tune-part.json`: its restarts of
//! every controller), which `esosmc merge` turns into the same files as the
//! unsharded tune.

use super::montecarlo::MonteCarloError;
use super::montecarlo_files::write_figure;
use super::shard::Shard;
use super::tune::{best_restart, tuned_text, TuneError, TuneResult, Tuning, VIOLATED};
use crate::files::destination::StagedDir;
use crate::render::plot::{Figure, Panel, Series};
use std::path::Path;

/// The file name of a tune's part.
pub const PART_FILE: &str = "tune-part.json";

/// A tune's part: the file it tuned (name and text, so that the merge needs
/// nothing else), the settings every part must share, and its restarts.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TunePart {
    /// The scenario file as named on the command line.
    pub file: String,
    /// Its text.
    pub text: String,
    /// Evaluations per restart.
    pub budget: usize,
    /// The tune's seed.
    pub seed: u64,
    /// Restarts of the whole tune.
    pub restarts: usize,
    /// `I` of `--shard I/K`.
    pub shard_index: usize,
    /// `K`.
    pub shard_count: usize,
    /// Per controller of `[tune]`, its restarts of this shard, in order.
    pub controllers: Vec<Vec<TuneResult>>,
}

/// Writes part `shard` of the tune of `t` (`results`: per controller, the
/// restarts of the shard) into `staged`.
pub fn write_part(
    staged: &StagedDir,
    t: &Tuning,
    shard: Shard,
    results: Vec<Vec<TuneResult>>,
) -> Result<(), TuneError> {
    let part = TunePart {
        file: t.file.clone(),
        text: t.text.clone(),
        budget: t.tune.budget,
        seed: t.tune.seed,
        restarts: t.tune.restarts,
        shard_index: shard.index,
        shard_count: shard.count,
        controllers: results,
    };
    let json = serde_json::to_string_pretty(&part).map_err(failed)?;
    staged
        .write(PART_FILE, format!("{json}\n").as_bytes())
        .map_err(failed)
}

/// Reads the tune part in folder `dir`.
pub fn read_part(dir: &Path) -> Result<TunePart, String> {
    let name = dir.display().to_string();
    let text = crate::scenario::read_input(&dir.join(PART_FILE))
        .map_err(|e| format!("{name}: {PART_FILE}: {}", e.message))?;
    serde_json::from_str(&text).map_err(|e| format!("{name}: {PART_FILE}: {e}"))
}

/// The tune and its results (the best restart of each controller) from every
/// part of a sharded tune, named as given: the same as the unsharded tune's.
/// Refused: parts of different tunes, a shard twice or missing, a restart
/// twice or missing.
pub fn merge_parts(parts: Vec<(String, TunePart)>) -> Result<(Tuning, Vec<TuneResult>), String> {
    let Some((first_name, first)) = parts.first().cloned() else {
        return Err("give at least one part".into());
    };
    let same = |p: &TunePart| {
        (
            &p.file,
            &p.text,
            p.budget,
            p.seed,
            p.restarts,
            p.controllers.len(),
        ) == (
            &first.file,
            &first.text,
            first.budget,
            first.seed,
            first.restarts,
            first.controllers.len(),
        )
    };
    let k = first.shard_count;
    if k > parts.len() {
        // Fewer parts than shards: one is missing (found without a table of
        // `k` entries, `k` being read from a file).
        let present: std::collections::BTreeSet<usize> =
            parts.iter().map(|(_, p)| p.shard_index).collect();
        let i = (0..=parts.len())
            .find(|i| !present.contains(i))
            .unwrap_or(0);
        return Err(format!("shard {i}/{k} is missing"));
    }
    let mut seen = vec![None::<&str>; k];
    for (name, p) in &parts {
        if !same(p) {
            return Err(format!(
                "{name} is a part of another tune than {first_name} (file, text, budget, seed, \
                 restarts or controllers differ)"
            ));
        }
        let shard = format!("{}/{}", p.shard_index, p.shard_count);
        if p.shard_count != k || p.shard_index >= k {
            return Err(format!(
                "{name} is shard {shard}, {first_name} of {k} shards"
            ));
        }
        if let Some(other) = seen[p.shard_index] {
            return Err(format!("{name} and {other} are both shard {shard}"));
        }
        seen[p.shard_index] = Some(name);
    }
    if let Some(i) = seen.iter().position(Option::is_none) {
        return Err(format!("shard {i}/{k} is missing"));
    }
    let t = Tuning::from_text(
        first.text.clone(),
        first.file.clone(),
        Some(first.budget),
        Some(first.seed),
    )
    .map_err(|e| format!("{first_name}: the tuned file: {e}"))?;
    if (first.restarts, first.controllers.len()) != (t.tune.restarts, t.tune.controllers.len()) {
        return Err(format!(
            "{first_name}: {PART_FILE} does not match its own scenario text (restarts or \
             controllers differ)"
        ));
    }
    let mut results = Vec::new();
    for (i, c) in t.tune.controllers.iter().enumerate() {
        let all: Vec<TuneResult> = parts
            .iter()
            .flat_map(|(_, p)| p.controllers[i].iter().cloned())
            .collect();
        let mut order: Vec<usize> = all.iter().map(|r| r.restart).collect();
        order.sort_unstable();
        if order != (0..t.tune.restarts).collect::<Vec<_>>()
            || all.iter().any(|r| r.controller != c.name)
        {
            return Err(format!(
                "the parts do not hold each of the {} restart(s) of `{}` once",
                t.tune.restarts, c.name
            ));
        }
        // Every restart starts where the unsharded tune would: parts run
        // from different starts (`--rule`, `--omega-c`, `--ratio`) are not
        // one tune.
        if all.iter().any(|r| r.start != all[0].start) {
            return Err(format!(
                "the parts tuned `{}` from different starts (--rule, --omega-c or --ratio \
                 differ)",
                c.name
            ));
        }
        results.extend(best_restart(all));
    }
    Ok((t, results))
}

fn failed(e: impl std::fmt::Display) -> TuneError {
    TuneError::Edit(e.to_string())
}

/// Writes every file of the tune of `t` into `staged`.
pub fn write_tune(staged: &StagedDir, t: &Tuning, results: &[TuneResult]) -> Result<(), TuneError> {
    let pairs: Vec<_> = t.tune.controllers.iter().zip(results).collect();
    staged
        .write("tuned.toml", tuned_text(t, &pairs)?.as_bytes())
        .map_err(failed)?;
    let json = serde_json::to_string_pretty(&document(t, results)).map_err(failed)?;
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

/// The document of `tune.json` (also what the Python package's `tune`
/// returns): the file, budget, seed and restarts, and each controller's
/// result.
pub fn document(t: &Tuning, results: &[TuneResult]) -> serde_json::Value {
    serde_json::json!({
        "file": t.file,
        "budget": t.tune.budget,
        "seed": t.tune.seed,
        "restarts": t.tune.restarts,
        "controllers": results,
    })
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
         controller{}, seed {}.\n\n| controller | key | start | tuned |\n|---|---|---|---|\n",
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
        match t.tune.restarts {
            1 => String::new(),
            r => format!(" and restart, {r} restarts (the best shown)"),
        },
        t.tune.seed
    );
    for r in results {
        for ((k, a), b) in r.keys.iter().zip(&r.start).zip(&r.best) {
            s += &format!("| {} | `{k}` | {a:.6} | {b:.6} |\n", r.controller);
        }
    }
    s += "\n| controller | start objective | tuned objective | feasible | evaluations | restart (from 0) |\n|---|---|---|---|---|---|\n";
    for r in results {
        s += &format!(
            "| {} | {:.6e} | {:.6e} | {} | {} | {} |\n",
            r.controller, r.start_objective, r.objective, r.feasible, r.evaluations, r.restart
        );
    }
    s += "\n![convergence](convergence.png)\n";
    s
}
