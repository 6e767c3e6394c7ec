//! The planar two-link revolute arm in a vertical plane (section 3.2,
//! docs/model.md §6), its `[plant]` keys (`kind = "two-link-arm"`,
//! `masses_kg`, `lengths_m`, `com_m`, `inertias_kg_m2`, `gravity_m_s2`,
//! `viscous_friction`, `unit`) and its linearisation.

use super::{
    Jacobian, JacobianDoc, JacobianEntry, Layout, Linearisation, PlantKind, Rest, ScaleTerms,
};
use crate::analysis::metrics::Unit;
use crate::model::rigid_body::terms::RigidBodyTerms;
use crate::scenario::keys::{required, Cx, Fixed, SNum};
use crate::scenario::ScenarioError;
use serde::Deserialize;
use std::ops::Range;
use toml::Spanned;

/// Parameters of the planar two-link revolute arm in a vertical plane
/// (docs/model.md §6). Lengths in m, masses in kg, inertias in kg·m².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLinkArm {
    /// Link masses `m1, m2`.
    pub mass: [f64; 2],
    /// Link lengths `L1, L2`.
    pub length: [f64; 2],
    /// Distance of each centre of mass from its joint, `lc1, lc2`.
    pub com: [f64; 2],
    /// Inertia of each link about its centre of mass, `I1, I2`.
    pub inertia: [f64; 2],
    /// Gravitational acceleration `g` (m/s²).
    pub gravity: f64,
    /// Viscous friction per joint (N·m·s/rad): torque `-b_i q̇_i`.
    pub viscous_friction: [f64; 2],
}

impl TwoLinkArm {
    /// The paper's arm as docs/scenarios.md §3 fixes it: m = (2, 1.5) kg, L = (0.5,
    /// 0.4) m, uniform rods (lc = L/2, I = m L²/12), g = 9.81, no friction.
    pub fn paper() -> Self {
        let mass = [2.0, 1.5];
        let length = [0.5, 0.4];
        TwoLinkArm {
            mass,
            length,
            com: [length[0] / 2.0, length[1] / 2.0],
            inertia: [
                mass[0] * length[0] * length[0] / 12.0,
                mass[1] * length[1] * length[1] / 12.0,
            ],
            gravity: 9.81,
            viscous_friction: [0.0, 0.0],
        }
    }

    /// The inertia matrix `M(q)` as `[M11, M12, M22]` (symmetric).
    pub fn mass_matrix(&self, q: [f64; 2]) -> [f64; 3] {
        let [m1, m2] = self.mass;
        let [l1, _] = self.length;
        let [lc1, lc2] = self.com;
        let [i1, i2] = self.inertia;
        let c2 = q[1].cos();
        let m11 = m1 * lc1 * lc1 + i1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i2;
        let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let m22 = m2 * lc2 * lc2 + i2;
        [m11, m12, m22]
    }

    /// The Coriolis and centrifugal torques `C(q, q̇) q̇`.
    pub fn coriolis(&self, q: [f64; 2], dq: [f64; 2]) -> [f64; 2] {
        let h = -self.mass[1] * self.length[0] * self.com[1] * q[1].sin();
        [
            h * dq[1] * dq[0] + h * (dq[0] + dq[1]) * dq[1],
            -h * dq[0] * dq[0],
        ]
    }

    /// The gravity torques `G(q)`.
    pub fn gravity_torque(&self, q: [f64; 2]) -> [f64; 2] {
        let [m1, m2] = self.mass;
        let g = self.gravity;
        let c12 = (q[0] + q[1]).cos();
        [
            (m1 * self.com[0] + m2 * self.length[0]) * g * q[0].cos() + m2 * self.com[1] * g * c12,
            m2 * self.com[1] * g * c12,
        ]
    }

    /// Joint accelerations `q̈ = M⁻¹ (τ - C q̇ - G - B q̇)`, by the closed-form
    /// inverse of the symmetric 2×2 matrix `M`.
    pub fn acceleration(&self, q: [f64; 2], dq: [f64; 2], tau: [f64; 2]) -> [f64; 2] {
        let [m11, m12, m22] = self.mass_matrix(q);
        let c = self.coriolis(q, dq);
        let g = self.gravity_torque(q);
        let rhs0 = tau[0] - c[0] - g[0] - self.viscous_friction[0] * dq[0];
        let rhs1 = tau[1] - c[1] - g[1] - self.viscous_friction[1] * dq[1];
        let det = m11 * m22 - m12 * m12;
        [
            (m22 * rhs0 - m12 * rhs1) / det,
            (m11 * rhs1 - m12 * rhs0) / det,
        ]
    }

