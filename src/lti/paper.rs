//! Frequency-domain analysis of the ESO-based sliding-mode loop (docs/model.md §5).
//!
//! Two descriptions of the same loop, side by side:
//!
//! * the paper's transfer functions (eqs 50, 53, 60, 61, A31), derived under the
//!   assumption that the true sliding variable obeys `s' = -K sat(s) + x̃3`;
//! * the **exact linearisation** of the loop as implemented: plant + observer +
//!   integral state + control law with both `sat` replaced by their linear region
//!   (`σ = (y - x̂1)/εo`, `sat(ŝ) = ŝ/εc`), as a state-space model
//!   `x' = A x + B d`, `e = C x`. Its response `C (jωI - A)⁻¹ B` is what a small
//!   sinusoidal disturbance produces in simulation.
//!
//! The frequency response is evaluated here by one complex LU solve per
//! frequency (nalgebra); the poles are the eigenvalues of `A`.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::Serialize;

/// The parameters of one channel's loop.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LoopParams {
    /// Observer gains.
    pub l1: f64,
    /// Observer gains.
    pub l2: f64,
    /// Observer gains.
    pub l3: f64,
    /// Observer boundary layer.
    pub eps_o: f64,
    /// Switching gain.
    pub k: f64,
    /// Reaching-law boundary layer.
    pub eps_c: f64,
    /// Surface weight `c1`.
    pub c1: f64,
    /// Surface integral weight `c2`; `None` for the PD surface (ESO-based SMC).
    pub c2: Option<f64>,
    /// Nominal input gain of the controller.
    pub b0: f64,
}

impl LoopParams {
    /// Parameters with gains from the observer bandwidth `a` (eq 21).
    pub fn from_bandwidth(
        a: f64,
        k: f64,
        eps_o: f64,
        eps_c: f64,
        c1: f64,
        c2: Option<f64>,
    ) -> Self {
        LoopParams {
            l1: 3.0 * a * eps_o,
            l2: 3.0 * a * a * eps_o,
            l3: a * a * a * eps_o,
            eps_o,
            k,
            eps_c,
            c1,
            c2,
            b0: 1.0,
        }
    }

    /// From a scenario channel's parameters.
    pub fn from_channel(p: &crate::scenario::SlidingModeParams) -> Self {
        LoopParams {
            l1: p.l[0],
            l2: p.l[1],
            l3: p.l[2],
            eps_o: p.eps_o,
            k: p.k,
            eps_c: p.eps_c,
            c1: p.c1,
            c2: p.c2,
            b0: p.b0,
        }
    }
}

/// The linear part of the plant channel around the operating point:
/// `x2' = b u + f1 x1 + f2 x2 + d`. The exact linearisation of docs/model.md §5
/// uses `f1 = f2 = 0, b = b0`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LinearPlant {
    /// True input gain `b`.
    pub b: f64,
    /// `∂f/∂x1`.
    pub f1: f64,
    /// `∂f/∂x2`.
    pub f2: f64,
}

impl LinearPlant {
    /// `x2' = b0 u + d`: the plant the paper's analysis assumes.
    pub fn nominal(b0: f64) -> Self {
        LinearPlant {
            b: b0,
            f1: 0.0,
            f2: 0.0,
        }
    }
}

/// A single-input single-output state-space model `x' = A x + B w`, `y = C x`.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    /// `A` (n×n).
    pub a: DMatrix<f64>,
    /// `B` (n).
    pub b: DVector<f64>,
    /// `C` (n, as a column).
    pub c: DVector<f64>,
    /// State names, in order.
    pub states: Vec<&'static str>,
}

impl StateSpace {
    /// `C (jωI - A)⁻¹ B` at angular frequency `omega` (rad/s).
    pub fn response(&self, omega: f64) -> Complex64 {
        let n = self.a.nrows();
        let j = Complex64::new(0.0, omega);
        let m = DMatrix::from_fn(n, n, |r, c| {
            let diag = if r == c { j } else { Complex64::new(0.0, 0.0) };
            diag - Complex64::new(self.a[(r, c)], 0.0)
        });
        let rhs = DVector::from_iterator(n, self.b.iter().map(|&v| Complex64::new(v, 0.0)));
        match m.lu().solve(&rhs) {
            Some(x) => x.iter().zip(self.c.iter()).map(|(xi, &ci)| xi * ci).sum(),
            // jω is an eigenvalue of A: the response is unbounded there.
            None => Complex64::new(f64::INFINITY, 0.0),
        }
    }

    /// Most sweeps of the Schur iteration in [`Self::poles`] (it converges
    /// in a few dozen on every loop here).
    pub const SCHUR_ITERATIONS: usize = 10_000;

