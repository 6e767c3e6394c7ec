//! The `[plant]` table.

use super::error::ScenarioError;
use super::keys::{forbidden, required, unknown_kind, Cx, Fixed, SNum};
use crate::analysis::metrics::Unit;
use crate::model::plant::{Dynamics, Plant, SecondOrder, TwoLinkArm};
use serde::Deserialize;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPlant {
    kind: Spanned<String>,
    // second-order
    input_gain: Option<SNum>,
    dynamics: Option<RawDynamics>,
    // either (the arm: rad only)
    unit: Option<Spanned<String>>,
    // two-link-arm
    masses_kg: Option<Spanned<Fixed<2>>>,
    lengths_m: Option<Spanned<Fixed<2>>>,
    com_m: Option<Spanned<Fixed<2>>>,
    inertias_kg_m2: Option<Spanned<Fixed<2>>>,
    gravity_m_s2: Option<SNum>,
    viscous_friction: Option<Spanned<Fixed<2>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDynamics {
    kind: Spanned<String>,
    gain: Option<SNum>,
    position_gain: Option<SNum>,
    velocity_gain: Option<SNum>,
}

impl RawPlant {
    /// `plant.unit`: `rad` (the default) or, for a second-order plant, `m`.
    pub(crate) fn unit(&self, cx: &Cx) -> Result<Unit, ScenarioError> {
        let Some(u) = &self.unit else {
            return Ok(Unit::Rad);
        };
        let arm = self.kind.get_ref() == "two-link-arm";
        match u.get_ref().as_str() {
            "rad" => Ok(Unit::Rad),
            "m" if !arm => Ok(Unit::M),
            "m" => Err(cx.err(
                u.span(),
                "plant.unit",
                "the two-link arm's joints are revolute: their unit is `rad`",
            )),
            other => Err(cx.err(
                u.span(),
                "plant.unit",
                format!("expected `rad` (an angle) or `m` (a linear axis), found `{other}`"),
            )),
        }
    }

    pub(crate) fn validate(&self, cx: &Cx) -> Result<Plant, ScenarioError> {
        let table = self.kind.span();
        match self.kind.get_ref().as_str() {
            "second-order" => {
                let what = "a second-order plant";
                forbidden(cx, &self.masses_kg, "plant.masses_kg", what)?;
                forbidden(cx, &self.lengths_m, "plant.lengths_m", what)?;
                forbidden(cx, &self.com_m, "plant.com_m", what)?;
                forbidden(cx, &self.inertias_kg_m2, "plant.inertias_kg_m2", what)?;
                forbidden(cx, &self.gravity_m_s2, "plant.gravity_m_s2", what)?;
                forbidden(cx, &self.viscous_friction, "plant.viscous_friction", what)?;
                let b = required(
                    cx,
                    &self.input_gain,
                    table.clone(),
                    "plant.input_gain",
                    what,
                )?;
                if b.get_ref().0 == 0.0 {
                    return Err(cx.err(b.span(), "plant.input_gain", "must not be zero"));
                }
                let dynamics = match &self.dynamics {
                    None => Dynamics::None,
                    Some(d) => d.validate(cx)?,
                };
                Ok(Plant::SecondOrder(SecondOrder {
                    input_gain: b.get_ref().0,
                    dynamics,
                }))
            }
            "two-link-arm" => {
                let what = "a two-link-arm plant";
                forbidden(cx, &self.input_gain, "plant.input_gain", what)?;
                if self.dynamics.is_some() {
                    return Err(cx.err(
                        table,
                        "plant.dynamics",
                        format!("not a parameter of {what}"),
                    ));
                }
                let pair = |v: &Option<Spanned<Fixed<2>>>,
                            key: &str,
                            strict: bool|
                 -> Result<[f64; 2], ScenarioError> {
                    let s = required(cx, v, table.clone(), key, what)?;
                    let [a, b] = s.get_ref().0;
                    let ok = |x: f64| if strict { x > 0.0 } else { x >= 0.0 };
                    if ok(a.0) && ok(b.0) {
                        Ok([a.0, b.0])
                    } else {
                        let rel = if strict {
                            "greater than zero"
                        } else {
                            "not negative"
                        };
                        Err(cx.err(s.span(), key, format!("both values must be {rel}")))
                    }
                };
                let g = required(
                    cx,
                    &self.gravity_m_s2,
                    table.clone(),
                    "plant.gravity_m_s2",
                    what,
                )?;
                Ok(Plant::TwoLinkArm(TwoLinkArm {
                    mass: pair(&self.masses_kg, "plant.masses_kg", true)?,
                    length: pair(&self.lengths_m, "plant.lengths_m", true)?,
                    com: pair(&self.com_m, "plant.com_m", false)?,
                    inertia: pair(&self.inertias_kg_m2, "plant.inertias_kg_m2", false)?,
                    gravity: cx.non_negative(g, "plant.gravity_m_s2")?,
                    viscous_friction: match &self.viscous_friction {
                        None => [0.0, 0.0],
                        Some(_) => pair(&self.viscous_friction, "plant.viscous_friction", false)?,
                    },
                }))
            }
            _ => Err(unknown_kind(
                cx,
                &self.kind,
                "plant.kind",
                &["second-order", "two-link-arm"],
            )),
        }
    }
}

impl RawDynamics {
    pub(crate) fn validate(&self, cx: &Cx) -> Result<Dynamics, ScenarioError> {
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
            if !allowed.contains(&name) {
                forbidden(cx, v, &format!("plant.dynamics.{name}"), &what)?;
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
