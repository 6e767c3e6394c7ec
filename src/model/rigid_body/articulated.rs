//! Symmetric spatial inertias by 3×3 blocks: the articulated-body inertias
//! of ABA and the composite inertias of CRBA, `I = [A B; Bᵀ C]` with `A`
//! and `C` symmetric (Featherstone 2008, §7.1: an articulated inertia is
//! symmetric and positive definite). Keeping 21 numbers instead of 36, and
//! multiplying by `[r]×` through cross products instead of a 3×3 product
//! with its zeros, about halves the work of the inward passes.

use super::spatial::{bottom, join, skew, top, Inertia, Spatial, Transform};
use nalgebra::{Matrix3, Vector3};

/// A symmetric 3×3 matrix by its six distinct entries.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Symmetric3 {
    /// Entry (0, 0).
    pub xx: f64,
    /// Entry (1, 1).
    pub yy: f64,
    /// Entry (2, 2).
    pub zz: f64,
    /// Entries (0, 1) and (1, 0).
    pub xy: f64,
    /// Entries (0, 2) and (2, 0).
    pub xz: f64,
    /// Entries (1, 2) and (2, 1).
    pub yz: f64,
}

impl Symmetric3 {
    /// `d 1`.
    #[inline(always)]
    pub fn diagonal(d: f64) -> Self {
        Symmetric3 {
            xx: d,
            yy: d,
            zz: d,
            ..Default::default()
        }
    }

    /// The upper triangle of `m` (its lower triangle is not read).
    #[inline(always)]
    pub fn upper_of(m: &Matrix3<f64>) -> Self {
        Symmetric3 {
            xx: m[(0, 0)],
            yy: m[(1, 1)],
            zz: m[(2, 2)],
            xy: m[(0, 1)],
            xz: m[(0, 2)],
            yz: m[(1, 2)],
        }
    }

    /// The full matrix.
    #[inline(always)]
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.xx, self.xy, self.xz, self.xy, self.yy, self.yz, self.xz, self.yz, self.zz,
        )
    }

    /// `S v`.
    #[inline(always)]
    pub fn times(&self, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            self.xx * v[0] + self.xy * v[1] + self.xz * v[2],
            self.xy * v[0] + self.yy * v[1] + self.yz * v[2],
            self.xz * v[0] + self.yz * v[1] + self.zz * v[2],
        )
    }

    /// `S − a bᵀ` for `a bᵀ` symmetric (`b` a multiple of `a`): its upper
    /// triangle.
    #[inline(always)]
    pub fn minus_outer(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> Self {
        Symmetric3 {
            xx: self.xx - a[0] * b[0],
            yy: self.yy - a[1] * b[1],
            zz: self.zz - a[2] * b[2],
            xy: self.xy - a[0] * b[1],
            xz: self.xz - a[0] * b[2],
            yz: self.yz - a[1] * b[2],
        }
    }

    /// `Eᵀ S E`: `T = S E` in full, then the upper triangle of `Eᵀ T`.
    #[inline(always)]
    pub fn congruence(&self, e: &Matrix3<f64>) -> Self {
        let t = self.matrix() * e;
        let entry = |i: usize, j: usize| e.column(i).dot(&t.column(j));
        Symmetric3 {
            xx: entry(0, 0),
            yy: entry(1, 1),
            zz: entry(2, 2),
            xy: entry(0, 1),
            xz: entry(0, 2),
            yz: entry(1, 2),
        }
    }

    /// `S + T`.
    #[inline(always)]
    pub fn plus(&self, t: &Symmetric3) -> Self {
        Symmetric3 {
            xx: self.xx + t.xx,
            yy: self.yy + t.yy,
            zz: self.zz + t.zz,
            xy: self.xy + t.xy,
            xz: self.xz + t.xz,
            yz: self.yz + t.yz,
        }
    }
}

/// `[r]× M`, column by column: `r × m_j` (no products with the skew
/// matrix's zeros).
#[inline(always)]
fn skew_times(r: &Vector3<f64>, m: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_columns(&[
        r.cross(&m.column(0)),
        r.cross(&m.column(1)),
        r.cross(&m.column(2)),
    ])
}

