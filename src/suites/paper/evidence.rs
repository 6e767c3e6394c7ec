//! The numbers behind the report's discussion, all computed from the runs and
//! from the loop parameters: overshoot and reaching phase of the step (case 1),
//! the frequency responses at the cases' disturbance frequencies, steady-state
//! sine fits, and the **linear replay**: the exact linearisation (or the
//! paper's eq 60/61) driven by the recorded extended state x3(t).
//!
//! Why the replay is exact inside the boundary layers: with `b = b0`, the
//! plant is `x2' = b0 u + x3` by the definition of x3 (docs/model.md §2), and in the
//! error coordinates `(x1 - r, x2 - ṙ, x̂1 - r, x̂2 - ṙ, x̂3, z)` the loop with both
//! `sat` linear is `x' = A x + B x3`, `e = C x` with the `A, B, C` of
//! [`exact_linearisation`] whatever the reference (the law's `ṙ, r̈`
//! feed-forward cancels it). So the recorded x3 through that model gives back
//! the simulated error, up to the saturated stretches and the 1 ms input
//! interpolation.

use crate::lti::paper::{exact_linearisation, LinearPlant, LoopParams, PaperModel, StateSpace};
use crate::scenario::Scenario;
use crate::sim::record::Recording;
use crate::sim::simulate::ControllerResult;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use num_complex::Complex64;

/// The loop parameters of channel `ch` of a result.
pub fn loop_params(r: &ControllerResult, ch: usize) -> LoopParams {
    LoopParams::from_channel(
        r.params[ch]
            .sliding_mode()
            .expect("the paper's scenarios use sliding-mode laws"),
    )
}

/// The recording of a result (the reproduction always keeps it).
pub fn recording(r: &ControllerResult) -> &Recording {
    r.recording
        .as_ref()
        .expect("reproduce runs keep the time series")
}

/// Product of two polynomials (coefficients from the highest power down).
pub fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// The paper's e/x3 (eq 60 or 61) as numerator and denominator polynomials.
pub fn paper_e_over_x3(p: &LoopParams) -> (Vec<f64>, Vec<f64>) {
    let po = [p.eps_o, p.l1, p.l2, p.l3];
    let reach = [1.0, p.k / p.eps_c];
    match p.c2 {
        Some(c2) => (
            vec![p.eps_o, p.l1, p.l2, 0.0, 0.0],
            poly_mul(&poly_mul(&po, &reach), &[1.0, p.c1, c2]),
        ),
        None => (
            vec![p.eps_o, p.l1, p.l2, 0.0],
            poly_mul(&poly_mul(&po, &reach), &[1.0, p.c1]),
        ),
    }
}

const STATE_NAMES: [&str; 8] = ["w1", "w2", "w3", "w4", "w5", "w6", "w7", "w8"];

