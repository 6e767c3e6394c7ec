//! Step-response metrics of a channel, in one pass over its output samples:
//! rise time, settling time, overshoot, peak, peak time and steady-state
//! error.
//!
//! # When they are computed
//!
//! On the time window `[t0, t1]` of a run, the reference of the channel is
//! classified once, before the run ([`ReferenceShape::of`]):
//!
//! * **a step**: constant, or constant with a single jump (a `constant`, a
//!   `step`, a `piecewise` of constants with one change, or a sum of such).
//!   The step starts at the jump, or at `t0` for a constant reference (the
//!   response from the initial state: case 1 of the paper). Every metric
//!   below is computed, unless the output starts at the final value (no
//!   step: cases 2 and 4, a zero reference from rest at 0), which leaves
//!   `steady_state_error` alone.
//! * **constant at the end only** (a quintic move that ends before `t1`, a
//!   piecewise reference with several changes): only
//!   `steady_state_error`; the others are `None`, with a [`StepNote`] saying
//!   why.
//! * **varying at the end** (a ramp, a sine: case 3's ramp plus sine):
//!   every metric is `None`, with a [`StepNote`].
//!
//! The final value is the reference's, `r_f`, known before the run, so every
//! metric is a running quantity: constant memory, no time series (the
//! metrics-only and tracking-only modes compute them as the full one does,
//! bit for bit, from the same tracking errors `e = y - r`).
//!
//! # Definitions
//!
//! Over the samples at or after the step time `t_s` (`k = 0` is the first),
//! with `τ_k = t_k - t_s`, the output's value at the step `y_0`, the step
//! `D = r_f - y_0` (not zero) and the deviation `d_k = y_k - y_0`, these are
//! python-control 0.10's `step_info` on the time series `(τ, d)` with
//! `yfinal = D`:
//!
//! * `rise_time_s = τ_u - τ_l`: the first sample with `d/D ≥ 0.9` and the
//!   first with `d/D ≥ 0.1` (10-90 %), at the samples, not interpolated;
//!   `None` if 90 % is never reached.
//! * `settling_time_s = τ_{j+1}`, `j` the last sample outside the 2 % band,
//!   `|d/D - 1| ≥ 0.02`, i.e. `|y - r_f| ≥ 0.02 |D|`: the band is around the
//!   reference's final value, 2 % of the step; `τ_0` if no sample is outside;
//!   `None` if the last sample is outside (not settled).
//! * `overshoot_percent = 100 max(0, max_k (d_k/D - 1))`: how far beyond the
//!   final value, in percent of the step (python-control compares
//!   `|max(sgn(D) d)|` with `|D|`, which differs only for a response that
//!   never moves toward the target).
//! * `peak`: the output `y` at the first sample of largest `|d_k|`, reported
//!   as `r_f + e` there; `peak_time_s`: its `τ`.
//! * `steady_state_error = e` at the last sample, `y(t_N) - r_f` (the sign of
//!   the project's `e = y - r`).
//!
//! The arithmetic is in terms of `e_k = y_k - r_f` (`d_k/D = 1 - e_k/e_0`),
//! with the thresholds multiplied out: python-control's result on the same
//! samples, up to rounding at a sample lying on a threshold
//! (`tests/step_info.rs` checks the agreement to 1e-9 on a committed
//! fixture).

use crate::analysis::ErrorAccumulator;
use crate::model::signal::Signal;
use serde::{Serialize, Serializer};
use std::fmt;

/// Fraction of the step at which the rise starts (python-control's
/// `RiseTimeLimits[0]`).
pub const RISE_LOW: f64 = 0.1;
/// Fraction of the step at which the rise ends (`RiseTimeLimits[1]`).
pub const RISE_HIGH: f64 = 0.9;
/// Half-width of the settling band, a fraction of the step
/// (python-control's `SettlingTimeThreshold`).
pub const SETTLING_BAND: f64 = 0.02;

