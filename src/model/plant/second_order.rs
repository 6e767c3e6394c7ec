//! The paper's channel (eq 1) with `Δf = 0`: `x1' = x2`,
//! `x2' = b u + f(x1, x2) + d`, and its `[plant]` keys
//! (`kind = "second-order"`, `input_gain`, `dynamics`, `unit`).

use super::{
    Jacobian, JacobianDoc, JacobianEntry, Layout, Linearisation, PlantKind, Rest, ScaleTerms,
};
use crate::analysis::metrics::Unit;
use crate::scenario::keys::{required, unknown_kind, Cx, SNum};
use crate::scenario::ScenarioError;
use serde::Deserialize;
use toml::Spanned;

/// The known-but-unmodelled dynamics `f(x1, x2)` of the second-order channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dynamics {
    /// `f = 0`.
    None,
    /// `f = gain · x2 · cos(x1)`; the paper's cases 1-4 use `gain = 5` (as printed).
    VelocityCos {
        /// The gain (1/s).
        gain: f64,
    },
    /// `f = position_gain · x1 + velocity_gain · x2`.
    Linear {
        /// Coefficient of `x1` (1/s²).
        position_gain: f64,
        /// Coefficient of `x2` (1/s).
        velocity_gain: f64,
    },
}

impl Dynamics {
    /// `f(x1, x2)`.
    #[inline(always)]
    pub fn eval(&self, x1: f64, x2: f64) -> f64 {
        match *self {
            Dynamics::None => 0.0,
            Dynamics::VelocityCos { gain } => gain * x2 * x1.cos(),
            Dynamics::Linear {
                position_gain,
                velocity_gain,
            } => position_gain * x1 + velocity_gain * x2,
        }
    }

    /// The Jacobian `(∂f/∂x1, ∂f/∂x2)` at `(x1, x2)`.
    pub fn jacobian(&self, x1: f64, x2: f64) -> (f64, f64) {
        match *self {
            Dynamics::None => (0.0, 0.0),
            Dynamics::VelocityCos { gain } => (-gain * x2 * x1.sin(), gain * x1.cos()),
            Dynamics::Linear {
                position_gain,
                velocity_gain,
            } => (position_gain, velocity_gain),
        }
    }

    /// The fastest rate of `f` (1/s): `|gain|`, or `max(√|position_gain|,
    /// |velocity_gain|)`.
    fn rate(&self) -> f64 {
        match *self {
            Dynamics::None => 0.0,
            Dynamics::VelocityCos { gain } => gain.abs(),
            Dynamics::Linear {
                position_gain,
                velocity_gain,
            } => 0.0_f64
                .max(position_gain.abs().sqrt())
                .max(velocity_gain.abs()),
        }
    }
}

/// The paper's channel (eq 1) with `Δf = 0`: `x1' = x2`,
/// `x2' = b u + f(x1, x2) + d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrder {
    /// The true input gain `b`.
    pub input_gain: f64,
    /// `f(x1, x2)`.
    pub dynamics: Dynamics,
}

/// The keys of a second-order `[plant]` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keys {
    kind: Spanned<String>,
    input_gain: Option<SNum>,
    dynamics: Option<RawDynamics>,
    unit: Option<Spanned<String>>,
}

/// The keys of `plant.dynamics`, every kind's (each kind's own checked by
/// [`RawDynamics::validate`]).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDynamics {
    kind: Spanned<String>,
    gain: Option<SNum>,
    position_gain: Option<SNum>,
    velocity_gain: Option<SNum>,
}

const WHAT: &str = "a second-order plant";

impl PlantKind for SecondOrder {
    const KIND: &'static str = "second-order";
    const WHAT: &'static str = WHAT;
    type Keys = Keys;

    fn from_keys(keys: &Keys, cx: &Cx) -> Result<Self, ScenarioError> {
        let b = required(
            cx,
            &keys.input_gain,
            keys.kind.span(),
            "plant.input_gain",
            WHAT,
        )?;
        if b.get_ref().0 == 0.0 {
            return Err(cx.err(b.span(), "plant.input_gain", "must not be zero"));
        }
        let dynamics = match &keys.dynamics {
            None => Dynamics::None,
            Some(d) => d.validate(cx)?,
        };
        Ok(SecondOrder {
            input_gain: b.get_ref().0,
            dynamics,
        })
    }

    /// `plant.unit`: `rad` (the default) or `m` (a linear axis).
    fn unit(keys: &Keys, cx: &Cx) -> Result<Unit, ScenarioError> {
        match keys.unit.as_ref().map(|u| (u.get_ref().as_str(), u.span())) {
            None | Some(("rad", _)) => Ok(Unit::Rad),
            Some(("m", _)) => Ok(Unit::M),
            Some((other, span)) => Err(cx.err(
                span,
                "plant.unit",
                format!("expected `rad` (an angle) or `m` (a linear axis), found `{other}`"),
            )),
        }
    }

