//! The frequency analysis of a scenario's controllers (`esosmc bode`).
//!
//! Every controller of the scenario (ESO-based SMC and PIDSMC, PID, linear
//! ADRC), on every channel, in two loops side by side:
//!
//! * **plant**: the scenario's own plant linearised exactly at an operating
//!   point ([`crate::lti::loops`]: its true input gain `b` and the Jacobian of `f`
//!   for the second-order channel, `M(q*)⁻¹` and `∂G/∂q` for the arm), with
//!   every channel closed;
//! * **nominal**: the channel the controllers are designed for,
//!   `x'' = b0 u + d` with `f = 0` (`b0 = 1` for PID), the model of the
//!   paper's transfer functions (eqs 53, 60, 61, A31), which are given beside
//!   it for the sliding-mode laws.
//!
//! For each loop: the closed-loop poles and whether all lie in the open left
//! half plane, the disturbance-to-error response `e/d`, and the loop broken at
//! the channel's plant input, `L(s)` (for the arm with the other joint's loop
//! closed), with its gain and phase margins ([`crate::lti::margins`]). The
//! sliding-mode laws are linearised inside both boundary layers, PID inside
//! its output limit.

use crate::lti::loops::{ControllerModel, LinearisationError, Loop, OperatingPoint, PlantModel};
use crate::lti::margins::{classify_poles, loop_margins, Margins};
use crate::lti::paper::{crossover, logspace, Bode, LoopParams, PaperModel, StateSpace};
use crate::model::controller::ControllerKind;
use crate::model::plant::{Jacobian, JacobianDoc, Plant};
use crate::render::plot::{
    controller_color, lighten, Figure, LineKind, Panel, Series, SIGNAL_COLOR,
};
use crate::scenario::{ChannelParams, ControllerSpec, Mode, Scenario};
use nalgebra::DMatrix;
use num_complex::Complex64;
use plotters::style::RGBColor;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The default frequency grid: 200 points from 0.01 to 1000 rad/s.
pub fn default_omega() -> Vec<f64> {
    logspace(1e-2, 1e3, 200)
}

/// How the loop is broken for the margins (in the document and the text).
pub const LOOP_BREAK: &str = "loop broken at the plant input of the channel: \
L(s) = -C(s) P(s), the controller C (observer included, fed its own output) from y to u, \
reference 0; on the two-link arm the other joint's loop stays closed. \
A gain margin is the factor by which the true input gain b may be multiplied.";

/// A state-space model as plain nested lists.
#[derive(Clone, Debug, Serialize)]
pub struct StateSpaceDoc {
    /// State names.
    pub states: Vec<String>,
    /// `A`, row-major.
    pub a: Vec<Vec<f64>>,
    /// `B` (one input).
    pub b: Vec<f64>,
    /// `C` (one output).
    pub c: Vec<f64>,
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

impl StateSpaceDoc {
    fn new(ss: &StateSpace, states: Vec<String>) -> Self {
        StateSpaceDoc {
            states,
            a: rows(&ss.a),
            b: ss.b.iter().copied().collect(),
            c: ss.c.iter().copied().collect(),
        }
    }
}

/// A sampled frequency response: magnitude in dB and phase in degrees.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Response {
    /// `20 log10 |H(jω)|` (dB).
    pub mag_db: Vec<f64>,
    /// `arg H(jω)` in degrees, unwrapped along the grid.
    pub phase_deg: Vec<f64>,
}

impl Response {
    /// A response whose phase starts in (-180°, 180°] (closed-loop responses).
    fn closed(h: &[Complex64]) -> Self {
        let b = Bode::from_response(h);
        Response {
            mag_db: b.mag.iter().map(|m| 20.0 * m.log10()).collect(),
            phase_deg: b.phase_deg,
        }
    }

    /// A loop gain: the phase at the first frequency is taken in (-360°, 0°]
    /// (a loop lags), then unwrapped.
    fn loop_gain(h: &[Complex64]) -> Self {
        let mut r = Response::closed(h);
        if let Some(&first) = r.phase_deg.first() {
            if first > 0.0 {
                r.phase_deg.iter_mut().for_each(|p| *p -= 360.0);
            }
        }
        r
    }
}