/// What a reference looks like on a run's window `[t0, t1]`, for the step
/// metrics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ReferenceShape {
    /// Not known (an accumulator built without its reference): no step
    /// metrics.
    Unknown,
    /// Constant, or one jump: a step at `time` toward `final_value`
    /// (`time = t0` for a constant).
    Step {
        /// Step time `t_s` (s).
        time: f64,
        /// The reference from `time` on, `r_f`.
        final_value: f64,
    },
    /// Constant on `[since, t1]` (`since < t1`) but not a step before it.
    SettlesTo {
        /// From when the reference is constant (s).
        since: f64,
        /// Its value there, `r_f`.
        final_value: f64,
    },
    /// Not constant at the end of the window.
    Varying,
}

impl ReferenceShape {
    /// The shape of `signal` on `[t0, t1]`, from its definition (no sampling).
    /// Conservative: a signal that only happens to be constant (a sine of
    /// zero amplitude is recognised; a sum of terms that cancel is not) may
    /// be classified as varying.
    pub fn of(signal: &Signal, t0: f64, t1: f64) -> ReferenceShape {
        let final_value = signal.value(t1);
        if let Some(mut candidates) = jumps(signal, t0, t1) {
            candidates.sort_by(f64::total_cmp);
            candidates.dedup();
            // A candidate is a jump if the value changes there (the signal is
            // constant between candidates, right-continuous at each).
            let mut before = signal.value(t0);
            let mut real = candidates.into_iter().filter(|&c| {
                let v = signal.value(c);
                let changed = v != before;
                before = v;
                changed
            });
            match (real.next(), real.next()) {
                (None, _) => {
                    return ReferenceShape::Step {
                        time: t0,
                        final_value,
                    }
                }
                (Some(time), None) => return ReferenceShape::Step { time, final_value },
                _ => {}
            }
        }
        match constant_since(signal, t0, t1) {
            Some(since) if since < t1 => ReferenceShape::SettlesTo { since, final_value },
            _ => ReferenceShape::Varying,
        }
    }
}

/// If `s` is piecewise constant on `[t0, t1]`: the times in `(t0, t1]` where
/// it may jump (a superset of its jumps). `None` otherwise.
fn jumps(s: &Signal, t0: f64, t1: f64) -> Option<Vec<f64>> {
    let inside = |t: f64| t > t0 && t <= t1;
    match s {
        Signal::Constant { .. } => Some(Vec::new()),
        Signal::Step { time, .. } => Some(if inside(*time) {
            vec![*time]
        } else {
            Vec::new()
        }),
        Signal::Ramp { slope, start, .. } => (*slope == 0.0 || *start >= t1).then(Vec::new),
        Signal::Sine {
            amplitude, omega, ..
        } => (*amplitude == 0.0 || *omega == 0.0).then(Vec::new),
        Signal::Quintic {
            start, duration, ..
        } => (*start >= t1 || start + duration <= t0).then(Vec::new),
        Signal::Sum(terms) => {
            let mut out = Vec::new();
            for term in terms {
                out.extend(jumps(term, t0, t1)?);
            }
            Some(out)
        }
        Signal::Piecewise { breaks, pieces } => {
            let mut out = Vec::new();
            for (i, piece) in pieces.iter().enumerate() {
                // Piece i is active on [lo, hi).
                let lo = if i == 0 {
                    f64::NEG_INFINITY
                } else {
                    *breaks.get(i - 1)?
                };
                let hi = breaks.get(i).copied().unwrap_or(f64::INFINITY);
                let (a, b) = (lo.max(t0), hi.min(t1));
                if hi <= t0 || lo > t1 || a > b {
                    continue;
                }
                if inside(lo) {
                    out.push(lo);
                }
                out.extend(jumps(piece, a, b)?);
            }
            Some(out)
        }
    }
}

