//! The mathematics checked against independent truth: closed-form solutions,
//! conservation laws, and values from independent libraries (fixtures made
//! offline by the scripts in `fixtures/`).

use esosmc::lti::paper::{exact_linearisation, LinearPlant, LoopParams, PaperModel};
use esosmc::model::plant::TwoLinkArm;
use esosmc::solve::rk4::rk4_step;
use esosmc::studies::sine_probe::sine_response;
use esosmc_core::{EsoGains, EsoState};
use num_complex::Complex64;

/// Inside the boundary layer and with G = 0 (constant x3), the estimation error
/// of the observer is exactly x̃(t) = exp(A t) x̃(0) (Appendix A). With all poles
/// at -a, A + aI = N is nilpotent and exp(A t) = e^{-a t}(I + N t + N² t²/2).
#[test]
fn observer_error_is_the_matrix_exponential() {
    let (a, eps_o, b0) = (15.0, 1.0, 1.0);
    let g = EsoGains::from_bandwidth(a, eps_o).unwrap();
    let x3 = 2.0; // constant extended state: G = 0
    let x_err0 = [0.4, -3.0, 5.0];
    // Combined state: plant [x1, x2] then estimates [x̂1, x̂2, x̂3].
    let mut x = [0.0, 0.0, -x_err0[0], -x_err0[1], x3 - x_err0[2]];
    let u = |t: f64| (3.0 * t).sin(); // any known input
    let mut f = |t: f64, x: &[f64; 5], dx: &mut [f64; 5]| {
        dx[0] = x[1];
        dx[1] = b0 * u(t) + x3;
        let est = EsoState {
            x1: x[2],
            x2: x[3],
            x3: x[4],
        };
        let sigma = g.innovation(&est, x[0]);
        let d = g.derivative(&est, sigma, b0, u(t));
        dx[2] = d.x1;
        dx[3] = d.x2;
        dx[4] = d.x3;
    };
    let m = g.error_matrix();
    let mut n = m;
    for (i, row) in n.iter_mut().enumerate() {
        row[i] += a;
    }
    let mul = |p: &[[f64; 3]; 3], q: &[[f64; 3]; 3]| {
        let mut r = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = (0..3).map(|k| p[i][k] * q[k][j]).sum();
            }
        }
        r
    };
    let n2 = mul(&n, &n);
    assert!(
        mul(&n2, &n).iter().flatten().all(|v| v.abs() < 1e-9),
        "N must be nilpotent"
    );
    let dt = 1e-4;
    let mut worst: f64 = 0.0;
    for k in 0..20_000 {
        let t = k as f64 * dt;
        rk4_step(&mut f, t, dt, &mut x);
        let t = (k + 1) as f64 * dt;
        let err = [x[0] - x[2], x[1] - x[3], x3 - x[4]];
        assert!(err[0].abs() < eps_o, "left the boundary layer at t = {t}");
        let e = (-a * t).exp();
        for i in 0..3 {
            let phi_i: f64 = (0..3)
                .map(|j| {
                    let id = if i == j { 1.0 } else { 0.0 };
                    e * (id + n[i][j] * t + n2[i][j] * t * t / 2.0) * x_err0[j]
                })
                .sum();
            worst = worst.max((err[i] - phi_i).abs());
        }
    }
    eprintln!("observer error vs exp(At) x̃(0): largest deviation {worst:e}");
    assert!(
        worst < 1e-9,
        "largest deviation from exp(At) x̃(0): {worst:e}"
    );
}

fn table1(pid: bool) -> LoopParams {
    LoopParams::from_bandwidth(15.0, 50.0, 1.0, 1.0, 5.0, pid.then_some(2.5))
}

