//! `esosmc bode`: every controller analysed on the scenario's own plant beside
//! the nominal model, with poles, stability and margins, checked against
//! python-control (fixture from `fixtures/gen_margins_python_control.py`) and
//! against what the margins mean.

use esosmc::lti::loops::LinearisationError;
use esosmc::model::plant::{Dynamics, Plant};
use esosmc::scenario::Scenario;
use esosmc::studies::bode::{analyse, default_omega, BodeDocument, ControllerBode, LoopAnalysis};
use num_complex::Complex64;
use std::collections::BTreeMap;
use std::process::Command;

mod common;

use common::{root, BIN};

fn scenario(path: &str) -> Scenario {
    Scenario::from_file(&root().join(path)).unwrap()
}

fn with_input_gain(mut s: Scenario, b: f64) -> Scenario {
    match &mut s.plant {
        Plant::SecondOrder(p) => p.input_gain = b,
        _ => panic!("not a second-order plant"),
    }
    s
}

fn doc(s: &Scenario) -> BodeDocument {
    analyse(s, &[1.0, 10.0], None).unwrap()
}

fn entry<'a>(d: &'a BodeDocument, name: &str, channel: usize) -> &'a ControllerBode {
    d.controllers
        .iter()
        .filter(|c| c.name == name)
        .nth(channel)
        .unwrap_or_else(|| panic!("{name} channel {channel} missing"))
}

fn model<'a>(c: &'a ControllerBode, m: &str) -> &'a LoopAnalysis {
    c.get(m)
        .unwrap_or_else(|| panic!("{} has no {m} loop", c.name))
}

fn max_pole_distance(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(0.0, f64::max)
}

/// The reported failure: with the plant's input gain 8, case 1 printed the
/// poles of input gain 1. The true-plant loop must move; the nominal must not.
#[test]
fn input_gain_8_changes_the_true_plant_poles_not_the_nominal_ones() {
    let one = doc(&scenario("scenarios/paper/case1.toml"));
    let eight = doc(&with_input_gain(
        scenario("scenarios/paper/case1.toml"),
        8.0,
    ));
    for name in ["ESO-based SMC", "ESO-based PIDSMC"] {
        let (a, b) = (entry(&one, name, 0), entry(&eight, name, 0));
        let moved = max_pole_distance(&model(a, "plant").poles, &model(b, "plant").poles);
        assert!(moved > 1.0, "{name}: poles moved by only {moved}");
        assert_eq!(model(a, "nominal").poles, model(b, "nominal").poles);
        assert!(model(b, "plant").label.contains("b = 8"));
        assert!(model(b, "nominal").label.contains("b0 = 1"));
        // Stable either way, and f = 5 x' cos x makes the true plant
        // open-loop unstable (∂f/∂x2 = 5 > 0): one RHP pole of L.
        assert!(model(b, "plant").stable);
        assert_eq!(model(b, "plant").open_loop_unstable_poles, 1);
        assert_eq!(model(b, "nominal").open_loop_unstable_poles, 0);
    }
}

#[test]
fn every_controller_kind_is_analysed_with_both_loops() {
    let d = doc(&scenario("scenarios/study/case2_four_controllers.toml"));
    let kinds: Vec<&str> = d.controllers.iter().map(|c| c.kind).collect();
    assert_eq!(kinds, ["eso-smc", "eso-pidsmc", "pid", "adrc"]);
    for c in &d.controllers {
        assert_eq!(c.loops.len(), 2);
        for l in &c.loops {
            assert!(
                l.margins.phase_margin_deg.is_some(),
                "{} {}",
                c.name,
                l.model
            );
            assert!(l.margins.gain_margin_db.is_some(), "{} {}", c.name, l.model);
            assert!(!l.poles.is_empty());
        }
        // The paper's transfer functions exist for the sliding-mode laws only.
        let paper = c.responses.contains_key("nominal.paper_e_over_x3");
        assert_eq!(paper, c.kind.starts_with("eso"), "{}", c.name);
        assert!(c.responses.contains_key("plant.loop_gain"));
        assert!(c.responses.contains_key("nominal.e_over_d"));
    }
}