/// A strictly proper transfer function `num/den` in controllable canonical
/// form (at most 8 states).
pub fn transfer_function(num: &[f64], den: &[f64]) -> StateSpace {
    let n = den.len() - 1;
    assert!(
        n <= STATE_NAMES.len() && num.len() <= n,
        "strictly proper, n ≤ 8"
    );
    let lead = den[0];
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n - 1 {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..n {
        // Last row: -a_n … -a_1 for the states w1 (lowest derivative) … wn.
        a[(n - 1, j)] = -den[n - j] / lead;
    }
    let mut b = DVector::zeros(n);
    b[n - 1] = 1.0;
    let mut c = DVector::zeros(n);
    for (k, coef) in num.iter().rev().enumerate() {
        // coefficient of p^k multiplies w_{k+1}.
        c[k] = coef / lead;
    }
    StateSpace {
        a,
        b,
        c,
        states: STATE_NAMES[..n].to_vec(),
    }
}

/// The output of `ss` from the state `x0`, driven by `input` sampled at
/// `times` (linear between samples), by RK4 with one step per sample.
pub fn replay(ss: &StateSpace, x0: &[f64], times: &[f64], input: &[f64]) -> Vec<f64> {
    let n = ss.a.nrows();
    let mut x = DVector::from_column_slice(x0);
    let mut out = Vec::with_capacity(times.len());
    let f = |x: &DVector<f64>, u: f64| &ss.a * x + &ss.b * u;
    for k in 0..times.len() {
        out.push(ss.c.dot(&x));
        if k + 1 == times.len() {
            break;
        }
        let h = times[k + 1] - times[k];
        let (u0, u1) = (input[k], input[k + 1]);
        let um = 0.5 * (u0 + u1);
        let k1 = f(&x, u0);
        let k2 = f(&(&x + &k1 * (0.5 * h)), um);
        let k3 = f(&(&x + &k2 * (0.5 * h)), um);
        let k4 = f(&(&x + &k3 * h), u1);
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    debug_assert_eq!(x.len(), n);
    out
}

/// The linear replay of one channel of one controller.
#[derive(Clone, Debug)]
pub struct Replay {
    /// Simulated error e(t) (rad) at the output samples.
    pub simulated: Vec<f64>,
    /// The exact linearisation driven by the recorded x3, from the recorded
    /// initial error state (rad).
    pub exact: Vec<f64>,
    /// The paper's eq 60/61 driven by x3 from rest; `None` when the run does
    /// not start at rest in error coordinates (the paper's model has no state
    /// to put the initial error in).
    pub paper: Option<Vec<f64>>,
    /// Share of the samples with both saturations in their linear region.
    pub linear_fraction: f64,
    /// Share of the samples with the observer's `sat` saturated (|σ| = 1).
    pub observer_saturated: f64,
    /// Share of the samples with the reaching law saturated (|ŝ| ≥ εc).
    pub reaching_saturated: f64,
}

impl Replay {
    /// Mean |e| in degrees of a series.
    pub fn mean_abs_deg(e: &[f64]) -> f64 {
        (e.iter().map(|v| v.abs()).sum::<f64>() / e.len().max(1) as f64).to_degrees()
    }

    /// RMS of `simulated - exact` over RMS of `simulated`.
    pub fn relative_exact_mismatch(&self) -> f64 {
        let num: f64 = self
            .simulated
            .iter()
            .zip(&self.exact)
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        let den: f64 = self.simulated.iter().map(|a| a * a).sum();
        (num / den.max(f64::MIN_POSITIVE)).sqrt()
    }
}

/// Replays channel `ch` of `r` on `scenario`.
pub fn replay_channel(scenario: &Scenario, r: &ControllerResult, ch: usize) -> Replay {
    let rec = recording(r);
    let p = loop_params(r, ch);
    let samples = &rec.channels[ch];
    let x3: Vec<f64> = samples.iter().map(|s| s.x3).collect();
    let simulated: Vec<f64> = samples.iter().map(|s| s.e).collect();
    let ss = exact_linearisation(&p, &LinearPlant::nominal(p.b0));
    let s0 = &samples[0];
    let [r0, dr0, _] = scenario.references[ch].eval(rec.times[0]);
    let mut x0 = vec![
        s0.y - r0,
        s0.velocity - dr0,
        s0.terms.xhat.x1 - r0,
        s0.terms.xhat.x2 - dr0,
        s0.terms.xhat.x3,
    ];
    if p.c2.is_some() {
        x0.push(s0.terms.z);
    }
    let exact = replay(&ss, &x0, &rec.times, &x3);
    let at_rest = x0.iter().all(|v| v.abs() < 1e-12);
    let paper = at_rest.then(|| {
        let (num, den) = paper_e_over_x3(&p);
        let tf = transfer_function(&num, &den);
        replay(&tf, &vec![0.0; den.len() - 1], &rec.times, &x3)
    });
    let share = |f: &dyn Fn(&crate::sim::runner::ChannelSample) -> bool| {
        samples.iter().filter(|s| f(s)).count() as f64 / samples.len().max(1) as f64
    };
    Replay {
        simulated,
        exact,
        paper,
        linear_fraction: share(&|s| s.terms.sigma.abs() < 1.0 && s.terms.s_hat.abs() < p.eps_c),
        observer_saturated: share(&|s| s.terms.sigma.abs() >= 1.0),
        reaching_saturated: share(&|s| s.terms.s_hat.abs() >= p.eps_c),
    }
}

/// The step response of case 1, per controller.
#[derive(Clone, Debug)]
pub struct StepEvidence {
    /// Largest positive error max(e, 0), degrees (overshoot above 1 rad).
    pub overshoot_deg: f64,
    /// Time of that peak (s).
    pub overshoot_time: f64,
    /// First time e reaches 0 (s), if it does.
    pub first_zero: Option<f64>,
    /// End of the reaching phase: first time |ŝ| < εc (s).
    pub reach_time: Option<f64>,
    /// Integral state z at the end of the reaching phase (rad·s).
    pub z_at_reach: f64,
    /// Integral state z when e first reaches 0 (rad·s).
    pub z_at_zero: f64,
    /// de/dt when e first reaches 0 (rad/s).
    pub slope_at_zero: f64,
    /// Share of the mean |e| accumulated before the end of the reaching phase.
    pub mean_before_reach_deg: f64,
    /// Share of the mean |e| accumulated after it.
    pub mean_after_reach_deg: f64,
    /// Last time |e| > 2 % of the step (s).
    pub settling_2pct: f64,
}

/// Step-response figures of channel 0 of `r` for a step of `step` rad.
pub fn step_evidence(r: &ControllerResult, step: f64) -> StepEvidence {
    let rec = recording(r);
    let p = loop_params(r, 0);
    let s = &rec.channels[0];
    let n = s.len().max(1) as f64;
    let (mut peak, mut peak_t) = (0.0f64, 0.0);
    for (k, x) in s.iter().enumerate() {
        if x.e > peak {
            peak = x.e;
            peak_t = rec.times[k];
        }
    }
    let zero_k = s.iter().position(|x| x.e >= 0.0);
    let first_zero = zero_k.map(|k| rec.times[k]);
    // The step's reference is constant after t = 0.
    let dr = 0.0;
    let reach = s.iter().position(|x| x.terms.s_hat.abs() < p.eps_c);
    let split = reach.unwrap_or(s.len());
    let before: f64 = s[..split].iter().map(|x| x.e.abs()).sum::<f64>() / n;
    let after: f64 = s[split..].iter().map(|x| x.e.abs()).sum::<f64>() / n;
    let settle = s
        .iter()
        .rposition(|x| x.e.abs() > 0.02 * step.abs())
        .map_or(0.0, |k| rec.times[k]);
    StepEvidence {
        overshoot_deg: peak.to_degrees(),
        overshoot_time: peak_t,
        first_zero,
        reach_time: reach.map(|k| rec.times[k]),
        z_at_reach: reach.map_or(0.0, |k| s[k].terms.z),
        z_at_zero: zero_k.map_or(0.0, |k| s[k].terms.z),
        slope_at_zero: zero_k.map_or(0.0, |k| s[k].velocity - dr),
        mean_before_reach_deg: before.to_degrees(),
        mean_after_reach_deg: after.to_degrees(),
        settling_2pct: settle,
    }
}

/// The error on an ideal sliding surface (s = 0 from t = 0, true states) from
/// `e(0) = e0`, `z(0) = 0`, over `0 ≤ t ≤ t_end` sampled every `dt`.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceStep {
    /// Mean |e| over the samples (degrees).
    pub mean_abs_deg: f64,
    /// Largest error of the opposite sign to `e0` (degrees, ≥ 0).
    pub overshoot_deg: f64,
    /// Time of that peak (s).
    pub overshoot_time: f64,
    /// First time e changes sign (s).
    pub first_zero: Option<f64>,
}

/// [`SurfaceStep`] of the PD (`c2 = None`: e' = -c1 e) or PID surface
/// (z' = e, e' = -c1 e - c2 z), by RK4 at `dt`.
pub fn surface_step(c1: f64, c2: Option<f64>, e0: f64, t_end: f64, dt: f64) -> SurfaceStep {
    let c2 = c2.unwrap_or(0.0);
    let f = |z: f64, e: f64| (e, -c1 * e - c2 * z);
    let n = (t_end / dt).round() as usize;
    let (mut z, mut e) = (0.0f64, e0);
    let (mut sum, mut peak, mut peak_t, mut zero) = (0.0, 0.0f64, 0.0, None);
    for k in 0..=n {
        let t = k as f64 * dt;
        sum += e.abs();
        let opposite = -e * e0.signum();
        if opposite > peak {
            peak = opposite;
            peak_t = t;
        }
        if zero.is_none() && opposite >= 0.0 && k > 0 {
            zero = Some(t);
        }
        let (a1, b1) = f(z, e);
        let (a2, b2) = f(z + 0.5 * dt * a1, e + 0.5 * dt * b1);
        let (a3, b3) = f(z + 0.5 * dt * a2, e + 0.5 * dt * b2);
        let (a4, b4) = f(z + dt * a3, e + dt * b3);
        z += dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        e += dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
    }
    SurfaceStep {
        mean_abs_deg: (sum / (n + 1) as f64).to_degrees(),
        overshoot_deg: peak.to_degrees(),
        overshoot_time: peak_t,
        first_zero: zero,
    }
}

/// `|e/d|` of one controller's loop at one frequency, both ways.
#[derive(Clone, Copy, Debug)]
pub struct Gains {
    /// Exact linearisation.
    pub exact: f64,
    /// The paper's eq 60/61.
    pub paper: f64,
}

/// The gains of `p` at `omega`.
pub fn gains(p: &LoopParams, omega: f64) -> Gains {
    Gains {
        exact: exact_linearisation(p, &LinearPlant::nominal(p.b0))
            .response(omega)
            .norm(),
        paper: PaperModel::new(*p).e_over_x3(omega).norm(),
    }
}

/// The exact linearisation's response split as `e = ê + x̃1` at `omega`:
/// `(e/d, x̃1/d, ê/d)`, where `x̃1 = x1 - x̂1` is the observer's position error
/// and `ê = x̂1 - r` the estimated error the surface acts on.
pub fn error_split(p: &LoopParams, omega: f64) -> (Complex64, Complex64, Complex64) {
    let ss = exact_linearisation(p, &LinearPlant::nominal(p.b0));
    let mut obs = ss.clone();
    obs.c.fill(0.0);
    obs.c[0] = 1.0;
    obs.c[2] = -1.0;
    let mut est = ss.clone();
    est.c.fill(0.0);
    est.c[2] = 1.0;
    (ss.response(omega), obs.response(omega), est.response(omega))
}

/// The least-squares fit `e ≈ a sin ωt + b cos ωt + c` over `t0 ≤ t < t1`;
/// returns the amplitude `√(a² + b²)`.
pub fn sine_amplitude(times: &[f64], e: &[f64], omega: f64, t0: f64, t1: f64) -> f64 {
    let mut m = Matrix3::zeros();
    let mut v = Vector3::zeros();
    for (t, y) in times.iter().zip(e) {
        if *t < t0 || *t >= t1 {
            continue;
        }
        let (s, c) = (omega * t).sin_cos();
        let row = Vector3::new(s, c, 1.0);
        m += row * row.transpose();
        v += row * *y;
    }
    match m.lu().solve(&v) {
        Some(x) => x[0].hypot(x[1]),
        None => f64::NAN,
    }
}

/// RMS of the extended state and of its estimation error over a channel.
pub fn x3_rms(r: &ControllerResult, ch: usize) -> (f64, f64) {
    let s = &recording(r).channels[ch];
    let n = s.len().max(1) as f64;
    let x3 = (s.iter().map(|x| x.x3 * x.x3).sum::<f64>() / n).sqrt();
    let err = (s
        .iter()
        .map(|x| (x.x3 - x.terms.xhat.x3).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    (x3, err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_form_matches_the_paper_formulas() {
        for c2 in [None, Some(2.5)] {
            let p = LoopParams::from_bandwidth(15.0, 50.0, 1.0, 1.0, 5.0, c2);
            let (num, den) = paper_e_over_x3(&p);
            let tf = transfer_function(&num, &den);
            let m = PaperModel::new(p);
            for w in [0.05, 0.9, 9.0, 24.0, 300.0] {
                let a = tf.response(w);
                let b = m.e_over_x3(w);
                assert!((a - b).norm() <= 1e-9 * b.norm(), "{c2:?} {w}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn error_splits_into_observer_and_estimated_parts() {
        for c2 in [None, Some(2.5)] {
            let p = LoopParams::from_bandwidth(15.0, 50.0, 1.0, 1.0, 5.0, c2);
            for w in [0.1, 0.9, 9.0, 24.0] {
                let (e, obs, est) = error_split(&p, w);
                assert!((e - obs - est).norm() <= 1e-12 * e.norm());
                // x̃1/x3 = εo p / Po(p) whatever the surface (the observer's
                // error equation does not involve the control law).
                let s = Complex64::new(0.0, w);
                let po = ((s * p.eps_o + p.l1) * s + p.l2) * s + p.l3;
                let expected = s * p.eps_o / po;
                assert!(
                    (obs - expected).norm() <= 1e-9 * expected.norm(),
                    "{c2:?} {w}"
                );
            }
        }
    }

    #[test]
    fn surface_steps_match_their_closed_forms() {
        // PD: e = e0 exp(-c1 t), ∫|e| = 1/c1 over a long window.
        let pd = surface_step(5.0, None, -1.0, 40.0, 1e-3);
        assert!((pd.mean_abs_deg.to_radians() * 40.0 - 0.2).abs() < 1e-3);
        assert_eq!(pd.overshoot_deg, 0.0);
        // PID with real roots p1, p2: e crosses zero at ln(p2/p1)/(p1 - p2).
        let (c1, c2) = (5.0f64, 2.5f64);
        let d = (c1 * c1 - 4.0 * c2).sqrt();
        let (p1, p2) = (-(c1 - d) / 2.0, -(c1 + d) / 2.0);
        let pid = surface_step(c1, Some(c2), -1.0, 10.0, 1e-4);
        let t0 = (p2 / p1).ln() / (p1 - p2);
        assert!((pid.first_zero.unwrap() - t0).abs() < 2e-4);
        assert!((pid.overshoot_time - 2.0 * t0).abs() < 2e-4);
    }

    #[test]
    fn replay_of_a_sine_reaches_the_frequency_response() {
        let p = LoopParams::from_bandwidth(15.0, 50.0, 1.0, 1.0, 5.0, Some(2.5));
        let ss = exact_linearisation(&p, &LinearPlant::nominal(1.0));
        let w = 2.0;
        let times: Vec<f64> = (0..=20_000).map(|k| k as f64 * 1e-3).collect();
        let u: Vec<f64> = times.iter().map(|t| (w * t).sin()).collect();
        let e = replay(&ss, &[0.0; 6], &times, &u);
        let amp = sine_amplitude(&times, &e, w, 12.0, 20.0);
        let expected = ss.response(w).norm();
        assert!((amp / expected - 1.0).abs() < 1e-4, "{amp} vs {expected}");
    }
}
