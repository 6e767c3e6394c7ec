//! Four `f64` lanes ([`V4`]) with lane-wise arithmetic, selects in place of
//! branches, a vector sine and cosine ([`sin`], [`cos`], [`sin_cos`]), and a
//! vector logarithm and exponential ([`ln`], [`exp`]).
//!
//! Every operation is the scalar operation on each lane, in the same order,
//! with no fused multiply-add: compiled with AVX2 (the lanes' `avx2`
//! wrapper, chosen at run time) or without, a lane gives the same bits as the
//! scalar code it mirrors. The sine, cosine, logarithm and exponential are
//! the exception: they are written here (no maintained crate offers vector
//! `f64` functions that compile to plain lane-wise code on stable Rust
//! without `unsafe` intrinsics), after fdlibm's `__rem_pio2`, `__kernel_sin`,
//! `__kernel_cos`, `__ieee754_log` and `__ieee754_exp`, with every lane
//! taking the same path so that the loop vectorises; they agree with the
//! platform's functions to within one ulp (tested below).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Four `f64` lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct V4(pub [f64; 4]);

/// The lane count.
pub const LANES: usize = 4;

/// `[f(0), f(1), …, f(N - 1)]`, by a plain loop: `std::array::from_fn` and
/// `<[T; N]>::map` go through closures that the compiler may leave out of
/// line, and an out-of-line call from the AVX2 attempt runs without AVX2
/// (measured: a tenth of the lanes' time in such calls, with their
/// transitions).
#[inline(always)]
pub fn each<T: Copy + Default, const N: usize>(mut f: impl FnMut(usize) -> T) -> [T; N] {
    let mut out = [T::default(); N];
    for (i, o) in out.iter_mut().enumerate() {
        *o = f(i);
    }
    out
}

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
    V4(each(|i| if m[i] { a.0[i] } else { b.0[i] }))
}

/// The biased exponent of each lane.
#[inline(always)]
fn exponent(v: V4) -> [i64; LANES] {
    each(|i| ((v.0[i].to_bits() >> 52) & 0x7ff) as i64)
}

