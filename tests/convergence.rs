//! The adaptive integrators (Dormand–Prince 5(4), DOP853, RODAS4) against
//! fixed-step RK4: their metrics converge to RK4's as the tolerance tightens; it samples at the exact output
//! times and lands on the jumps of the signals; and its streamed metrics equal
//! the recorded run's, bit for bit, on one thread or many.

use esosmc::analysis::ErrorAccumulator;
use esosmc::scenario::Scenario;
use esosmc::sim::simulate::{run_all, run_controller, ControllerResult, Keep};
use esosmc::solve::Method;
use esosmc::solve::Tolerances;
use std::path::Path;

mod common;

fn paper(file: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/paper")
        .join(file);
    Scenario::from_file(&path).unwrap()
}

/// `s` integrated by Dormand–Prince at `rtol`, `atol = rtol · 1e-3`.
fn with_dopri5(s: &Scenario, rtol: f64) -> Scenario {
    with_method(s, "dopri5", rtol)
}

/// `s` integrated by the adaptive `method` at `rtol`, `atol = rtol · 1e-3`.
fn with_method(s: &Scenario, method: &str, rtol: f64) -> Scenario {
    let tol = Tolerances {
        rtol,
        atol: rtol * 1e-3,
    };
    let mut out = s.clone();
    out.integrator = match method {
        "dopri5" => Method::Dopri5(tol),
        "dop853" => Method::Dop853(tol),
        "rodas4" => Method::Rodas4(tol),
        _ => unreachable!("{method}"),
    };
    out
}

/// The adaptive methods, each with the tolerances of its convergence check
/// (RODAS4, of fourth order, is not run as tight as the explicit pair).
const ADAPTIVE: [(&str, [f64; 5]); 3] = [
    ("dopri5", [1e-4, 1e-6, 1e-8, 1e-10, 1e-12]),
    ("dop853", [1e-4, 1e-6, 1e-8, 1e-10, 1e-12]),
    ("rodas4", [1e-3, 1e-5, 1e-7, 1e-9, 1e-10]),
];

/// Mean |e| (degrees) of every channel of every controller.
fn means(results: &[ControllerResult]) -> Vec<f64> {
    results
        .iter()
        .flat_map(|r| r.metrics.iter().map(|m| m.mean_abs_error_deg))
        .collect()
}

