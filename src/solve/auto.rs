//! Automatic stiffness switching: Dormand–Prince 5(4) until the loop turns
//! stiff, RODAS4 from then on (`integrator = "auto"`).
//!
//! Why: a sliding-mode loop is non-stiff while it reaches the surface and
//! stiff once it sits inside the boundary layer (the law is linear there with
//! the gain `K/εc`, and the observer adds its triple pole at `−ωo`). An
//! explicit method is cheap per step but cannot take a step much longer than
//! `3.3/|λ|` for the fastest eigenvalue `λ`; an L-stable one costs more per
//! step (a Jacobian and a factorisation) but its steps follow the accuracy
//! asked for. A tune wanders through both regimes, and a user cannot know in
//! advance which gains are stiff. The idea is LSODA's (Petzold 1983), here
//! with these two methods.
//!
//! The test is Hairer's, from DOPRI5 (*Solving ODEs I*, §II.10 and its code):
//! after each accepted step the estimate `h|λ| ≈ h ‖k7 − k6‖ / ‖x_new − y6‖`
//! ([`Dopri5::step_with_stiffness`], on every [`CHECK_EVERY`]-th step, and on
//! every step once one was stiff) is compared with [`STIFF_H_LAMBDA`]:
//! [`STIFF_STEPS`] tested steps above it declare the loop stiff, counted
//! until [`NON_STIFF_STEPS`] in a row below it reset the count (so, as in
//! DOPRI5, up to five steps below it may come between them). The switch
//! is one way: from the next step on, RODAS4 continues from the point, the
//! proposed step and the work counters reached (a loop that leaves the layer
//! again is still integrated correctly, at RODAS4's cost per step). Both
//! methods are the crate's own; the results of an `auto` run are those of
//! `dopri5` up to the switch and of `rodas4` after it, at the same
//! tolerances.

use crate::solve::dopri5::Dopri5;
use crate::solve::rodas4::Rodas4;
use crate::solve::{Adaptive, Rhs, StepError, Stepper, Tolerances};

/// `h|λ|` above which a Dormand–Prince step counts as stiff (DOPRI5's 3.25,
/// just inside the real stability boundary of the method, about 3.3: a step
/// held there many times in a row is held by stability, not accuracy).
pub const STIFF_H_LAMBDA: f64 = 3.25;
/// The test runs on every step while stiff steps are being counted, else on
/// every `CHECK_EVERY`-th accepted step (DOPRI5: every 1000th), so that a
/// non-stiff loop pays for it on one step in a hundred.
pub const CHECK_EVERY: u64 = 100;
/// Stiff steps in a row that switch to RODAS4 (DOPRI5: 15).
pub const STIFF_STEPS: u32 = 15;
/// Non-stiff steps in a row that reset the count of stiff ones (DOPRI5: 6).
pub const NON_STIFF_STEPS: u32 = 6;

/// An integration that starts with Dormand–Prince 5(4) and switches to RODAS4
/// when it detects stiffness (see the module documentation). Uses only its own
/// fields (no heap).
#[derive(Clone, Debug)]
pub struct Auto<const N: usize> {
    method: Current<N>,
    time_dependent: bool,
    /// Stiff steps in a row.
    stiff: u32,
    /// Non-stiff steps in a row since the last stiff one.
    non_stiff: u32,
}

/// The method in use.
#[derive(Clone, Debug)]
enum Current<const N: usize> {
    Explicit(Dopri5<N>),
    Stiff(Rodas4<N>),
}

/// The dense-output coefficients of one component over the last step, of the
/// method that took it.
#[derive(Clone, Copy, Debug)]
pub enum AutoDense {
    /// Dormand–Prince's `r0 .. r4`.
    Explicit([f64; 5]),
    /// RODAS4's `x_prev, x_new, q1, q2`.
    Stiff([f64; 4]),
}

impl<const N: usize> Auto<N> {
    /// Starts at `(t0, x0)` with a first trial step `h0 > 0`, Dormand–Prince
    /// first (one evaluation). With `time_dependent = false` the caller
    /// promises that `f` does not depend on `t` (RODAS4 then skips `∂f/∂t`).
    pub fn new<F: Rhs<N>>(
        f: &mut F,
        t0: f64,
        x0: [f64; N],
        tol: Tolerances,
        h0: f64,
        time_dependent: bool,
    ) -> Self {
        Self::start(f, Stepper::new(t0, x0, tol, h0), time_dependent)
    }

    /// Whether the integration has switched to RODAS4.
    pub fn is_stiff(&self) -> bool {
        matches!(self.method, Current::Stiff(_))
    }

    /// Counts the stiffness estimate `h|λ|` of an accepted step.
    fn count(&mut self, h_lambda: f64) {
        if h_lambda > STIFF_H_LAMBDA {
            self.non_stiff = 0;
            self.stiff += 1;
        } else {
            self.non_stiff += 1;
            if self.non_stiff == NON_STIFF_STEPS {
                self.stiff = 0;
            }
        }
    }
}

impl<const N: usize> Adaptive<N> for Auto<N> {
    const NAME: &'static str = "auto";

    type Dense = AutoDense;

