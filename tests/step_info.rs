//! Step metrics (`src/analysis/step.rs`): python-control's `step_info` on the same
//! samples (the fixture of `fixtures/gen_step_info.py`), closed forms through
//! the whole simulator, and the same values whichever way a run is made.

use esosmc::analysis::step::{step_info, ReferenceShape, StepAccumulator, StepNote};
use esosmc::analysis::ErrorAccumulator;
use esosmc::render::output::metrics_document;
use esosmc::scenario::Scenario;
use esosmc::sim::simulate::{run_all, run_all_tracking, Keep};
use serde_json::Value;
use std::f64::consts::PI;

mod common;

use common::edited;

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Every case of the fixture: esosmc's metrics on python-control's samples
/// equal its `step_info` to 1e-9 (relative to the value, absolute below 1).
#[test]
fn step_info_matches_python_control() {
    let doc: Value =
        serde_json::from_str(include_str!("fixtures/step_info_python_control.json")).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert!(cases.len() >= 10);
    let mut worst = 0.0_f64;
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let (t, y) = (floats(&c["t"]), floats(&c["y"]));
        let step_time = c["step_time"].as_f64().unwrap();
        let final_value = c["final_value"].as_f64().unwrap();
        let py = &c["python_control"];
        let m = step_info(&t, &y, step_time, final_value);
        assert_eq!(m.note, None, "{name}");
        let k0 = t.iter().position(|&t| t >= step_time).unwrap();
        let y0 = y[k0];
        let mut check =
            |what: &str, ours: Option<f64>, theirs: &Value| match (ours, theirs.as_f64()) {
                (Some(a), Some(b)) => {
                    let err = (a - b).abs() / b.abs().max(1.0);
                    worst = worst.max(err);
                    assert!(err <= 1e-9, "{name} {what}: {a} vs python-control {b}");
                }
                (None, None) => {}
                (a, _) => panic!("{name} {what}: {a:?} vs python-control {theirs}"),
            };
        check("rise time", m.rise_time_s, &py["RiseTime"]);
        check("settling time", m.settling_time_s, &py["SettlingTime"]);
        check("overshoot", m.overshoot_percent, &py["Overshoot"]);
        // python-control's Peak is |d| at the peak, d = y - y0.
        check("peak", m.peak.map(|p| (p - y0).abs()), &py["Peak"]);
        check("peak time", m.peak_time_s, &py["PeakTime"]);
        check("step size", Some(final_value - y0), &py["SteadyStateValue"]);
        let last = *y.last().unwrap();
        assert_eq!(m.steady_state_error, Some(last - final_value), "{name}");

        // Fed in uneven batches, the accumulator gives the same bits.
        let e: Vec<f64> = y.iter().map(|y| y - final_value).collect();
        let mut acc = StepAccumulator::new(ReferenceShape::Step {
            time: step_time,
            final_value,
        });
        let mut k = 0;
        for n in [1, 7, 100, 3].into_iter().cycle() {
            if k >= t.len() {
                break;
            }
            let j = (k + n).min(t.len());
            acc.push_all(&t[k..j], &e[k..j]);
            k = j;
        }
        assert_eq!(format!("{:?}", acc.finish()), format!("{m:?}"), "{name}");
    }
    eprintln!("step metrics vs python-control: largest relative difference {worst:e}");
}

/// `x'' = u - 2ζωn x'` under `u = ωn² (r - x)`: the standard second-order
/// step from rest to r = 1, through the scenario, the runner and the
/// metrics.
fn p_control(zeta: f64, wn: f64) -> Scenario {
    let text = format!(
        r#"
name = "p-step"
[simulation]
duration_s = 12.0
step_s = 1e-4
output_step_s = 1e-3
[plant]
kind = "second-order"
input_gain = 1.0
dynamics = {{ kind = "linear", position_gain = 0.0, velocity_gain = {vg:?} }}
[[reference]]
kind = "constant"
value = 1.0
[[controller]]
name = "P"
kind = "pid"
[[controller.channel]]
kp = {kp:?}
ki = 0.0
kd = 0.0
derivative_filter_s = 0.01
"#,
        vg = -2.0 * zeta * wn,
        kp = wn * wn
    );
    Scenario::from_toml(&text, "p-step").unwrap()
}

