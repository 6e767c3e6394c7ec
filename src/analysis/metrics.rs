//! Per-channel tracking metrics, computed on the fly from the output samples.
//!
//! Every metric is a running sum over the output samples `t_k` (so a run can
//! keep no time series at all), with integrals by the trapezoidal rule. Errors
//! are in the channel's own [`Unit`] (rad for an angle, m for a linear axis),
//! degrees only for an angle:
//!
//! * `mean_abs_error`: mean of `|e_k|`; `rms_error`, `max_abs_error`: RMS and
//!   maximum (channel unit).
//! * `mean_abs_error_deg`, `rms_error_deg`, `max_abs_error_deg`: the same in
//!   degrees, for an angle channel only (the paper's "absolute average error",
//!   Tables 2-4); NaN for a linear channel and absent from its JSON.
//! * `iae = ∫|e| dt` (unit·s), `itae = ∫ t |e| dt` (unit·s²).
//! * `control_tv = Σ |u_k - u_{k-1}|`: total variation of the input, a
//!   chattering measure (input units).
//! * `control_energy = ∫ u² dt`, `max_abs_control = max |u_k|`.
//! * `x3_rms_estimation_error`: RMS of `x3 - x̂3` over the samples.
//! * `stability_margin = K - (l1/εo) max_k |x̃2(t_k)|` (eq 44): positive when
//!   the sampled velocity-estimation error kept the reaching condition.
//!
//! * the step metrics ([`crate::analysis::step`]): rise time, settling time, overshoot,
//!   peak, peak time and steady-state error, when the reference is a step.
//!
//! The error and step metrics need only the error samples:
//! [`TrackingAccumulator`] computes them alone (`esosmc run --tracking-only`),
//! with the same arithmetic, so they equal those of the full
//! [`ChannelAccumulator`] bit for bit.

use crate::analysis::step::{
    common_length, ReferenceShape, StepAccumulator, StepMetrics, STEP_KEYS,
};
use crate::analysis::ErrorAccumulator;
use serde::ser::SerializeStruct;
use serde::{Serialize, Serializer};

/// The unit of a channel's position (and of its error).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub enum Unit {
    /// An angle, rad (errors also shown in degrees).
    #[default]
    #[serde(rename = "rad")]
    Rad,
    /// A length, m.
    #[serde(rename = "m")]
    M,
}

impl Unit {
    /// Whether the channel is an angle.
    pub fn is_angle(self) -> bool {
        self == Unit::Rad
    }

    /// The unit's symbol, as in the JSON (`rad`, `m`).
    pub fn as_str(self) -> &'static str {
        match self {
            Unit::Rad => "rad",
            Unit::M => "m",
        }
    }

    /// The unit errors are shown in: `deg` for an angle, else the unit.
    pub fn display(self) -> &'static str {
        match self {
            Unit::Rad => "deg",
            Unit::M => "m",
        }
    }

    /// `v` (in the unit) in the display unit: degrees for an angle.
    pub fn to_display(self, v: f64) -> f64 {
        match self {
            Unit::Rad => v.to_degrees(),
            Unit::M => v,
        }
    }
}

/// The metrics of one channel of one run: its tracking-error metrics and the
/// control and estimation ones. The tracking-error fields read through
/// [`Deref`](std::ops::Deref) (`m.mean_abs_error`).
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelMetrics {
    /// The tracking-error metrics (what `--tracking-only` computes alone).
    pub tracking: TrackingMetrics,
    /// Σ|Δu| over the output samples.
    pub control_tv: f64,
    /// ∫u² dt.
    pub control_energy: f64,
    /// max |u|.
    pub max_abs_control: f64,
    /// RMS of the extended-state estimation error x3 - x̂3.
    pub x3_rms_estimation_error: f64,
    /// K - (l1/εo) max|x̃2| (eq 44); null for laws without that condition.
    pub stability_margin: Option<f64>,
}

impl std::ops::Deref for ChannelMetrics {
    type Target = TrackingMetrics;

    fn deref(&self) -> &TrackingMetrics {
        &self.tracking
    }
}