    /// The eigenvalues of `A` (the closed-loop poles), sorted by real part,
    /// then imaginary part. When `A` is not finite, or the Schur iteration
    /// does not converge within [`Self::SCHUR_ITERATIONS`] sweeps (entries
    /// of extreme magnitude, 1e150 and beyond), every pole is NaN, which the
    /// callers report as a result that is not finite instead of waiting for
    /// ever.
    pub fn poles(&self) -> Vec<Complex64> {
        let n = self.a.nrows();
        let nan = || vec![Complex64::new(f64::NAN, f64::NAN); n];
        if !self.a.iter().all(|v| v.is_finite()) {
            return nan();
        }
        let Some(schur) =
            nalgebra::linalg::Schur::try_new(self.a.clone(), f64::EPSILON, Self::SCHUR_ITERATIONS)
        else {
            return nan();
        };
        let mut p: Vec<Complex64> = schur.complex_eigenvalues().iter().copied().collect();
        p.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
        p
    }
}

/// The exact linearisation of the implemented loop, input `d`, output `e = x1`
/// (reference zero). States `[x1, x2, x̂1, x̂2, x̂3, z]`, without `z` for the PD
/// surface:
///
/// ```text
/// σ  = (x1 - x̂1)/εo
/// ŝ  = x̂2 + l1 σ + c1 x̂1 + c2 z
/// ū  = -(K/εc) ŝ - (l2 + c1 l1) σ - c1 x̂2 - c2 x̂1
/// u  = (ū - x̂3)/b0
/// x1' = x2,  x2' = b u + f1 x1 + f2 x2 + d
/// x̂1' = x̂2 + l1 σ,  x̂2' = x̂3 + l2 σ + b0 u,  x̂3' = l3 σ,  z' = x̂1
/// ```
pub fn exact_linearisation(p: &LoopParams, plant: &LinearPlant) -> StateSpace {
    let pid = p.c2.is_some();
    let c2 = p.c2.unwrap_or(0.0);
    let n = if pid { 6 } else { 5 };
    let kk = p.k / p.eps_c;
    // Each signal as a row vector over the states.
    let row = |entries: &[(usize, f64)]| {
        let mut v = DVector::zeros(n);
        for &(i, x) in entries {
            v[i] += x;
        }
        v
    };
    let sigma = row(&[(0, 1.0 / p.eps_o), (2, -1.0 / p.eps_o)]);
    let mut s_hat = row(&[(3, 1.0), (2, p.c1)]) + &sigma * p.l1;
    if pid {
        s_hat[5] += c2;
    }
    let u_bar = &s_hat * (-kk) - &sigma * (p.l2 + p.c1 * p.l1) + row(&[(3, -p.c1), (2, -c2)]);
    let u = (u_bar - row(&[(4, 1.0)])) / p.b0;
    let mut a = DMatrix::zeros(n, n);
    let mut set = |i: usize, v: &DVector<f64>| a.row_mut(i).copy_from(&v.transpose());
    set(0, &row(&[(1, 1.0)]));
    set(1, &(&u * plant.b + row(&[(0, plant.f1), (1, plant.f2)])));
    set(2, &(row(&[(3, 1.0)]) + &sigma * p.l1));
    set(3, &(row(&[(4, 1.0)]) + &sigma * p.l2 + &u * p.b0));
    set(4, &(&sigma * p.l3));
    if pid {
        set(5, &row(&[(2, 1.0)]));
    }
    let mut states = vec!["x1", "x2", "xhat1", "xhat2", "xhat3"];
    if pid {
        states.push("z");
    }
    StateSpace {
        a,
        b: row(&[(1, 1.0)]),
        c: row(&[(0, 1.0)]),
        states,
    }
}

/// A polynomial in `p`, coefficients from the highest power down.
fn poly(coeffs: &[f64], s: Complex64) -> Complex64 {
    coeffs
        .iter()
        .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * s + c)
}

/// The paper's transfer functions of one controller at `p = jω` (docs/model.md §5).
pub struct PaperModel {
    p: LoopParams,
}

impl PaperModel {
    /// The model for `params`.
    pub fn new(params: LoopParams) -> Self {
        PaperModel { p: params }
    }

    fn po(&self, s: Complex64) -> Complex64 {
        let p = &self.p;
        poly(&[p.eps_o, p.l1, p.l2, p.l3], s)
    }

    fn tracking_part(&self, s: Complex64) -> Complex64 {
        let p = &self.p;
        poly(&[p.eps_o, p.l1, p.l2, 0.0], s)
    }

    /// `x̂3/x3 = l3 / Po(p)` (A31).
    pub fn x3hat_over_x3(&self, omega: f64) -> Complex64 {
        let s = Complex64::new(0.0, omega);
        self.p.l3 / self.po(s)
    }

    /// `x̃3/x3 = (εo p³ + l1 p² + l2 p) / Po(p)` (eq 50).
    pub fn x3err_over_x3(&self, omega: f64) -> Complex64 {
        let s = Complex64::new(0.0, omega);
        self.tracking_part(s) / self.po(s)
    }

