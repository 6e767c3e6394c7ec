//! The `[[controller]]` tables: each controller's kind and one table of
//! parameters per plant channel.

use super::error::ScenarioError;
use super::keys::{required, unknown_kind, Cx, Fixed, SNum};
use crate::model::controller::{ChannelLaw, ControllerKind};
use esosmc_core::{AdrcConfig, ConfigError, EsoGains, PidConfig, SlidingModeConfig, Surface};
use serde::{Deserialize, Serialize};
use std::ops::Range;
use toml::Spanned;

/// The parameters of one channel of a controller, as given (for reports).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ChannelParams {
    /// `eso-smc` and `eso-pidsmc`.
    SlidingMode(SlidingModeParams),
    /// `pid`.
    Pid(PidParams),
    /// `adrc`.
    Adrc(AdrcParams),
}

impl ChannelParams {
    /// The sliding-mode parameters, for the kinds that have them.
    pub fn sliding_mode(&self) -> Option<&SlidingModeParams> {
        match self {
            ChannelParams::SlidingMode(p) => Some(p),
            _ => None,
        }
    }
}

/// Parameters of a PID channel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PidParams {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain.
    pub ki: f64,
    /// Derivative gain.
    pub kd: f64,
    /// Derivative filter time constant (s).
    pub derivative_filter_s: f64,
    /// Back-calculation anti-windup gain (1/s).
    pub anti_windup_gain: f64,
    /// Output limit `|u| ≤ output_limit`, if any.
    pub output_limit: Option<f64>,
}

/// Parameters of a linear ADRC channel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AdrcParams {
    /// Nominal input gain `b0`.
    pub b0: f64,
    /// Observer bandwidth `ωo` (rad/s).
    pub observer_bandwidth: f64,
    /// Controller bandwidth `ωc` (rad/s).
    pub controller_bandwidth: f64,
}

/// Parameters of an ESO-based sliding-mode channel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SlidingModeParams {
    /// Nominal input gain `b0`.
    pub b0: f64,
    /// Observer bandwidth `a` (rad/s), when the gains were given that way.
    pub observer_bandwidth: Option<f64>,
    /// Observer gains `l1, l2, l3`.
    pub l: [f64; 3],
    /// Observer boundary layer `εo`.
    pub eps_o: f64,
    /// Switching gain `K`.
    pub k: f64,
    /// Reaching-law boundary layer `εc`.
    pub eps_c: f64,
    /// Surface weight `c1`.
    pub c1: f64,
    /// Surface integral weight `c2` (PIDSMC only).
    pub c2: Option<f64>,
}

/// One controller of a scenario: a name, a kind, one law per plant channel.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerSpec {
    /// Display name, unique within the scenario.
    pub name: String,
    /// Kind.
    pub kind: ControllerKind,
    /// One law per channel.
    pub channels: Vec<ChannelLaw>,
    /// The parameters as given, per channel.
    pub params: Vec<ChannelParams>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawController {
    name: Spanned<String>,
    kind: Spanned<String>,
    channel: Spanned<Vec<Spanned<RawChannel>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawChannel {
    b0: Option<SNum>,
    observer_bandwidth: Option<SNum>,
    l: Option<Spanned<Fixed<3>>>,
    eps_o: Option<SNum>,
    k: Option<SNum>,
    eps_c: Option<SNum>,
    c1: Option<SNum>,
    c2: Option<SNum>,
    // pid
    kp: Option<SNum>,
    ki: Option<SNum>,
    kd: Option<SNum>,
    derivative_filter_s: Option<SNum>,
    anti_windup_gain: Option<SNum>,
    output_limit: Option<SNum>,
    // adrc
    controller_bandwidth: Option<SNum>,
}

/// Where a constructor's error points: at `width` when it refused that width
/// as too small to invert, else at `other` (the key the error is about).
pub(crate) fn too_small_at<A, B>(
    e: ConfigError,
    width: &Spanned<A>,
    other: &Spanned<B>,
) -> Range<usize> {
    if e == ConfigError::TooSmall("eps_o") || e == ConfigError::TooSmall("eps_c") {
        width.span()
    } else {
        other.span()
    }
}

impl RawController {
    pub(crate) fn validate(
        &self,
        cx: &Cx,
        index: usize,
        channels: usize,
    ) -> Result<ControllerSpec, ScenarioError> {
        let key = format!("controller[{index}]");
        let kind = match ControllerKind::parse(self.kind.get_ref()) {
            Some(k) => k,
            None => {
                let all: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.as_str()).collect();
                return Err(unknown_kind(cx, &self.kind, &format!("{key}.kind"), &all));
            }
        };
        if self.name.get_ref().trim().is_empty() {
            return Err(cx.err(self.name.span(), format!("{key}.name"), "must not be empty"));
        }
        let list = self.channel.get_ref();
        if list.len() != channels {
            // Point at the first table too many, or at the list when too few.
            let span = list.get(channels).map_or(self.channel.span(), |c| c.span());
            return Err(cx.err(
                span,
                format!("{key}.channel"),
                format!(
                    "the plant has {channels} channel(s) but {} [[controller.channel]] table(s) are given",
                    list.len()
                ),
            ));
        }
        let mut laws = Vec::new();
        let mut params = Vec::new();
        for (i, ch) in list.iter().enumerate() {
            let (law, p) =
                ch.get_ref()
                    .validate(cx, ch.span(), &format!("{key}.channel[{i}]"), kind)?;
            laws.push(law);
            params.push(p);
        }
        Ok(ControllerSpec {
            name: self.name.get_ref().clone(),
            kind,
            channels: laws,
            params,
        })
    }
}

