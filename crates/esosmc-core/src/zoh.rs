//! Exact zero-order-hold discretisation of the observer's linear part.
//!
//! Inside the boundary layer (`|y - x̂1| ≤ εo`) the observer of [`crate::eso`]
//! is linear:
//!
//! ```text
//! x̂' = F x̂ + g_y y + g_u u,
//!
//!     | -l1/εo  1  0 |         | l1/εo |         | 0  |
//! F = | -l2/εo  0  1 |,  g_y = | l2/εo |,  g_u = | b0 |
//!     | -l3/εo  0  0 |         | l3/εo |         | 0  |
//! ```
//!
//! With `y` and `u` held over a sample of length `Ts`, the exact solution is
//! `x̂[k+1] = Φ x̂[k] + γ_y y[k] + γ_u u[k]`, with
//! `exp([[F, G], [0, 0]] Ts) = [[Φ, Γ], [0, I]]`, `Γ = [γ_y γ_u]`.
//!
//! Outside the layer σ = ±1 is held, and the observer is the integrator chain
//! `x̂' = A0 x̂ + w`, `w = (l1 σ, l2 σ + b0 u, l3 σ)`, whose exact step is
//!
//! ```text
//! x̂1 += Ts x̂2 + Ts²/2 x̂3 + Ts w1 + Ts²/2 w2 + Ts³/6 w3
//! x̂2 += Ts x̂3 + Ts w2 + Ts²/2 w3
//! x̂3 += Ts w3
//! ```
//!
//! Both are exact for their region; forward Euler (the default `update`) is the
//! first-order truncation of either. The matrix exponential is computed once, at
//! construction, by scaling and squaring of a Taylor series on a 5×5 array.

use crate::eso::{EsoGains, EsoState};
use crate::{positive, ConfigError, Float};

type M5<T> = [[T; 5]; 5];

fn zeros<T: Float>() -> M5<T> {
    [[T::zero(); 5]; 5]
}

fn identity<T: Float>() -> M5<T> {
    let mut m = zeros();
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            if i == j {
                *v = T::one();
            }
        }
    }
    m
}

fn matmul<T: Float>(a: &M5<T>, b: &M5<T>) -> M5<T> {
    let mut c = zeros();
    for (ci, ai) in c.iter_mut().zip(a) {
        for (j, cij) in ci.iter_mut().enumerate() {
            *cij = ai.iter().zip(b).fold(T::zero(), |acc, (aik, bk)| {
                acc + *aik * bk.get(j).copied().unwrap_or_else(T::zero)
            });
        }
    }
    c
}

fn add_scaled<T: Float>(acc: &mut M5<T>, m: &M5<T>, s: T) {
    for (ra, rm) in acc.iter_mut().zip(m) {
        for (a, v) in ra.iter_mut().zip(rm) {
            *a = *a + *v * s;
        }
    }
}

/// `exp(m)` by scaling and squaring: `exp(m) = exp(m / 2^s)^(2^s)` with
/// `‖m‖∞ / 2^s ≤ 1/2` and an 18-term Taylor series for the scaled matrix.
fn expm<T: Float>(m: &M5<T>) -> M5<T> {
    let norm = m.iter().fold(T::zero(), |acc, row| {
        acc.max(row.iter().fold(T::zero(), |s, v| s + v.abs()))
    });
    let half = T::one() / (T::one() + T::one());
    let mut scale = T::one();
    let mut squarings = 0u32;
    while norm * scale > half && squarings < 200 {
        scale = scale * half;
        squarings += 1;
    }
    let mut scaled = *m;
    for row in scaled.iter_mut() {
        for v in row.iter_mut() {
            *v = *v * scale;
        }
    }
    let mut result = identity();
    let mut term = identity();
    let mut k = T::one();
    for _ in 0..18 {
        term = matmul(&term, &scaled);
        let mut t = term;
        for row in t.iter_mut() {
            for v in row.iter_mut() {
                *v = *v / k;
            }
        }
        term = t;
        add_scaled(&mut result, &term, T::one());
        k = k + T::one();
    }
    for _ in 0..squarings {
        result = matmul(&result, &result);
    }
    result
}

/// The observer discretised exactly for a zero-order hold of period `Ts`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZohObserver<T> {
    gains: EsoGains<T>,
    b0: T,
    ts: T,
    phi: [[T; 3]; 3],
    gamma_y: [T; 3],
    gamma_u: [T; 3],
}

