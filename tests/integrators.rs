//! The adaptive integrators on random problems: every step lands where it is
//! told (exactly on each stop), the dense output gives the step's end state
//! there, the work stays bounded, and a right-hand side that turns non-finite
//! is reported as an error, never a panic or an endless loop. Dormand–Prince
//! 5(4), DOP853, RODAS4 and the stiffness-switching `auto` alike, through the
//! trait the simulator uses.

use esosmc::solve::auto::Auto;
use esosmc::solve::dop853::Dop853;
use esosmc::solve::dopri5::Dopri5;
use esosmc::solve::rodas4::Rodas4;
use esosmc::solve::{Adaptive, StepError, Tolerances};

/// xorshift64: a fixed, dependency-free stream of test inputs.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// One random problem: `x' = A x + sin(w t)` (twice), turning NaN from
/// `t_nan` on when that is finite.
#[derive(Clone, Copy)]
struct Problem {
    a: [[f64; 2]; 2],
    w: f64,
    t_nan: f64,
}

impl Problem {
    fn eval(&self, t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
        let forcing = (self.w * t).sin();
        for (d, row) in dx.iter_mut().zip(&self.a) {
            *d = row[0] * x[0] + row[1] * x[1] + forcing;
        }
        if t >= self.t_nan {
            dx[1] = f64::NAN;
        }
    }
}

/// Runs `solver` through the stops; `Err` when a step failed (with the time
/// reached).
fn drive<A: Adaptive<2>>(
    mut solver: A,
    p: &Problem,
    stops: &[f64],
    label: &str,
) -> Result<(), (f64, StepError<2>)> {
    let mut f = |t: f64, x: &[f64; 2], dx: &mut [f64; 2]| p.eval(t, x, dx);
    let mut steps = 0u64;
    for &b in stops {
        while solver.t() < b {
            let before = solver.t();
            solver.step(&mut f, b).map_err(|e| (before, e))?;
            steps += 1;
            assert!(steps < 2_000_000, "{label}: no end in sight");
            assert!(solver.t() > before && solver.t() <= b, "{label}");
            solver.prepare_dense(&mut f);
            let end = solver.t();
            for i in 0..2 {
                assert_eq!(solver.dense_component(end, i), solver.x()[i], "{label}");
            }
        }
        assert_eq!(solver.t(), b, "{label}: lands exactly on the stop");
    }
    Ok(())
}

#[test]
fn random_problems_land_on_every_stop_and_fail_cleanly() {
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    let mut failures = [0u32; 4];
    for case in 0..150 {
        let a = [
            [rng.range(-60.0, 5.0), rng.range(-20.0, 20.0)],
            [rng.range(-20.0, 20.0), rng.range(-60.0, 5.0)],
        ];
        let nan = case % 4 == 0;
        let p = Problem {
            a,
            w: rng.range(0.0, 30.0),
            t_nan: if nan {
                rng.range(0.1, 1.9)
            } else {
                f64::INFINITY
            },
        };
        let rtol = 10f64.powf(rng.range(-11.0, -2.0));
        let tol = Tolerances {
            rtol,
            atol: rtol * 10f64.powf(rng.range(-6.0, 0.0)),
        };
        let x0 = [rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)];
        let h0 = 10f64.powf(rng.range(-6.0, -1.0));
        let mut stops: Vec<f64> = (0..rng.range(1.0, 6.0) as usize)
            .map(|_| rng.range(0.0, 2.0))
            .chain([2.0])
            .collect();
        stops.sort_by(f64::total_cmp);
        let mut f = |t: f64, x: &[f64; 2], dx: &mut [f64; 2]| p.eval(t, x, dx);
        let results = [
            drive(Dopri5::new(&mut f, 0.0, x0, tol, h0), &p, &stops, "dopri5"),
            drive(Dop853::new(&mut f, 0.0, x0, tol, h0), &p, &stops, "dop853"),
            drive(Rodas4::new(0.0, x0, tol, h0, true), &p, &stops, "rodas4"),
            drive(
                Auto::new(&mut f, 0.0, x0, tol, h0, true),
                &p,
                &stops,
                "auto",
            ),
        ];
        for (k, r) in results.iter().enumerate() {
            match r {
                Ok(()) => assert!(
                    !nan,
                    "case {case}, method {k}: NaN from {} went unseen",
                    p.t_nan
                ),
                Err((t, e)) => {
                    assert!(
                        nan,
                        "case {case}, method {k}: {e:?} at {t} on a finite problem"
                    );
                    // Failed on the step that first reached into the NaN region.
                    assert!(*t <= p.t_nan, "case {case}, method {k}: went on past NaN");
                    if let StepError::NonFinite { t: t_new, .. } = e {
                        assert!(
                            *t_new >= p.t_nan,
                            "case {case}, method {k}: NaN before {}",
                            p.t_nan
                        );
                    }
                    failures[k] += 1;
                }
            }
        }
    }
    // Every NaN case failed, in every method.
    assert_eq!(failures, [38, 38, 38, 38]);
}

/// `x' = 1` for `t < 1`, `x' = -2` from `t = 1` on, stepped onto the jump
/// from the left and restarted from the right: `x(3) = -3` exactly, with no
/// step rejected (piecewise-constant slopes are integrated exactly).
fn jump_is_integrated_exactly<A: Adaptive<1>>(mut s: A, label: &str) {
    let mut f = |t: f64, _x: &[f64; 1], dx: &mut [f64; 1]| {
        dx[0] = if t < 1.0 { 1.0 } else { -2.0 };
    };
    let mut left = |t: f64, x: &[f64; 1], dx: &mut [f64; 1]| f(t.min(1.0 - 1e-15), x, dx);
    while s.t() < 1.0 {
        s.step(&mut left, 1.0).unwrap();
    }
    s.restart(&mut f);
    while s.t() < 3.0 {
        s.step(&mut f, 3.0).unwrap();
    }
    assert!((s.x()[0] + 3.0).abs() < 1e-13, "{label}: {}", s.x()[0]);
    assert_eq!(s.stats().rejected, 0, "{label}");
}

