//! Reference and disturbance tables (`[[reference]]`, `[[disturbance]]`, and
//! the terms and pieces of composite signals).

use super::error::ScenarioError;
use super::keys::{required, unknown_kind, Cx, Num, SNum};
use crate::model::signal::Signal;
use serde::Deserialize;
use std::ops::Range;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSignal {
    kind: Spanned<String>,
    value: Option<SNum>,
    time_s: Option<SNum>,
    before: Option<SNum>,
    after: Option<SNum>,
    slope: Option<SNum>,
    start_s: Option<SNum>,
    offset: Option<SNum>,
    amplitude: Option<SNum>,
    omega_rad_s: Option<SNum>,
    phase_rad: Option<SNum>,
    terms: Option<Vec<Spanned<RawSignal>>>,
    breaks_s: Option<Spanned<Vec<Num>>>,
    pieces: Option<Vec<Spanned<RawSignal>>>,
    duration_s: Option<SNum>,
    from: Option<SNum>,
    to: Option<SNum>,
}

/// Every signal kind with the keys it takes: a key given that is not its
/// kind's is refused.
const SIGNAL_KEYS: &[(&str, &[&str])] = &[
    ("constant", &["value"]),
    ("step", &["time_s", "before", "after"]),
    ("ramp", &["slope", "start_s", "offset"]),
    ("sine", &["amplitude", "omega_rad_s", "phase_rad", "offset"]),
    ("sum", &["terms"]),
    ("piecewise", &["breaks_s", "pieces"]),
    ("quintic", &["start_s", "duration_s", "from", "to"]),
];

/// Where a signal table is (its span and dotted key) and what it is, for
/// its errors.
struct Here<'a> {
    cx: &'a Cx<'a>,
    table: Range<usize>,
    key: &'a str,
    what: String,
}

impl Here<'_> {
    /// The dotted key of `name` in this table.
    fn k(&self, name: &str) -> String {
        format!("{}.{name}", self.key)
    }

    /// A required key.
    fn need<'v, T>(&self, v: &'v Option<T>, name: &str) -> Result<&'v T, ScenarioError> {
        required(self.cx, v, self.table.clone(), &self.k(name), &self.what)
    }

    /// A required number.
    fn num(&self, v: &Option<SNum>, name: &str) -> Result<f64, ScenarioError> {
        Ok(self.need(v, name)?.get_ref().0)
    }

    /// The signals of the required list `name` (`terms`, `pieces`).
    fn sub(
        &self,
        list: &Option<Vec<Spanned<RawSignal>>>,
        name: &str,
    ) -> Result<Vec<Signal>, ScenarioError> {
        self.need(list, name)?
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let key = format!("{}.{name}[{i}]", self.key);
                s.get_ref().validate(self.cx, s.span(), &key)
            })
            .collect()
    }
}

/// An optional number with its default.
fn opt(v: &Option<SNum>, default: f64) -> f64 {
    v.as_ref().map_or(default, |s| s.get_ref().0)
}

impl RawSignal {
    /// The signal of this table (at `table`, named `key` in errors).
    pub(crate) fn validate(
        &self,
        cx: &Cx,
        table: Range<usize>,
        key: &str,
    ) -> Result<Signal, ScenarioError> {
        let kind = self.kind.get_ref().as_str();
        let here = Here {
            cx,
            table,
            key,
            what: format!("a {kind} signal"),
        };
        let Some((_, allowed)) = SIGNAL_KEYS.iter().find(|(k, _)| *k == kind) else {
            let all: Vec<&str> = SIGNAL_KEYS.iter().map(|(k, _)| *k).collect();
            return Err(unknown_kind(cx, &self.kind, &here.k("kind"), &all));
        };
        for (name, span) in self.given() {
            if !allowed.contains(&name) {
                let message = format!("not a parameter of {}", here.what);
                return Err(cx.err(span, here.k(name), message));
            }
        }
        match kind {
            "constant" => Ok(Signal::Constant {
                value: here.num(&self.value, "value")?,
            }),
            "step" => Ok(Signal::Step {
                time: here.num(&self.time_s, "time_s")?,
                before: here.num(&self.before, "before")?,
                after: here.num(&self.after, "after")?,
            }),
            "ramp" => Ok(Signal::Ramp {
                slope: here.num(&self.slope, "slope")?,
                start: opt(&self.start_s, 0.0),
                offset: opt(&self.offset, 0.0),
            }),
            "sine" => self.sine(&here),
            "sum" => self.sum(&here),
            "piecewise" => self.piecewise(&here),
            _ => self.quintic(&here),
        }
    }