impl<T: Float> ZohObserver<T> {
    /// Discretises the observer `gains` with nominal input gain `b0` for the
    /// sample period `ts` (finite, positive). Refused if the result is not
    /// finite.
    pub fn new(gains: EsoGains<T>, b0: T, ts: T) -> Result<Self, ConfigError> {
        let ts = positive(ts, "sample_period")?;
        if !b0.is_finite() {
            return Err(ConfigError::NotFinite("b0"));
        }
        let e = gains.eps_o();
        let (l1, l2, l3) = (gains.l1() / e, gains.l2() / e, gains.l3() / e);
        let (o, z) = (T::one(), T::zero());
        let aug: M5<T> = [
            [-l1, o, z, l1, z],
            [-l2, z, o, l2, b0],
            [-l3, z, z, l3, z],
            [z, z, z, z, z],
            [z, z, z, z, z],
        ];
        let mut scaled = aug;
        for row in scaled.iter_mut() {
            for v in row.iter_mut() {
                *v = *v * ts;
            }
        }
        let ex = expm(&scaled);
        let mut phi = [[T::zero(); 3]; 3];
        let mut gamma_y = [T::zero(); 3];
        let mut gamma_u = [T::zero(); 3];
        for (i, row) in ex.iter().take(3).enumerate() {
            if let (Some(p), Some(gy), Some(gu)) =
                (phi.get_mut(i), gamma_y.get_mut(i), gamma_u.get_mut(i))
            {
                for (pj, v) in p.iter_mut().zip(row.iter()) {
                    *pj = *v;
                }
                *gy = row.get(3).copied().unwrap_or_else(T::nan);
                *gu = row.get(4).copied().unwrap_or_else(T::nan);
            }
        }
        let finite = phi
            .iter()
            .flatten()
            .chain(&gamma_y)
            .chain(&gamma_u)
            .all(|v| v.is_finite());
        if !finite {
            return Err(ConfigError::NotFinite("discretised observer"));
        }
        Ok(ZohObserver {
            gains,
            b0,
            ts,
            phi,
            gamma_y,
            gamma_u,
        })
    }

    /// The sample period.
    pub fn period(&self) -> T {
        self.ts
    }

    /// `Φ` (row-major).
    pub fn phi(&self) -> &[[T; 3]; 3] {
        &self.phi
    }

    /// The estimates one period later, for measurement `y` and input `u` held
    /// over the period (see the module documentation for the two regions).
    pub fn step(&self, x: &EsoState<T>, y: T, u: T) -> EsoState<T> {
        let err = y - x.x1;
        if err.abs() <= self.gains.eps_o() {
            self.step_linear(x, y, u)
        } else {
            let sigma = if err > T::zero() { T::one() } else { -T::one() };
            let w1 = self.gains.l1() * sigma;
            let w2 = self.gains.l2() * sigma + self.b0 * u;
            let w3 = self.gains.l3() * sigma;
            let h = self.ts;
            let two = T::one() + T::one();
            let six = two * (two + T::one());
            let (h2, h3) = (h * h / two, h * h * h / six);
            EsoState {
                x1: x.x1 + h * x.x2 + h2 * x.x3 + h * w1 + h2 * w2 + h3 * w3,
                x2: x.x2 + h * x.x3 + h * w2 + h2 * w3,
                x3: x.x3 + h * w3,
            }
        }
    }

    /// The exact step of the linear observer (no saturation), whatever the
    /// innovation: `x̂[k+1] = Φ x̂[k] + γ_y y[k] + γ_u u[k]`. The step of a
    /// linear ESO (ADRC).
    pub fn step_linear(&self, x: &EsoState<T>, y: T, u: T) -> EsoState<T> {
        {
            let v = [x.x1, x.x2, x.x3];
            let row = |i: usize| -> T {
                let p = self.phi.get(i).copied().unwrap_or([T::nan(); 3]);
                let acc = p
                    .iter()
                    .zip(v.iter())
                    .fold(T::zero(), |a, (pi, vi)| a + *pi * *vi);
                acc + self.gamma_y.get(i).copied().unwrap_or_else(T::nan) * y
                    + self.gamma_u.get(i).copied().unwrap_or_else(T::nan) * u
            };
            EsoState {
                x1: row(0),
                x2: row(1),
                x3: row(2),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_a_nilpotent_chain_is_its_finite_series() {
        // exp of the integrator chain with step h: [[1,h,h²/2],[0,1,h],[0,0,1]].
        let h = 0.3_f64;
        let mut m = zeros();
        m[0][1] = h;
        m[1][2] = h;
        let e = expm(&m);
        assert!((e[0][1] - h).abs() < 1e-15);
        assert!((e[0][2] - h * h / 2.0).abs() < 1e-15);
        assert!((e[2][2] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn expm_of_a_diagonal_is_elementwise_exp() {
        let mut m = zeros();
        for (i, v) in [-40.0_f64, -3.0, 0.5, 2.0, -0.01].iter().enumerate() {
            m[i][i] = *v;
        }
        let e = expm(&m);
        for (i, v) in [-40.0_f64, -3.0, 0.5, 2.0, -0.01].iter().enumerate() {
            assert!((e[i][i] - v.exp()).abs() < 1e-13 * v.exp().max(1.0), "{i}");
        }
    }

    #[test]
    fn zoh_matches_many_small_euler_steps() {
        // Inside the layer with y, u held, the exact step equals the limit of
        // many tiny Euler steps of the linear observer.
        let g = EsoGains::from_bandwidth(15.0_f64, 1.0).unwrap();
        let ts = 0.01;
        let zoh = ZohObserver::new(g, 1.0, ts).unwrap();
        let x0 = EsoState {
            x1: 0.1,
            x2: -0.3,
            x3: 2.0,
        };
        let (y, u) = (0.15, 0.7);
        let exact = zoh.step(&x0, y, u);
        let mut x = x0;
        let n = 200_000;
        for _ in 0..n {
            let sigma = (y - x.x1) / g.eps_o();
            let d = g.derivative(&x, sigma, 1.0, u);
            let h = ts / n as f64;
            x = EsoState {
                x1: x.x1 + h * d.x1,
                x2: x.x2 + h * d.x2,
                x3: x.x3 + h * d.x3,
            };
        }
        assert!((exact.x1 - x.x1).abs() < 1e-6);
        assert!((exact.x2 - x.x2).abs() < 1e-5);
        assert!((exact.x3 - x.x3).abs() < 1e-4);
    }
}