/// A symmetric spatial inertia `[A B; Bᵀ C]` about a frame's origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArticulatedInertia {
    /// The angular block `A` (kg·m²).
    pub angular: Symmetric3,
    /// The coupling block `B` (kg·m).
    pub coupling: Matrix3<f64>,
    /// The linear block `C` (kg).
    pub linear: Symmetric3,
}

impl ArticulatedInertia {
    /// A rigid body's inertia, `[Ī [h]×; [h]×ᵀ m 1]`.
    #[inline(always)]
    pub fn rigid(body: &Inertia) -> Self {
        ArticulatedInertia {
            angular: Symmetric3::upper_of(&body.rotational),
            coupling: skew(&body.moment),
            linear: Symmetric3::diagonal(body.mass),
        }
    }

    /// The full 6×6 matrix.
    pub fn matrix(&self) -> nalgebra::Matrix6<f64> {
        let mut m = nalgebra::Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&self.angular.matrix());
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&self.coupling);
        m.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&self.coupling.transpose());
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&self.linear.matrix());
        m
    }

    /// `I m = [A ω + B v; Bᵀ ω + C v]`.
    #[inline(always)]
    pub fn times(&self, m: &Spatial) -> Spatial {
        let (w, v) = (top(m), bottom(m));
        join(
            &(self.angular.times(&w) + self.coupling * v),
            &(self.coupling.tr_mul(&w) + self.linear.times(&v)),
        )
    }

    /// `I [a; 0] = [A a; Bᵀ a]`: the product with a rotation's subspace.
    #[inline(always)]
    pub fn times_angular(&self, a: &Vector3<f64>) -> Spatial {
        join(&self.angular.times(a), &self.coupling.tr_mul(a))
    }

    /// `I [0; a] = [B a; C a]`: the product with a translation's subspace.
    #[inline(always)]
    pub fn times_linear(&self, a: &Vector3<f64>) -> Spatial {
        join(&(self.coupling * a), &self.linear.times(a))
    }

    /// `I − u wᵀ` for `w` a multiple of `u` (`w = u / D` in ABA).
    #[inline(always)]
    pub fn minus_outer(&self, u: &Spatial, w: &Spatial) -> Self {
        let (ua, ul) = (top(u), bottom(u));
        let (wa, wl) = (top(w), bottom(w));
        ArticulatedInertia {
            angular: self.angular.minus_outer(&ua, &wa),
            coupling: self.coupling - ua * wl.transpose(),
            linear: self.linear.minus_outer(&ul, &wl),
        }
    }

    /// `I += J`.
    #[inline(always)]
    pub fn add(&mut self, j: &ArticulatedInertia) {
        self.angular = self.angular.plus(&j.angular);
        self.coupling += j.coupling;
        self.linear = self.linear.plus(&j.linear);
    }
}

