//! Scenario files (TOML): the plant, initial state, references, disturbances,
//! timing and the controllers to compare.
//!
//! Parsing is strict. Unknown keys, missing keys, wrong types, non-finite numbers
//! (`nan`, `inf`), integers that an `f64` cannot hold exactly (beyond ±2⁵³: such
//! a value is refused, never rounded), arrays of the wrong length, and
//! out-of-range values are refused with a [`ScenarioError`] naming the file, the
//! line and the full dotted key (`controller[1].channel[0].k`), on one line. The
//! format is documented in the README.
//!
//! # Units
//!
//! Keys carry their unit as a suffix where it has one: `_s` seconds, `_rad_s`
//! rad/s, `_rad` rad, `_kg` kilograms, `_m` metres, `_kg_m2` kg·m², `_m_s2` m/s².
//! The other keys:
//!
//! | key | unit |
//! | --- | --- |
//! | `initial.position`, reference `value`/`before`/`after`/`offset`/`amplitude`/`from`/`to` | rad (the channel's position) |
//! | `initial.velocity`, reference `slope` | rad/s |
//! | disturbance values, second-order plant | rad/s² (added to `x2'`) |
//! | disturbance values, two-link arm | N·m (added to the joint torque) |
//! | `plant.input_gain` (`b`), `controller.channel.b0` | (rad/s²) per unit of `u` |
//! | `plant.dynamics.gain` (`f = gain·x2·cos x1`), `velocity_gain` | 1/s |
//! | `plant.dynamics.position_gain` | 1/s² |
//! | `plant.viscous_friction` | N·m·s/rad |
//! | `controller.channel.observer_bandwidth` (`a`) | rad/s |
//! | `controller.channel.l` (`l1, l2, l3`) | `l1`: rad/s, `l2`: rad/s², `l3`: rad/s³ (for `eps_o` in rad) |
//! | `controller.channel.eps_o` (observer boundary layer) | rad |
//! | `controller.channel.k` (switching gain `K`) | rad/s² |
//! | `controller.channel.eps_c` (reaching-law boundary layer on `ŝ`) | rad/s |
//! | `controller.channel.c1`, `c2` | 1/s, 1/s² |
//! | `simulation.divergence_bound` | the states' own units (default: each state's own, from the scenario's scale: [`crate::sim::scale`]) |
//!
//! "rad" above is the channel's unit: `plant.unit = "m"` declares a
//! second-order channel a linear axis (positions in m, velocities in m/s, and
//! so on); its errors are then reported in m, not degrees. The two-link arm's
//! joints are rad.

pub mod build;
mod controller;
mod document;
pub(crate) use document::GeneratedError;
mod effects;
mod error;
mod input;
pub mod keys;
mod locate;
mod signal;
mod simulation;
pub(crate) mod table;

pub use crate::model::controller::{AdrcParams, ChannelParams, PidParams, SlidingModeParams};
pub use controller::{ControllerSpec, ObserverStart};
pub use error::{clip, clip_quoted, ScenarioError, ECHO_CHARS};
pub use input::{read_input, MAX_INPUT_BYTES};
pub use simulation::{Mode, DEFAULT_ATOL, DEFAULT_RTOL, MAX_DURATION_S, MAX_STEPS, MIN_RTOL};

use crate::analysis::metrics::Unit;
use crate::model::effects::Effects;
use crate::model::plant::Plant;
use crate::model::signal::Signal;
use crate::solve::Method;
use controller::RawController;
use effects::RawEffects;
use input::bare_carriage_return;
use keys::{per_channel, Cx, Num};
use locate::parse_error;
use serde::Deserialize;
use signal::RawSignal;
use simulation::{discretise, RawSimulation};
use std::path::Path;
use table::KindOnly;
use toml::Spanned;