    /// `s/x3 = (εo p³ + l1 p² + l2 p) / (Po(p) (p + K/εc))` (eq 53).
    pub fn s_over_x3(&self, omega: f64) -> Complex64 {
        let s = Complex64::new(0.0, omega);
        self.tracking_part(s) / (self.po(s) * (s + self.p.k / self.p.eps_c))
    }

    /// `e/s`: `p/(p² + c1 p + c2)` (PID, eq 57) or `1/(p + c1)` (PD).
    pub fn e_over_s(&self, omega: f64) -> Complex64 {
        let s = Complex64::new(0.0, omega);
        match self.p.c2 {
            Some(c2) => s / (s * s + self.p.c1 * s + c2),
            None => 1.0 / (s + self.p.c1),
        }
    }

    /// `e/x3`: eq 60 (PIDSMC) or eq 61 (SMC), the product of eqs 53 and 57.
    pub fn e_over_x3(&self, omega: f64) -> Complex64 {
        self.s_over_x3(omega) * self.e_over_s(omega)
    }
}

/// `n` angular frequencies spaced logarithmically from `lo` to `hi` inclusive.
pub fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n < 2 {
        return vec![lo];
    }
    let (a, b) = (lo.log10(), hi.log10());
    (0..n)
        .map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64))
        .collect()
}

/// Magnitude (absolute gain) and phase (degrees, unwrapped along the grid) of a
/// response sampled on a frequency grid.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Bode {
    /// `|H(jω)|`.
    pub mag: Vec<f64>,
    /// `arg H(jω)` in degrees, unwrapped so that neighbours differ by < 180°.
    pub phase_deg: Vec<f64>,
}

impl Bode {
    /// From complex samples.
    pub fn from_response(h: &[Complex64]) -> Self {
        let mag = h.iter().map(|z| z.norm()).collect();
        let mut phase_deg: Vec<f64> = Vec::with_capacity(h.len());
        for z in h {
            let mut ph = z.arg().to_degrees();
            if let Some(&prev) = phase_deg.last() {
                while ph - prev > 180.0 {
                    ph -= 360.0;
                }
                while ph - prev < -180.0 {
                    ph += 360.0;
                }
            }
            phase_deg.push(ph);
        }
        Bode { mag, phase_deg }
    }
}

/// The first frequency in `[lo, hi]` where `|h1(jω)| = |h2(jω)|`, found on a
/// logarithmic grid and refined by bisection; `None` if the curves do not meet.
pub fn crossover(
    h1: impl Fn(f64) -> f64,
    h2: impl Fn(f64) -> f64,
    lo: f64,
    hi: f64,
) -> Option<f64> {
    let g = |w: f64| (h1(w) / h2(w)).ln();
    let grid = logspace(lo, hi, 400);
    for pair in grid.windows(2) {
        let (mut a, mut b) = (pair[0], pair[1]);
        let (ga, gb) = (g(a), g(b));
        if ga == 0.0 {
            return Some(a);
        }
        if ga.signum() != gb.signum() {
            let mut fa = ga;
            for _ in 0..100 {
                let m = (a * b).sqrt();
                let fm = g(m);
                if fm.signum() == fa.signum() {
                    a = m;
                    fa = fm;
                } else {
                    b = m;
                }
            }
            return Some((a * b).sqrt());
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_polynomial_expansion_matches_a1_to_a4() {
        // Po(p)(p + K/εc) = εo p⁴ + A1 p³ + A2 p² + A3 p + A4 (docs/model.md §5).
        let p = LoopParams::from_bandwidth(30.0, 20.0, 0.7, 1.3, 5.0, Some(2.5));
        let m = PaperModel::new(p);
        let kk = p.k / p.eps_c;
        let a = [
            p.eps_o,
            p.l1 + p.k * p.eps_o / p.eps_c,
            p.l2 + p.k * p.l1 / p.eps_c,
            p.l3 + p.k * p.l2 / p.eps_c,
            p.k * p.l3 / p.eps_c,
        ];
        for w in [0.3, 4.0, 70.0] {
            let s = Complex64::new(0.0, w);
            let lhs = m.po(s) * (s + kk);
            let rhs = poly(&a, s);
            assert!((lhs - rhs).norm() < 1e-9 * rhs.norm());
        }
    }

    #[test]
    fn observer_poles_are_at_minus_a() {
        let p = LoopParams::from_bandwidth(15.0, 50.0, 1.0, 1.0, 5.0, None);
        let ss = exact_linearisation(&p, &LinearPlant::nominal(1.0));
        let poles = ss.poles();
        // SMC: -K/εc, -a (×3), -c1.
        let near = |z: f64, tol: f64| {
            poles
                .iter()
                .filter(|q| (q.re - z).abs() < tol && q.im.abs() < tol)
                .count()
        };
        assert_eq!(near(-50.0, 1e-6), 1);
        assert_eq!(near(-5.0, 1e-6), 1);
        // The triple pole splits numerically by ~1e-3 (a defective eigenvalue).
        assert_eq!(near(-15.0, 1e-2), 3);
    }
}
