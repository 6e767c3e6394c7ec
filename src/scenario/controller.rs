//! The `[[controller]]` tables: each controller's kind and one table of
//! parameters per plant channel, read as the kind's own keys
//! ([`crate::model::controller::Kind`]).

use super::error::ScenarioError;
use super::keys::{unknown_kind, Cx};
use super::table::{AnyTable, Step};
use crate::model::controller::{ChannelAt, ChannelLaw, ChannelParams, ControllerKind};
use serde::Deserialize;
use toml::Spanned;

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
    /// Where each channel's law starts (`observer_start`).
    pub observer_start: ObserverStart,
}

/// Where a controller's states start (`[[controller]] observer_start`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ObserverStart {
    /// Every state zero (the paper's initial condition, the default).
    #[default]
    Zero,
    /// From the first measurement
    /// ([`esosmc_core::ControlLaw::measured_start`]): an observer's position
    /// estimate at the measured position, a PID's derivative filter at the
    /// first error.
    Measured,
}

impl ObserverStart {
    /// Every value, as spelled in a scenario file.
    pub const ALL: [(&'static str, ObserverStart); 2] = [
        ("zero", ObserverStart::Zero),
        ("measured", ObserverStart::Measured),
    ];

    /// The scenario-file spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            ObserverStart::Zero => "zero",
            ObserverStart::Measured => "measured",
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawController {
    name: Spanned<String>,
    kind: Spanned<String>,
    observer_start: Option<Spanned<String>>,
    channel: Spanned<Vec<Spanned<AnyTable>>>,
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
        let observer_start = self.observer_start(cx, &key)?;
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
            let at = ChannelAt {
                cx,
                table: ch.span(),
                key: &format!("{key}.channel[{i}]"),
                kind: kind.as_str(),
            };
            let path = [
                Step::Key("controller"),
                Step::Index(index),
                Step::Key("channel"),
                Step::Index(i),
            ];
            let (law, p) = kind.channel(&at, &path)?;
            laws.push(law);
            params.push(p);
        }
        Ok(ControllerSpec {
            name: self.name.get_ref().clone(),
            kind,
            channels: laws,
            params,
            observer_start,
        })
    }

    /// `observer_start`, `zero` when left out.
    fn observer_start(&self, cx: &Cx, key: &str) -> Result<ObserverStart, ScenarioError> {
        let Some(v) = &self.observer_start else {
            return Ok(ObserverStart::Zero);
        };
        ObserverStart::ALL
            .iter()
            .find(|(name, _)| name == v.get_ref())
            .map(|&(_, start)| start)
            .ok_or_else(|| {
                cx.err(
                    v.span(),
                    format!("{key}.observer_start"),
                    format!(
                        "unknown value `{}`; expected one of: zero, measured",
                        v.get_ref()
                    ),
                )
            })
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