#[test]
fn closed_loop_second_order_step_has_the_closed_form_overshoot_and_peak_time() {
    for zeta in [0.2, 0.45, 0.7] {
        let wn = 4.0;
        let s = p_control(zeta, wn);
        let r = run_all(&s, Keep::MetricsOnly).unwrap();
        let m = &r[0].metrics[0].step;
        assert_eq!(m.note, None);
        let root = (1.0 - zeta * zeta).sqrt();
        let os = 100.0 * (-PI * zeta / root).exp();
        let tp = PI / (wn * root);
        let got = m.overshoot_percent.unwrap();
        assert!(
            (got - os).abs() < 1e-4,
            "zeta {zeta}: overshoot {got} vs {os}"
        );
        assert!((m.peak_time_s.unwrap() - tp).abs() <= 1e-3, "zeta {zeta}");
        assert!((m.peak.unwrap() - 1.0 - os / 100.0).abs() < 1e-6);
        // The rise time of the closed form, found by bisection on y(t).
        let y = |t: f64| 1.0 - (-zeta * wn * t).exp() * (wn * root * t + zeta.acos()).sin() / root;
        let cross = |level: f64| {
            let (mut a, mut b) = (0.0, tp);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if y(m) < level {
                    a = m
                } else {
                    b = m
                }
            }
            b
        };
        let rise = cross(0.9) - cross(0.1);
        // Sample-based crossings: within one output step.
        assert!(
            (m.rise_time_s.unwrap() - rise).abs() <= 1e-3 + 1e-9,
            "zeta {zeta}"
        );
        // The envelope bounds the last exit from the 2 % band.
        let bound = -(0.02 * root).ln() / (zeta * wn);
        let ts = m.settling_time_s.unwrap();
        assert!(
            ts > tp && ts <= bound + 1e-3,
            "zeta {zeta}: {ts} vs {bound}"
        );
        assert!(m.steady_state_error.unwrap().abs() < 0.02);
    }
}

/// The streamed step metrics equal `step_info` on the recorded samples, and
/// the tracking-only run gives the same bits.
fn streamed_equals_recorded(s: &Scenario) {
    let full = run_all(s, Keep::TimeSeries).unwrap();
    let tracking = run_all_tracking(s).unwrap();
    for (f, t) in full.iter().zip(&tracking) {
        let rec = f.recording.as_ref().unwrap();
        for (ch, (fm, tm)) in f.metrics.iter().zip(&t.metrics).enumerate() {
            assert_eq!(format!("{:?}", fm.step), format!("{:?}", tm.step));
            let ReferenceShape::Step { time, final_value } =
                ReferenceShape::of(&s.references[ch], 0.0, s.duration)
            else {
                panic!("{}: the reference is a step", s.name)
            };
            let y: Vec<f64> = rec.channels[ch].iter().map(|c| c.y).collect();
            let batch = step_info(&rec.times, &y, time, final_value);
            for (a, b) in [
                (fm.step.rise_time_s, batch.rise_time_s),
                (fm.step.settling_time_s, batch.settling_time_s),
                (fm.step.peak_time_s, batch.peak_time_s),
            ] {
                assert_eq!(a, b, "{} {}", s.name, f.name);
            }
            for (a, b) in [
                (fm.step.overshoot_percent, batch.overshoot_percent),
                (fm.step.peak, batch.peak),
                (fm.step.steady_state_error, batch.steady_state_error),
            ] {
                // e from the runner vs y - r_f here: equal to rounding.
                let (a, b) = (a.unwrap(), b.unwrap());
                assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} vs {b}");
            }
            assert_eq!(fm.step.note, None);
        }
    }
}

#[test]
fn case1_step_metrics_are_those_of_its_time_series() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper/case1.toml");
    let text = edited("case1", &[("step_s = 1e-5", "step_s = 1e-4")]);
    let s = Scenario::from_toml(&text, path).unwrap();
    streamed_equals_recorded(&s);
    // The adaptive integrators hand a tracking-only sink its samples in
    // batches, one per step.
    for method in ["dopri5", "rodas4"] {
        let adaptive = text.replace(
            "[simulation]",
            &format!("[simulation]\nintegrator = \"{method}\"\nrtol = 1e-8\natol = 1e-11"),
        );
        streamed_equals_recorded(&Scenario::from_toml(&adaptive, path).unwrap());
    }
}

#[test]
fn a_step_in_mid_run_is_measured_from_its_time_and_the_value_there() {
    let text = r#"
name = "mid-step"
[simulation]
duration_s = 8.0
step_s = 1e-4
output_step_s = 1e-3
[plant]
kind = "second-order"
input_gain = 1.0
dynamics = { kind = "linear", position_gain = 0.0, velocity_gain = -1.6 }
[initial]
position = [0.5]
velocity = [0.0]
[[reference]]
kind = "step"
time_s = 2.0
before = 0.5
after = -1.0
[[controller]]
name = "P"
kind = "pid"
[[controller.channel]]
kp = 16.0
ki = 0.0
kd = 0.0
derivative_filter_s = 0.01
"#;
    let s = Scenario::from_toml(text, "mid-step").unwrap();
    streamed_equals_recorded(&s);
    // At rest at 0.5 until the step: the response from t = 2 s is the
    // standard one (zeta 0.2, wn 4) scaled by the step -1.5.
    let m = run_all(&s, Keep::MetricsOnly).unwrap()[0].metrics[0].step;
    let root = (1.0 - 0.04_f64).sqrt();
    let os = 100.0 * (-PI * 0.2 / root).exp();
    assert!((m.overshoot_percent.unwrap() - os).abs() < 1e-4);
    assert!((m.peak_time_s.unwrap() - PI / (4.0 * root)).abs() <= 1e-3);
    assert!((m.peak.unwrap() - (-1.0 - 1.5 * os / 100.0)).abs() < 1e-5);
}

