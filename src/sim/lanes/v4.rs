//! Four `f64` lanes ([`V4`]) with lane-wise arithmetic, selects in place of
//! branches, and a vector sine and cosine ([`sin`], [`cos`], [`sin_cos`]).
//!
//! Every operation is the scalar operation on each lane, in the same order,
//! with no fused multiply-add: compiled with AVX2 (the callers' `avx2`
//! wrapper, chosen at run time) or without, a lane gives the same bits as the
//! scalar code it mirrors. The sine and cosine are the exception: they are
//! written here (no maintained crate offers a vector `f64` sine that compiles
//! to plain lane-wise code on stable Rust without `unsafe` intrinsics), after
//! fdlibm's `__rem_pio2`, `__kernel_sin` and `__kernel_cos`, with every lane
//! taking the same path so that the loop vectorises; they agree with the
//! platform's `sin` and `cos` to within one ulp (tested below).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Four `f64` lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct V4(pub [f64; 4]);

/// The lane count.
pub const LANES: usize = 4;

impl V4 {
    /// Every lane `v`.
    #[inline(always)]
    pub const fn splat(v: f64) -> V4 {
        V4([v; LANES])
    }

    /// `f` of each lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> V4 {
        V4([f(self.0[0]), f(self.0[1]), f(self.0[2]), f(self.0[3])])
    }

    /// `f` of each pair of lanes.
    #[inline(always)]
    pub fn zip(self, o: V4, f: impl Fn(f64, f64) -> f64) -> V4 {
        V4([
            f(self.0[0], o.0[0]),
            f(self.0[1], o.0[1]),
            f(self.0[2], o.0[2]),
            f(self.0[3], o.0[3]),
        ])
    }

    /// `|v|` per lane.
    #[inline(always)]
    pub fn abs(self) -> V4 {
        self.map(f64::abs)
    }

    /// [`esosmc_core`]'s `sat_scaled` per lane: `q = z · inv`, then 1 above 1,
    /// -1 below -1, else `q` (NaN passes).
    #[inline(always)]
    #[allow(clippy::manual_clamp)] // Written as the core writes it.
    pub fn sat_scaled(self, inv: V4) -> V4 {
        (self * inv).map(|q| {
            if q > 1.0 {
                1.0
            } else if q < -1.0 {
                -1.0
            } else {
                q
            }
        })
    }

    /// `f64::clamp(v, -l, l)` per lane: `-l` below it, `l` above it, else `v`
    /// (NaN passes).
    #[inline(always)]
    #[allow(clippy::manual_clamp)] // `f64::clamp` spelt out (it asserts min ≤ max).
    pub fn clamp_symmetric(self, l: V4) -> V4 {
        self.zip(l, |v, l| {
            if v < -l {
                -l
            } else if v > l {
                l
            } else {
                v
            }
        })
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for V4 {
            type Output = V4;
            #[inline(always)]
            fn $f(self, o: V4) -> V4 {
                V4([
                    self.0[0] $op o.0[0],
                    self.0[1] $op o.0[1],
                    self.0[2] $op o.0[2],
                    self.0[3] $op o.0[3],
                ])
            }
        }
        impl $tr<f64> for V4 {
            type Output = V4;
            #[inline(always)]
            fn $f(self, o: f64) -> V4 {
                self $op V4::splat(o)
            }
        }
        impl $tr<V4> for f64 {
            type Output = V4;
            #[inline(always)]
            fn $f(self, o: V4) -> V4 {
                V4::splat(self) $op o
            }
        }
    };
}

lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl Neg for V4 {
    type Output = V4;
    #[inline(always)]
    fn neg(self) -> V4 {
        self.map(|v| -v)
    }
}

