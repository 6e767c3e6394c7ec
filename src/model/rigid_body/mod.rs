//! Rigid-body dynamics of a fixed-base kinematic tree in joint space:
//! inverse dynamics (RNEA, [`rnea`]), the joint-space mass matrix (CRBA,
//! [`crba`]) and forward dynamics (ABA, [`aba`]), after Featherstone (*Rigid
//! Body Dynamics Algorithms*, 2008), the exact Jacobian of the gravity
//! torques ([`gravity_derivative`]), with the model of a URDF file
//! ([`urdf`]); symmetric inertias by blocks in [`articulated`].
//!
//! The equation of motion is `M(q) q̈ + C(q, q̇) q̇ + g(q) = τ − τ_p(q̇)`, with
//! the passive joint torque `τ_p = b q̇ + f_c sgn(q̇)` (damping and Coulomb
//! friction of `<dynamics>`, [`RigidBodyModel::passive_torque`]) kept apart
//! so it can be switched off.
//!
//! Written here rather than taken from a crate: the Rust crates that offer
//! these algorithms are young, single-author and broader than needed (contact
//! solvers, their own model formats), or lack forward dynamics; none is both
//! allocation-free in the loop and checked against Pinocchio. These files are
//! short, and `tests/rigid_body.rs` checks them against Pinocchio to 1e-10.
//!
//! Every algorithm works in a [`Workspace`] made once per model, so a call
//! allocates nothing; slices of the wrong length are an error, never a panic.

pub mod aba;
pub mod articulated;
pub mod crba;
pub mod gravity_derivative;
pub mod rnea;
pub mod spatial;
pub mod terms;
pub mod urdf;

use articulated::ArticulatedInertia;
use nalgebra::{Matrix3, Vector3};
use spatial::{join, skew, Inertia, Spatial, Transform};

/// The kind of a movable joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// A rotation about the axis within limits.
    Revolute,
    /// A rotation about the axis without limits (its coordinate is an angle).
    Continuous,
    /// A translation along the axis.
    Prismatic,
}

impl JointKind {
    /// The URDF name of the kind.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
        }
    }
}

/// What a URDF file states of a joint's limits.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct JointLimits {
    /// Lowest position (rad or m), `None` for a continuous joint.
    pub lower: Option<f64>,
    /// Highest position (rad or m), `None` for a continuous joint.
    pub upper: Option<f64>,
    /// Largest torque or force (N·m or N): the input's saturation; `None`
    /// when the file states none (or zero).
    pub effort: Option<f64>,
    /// Largest speed (rad/s or m/s), reported only; `None` when none is stated.
    pub velocity: Option<f64>,
}

/// A movable joint and the body it carries (fixed joints below it merged in).
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The joint's name in the file.
    pub name: String,
    /// Its kind.
    pub kind: JointKind,
    /// Index of the parent joint, `None` when the parent is the fixed base.
    pub parent: Option<usize>,
    /// The joint frame at `q = 0`, from the parent body's frame.
    tree: Transform,
    /// Its unit axis in its own frame.
    axis: Vector3<f64>,
    /// The parts of `X(q)` formed once from `tree` and `axis`.
    motion: JointMotion,
    /// The inertia of its body in the joint frame.
    pub inertia: Inertia,
    /// Its limits.
    pub limits: JointLimits,
    /// Viscous damping `b` (N·m·s/rad or N·s/m).
    pub damping: f64,
    /// Coulomb friction `f_c` (N·m or N).
    pub friction: f64,
}

/// The parts of a joint's transform `X(q) = X_J(q) X_T` that do not depend
/// on `q`. For a rotation by `q` about the unit axis `a`, Rodrigues' formula
/// `R(q) = cos q 1 + sin q [a]× + (1 − cos q) a aᵀ` makes the rotation of
/// `X(q)`, `E(q) = R(q)ᵀ E_T = Q + cos q (E_T − Q) − sin q P` with
/// `Q = a aᵀ E_T` and `P = [a]× E_T`: 18 products per call instead of 27
/// and Rodrigues'. For a translation along `a`, the origin moves by
/// `q E_Tᵀ a`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct JointMotion {
    /// `Q = a aᵀ E_T`.
    fixed: Matrix3<f64>,
    /// `E_T − Q`, the part that turns with `cos q`.
    cosine: Matrix3<f64>,
    /// `P = [a]× E_T`, the part that turns with `−sin q`.
    sine: Matrix3<f64>,
    /// `E_Tᵀ a`, the origin's motion per unit of `q`.
    slide: Vector3<f64>,
}

