//! The optimiser comparison behind `esosmc tune`'s choice of CMA-ES: on the
//! paper's cases 1-3 (case 2's `[tune]` table, scenarios/study/
//! case2_tune.toml, on each case's reference, disturbance and initial
//! state), the best objective each optimiser reaches within the same budget
//! of evaluations, per controller: CMA-ES (the `cmaes` crate, as `esosmc
//! tune` runs it), argmin's Nelder-Mead and particle swarm, and a random
//! search. Every optimiser sees the same problem, the score of a point of the
//! unit cube ([`Tuning::score_unit`]), from the same start (Nelder-Mead's
//! simplex is the start and a step of 0.25, CMA-ES's initial σ, along each
//! axis; the swarm covers the cube). Run by `bench/studies.sh` (`cargo bench
//! --bench optimiser`); the table is quoted in BENCHMARKS.md.

use argmin::core::{CostFunction, Error, Executor};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use esosmc::studies::tables::TunedController;
use esosmc::studies::tune::{random_search, Start, Tuning};
use rand_09::SeedableRng;
use std::sync::Mutex;

const BUDGET: usize = 300;
/// Particles of the swarm (argmin's example size for a few dimensions).
const PARTICLES: usize = 20;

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

/// The tune's score as argmin's cost, keeping the best score of the first
/// [`BUDGET`] evaluations (an argmin solver counts iterations, not
/// evaluations: it runs on past the budget, and what it finds there is not
/// counted).
struct Budgeted<'a> {
    t: &'a Tuning,
    c: &'a TunedController,
    /// Evaluations so far and the best score among the first `BUDGET`.
    seen: Mutex<(usize, f64)>,
}

impl Budgeted<'_> {
    fn best(&self) -> f64 {
        self.seen.lock().unwrap().1
    }
}

impl CostFunction for &Budgeted<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, z: &Vec<f64>) -> Result<f64, Error> {
        if self.seen.lock().unwrap().0 >= BUDGET {
            return Ok(f64::INFINITY);
        }
        let score = self.t.score_unit(self.c, z);
        let mut seen = self.seen.lock().unwrap();
        seen.0 += 1;
        seen.1 = seen.1.min(score);
        Ok(score)
    }
}

fn budgeted<'a>(t: &'a Tuning, c: &'a TunedController) -> Budgeted<'a> {
    Budgeted {
        t,
        c,
        seen: Mutex::new((0, f64::INFINITY)),
    }
}

/// Nelder-Mead from the start, with a simplex of steps of 0.25.
fn nelder_mead(t: &Tuning, c: &TunedController) -> f64 {
    let z0 = t.start_unit(c, Start::File);
    let mut simplex = vec![z0.clone()];
    for i in 0..z0.len() {
        let mut z = z0.clone();
        z[i] += if z[i] <= 0.75 { 0.25 } else { -0.25 };
        simplex.push(z);
    }
    let cost = budgeted(t, c);
    let _ = Executor::new(&cost, NelderMead::new(simplex))
        .configure(|s| s.max_iters(BUDGET as u64))
        .run();
    cost.best()
}

/// A particle swarm over the unit cube, seeded.
fn particle_swarm(t: &Tuning, c: &TunedController) -> f64 {
    let n = c.keys.len();
    let swarm = ParticleSwarm::new((vec![0.0; n], vec![1.0; n]), PARTICLES)
        .with_rng_generator(rand_09::rngs::StdRng::seed_from_u64(t.tune.seed));
    let cost = budgeted(t, c);
    let _ = Executor::new(&cost, swarm)
        .configure(|s| s.max_iters((BUDGET / PARTICLES) as u64 + 1))
        .run();
    cost.best()
}

fn main() {
    println!(
        "| case | controller | start | CMA-ES ({BUDGET}) | Nelder-Mead ({BUDGET}) | particle swarm \
         ({BUDGET}) | random search ({BUDGET}) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for case in ["case1", "case2", "case3"] {
        let t =
            Tuning::from_text(case_text(case), case.to_string(), Some(BUDGET), Some(1)).unwrap();
        // One CMA-ES run with the budget, as the others get.
        assert_eq!(t.tune.restarts, 1);
        for c in &t.tune.controllers {
            let r = t.run(c, Start::File, &|| {}).unwrap();
            let (random, _) = random_search(&t, c, BUDGET);
            println!(
                "| {case} | {} | {:.4e} | {:.4e} ({} evaluations) | {:.4e} | {:.4e} | {:.4e} |",
                c.name,
                r.start_objective,
                r.objective,
                r.evaluations,
                nelder_mead(&t, c),
                particle_swarm(&t, c),
                random
            );
        }
    }
}