    fn sine(&self, here: &Here) -> Result<Signal, ScenarioError> {
        let omega = here.need(&self.omega_rad_s, "omega_rad_s")?;
        Ok(Signal::Sine {
            amplitude: here.num(&self.amplitude, "amplitude")?,
            omega: here.cx.non_negative(omega, &here.k("omega_rad_s"))?,
            phase: opt(&self.phase_rad, 0.0),
            offset: opt(&self.offset, 0.0),
        })
    }

    fn sum(&self, here: &Here) -> Result<Signal, ScenarioError> {
        let terms = here.sub(&self.terms, "terms")?;
        if terms.is_empty() {
            return Err(here.cx.err(
                here.table.clone(),
                here.k("terms"),
                "a sum needs at least one term",
            ));
        }
        Ok(Signal::Sum(terms))
    }

    fn piecewise(&self, here: &Here) -> Result<Signal, ScenarioError> {
        let breaks = here.need(&self.breaks_s, "breaks_s")?;
        let pieces = here.sub(&self.pieces, "pieces")?;
        let b: Vec<f64> = breaks.get_ref().iter().map(|n| n.0).collect();
        if b.windows(2).any(|w| w[0] >= w[1]) {
            return Err(here.cx.err(
                breaks.span(),
                here.k("breaks_s"),
                "breaks must be strictly increasing",
            ));
        }
        if pieces.len() != b.len() + 1 {
            return Err(here.cx.err(
                here.table.clone(),
                here.k("pieces"),
                format!(
                    "{} breaks need {} pieces, found {}",
                    b.len(),
                    b.len() + 1,
                    pieces.len()
                ),
            ));
        }
        Ok(Signal::Piecewise { breaks: b, pieces })
    }

    fn quintic(&self, here: &Here) -> Result<Signal, ScenarioError> {
        let d = here.need(&self.duration_s, "duration_s")?;
        Ok(Signal::Quintic {
            start: opt(&self.start_s, 0.0),
            duration: here.cx.positive(d, &here.k("duration_s"))?,
            from: opt(&self.from, 0.0),
            to: here.num(&self.to, "to")?,
        })
    }

    /// The keys given, with their spans (list-valued keys by their first item).
    pub(crate) fn given(&self) -> Vec<(&'static str, Range<usize>)> {
        let mut out = Vec::new();
        let nums: [(&'static str, &Option<SNum>); 14] = [
            ("value", &self.value),
            ("time_s", &self.time_s),
            ("before", &self.before),
            ("after", &self.after),
            ("slope", &self.slope),
            ("start_s", &self.start_s),
            ("offset", &self.offset),
            ("amplitude", &self.amplitude),
            ("omega_rad_s", &self.omega_rad_s),
            ("phase_rad", &self.phase_rad),
            ("duration_s", &self.duration_s),
            ("from", &self.from),
            ("to", &self.to),
            ("value", &None),
        ];
        for (name, v) in nums {
            if let Some(s) = v {
                out.push((name, s.span()));
            }
        }
        if let Some(b) = &self.breaks_s {
            out.push(("breaks_s", b.span()));
        }
        for (name, list) in [("terms", &self.terms), ("pieces", &self.pieces)] {
            if let Some(l) = list {
                let span = l.first().map_or(self.kind.span(), |s| s.span());
                out.push((name, span));
            }
        }
        out
    }
}