/// Small sinusoidal disturbances: the simulated steady-state error amplitude
/// equals |C (jωI - A)⁻¹ B| of the exact linearisation within 1 %, at eight
/// frequencies from 0.1 to 100 rad/s, for both controllers.
#[test]
fn simulated_error_follows_the_exact_linearisation() {
    let plant = LinearPlant::nominal(1.0);
    let omegas = [0.1, 0.3, 0.9, 2.0, 5.0, 9.0, 24.0, 100.0];
    for pid in [false, true] {
        let p = table1(pid);
        let ss = exact_linearisation(&p, &plant);
        for &w in &omegas {
            let fit = sine_response(&p, &plant, w, 1e-3).unwrap();
            assert!(fit.linear, "saturation left its linear region at {w} rad/s");
            let h = ss.response(w);
            let rel = (fit.gain - h.norm()).abs() / h.norm();
            eprintln!(
                "pid={pid} ω={w}: simulated {:.6e}, exact {:.6e}, relative difference {rel:.2e}",
                fit.gain,
                h.norm()
            );
            assert!(
                rel < 0.01,
                "pid={pid} ω={w}: simulated {} vs exact {} ({rel:e})",
                fit.gain,
                h.norm()
            );
            let dphase = (fit.phase_deg - h.arg().to_degrees() + 540.0) % 360.0 - 180.0;
            assert!(
                dphase.abs() < 1.0,
                "pid={pid} ω={w}: phase off by {dphase}°"
            );
        }
    }
}

#[derive(serde::Deserialize)]
struct FreqFixture {
    omega: Vec<f64>,
    sets: Vec<FreqSet>,
}

#[derive(serde::Deserialize)]
#[allow(non_snake_case)]
struct FreqSet {
    name: String,
    a: f64,
    K: f64,
    eps_o: f64,
    eps_c: f64,
    c1: f64,
    c2: f64,
    controllers: Vec<FreqController>,
}

#[derive(serde::Deserialize)]
struct FreqController {
    kind: String,
    poles: Vec<[f64; 2]>,
    exact_e_over_d: ReIm,
    paper_e_over_x3: ReIm,
    paper_s_over_x3: ReIm,
    x3hat_over_x3: ReIm,
}

#[derive(serde::Deserialize)]
struct ReIm {
    re: Vec<f64>,
    im: Vec<f64>,
}

fn assert_close(what: &str, ours: Complex64, re: f64, im: f64) {
    let theirs = Complex64::new(re, im);
    let rel = (ours - theirs).norm() / theirs.norm().max(1e-300);
    assert!(
        rel < 1e-9,
        "{what}: ours {ours} vs python-control {theirs} (rel {rel:e})"
    );
}

/// The analysis against python-control (fixture from
/// `fixtures/gen_freq_python_control.py`): every response to 1e-9 relative.
#[test]
fn frequency_responses_match_python_control() {
    let text = include_str!("fixtures/freq_python_control.json");
    let fx: FreqFixture = serde_json::from_str(text).unwrap();
    let mut checked = 0;
    for set in &fx.sets {
        for c in &set.controllers {
            let pid = c.kind == "eso-pidsmc";
            let p = LoopParams::from_bandwidth(
                set.a,
                set.K,
                set.eps_o,
                set.eps_c,
                set.c1,
                pid.then_some(set.c2),
            );
            let ss = exact_linearisation(&p, &LinearPlant::nominal(1.0));
            let paper = PaperModel::new(p);
            for (i, &w) in fx.omega.iter().enumerate() {
                let tag = |r: &str| format!("{} {} {r} at {w}", set.name, c.kind);
                assert_close(
                    &tag("exact e/d"),
                    ss.response(w),
                    c.exact_e_over_d.re[i],
                    c.exact_e_over_d.im[i],
                );
                assert_close(
                    &tag("eq 60/61"),
                    paper.e_over_x3(w),
                    c.paper_e_over_x3.re[i],
                    c.paper_e_over_x3.im[i],
                );
                assert_close(
                    &tag("eq 53"),
                    paper.s_over_x3(w),
                    c.paper_s_over_x3.re[i],
                    c.paper_s_over_x3.im[i],
                );
                assert_close(
                    &tag("A31"),
                    paper.x3hat_over_x3(w),
                    c.x3hat_over_x3.re[i],
                    c.x3hat_over_x3.im[i],
                );
                checked += 4;
            }
            // Poles: the triple observer pole splits numerically (~1e-4), so
            // compare the characteristic polynomials' values instead.
            let ours = ss.poles();
            assert_eq!(ours.len(), c.poles.len());
            for probe in [Complex64::new(0.3, 0.7), Complex64::new(-2.0, 5.0)] {
                let chi = |ps: &mut dyn Iterator<Item = Complex64>| {
                    ps.fold(Complex64::new(1.0, 0.0), |acc, p| acc * (probe - p))
                };
                let a = chi(&mut ours.iter().copied());
                let b = chi(&mut c.poles.iter().map(|p| Complex64::new(p[0], p[1])));
                assert!(
                    (a - b).norm() < 1e-9 * b.norm(),
                    "{} {}: poles differ",
                    set.name,
                    c.kind
                );
            }
        }
    }
    assert!(checked >= 4 * 61 * 8);
}