fn max_relative_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| ((x - y) / y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn adaptive_methods_converge_to_rk4_as_the_tolerance_tightens() {
    for file in ["case1.toml", "case4.toml", "manipulator.toml"] {
        let s = paper(file);
        assert_eq!(s.integrator, Method::Rk4);
        let rk4 = means(&run_all(&s, Keep::MetricsOnly).unwrap());
        for (method, rtols) in ADAPTIVE {
            let diffs: Vec<f64> = rtols
                .into_iter()
                .map(|rtol| {
                    let r = run_all(&with_method(&s, method, rtol), Keep::MetricsOnly).unwrap();
                    max_relative_difference(&means(&r), &rk4)
                })
                .collect();
            // Shrinking (allowing a little noise once RK4's own error, ~1e-11,
            // is reached), and below 1e-8 at the tight end.
            for w in diffs.windows(2) {
                assert!(w[1] < w[0] * 3.0 + 1e-10, "{file} {method}: {diffs:?}");
            }
            assert!(diffs[4] < diffs[0] * 1e-3, "{file} {method}: {diffs:?}");
            assert!(
                diffs[3] < 1e-8 && diffs[4] < 1e-8,
                "{file} {method}: {diffs:?}"
            );
        }
    }
}

/// A scenario whose reference steps at `jump_s` (not a sample time, not a
/// step boundary of the RK4 grid).
fn step_scenario(jump_s: f64, integrator: &str) -> Scenario {
    step_scenario_at(jump_s, 1e-5, integrator)
}

fn step_scenario_at(jump_s: f64, step_s: f64, integrator: &str) -> Scenario {
    let text = format!(
        r#"name = "step"
{simulation}{integrator}
{plant}[[reference]]
kind = "step"
time_s = {jump_s:?}
before = 0.0
after = 0.5
[[disturbance]]
kind = "piecewise"
breaks_s = [0.7]
pieces = [
  {{ kind = "sine", amplitude = 10.0, omega_rad_s = 9.0 }},
  {{ kind = "sine", amplitude = 10.0, omega_rad_s = 24.0 }},
]
{controller}"#,
        simulation = common::simulation_table(2.0, step_s),
        plant = common::PAPER_PLANT,
        controller = common::pidsmc("pidsmc")
    );
    Scenario::from_toml(&text, "step").unwrap()
}

#[test]
fn both_integrators_land_on_jumps_between_samples() {
    // The step at 0.312345 s falls inside an RK4 step (split there) and between
    // output samples (Dormand–Prince ends a step on it); the disturbance
    // switches at 0.7 s, on a sample.
    let rk4 = run_controller(&step_scenario(0.312345, ""), 0, Keep::TimeSeries).unwrap();
    let dp = run_controller(
        &step_scenario(
            0.312345,
            "integrator = \"dopri5\"\nrtol = 1e-12\natol = 1e-15",
        ),
        0,
        Keep::TimeSeries,
    )
    .unwrap();
    let (a, b) = (&rk4.metrics[0], &dp.metrics[0]);
    for (x, y) in [
        (a.mean_abs_error_deg, b.mean_abs_error_deg),
        (a.iae, b.iae),
        (a.control_energy, b.control_energy),
    ] {
        assert!(((x - y) / x).abs() < 1e-9, "{x} vs {y}");
    }
    // The other adaptive methods land on the same jumps and samples.
    for (method, rtol) in [("dop853", 1e-12), ("rodas4", 1e-10)] {
        let other = run_controller(
            &step_scenario(
                0.312345,
                &format!(
                    "integrator = \"{method}\"\nrtol = {rtol:e}\natol = {:e}",
                    rtol * 1e-3
                ),
            ),
            0,
            Keep::TimeSeries,
        )
        .unwrap();
        let c = &other.metrics[0];
        for (x, y) in [
            (a.mean_abs_error_deg, c.mean_abs_error_deg),
            (a.iae, c.iae),
            (a.control_energy, c.control_energy),
        ] {
            assert!(((x - y) / x).abs() < 1e-8, "{method}: {x} vs {y}");
        }
        let rec = other.recording.unwrap();
        assert_eq!(rec.times, rk4.recording.as_ref().unwrap().times, "{method}");
        assert_eq!(rec.channels[0][313].r, 0.5);
        assert_eq!(rec.channels[0][312].r, 0.0);
    }
    // Without the split, RK4 would see the jump in one stage of one step: an
    // error of first order in the step. With it, the error is RK4's own.
    let coarse = run_controller(&step_scenario_at(0.312345, 1e-4, ""), 0, Keep::MetricsOnly)
        .unwrap()
        .metrics[0]
        .mean_abs_error_deg;
    assert!(((coarse - b.mean_abs_error_deg) / coarse).abs() < 1e-7);
    // Samples at the times of the RK4 grid, t_k = (100 k) · 1e-5.
    let (ra, rb) = (rk4.recording.unwrap(), dp.recording.unwrap());
    assert_eq!(rb.times.len(), 2001);
    assert!(ra.times == rb.times, "sample times differ");
    assert!(rb
        .times
        .iter()
        .enumerate()
        .all(|(k, &t)| t == (100 * k) as f64 * 1e-5));
    // The reference sample right after the jump is the right-hand value.
    assert_eq!(rb.channels[0][313].r, 0.5);
    assert_eq!(rb.channels[0][312].r, 0.0);
}

#[test]
fn dopri5_metrics_are_the_same_streamed_recorded_and_on_one_thread() {
    let s = with_dopri5(&paper("case4.toml"), 1e-8);
    let recorded = run_all(&s, Keep::TimeSeries).unwrap();
    let streamed = run_all(&s, Keep::MetricsOnly).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| run_all(&s, Keep::MetricsOnly).unwrap());
    for ((r, m), o) in recorded.iter().zip(&streamed).zip(&one) {
        assert!(r.recording.is_some() && m.recording.is_none());
        // Bit for bit: PartialEq on f64 fields, and the JSON text.
        assert_eq!(r.metrics, m.metrics);
        assert_eq!(r.metrics, o.metrics);
        assert_eq!(
            serde_json::to_string(&r.metrics).unwrap(),
            serde_json::to_string(&o.metrics).unwrap()
        );
    }
}

/// A second-order scenario with extra `[simulation]` lines.
fn with_simulation(lines: &str) -> Result<Scenario, String> {
    let simulation = format!("duration_s = 1.0\nstep_s = 1e-3\noutput_step_s = 1e-3\n{lines}");
    let text = common::second_order("keys", &simulation, &common::smc("c"));
    Scenario::from_toml(&text, "keys.toml").map_err(|e| e.to_string())
}