impl RawChannel {
    /// The keys given, with their spans, for refusing those a kind does not use.
    pub(crate) fn given(&self) -> Vec<(&'static str, Range<usize>)> {
        let nums: [(&'static str, &Option<SNum>); 14] = [
            ("b0", &self.b0),
            ("observer_bandwidth", &self.observer_bandwidth),
            ("eps_o", &self.eps_o),
            ("k", &self.k),
            ("eps_c", &self.eps_c),
            ("c1", &self.c1),
            ("c2", &self.c2),
            ("kp", &self.kp),
            ("ki", &self.ki),
            ("kd", &self.kd),
            ("derivative_filter_s", &self.derivative_filter_s),
            ("anti_windup_gain", &self.anti_windup_gain),
            ("output_limit", &self.output_limit),
            ("controller_bandwidth", &self.controller_bandwidth),
        ];
        let mut out: Vec<(&'static str, Range<usize>)> = nums
            .iter()
            .filter_map(|(n, v)| v.as_ref().map(|s| (*n, s.span())))
            .collect();
        if let Some(l) = &self.l {
            out.push(("l", l.span()));
        }
        out
    }

    /// The law and parameters of this channel table (at `table`, named `key`
    /// in errors) for a controller of `kind`.
    pub(crate) fn validate(
        &self,
        cx: &Cx,
        table: Range<usize>,
        key: &str,
        kind: ControllerKind,
    ) -> Result<(ChannelLaw, ChannelParams), ScenarioError> {
        let at = ChannelAt {
            cx,
            table,
            key,
            kind,
        };
        let allowed = channel_keys(kind);
        for (name, span) in self.given() {
            if !allowed.contains(&name) {
                let hint = if name == "c2" && kind == ControllerKind::EsoSmc {
                    " (its surface is PD)"
                } else {
                    ""
                };
                let message = format!("not a parameter of {}{hint}", kind.as_str());
                return Err(cx.err(span, at.k(name), message));
            }
        }
        match kind {
            ControllerKind::Pid => self.pid(&at),
            ControllerKind::Adrc => self.adrc(&at),
            ControllerKind::EsoSmc | ControllerKind::EsoPidSmc => self.sliding_mode(&at),
        }
    }

    fn pid(&self, at: &ChannelAt) -> Result<(ChannelLaw, ChannelParams), ScenarioError> {
        let (kp, ki, kd) = (
            at.non_negative(&self.kp, "kp")?,
            at.non_negative(&self.ki, "ki")?,
            at.non_negative(&self.kd, "kd")?,
        );
        let tf = at.positive(&self.derivative_filter_s, "derivative_filter_s")?;
        let kt = match &self.anti_windup_gain {
            None => 0.0,
            Some(v) => at.cx.non_negative(v, &at.k("anti_windup_gain"))?,
        };
        let limit = match &self.output_limit {
            None => None,
            Some(v) => Some(at.cx.positive(v, &at.k("output_limit"))?),
        };
        let lim = limit.unwrap_or(f64::INFINITY);
        let cfg = PidConfig::new(kp, ki, kd, tf, kt, -lim, lim)
            .map_err(|e| at.cx.config(e, at.table.clone(), at.key))?;
        Ok((
            ChannelLaw::Pid(cfg),
            ChannelParams::Pid(PidParams {
                kp,
                ki,
                kd,
                derivative_filter_s: tf,
                anti_windup_gain: kt,
                output_limit: limit,
            }),
        ))
    }

    fn adrc(&self, at: &ChannelAt) -> Result<(ChannelLaw, ChannelParams), ScenarioError> {
        let b0 = at.need(&self.b0, "b0")?;
        let wo = at.positive(&self.observer_bandwidth, "observer_bandwidth")?;
        let wc = at.positive(&self.controller_bandwidth, "controller_bandwidth")?;
        let cfg = AdrcConfig::from_bandwidths(wo, wc, b0.get_ref().0)
            .map_err(|e| at.cx.config(e, b0.span(), at.key))?;
        Ok((
            ChannelLaw::Adrc(cfg),
            ChannelParams::Adrc(AdrcParams {
                b0: b0.get_ref().0,
                observer_bandwidth: wo,
                controller_bandwidth: wc,
            }),
        ))
    }

    fn sliding_mode(&self, at: &ChannelAt) -> Result<(ChannelLaw, ChannelParams), ScenarioError> {
        let (cx, key) = (at.cx, at.key);
        let eps_o_n = at.need(&self.eps_o, "eps_o")?;
        let eps_o = cx.positive(&eps_o_n, &at.k("eps_o"))?;
        let (observer, bandwidth) = self.observer(at, &eps_o_n, eps_o)?;
        let c1_n = at.need(&self.c1, "c1")?;
        let c1 = cx.positive(&c1_n, &at.k("c1"))?;
        let (surface, c2) = self.surface(at, &c1_n, c1)?;
        let kk = at.positive(&self.k, "k")?;
        let eps_c_n = at.need(&self.eps_c, "eps_c")?;
        let eps_c = cx.positive(&eps_c_n, &at.k("eps_c"))?;
        let b0_n = at.need(&self.b0, "b0")?;
        let b0 = b0_n.get_ref().0;
        let cfg = SlidingModeConfig::new(observer, surface, kk, eps_c, b0)
            .map_err(|e| cx.config(e, too_small_at(e, &eps_c_n, &b0_n), key))?;
        Ok((
            ChannelLaw::SlidingMode(cfg),
            ChannelParams::SlidingMode(SlidingModeParams {
                b0,
                observer_bandwidth: bandwidth,
                l: [observer.l1(), observer.l2(), observer.l3()],
                eps_o,
                k: kk,
                eps_c,
                c1,
                c2,
            }),
        ))
    }

    /// The observer gains, from `observer_bandwidth` (also returned) or `l`.
    fn observer(
        &self,
        at: &ChannelAt,
        eps_o_n: &SNum,
        eps_o: f64,
    ) -> Result<(EsoGains<f64>, Option<f64>), ScenarioError> {
        let (cx, key) = (at.cx, at.key);
        match (&self.observer_bandwidth, &self.l) {
            (Some(a), None) => {
                let bw = cx.positive(a, &at.k("observer_bandwidth"))?;
                let g = EsoGains::from_bandwidth(bw, eps_o)
                    .map_err(|e| cx.config(e, too_small_at(e, eps_o_n, a), key))?;
                Ok((g, Some(bw)))
            }
            (None, Some(l)) => {
                let [l1, l2, l3] = l.get_ref().0;
                let g = EsoGains::new(l1.0, l2.0, l3.0, eps_o)
                    .map_err(|e| cx.config(e, too_small_at(e, eps_o_n, l), key))?;
                Ok((g, None))
            }
            (Some(a), Some(_)) => Err(cx.err(
                a.span(),
                at.k("observer_bandwidth"),
                "give either observer_bandwidth or l, not both",
            )),
            (None, None) => Err(cx.err(
                at.table.clone(),
                at.k("observer_bandwidth"),
                "missing key: give observer_bandwidth (rad/s) or l = [l1, l2, l3]",
            )),
        }
    }

    /// The sliding surface of weight `c1`: PD, or PID with `c2` (also
    /// returned) for `eso-pidsmc`.
    fn surface(
        &self,
        at: &ChannelAt,
        c1_n: &SNum,
        c1: f64,
    ) -> Result<(Surface<f64>, Option<f64>), ScenarioError> {
        let (surface, c2) = match (at.kind, &self.c2) {
            (ControllerKind::EsoPidSmc, Some(c2)) => {
                let v = at.cx.non_negative(c2, &at.k("c2"))?;
                (Surface::pid(c1, v), Some(v))
            }
            (ControllerKind::EsoPidSmc, None) => {
                return Err(at.cx.err(
                    at.table.clone(),
                    at.k("c2"),
                    "missing key (required for eso-pidsmc)",
                ))
            }
            _ => (Surface::pd(c1), None),
        };
        let surface = surface.map_err(|e| at.cx.config(e, c1_n.span(), at.key))?;
        Ok((surface, c2))
    }
}

/// The keys a channel of a controller of `kind` takes; every other is refused.
fn channel_keys(kind: ControllerKind) -> &'static [&'static str] {
    match kind {
        ControllerKind::EsoSmc => &["b0", "observer_bandwidth", "l", "eps_o", "k", "eps_c", "c1"],
        ControllerKind::EsoPidSmc => &[
            "b0",
            "observer_bandwidth",
            "l",
            "eps_o",
            "k",
            "eps_c",
            "c1",
            "c2",
        ],
        ControllerKind::Pid => &[
            "kp",
            "ki",
            "kd",
            "derivative_filter_s",
            "anti_windup_gain",
            "output_limit",
        ],
        ControllerKind::Adrc => &["b0", "observer_bandwidth", "controller_bandwidth"],
    }
}

/// Where a channel table is (its span and dotted key) and its controller's
/// kind, for its errors.
struct ChannelAt<'a> {
    cx: &'a Cx<'a>,
    table: Range<usize>,
    key: &'a str,
    kind: ControllerKind,
}