/// What a gain margin means: multiplying the input gain by it puts a pole of
/// the closed loop on the imaginary axis at the phase crossover frequency.
#[test]
fn scaling_the_input_gain_by_a_gain_margin_reaches_the_imaginary_axis() {
    let base = |b: f64| {
        let mut s = with_input_gain(scenario("scenarios/study/case2_four_controllers.toml"), b);
        if let Plant::SecondOrder(p) = &mut s.plant {
            p.dynamics = Dynamics::None; // the true plant is the nominal one
        }
        s
    };
    let d = doc(&base(1.0));
    let mut checked = 0;
    for c in &d.controllers {
        let m = &model(c, "plant").margins;
        for pc in &m.phase_crossovers {
            let k = 10f64.powf(pc.gain_margin_db / 20.0);
            let scaled = doc(&base(k));
            let c2 = entry(&scaled, &c.name, 0);
            let l = model(c2, "plant");
            assert!(
                l.max_real_part.abs() < 1e-6 * pc.omega_rad_s.max(1.0),
                "{}: max Re {} at b = {k}",
                c.name,
                l.max_real_part
            );
            let on_axis = l
                .poles
                .iter()
                .any(|p| p[0].abs() < 1e-5 && (p[1].abs() - pc.omega_rad_s).abs() < 1e-5);
            assert!(on_axis, "{}: no pole at ±j{}", c.name, pc.omega_rad_s);
            checked += 1;
        }
    }
    // SMC, PIDSMC, PID: one crossover each; ADRC: two (a lower and an upper).
    assert_eq!(checked, 5);
}

#[test]
fn the_arm_is_linearised_at_its_initial_configuration_one_joint_broken_at_a_time() {
    let d = doc(&scenario("scenarios/paper/manipulator.toml"));
    assert_eq!(d.operating_point.position, vec![0.0, 0.0]);
    // Holding torques G(0): both links horizontal.
    let g = 9.81;
    let g1 = (2.0 * 0.25 + 1.5 * 0.5) * g + 1.5 * 0.2 * g;
    assert!((d.operating_point.holding_input[0] - g1).abs() < 1e-12);
    for name in ["ESO-based SMC", "ESO-based PIDSMC"] {
        let (q1, q2) = (entry(&d, name, 0), entry(&d, name, 1));
        assert_eq!((q1.channel.as_str(), q2.channel.as_str()), ("q1", "q2"));
        // One closed loop for the whole arm, two loops broken at one input each.
        assert_eq!(model(q1, "plant").poles, model(q2, "plant").poles);
        assert_ne!(model(q1, "plant").margins, model(q2, "plant").margins);
        assert!(model(q2, "plant")
            .label
            .contains("broken at joint q2's input, q1 closed"));
        // Joint 2's true input gain (M⁻¹)22 ≈ 44 moves its loop far from the
        // nominal b0 = 1: much less phase margin.
        let pm = |c: &ControllerBode, m: &str| model(c, m).margins.phase_margin_deg.unwrap();
        assert!(pm(q2, "plant") < pm(q2, "nominal") - 20.0);
    }
}

#[test]
fn a_stated_operating_point_changes_the_jacobian() {
    let s = scenario("scenarios/paper/case1.toml");
    let at0 = analyse(&s, &[1.0], None).unwrap();
    let at1 = analyse(&s, &[1.0], Some(&[1.0])).unwrap();
    let df = |d: &BodeDocument| {
        serde_json::to_value(&d.plant).unwrap()["jacobian"]["df_dx2"]
            .as_f64()
            .unwrap()
    };
    assert_eq!(df(&at0), 5.0);
    assert!((df(&at1) - 5.0 * 1f64.cos()).abs() < 1e-15);
    assert_eq!(at1.operating_point.source, "given by --at");
    assert!(matches!(
        analyse(&s, &[1.0], Some(&[1.0, 2.0])),
        Err(LinearisationError::Positions {
            expected: 1,
            found: 2
        })
    ));
}

#[test]
fn json_keys_are_snake_case() {
    let d = doc(&scenario("scenarios/paper/case1.toml"));
    let v = serde_json::to_value(&d).unwrap();
    let l = &v["controllers"][0]["loops"][0];
    for key in ["model", "poles", "stable", "max_real_part", "margins"] {
        assert!(!l[key].is_null(), "{key}");
    }
    for key in [
        "gain_margin_db",
        "phase_crossover_rad_s",
        "phase_margin_deg",
        "gain_crossover_rad_s",
    ] {
        assert!(l["margins"][key].is_f64(), "{key}");
    }
    assert_eq!(l["model"], "plant");
    assert_eq!(v["controllers"][0]["loops"][1]["model"], "nominal");
    let r = &v["controllers"][0]["responses"]["plant.loop_gain"];
    assert!(r["mag_db"].is_array() && r["phase_deg"].is_array());
}

// ---- against python-control -------------------------------------------

