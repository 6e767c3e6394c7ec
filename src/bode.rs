//! The frequency analysis of a scenario's controllers (`esosmc bode`): the
//! paper's transfer functions beside the exact linearisation, per controller and
//! channel, with poles and the frequency where the two controllers' e/x3 curves
//! meet.

use crate::analysis::{
    crossover, exact_linearisation, logspace, Bode, LinearPlant, LoopParams, PaperModel, StateSpace,
};
use crate::plant::Plant;
use crate::scenario::Scenario;
use num_complex::Complex64;
use serde::Serialize;
use std::collections::BTreeMap;

/// The default frequency grid: 200 points from 0.01 to 1000 rad/s.
pub fn default_omega() -> Vec<f64> {
    logspace(1e-2, 1e3, 200)
}

/// A state-space model as plain nested lists.
#[derive(Clone, Debug, Serialize)]
pub struct StateSpaceDoc {
    /// State names.
    pub states: Vec<&'static str>,
    /// `A`, row-major.
    pub a: Vec<Vec<f64>>,
    /// `B` (input `d`).
    pub b: Vec<f64>,
    /// `C` (output `e`).
    pub c: Vec<f64>,
}

impl From<&StateSpace> for StateSpaceDoc {
    fn from(ss: &StateSpace) -> Self {
        StateSpaceDoc {
            states: ss.states.clone(),
            a: ss
                .a
                .row_iter()
                .map(|r| r.iter().copied().collect())
                .collect(),
            b: ss.b.iter().copied().collect(),
            c: ss.c.iter().copied().collect(),
        }
    }
}

/// The analysis of one controller on one channel.
#[derive(Clone, Debug, Serialize)]
pub struct ControllerBode {
    /// Controller name.
    pub name: String,
    /// Kind (`eso-smc`, `eso-pidsmc`).
    pub kind: &'static str,
    /// Channel name.
    pub channel: String,
    /// The loop parameters used.
    pub params: LoopParams,
    /// Closed-loop poles of the exact linearisation, `[re, im]`.
    pub poles: Vec<[f64; 2]>,
    /// The exact linearisation (nominal plant `x2' = b0 u + d`).
    pub state_space: StateSpaceDoc,
    /// Responses by name: `paper_e_over_x3` (eq 60/61), `paper_s_over_x3`
    /// (eq 53), `x3hat_over_x3` (A31), `exact_e_over_d` (the implemented loop
    /// on the nominal plant) and, for a second-order plant,
    /// `exact_e_over_d_plant` (the loop on the plant linearised at the origin,
    /// with its true `b` and `∂f/∂x`).
    pub responses: BTreeMap<&'static str, Bode>,
}

/// The whole analysis document (`esosmc bode --json`).
#[derive(Clone, Debug, Serialize)]
pub struct BodeDocument {
    /// Scenario name.
    pub scenario: String,
    /// Angular frequencies (rad/s).
    pub omega: Vec<f64>,
    /// One entry per controller and channel.
    pub controllers: Vec<ControllerBode>,
    /// Per channel: where the first two controllers' curves meet (rad/s), by
    /// response (`paper_e_over_x3`, `exact_e_over_d`), searched over 1e-3 to
    /// 1e3 rad/s. The paper calls the band below it LF and above it MF/HF.
    pub crossover: Vec<BTreeMap<&'static str, Option<f64>>>,
}

fn plant_linearisation(plant: &Plant, b0: f64) -> Option<LinearPlant> {
    match plant {
        Plant::SecondOrder(p) => {
            let (f1, f2) = p.dynamics.jacobian(0.0, 0.0);
            let _ = b0;
            Some(LinearPlant {
                b: p.input_gain,
                f1,
                f2,
            })
        }
        Plant::TwoLinkArm(_) => None,
    }
}

/// Analyses every controller and channel of `scenario` on the grid `omega`.
pub fn analyse(scenario: &Scenario, omega: &[f64]) -> BodeDocument {
    let mut controllers = Vec::new();
    let channels = scenario.plant.channels();
    for spec in &scenario.controllers {
        // The analysis is of the ESO-based sliding-mode laws; others are skipped.
        for (ch, params) in spec.params.iter().enumerate() {
            let Some(params) = params.sliding_mode() else {
                continue;
            };
            let p = LoopParams::from_channel(params);
            let ss = exact_linearisation(&p, &LinearPlant::nominal(p.b0));
            let paper = PaperModel::new(p);
            let sample = |f: &dyn Fn(f64) -> Complex64| {
                Bode::from_response(&omega.iter().map(|&w| f(w)).collect::<Vec<_>>())
            };
            let mut responses = BTreeMap::new();
            responses.insert("paper_e_over_x3", sample(&|w| paper.e_over_x3(w)));
            responses.insert("paper_s_over_x3", sample(&|w| paper.s_over_x3(w)));
            responses.insert("x3hat_over_x3", sample(&|w| paper.x3hat_over_x3(w)));
            responses.insert("exact_e_over_d", sample(&|w| ss.response(w)));
            if let Some(lp) = plant_linearisation(&scenario.plant, p.b0) {
                let ssp = exact_linearisation(&p, &lp);
                responses.insert("exact_e_over_d_plant", sample(&|w| ssp.response(w)));
            }
            controllers.push(ControllerBode {
                name: spec.name.clone(),
                kind: spec.kind.as_str(),
                channel: scenario.plant.channel_name(ch),
                params: p,
                poles: ss.poles().iter().map(|z| [z.re, z.im]).collect(),
                state_space: (&ss).into(),
                responses,
            });
        }
    }
    let crossover = (0..channels)
        .map(|ch| {
            let mut m = BTreeMap::new();
            let pair: Vec<&ControllerBode> = controllers
                .iter()
                .filter(|c| c.channel == scenario.plant.channel_name(ch))
                .take(2)
                .collect();
            if let [a, b] = pair[..] {
                let (pa, pb) = (PaperModel::new(a.params), PaperModel::new(b.params));
                m.insert(
                    "paper_e_over_x3",
                    crossover(
                        |w| pa.e_over_x3(w).norm(),
                        |w| pb.e_over_x3(w).norm(),
                        1e-3,
                        1e3,
                    ),
                );
                let nominal = |p: &LoopParams| exact_linearisation(p, &LinearPlant::nominal(p.b0));
                let (sa, sb) = (nominal(&a.params), nominal(&b.params));
                m.insert(
                    "exact_e_over_d",
                    crossover(
                        |w| sa.response(w).norm(),
                        |w| sb.response(w).norm(),
                        1e-3,
                        1e3,
                    ),
                );
            }
            m
        })
        .collect();
    BodeDocument {
        scenario: scenario.name.clone(),
        omega: omega.to_vec(),
        controllers,
        crossover,
    }
}

/// The analysis as CSV: `omega`, then per controller, channel and response
/// `<controller>.<channel>.<response>.mag` and `.phase_deg`.
pub fn to_csv(doc: &BodeDocument) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["omega".to_string()];
    for c in &doc.controllers {
        for name in c.responses.keys() {
            let prefix = format!("{}.{}.{name}", crate::output::slug(&c.name), c.channel);
            header.push(format!("{prefix}.mag"));
            header.push(format!("{prefix}.phase_deg"));
        }
    }
    let _ = w.write_record(&header);
    for (i, wv) in doc.omega.iter().enumerate() {
        let mut row = vec![wv.to_string()];
        for c in &doc.controllers {
            for b in c.responses.values() {
                row.push(b.mag[i].to_string());
                row.push(b.phase_deg[i].to_string());
            }
        }
        let _ = w.write_record(&row);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}
