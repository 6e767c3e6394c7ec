//! A robot of a URDF file (`kind = "urdf"`): one channel per movable joint,
//! its dynamics those of [`RigidBodyModel`] (the articulated body algorithm),
//!
//! `q̈ = M(q)⁻¹ (sat(u) + d − C(q, q̇) q̇ − g(q) − τ_p(q̇))`,
//!
//! with `sat(u)_i = clamp(u_i, −e_i, e_i)` the joint's `<limit effort>` (no
//! saturation without one), `d` a torque (or force) added at the joint, and
//! `τ_p = b q̇ + f_c sgn(q̇)` the `<dynamics damping friction>` term unless
//! `joint_dynamics = false`. The joints' `<limit velocity>` values are not
//! enforced: they are reported in the plant's dynamics description.
//!
//! ```toml
//! [plant]
//! kind = "urdf"
//! file = "../../robots/ur5.urdf"   # relative to the scenario file
//! gravity_m_s2 = [0.0, 0.0, -9.81] # the default
//! joint_dynamics = true            # the default
//! ```

use super::{
    Jacobian, JacobianDoc, JacobianEntry, Layout, Linearisation, PlantKind, Rest, ScaleTerms,
    MAX_CHANNELS, MAX_STATE,
};
use crate::analysis::metrics::Unit;
use crate::model::rigid_body::terms::RigidBodyTerms;
use crate::model::rigid_body::{RigidBodyModel, Workspace};
use crate::scenario::keys::{required, Cx, Fixed};
use crate::scenario::ScenarioError;
use nalgebra::{DMatrix, Vector3};
use serde::Deserialize;
use std::f64::consts::FRAC_PI_2;
use std::path::Path;
use toml::Spanned;

/// A URDF robot as a plant.
#[derive(Clone, Debug, PartialEq)]
pub struct Urdf {
    /// The rigid-body model.
    model: RigidBodyModel,
    /// `plant.file` as written.
    file: String,
    /// Whether the `<dynamics>` damping and friction act.
    joint_dynamics: bool,
    /// Each joint's effort limit `e_i` (`+∞` without one).
    effort: Vec<f64>,
}

/// The keys of a urdf `[plant]` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keys {
    kind: Spanned<String>,
    file: Option<Spanned<String>>,
    gravity_m_s2: Option<Spanned<Fixed<3>>>,
    joint_dynamics: Option<bool>,
    unit: Option<Spanned<String>>,
}

const WHAT: &str = "a urdf plant";

thread_local! {
    /// The scratch space of each thread's ABA calls, made once per thread:
    /// a [`Workspace`] is a few kilobytes, which made and zeroed at every
    /// evaluation of the plant took a tenth of a run's time. ABA writes
    /// every entry it reads for the model's joints before reading it, so
    /// what an earlier call (of any model) left there does not matter.
    static SCRATCH: std::cell::RefCell<Workspace> = std::cell::RefCell::new(Workspace::default());
}

impl Urdf {
    /// The rigid-body model.
    pub fn model(&self) -> &RigidBodyModel {
        &self.model
    }

    /// The joint torques after the effort limits, `sat(u)`.
    #[inline]
    fn saturate(&self, u: &[f64], d: &[f64], tau: &mut [f64]) {
        for (((t, &u), &d), &e) in tau.iter_mut().zip(u).zip(d).zip(&self.effort) {
            *t = u.clamp(-e, e) + d;
        }
    }

    /// The mass matrix `M(q)`.
    fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let n = self.model.dof();
        let mut m = vec![0.0; n * n];
        let mut ws = Workspace::default();
        // The lengths are the model's own: the call cannot fail.
        let _ = self.model.crba(&mut ws, q, &mut m);
        DMatrix::from_row_slice(n, n, &m)
    }

    /// The gravity torques `g(q)`.
    fn gravity(&self, q: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; self.model.dof()];
        let mut ws = Workspace::default();
        let _ = self.model.gravity_torque(&mut ws, q, &mut g);
        g
    }

    /// `∂g/∂q` at `q`, exact ([`RigidBodyModel::gravity_jacobian`]).
    fn gravity_stiffness(&self, q: &[f64]) -> DMatrix<f64> {
        let n = self.model.dof();
        let mut k = vec![0.0; n * n];
        // The lengths are the model's own: the call cannot fail.
        let _ = self.model.gravity_jacobian(q, &mut k);
        DMatrix::from_row_slice(n, n, &k)
    }

    /// The model of `plant.file` (relative to the scenario file) under
    /// `plant.gravity_m_s2`.
    fn load(keys: &Keys, cx: &Cx) -> Result<RigidBodyModel, ScenarioError> {
        let file = required(cx, &keys.file, keys.kind.span(), "plant.file", WHAT)?;
        let path = Path::new(cx.file)
            .parent()
            .unwrap_or(Path::new(""))
            .join(file.get_ref());
        let mut model = RigidBodyModel::from_urdf_file(&path)
            .map_err(|e| cx.err(file.span(), "plant.file", e.to_string()))?;
        let dof = model.dof();
        let layout = Layout {
            channels: dof,
            internal: 0,
        };
        if dof == 0 || dof > MAX_CHANNELS || layout.loop_len() > MAX_STATE {
            return Err(cx.err(
                file.span(),
                "plant.file",
                format!("the robot has {dof} movable joints: a plant needs 1 to {MAX_CHANNELS}"),
            ));
        }
        if let Some(g) = &keys.gravity_m_s2 {
            let [x, y, z] = g.get_ref().0;
            model.gravity = Vector3::new(x.0, y.0, z.0);
        }
        Ok(model)
    }
}

