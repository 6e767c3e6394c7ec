//! Inverse dynamics by the recursive Newton–Euler algorithm (Featherstone
//! 2008, table 5.1): `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`, without the passive
//! joint torque.

use super::spatial::{cross_force, cross_motion};
use super::{LengthError, RigidBodyModel, Workspace};

impl RigidBodyModel {
    /// The joint torques `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)` into `tau`.
    ///
    /// Outward: `v_i = X_i v_λ + S_i q̇_i`, `a_i = X_i a_λ + S_i q̈_i + v_i ×ₘ S_i q̇_i`
    /// (the base accelerating at `−g`), `f_i = I_i a_i + v_i ×* I_i v_i`;
    /// inward: `τ_i = S_iᵀ f_i`, `f_λ += X_iᵀ f_i`.
    pub fn rnea(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        tau: &mut [f64],
    ) -> Result<(), LengthError> {
        self.check(&[("dq", dq.len()), ("ddq", ddq.len())])?;
        self.newton_euler(ws, q, Some(dq), Some(ddq), tau)
    }

    /// The bias torques `C(q, q̇) q̇ + g(q)` into `out` (RNEA at `q̈ = 0`).
    pub fn bias(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        dq: &[f64],
        out: &mut [f64],
    ) -> Result<(), LengthError> {
        self.check(&[("dq", dq.len())])?;
        self.newton_euler(ws, q, Some(dq), None, out)
    }

    /// The gravity torques `g(q)` into `out` (RNEA at `q̇ = q̈ = 0`).
    pub fn gravity_torque(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        out: &mut [f64],
    ) -> Result<(), LengthError> {
        self.newton_euler(ws, q, None, None, out)
    }

    /// RNEA with `None` for a velocity or acceleration of zero.
    fn newton_euler(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        dq: Option<&[f64]>,
        ddq: Option<&[f64]>,
        tau: &mut [f64],
    ) -> Result<(), LengthError> {
        self.check(&[("q", q.len()), ("tau", tau.len())])?;
        let base = self.base_acceleration();
        for (i, joint) in self.joints.iter().enumerate() {
            let x = joint.transform(q[i]);
            let s = joint.subspace();
            let vj = s * dq.map_or(0.0, |v| v[i]);
            let (v_parent, a_parent) = match joint.parent {
                Some(p) => (ws.velocities[p], ws.accelerations[p]),
                None => (Default::default(), base),
            };
            let v = x.motion(&v_parent) + vj;
            let a = x.motion(&a_parent) + s * ddq.map_or(0.0, |a| a[i]) + cross_motion(&v, &vj);
            ws.forces[i] = joint.inertia.apply(&a) + cross_force(&v, &joint.inertia.apply(&v));
            ws.transforms[i] = x;
            ws.velocities[i] = v;
            ws.accelerations[i] = a;
        }
        for i in (0..self.dof()).rev() {
            let joint = &self.joints[i];
            let f = ws.forces[i];
            tau[i] = joint.subspace_dot(&f);
            if let Some(p) = joint.parent {
                let back = ws.transforms[i].force_back(&f);
                ws.forces[p] += back;
            }
        }
        Ok(())
    }
}