#[test]
fn integrator_keys() {
    assert_eq!(with_simulation("").unwrap().integrator, Method::Rk4);
    assert_eq!(
        with_simulation("integrator = \"rk4\"").unwrap().integrator,
        Method::Rk4
    );
    assert_eq!(
        with_simulation("integrator = \"dopri5\"")
            .unwrap()
            .integrator,
        Method::Dopri5(Tolerances {
            rtol: esosmc::scenario::DEFAULT_RTOL,
            atol: esosmc::scenario::DEFAULT_ATOL,
        })
    );
    assert_eq!(
        with_simulation("integrator = \"dopri5\"\nrtol = 1e-9\natol = 1e-12")
            .unwrap()
            .integrator,
        Method::Dopri5(Tolerances {
            rtol: 1e-9,
            atol: 1e-12
        })
    );
    for (name, want) in [
        ("dop853", Method::Dop853 as fn(Tolerances) -> Method),
        ("rodas4", Method::Rodas4),
    ] {
        assert_eq!(
            with_simulation(&format!(
                "integrator = \"{name}\"\nrtol = 1e-7\natol = 1e-10"
            ))
            .unwrap()
            .integrator,
            want(Tolerances {
                rtol: 1e-7,
                atol: 1e-10
            })
        );
    }
    for (lines, key) in [
        ("integrator = \"euler\"", "simulation.integrator"),
        ("integrator = \"rodas4\"\nrtol = 1e-16", "simulation.rtol"),
        (
            "integrator = \"dop853\"\nmode = \"sampled\"\nsample_period_s = 1e-3",
            "simulation.integrator",
        ),
        ("rtol = 1e-6", "simulation.rtol"),
        ("integrator = \"rk4\"\natol = 1e-6", "simulation.atol"),
        ("integrator = \"dopri5\"\nrtol = 1e-16", "simulation.rtol"),
        ("integrator = \"dopri5\"\nrtol = 1.0", "simulation.rtol"),
        ("integrator = \"dopri5\"\natol = 0.0", "simulation.atol"),
        (
            "integrator = \"dopri5\"\nmode = \"sampled\"\nsample_period_s = 1e-3",
            "simulation.integrator",
        ),
    ] {
        let e = with_simulation(lines).unwrap_err();
        assert!(e.contains(&format!("key `{key}`")), "{lines}: {e}");
    }
}

/// `--tracking-only` skips the law and the plant at the output samples; its
/// five tracking metrics must still equal those of the full run bit for bit:
/// RK4 and Dormand–Prince, one and two channels, a jump, and sampled-data mode
/// (which fills every field as always).
#[test]
fn tracking_only_metrics_equal_the_full_runs_bit_for_bit() {
    let hardware = Scenario::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/hardware/arm.toml"),
    )
    .unwrap();
    let mut short_hardware = hardware.clone();
    short_hardware.duration = 1.0;
    let cases = [
        ("case1 rk4", paper("case1.toml")),
        ("case4 dopri5", with_dopri5(&paper("case4.toml"), 1e-7)),
        ("arm dopri5", with_dopri5(&paper("manipulator.toml"), 1e-6)),
        (
            "case4 dop853",
            with_method(&paper("case4.toml"), "dop853", 1e-7),
        ),
        (
            "arm rodas4",
            with_method(&paper("manipulator.toml"), "rodas4", 1e-5),
        ),
        (
            "case1 rodas4",
            with_method(&paper("case1.toml"), "rodas4", 1e-4),
        ),
        // A reference sum of a ramp and a sine (its value alone at the samples).
        (
            "case3 dop853",
            with_method(&paper("case3.toml"), "dop853", 1e-6),
        ),
        ("hardware arm", short_hardware),
    ];
    for (label, s) in cases {
        for i in 0..s.controllers.len() {
            let full = run_controller(&s, i, Keep::MetricsOnly).unwrap();
            let tracking = esosmc::sim::simulate::run_controller_tracking(&s, i).unwrap();
            assert_eq!(full.metrics.len(), tracking.metrics.len());
            for (f, t) in full.metrics.iter().zip(&tracking.metrics) {
                let pairs = [
                    (f.mean_abs_error_deg, t.mean_abs_error_deg),
                    (f.rms_error_deg, t.rms_error_deg),
                    (f.max_abs_error_deg, t.max_abs_error_deg),
                    (f.iae, t.iae),
                    (f.itae, t.itae),
                ];
                for (a, b) in pairs {
                    assert_eq!(
                        a.to_bits(),
                        b.to_bits(),
                        "{label} controller {i}: {a} vs {b}"
                    );
                }
                assert!(
                    f.mean_abs_error_deg > 0.0,
                    "{label}: a run with no error tests nothing"
                );
                assert_eq!(f.samples, t.samples);
                assert_eq!(f.channel, t.channel);
            }
        }
    }
}

