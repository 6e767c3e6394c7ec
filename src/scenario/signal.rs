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

pub(crate) const SIGNAL_KINDS: &[&str] = &[
    "constant",
    "step",
    "ramp",
    "sine",
    "sum",
    "piecewise",
    "quintic",
];

impl RawSignal {
    pub(crate) fn validate(
        &self,
        cx: &Cx,
        table: Range<usize>,
        key: &str,
    ) -> Result<Signal, ScenarioError> {
        let kind = self.kind.get_ref().as_str();
        let what = format!("a {kind} signal");
        let k = |name: &str| format!("{key}.{name}");
        let num = |v: &Option<SNum>, name: &str| -> Result<f64, ScenarioError> {
            Ok(required(cx, v, table.clone(), &k(name), &what)?.get_ref().0)
        };
        let opt = |v: &Option<SNum>, default: f64| v.as_ref().map_or(default, |s| s.get_ref().0);
        // Which keys each kind takes; every other key is refused.
        let allowed: &[&str] = match kind {
            "constant" => &["value"],
            "step" => &["time_s", "before", "after"],
            "ramp" => &["slope", "start_s", "offset"],
            "sine" => &["amplitude", "omega_rad_s", "phase_rad", "offset"],
            "sum" => &["terms"],
            "piecewise" => &["breaks_s", "pieces"],
            "quintic" => &["start_s", "duration_s", "from", "to"],
            _ => return Err(unknown_kind(cx, &self.kind, &k("kind"), SIGNAL_KINDS)),
        };
        for (name, span) in self.given() {
            if !allowed.contains(&name) {
                return Err(cx.err(span, k(name), format!("not a parameter of {what}")));
            }
        }
        let sub = |list: &Option<Vec<Spanned<RawSignal>>>,
                   name: &str|
         -> Result<Vec<Signal>, ScenarioError> {
            let list = required(cx, list, table.clone(), &k(name), &what)?;
            list.iter()
                .enumerate()
                .map(|(i, s)| {
                    s.get_ref()
                        .validate(cx, s.span(), &format!("{key}.{name}[{i}]"))
                })
                .collect()
        };
        Ok(match kind {
            "constant" => Signal::Constant {
                value: num(&self.value, "value")?,
            },
            "step" => Signal::Step {
                time: num(&self.time_s, "time_s")?,
                before: num(&self.before, "before")?,
                after: num(&self.after, "after")?,
            },
            "ramp" => Signal::Ramp {
                slope: num(&self.slope, "slope")?,
                start: opt(&self.start_s, 0.0),
                offset: opt(&self.offset, 0.0),
            },
            "sine" => {
                let omega = required(
                    cx,
                    &self.omega_rad_s,
                    table.clone(),
                    &k("omega_rad_s"),
                    &what,
                )?;
                Signal::Sine {
                    amplitude: num(&self.amplitude, "amplitude")?,
                    omega: cx.non_negative(omega, &k("omega_rad_s"))?,
                    phase: opt(&self.phase_rad, 0.0),
                    offset: opt(&self.offset, 0.0),
                }
            }
            "sum" => {
                let terms = sub(&self.terms, "terms")?;
                if terms.is_empty() {
                    return Err(cx.err(table, k("terms"), "a sum needs at least one term"));
                }
                Signal::Sum(terms)
            }
            "piecewise" => {
                let breaks = required(cx, &self.breaks_s, table.clone(), &k("breaks_s"), &what)?;
                let pieces = sub(&self.pieces, "pieces")?;
                let b: Vec<f64> = breaks.get_ref().iter().map(|n| n.0).collect();
                if b.windows(2).any(|w| w[0] >= w[1]) {
                    return Err(cx.err(
                        breaks.span(),
                        k("breaks_s"),
                        "breaks must be strictly increasing",
                    ));
                }
                if pieces.len() != b.len() + 1 {
                    return Err(cx.err(
                        table,
                        k("pieces"),
                        format!(
                            "{} breaks need {} pieces, found {}",
                            b.len(),
                            b.len() + 1,
                            pieces.len()
                        ),
                    ));
                }
                Signal::Piecewise { breaks: b, pieces }
            }
            "quintic" => {
                let d = required(cx, &self.duration_s, table.clone(), &k("duration_s"), &what)?;
                Signal::Quintic {
                    start: opt(&self.start_s, 0.0),
                    duration: cx.positive(d, &k("duration_s"))?,
                    from: opt(&self.from, 0.0),
                    to: num(&self.to, "to")?,
                }
            }
            _ => return Err(unknown_kind(cx, &self.kind, &k("kind"), SIGNAL_KINDS)),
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
