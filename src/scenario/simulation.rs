//! The `[simulation]` table: duration, steps, controller mode and integrator.

use super::controller::ControllerSpec;
use super::error::ScenarioError;
use super::keys::{forbidden, required, Cx, SNum};
use crate::model::controller::Discretisation;
use crate::solve::{Method, Tolerances};
use serde::Deserialize;
use toml::Spanned;

/// The longest simulated duration accepted (s): a day of simulated time.
pub const MAX_DURATION_S: f64 = 86_400.0;
/// The most integration steps accepted in one run.
pub const MAX_STEPS: u64 = 10_000_000_000;

/// How the controller runs against the plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// Controller states integrated with the plant (the paper's Simulink model).
    Continuous,
    /// Controller `update` every `period` s with zero-order hold.
    Sampled {
        /// Sample period `Ts` (s), a whole number of integration steps.
        period: f64,
        /// How the observers are stepped.
        discretisation: Discretisation,
    },
}

/// Default relative tolerance of the adaptive integrators (`dopri5`, `dop853`, `rodas4`, `auto`).
pub const DEFAULT_RTOL: f64 = 1e-6;
/// Default absolute tolerance of the adaptive integrators (`dopri5`, `dop853`, `rodas4`, `auto`).
pub const DEFAULT_ATOL: f64 = 1e-9;
/// The smallest relative tolerance accepted (a few units of round-off).
pub const MIN_RTOL: f64 = 1e-14;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSimulation {
    duration_s: SNum,
    step_s: SNum,
    output_step_s: SNum,
    mode: Option<Spanned<String>>,
    sample_period_s: Option<SNum>,
    discretisation: Option<Spanned<String>>,
    divergence_bound: Option<SNum>,
    integrator: Option<Spanned<String>>,
    rtol: Option<SNum>,
    atol: Option<SNum>,
}

/// The validated `[simulation]` table.
pub(crate) struct Timing {
    /// `(duration_s, step_s, output_step_s)`.
    pub grid: (f64, f64, f64),
    /// The controller mode.
    pub mode: Mode,
    /// The integrator of continuous mode.
    pub integrator: Method,
    /// `divergence_bound`, when given.
    pub divergence_bound: Option<f64>,
}

/// Whether `a` is a whole multiple (at least once) of `b`, to 1e-9 relative.
fn whole(a: f64, b: f64) -> bool {
    let q = a / b;
    (q - q.round()).abs() <= 1e-9 * q.max(1.0) && q.round() >= 1.0
}

impl RawSimulation {
    /// Validates the table: the grid first, then the mode, the divergence
    /// bound and the integrator.
    pub(crate) fn validate(&self, cx: &Cx) -> Result<Timing, ScenarioError> {
        let (duration, step, output_step) = self.grid(cx)?;
        let mode = self.mode(cx, step)?;
        let divergence_bound = match &self.divergence_bound {
            None => None,
            Some(b) => Some(cx.positive(b, "simulation.divergence_bound")?),
        };
        let integrator = self.integrator(cx, mode)?;
        Ok(Timing {
            grid: (duration, step, output_step),
            mode,
            integrator,
            divergence_bound,
        })
    }

    /// `(duration_s, step_s, output_step_s)`: positive, within the limits,
    /// each a whole multiple of the next.
    fn grid(&self, cx: &Cx) -> Result<(f64, f64, f64), ScenarioError> {
        let duration = cx.positive(&self.duration_s, "simulation.duration_s")?;
        if duration > MAX_DURATION_S {
            return Err(cx.err(
                self.duration_s.span(),
                "simulation.duration_s",
                format!("{duration} s is more than the {MAX_DURATION_S} s accepted"),
            ));
        }
        let step = cx.positive(&self.step_s, "simulation.step_s")?;
        let output_step = cx.positive(&self.output_step_s, "simulation.output_step_s")?;
        let steps = duration / step;
        if steps > MAX_STEPS as f64 {
            return Err(cx.err(
                self.step_s.span(),
                "simulation.step_s",
                format!(
                    "{steps:.3e} steps (duration_s / step_s) is more than the {MAX_STEPS} accepted"
                ),
            ));
        }
        if !whole(output_step, step) {
            return Err(cx.err(
                self.output_step_s.span(),
                "simulation.output_step_s",
                format!("must be a whole multiple of step_s = {step}, found {output_step}"),
            ));
        }
        if !whole(duration, output_step) {
            return Err(cx.err(
                self.duration_s.span(),
                "simulation.duration_s",
                format!(
                    "must be a whole multiple of output_step_s = {output_step}, found {duration}"
                ),
            ));
        }
        Ok((duration, step, output_step))
    }

