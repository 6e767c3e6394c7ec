//! Spatial algebra after Featherstone (*Rigid Body Dynamics Algorithms*,
//! 2008, ch. 2): 6-vectors `[angular; linear]`, Plücker transforms and rigid
//! body inertias, all in `f64` and on the stack.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// A spatial motion or force vector, `[ω; v]` or `[n; f]`.
pub type Spatial = Vector6<f64>;

/// The angular part of a spatial vector.
#[inline(always)]
pub fn top(v: &Spatial) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// The linear part of a spatial vector.
#[inline(always)]
pub fn bottom(v: &Spatial) -> Vector3<f64> {
    Vector3::new(v[3], v[4], v[5])
}

/// `[a; b]`.
#[inline(always)]
pub fn join(a: &Vector3<f64>, b: &Vector3<f64>) -> Spatial {
    Spatial::new(a[0], a[1], a[2], b[0], b[1], b[2])
}

/// The motion cross product `v ×ₘ m = [ω × mω; ω × mv + v × mω]` (Featherstone eq 2.31).
#[inline(always)]
pub fn cross_motion(v: &Spatial, m: &Spatial) -> Spatial {
    let (w, vl) = (top(v), bottom(v));
    let (mw, mv) = (top(m), bottom(m));
    join(&w.cross(&mw), &(w.cross(&mv) + vl.cross(&mw)))
}

/// The force cross product `v ×* f = [ω × n + v × f; ω × f]` (Featherstone eq 2.32).
#[inline(always)]
pub fn cross_force(v: &Spatial, f: &Spatial) -> Spatial {
    let (w, vl) = (top(v), bottom(v));
    let (n, fl) = (top(f), bottom(f));
    join(&(w.cross(&n) + vl.cross(&fl)), &w.cross(&fl))
}

/// The skew matrix `[r]×` with `[r]× x = r × x`.
#[inline(always)]
pub fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r[2], r[1], r[2], 0.0, -r[0], -r[1], r[0], 0.0)
}

/// A Plücker transform from frame A to frame B: `E` rotates A's coordinates
/// into B's and `r` is B's origin in A's coordinates. On a motion vector,
/// `X m = [E ω; E (v − r × ω)]` (Featherstone eq 2.24).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Rotation from A's coordinates to B's.
    pub rot: Matrix3<f64>,
    /// B's origin in A's coordinates.
    pub pos: Vector3<f64>,
}

impl Transform {
    /// The identity.
    pub fn identity() -> Self {
        Transform {
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
        }
    }

    /// `X m` for a motion vector `m` in A's coordinates.
    #[inline(always)]
    pub fn motion(&self, m: &Spatial) -> Spatial {
        let w = top(m);
        let v = bottom(m) - self.pos.cross(&w);
        join(&(self.rot * w), &(self.rot * v))
    }

    /// `Xᵀ f`: a force `f` in B's coordinates expressed in A's,
    /// `[Eᵀ n + r × Eᵀ f; Eᵀ f]`.
    #[inline(always)]
    pub fn force_back(&self, f: &Spatial) -> Spatial {
        let fl = self.rot.tr_mul(&bottom(f));
        let n = self.rot.tr_mul(&top(f)) + self.pos.cross(&fl);
        join(&n, &fl)
    }

    /// `self ∘ inner`: first `inner` (A → B), then `self` (B → C).
    #[inline(always)]
    pub fn compose(&self, inner: &Transform) -> Transform {
        Transform {
            rot: self.rot * inner.rot,
            pos: inner.pos + inner.rot.tr_mul(&self.pos),
        }
    }

    /// The 6×6 motion transform matrix `[E 0; −E [r]× E]`.
    #[inline(always)]
    pub fn matrix(&self) -> Matrix6<f64> {
        let e = self.rot;
        let lower = -(e * skew(&self.pos));
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&e);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&e);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&lower);
        x
    }
}