/// One loop (plant or nominal) of one controller and channel.
#[derive(Clone, Debug, Serialize)]
pub struct LoopAnalysis {
    /// `plant` or `nominal`.
    pub model: &'static str,
    /// What the loop is, in words.
    pub label: String,
    /// Closed-loop poles `[re, im]` (eigenvalues of `A`), by real part.
    pub poles: Vec<[f64; 2]>,
    /// The largest real part of a closed-loop pole.
    pub max_real_part: f64,
    /// True when every pole has `Re p < -1e-9 · max(1, |p|max)`.
    pub stable: bool,
    /// Poles of `L(s)` in the right half plane
    /// ([`crate::lti::margins::classify_poles`]): with some, the Nyquist criterion
    /// needs that many counter-clockwise encirclements of -1, and the margins
    /// alone do not decide stability.
    pub open_loop_unstable_poles: usize,
    /// Poles of `L(s)` at the origin (integrators).
    pub open_loop_poles_at_origin: usize,
    /// Gain and phase margins of `L(s)`.
    pub margins: Margins,
    /// The closed loop, input the channel's disturbance `d`, output its error
    /// `e = y` (reference 0).
    pub closed_loop: StateSpaceDoc,
    /// The loop broken at the plant input: input the plant input `v`, output
    /// `-u` (so that `e/d`'s loop closes with `v = -w`).
    pub loop_gain: StateSpaceDoc,
    #[serde(skip)]
    closed: StateSpace,
    #[serde(skip)]
    open: StateSpace,
}

impl LoopAnalysis {
    fn new(
        model: &'static str,
        label: String,
        l: &Loop,
        ch: usize,
        channel_names: &[String],
    ) -> Self {
        let closed = l.disturbance_to_error(ch);
        let open = l.broken_at_input(ch);
        let poles = closed.poles();
        let tol = 1e-9 * poles.iter().map(|p| p.norm()).fold(1.0, f64::max);
        let max_real_part = poles.iter().map(|p| p.re).fold(f64::NEG_INFINITY, f64::max);
        let (rhp, origin) = classify_poles(&open.poles(), open.a.norm());
        let names = l.state_names(channel_names);
        LoopAnalysis {
            model,
            label,
            stable: max_real_part < -tol,
            max_real_part,
            poles: poles.iter().map(|z| [z.re, z.im]).collect(),
            open_loop_unstable_poles: rhp,
            open_loop_poles_at_origin: origin,
            margins: loop_margins(&open),
            closed_loop: StateSpaceDoc::new(&closed, names.clone()),
            loop_gain: StateSpaceDoc::new(&open, names),
            closed,
            open,
        }
    }

    /// `L(jω)`.
    pub fn loop_gain_at(&self, omega: f64) -> Complex64 {
        self.open.response(omega)
    }

    /// `e/d (jω)`.
    pub fn e_over_d_at(&self, omega: f64) -> Complex64 {
        self.closed.response(omega)
    }
}

/// The analysis of one controller on one channel.
#[derive(Clone, Debug, Serialize)]
pub struct ControllerBode {
    /// Controller name.
    pub name: String,
    /// Kind (`eso-smc`, `eso-pidsmc`, `pid`, `adrc`).
    pub kind: &'static str,
    /// Channel name.
    pub channel: String,
    /// The parameters of this channel, as given.
    pub params: ChannelParams,
    /// How the law was linearised.
    pub linear_region: &'static str,
    /// The input gain of the nominal model (`b0`; 1 for PID).
    pub nominal_b0: f64,
    /// `[plant, nominal]`.
    pub loops: Vec<LoopAnalysis>,
    /// Responses on the document's grid, by name: `plant.loop_gain`,
    /// `plant.e_over_d`, `nominal.loop_gain`, `nominal.e_over_d` and, for the
    /// sliding-mode laws, the paper's `nominal.paper_e_over_x3` (eq 60/61),
    /// `nominal.paper_s_over_x3` (eq 53), `nominal.paper_x3hat_over_x3` (A31).
    pub responses: BTreeMap<String, Response>,
    #[serde(skip)]
    paper: Option<LoopParams>,
}

impl ControllerBode {
    /// The loop `model` (`plant` or `nominal`).
    pub fn get(&self, model: &str) -> Option<&LoopAnalysis> {
        self.loops.iter().find(|l| l.model == model)
    }
}

/// The operating point of the linearisation.
#[derive(Clone, Debug, Serialize)]
pub struct OperatingPointDoc {
    /// Where the positions come from: `the initial state` or `given by --at`.
    pub source: &'static str,
    /// Positions `q*`.
    pub position: Vec<f64>,
    /// Velocities (zero: an equilibrium).
    pub velocity: Vec<f64>,
    /// The input `u*` that holds the equilibrium.
    pub holding_input: Vec<f64>,
}

/// The plant as linearised.
#[derive(Clone, Debug, Serialize)]
pub struct PlantDoc {
    /// `second-order` or `two-link-arm`.
    pub kind: &'static str,
    /// The linearisation in words.
    pub label: String,
    /// The Jacobian.
    pub jacobian: Jacobian,
    /// `x' = A x + Bu u + Bd d`, `y = C x`.
    pub states: Vec<String>,
    /// `A`.
    pub a: Vec<Vec<f64>>,
    /// `Bu`.
    pub b_u: Vec<Vec<f64>>,
    /// `Bd`.
    pub b_d: Vec<Vec<f64>>,
    /// `C`.
    pub c: Vec<Vec<f64>>,
}