/// A time `since` in `[t0, t1]` from which `s` is constant up to `t1`
/// (conservative: possibly later than the earliest), or `None`.
fn constant_since(s: &Signal, t0: f64, t1: f64) -> Option<f64> {
    match s {
        Signal::Constant { .. } => Some(t0),
        Signal::Step { time, .. } => Some(if *time > t0 && *time <= t1 { *time } else { t0 }),
        Signal::Ramp { slope, start, .. } => (*slope == 0.0 || *start >= t1).then_some(t0),
        Signal::Sine {
            amplitude, omega, ..
        } => (*amplitude == 0.0 || *omega == 0.0).then_some(t0),
        Signal::Quintic {
            start, duration, ..
        } => {
            let end = start + duration;
            if *start >= t1 {
                Some(t0)
            } else if end < t1 {
                Some(end.max(t0))
            } else {
                None
            }
        }
        Signal::Sum(terms) => terms
            .iter()
            .try_fold(t0, |acc, term| Some(acc.max(constant_since(term, t0, t1)?))),
        Signal::Piecewise { breaks, pieces } => {
            // The piece active at t1, from its break on.
            let i = breaks.iter().take_while(|&&b| t1 >= b).count();
            let lo = if i == 0 {
                t0
            } else {
                breaks.get(i - 1)?.max(t0)
            };
            let piece = pieces.get(i)?;
            Some(constant_since(piece, lo, t1)?.max(lo))
        }
    }
}

/// Why some step metrics are `None`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepNote {
    /// The accumulator was built without the reference.
    NoReference,
    /// The reference varies at the end of the run (a ramp, a sine).
    Varying,
    /// The reference is constant at the end but not a step before.
    NotAStep {
        /// From when the reference is constant (s).
        since: f64,
    },
    /// The output starts at the reference's final value: no step (`D = 0`).
    NoStep,
    /// No output sample at or after the step time.
    NoSampleAfterStep,
}

impl fmt::Display for StepNote {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepNote::NoReference => write!(f, "reference not known: no step metrics"),
            StepNote::Varying => write!(
                f,
                "the reference is not constant at the end of the run: no step metrics"
            ),
            StepNote::NotAStep { since } => write!(
                f,
                "the reference is not a step (constant from t = {since} s only): \
                 steady-state error only"
            ),
            StepNote::NoStep => write!(
                f,
                "the output starts at the reference's final value: no step to measure"
            ),
            StepNote::NoSampleAfterStep => write!(f, "no output sample after the step"),
        }
    }
}

impl Serialize for StepNote {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// The step metrics of one channel (definitions: the [module](self) docs).
/// Times in s from the step, `peak` and `steady_state_error` in the
/// channel's unit; `None` where undefined, with the reason in `note`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepMetrics {
    /// 10-90 % rise time (s).
    pub rise_time_s: Option<f64>,
    /// 2 % settling time, from the step (s).
    pub settling_time_s: Option<f64>,
    /// Overshoot beyond the final value, percent of the step.
    pub overshoot_percent: Option<f64>,
    /// The output at its peak (largest deviation from its value at the step).
    pub peak: Option<f64>,
    /// Time of the peak, from the step (s).
    pub peak_time_s: Option<f64>,
    /// `e = y - r_f` at the last sample.
    pub steady_state_error: Option<f64>,
    /// Why some of the above are `None` (`None` when all are computed).
    pub note: Option<StepNote>,
}

/// The keys of the step metrics in the metrics document and the sweep's
/// CSV, in this order: the numbers of [`StepMetrics::numbers`], then the note.
pub(crate) const STEP_KEYS: [&str; 7] = [
    "rise_time_s",
    "settling_time_s",
    "overshoot_percent",
    "peak",
    "peak_time_s",
    "steady_state_error",
    "step_metrics_note",
];

impl StepMetrics {
    /// The metrics that are numbers, in the order of [`STEP_KEYS`].
    pub(crate) fn numbers(&self) -> [Option<f64>; 6] {
        [
            self.rise_time_s,
            self.settling_time_s,
            self.overshoot_percent,
            self.peak,
            self.peak_time_s,
            self.steady_state_error,
        ]
    }

