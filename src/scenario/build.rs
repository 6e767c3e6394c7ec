//! Scenarios built in code rather than read from a file: the probes that
//! simulate one loop under a chosen input.

use super::{ControllerSpec, Integrator, Mode, Scenario};
use crate::analysis::metrics::Unit;
use crate::model::effects::Effects;
use crate::model::plant::Plant;
use crate::model::signal::Signal;

/// A one-controller probe: what [`Scenario::probe`] needs beyond its plant and
/// controller.
#[derive(Clone, Debug, PartialEq)]
pub struct ProbeTiming {
    /// The integration step, also the output step (s).
    pub step: f64,
    /// Number of steps; the run lasts `steps · step`.
    pub steps: usize,
}

impl Scenario {
    /// A scenario of `plant` (at rest at the origin, every position in rad)
    /// driven by one controller, with `references` and `disturbances` one per
    /// channel, integrated by fixed-step RK4 in continuous mode, an output
    /// sample at every step, no hardware effects and no divergence bound (the
    /// probe decides what its result means).
    pub fn probe(
        name: &str,
        plant: Plant,
        controller: ControllerSpec,
        references: Vec<Signal>,
        disturbances: Vec<Signal>,
        timing: ProbeTiming,
    ) -> Scenario {
        let n = plant.channels();
        Scenario {
            name: name.to_string(),
            description: String::new(),
            plant,
            initial_position: vec![0.0; n],
            initial_velocity: vec![0.0; n],
            references,
            disturbances,
            duration: timing.steps as f64 * timing.step,
            step: timing.step,
            output_step: timing.step,
            mode: Mode::Continuous,
            integrator: Integrator::Rk4,
            divergence_bound: Some(f64::MAX),
            units: vec![Unit::Rad; n],
            controllers: vec![controller],
            effects: Effects::default(),
        }
    }
}