impl ChannelAt<'_> {
    /// The dotted key of `name` in this table.
    fn k(&self, name: &str) -> String {
        format!("{}.{name}", self.key)
    }

    /// A required number.
    fn need(&self, v: &Option<SNum>, name: &str) -> Result<SNum, ScenarioError> {
        required(
            self.cx,
            v,
            self.table.clone(),
            &self.k(name),
            self.kind.as_str(),
        )
        .cloned()
    }

    /// A required number greater than zero.
    fn positive(&self, v: &Option<SNum>, name: &str) -> Result<f64, ScenarioError> {
        self.cx.positive(&self.need(v, name)?, &self.k(name))
    }

    /// A required number not negative.
    fn non_negative(&self, v: &Option<SNum>, name: &str) -> Result<f64, ScenarioError> {
        self.cx.non_negative(&self.need(v, name)?, &self.k(name))
    }
}

/// Every `[[controller]]` (at least one), each with `channels` channel tables
/// and a name that differs from the others' in its letters or digits.
pub(crate) fn validate_all(
    cx: &Cx,
    list: &Spanned<Vec<RawController>>,
    channels: usize,
) -> Result<Vec<ControllerSpec>, ScenarioError> {
    if list.get_ref().is_empty() {
        return Err(cx.err(
            list.span(),
            "controller",
            "at least one [[controller]] is required",
        ));
    }
    let mut controllers: Vec<ControllerSpec> = Vec::new();
    for (i, c) in list.get_ref().iter().enumerate() {
        let spec = c.validate(cx, i, channels)?;
        distinct_name(cx, c, i, &spec, &controllers)?;
        controllers.push(spec);
    }
    Ok(controllers)
}