    /// Every metric `None`, for `note`.
    pub fn none(note: StepNote) -> Self {
        StepMetrics {
            rise_time_s: None,
            settling_time_s: None,
            overshoot_percent: None,
            peak: None,
            peak_time_s: None,
            steady_state_error: None,
            note: Some(note),
        }
    }
}

/// What the first sample at or after the step fixes.
#[derive(Clone, Copy, Debug)]
struct Start {
    /// `e_0 = y_0 - r_f = -D`.
    e0: f64,
    /// `sign(e_0)`.
    sign: f64,
    /// `(1 - RISE_LOW) |e_0|`: the rise starts when `sign · e ≤` this.
    low: f64,
    /// `(1 - RISE_HIGH) |e_0|`: the rise ends when `sign · e ≤` this.
    high: f64,
    /// `SETTLING_BAND |e_0|`: outside the band when `|e| ≥` this.
    band: f64,
}

/// The values a [`StepAccumulator`] keeps from sample to sample, from the
/// first sample of the step on.
#[derive(Clone, Copy, Debug)]
struct Running {
    rise_low: Option<f64>,
    rise_high: Option<f64>,
    settled: Option<f64>,
    beyond: f64,
    peak_dev: f64,
    peak_tau: f64,
    peak_e: f64,
}

/// The running values of a [`StepAccumulator`] over a batch of samples of
/// the step, held in locals (so that a caller can interleave them with its
/// own sums in one loop).
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepRun {
    st: Start,
    time: f64,
    v: Running,
}

impl StepRun {
    /// Adds the error `e` at `t` (at or after the step, in time order).
    #[inline(always)]
    pub(crate) fn update(&mut self, t: f64, e: f64) {
        let (st, time, v) = (&self.st, self.time, &mut self.v);
        // The remaining error in the direction of the step: |e_0| at the
        // start, 0 at the final value, negative beyond it.
        let q = st.sign * e;
        if v.rise_high.is_none() {
            if v.rise_low.is_none() && q <= st.low {
                v.rise_low = Some(t - time);
            }
            if q <= st.high {
                v.rise_high = Some(t - time);
            }
        }
        if e.abs() >= st.band {
            v.settled = None;
        } else if v.settled.is_none() {
            v.settled = Some(t - time);
        }
        if -q > v.beyond {
            v.beyond = -q;
        }
        let dev = (e - st.e0).abs();
        if dev > v.peak_dev {
            v.peak_dev = dev;
            v.peak_tau = t - time;
            v.peak_e = e;
        }
    }
}

/// Running step metrics of one channel: feed it the tracking error of every
/// output sample in time order ([`Self::push`]), read [`Self::finish`].
/// Constant memory; never allocates.
#[derive(Clone, Copy, Debug)]
pub struct StepAccumulator {
    shape: ReferenceShape,
    last_e: Option<f64>,
    /// `None` before the first sample of the step; `Some(None)` for a step
    /// of zero size.
    start: Option<Option<Start>>,
    v: Running,
}

impl StepAccumulator {
    /// An empty accumulator for a channel whose reference has `shape`.
    pub fn new(shape: ReferenceShape) -> Self {
        StepAccumulator {
            shape,
            last_e: None,
            start: None,
            v: Running {
                rise_low: None,
                rise_high: None,
                settled: None,
                beyond: f64::NEG_INFINITY,
                peak_dev: f64::NEG_INFINITY,
                peak_tau: f64::NAN,
                peak_e: f64::NAN,
            },
        }
    }

    /// The reference's shape it was built for.
    pub fn shape(&self) -> ReferenceShape {
        self.shape
    }