// fdlibm's constants (`__rem_pio2`, `__kernel_sin`, `__kernel_cos`), by their
// bits, with fdlibm's decimal spelling.
const TO_INT: f64 = 1.5 / f64::EPSILON;
const INV_PIO2: f64 = f64::from_bits(0x3fe45f30_6dc9c883); // 6.36619772367581382433e-01
const PIO2_1: f64 = f64::from_bits(0x3ff921fb_54400000); // 1.57079632673412561417e+00
const PIO2_1T: f64 = f64::from_bits(0x3dd0b461_1a626331); // 6.07710050650619224932e-11
const PIO2_2: f64 = f64::from_bits(0x3dd0b461_1a600000); // 6.07710050630396597660e-11
const PIO2_2T: f64 = f64::from_bits(0x3ba3198a_2e037073); // 2.02226624879595063154e-21
const PIO2_3: f64 = f64::from_bits(0x3ba3198a_2e000000); // 2.02226624871116645580e-21
const PIO2_3T: f64 = f64::from_bits(0x397b839a_252049c1); // 8.47842766036889956997e-32
const S1: f64 = f64::from_bits(0xbfc55555_55555549); // -1.66666666666666324348e-01
const S2: f64 = f64::from_bits(0x3f811111_1110f8a6); // 8.33333333332248946124e-03
const S3: f64 = f64::from_bits(0xbf2a01a0_19c161d5); // -1.98412698298579493134e-04
const S4: f64 = f64::from_bits(0x3ec71de3_57b1fe7d); // 2.75573137070700676789e-06
const S5: f64 = f64::from_bits(0xbe5ae5e6_8a2b9ceb); // -2.50507602534068634195e-08
const S6: f64 = f64::from_bits(0x3de5d93a_5acfd57c); // 1.58969099521155010221e-10
const C1: f64 = f64::from_bits(0x3fa55555_5555554c); // 4.16666666666666019037e-02
const C2: f64 = f64::from_bits(0xbf56c16c_16c15177); // -1.38888888888741095749e-03
const C3: f64 = f64::from_bits(0x3efa01a0_19cb1590); // 2.48015872894767294178e-05
const C4: f64 = f64::from_bits(0xbe927e4f_809c52ad); // -2.75573143513906633035e-07
const C5: f64 = f64::from_bits(0x3e21ee9e_bdb4b1c4); // 2.08757232129817482790e-09
const C6: f64 = f64::from_bits(0xbda8fae9_be8838d4); // -1.13596475577881948265e-11

/// Below this magnitude the three-part Cody–Waite reduction is exact enough
/// (`2^20 · π/2`, fdlibm's medium case); beyond it, and for NaN and
/// infinities, a lane takes the platform's `sin` and `cos`.
const REDUCE_MAX: f64 = 1_647_099.0;

/// Per lane, `a` where `m`, else `b`.
#[inline(always)]
pub fn select(m: [bool; LANES], a: V4, b: V4) -> V4 {
    V4(std::array::from_fn(|i| if m[i] { a.0[i] } else { b.0[i] }))
}

/// The biased exponent of each lane.
#[inline(always)]
fn exponent(v: V4) -> [i64; LANES] {
    v.0.map(|v| ((v.to_bits() >> 52) & 0x7ff) as i64)
}

/// `x = n π/2 + (y0 + y1)` with `|y0 + y1| ≤ π/4` (about), and `n mod 4`:
/// fdlibm's `__rem_pio2` for `|x| < 2^20 π/2` (its medium case), the second
/// and third parts of `π/2` taken when the first (and second) cancel more
/// than 16 (49) bits, as there; every part is computed on every lane and the
/// right one selected, so that the lanes take one path.
#[inline(always)]
fn reduce(x: V4) -> (V4, V4, [u64; LANES]) {
    let shifted = x * INV_PIO2 + TO_INT;
    let n = shifted - TO_INT;
    // `TO_INT = 1.5 · 2^52`: the low bits of the sum are `n` in two's complement.
    let quadrant = shifted.0.map(|v| v.to_bits() & 3);
    let ex = exponent(x);
    let r1 = x - n * PIO2_1;
    let w1 = n * PIO2_1T;
    let t = r1;
    let w = n * PIO2_2;
    let r2 = t - w;
    let w2 = n * PIO2_2T - ((t - r2) - w);
    let t = r2;
    let w = n * PIO2_3;
    let r3 = t - w;
    let w3 = n * PIO2_3T - ((t - r3) - w);
    let (e1, e2) = (exponent(r1 - w1), exponent(r2 - w2));
    let first: [bool; LANES] = std::array::from_fn(|i| ex[i] - e1[i] <= 16);
    let second: [bool; LANES] = std::array::from_fn(|i| ex[i] - e2[i] <= 49);
    let r = select(first, r1, select(second, r2, r3));
    let w = select(first, w1, select(second, w2, w3));
    let y0 = r - w;
    let y1 = (r - y0) - w;
    (y0, y1, quadrant)
}

