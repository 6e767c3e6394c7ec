//! Classical stability margins of a loop transfer function `L(s)`, with the
//! negative-feedback convention: the closed loop is `1 + L(s) = 0`.
//!
//! * A **phase crossover** is a frequency `ω_pc ≥ 0` where `L(jω)` is real and
//!   negative (`arg L = -180°` modulo 360°). Its gain margin is
//!   `GM = 1 / |L(jω_pc)|`, in dB `-20 log10 |L(jω_pc)|`: the factor by which
//!   the loop gain may be multiplied before a closed-loop pole reaches the
//!   imaginary axis at `jω_pc`.
//! * A **gain crossover** is a frequency `ω_gc > 0` where `|L(jω)| = 1`. Its
//!   phase margin is `PM = (arg L(jω_gc) mod 360°) - 180°`, in `[-180°, 180°)`.
//!
//! The reported margins follow python-control's `stability_margins` (and
//! MATLAB's `margin`): the gain margin nearest to 0 dB (smallest `|ln GM|`) and
//! the phase margin smallest in magnitude. A loop that crosses -180° both below
//! and above its gain crossover (conditionally stable, as every loop with an
//! integrating observer on a double integrator is) has a gain margin below
//! 0 dB (reducing the gain destabilises it) and one above; both are kept:
//! for a real factor `k > 0`, the poles of `1 + k L` cross the imaginary axis
//! only where `L(jω) = -1/k`, so the closed loop keeps its number of unstable
//! poles for every `k` strictly between the largest gain margin below 1 and
//! the smallest above 1.
//!
//! Crossings are located on a logarithmic grid of [`PER_DECADE`] points per
//! decade over a range that covers every pole of the loop and of the closed
//! loop by four decades on each side (extended upwards until `|L| < 1e-4`),
//! and refined by bisection to machine precision. Two crossings closer than the
//! grid spacing (a ratio of 1.2 % in frequency) can be missed; a tangency
//! (a curve that touches -180° or 0 dB without crossing) is not a crossing.

use crate::lti::paper::StateSpace;
use num_complex::Complex64;
use serde::Serialize;

/// Grid points per decade of the crossing search.
pub const PER_DECADE: usize = 200;

/// One phase crossover: `arg L(jω) = -180°`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PhaseCrossover {
    /// `ω_pc` (rad/s).
    pub omega_rad_s: f64,
    /// `-20 log10 |L(jω_pc)|` (dB).
    pub gain_margin_db: f64,
}

/// One gain crossover: `|L(jω)| = 1`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GainCrossover {
    /// `ω_gc` (rad/s).
    pub omega_rad_s: f64,
    /// `(arg L(jω_gc) mod 360°) - 180°` (degrees).
    pub phase_margin_deg: f64,
}

/// The classical margins of one loop. `None` where there is no crossing (an
/// infinite margin).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Margins {
    /// The gain margin nearest to 0 dB, `-20 log10 |L(jω_pc)|` (dB).
    pub gain_margin_db: Option<f64>,
    /// The phase crossover frequency `ω_pc` of that gain margin (rad/s): where
    /// `arg L = -180°`.
    pub phase_crossover_rad_s: Option<f64>,
    /// The phase margin smallest in magnitude (degrees).
    pub phase_margin_deg: Option<f64>,
    /// The gain crossover frequency `ω_gc` of that phase margin (rad/s): where
    /// `|L| = 1`.
    pub gain_crossover_rad_s: Option<f64>,
    /// The smallest gain margin above 0 dB: how far the loop gain may grow.
    pub upper_gain_margin_db: Option<f64>,
    /// The largest gain margin below 0 dB: how far the loop gain may shrink
    /// (negative dB).
    pub lower_gain_margin_db: Option<f64>,
    /// Every phase crossover found, by frequency.
    pub phase_crossovers: Vec<PhaseCrossover>,
    /// Every gain crossover found, by frequency.
    pub gain_crossovers: Vec<GainCrossover>,
}