    /// Starts a batch of samples (of equal lengths, in time order): records
    /// the last error, and when the batch reaches into the step, returns the
    /// index of its first sample there and the running values to
    /// [`StepRun::update`] with every sample from that index on, then give
    /// back to [`Self::end`].
    #[inline]
    pub(crate) fn begin(&mut self, t: &[f64], e: &[f64]) -> Option<(usize, StepRun)> {
        self.last_e = Some(*e.last()?);
        let ReferenceShape::Step { time, .. } = self.shape else {
            return None;
        };
        // In time order, the samples of the step are a suffix.
        let k0 = t.iter().position(|&t| t >= time)?;
        let start = *self.start.get_or_insert_with(|| {
            let e0 = e.get(k0).copied().unwrap_or(f64::NAN);
            let a = e0.abs();
            (a > 0.0 && a.is_finite()).then(|| Start {
                e0,
                sign: e0.signum(),
                low: (1.0 - RISE_LOW) * a,
                high: (1.0 - RISE_HIGH) * a,
                band: SETTLING_BAND * a,
            })
        });
        Some((
            k0,
            StepRun {
                st: start?,
                time,
                v: self.v,
            },
        ))
    }

    /// Ends a batch begun by [`Self::begin`].
    #[inline]
    pub(crate) fn end(&mut self, r: StepRun) {
        self.v = r.v;
    }

    /// The metrics so far.
    pub fn finish(&self) -> StepMetrics {
        let final_value = match self.shape {
            ReferenceShape::Unknown => return StepMetrics::none(StepNote::NoReference),
            ReferenceShape::Varying => return StepMetrics::none(StepNote::Varying),
            ReferenceShape::SettlesTo { since, .. } => {
                return StepMetrics {
                    steady_state_error: self.last_e,
                    ..StepMetrics::none(StepNote::NotAStep { since })
                }
            }
            ReferenceShape::Step { final_value, .. } => final_value,
        };
        let st = match self.start {
            None => return StepMetrics::none(StepNote::NoSampleAfterStep),
            Some(None) => {
                return StepMetrics {
                    steady_state_error: self.last_e,
                    ..StepMetrics::none(StepNote::NoStep)
                }
            }
            Some(Some(st)) => st,
        };
        let (a, v) = (st.sign * st.e0, &self.v);
        StepMetrics {
            rise_time_s: v.rise_low.zip(v.rise_high).map(|(l, h)| h - l),
            settling_time_s: v.settled,
            overshoot_percent: Some(if v.beyond > 0.0 {
                100.0 * v.beyond / a
            } else {
                0.0
            }),
            peak: Some(final_value + v.peak_e),
            peak_time_s: Some(v.peak_tau),
            steady_state_error: self.last_e,
            note: None,
        }
    }
}

impl ErrorAccumulator for StepAccumulator {
    #[inline]
    fn push_all(&mut self, t: &[f64], e: &[f64]) {
        let (t, e) = common_length(t, e);
        // The running values held in locals across the batch.
        if let Some((k0, mut run)) = self.begin(t, e) {
            for (&t, &e) in t[k0..].iter().zip(&e[k0..]) {
                run.update(t, e);
            }
            self.end(run);
        }
    }
}

/// The step metrics of a recorded response: output `y[k]` at `t[k]` (in time
/// order), a step at `step_time` toward `final_value`: a [`StepAccumulator`]
/// fed `e = y - final_value` at every sample (those before `step_time` set
/// nothing).
pub fn step_info(t: &[f64], y: &[f64], step_time: f64, final_value: f64) -> StepMetrics {
    let mut acc = StepAccumulator::new(ReferenceShape::Step {
        time: step_time,
        final_value,
    });
    for (&t, &y) in t.iter().zip(y) {
        acc.push(t, y - final_value);
    }
    acc.finish()
}