#[test]
fn references_that_are_not_steps_report_why() {
    let paper = |f: &str| {
        Scenario::from_file(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(f)).unwrap()
    };
    let mut arm = paper("scenarios/paper/manipulator.toml");
    arm.duration = 5.0;
    arm.step = 1e-4;
    for r in run_all_tracking(&arm).unwrap() {
        for m in &r.metrics {
            assert_eq!(m.step.note, Some(StepNote::NotAStep { since: 4.0 }));
            assert!(m.step.steady_state_error.is_some());
            assert_eq!(m.step.rise_time_s, None);
        }
    }
    let mut case3 = paper("scenarios/paper/case3.toml");
    case3.duration = 1.0;
    case3.step = 1e-4;
    let r = run_all(&case3, Keep::MetricsOnly).unwrap();
    let json = serde_json::to_value(metrics_document(&case3, &r)).unwrap();
    let ch = &json["results"][0]["channels"][0];
    for key in common::STEP_NUMBER_KEYS {
        assert!(ch[key].is_null(), "{key}: {}", ch[key]);
    }
    assert!(ch["step_metrics_note"]
        .as_str()
        .unwrap()
        .contains("not constant at the end"));
    let table = esosmc::render::output::table(&case3, &r);
    assert!(!table.to_lowercase().contains("nan"), "{table}");
}

#[test]
fn a_linear_axis_reports_in_metres_without_degrees() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper/case1.toml");
    let text = edited("case1", &[("step_s = 1e-5", "step_s = 1e-4")]);
    let rad = Scenario::from_toml(&text, path).unwrap();
    let m = Scenario::from_toml(
        &text.replace("input_gain = 1.0", "input_gain = 1.0\nunit = \"m\""),
        path,
    )
    .unwrap();
    let (a, b) = (
        run_all(&rad, Keep::MetricsOnly).unwrap(),
        run_all(&m, Keep::MetricsOnly).unwrap(),
    );
    let ja = serde_json::to_value(metrics_document(&rad, &a)).unwrap();
    let jb = serde_json::to_value(metrics_document(&m, &b)).unwrap();
    let (ca, cb) = (
        &ja["results"][0]["channels"][0],
        &jb["results"][0]["channels"][0],
    );
    assert_eq!(
        (ca["unit"].as_str(), cb["unit"].as_str()),
        (Some("rad"), Some("m"))
    );
    for key in ["mean_abs_error_deg", "rms_error_deg", "max_abs_error_deg"] {
        assert!(ca[key].is_number(), "{key}");
        assert!(cb.get(key).is_none(), "{key} for a linear axis");
    }
    // The same loop: the same numbers in the channel's unit.
    for key in [
        "mean_abs_error",
        "rms_error",
        "max_abs_error",
        "iae",
        "peak",
    ] {
        assert_eq!(ca[key], cb[key], "{key}");
    }
    let deg = ca["mean_abs_error_deg"].as_f64().unwrap();
    assert_eq!(deg, ca["mean_abs_error"].as_f64().unwrap().to_degrees());
    let table = esosmc::render::output::table(&m, &b);
    assert!(table.contains(" m "), "{table}");
    assert!(!table.contains("deg"), "{table}");
    // Tracking-only: the same keys.
    let t = run_all_tracking(&m).unwrap();
    let jt = serde_json::to_value(metrics_document(&m, &t)).unwrap();
    assert!(jt["results"][0]["channels"][0]
        .get("mean_abs_error_deg")
        .is_none());
    // A rotary encoder on a linear axis is refused; so is `m` on the arm.
    let enc = text.replace("input_gain = 1.0", "input_gain = 1.0\nunit = \"m\"")
        + "\n[effects]\nencoder_counts_per_rev = 4096\n";
    let err = Scenario::from_toml(&enc, "enc").unwrap_err();
    assert_eq!(err.key.as_deref(), Some("effects.encoder_counts_per_rev"));
    let arm = edited(
        "manipulator",
        &[(
            "kind = \"two-link-arm\"",
            "kind = \"two-link-arm\"\nunit = \"m\"",
        )],
    );
    let err = Scenario::from_toml(&arm, "arm").unwrap_err();
    assert_eq!(err.key.as_deref(), Some("plant.unit"));
}