/// Refuses the name of `spec` (`controller[i]`) when it repeats one of
/// `earlier`, or when it would name the same columns of timeseries.csv.
fn distinct_name(
    cx: &Cx,
    raw: &RawController,
    i: usize,
    spec: &ControllerSpec,
    earlier: &[ControllerSpec],
) -> Result<(), ScenarioError> {
    let key = format!("controller[{i}].name");
    if earlier.iter().any(|o| o.name == spec.name) {
        return Err(cx.err(
            raw.name.span(),
            key,
            format!("duplicate controller name `{}`", spec.name),
        ));
    }
    // The name also names the controller's columns in timeseries.csv.
    let column = crate::render::output::slug(&spec.name);
    if column.is_empty() {
        return Err(cx.err(
            raw.name.span(),
            key,
            format!(
                "the name `{}` has no letter or digit, so it cannot name the \
                 controller's columns in timeseries.csv",
                spec.name
            ),
        ));
    }
    if let Some(j) = earlier
        .iter()
        .position(|o| crate::render::output::slug(&o.name) == column)
    {
        return Err(cx.err(
            raw.name.span(),
            key,
            format!(
                "controllers `{}` (controller[{j}]) and `{}` would both write the \
                 columns `{column}.…` of timeseries.csv; give them names that differ \
                 in their letters or digits",
                earlier[j].name, spec.name
            ),
        ));
    }
    Ok(())
}