/// A tracking-only sink that keeps the trait's default `tracking_errors`
/// (one `sample` call per sample): the batched path of `TrackingSink` must
/// give the same metrics bit for bit.
struct OneByOne(Vec<esosmc::analysis::metrics::TrackingAccumulator>);

impl esosmc::sim::runner::Sink for OneByOne {
    const TRACKING_ONLY: bool = true;

    fn sample(&mut self, t: f64, channels: &[esosmc::sim::runner::ChannelSample]) {
        assert_eq!(channels.len(), self.0.len());
        for (acc, s) in self.0.iter_mut().zip(channels) {
            assert!(
                s.u.is_nan() && s.terms.u.is_nan(),
                "tracking-only samples leave u unset"
            );
            acc.push(t, s.e);
        }
    }
}

#[test]
fn batched_tracking_samples_equal_one_by_one() {
    for (label, s) in [
        ("case4", with_dopri5(&paper("case4.toml"), 1e-6)),
        ("arm", with_dopri5(&paper("manipulator.toml"), 1e-5)),
        (
            "case4 dop853",
            with_method(&paper("case4.toml"), "dop853", 1e-6),
        ),
        (
            "arm rodas4",
            with_method(&paper("manipulator.toml"), "rodas4", 1e-4),
        ),
    ] {
        let channels = s.plant.channels();
        let names = esosmc::sim::simulate::channel_names(&s);
        let mut batched = esosmc::sim::record::TrackingSink::new(&s);
        let mut single = OneByOne(vec![
            esosmc::analysis::metrics::TrackingAccumulator::new();
            channels
        ]);
        esosmc::sim::runner::run_counted(&s, 1, &mut batched).unwrap();
        esosmc::sim::runner::run_counted(&s, 1, &mut single).unwrap();
        let a = batched.finish(&names);
        let b: Vec<_> = single
            .0
            .iter()
            .zip(&names)
            .map(|(acc, n)| acc.finish(n))
            .collect();
        assert_eq!(a.len(), channels);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.samples, 10_001, "{label}");
            for (p, q) in [
                (x.mean_abs_error_deg, y.mean_abs_error_deg),
                (x.rms_error_deg, y.rms_error_deg),
                (x.max_abs_error_deg, y.max_abs_error_deg),
                (x.iae, y.iae),
                (x.itae, y.itae),
            ] {
                assert!(p > 0.0, "{label}: a zero metric tests nothing");
                assert_eq!(p.to_bits(), q.to_bits(), "{label}: {p} vs {q}");
            }
        }
    }
}

/// The metrics document names the integrator and gives each controller's work:
/// RK4's fixed count, Dormand–Prince's six evaluations per attempted step (and
/// one to start), the samples.
#[test]
fn the_document_reports_the_integrator_and_its_work() {
    let s = paper("case1.toml");
    let rk4 = run_all(&s, Keep::MetricsOnly).unwrap();
    let dp = with_dopri5(&s, 1e-7);
    let adaptive = run_all(&dp, Keep::MetricsOnly).unwrap();
    for r in &rk4 {
        assert_eq!(r.work.steps, 1_000_000);
        assert_eq!(r.work.evaluations, 4_000_000);
        assert_eq!(r.work.rejected, 0);
        assert_eq!(r.work.samples, 10_001);
    }
    for r in &adaptive {
        let w = r.work;
        assert!(w.steps > 100 && w.steps < 10_000, "{w:?}");
        assert_eq!(w.evaluations, 1 + 6 * (w.steps + w.rejected), "{w:?}");
        assert_eq!(w.samples, 10_001);
    }
    let doc =
        serde_json::to_value(esosmc::render::output::metrics_document(&dp, &adaptive)).unwrap();
    assert_eq!(doc["integrator"]["method"], "dopri5");
    assert_eq!(doc["integrator"]["rtol"], 1e-7);
    assert_eq!(doc["results"][1]["work"]["steps"], adaptive[1].work.steps);
    let doc = serde_json::to_value(esosmc::render::output::metrics_document(&s, &rk4)).unwrap();
    assert_eq!(doc["integrator"]["method"], "rk4");
    assert!(doc["integrator"]["rtol"].is_null());
}