impl JointMotion {
    fn new(tree: &Transform, axis: &Vector3<f64>) -> Self {
        let e = tree.rot;
        let fixed = axis * (axis.transpose() * e);
        JointMotion {
            fixed,
            cosine: e - fixed,
            sine: skew(axis) * e,
            slide: e.tr_mul(axis),
        }
    }
}

impl Joint {
    /// A joint of `kind` about or along `axis` (nonzero, made unit length) in its
    /// frame `tree` (from the parent body's frame), with no body, no limits
    /// and no damping or friction until they are set.
    pub fn new(
        name: &str,
        kind: JointKind,
        parent: Option<usize>,
        tree: Transform,
        axis: Vector3<f64>,
    ) -> Self {
        let axis = axis / axis.norm();
        Joint {
            name: name.to_owned(),
            kind,
            parent,
            tree,
            axis,
            motion: JointMotion::new(&tree, &axis),
            inertia: Inertia::zero(),
            limits: JointLimits {
                lower: None,
                upper: None,
                effort: None,
                velocity: None,
            },
            damping: 0.0,
            friction: 0.0,
        }
    }

    /// The joint frame at `q = 0`, from the parent body's frame.
    pub fn tree(&self) -> &Transform {
        &self.tree
    }

    /// The unit axis in the joint's own frame.
    pub fn axis(&self) -> &Vector3<f64> {
        &self.axis
    }

    /// Its motion subspace `S`: `[a; 0]` for a rotation, `[0; a]` for a translation.
    #[inline(always)]
    pub fn subspace(&self) -> Spatial {
        let zero = Vector3::zeros();
        match self.kind {
            JointKind::Prismatic => join(&zero, &self.axis),
            _ => join(&self.axis, &zero),
        }
    }

    /// `I S` for a symmetric inertia `I`: the three columns of `I` the
    /// subspace selects, times the axis.
    #[inline(always)]
    pub fn times_subspace(&self, i: &ArticulatedInertia) -> Spatial {
        match self.kind {
            JointKind::Prismatic => i.times_linear(&self.axis),
            _ => i.times_angular(&self.axis),
        }
    }

    /// `Sᵀ v` for a spatial vector `v`: the axis dotted with the part the
    /// subspace selects.
    #[inline(always)]
    pub fn subspace_dot(&self, v: &Spatial) -> f64 {
        let first = match self.kind {
            JointKind::Prismatic => 3,
            _ => 0,
        };
        self.axis.dot(&v.fixed_rows::<3>(first))
    }

    /// The transform from the parent body's frame to this body's at position
    /// `q`: `X = X_J(q) X_T` (Featherstone eq 4.x, the joint after the tree),
    /// from the parts formed once (see `JointMotion`).
    #[inline(always)]
    pub fn transform(&self, q: f64) -> Transform {
        let m = &self.motion;
        match self.kind {
            JointKind::Prismatic => Transform {
                rot: self.tree.rot,
                pos: self.tree.pos + m.slide * q,
            },
            _ => {
                let (s, c) = q.sin_cos();
                Transform {
                    rot: m.fixed + m.cosine * c - m.sine * s,
                    pos: self.tree.pos,
                }
            }
        }
    }
}

/// A fixed-base tree of movable joints in tree order (every joint after its
/// parent), and the gravity acting on it.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidBodyModel {
    /// The robot's name in the file.
    pub name: String,
    /// The movable joints, parents first.
    pub joints: Vec<Joint>,
    /// Gravity in the base frame (m/s²), `[0, 0, −9.81]` unless set.
    pub gravity: Vector3<f64>,
}

/// A wrong length of a slice given to an algorithm.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{what} has {found} entries, the model has {expected} joints")]
pub struct LengthError {
    /// Which argument.
    pub what: &'static str,
    /// Its length.
    pub found: usize,
    /// The number of joints.
    pub expected: usize,
}

/// The most movable joints a model may have: the capacity of a [`Workspace`].
pub const MAX_JOINTS: usize = 12;