/// The whole analysis document (`esosmc bode --json`).
#[derive(Clone, Debug, Serialize)]
pub struct BodeDocument {
    /// Scenario name.
    pub scenario: String,
    /// Angular frequencies (rad/s) of the responses.
    pub omega: Vec<f64>,
    /// Where the plant is linearised.
    pub operating_point: OperatingPointDoc,
    /// The plant's linearisation.
    pub plant: PlantDoc,
    /// How the loop is broken for the margins.
    pub loop_break: &'static str,
    /// What the linear analysis leaves out for this scenario.
    pub notes: Vec<String>,
    /// One entry per controller and channel.
    pub controllers: Vec<ControllerBode>,
    /// Per channel: where the first two sliding-mode controllers' curves meet
    /// (rad/s), by response (`paper_e_over_x3`, `exact_e_over_d` on the
    /// nominal model), searched over 1e-3 to 1e3 rad/s. The paper calls the
    /// band below it LF and above it MF/HF.
    pub crossover: Vec<BTreeMap<&'static str, Option<f64>>>,
}

/// `v` with up to six significant digits, trailing zeros removed.
fn num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let digits = (5 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

fn plant_doc(plant: &Plant, op: &OperatingPoint, model: &PlantModel) -> PlantDoc {
    let at = op
        .position
        .iter()
        .map(|q| num(*q))
        .collect::<Vec<_>>()
        .join(", ");
    let JacobianDoc { label, jacobian } = plant.jacobian_doc(&op.position, &at, &num);
    PlantDoc {
        kind: plant.kind(),
        label,
        jacobian,
        states: model.states.clone(),
        a: rows(&model.a),
        b_u: rows(&model.b_u),
        b_d: rows(&model.b_d),
        c: rows(&model.c),
    }
}

fn notes(scenario: &Scenario, op: &OperatingPoint, from_initial: bool) -> Vec<String> {
    let mut out = Vec::new();
    if from_initial && scenario.initial_velocity.iter().any(|v| *v != 0.0) {
        out.push(
            "the initial velocity is not zero; the operating point takes velocity 0 \
             (an equilibrium) at the initial positions"
                .into(),
        );
    }
    if let Mode::Sampled { period, .. } = scenario.mode {
        out.push(format!(
            "the scenario samples the controllers every {} s; this analysis is of the \
             continuous-time laws (sampling, zero-order hold and its Ts/2 lag not included)",
            num(period)
        ));
    }
    let e = &scenario.effects;
    if e.delay_samples > 0 {
        out.push(format!(
            "the input delay of {} sample(s) is not included (a delay T removes ω·T rad \
             of phase at ω)",
            e.delay_samples
        ));
    }
    if e.rate_limit.is_some() {
        out.push("the actuator rate limit is not included (linear region)".into());
    }
    if e.noise_std > 0.0 || e.quantisation_step > 0.0 {
        out.push("measurement noise and quantisation do not enter the linearisation".into());
    }
    if let Some(limit) = &e.input_limit {
        for (ch, (u, l)) in op.holding_input.iter().zip(limit).enumerate() {
            if u.abs() >= *l {
                out.push(format!(
                    "channel {}: the holding input {} exceeds the actuator limit {}: \
                     no equilibrium inside the limit, the linearisation does not apply",
                    scenario.plant.channel_name(ch),
                    num(*u),
                    num(*l)
                ));
            }
        }
    }
    for spec in &scenario.controllers {
        for (ch, p) in spec.params.iter().enumerate() {
            if let ChannelParams::Pid(pid) = p {
                if let Some(l) = pid.output_limit {
                    let u = op.holding_input[ch];
                    if u.abs() >= l {
                        out.push(format!(
                            "{}, channel {}: the holding input {} exceeds the output limit {}: \
                             the PID is saturated there and its linearisation does not apply",
                            spec.name,
                            scenario.plant.channel_name(ch),
                            num(u),
                            num(l)
                        ));
                    }
                }
            }
        }
    }
    out
}

/// Analyses every controller and channel of `scenario` on the grid `omega`,
/// linearised at positions `at` (the scenario's initial positions when
/// `None`), velocities zero.
pub fn analyse(
    scenario: &Scenario,
    omega: &[f64],
    at: Option<&[f64]>,
) -> Result<BodeDocument, LinearisationError> {
    let position = at.unwrap_or(&scenario.initial_position);
    let op = OperatingPoint::at(&scenario.plant, position)?;
    let model = PlantModel::linearise(&scenario.plant, &op);
    let plant = plant_doc(&scenario.plant, &op, &model);
    let channels = scenario.plant.channels();
    let names: Vec<String> = (0..channels)
        .map(|c| scenario.plant.channel_name(c))
        .collect();
    let mut controllers = Vec::new();
    for spec in &scenario.controllers {
        let models: Vec<ControllerModel> = spec.channels.iter().map(ControllerModel::of).collect();
        let true_loop = Loop {
            plant: model.clone(),
            controllers: models.clone(),
        };
        for ch in 0..channels {
            let loops = channel_loops(spec, &models, &true_loop, ch, &plant, &names);
            let paper = spec.params[ch].sliding_mode().map(LoopParams::from_channel);
            controllers.push(ControllerBode {
                name: spec.name.clone(),
                kind: spec.kind.as_str(),
                channel: names[ch].clone(),
                params: spec.params[ch].clone(),
                linear_region: spec.kind.linear_region(),
                nominal_b0: spec.channels[ch].b0(),
                responses: responses(&loops, paper, omega),
                loops,
                paper,
            });
        }
    }
    let crossover = names
        .iter()
        .map(|name| channel_crossover(&controllers, name))
        .collect();
    let from_initial = at.is_none();
    Ok(BodeDocument {
        scenario: scenario.name.clone(),
        omega: omega.to_vec(),
        notes: notes(scenario, &op, from_initial),
        operating_point: OperatingPointDoc {
            source: if from_initial {
                "the initial state"
            } else {
                "given by --at"
            },
            position: op.position.clone(),
            velocity: vec![0.0; channels],
            holding_input: op.holding_input.clone(),
        },
        plant,
        loop_break: LOOP_BREAK,
        controllers,
        crossover,
    })
}

/// The two loops of controller `spec` on channel `ch`: `plant` (the true
/// loop, every channel closed) and `nominal` (`x'' = b0 u + d` alone), each
/// with its label.
fn channel_loops(
    spec: &ControllerSpec,
    models: &[ControllerModel],
    true_loop: &Loop,
    ch: usize,
    plant: &PlantDoc,
    names: &[String],
) -> Vec<LoopAnalysis> {
    let b0 = spec.channels[ch].b0();
    let nominal = Loop {
        plant: PlantModel::nominal(b0),
        controllers: vec![models[ch].clone()],
    };
    let plant_label = if names.len() > 1 {
        let others: Vec<&str> = (0..names.len())
            .filter(|&c| c != ch)
            .map(|c| names[c].as_str())
            .collect();
        format!(
            "{}; broken at joint {}'s input, {} closed",
            plant.label,
            names[ch],
            others.join(", ")
        )
    } else {
        plant.label.clone()
    };
    let pid_note = if spec.kind == ControllerKind::Pid {
        " (PID has no b0: b = 1)"
    } else {
        ""
    };
    let nominal_label = format!(
        "nominal model x'' = b0 u + d, b0 = {}, f = 0{pid_note}: the paper's model",
        num(b0)
    );
    vec![
        LoopAnalysis::new("plant", plant_label, true_loop, ch, names),
        LoopAnalysis::new("nominal", nominal_label, &nominal, 0, &names[ch..=ch]),
    ]
}

/// The responses of `loops` on the grid `omega` (`MODEL.loop_gain`,
/// `MODEL.e_over_d`) and, with the sliding-mode parameters `paper`, the
/// paper's transfer functions of the nominal model.
fn responses(
    loops: &[LoopAnalysis],
    paper: Option<LoopParams>,
    omega: &[f64],
) -> BTreeMap<String, Response> {
    let sample =
        |f: &dyn Fn(f64) -> Complex64| -> Vec<Complex64> { omega.iter().map(|&w| f(w)).collect() };
    let mut responses = BTreeMap::new();
    for l in loops {
        responses.insert(
            format!("{}.loop_gain", l.model),
            Response::loop_gain(&sample(&|w| l.loop_gain_at(w))),
        );
        responses.insert(
            format!("{}.e_over_d", l.model),
            Response::closed(&sample(&|w| l.e_over_d_at(w))),
        );
    }
    if let Some(p) = paper {
        let m = PaperModel::new(p);
        for (key, h) in [
            ("nominal.paper_e_over_x3", sample(&|w| m.e_over_x3(w))),
            ("nominal.paper_s_over_x3", sample(&|w| m.s_over_x3(w))),
            (
                "nominal.paper_x3hat_over_x3",
                sample(&|w| m.x3hat_over_x3(w)),
            ),
        ] {
            responses.insert(key.to_string(), Response::closed(&h));
        }
    }
    responses
}

/// Where the nominal curves of the first two sliding-mode controllers on
/// channel `name` meet, by response (empty with fewer than two).
fn channel_crossover(
    controllers: &[ControllerBode],
    name: &str,
) -> BTreeMap<&'static str, Option<f64>> {
    let mut m = BTreeMap::new();
    let pair: Vec<LoopParams> = controllers
        .iter()
        .filter(|c| c.channel == name)
        .filter_map(|c| c.paper)
        .take(2)
        .collect();
    if let [a, b] = pair[..] {
        // The band the crossovers are searched in, rad/s.
        let meet = |h1: &dyn Fn(f64) -> f64, h2: &dyn Fn(f64) -> f64| crossover(h1, h2, 1e-3, 1e3);
        let (pa, pb) = (PaperModel::new(a), PaperModel::new(b));
        let paper = meet(&|w| pa.e_over_x3(w).norm(), &|w| pb.e_over_x3(w).norm());
        m.insert("paper_e_over_x3", paper);
        let nominal = |p: &LoopParams| {
            crate::lti::paper::exact_linearisation(
                p,
                &crate::lti::paper::LinearPlant::nominal(p.b0),
            )
        };
        let (sa, sb) = (nominal(&a), nominal(&b));
        let exact = meet(&|w| sa.response(w).norm(), &|w| sb.response(w).norm());
        m.insert("exact_e_over_d", exact);
    }
    m
}