/// `t` and `e` cut to the shorter one's length: the samples of a batch.
#[inline(always)]
pub(crate) fn common_length<'a>(t: &'a [f64], e: &'a [f64]) -> (&'a [f64], &'a [f64]) {
    let len = t.len().min(e.len());
    (&t[..len], &e[..len])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(h: f64, end: f64) -> Vec<f64> {
        (0..=(end / h).round() as usize)
            .map(|k| k as f64 * h)
            .collect()
    }

    #[test]
    fn first_order_closed_forms() {
        // y = 1 - exp(-t/tau): rise tau ln 9, settling tau ln 50, no overshoot.
        let (tau, h) = (0.5, 1e-4);
        let t = grid(h, 5.0);
        let y: Vec<f64> = t.iter().map(|t| 1.0 - (-t / tau).exp()).collect();
        let m = step_info(&t, &y, 0.0, 1.0);
        assert_eq!(m.note, None);
        let rise = m.rise_time_s.unwrap();
        assert!((rise - tau * 9f64.ln()).abs() <= 2.0 * h, "{rise}");
        let settle = m.settling_time_s.unwrap();
        assert!((settle - tau * 50f64.ln()).abs() <= h, "{settle}");
        assert_eq!(m.overshoot_percent, Some(0.0));
        // The peak of a monotone response is its last sample.
        assert_eq!(m.peak_time_s, Some(*t.last().unwrap()));
        assert!((m.peak.unwrap() - y.last().unwrap()).abs() < 1e-15);
        let sse = m.steady_state_error.unwrap();
        assert!((sse + (-5.0 / tau).exp()).abs() < 1e-15, "{sse}");
    }

    #[test]
    fn second_order_overshoot_and_peak_time_closed_forms() {
        // Underdamped unit step: overshoot exp(-pi zeta / sqrt(1 - zeta^2)) at
        // t_p = pi / omega_d.
        for zeta in [0.1_f64, 0.3, 0.5, 0.7] {
            let wn = 4.0;
            let wd = wn * (1.0 - zeta * zeta).sqrt();
            let phi = zeta.acos();
            let h = 1e-4;
            let t = grid(h, 20.0);
            let y: Vec<f64> = t
                .iter()
                .map(|&t| {
                    1.0 - (-zeta * wn * t).exp() * (wd * t + phi).sin() / (1.0 - zeta * zeta).sqrt()
                })
                .collect();
            let m = step_info(&t, &y, 0.0, 1.0);
            let os = 100.0 * (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
            let got = m.overshoot_percent.unwrap();
            assert!((got - os).abs() < 1e-5, "zeta {zeta}: {got} vs {os}");
            let tp = std::f64::consts::PI / wd;
            assert!((m.peak_time_s.unwrap() - tp).abs() <= h, "zeta {zeta}");
            assert!((m.peak.unwrap() - (1.0 + os / 100.0)).abs() < 1e-7);
            // Settled within the run: the envelope exp(-zeta wn t)/sqrt(1-z²)
            // bounds the last exit from the band.
            let bound = -(0.02 * (1.0 - zeta * zeta).sqrt()).ln() / (zeta * wn);
            let ts = m.settling_time_s.unwrap();
            assert!(ts <= bound + h && ts > 0.0, "zeta {zeta}: {ts} vs {bound}");
        }
    }

    #[test]
    fn offsets_and_negative_steps_are_measured_from_the_value_at_the_step() {
        // The first-order response from 2 down to -1 starting at t_s = 1 s;
        // before the step the samples hold at 2 and are not counted.
        let (tau, h, ts) = (0.25, 1e-4, 1.0);
        let t = grid(h, 4.0);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < ts {
                    2.0
                } else {
                    -1.0 + 3.0 * (-(t - ts) / tau).exp()
                }
            })
            .collect();
        let m = step_info(&t, &y, ts, -1.0);
        assert!((m.rise_time_s.unwrap() - tau * 9f64.ln()).abs() <= 2.0 * h);
        assert!((m.settling_time_s.unwrap() - tau * 50f64.ln()).abs() <= h);
        assert_eq!(m.overshoot_percent, Some(0.0));
        assert!((m.peak.unwrap() - y.last().unwrap()).abs() < 1e-15);
    }

    #[test]
    fn undefined_metrics_are_none_with_a_reason() {
        let t = grid(0.01, 1.0);
        // Never reaches 90 %, never settles: rise and settling undefined.
        let y: Vec<f64> = t.iter().map(|t| 0.5 * t).collect();
        let m = step_info(&t, &y, 0.0, 1.0);
        assert_eq!(
            (m.rise_time_s, m.settling_time_s, m.note),
            (None, None, None)
        );
        assert!(m.overshoot_percent.is_some());
        // Starts at the final value: no step.
        let m = step_info(&t, &vec![1.0; t.len()], 0.0, 1.0);
        assert_eq!(m.note, Some(StepNote::NoStep));
        assert_eq!(m.steady_state_error, Some(0.0));
        assert_eq!(m.rise_time_s, None);
        // A step after the last sample.
        let m = step_info(&t, &y, 2.0, 1.0);
        assert_eq!(m.note, Some(StepNote::NoSampleAfterStep));
        let mut acc = StepAccumulator::new(ReferenceShape::Varying);
        acc.push_all(&t, &y);
        assert_eq!(acc.finish(), StepMetrics::none(StepNote::Varying));
    }

    #[test]
    fn reference_shapes() {
        let c = |v: f64| Signal::Constant { value: v };
        let step = |time: f64| Signal::Step {
            time,
            before: 0.0,
            after: 1.0,
        };
        let shape = |s: &Signal| ReferenceShape::of(s, 0.0, 10.0);
        let step_at = |time: f64, final_value: f64| ReferenceShape::Step { time, final_value };
        let settles =
            |since: f64, final_value: f64| ReferenceShape::SettlesTo { since, final_value };
        assert_eq!(shape(&c(1.0)), step_at(0.0, 1.0));
        assert_eq!(shape(&step(2.0)), step_at(2.0, 1.0));
        // A step at or before the start is a constant; after the end, too.
        assert_eq!(shape(&step(0.0)), step_at(0.0, 1.0));
        assert_eq!(shape(&step(11.0)), step_at(0.0, 0.0));
        // Two steps at the same time are one; at different times, not a step.
        assert_eq!(
            shape(&Signal::Sum(vec![step(3.0), step(3.0), c(0.5)])),
            step_at(3.0, 2.5)
        );
        assert_eq!(
            shape(&Signal::Sum(vec![step(3.0), step(4.0)])),
            settles(4.0, 2.0)
        );
        // A piecewise reference whose pieces are equal has no jump.
        let pw = |a: f64, b: f64| Signal::Piecewise {
            breaks: vec![5.0],
            pieces: vec![c(a), c(b)],
        };
        assert_eq!(shape(&pw(1.0, 1.0)), step_at(0.0, 1.0));
        assert_eq!(shape(&pw(1.0, 2.0)), step_at(5.0, 2.0));
        let move4 = Signal::Quintic {
            start: 0.0,
            duration: 4.0,
            from: 0.0,
            to: 1.5,
        };
        assert_eq!(shape(&move4), settles(4.0, 1.5));
        let sine = Signal::Sine {
            amplitude: 1.0,
            omega: 1.0,
            phase: 0.0,
            offset: 0.0,
        };
        assert_eq!(shape(&sine), ReferenceShape::Varying);
        let ramp = Signal::Ramp {
            slope: 0.5,
            start: 0.0,
            offset: 0.0,
        };
        assert_eq!(
            shape(&Signal::Sum(vec![ramp, sine.clone()])),
            ReferenceShape::Varying
        );
        // A piecewise reference ending on a sine varies; ending on a constant,
        // it settles from its last break.
        let ends = |last: Signal| Signal::Piecewise {
            breaks: vec![2.0, 6.0],
            pieces: vec![c(0.0), sine.clone(), last],
        };
        assert_eq!(shape(&ends(sine.clone())), ReferenceShape::Varying);
        assert_eq!(shape(&ends(c(3.0))), settles(6.0, 3.0));
    }
}