#[test]
fn a_jump_in_time_is_integrated_exactly_by_every_method() {
    let tol = Tolerances {
        rtol: 1e-8,
        atol: 1e-10,
    };
    let mut f = |_t: f64, _x: &[f64; 1], dx: &mut [f64; 1]| dx[0] = 1.0;
    jump_is_integrated_exactly(Dopri5::new(&mut f, 0.0, [0.0], tol, 0.1), "dopri5");
    jump_is_integrated_exactly(Dop853::new(&mut f, 0.0, [0.0], tol, 0.1), "dop853");
    jump_is_integrated_exactly(Rodas4::new(0.0, [0.0], tol, 0.1, true), "rodas4");
    jump_is_integrated_exactly(Auto::new(&mut f, 0.0, [0.0], tol, 0.1, true), "auto");
}

/// Prothero–Robinson, `x' = λ (x − sin t) + cos t` from `x(0) = 0`: the exact
/// solution is `sin t` for any `λ`, and the problem is stiff for `λ ≪ 0`.
fn prothero_robinson(lambda: f64) -> impl FnMut(f64, &[f64; 1], &mut [f64; 1]) {
    move |t, x, dx| dx[0] = lambda * (x[0] - t.sin()) + t.cos()
}

/// Integrates to `t_end`, returning the largest error against `sin t` at the
/// ends of the steps and at nine points inside every step (dense output).
fn worst_errors<A: Adaptive<1>, F: FnMut(f64, &[f64; 1], &mut [f64; 1])>(
    s: &mut A,
    f: &mut F,
    t_end: f64,
) -> (f64, f64) {
    let (mut ends, mut inside) = (0.0_f64, 0.0_f64);
    while s.t() < t_end {
        let t0 = s.t();
        s.step(f, t_end).unwrap();
        s.prepare_dense(f);
        ends = ends.max((s.x()[0] - s.t().sin()).abs());
        for j in 1..10 {
            let t = t0 + (s.t() - t0) * j as f64 / 10.0;
            inside = inside.max((s.dense_component(t, 0) - t.sin()).abs());
        }
    }
    (ends, inside)
}

#[test]
fn auto_switches_to_rodas4_on_a_stiff_problem_with_far_fewer_steps() {
    let tol = Tolerances {
        rtol: 1e-6,
        atol: 1e-9,
    };
    let mut f = prothero_robinson(-1e4);
    let mut explicit = Dopri5::new(&mut f, 0.0, [0.0], tol, 1e-4);
    let explicit_errors = worst_errors(&mut explicit, &mut f, 10.0);
    let mut implicit = Rodas4::new(0.0, [0.0], tol, 1e-4, true);
    let implicit_errors = worst_errors(&mut implicit, &mut f, 10.0);
    let mut auto = Auto::new(&mut f, 0.0, [0.0], tol, 1e-4, true);
    let auto_errors = worst_errors(&mut auto, &mut f, 10.0);
    assert!(auto.is_stiff(), "the stiffness went undetected");
    // Dormand–Prince is held near 3.3/|λ| = 3.3e-4 s by stability: some 30 000
    // steps; RODAS4's steps follow the accuracy asked for.
    let (e, a) = (explicit.stats(), auto.stats());
    assert!(e.accepted > 25_000, "{e:?}");
    assert!(
        a.accepted * 20 < e.accepted,
        "auto {a:?} against dopri5 {e:?}"
    );
    assert!(
        a.evaluations * 5 < e.evaluations,
        "auto {a:?} against dopri5 {e:?}"
    );
    // At the ends of the steps all three are within ten times the tolerance.
    for (label, (ends, _)) in [
        ("dopri5", explicit_errors),
        ("rodas4", implicit_errors),
        ("auto", auto_errors),
    ] {
        assert!(ends < 1e-5, "{label}: {ends}");
    }
    // Inside RODAS4's long steps its third-order interpolant is coarser (a few
    // 1e-3 here); auto's, across the switch, is no worse than RODAS4's own.
    assert!(
        auto_errors.1 <= 2.0 * implicit_errors.1,
        "auto {auto_errors:?}, rodas4 {implicit_errors:?}"
    );
}

#[test]
fn auto_is_dormand_prince_bit_for_bit_on_a_non_stiff_problem() {
    let tol = Tolerances {
        rtol: 1e-8,
        atol: 1e-11,
    };
    let mut f = prothero_robinson(-2.0);
    let mut explicit = Dopri5::new(&mut f, 0.0, [0.0], tol, 1e-3);
    let mut auto = Auto::new(&mut f, 0.0, [0.0], tol, 1e-3, true);
    while explicit.t() < 10.0 {
        explicit.step(&mut f, 10.0).unwrap();
        auto.step(&mut f, 10.0).unwrap();
        assert_eq!(auto.t().to_bits(), explicit.t().to_bits());
        assert_eq!(auto.x()[0].to_bits(), explicit.x()[0].to_bits());
        let mid = 0.5 * (auto.t() + auto.stepper().t_prev);
        assert_eq!(
            auto.dense_component(mid, 0).to_bits(),
            explicit.dense_component(mid, 0).to_bits()
        );
    }
    assert!(!auto.is_stiff());
    assert_eq!(auto.stats(), explicit.stats());
}
