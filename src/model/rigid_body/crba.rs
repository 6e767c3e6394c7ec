//! The joint-space mass matrix by the composite rigid body algorithm
//! (Featherstone 2008, table 6.2).

use super::{ArticulatedInertia, LengthError, RigidBodyModel, Workspace};

impl RigidBodyModel {
    /// The mass matrix `M(q)` (n×n, row-major) into `m`.
    ///
    /// Inward: `I^c_λ += X_iᵀ I^c_i X_i`; then `M_ii = S_iᵀ I^c_i S_i` and,
    /// walking to the base with `F = X_jᵀ F` from `F = I^c_i S_i`,
    /// `M_ij = M_ji = S_jᵀ F`.
    pub fn crba(&self, ws: &mut Workspace, q: &[f64], m: &mut [f64]) -> Result<(), LengthError> {
        let n = self.dof();
        self.check(&[("q", q.len())])?;
        if m.len() != n * n {
            return Err(LengthError {
                what: "the mass matrix",
                found: m.len(),
                expected: n * n,
            });
        }
        for (i, joint) in self.joints.iter().enumerate() {
            ws.transforms[i] = joint.transform(q[i]);
            ws.inertias[i] = ArticulatedInertia::rigid(&joint.inertia);
        }
        for i in (0..n).rev() {
            if let Some(p) = self.joints[i].parent {
                let back = ws.transforms[i].inertia_back(&ws.inertias[i]);
                ws.inertias[p].add(&back);
            }
        }
        for i in 0..n {
            let mut f = self.joints[i].times_subspace(&ws.inertias[i]);
            m[i * n + i] = self.joints[i].subspace_dot(&f);
            let mut j = i;
            while let Some(p) = self.joints[j].parent {
                f = ws.transforms[j].force_back(&f);
                j = p;
                let mij = self.joints[j].subspace_dot(&f);
                m[i * n + j] = mij;
                m[j * n + i] = mij;
            }
        }
        Ok(())
    }
}