#[derive(serde::Deserialize)]
struct Fixture {
    generator: String,
    probe_omega: Vec<f64>,
    loops: Vec<FixtureLoop>,
}

#[derive(serde::Deserialize)]
struct ReIm {
    re: Vec<f64>,
    im: Vec<f64>,
}

#[derive(serde::Deserialize)]
struct FixtureLoop {
    scenario: String,
    plant_overrides: BTreeMap<String, f64>,
    controller: String,
    kind: String,
    channel: usize,
    #[serde(rename = "loop")]
    model: String,
    gain_margin: Option<f64>,
    phase_crossover_rad_s: Option<f64>,
    phase_margin_deg: Option<f64>,
    gain_crossover_rad_s: Option<f64>,
    phase_crossovers: Vec<[f64; 2]>,
    gain_crossovers: Vec<[f64; 2]>,
    poles: Vec<[f64; 2]>,
    loop_gain: ReIm,
}

/// Poles compared cluster by cluster: a multiple pole (the observer's triple
/// pole at -a) is split by both eigenvalue solvers by ~(ε‖A‖)^(1/3), so
/// poles closer than 1 % are compared by their mean and their count.
fn pole_clusters(p: &[[f64; 2]]) -> Vec<(Complex64, usize)> {
    let mut z: Vec<Complex64> = p.iter().map(|q| Complex64::new(q[0], q[1])).collect();
    z.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    let mut out: Vec<Vec<Complex64>> = Vec::new();
    for q in z {
        let joined = out
            .iter_mut()
            .find(|c| c.iter().any(|m| (m - q).norm() < 1e-2 * m.norm().max(1.0)));
        match joined {
            Some(c) => c.push(q),
            None => out.push(vec![q]),
        }
    }
    out.into_iter()
        .map(|c| (c.iter().sum::<Complex64>() / c.len() as f64, c.len()))
        .collect()
}

#[test]
fn margins_and_poles_match_python_control() {
    let text = include_str!("fixtures/margins_python_control.json");
    let fx: Fixture = serde_json::from_str(text).unwrap();
    assert!(fx.generator.starts_with("python-control 0.10"));
    assert!(fx.loops.len() >= 10);
    let mut worst: BTreeMap<&str, f64> = BTreeMap::new();
    let mut note = |what: &'static str, d: f64| {
        let w = worst.entry(what).or_insert(0.0);
        *w = w.max(d);
    };
    for fl in &fx.loops {
        let mut s = scenario(&fl.scenario);
        for (k, v) in &fl.plant_overrides {
            assert_eq!(k, "input_gain");
            s = with_input_gain(s, *v);
        }
        let d = analyse(&s, &default_omega(), None).unwrap();
        let c = entry(&d, &fl.controller, fl.channel);
        assert_eq!(c.kind, fl.kind);
        let l = model(c, &fl.model);
        let tag = format!(
            "{} {:?} {} ch{} {}",
            fl.scenario, fl.plant_overrides, fl.controller, fl.channel, fl.model
        );
        let m = &l.margins;
        let close =
            |what: &'static str, ours: Option<f64>, theirs: Option<f64>| match (ours, theirs) {
                (Some(a), Some(b)) => {
                    let diff = (a - b).abs();
                    assert!(diff < 1e-6, "{tag} {what}: ours {a} python-control {b}");
                    diff
                }
                (None, None) => 0.0,
                _ => panic!("{tag} {what}: ours {ours:?} python-control {theirs:?}"),
            };
        note(
            "gain margin (dB)",
            close(
                "gain margin (dB)",
                m.gain_margin_db,
                fl.gain_margin.map(|g| 20.0 * g.log10()),
            ),
        );
        note(
            "phase crossover (rad/s)",
            close(
                "phase crossover",
                m.phase_crossover_rad_s,
                fl.phase_crossover_rad_s,
            ),
        );
        note(
            "phase margin (deg)",
            close("phase margin", m.phase_margin_deg, fl.phase_margin_deg),
        );
        note(
            "gain crossover (rad/s)",
            close(
                "gain crossover",
                m.gain_crossover_rad_s,
                fl.gain_crossover_rad_s,
            ),
        );
        // Every crossover, not only the reported ones.
        assert_eq!(m.phase_crossovers.len(), fl.phase_crossovers.len(), "{tag}");
        for (ours, [w, g]) in m.phase_crossovers.iter().zip(&fl.phase_crossovers) {
            note(
                "phase crossover (rad/s)",
                close("all phase crossovers", Some(ours.omega_rad_s), Some(*w)),
            );
            note(
                "gain margin (dB)",
                close(
                    "all gain margins",
                    Some(ours.gain_margin_db),
                    Some(20.0 * g.log10()),
                ),
            );
        }
        assert_eq!(m.gain_crossovers.len(), fl.gain_crossovers.len(), "{tag}");
        for (ours, [w, p]) in m.gain_crossovers.iter().zip(&fl.gain_crossovers) {
            note(
                "gain crossover (rad/s)",
                close("all gain crossovers", Some(ours.omega_rad_s), Some(*w)),
            );
            note(
                "phase margin (deg)",
                close("all phase margins", Some(ours.phase_margin_deg), Some(*p)),
            );
        }
        // Poles.
        let (ours, theirs) = (pole_clusters(&l.poles), pole_clusters(&fl.poles));
        assert_eq!(
            ours.len(),
            theirs.len(),
            "{tag}: clusters {ours:?} vs {theirs:?}"
        );
        for ((a, na), (b, nb)) in ours.iter().zip(&theirs) {
            assert_eq!(na, nb, "{tag}: multiplicity at {b}");
            let diff = (a - b).norm();
            assert!(diff < 1e-6, "{tag}: pole {a} vs python-control {b}");
            note("poles (cluster means)", diff);
        }
        let py_max_re = fl
            .poles
            .iter()
            .map(|p| p[0])
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(l.stable, py_max_re < 0.0, "{tag}");
        // The loop gain itself.
        for (i, &w) in fx.probe_omega.iter().enumerate() {
            let theirs = Complex64::new(fl.loop_gain.re[i], fl.loop_gain.im[i]);
            let rel = (l.loop_gain_at(w) - theirs).norm() / theirs.norm();
            assert!(rel < 1e-9, "{tag}: L(j{w}) off by {rel:e}");
            note("L(jω) (relative)", rel);
        }
    }
    for (what, d) in &worst {
        eprintln!("largest difference from python-control, {what}: {d:.3e}");
    }
}