/// A rigid body's spatial inertia about its frame's origin: mass `m`, first
/// moment `h = m c` (`c` the centre of mass) and rotational inertia `Ī` about
/// the origin, `I = [Ī [h]×; [h]×ᵀ m 1]` (Featherstone eq 2.63).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: f64,
    /// First moment of mass `m c` (kg·m).
    pub moment: Vector3<f64>,
    /// Rotational inertia about the frame's origin (kg·m²).
    pub rotational: Matrix3<f64>,
}

impl Inertia {
    /// No mass.
    pub fn zero() -> Self {
        Inertia {
            mass: 0.0,
            moment: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }

    /// A body of mass `m`, centre of mass `c` and rotational inertia `ic`
    /// about its centre of mass, all in the frame's coordinates:
    /// `Ī = I_c + m ([c]× [c]×ᵀ)` (parallel axes).
    pub fn from_com(mass: f64, com: Vector3<f64>, about_com: Matrix3<f64>) -> Self {
        let cx = skew(&com);
        Inertia {
            mass,
            moment: com * mass,
            rotational: about_com + cx * cx.transpose() * mass,
        }
    }

    /// `I m = [Ī ω + h × v; m v − h × ω]`.
    #[inline(always)]
    pub fn apply(&self, m: &Spatial) -> Spatial {
        let (w, v) = (top(m), bottom(m));
        join(
            &(self.rotational * w + self.moment.cross(&v)),
            &(v * self.mass - self.moment.cross(&w)),
        )
    }

    /// The 6×6 matrix of the inertia.
    pub fn matrix(&self) -> Matrix6<f64> {
        let hx = skew(&self.moment);
        let mut i = Matrix6::zeros();
        i.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotational);
        i.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
        i.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx.transpose());
        i.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * self.mass));
        i
    }

    /// This inertia, given in frame B, expressed in frame A where B sits at
    /// `pos` with rotation `rot` (B's coordinates into A's): with `x_A = p + R x_B`,
    /// `h_A = m p + R h`, `Ī_A = R Ī Rᵀ + m([p]×[p]×ᵀ) + [p]×[Rh]×ᵀ + [Rh]×[p]×ᵀ`.
    pub fn moved(&self, rot: &Matrix3<f64>, pos: &Vector3<f64>) -> Inertia {
        let rh = rot * self.moment;
        let (px, rhx) = (skew(pos), skew(&rh));
        Inertia {
            mass: self.mass,
            moment: pos * self.mass + rh,
            rotational: rot * self.rotational * rot.transpose()
                + px * px.transpose() * self.mass
                + px * rhx.transpose()
                + rhx * px.transpose(),
        }
    }

    /// The inertia of two bodies in one frame.
    pub fn plus(&self, other: &Inertia) -> Inertia {
        Inertia {
            mass: self.mass + other.mass,
            moment: self.moment + other.moment,
            rotational: self.rotational + other.rotational,
        }
    }
}

/// The rotation of URDF's roll-pitch-yaw angles, `Rz(y) Ry(p) Rx(r)`: a
/// child frame's coordinates into its parent's.
pub fn rpy(angles: [f64; 3]) -> Matrix3<f64> {
    let [r, p, y] = angles;
    nalgebra::Rotation3::from_euler_angles(r, p, y).into_inner()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Transform {
        Transform {
            rot: rpy([0.3, -0.7, 1.1]),
            pos: Vector3::new(0.2, -0.5, 0.9),
        }
    }

    #[test]
    fn forces_and_motions_transform_by_the_matrix_and_its_transpose() {
        let x = sample();
        let m = Spatial::new(0.1, 0.2, 0.3, -0.4, 0.5, -0.6);
        assert!((x.motion(&m) - x.matrix() * m).abs().max() < 1e-15);
        assert!((x.force_back(&m) - x.matrix().transpose() * m).abs().max() < 1e-15);
    }
}