/// A validated scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Short name (used in reports and JSON).
    pub name: String,
    /// One-line description.
    pub description: String,
    /// The plant.
    pub plant: Plant,
    /// Initial positions, one per channel.
    pub initial_position: Vec<f64>,
    /// Initial velocities, one per channel.
    pub initial_velocity: Vec<f64>,
    /// References, one per channel.
    pub references: Vec<Signal>,
    /// Disturbances, one per channel (zero when not given).
    pub disturbances: Vec<Signal>,
    /// Duration `T` (s).
    pub duration: f64,
    /// Integration step (s).
    pub step: f64,
    /// Output sample spacing (s), a whole number of steps.
    pub output_step: f64,
    /// Controller mode.
    pub mode: Mode,
    /// Integrator of continuous mode.
    pub integrator: Method,
    /// One bound for every state (`simulation.divergence_bound`): a state
    /// whose magnitude exceeds it stops the run as diverged. `None` (the
    /// default) bounds each state by the scenario's own scale instead
    /// ([`crate::sim::scale`]).
    pub divergence_bound: Option<f64>,
    /// The unit of each channel's position (`plant.unit`: rad by default, `m`
    /// for a linear second-order axis; the arm's joints are rad).
    pub units: Vec<Unit>,
    /// Controllers to compare, run one after the other on the same plant.
    pub controllers: Vec<ControllerSpec>,
    /// Effects between controller and plant (noise, quantisation, limits,
    /// delay), the same for every controller.
    pub effects: Effects,
}

impl Scenario {
    /// Number of integration steps, `T / dt`.
    pub fn steps(&self) -> usize {
        (self.duration / self.step).round() as usize
    }
    /// Integration steps per output sample.
    pub fn steps_per_output(&self) -> usize {
        (self.output_step / self.step).round() as usize
    }
    /// Integration steps per control period.
    pub fn steps_per_control(&self, period: f64) -> usize {
        (period / self.step).round() as usize
    }
    /// Number of output samples, `T / output_step + 1`.
    pub fn output_samples(&self) -> usize {
        self.steps() / self.steps_per_output() + 1
    }

    /// Reads and validates a scenario file (at most [`MAX_INPUT_BYTES`]).
    pub fn from_file(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = read_input(path)?;
        Scenario::from_toml(&text, &path.display().to_string())
    }