impl PlantKind for Urdf {
    const KIND: &'static str = "urdf";
    const WHAT: &'static str = WHAT;
    type Keys = Keys;

    /// The robot's `M(q)`, `C(q, q̇) q̇ + g(q)` and `g(q)` (without the
    /// `<dynamics>` damping and friction).
    fn rigid_body_terms(&self, q: &[f64], dq: &[f64]) -> Option<RigidBodyTerms> {
        let zeros = vec![0.0; q.len()];
        let mut terms = self.model.terms(q, dq, &zeros).ok()?;
        terms.acceleration.clear();
        Some(terms)
    }

    fn from_keys(keys: &Keys, cx: &Cx) -> Result<Self, ScenarioError> {
        let model = Urdf::load(keys, cx)?;
        let effort = model
            .joints
            .iter()
            .map(|j| j.limits.effort.unwrap_or(f64::INFINITY))
            .collect();
        Ok(Urdf {
            model,
            file: keys
                .file
                .as_ref()
                .map(|f| f.get_ref().clone())
                .unwrap_or_default(),
            joint_dynamics: keys.joint_dynamics.unwrap_or(true),
            effort,
        })
    }

    /// `plant.unit`: `rad` (the default) or `m` (a robot of linear axes).
    fn unit(keys: &Keys, cx: &Cx) -> Result<Unit, ScenarioError> {
        super::rad_or_m(&keys.unit, cx)
    }

    fn layout(&self) -> Layout {
        Layout {
            channels: self.model.dof(),
            internal: 0,
        }
    }

