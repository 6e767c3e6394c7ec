//! The optimiser comparison behind `esosmc tune`'s choice of CMA-ES: on the
//! paper's cases 1-3 (case 2's `[tune]` table, scenarios/study/
//! case2_tune.toml, on each case's reference, disturbance and initial
//! state), the best objective CMA-ES reaches against a random search with
//! the same budget and seed, per controller. Run by `bench/studies.sh`
//! (`cargo bench --bench optimiser`); the table is quoted in BENCHMARKS.md.

use esosmc::studies::tune::{random_search, Start, Tuning};

const BUDGET: usize = 300;

fn case_text(case: &str) -> String {
    let tune = std::fs::read_to_string("scenarios/study/case2_tune.toml").unwrap();
    let paper = std::fs::read_to_string(format!("scenarios/paper/{case}.toml")).unwrap();
    let mut doc: toml::Table = toml::from_str(&tune).unwrap();
    let p: toml::Table = toml::from_str(&paper).unwrap();
    for key in ["reference", "disturbance", "initial"] {
        match p.get(key) {
            Some(v) => doc.insert(key.to_string(), v.clone()),
            None => doc.remove(key),
        };
    }
    toml::to_string(&doc).unwrap()
}

fn main() {
    println!("| case | controller | start | CMA-ES ({BUDGET}) | random search ({BUDGET}) |");
    println!("|---|---|---|---|---|");
    for case in ["case1", "case2", "case3"] {
        let t =
            Tuning::from_text(case_text(case), case.to_string(), Some(BUDGET), Some(1)).unwrap();
        for c in &t.tune.controllers {
            let r = t.run(c, Start::File, &|| {}).unwrap();
            let (random, _) = random_search(&t, c, BUDGET);
            println!(
                "| {case} | {} | {:.4e} | {:.4e} ({} evaluations) | {:.4e} |",
                c.name, r.start_objective, r.objective, r.evaluations, random
            );
        }
    }
}
