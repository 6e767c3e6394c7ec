//! The study tables of a scenario file: `[uncertainty]` (read by
//! `esosmc montecarlo` and by a robust `[tune]`) and `[tune]` (read by
//! `esosmc tune`). `esosmc run` ignores both.
//!
//! Both name keys as `esosmc sweep` does ([`KeyPath`]), so any key the sweep
//! setter reaches can be drawn or tuned. Every table is validated before any
//! work: unknown keys, reversed bounds, a distribution with a bad parameter
//! and a key the scenario does not have are refused as
//! `FILE:LINE: key `KEY`: message`, the line being the one of the study
//! table's entry.

use super::sweep::KeyPath;
use crate::scenario::keys::{Cx, SNum};
use crate::scenario::{parse_tables, Scenario, ScenarioError};
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

/// A distribution of one uncertain key.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distribution {
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// Normal `N(mean, std²)`, truncated to `[low, high]` (infinite ends
    /// when not given).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation, > 0.
        std: f64,
        /// Lower truncation.
        low: f64,
        /// Upper truncation.
        high: f64,
    },
    /// Log-normal, `ln X ~ N(ln median, sigma²)`, truncated to `[low, high]`.
    LogNormal {
        /// Median, > 0.
        median: f64,
        /// Standard deviation of `ln X`, > 0.
        sigma: f64,
        /// Lower truncation (≥ 0).
        low: f64,
        /// Upper truncation.
        high: f64,
    },
    /// A whole number uniform on `0 … 2³² − 1` (a noise seed).
    Seed,
}

/// One key of `[uncertainty]` and its distribution.
#[derive(Clone, Debug, PartialEq)]
pub struct UncertainKey {
    /// The key.
    pub key: KeyPath,
    /// Its distribution.
    pub distribution: Distribution,
    /// Whether a draw multiplies the file's value (`scale = true`) instead of
    /// replacing it.
    pub scale: bool,
}

/// The `[uncertainty]` table: the keys drawn for each sample, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Uncertainty {
    /// The uncertain keys.
    pub keys: Vec<UncertainKey>,
}

/// A metric an objective weighs or a constraint bounds, summed over channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Metric {
    /// Mean |e| in the channel's unit.
    MeanAbsError,
    /// Mean |e| in degrees.
    MeanAbsErrorDeg,
    /// RMS of e.
    RmsError,
    /// Max |e|.
    MaxAbsError,
    /// ∫|e| dt.
    Iae,
    /// ∫t|e| dt.
    Itae,
    /// 2 % settling time (s).
    SettlingTime,
    /// Overshoot (%).
    Overshoot,
    /// Σ|Δu|.
    ControlTv,
    /// ∫u² dt.
    ControlEnergy,
    /// max |u|.
    MaxAbsControl,
}

impl Metric {
    /// Every metric with its name in `[tune]` (the key of `metrics.json`).
    pub const ALL: [(Metric, &'static str); 11] = [
        (Metric::MeanAbsError, "mean_abs_error"),
        (Metric::MeanAbsErrorDeg, "mean_abs_error_deg"),
        (Metric::RmsError, "rms_error"),
        (Metric::MaxAbsError, "max_abs_error"),
        (Metric::Iae, "iae"),
        (Metric::Itae, "itae"),
        (Metric::SettlingTime, "settling_time_s"),
        (Metric::Overshoot, "overshoot_percent"),
        (Metric::ControlTv, "control_tv"),
        (Metric::ControlEnergy, "control_energy"),
        (Metric::MaxAbsControl, "max_abs_control"),
    ];

    /// The metric named `name`.
    pub fn parse(name: &str) -> Option<Metric> {
        Self::ALL.iter().find(|(_, n)| *n == name).map(|(m, _)| *m)
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(m, _)| *m == self)
            .map_or("", |(_, n)| n)
    }

    /// Whether the tracking-only run gives it (no law re-evaluated).
    pub fn tracking(self) -> bool {
        !matches!(
            self,
            Metric::ControlTv | Metric::ControlEnergy | Metric::MaxAbsControl
        )
    }
}