/// `x = n π/2 + (y0 + y1)` with `|y0 + y1| ≤ π/4` (about), and `n mod 4`:
/// fdlibm's `__rem_pio2` for `|x| < 2^20 π/2` (its medium case), the second
/// and third parts of `π/2` taken when the first (and second) cancel more
/// than 16 (49) bits, as there; the first part alone when it serves every
/// lane, else every part computed on every lane and the right one selected,
/// so that the lanes take one path.
#[inline(always)]
fn reduce(x: V4) -> (V4, V4, [u64; LANES]) {
    let shifted = x * INV_PIO2 + TO_INT;
    let n = shifted - TO_INT;
    // `TO_INT = 1.5 · 2^52`: the low bits of the sum are `n` in two's complement.
    let quadrant = each(|i| shifted.0[i].to_bits() & 3);
    let ex = exponent(x);
    let r1 = x - n * PIO2_1;
    let w1 = n * PIO2_1T;
    let first: [bool; LANES] = {
        let e1 = exponent(r1 - w1);
        each(|i| ex[i] - e1[i] <= 16)
    };
    if first.iter().all(|&f| f) {
        // No lane cancels beyond the first part (all but the rare angles
        // next to a multiple of π/2): the selects below would take it.
        let y0 = r1 - w1;
        return (y0, (r1 - y0) - w1, quadrant);
    }
    let t = r1;
    let w = n * PIO2_2;
    let r2 = t - w;
    let w2 = n * PIO2_2T - ((t - r2) - w);
    let t = r2;
    let w = n * PIO2_3;
    let r3 = t - w;
    let w3 = n * PIO2_3T - ((t - r3) - w);
    let e2 = exponent(r2 - w2);
    let second: [bool; LANES] = each(|i| ex[i] - e2[i] <= 49);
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
    let odd = each(|i| q[i] & 1 != 0);
    let s = select(odd, kc, ks);
    let c = select(odd, ks, kc);
    let s = select(each(|i| q[i] & 2 != 0), -s, s);
    let c = select(each(|i| (q[i] + 1) & 2 != 0), -c, c);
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

// fdlibm's `e_log.c` and `e_exp.c` constants, by their bits, with fdlibm's
// decimal spelling.
const LN2_HI: f64 = f64::from_bits(0x3fe62e42_fee00000); // 6.93147180369123816490e-01
const LN2_LO: f64 = f64::from_bits(0x3dea39ef_35793c76); // 1.90821492927058770002e-10
const INV_LN2: f64 = f64::from_bits(0x3ff71547_652b82fe); // 1.44269504088896338700e+00
const LG1: f64 = f64::from_bits(0x3fe55555_55555593); // 6.666666666666735130e-01
const LG2: f64 = f64::from_bits(0x3fd99999_9997fa04); // 3.999999999940941908e-01
const LG3: f64 = f64::from_bits(0x3fd24924_94229359); // 2.857142874366239149e-01
const LG4: f64 = f64::from_bits(0x3fcc71c5_1d8e78af); // 2.222219843214978396e-01
const LG5: f64 = f64::from_bits(0x3fc74664_96cb03de); // 1.818357216161805012e-01
const LG6: f64 = f64::from_bits(0x3fc39a09_d078c69f); // 1.531383769920937332e-01
const LG7: f64 = f64::from_bits(0x3fc2f112_df3e5244); // 1.479819860511658591e-01
const P1: f64 = f64::from_bits(0x3fc55555_5555553e); // 1.66666666666666019037e-01
const P2: f64 = f64::from_bits(0xbf66c16c_16bebd93); // -2.77777777770155933842e-03
const P3: f64 = f64::from_bits(0x3f11566a_af25de2c); // 6.61375632143793436117e-05
const P4: f64 = f64::from_bits(0xbebbbd41_c5d26bf1); // -1.65339022054652515390e-06
const P5: f64 = f64::from_bits(0x3e663769_72bea4d0); // 4.13813679705723846039e-08

/// Below this magnitude `exp` neither overflows nor needs more than one
/// scaling by a normal power of two (fdlibm's `o_threshold`, 708.39…, down
/// to the next multiple of 1/64); beyond it, and for NaN, a lane takes the
/// platform's `exp`.
const EXP_MAX: f64 = 708.375;

/// `ln x` per lane, within one ulp of the platform's: fdlibm's `__ieee754_log`
/// (`x = 2^k (1 + f)` with `1 + f` in `[√2/2, √2)`, `s = f / (2 + f)`, and
/// `ln(1 + f) = f − f²/2 + s (f²/2 + R(s²))`), every lane on one path; zero,
/// subnormal, negative and non-finite lanes take the platform's `ln`.
#[inline(always)]
pub fn ln(x: V4) -> V4 {
    let bits: [u64; LANES] = each(|i| x.0[i].to_bits());
    // The high word moved so that the mantissa's cut falls at √2/2 (fdlibm's
    // `hx += 0x3ff00000 - 0x3fe6a09e`).
    let high: [u64; LANES] = each(|i| (bits[i] >> 32) + (0x3ff0_0000 - 0x3fe6_a09e));
    let k = V4(each(|i| ((high[i] >> 20) as i64 - 0x3ff) as f64));
    let m = V4(each(|i| {
        f64::from_bits((((high[i] & 0x000f_ffff) + 0x3fe6_a09e) << 32) | (bits[i] & 0xffff_ffff))
    }));
    let f = m - 1.0;
    let hfsq = 0.5 * f * f;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (LG2 + w * (LG4 + w * LG6));
    let t2 = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7)));
    let r = t2 + t1;
    let mut out = (s * (hfsq + r) + k * LN2_LO - hfsq + f + k * LN2_HI).0;
    if !x.0.iter().all(|&v| v.is_normal() && v > 0.0) {
        special_lanes(&x, &mut out, |v| v.is_normal() && v > 0.0, f64::ln);
    }
    V4(out)
}

/// `e^x` per lane, within one ulp of the platform's: fdlibm's
/// `__ieee754_exp` (`x = k ln 2 + r`, `|r| ≤ ln 2 / 2`, `e^r` by its rational
/// approximation, scaled by `2^k`), every lane on one path (`k = 0` below
/// `ln 2 / 2` as fdlibm's branches give it); lanes beyond ±708.375 (`EXP_MAX`) and
/// NaN take the platform's `exp`.
#[inline(always)]
pub fn exp(x: V4) -> V4 {
    let half = V4(each(|i| 0.5f64.copysign(x.0[i])));
    let k = V4(each(|i| (INV_LN2 * x.0[i] + half.0[i]).trunc()));
    let hi = x - k * LN2_HI;
    let lo = k * LN2_LO;
    let r = hi - lo;
    let rr = r * r;
    let c = r - rr * (P1 + rr * (P2 + rr * (P3 + rr * (P4 + rr * P5))));
    let y = 1.0 + (r * c / (2.0 - c) - lo + hi);
    // 2^k for |k| ≤ 1022, a normal number: one rounding, as fdlibm's scalbn.
    let scale = V4(each(|i| {
        f64::from_bits(((k.0[i] as i64).wrapping_add(0x3ff) as u64) << 52)
    }));
    let mut out = (y * scale).0;
    if !x.0.iter().all(|&v| in_exp_range(v)) {
        special_lanes(&x, &mut out, in_exp_range, f64::exp);
    }
    V4(out)
}