/// fdlibm's `__kernel_sin(x, y, 1)` on `[-π/4, π/4]`.
#[inline(always)]
fn kernel_sin(x: V4, y: V4) -> V4 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// fdlibm's `__kernel_cos(x, y)` on `[-π/4, π/4]`.
#[inline(always)]
fn kernel_cos(x: V4, y: V4) -> V4 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// `(sin x, cos x)` per lane, each within one ulp of the platform's.
#[inline(always)]
pub fn sin_cos(x: V4) -> (V4, V4) {
    let (y0, y1, q) = reduce(x);
    let (ks, kc) = (kernel_sin(y0, y1), kernel_cos(y0, y1));
    // sin: s, c, -s, -c and cos: c, -s, -c, s for n mod 4 = 0, 1, 2, 3.
    let odd = q.map(|q| q & 1 != 0);
    let s = select(odd, kc, ks);
    let c = select(odd, ks, kc);
    let s = select(q.map(|q| q & 2 != 0), -s, s);
    let c = select(q.map(|q| (q + 1) & 2 != 0), -c, c);
    let (mut s, mut c) = (s.0, c.0);
    // NaN is not in range; rare, so off the vector path.
    if !x.0.iter().all(|&v| in_reduced_range(v)) {
        wide_lanes(&x, &mut s, &mut c);
    }
    (V4(s), V4(c))
}

/// Whether `|v|` is below [`REDUCE_MAX`] (false for NaN).
#[inline(always)]
fn in_reduced_range(v: f64) -> bool {
    v.abs() < REDUCE_MAX
}

/// The lanes beyond the reduction's range, by the platform's functions.
#[cold]
#[inline(never)]
fn wide_lanes(x: &V4, s: &mut [f64; LANES], c: &mut [f64; LANES]) {
    for i in 0..LANES {
        if !in_reduced_range(x.0[i]) {
            (s[i], c[i]) = (x.0[i].sin(), x.0[i].cos());
        }
    }
}

/// Whether every lane is within `(-π/4, π/4)`,
/// where the reduction is the identity: `n = 0`, `y0 = x`, `y1 = 0` (fdlibm's
/// medium case gives exactly these there), so that the kernel alone gives
/// [`sin_cos`]'s bits.
#[inline(always)]
fn all_small(x: V4) -> bool {
    x.0.iter().all(|v| v.abs() < std::f64::consts::FRAC_PI_4)
}

/// `sin x` per lane, the bits of [`sin_cos`]`.0` (the kernel alone when every
/// lane is within π/4: a joint angle near its set point).
#[inline(always)]
pub fn sin(x: V4) -> V4 {
    if all_small(x) {
        return kernel_sin(x, V4::splat(0.0));
    }
    sin_cos(x).0
}