/// One tuned key: bounds and scale.
#[derive(Clone, Debug, PartialEq)]
pub struct TunedKey {
    /// The full key (`controller[i].` and the key as written).
    pub key: KeyPath,
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
    /// Searched on a log scale.
    pub log: bool,
}

/// A controller of `[tune]`: its index in the scenario and its keys.
#[derive(Clone, Debug, PartialEq)]
pub struct TunedController {
    /// Its name.
    pub name: String,
    /// Its index in `[[controller]]`.
    pub index: usize,
    /// Its keys.
    pub keys: Vec<TunedKey>,
}

/// Hard constraints: a candidate that violates one is infeasible.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Constraints {
    /// max |u| ≤ this on every channel.
    pub max_abs_control: Option<f64>,
    /// Σ|Δu| ≤ this on every channel (a chattering bound).
    pub max_control_tv: Option<f64>,
    /// Overshoot (%) ≤ this on every channel.
    pub max_overshoot_percent: Option<f64>,
    /// The eq 44 margin ≥ 0 on every channel (sliding-mode laws).
    pub stability_margin: bool,
    /// The loop linearised at the initial state is stable.
    pub stable_linearisation: bool,
}

/// The robust form of the objective over `[uncertainty]` samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RobustForm {
    /// The largest value.
    Worst,
    /// A percentile (0-100).
    Percentile(f64),
}

/// The robust objective: its form and the number of plants drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robust {
    /// Worst case or percentile.
    pub form: RobustForm,
    /// Samples drawn from `[uncertainty]` (the same for every candidate).
    pub samples: usize,
}

/// The `[tune]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct Tune {
    /// Evaluations per controller and restart (`--budget` overrides).
    pub budget: usize,
    /// The optimiser's seed (`--seed` overrides).
    pub seed: u64,
    /// Independent CMA-ES runs per controller, each with the whole budget
    /// and its own seed ([`crate::studies::tune::restart_seed`]); the best
    /// wins. `tune --shard` splits them.
    pub restarts: usize,
    /// `Σ weight · metric`, summed over the channels.
    pub objective: Vec<(Metric, f64)>,
    /// Hard constraints.
    pub constraints: Constraints,
    /// The robust form, when given.
    pub robust: Option<Robust>,
    /// The controllers tuned, one after the other.
    pub controllers: Vec<TunedController>,
}

impl Tune {
    /// Whether every metric it needs comes from a tracking-only run.
    pub fn tracking_only(&self) -> bool {
        let c = &self.constraints;
        self.objective.iter().all(|(m, _)| m.tracking())
            && c.max_abs_control.is_none()
            && c.max_control_tv.is_none()
            && !c.stability_margin
    }
}

/// The study tables of a file, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyTables {
    /// `[uncertainty]`, when given.
    pub uncertainty: Option<Uncertainty>,
    /// `[tune]`, when given.
    pub tune: Option<Tune>,
}

/// The largest number of restarts of a tune.
pub const MAX_RESTARTS: usize = 10_000;

/// The largest number of samples of a robust objective.
pub const MAX_ROBUST_SAMPLES: usize = 1000;