/// Whether `|v|` is below [`EXP_MAX`] (false for NaN).
#[inline(always)]
fn in_exp_range(v: f64) -> bool {
    v.abs() < EXP_MAX
}

/// The lanes outside a vector path's range (`!in_range`), by the platform's
/// function `f`.
#[cold]
#[inline(never)]
fn special_lanes(
    x: &V4,
    out: &mut [f64; LANES],
    in_range: impl Fn(f64) -> bool,
    f: impl Fn(f64) -> f64,
) {
    for (o, &v) in out.iter_mut().zip(&x.0) {
        if !in_range(v) {
            *o = f(v);
        }
    }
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

    /// The worst distance in ulps of `vector` from `scalar` over `points`,
    /// four at a time, and where.
    fn worst_of(
        points: impl Iterator<Item = f64>,
        vector: impl Fn(V4) -> V4,
        scalar: impl Fn(f64) -> f64,
    ) -> (f64, f64) {
        let mut worst = (0.0_f64, 0.0);
        let xs: Vec<f64> = points.collect();
        for chunk in xs.chunks(LANES) {
            let mut v = [1.0; LANES];
            v[..chunk.len()].copy_from_slice(chunk);
            let out = vector(V4(v));
            for (i, &x) in chunk.iter().enumerate() {
                let d = ulps(out.0[i], scalar(x));
                if d > worst.0 {
                    worst = (d, x);
                }
            }
        }
        worst
    }

    #[test]
    fn ln_within_one_ulp_of_the_platform() {
        // Error norms of a step controller span many decades; near 1 the
        // result cancels most.
        let mut seed = 3;
        let log_uniform = (0..400_000).map(|_| 10f64.powf(-307.0 + 615.0 * uniform(&mut seed)));
        let (worst, at) = worst_of(log_uniform, ln, f64::ln);
        assert!(worst <= 1.0, "log-uniform: {worst} ulp at {at}");
        let near_one = (0..400_000).map(|_| 0.5 + 1.5 * uniform(&mut seed));
        let (worst, at) = worst_of(near_one, ln, f64::ln);
        assert!(worst <= 1.0, "near 1: {worst} ulp at {at}");
        let ones = [
            1.0,
            f64::from_bits(1f64.to_bits() + 1),
            f64::from_bits(1f64.to_bits() - 1),
        ];
        let (worst, at) = worst_of(ones.into_iter(), ln, f64::ln);
        assert!(worst <= 1.0, "next to 1: {worst} ulp at {at}");
        assert_eq!(ln(V4::splat(1.0)).0[0].to_bits(), 0.0f64.to_bits());
        // Off the vector path: the platform's values exactly.
        let special = V4([0.0, 1e-310, -2.0, f64::INFINITY]);
        let out = ln(special);
        assert_eq!(out.0[0], f64::NEG_INFINITY);
        assert_eq!(out.0[1], 1e-310f64.ln());
        assert!(out.0[2].is_nan());
        assert_eq!(out.0[3], f64::INFINITY);
        assert!(ln(V4([f64::NAN, 2.0, 3.0, 4.0])).0[0].is_nan());
    }

    #[test]
    fn exp_within_one_ulp_of_the_platform() {
        let mut seed = 5;
        for span in [1e-6, 0.35, 1.0, 10.0, 708.0] {
            let points = (0..250_000).map(|_| (2.0 * uniform(&mut seed) - 1.0) * span);
            let (worst, at) = worst_of(points, exp, f64::exp);
            assert!(worst <= 1.0, "span {span}: {worst} ulp at {at}");
        }
        // Where fdlibm's reduction changes branch: |x| = ln 2 / 2 and 3 ln 2 / 2.
        let ln2 = std::f64::consts::LN_2;
        let edges = [0.5 * ln2, 1.5 * ln2, -0.5 * ln2, -1.5 * ln2, 1e-30, -1e-30]
            .into_iter()
            .flat_map(|x: f64| {
                [
                    x,
                    f64::from_bits(x.to_bits() + 1),
                    f64::from_bits(x.to_bits() - 1),
                ]
            });
        let (worst, at) = worst_of(edges, exp, f64::exp);
        assert!(worst <= 1.0, "branch edges: {worst} ulp at {at}");
        assert_eq!(exp(V4::splat(0.0)).0[0], 1.0);
        // Off the vector path: the platform's values exactly.
        let special = V4([710.0, -746.0, f64::NEG_INFINITY, -708.5]);
        let out = exp(special);
        assert_eq!(out.0[0], f64::INFINITY);
        assert_eq!(out.0[1], 0.0);
        assert_eq!(out.0[2], 0.0);
        assert_eq!(out.0[3], (-708.5f64).exp());
        assert!(exp(V4([f64::NAN, 2.0, 3.0, 4.0])).0[0].is_nan());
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
