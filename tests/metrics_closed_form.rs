//! The tracking and channel metrics (src/analysis/metrics.rs, docs/model.md §7)
//! on signals whose sampled values have closed forms. Every sum runs over all
//! samples `t_k = k h`, `k = 0 … N` inclusive, so each expected value below
//! also says whether the first and the last sample are counted.

use esosmc::analysis::metrics::{
    ChannelAccumulator, MetricSample, TrackingAccumulator, TrackingMetrics,
};
use esosmc::analysis::ErrorAccumulator;
use std::f64::consts::PI;

/// The tracking metrics of `e(t_k)` at `t_k = k h`, `k = 0 … n`.
fn tracking(n: usize, h: f64, e: impl Fn(f64) -> f64) -> TrackingMetrics {
    let mut acc = TrackingAccumulator::new();
    for k in 0..=n {
        let t = k as f64 * h;
        acc.push(t, e(t));
    }
    acc.finish("x")
}

fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs(),
        "{what}: {got} against {want} (relative {:.1e})",
        ((got - want) / want).abs()
    );
}

/// The RMS of `A sin(2π m k / N)`, `k = 0 … N`, over m whole periods:
/// A √(N / (2 (N + 1))), the N + 1 samples all counted (derived below).
fn sampled_sine_rms(a: f64, n: usize) -> f64 {
    let nf = n as f64;
    a * (nf / (2.0 * (nf + 1.0))).sqrt()
}

/// e = A sin(ω t) over m whole periods, N samples per run of periods plus the
/// closing one: Σ_{k=0}^{N} sin²(2π m k / N) = N/2 (the closing sample adds
/// sin²(2π m) = 0), so RMS = A √(N / (2 (N + 1))), not A/√2: the N + 1
/// samples are all counted. max |e| = A (a sample at each peak when N/(4m)
/// is whole).
#[test]
fn rms_and_max_of_a_sine_over_whole_periods() {
    let (a, omega, periods, n) = (0.3, 2.5, 3, 1200);
    let h = periods as f64 * 2.0 * PI / omega / n as f64;
    let m = tracking(n, h, |t| a * (omega * t).sin());
    assert_eq!(m.samples, n as u64 + 1);
    close(m.rms_error, sampled_sine_rms(a, n), 1e-13, "RMS");
    close(
        m.rms_error_deg,
        m.rms_error.to_degrees(),
        1e-15,
        "RMS in degrees",
    );
    close(m.max_abs_error, a, 1e-15, "max |e|");
}

/// e = t on [0, T], h = T/N: mean |e| = T/2 over the N + 1 samples;
/// IAE = T²/2 (the trapezoid is exact on a line); ITAE = Σ trapezoids of
/// t², exactly T³/3 + h² T/6 (the trapezoid's error on t² is h²/12 ·
/// (f'(T) − f'(0)) = h² T/6).
#[test]
fn mean_iae_and_itae_of_a_ramp() {
    let (t_end, n) = (2.0, 512);
    let h = t_end / n as f64;
    let m = tracking(n, h, |t| t);
    close(m.mean_abs_error, t_end / 2.0, 1e-14, "mean |e|");
    close(
        m.mean_abs_error_deg,
        (t_end / 2.0).to_degrees(),
        1e-14,
        "mean |e| in degrees",
    );
    close(m.iae, t_end * t_end / 2.0, 1e-14, "IAE");
    let itae = t_end.powi(3) / 3.0 + h * h * t_end / 6.0;
    close(m.itae, itae, 1e-14, "ITAE");
    close(m.max_abs_error, t_end, 0.0, "max |e|");
    // The RMS of the samples k h: Σ k² h² / (N + 1) = h² N (2N + 1) / 6.
    let nf = n as f64;
    close(
        m.rms_error,
        h * (nf * (2.0 * nf + 1.0) / 6.0).sqrt(),
        1e-14,
        "RMS",
    );
}

/// e = 1 − t on [0, 2] with a sample at the sign change t = 1: |e| is a tent,
/// so the trapezoid is exact: IAE = 1; ITAE = ∫ t |1 − t| dt = 1/6 + 5/6 =
/// 1, the trapezoid's errors on the two halves (∓h²/6) cancelling. A metric
/// of e instead of |e| would give IAE = 0.
#[test]
fn the_error_counts_by_its_magnitude() {
    let n = 256;
    let h = 2.0 / n as f64;
    let m = tracking(n, h, |t| 1.0 - t);
    close(m.iae, 1.0, 1e-14, "IAE");
    close(m.itae, 1.0, 1e-13, "ITAE");
    // mean |1 - k h| over k = 0 … N: 2 · Σ_{j=1}^{N/2} j h / (N + 1).
    let half = (n / 2) as f64;
    close(
        m.mean_abs_error,
        h * half * (half + 1.0) / (n as f64 + 1.0),
        1e-14,
        "mean |e|",
    );
}

/// Zero everywhere but at one end: that sample alone makes every metric.
/// Last: mean = 1/(N + 1), RMS = 1/√(N + 1), max = 1, IAE = h/2, ITAE =
/// T h/2. First: the same, except ITAE = 0 (its weight t = 0).
#[test]
fn the_first_and_the_last_sample_are_counted() {
    let (n, h) = (1000, 1.0 / 1024.0);
    let t_end = n as f64 * h;
    let nf = n as f64 + 1.0;
    for (which, at) in [("last", t_end), ("first", 0.0)] {
        let m = tracking(n, h, |t| if t == at { 1.0 } else { 0.0 });
        assert_eq!(m.samples, n as u64 + 1, "{which}");
        close(m.mean_abs_error, 1.0 / nf, 1e-15, which);
        close(m.rms_error, 1.0 / nf.sqrt(), 1e-15, which);
        assert_eq!(m.max_abs_error, 1.0, "{which}");
        close(m.iae, h / 2.0, 1e-15, which);
        if at == 0.0 {
            assert_eq!(m.itae, 0.0, "{which}");
        } else {
            close(m.itae, t_end * h / 2.0, 1e-15, which);
        }
    }
}

/// The channel metrics: the tracking ones as [`TrackingAccumulator`]'s, and
/// u = t: energy ∫u² by the trapezoid = T³/3 + h² T/6, max |u| = T, total
/// variation Σ|Δu| = T; x3 − x̂3 = A sin(ω t) over whole periods, RMS as
/// above; x2 − x̂2 = −t: margin K − (l1/εo) T.
#[test]
fn channel_metrics_of_closed_form_signals() {
    let (t_end, n) = (2.0 * PI, 1024);
    let h = t_end / n as f64;
    let a = 0.7;
    let mut acc = ChannelAccumulator::new(Some((50.0, 45.0)));
    for k in 0..=n {
        let t = k as f64 * h;
        acc.push(&MetricSample {
            t,
            e: t,
            u: t,
            x3_error: a * t.sin(),
            x2_error: -t,
        });
    }
    let m = acc.finish("x");
    assert_eq!(m.tracking, tracking(n, h, |t| t));
    close(
        m.control_energy,
        t_end.powi(3) / 3.0 + h * h * t_end / 6.0,
        1e-14,
        "energy",
    );
    close(m.max_abs_control, t_end, 1e-15, "max |u|");
    close(m.control_tv, t_end, 1e-13, "TV");
    close(
        m.x3_rms_estimation_error,
        sampled_sine_rms(a, n),
        1e-13,
        "x3 RMS",
    );
    close(
        m.stability_margin.expect("margin terms"),
        50.0 - 45.0 * t_end,
        1e-14,
        "margin",
    );
}
