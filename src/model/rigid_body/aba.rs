//! Forward dynamics by the articulated body algorithm (Featherstone 2008,
//! table 7.1): `q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q))` in O(n).

use super::spatial::{cross_force, cross_motion};
use super::{ArticulatedInertia, LengthError, RigidBodyModel, Workspace};

impl RigidBodyModel {
    /// The accelerations `q̈` for the joint torques `tau` into `ddq` (the
    /// passive torque is not included: subtract it from `tau` first).
    ///
    /// Outward: `v_i`, `c_i = v_i ×ₘ S_i q̇_i`, `I^A_i = I_i`,
    /// `p^A_i = v_i ×* I_i v_i`. Inward: `U_i = I^A_i S_i`, `D_i = S_iᵀ U_i`,
    /// `u_i = τ_i − S_iᵀ p^A_i`, `I^a = I^A_i − U_i U_iᵀ / D_i`,
    /// `p^a = p^A_i + I^a c_i + U_i u_i / D_i`, added to the parent through
    /// `X_iᵀ`. Outward: `a'_i = X_i a_λ + c_i`, `q̈_i = (u_i − U_iᵀ a'_i) / D_i`,
    /// `a_i = a'_i + S_i q̈_i` (the base accelerating at `−g`).
    pub fn aba(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        dq: &[f64],
        tau: &[f64],
        ddq: &mut [f64],
    ) -> Result<(), LengthError> {
        self.check(&[
            ("q", q.len()),
            ("dq", dq.len()),
            ("tau", tau.len()),
            ("ddq", ddq.len()),
        ])?;
        self.articulate_outward(ws, q, dq);
        self.articulate_inward(ws, tau);
        let base = self.base_acceleration();
        for (i, joint) in self.joints.iter().enumerate() {
            let a_parent = joint.parent.map_or(base, |p| ws.accelerations[p]);
            // `accelerations` holds c_i until here.
            let a = ws.transforms[i].motion(&a_parent) + ws.accelerations[i];
            let acc = (ws.u_scalars[i] - ws.u_vectors[i].dot(&a)) * ws.d_inverse[i];
            ddq[i] = acc;
            ws.accelerations[i] = a + joint.subspace() * acc;
        }
        Ok(())
    }

    /// The first pass: transforms, velocities, velocity-product
    /// accelerations `c_i` (into `accelerations`), and each body's own
    /// inertia and bias force (into `inertias`, `forces`).
    fn articulate_outward(&self, ws: &mut Workspace, q: &[f64], dq: &[f64]) {
        for (i, joint) in self.joints.iter().enumerate() {
            let x = joint.transform(q[i]);
            let vj = joint.subspace() * dq[i];
            let v_parent = joint
                .parent
                .map_or(Default::default(), |p| ws.velocities[p]);
            let v = x.motion(&v_parent) + vj;
            ws.transforms[i] = x;
            ws.velocities[i] = v;
            ws.accelerations[i] = cross_motion(&v, &vj);
            ws.inertias[i] = ArticulatedInertia::rigid(&joint.inertia);
            ws.forces[i] = cross_force(&v, &joint.inertia.apply(&v));
        }
    }

    /// The second pass: articulated inertias and bias forces, base-ward.
    fn articulate_inward(&self, ws: &mut Workspace, tau: &[f64]) {
        for i in (0..self.dof()).rev() {
            let joint = &self.joints[i];
            let u = joint.times_subspace(&ws.inertias[i]);
            let d_inv = 1.0 / joint.subspace_dot(&u);
            let u_i = tau[i] - joint.subspace_dot(&ws.forces[i]);
            ws.u_vectors[i] = u;
            ws.d_inverse[i] = d_inv;
            ws.u_scalars[i] = u_i;
            if let Some(p) = joint.parent {
                let u_scaled = u * d_inv;
                let ia = ws.inertias[i].minus_outer(&u, &u_scaled);
                let pa = ws.forces[i] + ia.times(&ws.accelerations[i]) + u_scaled * u_i;
                let x = ws.transforms[i];
                let back = x.inertia_back(&ia);
                ws.inertias[p].add(&back);
                ws.forces[p] += x.force_back(&pa);
            }
        }
    }
}