    /// Total mechanical energy `½ q̇ᵀ M q̇ + P(q)` with
    /// `P = m1 g lc1 sin q1 + m2 g (L1 sin q1 + lc2 sin(q1 + q2))`.
    pub fn energy(&self, q: [f64; 2], dq: [f64; 2]) -> f64 {
        let [m11, m12, m22] = self.mass_matrix(q);
        let kinetic = 0.5 * (m11 * dq[0] * dq[0] + 2.0 * m12 * dq[0] * dq[1] + m22 * dq[1] * dq[1]);
        let [m1, m2] = self.mass;
        let g = self.gravity;
        let potential = m1 * g * self.com[0] * q[0].sin()
            + m2 * g * (self.length[0] * q[0].sin() + self.com[1] * (q[0] + q[1]).sin());
        kinetic + potential
    }

    /// Bounds on the arm's inertia matrix over every configuration: `(λ_lo,
    /// λ_hi)` with every eigenvalue of `M(q)` in `[λ_lo, λ_hi]`. With `M11 = A +
    /// 2Bc`, `M12 = D + Bc`, `M22 = D` (`c = cos q2`): `tr M ≤ A + D + 2|B|`,
    /// `det M = AD - D² - B²c² ≥ AD - D² - B²`, and `λ_min ≥ det / tr`.
    pub fn inertia_bounds(&self) -> (f64, f64) {
        let arm = self;
        let [m1, m2] = arm.mass;
        let [l1, _] = arm.length;
        let [lc1, lc2] = arm.com;
        let [i1, i2] = arm.inertia;
        let a = m1 * lc1 * lc1 + i1 + m2 * (l1 * l1 + lc2 * lc2) + i2;
        let b = (m2 * l1 * lc2).abs();
        let d = m2 * lc2 * lc2 + i2;
        let trace = a + d + 2.0 * b;
        let det = a * d - d * d - b * b;
        let lo = det / trace;
        // A singular arm (no inertia at all on a link) has no lower bound: its
        // accelerations are unbounded and only the finiteness check applies.
        let lo = if lo > 0.0 && lo.is_finite() {
            lo
        } else {
            f64::MIN_POSITIVE
        };
        (lo, trace)
    }
}

/// The keys of a two-link-arm `[plant]` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keys {
    kind: Spanned<String>,
    masses_kg: Option<Spanned<Fixed<2>>>,
    lengths_m: Option<Spanned<Fixed<2>>>,
    com_m: Option<Spanned<Fixed<2>>>,
    inertias_kg_m2: Option<Spanned<Fixed<2>>>,
    gravity_m_s2: Option<SNum>,
    viscous_friction: Option<Spanned<Fixed<2>>>,
    unit: Option<Spanned<String>>,
}

const WHAT: &str = "a two-link-arm plant";

/// A required pair of a table at `table`, both values greater than zero
/// (`strict`) or not negative.
fn pair(
    cx: &Cx,
    v: &Option<Spanned<Fixed<2>>>,
    table: Range<usize>,
    key: &str,
    strict: bool,
) -> Result<[f64; 2], ScenarioError> {
    let s = required(cx, v, table, key, WHAT)?;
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
}

impl PlantKind for TwoLinkArm {
    const KIND: &'static str = "two-link-arm";
    const WHAT: &'static str = WHAT;
    type Keys = Keys;

    /// Eq 45's `M(q)`, `C(q, q̇) q̇ + g(q)` and `g(q)` (without the viscous
    /// friction).
    fn rigid_body_terms(&self, q: &[f64], dq: &[f64]) -> Option<RigidBodyTerms> {
        let (&[q1, q2], &[dq1, dq2]) = (q, dq) else {
            return None;
        };
        let [m11, m12, m22] = self.mass_matrix([q1, q2]);
        let c = self.coriolis([q1, q2], [dq1, dq2]);
        let g = self.gravity_torque([q1, q2]);
        Some(RigidBodyTerms {
            mass_matrix: vec![vec![m11, m12], vec![m12, m22]],
            bias: vec![c[0] + g[0], c[1] + g[1]],
            gravity: g.to_vec(),
            acceleration: Vec::new(),
        })
    }