/// The tracking-error metrics of one channel of one run: the part of
/// [`ChannelMetrics`] that needs only the error samples.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackingMetrics {
    /// Channel name (`x`, `q1`, `q2`).
    pub channel: String,
    /// The channel's unit.
    pub unit: Unit,
    /// Mean of |e| over the output samples, degrees (docs/model.md §7); NaN for a
    /// linear channel.
    pub mean_abs_error_deg: f64,
    /// RMS of e, degrees; NaN for a linear channel.
    pub rms_error_deg: f64,
    /// Max of |e|, degrees; NaN for a linear channel.
    pub max_abs_error_deg: f64,
    /// Mean of |e|, in the channel's unit.
    pub mean_abs_error: f64,
    /// RMS of e, in the channel's unit.
    pub rms_error: f64,
    /// Max of |e|, in the channel's unit.
    pub max_abs_error: f64,
    /// ∫|e| dt, unit·s.
    pub iae: f64,
    /// ∫ t |e| dt, unit·s².
    pub itae: f64,
    /// Number of output samples.
    pub samples: u64,
    /// The step metrics ([`crate::analysis::step`]).
    pub step: StepMetrics,
}

impl TrackingMetrics {
    /// Mean, RMS and max |e| in degrees (NaN for a linear channel).
    pub fn errors_deg(&self) -> [f64; 3] {
        [
            self.mean_abs_error_deg,
            self.rms_error_deg,
            self.max_abs_error_deg,
        ]
    }

    /// Mean, RMS and max |e| in the channel's unit.
    pub fn errors(&self) -> [f64; 3] {
        [self.mean_abs_error, self.rms_error, self.max_abs_error]
    }
}

/// A channel's metrics, either kind: its tracking-error part, which the
/// serialisation, the tables and the sweep's rows read of either.
pub(crate) trait Tracked {
    /// The tracking-error metrics.
    fn tracked(&self) -> &TrackingMetrics;
}

impl Tracked for TrackingMetrics {
    fn tracked(&self) -> &TrackingMetrics {
        self
    }
}

impl Tracked for ChannelMetrics {
    fn tracked(&self) -> &TrackingMetrics {
        &self.tracking
    }
}

/// Serialises a channel's metrics as the struct `name` of `len` fields: the
/// tracking-error ones of `v`, with `more` (the control and estimation ones)
/// between the integrals and `samples`; the `_deg` errors only for an angle
/// channel.
fn serialize_channel<S: Serializer>(
    s: S,
    name: &'static str,
    len: usize,
    v: &TrackingMetrics,
    more: impl FnOnce(&mut S::SerializeStruct) -> Result<(), S::Error>,
) -> Result<S::Ok, S::Error> {
    const DEG: [&str; 3] = ["mean_abs_error_deg", "rms_error_deg", "max_abs_error_deg"];
    let mut st = s.serialize_struct(name, len)?;
    st.serialize_field("channel", &v.channel)?;
    st.serialize_field("unit", &v.unit)?;
    for (key, x) in DEG.into_iter().zip(v.errors_deg()) {
        if v.unit.is_angle() {
            st.serialize_field(key, &x)?;
        } else {
            st.skip_field(key)?;
        }
    }
    st.serialize_field("iae", &v.iae)?;
    st.serialize_field("itae", &v.itae)?;
    more(&mut st)?;
    st.serialize_field("samples", &v.samples)?;
    let m = v.step;
    st.serialize_field("mean_abs_error", &v.mean_abs_error)?;
    st.serialize_field("rms_error", &v.rms_error)?;
    st.serialize_field("max_abs_error", &v.max_abs_error)?;
    for (key, x) in STEP_KEYS.into_iter().zip(m.numbers()) {
        st.serialize_field(key, &x)?;
    }
    st.serialize_field(STEP_KEYS[6], &m.note)?;
    st.end()
}

/// JSON keys in this order: `channel`, `unit`, the `_deg` errors (angle
/// channels only), `iae`, `itae`, `control_tv`, `control_energy`,
/// `max_abs_control`, `x3_rms_estimation_error`, `stability_margin`,
/// `samples`, `mean_abs_error`, `rms_error`, `max_abs_error`, `rise_time_s`,
/// `settling_time_s`, `overshoot_percent`, `peak`, `peak_time_s`,
/// `steady_state_error`, `step_metrics_note`; null where undefined.
impl Serialize for ChannelMetrics {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serialize_channel(s, "ChannelMetrics", 23, &self.tracking, |st| {
            st.serialize_field("control_tv", &self.control_tv)?;
            st.serialize_field("control_energy", &self.control_energy)?;
            st.serialize_field("max_abs_control", &self.max_abs_control)?;
            st.serialize_field("x3_rms_estimation_error", &self.x3_rms_estimation_error)?;
            st.serialize_field("stability_margin", &self.stability_margin)
        })
    }
}

/// JSON keys as [`ChannelMetrics`]'s, without the control and estimation
/// ones.
impl Serialize for TrackingMetrics {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serialize_channel(s, "TrackingMetrics", 18, self, |_| Ok(()))
    }
}

