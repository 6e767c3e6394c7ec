//! Number and signal formatting for the report's text.

use super::*;

pub(super) fn f6(v: f64) -> String {
    format!("{v:.6}")
}

pub(super) fn f0(v: f64) -> String {
    format!("{v:.0}")
}

pub(super) fn f1(v: f64) -> String {
    format!("{v:.1}")
}

/// A fraction as a percentage: two decimals, or two significant digits when
/// below 0.01 %.
pub(super) fn pct(v: f64) -> String {
    let x = 100.0 * v;
    if x > 0.0 && x < 0.01 {
        format!("{x:.1e}")
    } else {
        format!("{x:.2}")
    }
}

pub(super) fn f3(v: f64) -> String {
    format!("{v:.3}")
}

pub(super) fn f4(v: f64) -> String {
    format!("{v:.4}")
}

/// A parameter value: shortest decimal form, with π fractions named.
pub fn fmt_num(v: f64) -> String {
    let pi = std::f64::consts::PI;
    for den in [1.0, 2.0, 3.0, 4.0, 6.0] {
        let num = v / pi * den;
        if v != 0.0 && (num - num.round()).abs() < 1e-12 && num.round().abs() <= 12.0 {
            let n = num.round() as i64;
            let head = match n {
                1 => "π".to_string(),
                -1 => "-π".to_string(),
                _ => format!("{n}π"),
            };
            return if den == 1.0 {
                head
            } else {
                format!("{head}/{den}")
            };
        }
    }
    if v != 0.0 && v.abs() < 1e-3 {
        return format!("{v:e}");
    }
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// A signal as a formula of t.
pub fn describe(sig: &Signal) -> String {
    match sig {
        Signal::Constant { value } => fmt_num(*value),
        Signal::Step {
            time,
            before,
            after,
        } => format!(
            "{} for t < {} s, {} after",
            fmt_num(*before),
            fmt_num(*time),
            fmt_num(*after)
        ),
        &Signal::Ramp {
            slope,
            start,
            offset,
        } => describe_ramp(slope, start, offset),
        &Signal::Sine {
            amplitude,
            omega,
            phase,
            offset,
        } => describe_sine([amplitude, omega, phase, offset]),
        Signal::Sum(terms) => terms.iter().map(describe).collect::<Vec<_>>().join(" + "),
        Signal::Piecewise { breaks, pieces } => describe_piecewise(breaks, pieces),
        Signal::Quintic {
            start,
            duration,
            from,
            to,
        } => format!(
            "quintic from {} to {} over {} ≤ t ≤ {} s, then held",
            fmt_num(*from),
            fmt_num(*to),
            fmt_num(*start),
            fmt_num(start + duration)
        ),
    }
}

/// `offset + slope (t − start)`, leaving out what is 0 (or a unit slope).
pub(super) fn describe_ramp(slope: f64, start: f64, offset: f64) -> String {
    let t = if start == 0.0 {
        "t".to_string()
    } else {
        format!("(t − {})", fmt_num(start))
    };
    let base = if slope == 1.0 {
        t
    } else {
        format!("{} {t}", fmt_num(slope))
    };
    if offset == 0.0 {
        base
    } else {
        format!("{} + {base}", fmt_num(offset))
    }
}

/// `offset + amplitude sin(omega t + phase)`, leaving out what is 0 (or a
/// unit coefficient).
pub(super) fn describe_sine([amplitude, omega, phase, offset]: [f64; 4]) -> String {
    let coef = |v: f64| {
        if v == 1.0 {
            String::new()
        } else {
            format!("{} ", fmt_num(v))
        }
    };
    let mut s = format!("{}sin({}t", coef(amplitude), coef(omega));
    if phase != 0.0 {
        s += &format!(" + {}", fmt_num(phase));
    }
    s.push(')');
    if offset != 0.0 {
        s = format!("{} + {s}", fmt_num(offset));
    }
    s
}

/// Each piece with the interval it holds on.
pub(super) fn describe_piecewise(breaks: &[f64], pieces: &[Signal]) -> String {
    let mut parts = Vec::new();
    for (i, p) in pieces.iter().enumerate() {
        let when = match (i.checked_sub(1).map(|j| breaks[j]), breaks.get(i)) {
            (None, Some(b)) => format!("t < {} s", fmt_num(*b)),
            (Some(a), Some(b)) => format!("{} ≤ t < {} s", fmt_num(a), fmt_num(*b)),
            (Some(a), None) => format!("t ≥ {} s", fmt_num(a)),
            (None, None) => "all t".into(),
        };
        parts.push(format!("{} for {when}", describe(p)));
    }
    parts.join("; ")
}