/// M, C q̇, G and q̈ at 64 random states against Pinocchio (fixture from
/// `fixtures/gen_arm_pinocchio.py`), to 1e-10.
#[test]
fn arm_matches_pinocchio() {
    let text = include_str!("fixtures/arm_pinocchio.csv");
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let arm = TwoLinkArm::paper();
    let mut rows = 0;
    for rec in rdr.records() {
        let v: Vec<f64> = rec.unwrap().iter().map(|s| s.parse().unwrap()).collect();
        let (q, dq, tau) = ([v[0], v[1]], [v[2], v[3]], [v[4], v[5]]);
        let m = arm.mass_matrix(q);
        let c = arm.coriolis(q, dq);
        let g = arm.gravity_torque(q);
        let acc = arm.acceleration(q, dq, tau);
        let pairs = [
            (m[0], v[6]),
            (m[1], v[7]),
            (m[1], v[8]),
            (m[2], v[9]),
            (c[0], v[10]),
            (c[1], v[11]),
            (g[0], v[12]),
            (g[1], v[13]),
            (acc[0], v[14]),
            (acc[1], v[15]),
        ];
        for (i, (ours, theirs)) in pairs.iter().enumerate() {
            assert!(
                (ours - theirs).abs() < 1e-10 * (1.0 + theirs.abs()),
                "row {rows} col {i}: {ours} vs {theirs}"
            );
        }
        rows += 1;
    }
    assert!(rows >= 50);
}

/// With τ = 0 and no friction the arm conserves energy: relative drift below
/// 1e-6 over 10 s with RK4 at dt = 1e-4.
#[test]
fn arm_conserves_energy_without_input() {
    let arm = TwoLinkArm::paper();
    let mut x = [0.3, -0.8, 1.5, -2.0];
    let mut f = |_t: f64, x: &[f64; 4], dx: &mut [f64; 4]| {
        let a = arm.acceleration([x[0], x[1]], [x[2], x[3]], [0.0, 0.0]);
        *dx = [x[2], x[3], a[0], a[1]];
    };
    let e0 = arm.energy([x[0], x[1]], [x[2], x[3]]);
    let dt = 1e-4;
    let mut worst: f64 = 0.0;
    for k in 0..100_000 {
        rk4_step(&mut f, k as f64 * dt, dt, &mut x);
        if k % 100 == 0 {
            let e = arm.energy([x[0], x[1]], [x[2], x[3]]);
            worst = worst.max(((e - e0) / e0).abs());
        }
    }
    eprintln!("arm energy: largest relative drift over 10 s {worst:e}");
    assert!(worst < 1e-6, "relative energy drift {worst:e}");
    // The motion is not trivial: the arm swings through large angles.
    assert!(x.iter().any(|v| v.abs() > 0.5));
}