/// Running sums of the tracking error of one channel, and its step metrics.
#[derive(Clone, Debug)]
pub struct TrackingAccumulator {
    unit: Unit,
    step: StepAccumulator,
    n: u64,
    sum_abs_e: f64,
    sum_sq_e: f64,
    max_abs_e: f64,
    iae: f64,
    itae: f64,
    prev: Option<(f64, f64)>, // (t, |e|)
}

impl Default for TrackingAccumulator {
    fn default() -> Self {
        Self::new()
    }
}

impl TrackingAccumulator {
    /// An empty accumulator for a channel in rad whose reference is not known
    /// (no step metrics): [`Self::for_channel`] with [`ReferenceShape::Unknown`].
    pub fn new() -> Self {
        Self::for_channel(Unit::Rad, ReferenceShape::Unknown)
    }

    /// An empty accumulator for a channel in `unit` whose reference has
    /// `shape` on the run's window.
    pub fn for_channel(unit: Unit, shape: ReferenceShape) -> Self {
        TrackingAccumulator {
            unit,
            step: StepAccumulator::new(shape),
            n: 0,
            sum_abs_e: 0.0,
            sum_sq_e: 0.0,
            max_abs_e: 0.0,
            iae: 0.0,
            itae: 0.0,
            prev: None,
        }
    }

    /// The error sums over a batch, calling `each(k, t[k], e[k])` for every
    /// sample in turn.
    #[inline(always)]
    fn sums(&mut self, t: &[f64], e: &[f64], mut each: impl FnMut(usize, f64, f64)) {
        let (Some(&t_first), Some(&e_first)) = (t.first(), e.first()) else {
            return;
        };
        each(0, t_first, e_first);
        let (mut n, mut sum_abs_e, mut sum_sq_e, mut max_abs_e) =
            (self.n, self.sum_abs_e, self.sum_sq_e, self.max_abs_e);
        let (mut iae, mut itae) = (self.iae, self.itae);
        // The first sample of the batch pairs with the stored previous one, if
        // any; every later one with its predecessor in the batch.
        let ae = e_first.abs();
        n += 1;
        sum_abs_e += ae;
        sum_sq_e += e_first * e_first;
        max_abs_e = max_of(max_abs_e, ae);
        if let Some((t0, ae0)) = self.prev {
            let h = t_first - t0;
            iae += 0.5 * h * (ae0 + ae);
            itae += 0.5 * h * (t0 * ae0 + t_first * ae);
        }
        let (mut t0, mut ae0) = (t_first, ae);
        for (k, (&t, &e)) in t[1..].iter().zip(&e[1..]).enumerate() {
            each(k + 1, t, e);
            let ae = e.abs();
            n += 1;
            sum_abs_e += ae;
            sum_sq_e += e * e;
            max_abs_e = max_of(max_abs_e, ae);
            let h = t - t0;
            iae += 0.5 * h * (ae0 + ae);
            itae += 0.5 * h * (t0 * ae0 + t * ae);
            (t0, ae0) = (t, ae);
        }
        *self = TrackingAccumulator {
            unit: self.unit,
            step: self.step,
            n,
            sum_abs_e,
            sum_sq_e,
            max_abs_e,
            iae,
            itae,
            prev: Some((t0, ae0)),
        };
    }

    /// The metrics so far.
    pub fn finish(&self, channel: &str) -> TrackingMetrics {
        let n = self.n.max(1) as f64;
        let mean = self.sum_abs_e / n;
        let rms = (self.sum_sq_e / n).sqrt();
        let deg = |v: f64| {
            if self.unit.is_angle() {
                v.to_degrees()
            } else {
                f64::NAN
            }
        };
        TrackingMetrics {
            channel: channel.to_string(),
            unit: self.unit,
            mean_abs_error_deg: deg(mean),
            rms_error_deg: deg(rms),
            max_abs_error_deg: deg(self.max_abs_e),
            mean_abs_error: mean,
            rms_error: rms,
            max_abs_error: self.max_abs_e,
            iae: self.iae,
            itae: self.itae,
            samples: self.n,
            step: self.step.finish(),
        }
    }
}

impl ErrorAccumulator for TrackingAccumulator {
    #[inline(always)]
    fn push_all(&mut self, t: &[f64], e: &[f64]) {
        let (t, e) = common_length(t, e);
        // The running sums held in locals across the batch (`sums`), not
        // stored and reloaded per sample; the step metrics in the same loop:
        // one pass over the samples.
        match self.step.begin(t, e) {
            Some((k0, mut run)) => {
                self.sums(t, e, |k, t, e| {
                    if k >= k0 {
                        run.update(t, e)
                    }
                });
                self.step.end(run);
            }
            None => self.sums(t, e, |_, _, _| {}),
        }
    }
}