    /// Starts Dormand–Prince (one evaluation).
    fn start<F: Rhs<N>>(f: &mut F, stepper: Stepper<N>, time_dependent: bool) -> Self {
        Auto {
            method: Current::Explicit(Dopri5::start(f, stepper, time_dependent)),
            time_dependent,
            stiff: 0,
            non_stiff: 0,
        }
    }

    #[inline(always)]
    fn stepper(&self) -> &Stepper<N> {
        match &self.method {
            Current::Explicit(m) => m.stepper(),
            Current::Stiff(m) => m.stepper(),
        }
    }

    /// One accepted step of the method in use. The switch happens at the start
    /// of the step after the one that declared the loop stiff, so that the
    /// dense output of every step is that of the method that took it.
    fn step<F: Rhs<N>>(&mut self, f: &mut F, t_stop: f64) -> Result<(), StepError<N>> {
        if let Current::Explicit(m) = &self.method {
            if self.stiff >= STIFF_STEPS {
                let stepper = m.stepper().clone();
                self.method = Current::Stiff(Rodas4::start(f, stepper, self.time_dependent));
            }
        }
        match &mut self.method {
            Current::Explicit(m) => {
                if self.stiff > 0 || m.stepper().stats.accepted % CHECK_EVERY == 0 {
                    let h_lambda = m.step_with_stiffness(f, t_stop)?;
                    self.count(h_lambda);
                    Ok(())
                } else {
                    m.step(f, t_stop)
                }
            }
            Current::Stiff(m) => m.step(f, t_stop),
        }
    }

    fn prepare_dense<F: Rhs<N>>(&mut self, f: &mut F) {
        match &mut self.method {
            Current::Explicit(m) => m.prepare_dense(f),
            Current::Stiff(m) => m.prepare_dense(f),
        }
    }

    fn restart<F: Rhs<N>>(&mut self, f: &mut F) {
        match &mut self.method {
            Current::Explicit(m) => m.restart(f),
            Current::Stiff(m) => m.restart(f),
        }
    }

    #[inline(always)]
    fn dense_coefficients(&self, i: usize) -> AutoDense {
        match &self.method {
            Current::Explicit(m) => AutoDense::Explicit(m.dense_coefficients(i)),
            Current::Stiff(m) => AutoDense::Stiff(m.dense_coefficients(i)),
        }
    }

    #[inline(always)]
    fn interpolate(c: &AutoDense, theta: f64) -> f64 {
        match c {
            AutoDense::Explicit(r) => Dopri5::<N>::interpolate(r, theta),
            AutoDense::Stiff(r) => Rodas4::<N>::interpolate(r, theta),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fresh() -> Auto<1> {
        let mut f = |_t: f64, _x: &[f64; 1], dx: &mut [f64; 1]| dx[0] = 0.0;
        let tol = Tolerances {
            rtol: 1e-6,
            atol: 1e-9,
        };
        Auto::new(&mut f, 0.0, [0.0], tol, 0.1, false)
    }

    #[test]
    fn fifteen_stiff_tests_switch_and_six_non_stiff_ones_in_a_row_reset_the_count() {
        let mut a = fresh();
        for _ in 0..STIFF_STEPS - 1 {
            a.count(STIFF_H_LAMBDA + 0.1);
        }
        assert_eq!(a.stiff, STIFF_STEPS - 1);
        // Five non-stiff tests keep the count, the sixth in a row resets it.
        for _ in 0..NON_STIFF_STEPS - 1 {
            a.count(1.0);
        }
        assert_eq!(a.stiff, STIFF_STEPS - 1);
        a.count(STIFF_H_LAMBDA + 0.1);
        assert_eq!(a.stiff, STIFF_STEPS, "the fifteenth stiff test");
        let mut b = fresh();
        for _ in 0..STIFF_STEPS - 1 {
            b.count(STIFF_H_LAMBDA + 0.1);
        }
        for _ in 0..NON_STIFF_STEPS {
            b.count(STIFF_H_LAMBDA);
        }
        assert_eq!(b.stiff, 0, "h|λ| at the threshold is not stiff");
    }

    #[test]
    fn the_switch_keeps_the_point_the_step_and_the_work_done() {
        let mut f = |_t: f64, x: &[f64; 1], dx: &mut [f64; 1]| dx[0] = -1e5 * x[0];
        let tol = Tolerances {
            rtol: 1e-6,
            atol: 1e-9,
        };
        let mut a = Auto::new(&mut f, 0.0, [1.0], tol, 1e-6, false);
        let mut before = None;
        while !a.is_stiff() {
            before = Some(a.stepper().clone());
            a.step(&mut f, 1.0).unwrap();
        }
        // The step that switched was RODAS4's first: it started where
        // Dormand–Prince stopped, with its proposed step and counters.
        let before = before.unwrap();
        let after = a.stepper();
        assert_eq!(after.t_prev, before.t);
        assert_eq!(after.stats.accepted, before.stats.accepted + 1);
        assert!(after.stats.evaluations > before.stats.evaluations);
        assert!(before.stats.accepted >= u64::from(STIFF_STEPS));
    }
}