impl Transform {
    /// `Xᵀ I X`: an inertia (or articulated inertia) `I` in B's coordinates
    /// expressed in A's (Featherstone eq 2.66), by 3×3 blocks. With
    /// `I = [A B; Bᵀ C]` rotated first (`A' = Eᵀ A E`, and so on) and
    /// `X = [E 0; 0 E] [1 0; −[r]× 1]`:
    /// `C'' = C'`, `B'' = B' + [r]× C'`,
    /// `A'' = A' + [r]× B'ᵀ − B' [r]× − [r]× C' [r]×`, where
    /// `B' [r]× = −([r]× B'ᵀ)ᵀ` (`[r]×` is skew), so the middle terms are
    /// one product and its transpose; only upper triangles of `A''` and
    /// `C''` are formed.
    #[inline(always)]
    pub fn inertia_back(&self, i: &ArticulatedInertia) -> ArticulatedInertia {
        let e = &self.rot;
        let r = &self.pos;
        let a1 = i.angular.congruence(e);
        let b1 = e.tr_mul(&(i.coupling * e));
        let c1 = i.linear.congruence(e);
        // K = [r]× C', M = [r]× B'ᵀ, and the rows of K [r]× are K's rows × r.
        let k = skew_times(r, &c1.matrix());
        let m = skew_times(r, &b1.transpose());
        let krx = |i: usize, j: usize| {
            let row = k.row(i);
            let (p, q) = ((j + 1) % 3, (j + 2) % 3);
            row[p] * r[q] - row[q] * r[p]
        };
        let shift = |i: usize, j: usize| m[(i, j)] + m[(j, i)] - krx(i, j);
        let a2 = Symmetric3 {
            xx: shift(0, 0),
            yy: shift(1, 1),
            zz: shift(2, 2),
            xy: shift(0, 1),
            xz: shift(0, 2),
            yz: shift(1, 2),
        };
        ArticulatedInertia {
            angular: a1.plus(&a2),
            coupling: b1 + k,
            linear: c1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::rigid_body::spatial::rpy;

    /// A transform and a symmetric inertia with no zero or repeated entries.
    fn sample() -> (Transform, ArticulatedInertia) {
        let x = Transform {
            rot: rpy([0.3, -0.7, 1.1]),
            pos: Vector3::new(0.2, -0.5, 0.9),
        };
        let body = Inertia::from_com(
            2.5,
            Vector3::new(0.1, 0.3, -0.2),
            Matrix3::new(0.4, 0.01, -0.02, 0.01, 0.3, 0.03, -0.02, 0.03, 0.2),
        );
        let u = Spatial::new(0.3, -0.1, 0.5, 0.7, 0.2, -0.4);
        let ia = ArticulatedInertia::rigid(&body).minus_outer(&u, &(u * 0.1));
        (x, ia)
    }

    #[test]
    fn the_block_transform_of_an_inertia_is_the_matrix_product() {
        let (x, i) = sample();
        let full = x.matrix().transpose() * i.matrix() * x.matrix();
        let blocks = x.inertia_back(&i).matrix();
        assert!((full - blocks).abs().max() < 1e-14, "{full} vs {blocks}");
    }

    #[test]
    fn block_products_and_downdates_are_the_matrix_ones() {
        let body = Inertia::from_com(
            1.5,
            Vector3::new(0.1, -0.2, 0.3),
            Matrix3::new(0.2, 0.02, 0.01, 0.02, 0.3, -0.01, 0.01, -0.01, 0.4),
        );
        let rigid = ArticulatedInertia::rigid(&body);
        assert!((rigid.matrix() - body.matrix()).abs().max() < 1e-15);
        let u = Spatial::new(0.3, -0.1, 0.5, 0.7, 0.2, -0.4);
        let down = rigid.minus_outer(&u, &(u * 0.25)).matrix();
        let want = body.matrix() - u * u.transpose() * 0.25;
        assert!((down - want).abs().max() < 1e-15);
        let m = Spatial::new(-0.6, 0.5, 0.4, 0.3, -0.2, 0.1);
        assert!((rigid.times(&m) - body.matrix() * m).abs().max() < 1e-15);
        let a = Vector3::new(0.6, 0.0, 0.8);
        let (ang, lin) = (join(&a, &Vector3::zeros()), join(&Vector3::zeros(), &a));
        assert!((rigid.times_angular(&a) - body.matrix() * ang).abs().max() < 1e-15);
        assert!((rigid.times_linear(&a) - body.matrix() * lin).abs().max() < 1e-15);
        let mut sum = rigid;
        sum.add(&rigid);
        assert!((sum.matrix() - body.matrix() * 2.0).abs().max() < 1e-15);
    }

    #[test]
    fn a_moved_inertia_is_the_transformed_inertia() {
        // A body given in frame B, B at (R, p) in A: the same as Xᵀ I X with
        // X from A to B (rot = Rᵀ, pos = p).
        let rot = rpy([0.5, 0.2, -0.3]);
        let pos = Vector3::new(0.4, -0.1, 0.25);
        let body = Inertia::from_com(1.5, Vector3::new(0.1, 0.0, 0.2), Matrix3::identity() * 0.05);
        let x = Transform {
            rot: rot.transpose(),
            pos,
        };
        let moved = body.moved(&rot, &pos).matrix();
        let back = x.inertia_back(&ArticulatedInertia::rigid(&body)).matrix();
        assert!((moved - back).abs().max() < 1e-15);
    }
}