/// `cos x` per lane, the bits of [`sin_cos`]`.1` (the kernel alone when every
/// lane is within π/4).
#[inline(always)]
pub fn cos(x: V4) -> V4 {
    if all_small(x) {
        return kernel_cos(x, V4::splat(0.0));
    }
    sin_cos(x).1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance in ulps between `a` and the reference `b`.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let ulp = if b == 0.0 {
            f64::MIN_POSITIVE
        } else {
            let e = b.abs().log2().floor();
            2f64.powf(e - 52.0)
        };
        (a - b).abs() / ulp
    }

    /// A deterministic stream of uniform numbers in [0, 1) (SplitMix64).
    fn uniform(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *seed;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    fn worst_over(points: impl Iterator<Item = f64>) -> (f64, f64) {
        let mut worst = (0.0_f64, 0.0);
        let xs: Vec<f64> = points.collect();
        for chunk in xs.chunks(LANES) {
            let mut v = [0.0; LANES];
            v[..chunk.len()].copy_from_slice(chunk);
            let (s, c) = sin_cos(V4(v));
            for (i, &x) in chunk.iter().enumerate() {
                let d = ulps(s.0[i], x.sin()).max(ulps(c.0[i], x.cos()));
                if d > worst.0 {
                    worst = (d, x);
                }
            }
        }
        worst
    }

    #[test]
    fn within_one_ulp_of_the_platform_over_the_ranges_used() {
        // Angles of joints and the phases ω t + φ of signals over long runs,
        // uniformly, and log-uniformly down to tiny and up to the edge of the
        // reduced range.
        let mut seed = 1;
        let spans = [1.0, 10.0, 100.0, 1e4, 1.6e6];
        for span in spans {
            let (worst, at) =
                worst_over((0..250_000).map(|_| (2.0 * uniform(&mut seed) - 1.0) * span));
            assert!(worst <= 1.0, "span {span}: {worst} ulp at {at}");
        }
        let (worst, at) = worst_over((0..250_000).map(|_| {
            let m = 10f64.powf(-300.0 + 306.2 * uniform(&mut seed));
            if uniform(&mut seed) < 0.5 {
                -m
            } else {
                m
            }
        }));
        assert!(worst <= 1.0, "log-uniform: {worst} ulp at {at}");
    }

    #[test]
    fn near_multiples_of_a_half_pi_and_special_values() {
        // Where the reduction cancels most: the nearest doubles to k π/2.
        let near = (1..20_000).flat_map(|k| {
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            [
                x,
                f64::from_bits(x.to_bits() + 1),
                f64::from_bits(x.to_bits() - 1),
                -x,
            ]
        });
        let (worst, at) = worst_over(near);
        assert!(worst <= 1.0, "near k π/2: {worst} ulp at {at}");
        let special = V4([0.0, -0.0, f64::NAN, f64::INFINITY]);
        let (s, c) = sin_cos(special);
        assert_eq!(s.0[0].to_bits(), 0.0f64.to_bits());
        assert_eq!(s.0[1].to_bits(), (-0.0f64).to_bits());
        assert_eq!((c.0[0], c.0[1]), (1.0, 1.0));
        assert!(s.0[2].is_nan() && c.0[2].is_nan() && s.0[3].is_nan() && c.0[3].is_nan());
        // Beyond the reduced range: the platform's values exactly.
        let wide = V4([1e7, -3e9, 1e300, 2.0]);
        let (s, c) = sin_cos(wide);
        for i in 0..3 {
            assert_eq!(s.0[i], wide.0[i].sin());
            assert_eq!(c.0[i], wide.0[i].cos());
        }
    }

    #[test]
    fn sin_and_cos_alone_are_the_bits_of_sin_cos() {
        let mut seed = 7;
        for span in [0.1, 0.785, std::f64::consts::FRAC_PI_4, 0.8, 3.0, 100.0] {
            for _ in 0..20_000 {
                let x = V4(std::array::from_fn(|_| {
                    (2.0 * uniform(&mut seed) - 1.0) * span
                }));
                let (s, c) = sin_cos(x);
                for i in 0..LANES {
                    assert_eq!(sin(x).0[i].to_bits(), s.0[i].to_bits(), "sin {}", x.0[i]);
                    assert_eq!(cos(x).0[i].to_bits(), c.0[i].to_bits(), "cos {}", x.0[i]);
                }
            }
        }
        let zeros = V4([0.0, -0.0, 1e-300, -1e-300]);
        assert_eq!(
            sin(zeros).0.map(f64::to_bits),
            sin_cos(zeros).0 .0.map(f64::to_bits)
        );
    }

    #[test]
    fn arithmetic_is_the_scalar_arithmetic_per_lane() {
        let a = V4([1.5, -2.25, 3.0e-300, f64::NAN]);
        let b = V4([0.1, 7.0, -1e10, 2.0]);
        for i in 0..LANES {
            let (x, y) = (a.0[i], b.0[i]);
            assert_eq!((a + b).0[i].to_bits(), (x + y).to_bits());
            assert_eq!((a - b).0[i].to_bits(), (x - y).to_bits());
            assert_eq!((a * b).0[i].to_bits(), (x * y).to_bits());
            assert_eq!((a / b).0[i].to_bits(), (x / y).to_bits());
            assert_eq!(
                a.clamp_symmetric(b.abs()).0[i].to_bits(),
                x.clamp(-y.abs(), y.abs()).to_bits()
            );
        }
    }
}