    fn from_keys(keys: &Keys, cx: &Cx) -> Result<Self, ScenarioError> {
        let table = keys.kind.span();
        let g = required(
            cx,
            &keys.gravity_m_s2,
            table.clone(),
            "plant.gravity_m_s2",
            WHAT,
        )?;
        let pair = |v: &Option<Spanned<Fixed<2>>>, key: &str, strict: bool| {
            pair(cx, v, table.clone(), key, strict)
        };
        Ok(TwoLinkArm {
            mass: pair(&keys.masses_kg, "plant.masses_kg", true)?,
            length: pair(&keys.lengths_m, "plant.lengths_m", true)?,
            com: pair(&keys.com_m, "plant.com_m", false)?,
            inertia: pair(&keys.inertias_kg_m2, "plant.inertias_kg_m2", false)?,
            gravity: cx.non_negative(g, "plant.gravity_m_s2")?,
            viscous_friction: match &keys.viscous_friction {
                None => [0.0, 0.0],
                Some(_) => pair(&keys.viscous_friction, "plant.viscous_friction", false)?,
            },
        })
    }

    /// `plant.unit`: the joints are revolute, so `rad` (the default) only.
    fn unit(keys: &Keys, cx: &Cx) -> Result<Unit, ScenarioError> {
        match keys.unit.as_ref().map(|u| (u.get_ref().as_str(), u.span())) {
            None | Some(("rad", _)) => Ok(Unit::Rad),
            Some(("m", span)) => Err(cx.err(
                span,
                "plant.unit",
                "the two-link arm's joints are revolute: their unit is `rad`",
            )),
            Some((other, span)) => Err(cx.err(
                span,
                "plant.unit",
                format!("expected `rad` (an angle) or `m` (a linear axis), found `{other}`"),
            )),
        }
    }

    /// `q̈ = M⁻¹ (u + d - C q̇ - G - B q̇)`: the disturbance is a torque added
    /// to the joint's input torque.
    fn layout(&self) -> Layout {
        Layout {
            channels: 2,
            internal: 0,
        }
    }

    #[inline(always)]
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], d: &[f64], out: &mut [f64]) {
        let a =
            TwoLinkArm::acceleration(self, [x[0], x[1]], [x[2], x[3]], [u[0] + d[0], u[1] + d[1]]);
        out[..2].copy_from_slice(&a);
    }

    fn channel_name(&self, ch: usize) -> String {
        format!("q{}", ch + 1)
    }

    fn state_names(&self) -> Vec<String> {
        ["q1", "q2", "dq1", "dq2"].map(String::from).to_vec()
    }

    /// `τ* = G(q*)`.
    fn rest(&self, q: &[f64]) -> Option<Rest> {
        Some(Rest {
            input: self.gravity_torque([q[0], q[1]]).to_vec(),
            internal: Vec::new(),
        })
    }

    /// [`ArmJacobian`] at `q*`: `kq`, `kv`, and `M(q*)⁻¹` for both the input
    /// and the disturbance (both torques).
    fn linearisation(&self, q: &[f64], _rest: &Rest) -> Linearisation {
        let j = ArmJacobian::at(self, [q[0], q[1]]);
        Linearisation::second_order(j.kq, j.kv, j.m_inv, j.m_inv)
    }

    /// `M(q*)⁻¹`, `∂G/∂q`, and the Jacobian `Kq = -M⁻¹ ∂G/∂q`, `Kv = -M⁻¹ B`.
    fn jacobian_doc(&self, q: &[f64], at: &str, num: &dyn Fn(f64) -> String) -> JacobianDoc {
        let j = ArmJacobian::at(self, [q[0], q[1]]);
        let matrix = |m: &[[f64; 2]; 2]| {
            format!(
                "[[{}, {}], [{}, {}]]",
                num(m[0][0]),
                num(m[0][1]),
                num(m[1][0]),
                num(m[1][1])
            )
        };
        JacobianDoc {
            label: format!(
                "true arm linearised at q = ({at}), q' = 0, τ = G(q): M⁻¹ = {}, ∂G/∂q = {}",
                matrix(&j.m_inv),
                matrix(&j.gravity_stiffness)
            ),
            jacobian: Jacobian(vec![
                ("m_inv", JacobianEntry::matrix2(j.m_inv)),
                (
                    "gravity_stiffness",
                    JacobianEntry::matrix2(j.gravity_stiffness),
                ),
                ("dqdd_dq", JacobianEntry::matrix2(j.kq)),
                ("dqdd_ddq", JacobianEntry::matrix2(j.kv)),
            ]),
        }
    }

    /// From the bounds of `M(q)` ([`TwoLinkArm::inertia_bounds`]): gravity
    /// and friction over the smallest inertia, and the input gains `1/λ`.
    fn scale(&self) -> ScaleTerms {
        let (lo, hi) = self.inertia_bounds();
        let [m1, m2] = self.mass;
        let gravity = self.gravity * (m1 * self.com[0] + m2 * self.length[0] + m2 * self.com[1]);
        let friction = self.viscous_friction[0].max(self.viscous_friction[1]);
        ScaleTerms {
            rate: 0.0_f64.max((gravity / lo).sqrt()).max(friction / lo),
            drift: gravity / lo,
            gain_max: 1.0 / lo,
            gain_min: 1.0 / hi,
            disturbance_gain: 1.0 / lo,
        }
    }

    fn disturbance_units(&self) -> (&'static str, &'static str) {
        (" N·m", " N·m/s")
    }

    fn dynamics_formula(&self, _num: &dyn Fn(f64) -> String) -> String {
        "the arm's dynamics".into()
    }
}

