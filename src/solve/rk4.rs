//! Fixed-step classical Runge-Kutta (RK4) on fixed-size state arrays.
//!
//! Written here rather than taken from a crate (see [`crate::solve`]): the
//! method is twenty lines, the closed loop needs it on a stack array with no
//! allocation in the step, and the simulator controls exactly where steps land
//! (output samples, switches of the signals).

use crate::solve::{FixedStep, Rhs};

/// Classical RK4 as a [`FixedStep`] method ([`rk4_step`]).
#[derive(Clone, Copy, Debug)]
pub struct Rk4;

impl FixedStep for Rk4 {
    const NAME: &'static str = "rk4";
    const EVALUATIONS: u64 = 4;

    #[inline(always)]
    fn step<const N: usize, F: Rhs<N>>(f: &mut F, t: f64, dt: f64, x: &mut [f64; N]) {
        rk4_step(f, t, dt, x);
    }
}

/// One RK4 step of `x' = f(t, x)` from `t` to `t + dt`, in place:
///
/// ```text
/// k1 = f(t, x)
/// k2 = f(t + dt/2, x + dt/2 k1)
/// k3 = f(t + dt/2, x + dt/2 k2)
/// k4 = f(t + dt,   x + dt k3)
/// x ← x + dt/6 (k1 + 2 k2 + 2 k3 + k4)
/// ```
///
/// `f(t, x, dx)` writes the derivative into `dx` (see [`Rhs`]). Uses only the
/// stack.
#[inline(always)]
pub fn rk4_step<const N: usize, F: Rhs<N>>(f: &mut F, t: f64, dt: f64, x: &mut [f64; N]) {
    let mut k1 = [0.0; N];
    let mut k2 = [0.0; N];
    let mut k3 = [0.0; N];
    let mut k4 = [0.0; N];
    let mut tmp = [0.0; N];
    let h2 = 0.5 * dt;
    f.eval(t, x, &mut k1);
    for i in 0..N {
        tmp[i] = x[i] + h2 * k1[i];
    }
    f.eval(t + h2, &tmp, &mut k2);
    for i in 0..N {
        tmp[i] = x[i] + h2 * k2[i];
    }
    f.eval(t + h2, &tmp, &mut k3);
    for i in 0..N {
        tmp[i] = x[i] + dt * k3[i];
    }
    f.eval(t + dt, &tmp, &mut k4);
    let h6 = dt / 6.0;
    for i in 0..N {
        x[i] += h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrates the damped oscillator x'' + 2ζω x' + ω² x = 0, whose closed-form
    /// solution is known, over [0, 2] with n steps; returns the final error.
    fn oscillator_error(n: usize) -> f64 {
        let (w, z) = (3.0_f64, 0.2_f64);
        let wd = w * (1.0 - z * z).sqrt();
        let exact = |t: f64| (-z * w * t).exp() * ((wd * t).cos() + z * w / wd * (wd * t).sin());
        let mut x = [1.0, 0.0];
        let dt = 2.0 / n as f64;
        let mut f = |_t: f64, x: &[f64; 2], dx: &mut [f64; 2]| {
            dx[0] = x[1];
            dx[1] = -2.0 * z * w * x[1] - w * w * x[0];
        };
        for k in 0..n {
            rk4_step(&mut f, k as f64 * dt, dt, &mut x);
        }
        (x[0] - exact(2.0)).abs()
    }

    #[test]
    fn global_error_is_fourth_order() {
        let errors: Vec<f64> = [80, 160, 320, 640]
            .iter()
            .map(|&n| oscillator_error(n))
            .collect();
        for pair in errors.windows(2) {
            let order = (pair[0] / pair[1]).log2();
            assert!(
                (order - 4.0).abs() < 0.15,
                "observed order {order}, errors {errors:?}"
            );
        }
    }

    #[test]
    fn time_dependent_right_hand_side_uses_stage_times() {
        // x' = 4 t³ has x(t) = t⁴; RK4 (Simpson's rule here) is exact for cubics.
        let mut x = [0.0];
        let mut f = |t: f64, _x: &[f64; 1], dx: &mut [f64; 1]| dx[0] = 4.0 * t * t * t;
        for k in 0..10 {
            rk4_step(&mut f, k as f64 * 0.1, 0.1, &mut x);
        }
        assert!((x[0] - 1.0).abs() < 1e-14);
    }
}