// ---- the command line ----------------------------------------------------

fn run(args: &[&str]) -> String {
    let out = Command::new(BIN).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn pole_lines(text: &str) -> Vec<String> {
    text.lines()
        .filter(|l| l.trim_start().starts_with("poles"))
        .map(String::from)
        .collect()
}

#[test]
fn cli_text_follows_the_plant_and_lists_every_controller() {
    let dir = std::env::temp_dir().join(format!("esosmc-bode-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let case1 = root().join("scenarios/paper/case1.toml");
    let text = std::fs::read_to_string(&case1).unwrap();
    assert!(text.contains("input_gain = 1.0"));
    let gain8 = dir.join("case1_gain8.toml");
    std::fs::write(&gain8, text.replace("input_gain = 1.0", "input_gain = 8.0")).unwrap();
    let one = run(&["bode", case1.to_str().unwrap()]);
    let eight = run(&["bode", gain8.to_str().unwrap()]);
    assert_ne!(pole_lines(&one), pole_lines(&eight));
    for needle in [
        "true plant",
        "nominal",
        "stable: yes",
        "GM ",
        "PM ",
        "rad/s",
    ] {
        assert!(one.contains(needle), "{needle} missing:\n{one}");
    }
    let study = root().join("scenarios/study/case2_four_controllers.toml");
    let text = run(&["bode", study.to_str().unwrap()]);
    assert!(text.contains("PID (pid), channel x"), "{text}");
    assert!(text.contains("Linear ADRC (adrc), channel x"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_out_writes_figures_and_margins() {
    let dir = std::env::temp_dir().join(format!("esosmc-bode-out-{}", std::process::id()));
    let case1 = root().join("scenarios/paper/case1.toml");
    run(&[
        "bode",
        case1.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    for stem in ["bode_eso-based-smc_x", "bode_eso-based-pidsmc_x"] {
        let png = std::fs::read(dir.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("PM "));
    }
    let margins = std::fs::read_to_string(dir.join("margins.csv")).unwrap();
    assert!(margins.starts_with("controller,kind,channel,model,stable,"));
    assert_eq!(margins.lines().count(), 1 + 2 * 2);
    let csv = std::fs::read_to_string(dir.join("bode.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.contains("eso-based-smc.x.plant.loop_gain.mag_db"));
    assert!(header.contains("eso-based-smc.x.nominal.paper_e_over_x3.phase_deg"));
    assert!(!header.contains(".mag,"));
    let _ = std::fs::remove_dir_all(&dir);
}
