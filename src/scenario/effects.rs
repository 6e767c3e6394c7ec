//! The `[effects]` table: noise, quantisation, limits and delay between
//! controller and plant.

use super::error::ScenarioError;
use super::keys::{per_channel, Cx, Num, SNum};
use super::simulation::Mode;
use crate::analysis::metrics::Unit;
use crate::model::effects::{Effects, MAX_DELAY_SAMPLES};
use serde::Deserialize;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawEffects {
    noise_std: Option<SNum>,
    noise_seed: Option<Spanned<u64>>,
    quantisation_step: Option<SNum>,
    encoder_counts_per_rev: Option<Spanned<u64>>,
    input_limit: Option<Spanned<Vec<Num>>>,
    rate_limit: Option<Spanned<Vec<Num>>>,
    delay_samples: Option<Spanned<u64>>,
}

impl RawEffects {
    /// Validates the table for `n` channels of unit `unit` in `mode`.
    pub(crate) fn validate(
        &self,
        cx: &Cx,
        n: usize,
        mode: Mode,
        unit: Option<Unit>,
    ) -> Result<Effects, ScenarioError> {
        if let (Some(Unit::M), Some(c)) = (unit, &self.encoder_counts_per_rev) {
            return Err(cx.err(
                c.span(),
                "effects.encoder_counts_per_rev",
                "a rotary encoder needs an angle channel (plant.unit = \"rad\"); \
                 give quantisation_step for a linear axis",
            ));
        }
        let quantisation_step = self.quantisation_step(cx)?;
        let delay = self.delay_samples.as_ref().map_or(0, |d| *d.get_ref());
        if delay > MAX_DELAY_SAMPLES as u64 {
            let span = self.delay_samples.as_ref().map_or(0..0, |d| d.span());
            return Err(cx.err(
                span,
                "effects.delay_samples",
                format!("at most {MAX_DELAY_SAMPLES} samples, found {delay}"),
            ));
        }
        let effects = Effects {
            noise_std: match &self.noise_std {
                None => 0.0,
                Some(v) => cx.non_negative(v, "effects.noise_std")?,
            },
            noise_seed: self.noise_seed.as_ref().map_or(0, |s| *s.get_ref()),
            quantisation_step,
            input_limit: positive_per_channel(cx, &self.input_limit, "effects.input_limit", n)?,
            rate_limit: positive_per_channel(cx, &self.rate_limit, "effects.rate_limit", n)?,
            delay_samples: delay as usize,
        };
        if mode == Mode::Continuous && effects.needs_samples() {
            return Err(cx.err(
                self.first_sampled_key(),
                "effects",
                "noise, quantisation, rate limit and delay need sampled mode (simulation.mode = \"sampled\")",
            ));
        }
        Ok(effects)
    }

    /// The quantisation step, given as a step or as encoder counts per
    /// revolution (`2π / counts`), zero when neither.
    fn quantisation_step(&self, cx: &Cx) -> Result<f64, ScenarioError> {
        match (&self.quantisation_step, &self.encoder_counts_per_rev) {
            (Some(_), Some(c)) => Err(cx.err(
                c.span(),
                "effects.encoder_counts_per_rev",
                "give either quantisation_step or encoder_counts_per_rev, not both",
            )),
            (Some(q), None) => cx.positive(q, "effects.quantisation_step"),
            (None, Some(c)) if *c.get_ref() == 0 => Err(cx.err(
                c.span(),
                "effects.encoder_counts_per_rev",
                "must be greater than zero",
            )),
            (None, Some(c)) => Ok(std::f64::consts::TAU / *c.get_ref() as f64),
            (None, None) => Ok(0.0),
        }
    }

    /// The span of the first key given that needs sampled mode.
    fn first_sampled_key(&self) -> std::ops::Range<usize> {
        [
            self.noise_std.as_ref().map(|v| v.span()),
            self.quantisation_step.as_ref().map(|v| v.span()),
            self.encoder_counts_per_rev.as_ref().map(|v| v.span()),
            self.rate_limit.as_ref().map(|v| v.span()),
            self.delay_samples.as_ref().map(|v| v.span()),
        ]
        .into_iter()
        .flatten()
        .next()
        .unwrap_or(0..0)
    }
}

/// An optional list of `n` values, each greater than zero.
fn positive_per_channel(
    cx: &Cx,
    v: &Option<Spanned<Vec<Num>>>,
    key: &str,
    n: usize,
) -> Result<Option<Vec<f64>>, ScenarioError> {
    let Some(list) = v else { return Ok(None) };
    let vals = per_channel(cx, list, key, n)?;
    if vals.iter().any(|v| *v <= 0.0) {
        return Err(cx.err(list.span(), key, "every value must be greater than zero"));
    }
    Ok(Some(vals))
}