    /// Parses and validates scenario text; `file` names it in errors.
    ///
    /// The text is parsed once: the document pass and the tables read again
    /// with their kinds' keys deserialize the same parsed document
    /// (`toml_edit`'s, which the `toml` text deserializer wraps: the same
    /// messages and spans).
    pub fn from_toml(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        bare_carriage_return(text, file)?;
        let no_path = || serde_path_to_error::Track::new().path();
        let parsed = toml_edit::ImDocument::parse(text).map_err(|e| {
            let e = serde_path_to_error::Error::new(no_path(), toml_edit::de::Error::from(e));
            parse_error(text, file, e)
        })?;
        let de = toml_edit::de::Deserializer::from(parsed.clone());
        let raw: RawScenario =
            serde_path_to_error::deserialize(de).map_err(|e| parse_error(text, file, e))?;
        let cx = Cx {
            text,
            file,
            doc: None,
            parsed: Some(&parsed),
        };
        raw.validate(&cx)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Spanned<String>,
    #[serde(default)]
    description: String,
    simulation: RawSimulation,
    plant: KindOnly,
    initial: Option<RawInitial>,
    reference: Spanned<Vec<Spanned<RawSignal>>>,
    disturbance: Option<Spanned<Vec<Spanned<RawSignal>>>>,
    controller: Spanned<Vec<RawController>>,
    effects: Option<RawEffects>,
    /// `[tune]`, read by `esosmc tune` ([`crate::studies::tables`]).
    #[serde(rename = "tune")]
    _tune: Option<serde::de::IgnoredAny>,
    /// `[uncertainty]`, read by `esosmc montecarlo` ([`crate::studies::tables`]).
    #[serde(rename = "uncertainty")]
    _uncertainty: Option<serde::de::IgnoredAny>,
}

/// Reads `T` from scenario text (a struct naming the tables it reads; the
/// others are ignored), with the errors of [`Scenario::from_toml`]:
/// `FILE:LINE: key `KEY`: message`.
pub fn parse_tables<T: serde::de::DeserializeOwned>(
    text: &str,
    file: &str,
) -> Result<T, ScenarioError> {
    bare_carriage_return(text, file)?;
    let de = toml::Deserializer::new(text);
    serde_path_to_error::deserialize(de).map_err(|e| parse_error(text, file, e))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInitial {
    position: Spanned<Vec<Num>>,
    velocity: Spanned<Vec<Num>>,
}

impl RawScenario {
    /// Validates the document, table by table, in the order of the file's
    /// usual layout: the first error found is the one reported.
    fn validate(&self, cx: &Cx) -> Result<Scenario, ScenarioError> {
        let name = self.name.get_ref().trim().to_string();
        if name.is_empty() {
            return Err(cx.err(self.name.span(), "name", "must not be empty"));
        }
        let (plant, unit) = Plant::from_scenario(&self.plant.0, cx)?;
        let n = plant.channels();
        let units = vec![unit; n];
        let timing = self.simulation.validate(cx)?;
        let mode = timing.mode;
        let (initial_position, initial_velocity) = self.initial(cx, n)?;
        let references = signals(cx, &self.reference, "reference", n)?;
        let disturbances = match &self.disturbance {
            None => vec![Signal::zero(); n],
            Some(d) => signals(cx, d, "disturbance", n)?,
        };
        let controllers = controller::validate_all(cx, &self.controller, n)?;
        let effects = match &self.effects {
            None => Effects::default(),
            Some(e) => e.validate(cx, n, mode, units.first().copied())?,
        };
        let controllers = match mode {
            Mode::Continuous => controllers,
            Mode::Sampled {
                period,
                discretisation,
            } => discretise(cx, controllers, period, discretisation, &self.simulation)?,
        };
        Ok(Scenario {
            name,
            description: self.description.clone(),
            plant,
            initial_position,
            initial_velocity,
            references,
            disturbances,
            duration: timing.grid.0,
            step: timing.grid.1,
            output_step: timing.grid.2,
            mode,
            integrator: timing.integrator,
            divergence_bound: timing.divergence_bound,
            effects,
            units,
            controllers,
        })
    }

    /// `(initial.position, initial.velocity)`, `n` values each (zero when the
    /// table is absent).
    fn initial(&self, cx: &Cx, n: usize) -> Result<(Vec<f64>, Vec<f64>), ScenarioError> {
        let Some(init) = &self.initial else {
            return Ok((vec![0.0; n], vec![0.0; n]));
        };
        Ok((
            per_channel(cx, &init.position, "initial.position", n)?,
            per_channel(cx, &init.velocity, "initial.velocity", n)?,
        ))
    }
}

/// The signals of `[[key]]`, exactly one per channel.
fn signals(
    cx: &Cx,
    list: &Spanned<Vec<Spanned<RawSignal>>>,
    key: &str,
    n: usize,
) -> Result<Vec<Signal>, ScenarioError> {
    if list.get_ref().len() != n {
        let span = list.get_ref().get(n).map_or(list.span(), |s| s.span());
        return Err(cx.err(
            span,
            key,
            format!(
                "the plant has {n} channel(s) but {} [[{key}]] table(s) are given",
                list.get_ref().len()
            ),
        ));
    }
    list.get_ref()
        .iter()
        .enumerate()
        .map(|(i, s)| s.get_ref().validate(cx, s.span(), &format!("{key}[{i}]")))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_display_on_one_line() {
        for text in ["[simulation", "name = \"x\nfoo", "a = [1,\n2,\n", "\u{0}"] {
            let e = Scenario::from_toml(text, "t.toml").expect_err("bad text");
            let shown = e.to_string();
            assert!(!shown.contains('\n'), "{shown}");
            assert!(shown.starts_with("t.toml:"), "{shown}");
            assert!(e.line.is_some(), "{shown}");
        }
    }
}