    /// The module's equation, by the articulated body algorithm; the
    /// buffers are on the stack (at most [`MAX_CHANNELS`] joints).
    #[inline]
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], d: &[f64], out: &mut [f64]) {
        let n = self.model.dof();
        let (q, dq) = (&x[..n], &x[n..2 * n]);
        let mut tau = [0.0; MAX_CHANNELS];
        let mut passive = [0.0; MAX_CHANNELS];
        self.saturate(u, d, &mut tau[..n]);
        if self.joint_dynamics {
            let _ = self.model.passive_torque(dq, &mut passive[..n]);
        }
        for (t, p) in tau.iter_mut().zip(&passive).take(n) {
            *t -= p;
        }
        // The lengths are the model's own: the call cannot fail.
        SCRATCH.with_borrow_mut(|ws| {
            let _ = self.model.aba(ws, q, dq, &tau[..n], &mut out[..n]);
        });
    }

    fn channel_name(&self, ch: usize) -> String {
        self.model
            .joints
            .get(ch)
            .map_or_else(|| format!("q{}", ch + 1), |j| j.name.clone())
    }

    fn state_names(&self) -> Vec<String> {
        let names = self.model.joint_names();
        let mut out = names.clone();
        out.extend(names.iter().map(|n| format!("d{n}")));
        out
    }

    /// `τ* = g(q*)`; `None` when a joint's effort limit cannot hold it.
    fn rest(&self, q: &[f64]) -> Option<Rest> {
        let g = self.gravity(q);
        let holds = g.iter().zip(&self.effort).all(|(g, e)| g.abs() <= *e);
        holds.then_some(Rest {
            input: g,
            internal: Vec::new(),
        })
    }

    /// At `q̇ = 0`: `∂q̈/∂q = −M⁻¹ ∂g/∂q` (exact, in closed form),
    /// `∂q̈/∂q̇ = −M⁻¹ B` (the viscous damping; the Coulomb term has no
    /// derivative at rest and is left out), `∂q̈/∂u = ∂q̈/∂d = M⁻¹`
    /// (inside the effort limits).
    fn linearisation(&self, q: &[f64], _rest: &Rest) -> Linearisation {
        let n = self.model.dof();
        let m_inv = self
            .mass_matrix(q)
            .try_inverse()
            .unwrap_or_else(|| DMatrix::from_element(n, n, f64::NAN));
        let kq = -(&m_inv * self.gravity_stiffness(q));
        let damping = DMatrix::from_fn(n, n, |i, j| {
            if i == j && self.joint_dynamics {
                self.model.joints[i].damping
            } else {
                0.0
            }
        });
        let kv = -(&m_inv * damping);
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        let mut b_u = DMatrix::zeros(2 * n, n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            for k in 0..n {
                a[(n + i, k)] = kq[(i, k)];
                a[(n + i, n + k)] = kv[(i, k)];
                b_u[(n + i, k)] = m_inv[(i, k)];
            }
        }
        Linearisation {
            a,
            b_d: b_u.clone(),
            b_u,
        }
    }

    /// From `M(q)` and `g(q)` at a few poses (every joint at 0, ±0.5, ±1,
    /// ±π/2 rad): the input gains `1/λ` over the extreme eigenvalues `λ` of
    /// `M`, the drift `max |g| / λ_min`, the rate `√(drift)` or the damping
    /// over `λ_min`.
    fn scale(&self) -> ScaleTerms {
        let n = self.model.dof();
        let (mut lo, mut hi, mut gravity) = (f64::INFINITY, 0.0_f64, 0.0_f64);
        for pose in [0.0, 0.5, -0.5, 1.0, -1.0, FRAC_PI_2, -FRAC_PI_2] {
            let q = vec![pose; n];
            let eig = self.mass_matrix(&q).symmetric_eigenvalues();
            lo = eig.iter().fold(lo, |m, v| m.min(*v));
            hi = eig.iter().fold(hi, |m, v| m.max(*v));
            gravity = self.gravity(&q).iter().fold(gravity, |m, v| m.max(v.abs()));
        }
        let lo = if lo > 0.0 && lo.is_finite() {
            lo
        } else {
            f64::MIN_POSITIVE
        };
        let damping = self
            .model
            .joints
            .iter()
            .fold(0.0_f64, |m, j| m.max(j.damping));
        ScaleTerms {
            rate: (gravity / lo).sqrt().max(damping / lo),
            drift: gravity / lo,
            gain_max: 1.0 / lo,
            gain_min: 1.0 / hi.max(lo),
            disturbance_gain: 1.0 / lo,
        }
    }

    fn disturbance_units(&self) -> (&'static str, &'static str) {
        (" N·m", " N·m/s")
    }

    /// The robot, its effort limits (applied to `u`) and velocity limits
    /// (reported only).
    fn dynamics_formula(&self, num: &dyn Fn(f64) -> String) -> String {
        let limits = |f: &dyn Fn(&crate::model::rigid_body::Joint) -> Option<f64>| {
            let v: Vec<String> = self
                .model
                .joints
                .iter()
                .map(|j| f(j).map_or_else(|| "none".into(), num))
                .collect();
            v.join(", ")
        };
        format!(
            "URDF robot `{}` ({}, {} joints: {}); effort limits applied to u: ({}); velocity \
             limits, not enforced: ({}); joint damping and friction {}",
            self.model.name,
            self.file,
            self.model.dof(),
            self.model.joint_names().join(", "),
            limits(&|j| j.limits.effort),
            limits(&|j| j.limits.velocity),
            if self.joint_dynamics { "on" } else { "off" },
        )
    }

    /// The Jacobian `A`, `Bu` at rest at `q*` ([`PlantKind::linearisation`]).
    fn jacobian_doc(&self, q: &[f64], at: &str, num: &dyn Fn(f64) -> String) -> JacobianDoc {
        let rest = self.rest(q).unwrap_or_else(|| Rest {
            input: self.gravity(q),
            internal: Vec::new(),
        });
        let lin = self.linearisation(q, &rest);
        let inputs: Vec<String> = rest.input.iter().map(|u| num(*u)).collect();
        JacobianDoc {
            label: format!(
                "true robot linearised at q = ({at}), q' = 0, τ = g(q) = ({})",
                inputs.join(", ")
            ),
            jacobian: Jacobian(vec![
                ("a", JacobianEntry::of_matrix(&lin.a)),
                ("b_u", JacobianEntry::of_matrix(&lin.b_u)),
            ]),
        }
    }
}
