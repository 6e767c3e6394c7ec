//! Plants written as equations (`kind = "expression"`): the paper's case 1 as
//! an equation gives the built-in plant's metrics, the simulated pendulum
//! agrees with its exact linearisation at eight frequencies, and the
//! linearisation's derivatives agree with finite differences.

use esosmc::lti::loops::{ControllerModel, Loop, OperatingPoint, PlantModel};
use esosmc::scenario::Scenario;
use esosmc::sim::runner::{run, ChannelSample, Sink};
use std::path::Path;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn from_file(path: &str) -> Scenario {
    Scenario::from_file(&Path::new(ROOT).join(path)).expect("a valid scenario")
}

/// The JSON metrics of `esosmc run FILE --json`.
fn metrics_json(path: &str) -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_esosmc"))
        .current_dir(ROOT)
        .args(["run", path, "--json"])
        .output()
        .expect("esosmc runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

/// Every number of `a` within `tol` (relative, at least absolute) of `b`'s,
/// the structure alike but for the scenario's name and description.
fn close(a: &serde_json::Value, b: &serde_json::Value, tol: f64, path: &str, count: &mut usize) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in x {
                if k == "scenario" || k == "description" || k == "name" && path.is_empty() {
                    continue;
                }
                let w = y.get(k).unwrap_or_else(|| panic!("{path}.{k} missing"));
                close(v, w, tol, &format!("{path}.{k}"), count);
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}");
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                close(v, w, tol, &format!("{path}[{i}]"), count);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= tol * x.abs().max(1.0),
                "{path}: {x} vs {y}"
            );
            *count += 1;
        }
        _ => {}
    }
}

#[test]
fn case1_as_an_equation_gives_the_built_in_metrics() {
    let built_in = metrics_json("scenarios/paper/case1.toml");
    let equation = metrics_json("scenarios/plants/case1_expression.toml");
    let mut count = 0;
    close(&built_in, &equation, 1e-12, "", &mut count);
    assert!(count > 20, "only {count} numbers compared");
}

/// The steady-state error fitted against `sin` and `cos` over the last
/// `periods` periods.
struct Fit {
    k: usize,
    start: usize,
    dt: f64,
    omega: f64,
    s: f64,
    c: f64,
}

impl Sink for Fit {
    fn sample(&mut self, _t: f64, ch: &[ChannelSample]) {
        if self.k >= self.start {
            let (sn, cs) = (self.omega * self.k as f64 * self.dt).sin_cos();
            self.s += ch[0].e * sn;
            self.c += ch[0].e * cs;
        }
        self.k += 1;
    }
}

/// The pendulum `q'' = -g_l sin q - c q' + b u + d` under a small sinusoidal
/// disturbance at `omega`, with `per_period` steps per period.
fn pendulum(omega: f64, periods: usize, per_period: usize) -> (Scenario, f64) {
    let dt = std::f64::consts::TAU / omega / per_period as f64;
    let steps = periods * per_period;
    let text = format!(
        r#"
name = "pendulum-sine"
[simulation]
duration_s = {duration:?}
step_s = {dt:?}
output_step_s = {dt:?}
[plant]
kind = "expression"
acceleration = ["-g_l*sin(q1) - c*dq1 + b*u1 + d1"]
[plant.parameters]
g_l = 19.6
c = 0.5
b = 2.0
[[reference]]
kind = "constant"
value = 0.0
[[disturbance]]
kind = "sine"
amplitude = 0.05
omega_rad_s = {omega:?}
[[controller]]
name = "ESO-based SMC"
kind = "eso-smc"
[[controller.channel]]
b0 = 2.0
observer_bandwidth = 30.0
eps_o = 1.0
k = 50.0
eps_c = 1.0
c1 = 5.0
"#,
        duration = steps as f64 * dt,
    );
    (
        Scenario::from_toml(&text, "pendulum.toml").expect("valid"),
        dt,
    )
}

#[test]
fn the_simulated_pendulum_follows_its_linearisation_at_eight_frequencies() {
    for omega in [0.5, 1.0, 2.0, 4.4, 8.0, 15.0, 30.0, 60.0] {
        // At least 6 s of transient (the slowest closed-loop pole is -5/s),
        // then two whole periods fitted.
        let period = std::f64::consts::TAU / omega;
        let settle = (6.0 / period).ceil() as usize;
        let per_period = 2000;
        let (s, dt) = pendulum(omega, settle + 2, per_period);
        let op = OperatingPoint::at(&s.plant, &[0.0]).expect("a rest point");
        let lp = Loop {
            plant: PlantModel::linearise(&s.plant, &op),
            controllers: vec![ControllerModel::of(&s.controllers[0].channels[0])],
        };
        let theory = lp.disturbance_to_error(0).response(omega);
        let mut fit = Fit {
            k: 0,
            start: settle * per_period + 1,
            dt,
            omega,
            s: 0.0,
            c: 0.0,
        };
        run(&s, 0, &mut fit).expect("no divergence");
        let n = (2 * per_period) as f64;
        let (a, b) = (2.0 * fit.s / n, 2.0 * fit.c / n);
        // e ≈ |G| A sin(ω t + φ) = |G| A (cos φ sin + sin φ cos).
        let measured = num_complex::Complex64::new(a, b) / 0.05;
        let error = (measured - theory).norm() / theory.norm();
        assert!(
            error < 0.01,
            "ω = {omega}: simulated {measured} vs linearised {theory} ({:.3} %)",
            100.0 * error
        );
    }
}

#[test]
fn the_exact_linearisation_matches_finite_differences() {
    let s = from_file("scenarios/plants/flexible_joint.toml");
    let q = [0.3];
    let op = OperatingPoint::at(&s.plant, &q).expect("a rest point");
    let lin = PlantModel::linearise(&s.plant, &op);
    let (n, len) = (s.plant.channels(), s.plant.state_len());
    let mut x = vec![0.0; len];
    x[..n].copy_from_slice(&q);
    x[2 * n..].copy_from_slice(&op.internal);
    let f = |x: &[f64], u: &[f64], d: &[f64]| {
        let mut out = vec![0.0; len - n];
        s.plant.derivative(0.0, x, u, d, &mut out);
        out
    };
    // At rest: every derivative zero.
    let at_rest = f(&x, &op.holding_input, &[0.0]);
    assert!(at_rest.iter().all(|v| v.abs() < 1e-9), "{at_rest:?}");
    let h = 1e-6;
    for col in 0..len + 2 * n {
        let shifted = |sign: f64| {
            let (mut x, mut u, mut d) = (x.clone(), op.holding_input.clone(), vec![0.0; n]);
            match col {
                c if c < len => x[c] += sign * h,
                c if c < len + n => u[c - len] += sign * h,
                c => d[c - len - n] += sign * h,
            }
            f(&x, &u, &d)
        };
        let (up, down) = (shifted(1.0), shifted(-1.0));
        for row in 0..len - n {
            let fd = (up[row] - down[row]) / (2.0 * h);
            let exact = match col {
                c if c < len => lin.a[(n + row, c)],
                c if c < len + n => lin.b_u[(n + row, c - len)],
                c => lin.b_d[(n + row, c - len - n)],
            };
            assert!(
                (exact - fd).abs() <= 1e-6 * fd.abs().max(1.0),
                "row {row}, column {col}: exact {exact}, finite difference {fd}"
            );
        }
    }
}
