//! The exact Jacobian of the gravity torques, `∂g/∂q`, in closed form for a
//! fixed-base tree, from the joints' axes and the first moments of mass of
//! their subtrees (no differencing).
//!
//! With the potential energy `V(q) = −Σ_k m_k γ·c_k` (`γ` the gravity, `c_k`
//! body `k`'s centre of mass, all in the base frame), `g = ∂V/∂q`:
//! `g_i = −γ·(a_i × s_i)` for a revolute (or continuous) joint `i` of world
//! axis `a_i` through the point `p_i`, with `s_i = Σ_{k ∈ sub(i)} m_k (c_k −
//! p_i)` the first moment of its subtree about `p_i`, and `g_i = −M_i γ·a_i`
//! for a prismatic joint (`M_i` the subtree's mass). A joint `j` moves the
//! bodies of its subtree, `∂c/∂q_j = a_j × (c − p_j)` (revolute) or `a_j`
//! (prismatic), and turns the axes in it, `∂a/∂q_j = a_j × a` (revolute).
//! Hence, for a revolute joint `i`,
//!
//! - `j` in `sub(i)` (`i` itself too): `∂g_i/∂q_j = −γ·(a_i × (a_j × s_j))`
//!   (revolute `j`), `−M_j γ·(a_i × a_j)` (prismatic `j`);
//! - `j` an ancestor of `i`: `−γ·(a_j × (a_i × s_i))` (revolute `j`), `0`
//!   (prismatic `j`: a translation turns nothing);
//!
//! for a prismatic joint `i`, `−M_i γ·(a_j × a_i)` for a revolute ancestor `j`
//! and `0` else; and `0` for joints on different branches. The matrix is the
//! Hessian of `V`, symmetric.

use super::{LengthError, RigidBodyModel, MAX_JOINTS};
use nalgebra::{Matrix3, Vector3};

/// Each joint's world axis and point, and its subtree's mass and first
/// moment about that point, at one `q`.
struct Subtrees {
    axis: [Vector3<f64>; MAX_JOINTS],
    /// `s_i = Σ_{k ∈ sub(i)} m_k (c_k − p_i)`.
    moment: [Vector3<f64>; MAX_JOINTS],
    /// `M_i = Σ_{k ∈ sub(i)} m_k`.
    mass: [f64; MAX_JOINTS],
}

impl RigidBodyModel {
    /// `∂g/∂q` at `q` into `out`, by rows (`out[i n + j] = ∂g_i/∂q_j`, `n × n`
    /// entries): exact, from the closed form of the module.
    pub fn gravity_jacobian(&self, q: &[f64], out: &mut [f64]) -> Result<(), LengthError> {
        self.check(&[("q", q.len())])?;
        let n = self.dof();
        if out.len() != n * n {
            return Err(LengthError {
                what: "the output (n × n)",
                found: out.len(),
                expected: n,
            });
        }
        let sub = self.subtrees(q);
        let gamma = self.gravity;
        for i in 0..n {
            for j in 0..n {
                out[i * n + j] = self.gravity_entry(&sub, &gamma, i, j);
            }
        }
        Ok(())
    }

    /// `∂g_i/∂q_j` from the subtrees' axes and moments.
    fn gravity_entry(&self, sub: &Subtrees, gamma: &Vector3<f64>, i: usize, j: usize) -> f64 {
        let revolute = |k: usize| self.joints[k].kind != super::JointKind::Prismatic;
        let (ai, aj) = (&sub.axis[i], &sub.axis[j]);
        if self.is_ancestor_or_self(i, j) {
            // j in sub(i).
            match (revolute(i), revolute(j)) {
                (true, true) => -gamma.dot(&ai.cross(&aj.cross(&sub.moment[j]))),
                (true, false) => -sub.mass[j] * gamma.dot(&ai.cross(aj)),
                // A translation's torque `−M_i γ·a_i` changes with no joint below it.
                (false, _) => 0.0,
            }
        } else if self.is_ancestor_or_self(j, i) {
            // j a strict ancestor of i.
            match (revolute(i), revolute(j)) {
                (true, true) => -gamma.dot(&aj.cross(&ai.cross(&sub.moment[i]))),
                (false, true) => -sub.mass[i] * gamma.dot(&aj.cross(ai)),
                (_, false) => 0.0,
            }
        } else {
            0.0
        }
    }

    /// True when joint `a` is joint `b` or one of its ancestors.
    fn is_ancestor_or_self(&self, a: usize, b: usize) -> bool {
        let mut k = Some(b);
        while let Some(i) = k {
            if i == a {
                return true;
            }
            k = self.joints[i].parent;
        }
        false
    }

    /// The bodies' poses in the base frame at `q` (outward), then each
    /// subtree's mass and first moment (inward).
    fn subtrees(&self, q: &[f64]) -> Subtrees {
        let n = self.dof();
        let mut rot = [Matrix3::identity(); MAX_JOINTS];
        let mut origin = [Vector3::zeros(); MAX_JOINTS];
        let mut out = Subtrees {
            axis: [Vector3::zeros(); MAX_JOINTS],
            moment: [Vector3::zeros(); MAX_JOINTS],
            mass: [0.0; MAX_JOINTS],
        };
        // Σ m_k c_k over each subtree, in the base frame.
        let mut first = [Vector3::zeros(); MAX_JOINTS];
        for (i, joint) in self.joints.iter().enumerate() {
            let x = joint.transform(q[i]);
            let (r_parent, o_parent) = match joint.parent {
                Some(p) => (rot[p], origin[p]),
                None => (Matrix3::identity(), Vector3::zeros()),
            };
            // `x.rot` takes the parent's coordinates into the body's, and the
            // body's origin is `x.pos` in the parent's coordinates.
            rot[i] = r_parent * x.rot.transpose();
            origin[i] = o_parent + r_parent * x.pos;
            out.axis[i] = rot[i] * joint.axis();
            out.mass[i] = joint.inertia.mass;
            first[i] = origin[i] * joint.inertia.mass + rot[i] * joint.inertia.moment;
        }
        for i in (0..n).rev() {
            if let Some(p) = self.joints[i].parent {
                out.mass[p] += out.mass[i];
                let f = first[i];
                first[p] += f;
            }
        }
        for i in 0..n {
            out.moment[i] = first[i] - origin[i] * out.mass[i];
        }
        out
    }
}