    fn layout(&self) -> Layout {
        Layout {
            channels: 1,
            internal: 0,
        }
    }

    #[inline(always)]
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], d: &[f64], out: &mut [f64]) {
        out[0] = self.input_gain * u[0] + self.dynamics.eval(x[0], x[1]) + d[0];
    }

    fn channel_name(&self, _ch: usize) -> String {
        "x".to_string()
    }

    fn state_names(&self) -> Vec<String> {
        vec!["x1".into(), "x2".into()]
    }

    /// `u* = -f(q*, 0) / b` (zero when `f(q*, 0) = 0`).
    fn rest(&self, q: &[f64]) -> Option<Rest> {
        let f = self.dynamics.eval(q[0], 0.0);
        let u = if f == 0.0 {
            0.0
        } else if self.input_gain == 0.0 {
            return None;
        } else {
            -f / self.input_gain
        };
        Some(Rest {
            input: vec![u],
            internal: Vec::new(),
        })
    }

    /// `x2' ≈ f1 x1 + f2 x2 + b u + d` with `(f1, f2)` the Jacobian of `f`.
    fn linearisation(&self, q: &[f64], _rest: &Rest) -> Linearisation {
        let (f1, f2) = self.dynamics.jacobian(q[0], 0.0);
        Linearisation::second_order([[f1]], [[f2]], [[self.input_gain]], [[1.0]])
    }

    fn scale(&self) -> ScaleTerms {
        let b = self.input_gain.abs();
        ScaleTerms {
            rate: self.dynamics.rate(),
            drift: 0.0,
            gain_max: b,
            gain_min: b,
            disturbance_gain: 1.0,
        }
    }

    fn disturbance_units(&self) -> (&'static str, &'static str) {
        ("", " per second")
    }

    /// `b` and the Jacobian `(∂f/∂x1, ∂f/∂x2)` at `x1 = q*`, `x2 = 0`.
    fn jacobian_doc(&self, q: &[f64], at: &str, num: &dyn Fn(f64) -> String) -> JacobianDoc {
        let (f1, f2) = self.dynamics.jacobian(q[0], 0.0);
        JacobianDoc {
            label: format!(
                "true plant linearised at x1 = {at}, x2 = 0: b = {}, ∂f/∂x1 = {}, ∂f/∂x2 = {}",
                num(self.input_gain),
                num(f1),
                num(f2)
            ),
            jacobian: Jacobian(vec![
                ("input_gain", JacobianEntry::Number(self.input_gain)),
                ("df_dx1", JacobianEntry::Number(f1)),
                ("df_dx2", JacobianEntry::Number(f2)),
            ]),
        }
    }

    fn dynamics_formula(&self, num: &dyn Fn(f64) -> String) -> String {
        match self.dynamics {
            Dynamics::VelocityCos { gain } => format!("f = {} x₂ cos(x₁)", num(gain)),
            Dynamics::None => "f = 0".into(),
            Dynamics::Linear {
                position_gain,
                velocity_gain,
            } => format!("f = {} x₁ + {} x₂", num(position_gain), num(velocity_gain)),
        }
    }
}

impl RawDynamics {
    /// The dynamics of its kind; a key the kind does not take is refused.
    fn validate(&self, cx: &Cx) -> Result<Dynamics, ScenarioError> {
        let table = self.kind.span();
        let kind = self.kind.get_ref().as_str();
        let what = format!("{kind} dynamics");
        let allowed: &[&str] = match kind {
            "none" => &[],
            "velocity-cos" => &["gain"],
            "linear" => &["position_gain", "velocity_gain"],
            _ => {
                return Err(unknown_kind(
                    cx,
                    &self.kind,
                    "plant.dynamics.kind",
                    &["none", "velocity-cos", "linear"],
                ))
            }
        };
        // Every key the kind does not take is refused, in declaration order.
        let given = [
            ("gain", &self.gain),
            ("position_gain", &self.position_gain),
            ("velocity_gain", &self.velocity_gain),
        ];
        for (name, v) in given {
            if let (false, Some(s)) = (allowed.contains(&name), v) {
                return Err(cx.err(
                    s.span(),
                    format!("plant.dynamics.{name}"),
                    format!("not a parameter of {what}"),
                ));
            }
        }
        let num = |v: &Option<SNum>, key: &str| -> Result<f64, ScenarioError> {
            Ok(required(cx, v, table.clone(), key, &what)?.get_ref().0)
        };
        Ok(match kind {
            "velocity-cos" => Dynamics::VelocityCos {
                gain: num(&self.gain, "plant.dynamics.gain")?,
            },
            "linear" => Dynamics::Linear {
                position_gain: num(&self.position_gain, "plant.dynamics.position_gain")?,
                velocity_gain: num(&self.velocity_gain, "plant.dynamics.velocity_gain")?,
            },
            _ => Dynamics::None,
        })
    }
}