/// The root of `f` between `a < b` (with `f(a)`, `f(b)` of opposite signs) by
/// bisection in `ln ω`, to the last bit.
fn bisect(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let mut fa = f(a);
    for _ in 0..200 {
        let m = (a * b).sqrt();
        if m <= a || m >= b {
            break;
        }
        let fm = f(m);
        if fm == 0.0 {
            return m;
        }
        if (fm > 0.0) == (fa > 0.0) {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    // The end nearer the root.
    if f(a).abs() <= f(b).abs() {
        a
    } else {
        b
    }
}

/// `(arg z in degrees) mod 360 - 180`, in `[-180, 180)`.
fn phase_margin_of(z: Complex64) -> f64 {
    z.arg().to_degrees().rem_euclid(360.0) - 180.0
}

/// The margins of `L(jω) = h(ω)` over `lo ≤ ω ≤ hi` (and `ω = 0` if `L(0)` is
/// finite, real and negative), searched on a grid of [`PER_DECADE`] points
/// per decade.
pub fn margins_of(h: &dyn Fn(f64) -> Complex64, lo: f64, hi: f64) -> Margins {
    let decades = (hi / lo).log10().max(0.0);
    let n = ((decades * PER_DECADE as f64).ceil() as usize).max(2);
    let grid: Vec<f64> = (0..=n)
        .map(|i| lo * (hi / lo).powf(i as f64 / n as f64))
        .collect();
    let values: Vec<Complex64> = grid.iter().map(|&w| h(w)).collect();
    let mut phase = Vec::new();
    let mut gain = Vec::new();
    let h0 = h(0.0);
    if h0.is_finite() && h0.re < 0.0 && h0.im == 0.0 {
        phase.push(PhaseCrossover {
            omega_rad_s: 0.0,
            gain_margin_db: -20.0 * h0.norm().log10(),
        });
    }
    let im = |w: f64| h(w).im;
    let log_mag = |w: f64| h(w).norm().ln();
    for i in 0..n {
        let (wa, wb) = (grid[i], grid[i + 1]);
        let (za, zb) = (values[i], values[i + 1]);
        if !(za.is_finite() && zb.is_finite()) {
            continue;
        }
        if za.im == 0.0 || ((za.im > 0.0) != (zb.im > 0.0) && zb.im != 0.0) {
            let w = if za.im == 0.0 {
                wa
            } else {
                bisect(&im, wa, wb)
            };
            let z = h(w);
            if z.is_finite() && z.re < 0.0 && z.norm() > 0.0 {
                phase.push(PhaseCrossover {
                    omega_rad_s: w,
                    gain_margin_db: -20.0 * z.norm().log10(),
                });
            }
        }
        let (ga, gb) = (za.norm().ln(), zb.norm().ln());
        if ga == 0.0 || ((ga > 0.0) != (gb > 0.0) && gb != 0.0) {
            let w = if ga == 0.0 {
                wa
            } else {
                bisect(&log_mag, wa, wb)
            };
            gain.push(GainCrossover {
                omega_rad_s: w,
                phase_margin_deg: phase_margin_of(h(w)),
            });
        }
    }
    let nearest = phase
        .iter()
        .min_by(|a, b| a.gain_margin_db.abs().total_cmp(&b.gain_margin_db.abs()));
    let smallest_pm = gain.iter().min_by(|a, b| {
        a.phase_margin_deg
            .abs()
            .total_cmp(&b.phase_margin_deg.abs())
    });
    let upper = phase
        .iter()
        .map(|p| p.gain_margin_db)
        .filter(|&g| g > 0.0)
        .min_by(f64::total_cmp);
    let lower = phase
        .iter()
        .map(|p| p.gain_margin_db)
        .filter(|&g| g < 0.0)
        .max_by(f64::total_cmp);
    Margins {
        gain_margin_db: nearest.map(|p| p.gain_margin_db),
        phase_crossover_rad_s: nearest.map(|p| p.omega_rad_s),
        phase_margin_deg: smallest_pm.map(|g| g.phase_margin_deg),
        gain_crossover_rad_s: smallest_pm.map(|g| g.omega_rad_s),
        upper_gain_margin_db: upper,
        lower_gain_margin_db: lower,
        phase_crossovers: phase,
        gain_crossovers: gain,
    }
}

/// The margins of the loop `L(s) = C (sI - A)⁻¹ B` of a state-space model
/// (strictly proper, as every loop broken at a plant input is).
///
/// The search range runs from `10⁻⁴` times the smallest non-zero magnitude
/// of an eigenvalue of `A` or of the unity-feedback closed loop
/// `A - B C` to `10⁴` times the largest, and upwards by decades while
/// `|L| ≥ 10⁻⁴` (at most to `10¹²` rad/s).
pub fn loop_margins(l: &StateSpace) -> Margins {
    let (lo, hi) = search_range(l);
    margins_of(&|w| l.response(w), lo, hi)
}

/// The frequency range [`loop_margins`] searches.
pub fn search_range(l: &StateSpace) -> (f64, f64) {
    let closed = StateSpace {
        a: &l.a - &l.b * l.c.transpose(),
        b: l.b.clone(),
        c: l.c.clone(),
        states: Vec::new(),
    };
    let scale =
        l.a.iter()
            .chain(l.b.iter())
            .chain(l.c.iter())
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(1.0);
    let mags: Vec<f64> = l
        .poles()
        .into_iter()
        .chain(closed.poles())
        .map(|p| p.norm())
        .filter(|&m| m.is_finite() && m > 1e-9 * scale)
        .collect();
    let min = mags.iter().copied().fold(f64::INFINITY, f64::min);
    let max = mags.iter().copied().fold(0.0, f64::max);
    let (mut lo, mut hi) = if mags.is_empty() {
        (1e-4, 1e4)
    } else {
        (1e-4 * min, 1e4 * max)
    };
    while hi < 1e12 && l.response(hi).norm() >= 1e-4 {
        hi *= 10.0;
    }
    if lo >= hi {
        lo = hi / 10.0;
    }
    (lo, hi)
}

/// Poles of a loop by region: `(right half plane, at the origin)`.
///
/// An integrator chain makes a multiple eigenvalue at 0, which the eigenvalue
/// solver returns split by about `(ε ‖A‖)^(1/m)` (m the multiplicity). The
/// eigenvalues within `10 (ε ‖A‖)^(1/3)` of the origin are therefore taken
/// together: when their mean is zero to within `100 m ε ‖A‖` they are a
/// multiple pole at the origin, otherwise each is classified by its real part.
/// Elsewhere a pole is in the right half plane when `Re p > 1e-9 max(1, |p|)`.
pub fn classify_poles(poles: &[Complex64], norm_a: f64) -> (usize, usize) {
    let eps = f64::EPSILON * norm_a.max(1.0);
    let radius = 10.0 * eps.cbrt();
    let near: Vec<Complex64> = poles
        .iter()
        .copied()
        .filter(|p| p.norm() < radius)
        .collect();
    let mean = near.iter().sum::<Complex64>() / near.len().max(1) as f64;
    let at_origin = !near.is_empty() && mean.norm() < 100.0 * near.len() as f64 * eps;
    let rhp = poles
        .iter()
        .filter(|p| !(at_origin && p.norm() < radius))
        .filter(|p| p.re > 1e-9 * p.norm().max(1.0))
        .count();
    (rhp, if at_origin { near.len() } else { 0 })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `L(s) = k / (s (s + 1)²)`: phase crossover at ω = 1 exactly, where
    /// `|L| = k/2`, so GM = 2/k; the gain crossover solves `ω (1 + ω²) = k`.
    #[test]
    fn closed_form_third_order_loop() {
        let k = 0.5;
        let h = |w: f64| {
            let s = Complex64::new(0.0, w);
            k / (s * (s + 1.0) * (s + 1.0))
        };
        let m = margins_of(&h, 1e-4, 1e4);
        let w_pc = m.phase_crossover_rad_s.unwrap();
        assert!((w_pc - 1.0).abs() < 1e-12, "{w_pc}");
        let gm = m.gain_margin_db.unwrap();
        assert!((gm - 20.0 * (2.0 / k).log10()).abs() < 1e-10, "{gm}");
        // ω³ + ω - k = 0, one real root.
        let w_gc = m.gain_crossover_rad_s.unwrap();
        assert!((w_gc.powi(3) + w_gc - k).abs() < 1e-12);
        // PM = 180° - 90° - 2 atan(ω_gc).
        let pm = 90.0 - 2.0 * w_gc.atan().to_degrees();
        assert!((m.phase_margin_deg.unwrap() - pm).abs() < 1e-9);
        assert_eq!(m.upper_gain_margin_db, m.gain_margin_db);
        assert_eq!(m.lower_gain_margin_db, None);
    }

    /// `L(s) = k (s + 1)² / s³` is conditionally stable: the phase starts at
    /// -270° and crosses -180° once, at ω = 1, where `|L| = 2k`: a gain margin
    /// *below* 0 dB, and no upper one.
    #[test]
    fn conditionally_stable_loop_has_a_lower_margin_only() {
        let k = 4.0;
        let h = |w: f64| {
            let s = Complex64::new(0.0, w);
            k * (s + 1.0) * (s + 1.0) / (s * s * s)
        };
        let m = margins_of(&h, 1e-4, 1e4);
        assert!((m.phase_crossover_rad_s.unwrap() - 1.0).abs() < 1e-12);
        let gm = m.gain_margin_db.unwrap();
        assert!((gm + 20.0 * (2.0 * k).log10()).abs() < 1e-10);
        assert_eq!(m.lower_gain_margin_db, Some(gm));
        assert_eq!(m.upper_gain_margin_db, None);
    }

    #[test]
    fn a_first_order_loop_has_no_phase_crossover() {
        let h = |w: f64| 10.0 / Complex64::new(1.0, w);
        let m = margins_of(&h, 1e-4, 1e4);
        assert_eq!(m.gain_margin_db, None);
        assert_eq!(m.phase_crossover_rad_s, None);
        // |L| = 1 at ω = √99, PM = 180° - atan(√99).
        let w = m.gain_crossover_rad_s.unwrap();
        assert!((w - 99f64.sqrt()).abs() < 1e-12);
        assert!((m.phase_margin_deg.unwrap() - (180.0 - w.atan().to_degrees())).abs() < 1e-9);
    }

    #[test]
    fn split_poles_at_the_origin_are_not_unstable() {
        // The eigenvalues of a triple integrator coupled to fast dynamics.
        let e = 3e-5;
        let w = Complex64::from_polar(e, std::f64::consts::TAU / 3.0);
        let poles = [
            Complex64::new(e, 0.0),
            w,
            w.conj(),
            Complex64::new(5.0, 0.0),
            Complex64::new(-90.0, 0.0),
        ];
        assert_eq!(classify_poles(&poles, 3e3), (1, 3));
        // A genuine slow unstable pole is kept.
        assert_eq!(classify_poles(&[Complex64::new(2e-5, 0.0)], 3e3), (1, 0));
    }

    #[test]
    fn a_negative_static_gain_is_a_phase_crossover_at_zero() {
        let h = |w: f64| -0.5 / Complex64::new(1.0, w);
        let m = margins_of(&h, 1e-4, 1e4);
        assert_eq!(m.phase_crossover_rad_s, Some(0.0));
        assert!((m.gain_margin_db.unwrap() - 20.0 * 2f64.log10()).abs() < 1e-12);
    }
}