/// The analytic Jacobian of the arm's accelerations at an equilibrium
/// `(q*, q̇ = 0, τ* = G(q*))`: `q̈ ≈ Kq q + Kv q̇ + Minv τ` (deviations).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmJacobian {
    /// `M(q*)⁻¹`.
    pub m_inv: [[f64; 2]; 2],
    /// `∂G/∂q` at `q*`.
    pub gravity_stiffness: [[f64; 2]; 2],
    /// `∂q̈/∂q = -M⁻¹ ∂G/∂q`.
    pub kq: [[f64; 2]; 2],
    /// `∂q̈/∂q̇ = -M⁻¹ B` (viscous friction).
    pub kv: [[f64; 2]; 2],
}

fn mul2(a: [[f64; 2]; 2], b: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let mut out = [[0.0; 2]; 2];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[i][0] * b[0][j] + a[i][1] * b[1][j];
        }
    }
    out
}

impl ArmJacobian {
    /// The Jacobian of `arm` at configuration `q` (module documentation).
    pub fn at(arm: &TwoLinkArm, q: [f64; 2]) -> Self {
        let [m11, m12, m22] = arm.mass_matrix(q);
        let det = m11 * m22 - m12 * m12;
        let m_inv = [[m22 / det, -m12 / det], [-m12 / det, m11 / det]];
        let [m1, m2] = arm.mass;
        let g = arm.gravity;
        let s12 = m2 * arm.com[1] * g * (q[0] + q[1]).sin();
        let s1 = (m1 * arm.com[0] + m2 * arm.length[0]) * g * q[0].sin();
        let gravity_stiffness = [[-s1 - s12, -s12], [-s12, -s12]];
        let neg = |m: [[f64; 2]; 2]| m.map(|r| r.map(|v| -v));
        let friction = [
            [arm.viscous_friction[0], 0.0],
            [0.0, arm.viscous_friction[1]],
        ];
        ArmJacobian {
            m_inv,
            gravity_stiffness,
            kq: neg(mul2(m_inv, gravity_stiffness)),
            kv: neg(mul2(m_inv, friction)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mass_matrix_is_symmetric_positive_definite() {
        let arm = TwoLinkArm::paper();
        for k in 0..=360 {
            let q2 = (k as f64).to_radians();
            let [m11, m12, m22] = arm.mass_matrix([0.3, q2]);
            // Sylvester's criterion for the symmetric 2x2 matrix.
            assert!(m11 > 0.0 && m22 > 0.0);
            assert!(m11 * m22 - m12 * m12 > 0.0, "q2 = {q2}");
        }
    }

    #[test]
    fn gravity_is_the_gradient_of_the_potential() {
        let arm = TwoLinkArm::paper();
        let q = [0.4, -1.1];
        let h = 1e-6;
        let p = |q: [f64; 2]| arm.energy(q, [0.0, 0.0]);
        let g = arm.gravity_torque(q);
        let d1 = (p([q[0] + h, q[1]]) - p([q[0] - h, q[1]])) / (2.0 * h);
        let d2 = (p([q[0], q[1] + h]) - p([q[0], q[1] - h])) / (2.0 * h);
        assert!((d1 - g[0]).abs() < 1e-8 && (d2 - g[1]).abs() < 1e-8);
    }
}