/// The scratch space of the algorithms for one model: fixed capacity
/// ([`MAX_JOINTS`]), no heap, so it can live on the stack of a call; reused
/// by every call.
#[derive(Clone, Debug)]
pub struct Workspace {
    pub(crate) transforms: [Transform; MAX_JOINTS],
    pub(crate) velocities: [Spatial; MAX_JOINTS],
    pub(crate) accelerations: [Spatial; MAX_JOINTS],
    pub(crate) forces: [Spatial; MAX_JOINTS],
    pub(crate) inertias: [ArticulatedInertia; MAX_JOINTS],
    pub(crate) u_vectors: [Spatial; MAX_JOINTS],
    pub(crate) d_inverse: [f64; MAX_JOINTS],
    pub(crate) u_scalars: [f64; MAX_JOINTS],
}

impl Default for Workspace {
    fn default() -> Self {
        Workspace {
            transforms: [Transform::identity(); MAX_JOINTS],
            velocities: [Spatial::zeros(); MAX_JOINTS],
            accelerations: [Spatial::zeros(); MAX_JOINTS],
            forces: [Spatial::zeros(); MAX_JOINTS],
            inertias: [ArticulatedInertia::default(); MAX_JOINTS],
            u_vectors: [Spatial::zeros(); MAX_JOINTS],
            d_inverse: [0.0; MAX_JOINTS],
            u_scalars: [0.0; MAX_JOINTS],
        }
    }
}

impl RigidBodyModel {
    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The scratch space for this model's algorithms.
    pub fn workspace(&self) -> Workspace {
        Workspace::default()
    }

    /// The joints' names in tree order.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// `Err` unless every slice has one entry per joint.
    pub(crate) fn check(&self, slices: &[(&'static str, usize)]) -> Result<(), LengthError> {
        let expected = self.dof();
        if expected > MAX_JOINTS {
            return Err(LengthError {
                what: "the workspace",
                found: MAX_JOINTS,
                expected,
            });
        }
        match slices.iter().find(|(_, len)| *len != expected) {
            Some(&(what, found)) => Err(LengthError {
                what,
                found,
                expected,
            }),
            None => Ok(()),
        }
    }

    /// The passive joint torque `τ_p = b q̇ + f_c sgn(q̇)` into `out`
    /// (`sgn 0 = 0`): the damping and Coulomb friction of `<dynamics>`.
    pub fn passive_torque(&self, dq: &[f64], out: &mut [f64]) -> Result<(), LengthError> {
        self.check(&[("dq", dq.len()), ("the output", out.len())])?;
        for ((j, &v), o) in self.joints.iter().zip(dq).zip(out.iter_mut()) {
            let sign = if v > 0.0 {
                1.0
            } else if v < 0.0 {
                -1.0
            } else {
                0.0
            };
            *o = j.damping * v + j.friction * sign;
        }
        Ok(())
    }

    /// The base's spatial acceleration that stands for gravity, `[0; −g]`.
    pub(crate) fn base_acceleration(&self) -> Spatial {
        join(&Vector3::zeros(), &(-self.gravity))
    }
}

/// The standard gravity, `[0, 0, −9.81]` m/s² (Pinocchio's default).
pub fn standard_gravity() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -9.81)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    #[test]
    fn a_joint_transform_is_the_rotation_or_translation_after_the_tree() {
        let tree = Transform {
            rot: spatial::rpy([0.3, -0.7, 1.1]),
            pos: Vector3::new(0.2, -0.5, 0.9),
        };
        let axis = Vector3::new(0.3, -0.4, 1.2);
        let unit = Unit::new_normalize(axis);
        for q in [-2.5, -0.4, 0.0, 0.7, 3.0] {
            let turn = Joint::new("turn", JointKind::Revolute, None, tree, axis).transform(q);
            // The joint's frame turned by q about the axis, seen from the
            // unturned frame, is R(q); X_J takes coordinates back: R(q)ᵀ.
            let want = Rotation3::from_axis_angle(&unit, q)
                .into_inner()
                .transpose()
                * tree.rot;
            assert!((turn.rot - want).abs().max() < 1e-15, "{q}");
            assert_eq!(turn.pos, tree.pos);
            let slide = Joint::new("slide", JointKind::Prismatic, None, tree, axis).transform(q);
            let moved = tree.pos + tree.rot.transpose() * (unit.into_inner() * q);
            assert!((slide.pos - moved).abs().max() < 1e-15, "{q}");
            assert_eq!(slide.rot, tree.rot);
        }
    }
}