/// `f64::max(m, a)` for a running maximum `m` that is never NaN, with one
/// comparison: a NaN `a` leaves `m`, as `f64::max` does.
#[inline(always)]
fn max_of(m: f64, a: f64) -> f64 {
    if a > m {
        a
    } else {
        m
    }
}

/// Running sums for one channel.
#[derive(Clone, Debug)]
pub struct ChannelAccumulator {
    margin_terms: Option<(f64, f64)>,
    tracking: TrackingAccumulator,
    tv: f64,
    energy: f64,
    max_abs_u: f64,
    sum_sq_x3: f64,
    max_abs_x2_err: f64,
    prev: Option<(f64, f64)>, // (t, u)
}

/// What one output sample of a channel contributes.
#[derive(Clone, Copy, Debug, Default)]
pub struct MetricSample {
    /// Time (s).
    pub t: f64,
    /// Tracking error `e = y - r` (channel unit).
    pub e: f64,
    /// Applied input.
    pub u: f64,
    /// `x3 - x̂3`.
    pub x3_error: f64,
    /// `x2 - x̂2`.
    pub x2_error: f64,
}

impl ChannelAccumulator {
    /// An empty accumulator for a channel in rad whose reference is not known
    /// (no step metrics); `margin_terms = (K, l1/εo)` when the law has eq 44.
    pub fn new(margin_terms: Option<(f64, f64)>) -> Self {
        Self::for_channel(margin_terms, Unit::Rad, ReferenceShape::Unknown)
    }

    /// An empty accumulator for a channel in `unit` whose reference has
    /// `shape` on the run's window; `margin_terms` as for [`Self::new`].
    pub fn for_channel(
        margin_terms: Option<(f64, f64)>,
        unit: Unit,
        shape: ReferenceShape,
    ) -> Self {
        ChannelAccumulator {
            margin_terms,
            tracking: TrackingAccumulator::for_channel(unit, shape),
            tv: 0.0,
            energy: 0.0,
            max_abs_u: 0.0,
            sum_sq_x3: 0.0,
            max_abs_x2_err: 0.0,
            prev: None,
        }
    }

    /// Adds one output sample (samples must come in time order).
    #[inline]
    pub fn push(&mut self, s: &MetricSample) {
        self.tracking.push(s.t, s.e);
        self.max_abs_u = self.max_abs_u.max(s.u.abs());
        self.sum_sq_x3 += s.x3_error * s.x3_error;
        self.max_abs_x2_err = self.max_abs_x2_err.max(s.x2_error.abs());
        if let Some((t0, u0)) = self.prev {
            let h = s.t - t0;
            self.tv += (s.u - u0).abs();
            self.energy += 0.5 * h * (u0 * u0 + s.u * s.u);
        }
        self.prev = Some((s.t, s.u));
    }

    /// The metrics so far.
    pub fn finish(&self, channel: &str) -> ChannelMetrics {
        let n = self.tracking.n.max(1) as f64;
        ChannelMetrics {
            tracking: self.tracking.finish(channel),
            control_tv: self.tv,
            control_energy: self.energy,
            max_abs_control: self.max_abs_u,
            x3_rms_estimation_error: (self.sum_sq_x3 / n).sqrt(),
            stability_margin: self
                .margin_terms
                .map(|(k, gain)| k - gain * self.max_abs_x2_err),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrals_are_exact_for_linear_signals() {
        // e(t) = t on [0, 1] sampled at 11 points: trapezoid is exact for ∫|e|.
        let mut acc = ChannelAccumulator::new(Some((10.0, 3.0)));
        for k in 0..=10 {
            let t = k as f64 / 10.0;
            acc.push(&MetricSample {
                t,
                e: t,
                u: 2.0 * t,
                x3_error: 1.0,
                x2_error: -t,
            });
        }
        let m = acc.finish("x");
        assert!((m.iae - 0.5).abs() < 1e-15);
        assert!((m.mean_abs_error_deg - 0.5_f64.to_degrees()).abs() < 1e-12);
        assert!((m.max_abs_error_deg - 1.0_f64.to_degrees()).abs() < 1e-12);
        assert!((m.control_tv - 2.0).abs() < 1e-14);
        assert_eq!(m.x3_rms_estimation_error, 1.0);
        assert_eq!(m.stability_margin, Some(10.0 - 3.0));
        assert_eq!(m.samples, 11);
        // ∫ u² = ∫ 4 t² = 4/3; the trapezoid overestimates by h²/12·∫u'' = 4·2/12·0.01.
        assert!((m.control_energy - (4.0 / 3.0 + 0.01 * 8.0 / 12.0)).abs() < 1e-12);
    }
}