    /// `mode` with its sampled-mode keys (`sample_period_s`, `discretisation`).
    fn mode(&self, cx: &Cx, step: f64) -> Result<Mode, ScenarioError> {
        match self.mode.as_ref().map(|m| m.get_ref().as_str()) {
            None | Some("continuous") => {
                forbidden(
                    cx,
                    &self.sample_period_s,
                    "simulation.sample_period_s",
                    "continuous mode",
                )?;
                if let Some(d) = &self.discretisation {
                    return Err(cx.err(
                        d.span(),
                        "simulation.discretisation",
                        "only used in sampled mode (mode = \"sampled\")",
                    ));
                }
                Ok(Mode::Continuous)
            }
            Some("sampled") => {
                let span = self.mode.as_ref().map_or(0..0, |m| m.span());
                let p = required(
                    cx,
                    &self.sample_period_s,
                    span,
                    "simulation.sample_period_s",
                    "sampled mode",
                )?;
                let period = cx.positive(p, "simulation.sample_period_s")?;
                if !whole(period, step) {
                    return Err(cx.err(
                        p.span(),
                        "simulation.sample_period_s",
                        format!("must be a whole multiple of step_s = {step}, found {period}"),
                    ));
                }
                Ok(Mode::Sampled {
                    period,
                    discretisation: self.discretisation(cx)?,
                })
            }
            Some(_) => {
                let m = self.mode.as_ref().map_or(0..0, |m| m.span());
                Err(cx.err(m, "simulation.mode", "expected `continuous` or `sampled`"))
            }
        }
    }

    /// `discretisation` of sampled mode (forward Euler by default).
    fn discretisation(&self, cx: &Cx) -> Result<Discretisation, ScenarioError> {
        let Some(d) = self.discretisation.as_ref() else {
            return Ok(Discretisation::ForwardEuler);
        };
        match d.get_ref().as_str() {
            "forward-euler" => Ok(Discretisation::ForwardEuler),
            "zoh" => Ok(Discretisation::ZeroOrderHold),
            _ => Err(cx.err(
                d.span(),
                "simulation.discretisation",
                "expected `forward-euler` or `zoh`",
            )),
        }
    }

    /// `integrator` with its tolerances (adaptive methods, continuous mode only).
    fn integrator(&self, cx: &Cx, mode: Mode) -> Result<Method, ScenarioError> {
        let (name, span) = self
            .integrator
            .as_ref()
            .map_or(("rk4", 0..0), |i| (i.get_ref().as_str(), i.span()));
        let unknown = || {
            cx.err(
                span.clone(),
                "simulation.integrator",
                format!("expected {}", Method::choices()),
            )
        };
        // Which method, before its tolerances are read (then the method with them).
        let default_tol = Tolerances {
            rtol: DEFAULT_RTOL,
            atol: DEFAULT_ATOL,
        };
        let method = Method::named(name, default_tol).ok_or_else(unknown)?;
        if method.tolerances().is_none() {
            let what = format!("integrator {name}");
            forbidden(cx, &self.rtol, "simulation.rtol", &what)?;
            forbidden(cx, &self.atol, "simulation.atol", &what)?;
            return Ok(method);
        }
        if mode != Mode::Continuous {
            return Err(cx.err(
                span,
                "simulation.integrator",
                format!(
                    "{name} integrates continuous mode only (sampled mode steps \
                     the plant with RK4 between samples)"
                ),
            ));
        }
        Method::named(name, self.tolerances(cx)?).ok_or_else(unknown)
    }

    /// `rtol` (in [`MIN_RTOL`], 1)) and `atol` (positive), with their defaults.
    fn tolerances(&self, cx: &Cx) -> Result<Tolerances, ScenarioError> {
        let rtol = match &self.rtol {
            None => DEFAULT_RTOL,
            Some(r) => {
                let v = cx.positive(r, "simulation.rtol")?;
                if !(MIN_RTOL..1.0).contains(&v) {
                    return Err(cx.err(
                        r.span(),
                        "simulation.rtol",
                        format!("must lie in [{MIN_RTOL:e}, 1), found {v}"),
                    ));
                }
                v
            }
        };
        let atol = match &self.atol {
            None => DEFAULT_ATOL,
            Some(a) => cx.positive(a, "simulation.atol")?,
        };
        Ok(Tolerances { rtol, atol })
    }
}

/// The controllers' laws for sampled mode at period `ts`.
pub(crate) fn discretise(
    cx: &Cx,
    controllers: Vec<ControllerSpec>,
    ts: f64,
    d: Discretisation,
    sim: &RawSimulation,
) -> Result<Vec<ControllerSpec>, ScenarioError> {
    let span = sim.sample_period_s.as_ref().map_or(0..0, |s| s.span());
    controllers
        .into_iter()
        .map(|mut c| {
            for law in c.channels.iter_mut() {
                *law = law
                    .discretised(d, ts)
                    .map_err(|e| cx.config(e, span.clone(), "simulation"))?;
            }
            Ok(c)
        })
        .collect()
}