#[derive(Deserialize)]
struct RawTables {
    uncertainty: Option<RawUncertainty>,
    tune: Option<RawTune>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawUncertainty {
    parameter: Spanned<Vec<Spanned<RawDraw>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDraw {
    key: Spanned<String>,
    distribution: Spanned<String>,
    low: Option<SNum>,
    high: Option<SNum>,
    mean: Option<SNum>,
    std: Option<SNum>,
    median: Option<SNum>,
    sigma: Option<SNum>,
    #[serde(default)]
    scale: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTune {
    budget: Option<Spanned<u32>>,
    seed: Option<u64>,
    restarts: Option<Spanned<u32>>,
    objective: Spanned<BTreeMap<String, SNum>>,
    #[serde(default)]
    constraints: RawConstraints,
    robust: Option<Spanned<RawRobust>>,
    controller: Spanned<Vec<Spanned<RawTunedController>>>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConstraints {
    max_abs_control: Option<SNum>,
    max_control_tv: Option<SNum>,
    max_overshoot_percent: Option<SNum>,
    #[serde(default)]
    stability_margin: bool,
    #[serde(default)]
    stable_linearisation: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobust {
    form: Spanned<String>,
    percentile: Option<SNum>,
    samples: Spanned<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTunedController {
    name: Spanned<String>,
    key: Spanned<Vec<Spanned<RawTunedKey>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTunedKey {
    key: Spanned<String>,
    low: SNum,
    high: SNum,
    #[serde(default)]
    scale: Option<Spanned<String>>,
}

impl StudyTables {
    /// Reads and validates the study tables of scenario `text` (`file` names
    /// it in errors); `scenario` is the file's own, validated. Each key is
    /// checked by building the scenario with a value set there.
    pub fn from_toml(text: &str, file: &str, scenario: &Scenario) -> Result<Self, ScenarioError> {
        let raw: RawTables = parse_tables(text, file)?;
        let cx = Cx {
            text,
            file,
            doc: None,
            parsed: None,
        };
        let doc: toml::Value = toml::from_str::<toml::Table>(text)
            .map(toml::Value::Table)
            .map_err(|e| cx.err(0..0, "uncertainty", e.to_string()))?;
        let uncertainty = raw
            .uncertainty
            .as_ref()
            .map(|u| u.validate(&cx, &doc))
            .transpose()?;
        let tune = raw
            .tune
            .as_ref()
            .map(|t| t.validate(&cx, &doc, scenario))
            .transpose()?;
        if let (Some(t), None) = (&raw.tune, &uncertainty) {
            if let Some(r) = &t.robust {
                return Err(cx.err(
                    r.span(),
                    "tune.robust",
                    "a robust objective draws its plants from [uncertainty], which the file \
                     does not have",
                ));
            }
        }
        Ok(StudyTables { uncertainty, tune })
    }
}

/// Builds the scenario of `doc` with `key` set by `f`, for checking that a
/// key exists and takes a value; the error is reported at `span` as `name`.
fn check_key(
    cx: &Cx,
    doc: &toml::Value,
    key: &KeyPath,
    f: &mut dyn FnMut(Option<&toml::Value>) -> toml::Value,
    span: std::ops::Range<usize>,
    name: &str,
) -> Result<(), ScenarioError> {
    let fail = |m: String| cx.err(span.clone(), name, format!("`{}`: {m}", key.key));
    let mut d = doc.clone();
    key.update(&mut d, f).map_err(|e| fail(e.to_string()))?;
    let text = toml::to_string(&d).map_err(|e| fail(e.to_string()))?;
    Scenario::from_toml(&text, cx.file)
        .map(|_| ())
        .map_err(|e| fail(e.message))
}

/// `v` as a float when it is a number.
pub(crate) fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

impl RawUncertainty {
    fn validate(&self, cx: &Cx, doc: &toml::Value) -> Result<Uncertainty, ScenarioError> {
        let list = self.parameter.get_ref();
        if list.is_empty() {
            return Err(cx.err(
                self.parameter.span(),
                "uncertainty.parameter",
                "give at least one [[uncertainty.parameter]]",
            ));
        }
        let mut keys = Vec::new();
        for (i, p) in list.iter().enumerate() {
            let at = format!("uncertainty.parameter[{i}]");
            keys.push(p.get_ref().validate(cx, doc, &at, p.span())?);
        }
        Ok(Uncertainty { keys })
    }
}

/// `(low, high)` of a truncation, infinite where not given, `low < high`.
fn truncation(
    cx: &Cx,
    low: &Option<SNum>,
    high: &Option<SNum>,
    at: &str,
) -> Result<(f64, f64), ScenarioError> {
    let lo = low.as_ref().map_or(f64::NEG_INFINITY, |v| v.get_ref().0);
    let hi = high.as_ref().map_or(f64::INFINITY, |v| v.get_ref().0);
    if let Some(h) = high.as_ref().filter(|_| lo >= hi) {
        return Err(cx.err(
            h.span(),
            format!("{at}.high"),
            format!("must be greater than low ({lo}), found {hi}"),
        ));
    }
    Ok((lo, hi))
}

impl RawDraw {
    fn distribution(&self, cx: &Cx, at: &str) -> Result<Distribution, ScenarioError> {
        let given: [(&str, &Option<SNum>); 6] = [
            ("low", &self.low),
            ("high", &self.high),
            ("mean", &self.mean),
            ("std", &self.std),
            ("median", &self.median),
            ("sigma", &self.sigma),
        ];
        let kind = self.distribution.get_ref().as_str();
        let (allowed, required): (&[&str], &[&str]) = match kind {
            "uniform" => (&["low", "high"], &["low", "high"]),
            "normal" => (&["mean", "std", "low", "high"], &["mean", "std"]),
            "log-normal" => (&["median", "sigma", "low", "high"], &["median", "sigma"]),
            "seed" => (&[], &[]),
            _ => {
                return Err(crate::scenario::keys::unknown_kind(
                    cx,
                    &self.distribution,
                    &format!("{at}.distribution"),
                    &["uniform", "normal", "log-normal", "seed"],
                ))
            }
        };
        for (name, v) in given {
            if let Some(v) = v.as_ref().filter(|_| !allowed.contains(&name)) {
                return Err(cx.err(
                    v.span(),
                    format!("{at}.{name}"),
                    format!("not a parameter of the {kind} distribution"),
                ));
            }
            if v.is_none() && required.contains(&name) {
                return Err(cx.err(
                    self.distribution.span(),
                    format!("{at}.{name}"),
                    format!("missing key (required for the {kind} distribution)"),
                ));
            }
        }
        let get = |v: &Option<SNum>| v.as_ref().map_or(0.0, |v| v.get_ref().0);
        let (low, high) = truncation(cx, &self.low, &self.high, at)?;
        Ok(match kind {
            "uniform" => Distribution::Uniform { low, high },
            "normal" => Distribution::Normal {
                mean: get(&self.mean),
                std: positive(cx, &self.std, &format!("{at}.std"))?,
                low,
                high,
            },
            "log-normal" => {
                if let Some(l) = self.low.as_ref().filter(|l| l.get_ref().0 < 0.0) {
                    return Err(cx.err(
                        l.span(),
                        format!("{at}.low"),
                        "a log-normal value is positive: low must not be negative",
                    ));
                }
                Distribution::LogNormal {
                    median: positive(cx, &self.median, &format!("{at}.median"))?,
                    sigma: positive(cx, &self.sigma, &format!("{at}.sigma"))?,
                    low: low.max(0.0),
                    high,
                }
            }
            _ => Distribution::Seed,
        })
    }

    fn validate(
        &self,
        cx: &Cx,
        doc: &toml::Value,
        at: &str,
        span: std::ops::Range<usize>,
    ) -> Result<UncertainKey, ScenarioError> {
        let distribution = self.distribution(cx, at)?;
        let key = parse_key(cx, &self.key, &format!("{at}.key"))?;
        if self.scale && distribution == Distribution::Seed {
            return Err(cx.err(
                span,
                format!("{at}.scale"),
                "a seed is drawn as a whole number, not as a scale",
            ));
        }
        let probe = toml::Value::Float(distribution.probe());
        let scale = self.scale;
        let mut missing = false;
        let mut f = |old: Option<&toml::Value>| match (scale, old.and_then(number)) {
            (true, Some(v)) => toml::Value::Float(v * probe.as_float().unwrap_or(1.0)),
            (true, None) => {
                missing = true;
                probe.clone()
            }
            (false, _) if distribution == Distribution::Seed => toml::Value::Integer(1),
            (false, Some(_)) => probe.clone(),
            (false, None) => probe.clone(),
        };
        let checked = check_key(cx, doc, &key, &mut f, self.key.span(), &format!("{at}.key"));
        if !missing {
            checked?;
        } else {
            return Err(cx.err(
                self.key.span(),
                format!("{at}.key"),
                format!(
                    "`{}`: scale = true multiplies the file's value, and the file gives none \
                     there",
                    key.key
                ),
            ));
        }
        Ok(UncertainKey {
            key,
            distribution,
            scale,
        })
    }
}

impl Distribution {
    /// A value inside the distribution's support (to check its key).
    fn probe(&self) -> f64 {
        match *self {
            Distribution::Uniform { low, high } => 0.5 * (low + high),
            Distribution::Normal {
                mean, low, high, ..
            } => mean.clamp(low, high),
            Distribution::LogNormal {
                median, low, high, ..
            } => median.clamp(low, high),
            Distribution::Seed => 1.0,
        }
    }
}

fn positive(cx: &Cx, v: &Option<SNum>, key: &str) -> Result<f64, ScenarioError> {
    match v {
        Some(v) => cx.positive(v, key),
        None => Ok(1.0),
    }
}

fn parse_key(cx: &Cx, key: &Spanned<String>, name: &str) -> Result<KeyPath, ScenarioError> {
    KeyPath::parse(key.get_ref().trim()).map_err(|e| cx.err(key.span(), name, e.to_string()))
}

impl RawTune {
    fn validate(
        &self,
        cx: &Cx,
        doc: &toml::Value,
        scenario: &Scenario,
    ) -> Result<Tune, ScenarioError> {
        let budget = match &self.budget {
            Some(b) if *b.get_ref() < 2 => {
                return Err(cx.err(b.span(), "tune.budget", "must be at least 2"))
            }
            Some(b) => *b.get_ref() as usize,
            None => 400,
        };
        let restarts = match &self.restarts {
            Some(r) if !(1..=MAX_RESTARTS as u32).contains(r.get_ref()) => {
                return Err(cx.err(
                    r.span(),
                    "tune.restarts",
                    format!("must be 1 to {MAX_RESTARTS}"),
                ))
            }
            Some(r) => *r.get_ref() as usize,
            None => 1,
        };
        let objective = self.objective(cx)?;
        let constraints = self.constraints.validate(cx)?;
        let robust = self
            .robust
            .as_ref()
            .map(|r| r.get_ref().validate(cx))
            .transpose()?;
        let list = self.controller.get_ref();
        if list.is_empty() {
            return Err(cx.err(
                self.controller.span(),
                "tune.controller",
                "give at least one [[tune.controller]]",
            ));
        }
        let mut controllers: Vec<TunedController> = Vec::new();
        for (i, c) in list.iter().enumerate() {
            let at = format!("tune.controller[{i}]");
            let t = c.get_ref().validate(cx, doc, scenario, &at)?;
            if controllers.iter().any(|o| o.index == t.index) {
                return Err(cx.err(
                    c.span(),
                    format!("{at}.name"),
                    format!("`{}` is tuned twice", t.name),
                ));
            }
            controllers.push(t);
        }
        Ok(Tune {
            budget,
            seed: self.seed.unwrap_or(1),
            restarts,
            objective,
            constraints,
            robust,
            controllers,
        })
    }

    fn objective(&self, cx: &Cx) -> Result<Vec<(Metric, f64)>, ScenarioError> {
        let span = self.objective.span();
        let names: Vec<&str> = Metric::ALL.iter().map(|(_, n)| *n).collect();
        let mut out = Vec::new();
        for (name, w) in self.objective.get_ref() {
            let key = format!("tune.objective.{name}");
            let m = Metric::parse(name).ok_or_else(|| {
                cx.err(
                    span.clone(),
                    &key,
                    format!("unknown metric; expected one of: {}", names.join(", ")),
                )
            })?;
            out.push((m, cx.non_negative(w, &key)?));
        }
        if out.iter().all(|(_, w)| *w == 0.0) {
            return Err(cx.err(
                span,
                "tune.objective",
                "give at least one metric with a weight greater than zero",
            ));
        }
        Ok(out)
    }
}

impl RawConstraints {
    fn validate(&self, cx: &Cx) -> Result<Constraints, ScenarioError> {
        let p = |v: &Option<SNum>, k: &str| {
            v.as_ref()
                .map(|v| cx.positive(v, &format!("tune.constraints.{k}")))
                .transpose()
        };
        Ok(Constraints {
            max_abs_control: p(&self.max_abs_control, "max_abs_control")?,
            max_control_tv: p(&self.max_control_tv, "max_control_tv")?,
            max_overshoot_percent: self
                .max_overshoot_percent
                .as_ref()
                .map(|v| cx.non_negative(v, "tune.constraints.max_overshoot_percent"))
                .transpose()?,
            stability_margin: self.stability_margin,
            stable_linearisation: self.stable_linearisation,
        })
    }
}

impl RawRobust {
    fn validate(&self, cx: &Cx) -> Result<Robust, ScenarioError> {
        let r = self;
        let samples = *r.samples.get_ref() as usize;
        if !(1..=MAX_ROBUST_SAMPLES).contains(&samples) {
            return Err(cx.err(
                r.samples.span(),
                "tune.robust.samples",
                format!("must be 1 … {MAX_ROBUST_SAMPLES}, found {samples}"),
            ));
        }
        let form = match (r.form.get_ref().as_str(), &r.percentile) {
            ("worst", None) => RobustForm::Worst,
            ("worst", Some(p)) => {
                return Err(cx.err(
                    p.span(),
                    "tune.robust.percentile",
                    "not a parameter of the worst case",
                ))
            }
            ("percentile", Some(p)) => {
                let v = p.get_ref().0;
                if !(0.0..=100.0).contains(&v) {
                    return Err(cx.err(
                        p.span(),
                        "tune.robust.percentile",
                        format!("must be 0 … 100, found {v}"),
                    ));
                }
                RobustForm::Percentile(v)
            }
            ("percentile", None) => {
                return Err(cx.err(
                    r.form.span(),
                    "tune.robust.percentile",
                    "missing key (required for the percentile form)",
                ))
            }
            _ => {
                return Err(crate::scenario::keys::unknown_kind(
                    cx,
                    &r.form,
                    "tune.robust.form",
                    &["worst", "percentile"],
                ))
            }
        };
        Ok(Robust { form, samples })
    }
}

impl RawTunedController {
    fn validate(
        &self,
        cx: &Cx,
        doc: &toml::Value,
        scenario: &Scenario,
        at: &str,
    ) -> Result<TunedController, ScenarioError> {
        let name = self.name.get_ref().as_str();
        let index = scenario
            .controllers
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| {
                let all: Vec<&str> = scenario
                    .controllers
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect();
                cx.err(
                    self.name.span(),
                    format!("{at}.name"),
                    format!(
                        "no controller `{name}` in the file; its controllers are: {}",
                        all.join(", ")
                    ),
                )
            })?;
        if self.key.get_ref().is_empty() {
            return Err(cx.err(
                self.key.span(),
                format!("{at}.key"),
                "give at least one [[tune.controller.key]]",
            ));
        }
        let mut keys = Vec::new();
        for (j, k) in self.key.get_ref().iter().enumerate() {
            let at = format!("{at}.key[{j}]");
            keys.push(k.get_ref().validate(cx, doc, index, &at)?);
        }
        Ok(TunedController {
            name: name.to_string(),
            index,
            keys,
        })
    }
}

impl RawTunedKey {
    fn validate(
        &self,
        cx: &Cx,
        doc: &toml::Value,
        controller: usize,
        at: &str,
    ) -> Result<TunedKey, ScenarioError> {
        let written = self.key.get_ref().trim();
        let full = format!("controller[{controller}].{written}");
        let key = KeyPath::parse(&full)
            .map_err(|e| cx.err(self.key.span(), format!("{at}.key"), e.to_string()))?;
        let (low, high) = (self.low.get_ref().0, self.high.get_ref().0);
        if low >= high {
            return Err(cx.err(
                self.high.span(),
                format!("{at}.high"),
                format!("must be greater than low ({low}), found {high}"),
            ));
        }
        let log = match self.scale.as_ref().map(|s| s.get_ref().as_str()) {
            None | Some("linear") => false,
            Some("log") => true,
            Some(_) => {
                let s = self.scale.as_ref().map_or(&self.key, |s| s);
                return Err(crate::scenario::keys::unknown_kind(
                    cx,
                    s,
                    &format!("{at}.scale"),
                    &["linear", "log"],
                ));
            }
        };
        if log && low <= 0.0 {
            return Err(cx.err(
                self.low.span(),
                format!("{at}.low"),
                format!("a log scale needs low greater than zero, found {low}"),
            ));
        }
        for v in [low, high] {
            check_key(
                cx,
                doc,
                &key,
                &mut |_| toml::Value::Float(v),
                self.key.span(),
                &format!("{at}.key"),
            )?;
        }
        Ok(TunedKey {
            key,
            low,
            high,
            log,
        })
    }
}
