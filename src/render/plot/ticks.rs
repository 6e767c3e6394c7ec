//! Axes: data ranges, "nice" tick positions and their labels, on linear and
//! base-10 logarithmic axes.

use plotters::coord::ranged1d::Ranged;

/// A "nice" tick step for a span: 1, 2 or 5 times a power of ten, giving
/// about `target` intervals.
fn nice_step(span: f64, target: f64) -> f64 {
    let raw = span / target;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let m = if f < 1.5 {
        1.0
    } else if f < 3.5 {
        2.0
    } else if f < 7.5 {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// Ticks of a linear axis: (bold points, light points, decimals of labels).
pub(super) fn linear_ticks(lo: f64, hi: f64, target: f64) -> (Vec<f64>, Vec<f64>, usize) {
    let step = nice_step(hi - lo, target);
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let mut bold = Vec::new();
    let mut k = (lo / step).ceil();
    while k * step <= hi + step * 1e-9 {
        let v = k * step;
        bold.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
        k += 1.0;
    }
    let minor = step / 5.0;
    let mut light = Vec::new();
    let mut k = (lo / minor).ceil();
    while k * minor <= hi + minor * 1e-9 {
        light.push(k * minor);
        k += 1.0;
    }
    (bold, light, decimals)
}

/// Ticks of a log axis in log10 units: decades bold, 2…9 light. An axis that
/// spans fewer than three decade ticks also labels 2 and 5 times each decade.
pub(super) fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let mut bold = Vec::new();
    let mut light = Vec::new();
    let mut d = lo.floor() as i32;
    while (d as f64) <= hi + 1e-9 {
        if d as f64 >= lo - 1e-9 {
            bold.push(d as f64);
        }
        for m in 2..10 {
            let v = d as f64 + (m as f64).log10();
            if v >= lo && v <= hi {
                light.push(v);
            }
        }
        d += 1;
    }
    if bold.len() < 3 {
        let (two, five) = (2f64.log10(), 5f64.log10());
        let promoted: Vec<f64> = light
            .iter()
            .copied()
            .filter(|v| {
                let f = v - v.floor();
                (f - two).abs() < 1e-9 || (f - five).abs() < 1e-9
            })
            .collect();
        light.retain(|v| !promoted.contains(v));
        bold.extend(promoted);
        bold.sort_by(f64::total_cmp);
    }
    (bold, light)
}

/// A linear f64 axis with given bold (labelled) and light grid points.
#[derive(Clone, Debug)]
pub(super) struct Ticked {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) bold: Vec<f64>,
    pub(super) light: Vec<f64>,
}

impl Ranged for Ticked {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        if self.hi == self.lo {
            return (limit.0 + limit.1) / 2;
        }
        let f = (v - self.lo) / (self.hi - self.lo);
        let px = limit.0 as f64 + f * (limit.1 - limit.0) as f64;
        px.round().clamp(-1e7, 1e7) as i32
    }

    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Label of a tick: fixed decimals, no "-0".
pub(super) fn fmt_tick(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// Label of a log tick `10^v` (a decade, or 2 or 5 times one).
pub(super) fn fmt_decade(v: f64) -> String {
    let d = v.floor() as i32;
    let m = 10f64.powf(v - d as f64).round();
    if d >= 0 {
        format!("{}", m * 10f64.powi(d))
    } else {
        format!("{:.*}", (-d) as usize, m * 10f64.powi(d))
    }
}

/// The data range of the finite values, padded by 5 % (a unit span around a
/// constant).
pub(super) fn padded_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo <= 1e-12 * (1.0 + lo.abs()) {
        let h = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - h, hi + h);
    }
    let p = (hi - lo) * pad;
    (lo - p, hi + p)
}