fn fmt_gm(db: Option<f64>, w: Option<f64>) -> String {
    match (db, w) {
        (Some(db), Some(w)) => format!("GM {db:.2} dB at {} rad/s", num(w)),
        _ => "GM infinite (no phase crossover)".into(),
    }
}

fn fmt_pm(deg: Option<f64>, w: Option<f64>) -> String {
    match (deg, w) {
        (Some(deg), Some(w)) => format!("PM {deg:.2}° at {} rad/s", num(w)),
        _ => "PM infinite (no gain crossover)".into(),
    }
}

fn fmt_pole(p: &[f64; 2]) -> String {
    if p[1].abs() < 1e-9 * p[0].abs().max(1.0) {
        format!("{:.4}", p[0])
    } else {
        format!("{:.4}{:+.4}j", p[0], p[1])
    }
}

/// The analysis as text: per controller and channel, each loop (true plant,
/// nominal) with its poles, stability, margins and crossover frequencies.
pub fn to_text(doc: &BodeDocument) -> String {
    let mut s = String::new();
    let op = &doc.operating_point;
    let _ = writeln!(
        s,
        "{}: {}; operating point: {}, holding input u* = ({}).",
        doc.scenario,
        doc.plant.label,
        op.source,
        op.holding_input
            .iter()
            .map(|u| num(*u))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(s, "Margins: {}", doc.loop_break);
    for n in &doc.notes {
        let _ = writeln!(s, "Note: {n}.");
    }
    for c in &doc.controllers {
        let _ = writeln!(
            s,
            "\n{} ({}), channel {} (linear region: {})",
            c.name, c.kind, c.channel, c.linear_region
        );
        for l in &c.loops {
            loop_text(&mut s, l);
        }
    }
    crossover_text(&mut s, doc);
    s
}

/// One loop's lines of [`to_text`]: its label, stability, poles, margins and
/// the range of gain it tolerates.
fn loop_text(s: &mut String, l: &LoopAnalysis) {
    let m = &l.margins;
    let _ = writeln!(s, "  [{}] {}", l.model, l.label);
    let _ = writeln!(
        s,
        "    stable: {} (max Re(pole) = {:.4}); poles of L: {} in the RHP, {} at 0",
        if l.stable { "yes" } else { "NO" },
        l.max_real_part,
        l.open_loop_unstable_poles,
        l.open_loop_poles_at_origin
    );
    let _ = writeln!(
        s,
        "    poles: {}",
        l.poles.iter().map(fmt_pole).collect::<Vec<_>>().join(", ")
    );
    let _ = writeln!(
        s,
        "    {}, {}",
        fmt_gm(m.gain_margin_db, m.phase_crossover_rad_s),
        fmt_pm(m.phase_margin_deg, m.gain_crossover_rad_s)
    );
    let lo = m
        .lower_gain_margin_db
        .map_or("-inf".to_string(), |v| format!("{v:.2}"));
    let hi = m
        .upper_gain_margin_db
        .map_or("+inf".to_string(), |v| format!("{v:+.2}"));
    let _ = writeln!(
        s,
        "    no closed-loop pole crosses the imaginary axis while the loop gain changes within {lo} … {hi} dB"
    );
}

/// The crossover lines of [`to_text`]: per channel (in the order the
/// controllers first name them), where the nominal curves meet.
fn crossover_text(s: &mut String, doc: &BodeDocument) {
    let channels =
        doc.controllers
            .iter()
            .map(|c| c.channel.clone())
            .fold(Vec::<String>::new(), |mut v, n| {
                if !v.contains(&n) {
                    v.push(n);
                }
                v
            });
    for (name, m) in channels.iter().zip(&doc.crossover) {
        for (k, v) in m {
            let v = v.map_or("none in 1e-3..1e3 rad/s".to_string(), |w| {
                format!("{w:.4} rad/s")
            });
            let _ = writeln!(
                s,
                "channel {name}: nominal {k} curves of SMC and PIDSMC meet at {v}"
            );
        }
    }
}

/// The responses as CSV: `omega`, then per controller, channel and response
/// `<controller>.<channel>.<response>.mag_db` and `.phase_deg`, the response
/// named `plant.…` (true plant) or `nominal.…` (nominal model).
pub fn to_csv(doc: &BodeDocument) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["omega".to_string()];
    for c in &doc.controllers {
        for name in c.responses.keys() {
            let prefix = format!(
                "{}.{}.{name}",
                crate::render::output::slug(&c.name),
                c.channel
            );
            header.push(format!("{prefix}.mag_db"));
            header.push(format!("{prefix}.phase_deg"));
        }
    }
    let _ = w.write_record(&header);
    for (i, wv) in doc.omega.iter().enumerate() {
        let mut row = vec![wv.to_string()];
        for c in &doc.controllers {
            for b in c.responses.values() {
                row.push(b.mag_db[i].to_string());
                row.push(b.phase_deg[i].to_string());
            }
        }
        let _ = w.write_record(&row);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// One row per controller, channel and loop: stability and margins (empty
/// cells for an infinite margin).
pub fn margins_csv(doc: &BodeDocument) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let _ = w.write_record([
        "controller",
        "kind",
        "channel",
        "model",
        "stable",
        "max_real_part",
        "open_loop_unstable_poles",
        "open_loop_poles_at_origin",
        "gain_margin_db",
        "phase_crossover_rad_s",
        "phase_margin_deg",
        "gain_crossover_rad_s",
        "lower_gain_margin_db",
        "upper_gain_margin_db",
    ]);
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    for c in &doc.controllers {
        for l in &c.loops {
            let m = &l.margins;
            let _ = w.write_record([
                c.name.clone(),
                c.kind.to_string(),
                c.channel.clone(),
                l.model.to_string(),
                l.stable.to_string(),
                l.max_real_part.to_string(),
                l.open_loop_unstable_poles.to_string(),
                l.open_loop_poles_at_origin.to_string(),
                opt(m.gain_margin_db),
                opt(m.phase_crossover_rad_s),
                opt(m.phase_margin_deg),
                opt(m.gain_crossover_rad_s),
                opt(m.lower_gain_margin_db),
                opt(m.upper_gain_margin_db),
            ]);
        }
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

const W_LABEL: &str = "angular frequency ω (rad/s)";

fn db(z: Complex64) -> f64 {
    20.0 * z.norm().log10()
}

/// The file stem of a controller's figure: `bode_<controller>_<channel>`.
pub fn figure_name(c: &ControllerBode) -> String {
    format!(
        "bode_{}_{}",
        crate::render::output::slug(&c.name),
        c.channel
    )
}

/// One figure per controller and channel: magnitude (dB) and phase (degrees)
/// of the loop gain `L` with its margins marked (left), and of `e/d` (right),
/// true plant (solid) beside the nominal model (dashed), and the paper's
/// `e/x3` for the sliding-mode laws. Drawn on their own grid of 400 points
/// covering 0.01 to 1000 rad/s and a decade beyond every crossover.
pub fn figures(doc: &BodeDocument) -> Vec<Figure> {
    doc.controllers.iter().map(figure).collect()
}

fn figure(c: &ControllerBode) -> Figure {
    let (lo, hi) = frequency_window(c);
    let omega = logspace(lo, hi, 400);
    let base = controller_color(c.kind);
    let nominal_color = lighten(base, 0.45);
    let mut curves = BodeCurves::new(lo, hi);
    for l in &c.loops {
        let style = if l.model == "plant" {
            ("true plant", base, LineKind::Solid)
        } else {
            ("nominal model", nominal_color, LineKind::Dashed)
        };
        curves.add_loop(l, &omega, style);
    }
    curves.place_references_and_markers();
    if let Some(p) = c.paper {
        curves.add_paper(p, &omega);
    }
    curves.grid(c)
}

/// The figure's frequency range: 1e-2 to 1e3 rad/s, widened to a decade
/// either side of every crossover of the loops (within 1e-5 to 1e7 rad/s).
fn frequency_window(c: &ControllerBode) -> (f64, f64) {
    let crossings: Vec<f64> = c
        .loops
        .iter()
        .flat_map(|l| {
            let m = &l.margins;
            m.phase_crossovers
                .iter()
                .map(|p| p.omega_rad_s)
                .chain(m.gain_crossovers.iter().map(|g| g.omega_rad_s))
                .collect::<Vec<_>>()
        })
        .filter(|w| *w > 0.0)
        .collect();
    let lo = crossings
        .iter()
        .map(|w| w / 10.0)
        .fold(1e-2, f64::min)
        .max(1e-5);
    let hi = crossings
        .iter()
        .map(|w| w * 10.0)
        .fold(1e3, f64::max)
        .min(1e7);
    (lo, hi)
}

/// The points of `pts` whose value is finite.
fn finite_points(pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.into_iter().filter(|p| p.1.is_finite()).collect()
}

/// The curves of one controller's Bode figure, panel by panel, in drawing
/// order.
struct BodeCurves {
    /// The frequency range, for the horizontal reference lines.
    lo: f64,
    hi: f64,
    loop_mag: Vec<Series>,
    loop_phase: Vec<Series>,
    e_mag: Vec<Series>,
    e_phase: Vec<Series>,
    /// Each margin's segment and marker, on the loop's magnitude panel
    /// (`true`) or its phase panel.
    markers: Vec<(bool, Series, Series)>,
    /// The branches of −180° the phase margins are measured from.
    phase_refs: Vec<f64>,
}

impl BodeCurves {
    /// Empty panels, but for the 0 dB line on the loop's magnitude.
    fn new(lo: f64, hi: f64) -> Self {
        let mut curves = BodeCurves {
            lo,
            hi,
            loop_mag: Vec::new(),
            loop_phase: Vec::new(),
            e_mag: Vec::new(),
            e_phase: Vec::new(),
            markers: Vec::new(),
            phase_refs: Vec::new(),
        };
        let zero_db = curves.reference(0.0);
        curves.loop_mag.push(zero_db);
        curves
    }

    /// The horizontal reference line at `y`.
    fn reference(&self, y: f64) -> Series {
        Series::dashed(
            "0 dB and -180°",
            SIGNAL_COLOR,
            vec![(self.lo, y), (self.hi, y)],
        )
        .width(1)
    }

    /// The loop gain and the disturbance response of loop `l` on `omega`,
    /// drawn with `(label, color, kind)`, and its margins' markers.
    fn add_loop(
        &mut self,
        l: &LoopAnalysis,
        omega: &[f64],
        (label, color, kind): (&'static str, RGBColor, LineKind),
    ) {
        let line = |pts| Series {
            kind,
            ..Series::line(label, color, pts)
        };
        let h: Vec<Complex64> = omega.iter().map(|&w| l.loop_gain_at(w)).collect();
        let r = Response::loop_gain(&h);
        self.loop_mag.push(line(finite_points(
            omega.iter().copied().zip(r.mag_db).collect(),
        )));
        let phase: Vec<(f64, f64)> = omega.iter().copied().zip(r.phase_deg.clone()).collect();
        self.loop_phase.push(line(finite_points(phase)));
        self.add_margins(l, omega, &r.phase_deg, (label, color));
        let h: Vec<Complex64> = omega.iter().map(|&w| l.e_over_d_at(w)).collect();
        let r = Response::closed(&h);
        self.e_mag.push(line(finite_points(
            omega.iter().copied().zip(r.mag_db).collect(),
        )));
        self.e_phase.push(line(finite_points(
            omega.iter().copied().zip(r.phase_deg).collect(),
        )));
    }

    /// The gain margin (a segment up to 0 dB) and the phase margin (a
    /// segment up from the branch of −180° nearest the drawn phase
    /// `phase_deg` on `omega`) of loop `l`.
    fn add_margins(
        &mut self,
        l: &LoopAnalysis,
        omega: &[f64],
        phase_deg: &[f64],
        (label, color): (&'static str, RGBColor),
    ) {
        let m = &l.margins;
        if let (Some(gm), Some(w)) = (m.gain_margin_db, m.phase_crossover_rad_s) {
            if w > 0.0 {
                self.markers.push((
                    true,
                    Series::line(String::new(), color, vec![(w, -gm), (w, 0.0)]).width(2),
                    Series::markers(
                        format!("{label}: GM {gm:.2} dB at {} rad/s", num(w)),
                        color,
                        vec![(w, -gm)],
                    ),
                ));
            }
        }
        if let (Some(pm), Some(w)) = (m.phase_margin_deg, m.gain_crossover_rad_s) {
            // The branch of the drawn curve nearest ω.
            let i = omega
                .iter()
                .position(|&x| x >= w)
                .unwrap_or(omega.len() - 1);
            let ph = phase_deg[i];
            let minus180 = -180.0 + 360.0 * ((ph + 180.0) / 360.0).round();
            self.phase_refs.push(minus180);
            self.markers.push((
                false,
                Series::line(
                    String::new(),
                    color,
                    vec![(w, minus180), (w, minus180 + pm)],
                )
                .width(2),
                Series::markers(
                    format!("{label}: PM {pm:.2}° at {} rad/s", num(w)),
                    color,
                    vec![(w, minus180 + pm)],
                ),
            ));
        }
    }

    /// Puts the −180° lines under the loop's phase curves (−180° itself when
    /// no phase margin named a branch), and the margins' markers over them.
    fn place_references_and_markers(&mut self) {
        let mut phase_refs = std::mem::take(&mut self.phase_refs);
        phase_refs.sort_by(f64::total_cmp);
        phase_refs.dedup();
        if phase_refs.is_empty() {
            phase_refs.push(-180.0);
        }
        for y in phase_refs {
            let line = self.reference(y);
            self.loop_phase.insert(0, line);
        }
        for (is_mag, mut seg, marker) in std::mem::take(&mut self.markers) {
            seg.label = None;
            let target = if is_mag {
                &mut self.loop_mag
            } else {
                &mut self.loop_phase
            };
            target.push(seg);
            target.push(marker);
        }
    }

    /// The paper's `e/x₃` (eq 60 for PIDSMC, 61 for SMC) on the nominal
    /// model, over the disturbance responses.
    fn add_paper(&mut self, p: LoopParams, omega: &[f64]) {
        let m = PaperModel::new(p);
        let eq = if p.c2.is_some() { "eq 60" } else { "eq 61" };
        let h: Vec<Complex64> = omega.iter().map(|&w| m.e_over_x3(w)).collect();
        let b = Bode::from_response(&h);
        let label = format!("paper's e/x₃ ({eq}, nominal)");
        self.e_mag.push(
            Series::dashed(
                label.clone(),
                SIGNAL_COLOR,
                finite_points(omega.iter().map(|&w| (w, db(m.e_over_x3(w)))).collect()),
            )
            .width(2),
        );
        self.e_phase.push(
            Series::dashed(
                label,
                SIGNAL_COLOR,
                finite_points(omega.iter().copied().zip(b.phase_deg).collect()),
            )
            .width(2),
        );
    }

    /// The four panels of controller `c`'s figure, two by two.
    fn grid(self, c: &ControllerBode) -> Figure {
        let panel =
            |title: String, y: &str, series| Panel::lines(title, W_LABEL, y, series).log_x();
        // An unstable loop has no steady-state response to a sinusoid.
        let unstable = match c.loops.iter().find(|l| !l.stable) {
            Some(l) if l.model == "plant" => " (true-plant loop UNSTABLE)",
            Some(_) => " (nominal loop UNSTABLE)",
            None => "",
        };
        Figure::grid(
            figure_name(c),
            format!(
                "{} ({}), channel {}: loop gain and disturbance response",
                c.name, c.kind, c.channel
            ),
            vec![
                panel(
                    "Loop gain L = −C·P (broken at the plant input): magnitude".into(),
                    "magnitude (dB)",
                    self.loop_mag,
                ),
                panel(
                    format!("Disturbance to error e/d: magnitude{unstable}"),
                    "magnitude (dB)",
                    self.e_mag,
                ),
                panel("Loop gain L: phase".into(), "phase (deg)", self.loop_phase),
                panel(
                    "Disturbance to error e/d: phase".into(),
                    "phase (deg)",
                    self.e_phase,
                ),
            ],
            2,
        )
    }
}

/// A frequency of a list that is not a finite number greater than zero.
#[derive(Debug, thiserror::Error)]
#[error("every frequency must be a finite number greater than zero, found {0}")]
pub struct BadFrequency(pub f64);

/// Checks that every frequency of `omega` is finite and greater than zero.
pub fn check_omega(omega: &[f64]) -> Result<(), BadFrequency> {
    match omega.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
        Some(&bad) => Err(BadFrequency(bad)),
        None => Ok(()),
    }
}

/// A number of the analysis that is not finite: `what` names the controller
/// and channel (or the scenario), `at` the frequency of a response's value
/// (empty for another).
#[derive(Debug, thiserror::Error)]
#[error(
    "the analysis of {what} is not finite: {value}{at} (a frequency in --omega, or a \
     gain, beyond what the analysis can evaluate)"
)]
pub struct NonFiniteAnalysis {
    what: String,
    value: crate::sim::finite::NonFinite,
    at: String,
}

/// The first number of the analysis that is not finite, as an error naming
/// the controller, the value and, for a response, its frequency.
pub fn check_finite(doc: &BodeDocument) -> Result<(), NonFiniteAnalysis> {
    let bad = |what: String, value: crate::sim::finite::NonFinite| {
        // A response's values are indexed by frequency: `…[j]` at the end.
        let at = value
            .path
            .rsplit_once('[')
            .and_then(|(_, j)| j.strip_suffix(']')?.parse::<usize>().ok())
            .and_then(|j| doc.omega.get(j))
            .map_or(String::new(), |w| format!(" at omega = {w:e} rad/s"));
        Err(NonFiniteAnalysis { what, value, at })
    };
    for c in &doc.controllers {
        if let Some(n) = crate::sim::finite::first_non_finite(c) {
            return bad(format!("'{}', channel {}", c.name, c.channel), n);
        }
    }
    match crate::sim::finite::first_non_finite(doc) {
        Some(n) => bad(format!("scenario {}", doc.scenario), n),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short() {
        assert_eq!(num(5.0), "5");
        assert_eq!(num(2.701511529340699), "2.70151");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(3375.0), "3375");
        assert_eq!(num(1e-7), "0.0000001");
    }
}
