//! The validated values of a scenario's keys (finite numbers, fixed-length
//! arrays) and the error context [`Cx`] with its checks (positive, required,
//! unknown kind).

use super::error::ScenarioError;
use super::locate::line_of;
use esosmc_core::ConfigError;
use serde::de::{self, Deserializer, Visitor};
use serde::Deserialize;
use std::fmt;
use std::ops::Range;
use toml::Spanned;

/// A finite `f64`. Integers are accepted when an `f64` holds them exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Num;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a finite number")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Num, E> {
                if v.is_finite() {
                    Ok(Num(v))
                } else {
                    Err(E::custom(format!("expected a finite number, found {v}")))
                }
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Num, E> {
                const EXACT: i64 = 1 << 53;
                if (-EXACT..=EXACT).contains(&v) {
                    Ok(Num(v as f64))
                } else {
                    Err(E::custom(format!(
                        "the integer {v} cannot be represented exactly; write it as a float"
                    )))
                }
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Num, E> {
                match i64::try_from(v) {
                    Ok(i) => self.visit_i64(i),
                    Err(_) => self.visit_i64(i64::MAX),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// A finite number with its place in the file.
pub type SNum = Spanned<Num>;

/// Exactly `N` finite numbers (an array of any other length is refused, not
/// truncated).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fixed<const N: usize>(pub [Num; N]);

impl<'de, const N: usize> Deserialize<'de> for Fixed<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<Num>::deserialize(d)?;
        let len = v.len();
        <[Num; N]>::try_from(v).map(Fixed).map_err(|_| {
            de::Error::custom(format!("expected an array of {N} numbers, found {len}"))
        })
    }
}

/// Error context: the text (for line numbers) and the file label.
pub struct Cx<'a> {
    /// The whole document.
    pub text: &'a str,
    /// The file's label in errors.
    pub file: &'a str,
    /// The document already parsed, when the scenario is read from it
    /// ([`crate::scenario::Scenario::from_document`]) rather than from `text`
    /// (then empty).
    pub doc: Option<&'a toml::Value>,
    /// `text` parsed once, for the tables read again on their own (a
    /// plant's, a channel's keys, by their kind) with their spans; `None` to
    /// parse `text` again for each.
    pub(crate) parsed: Option<&'a toml_edit::ImDocument<&'a str>>,
}

impl Cx<'_> {
    /// The error `message` about `key`, at the line of `span`.
    pub fn err(
        &self,
        span: Range<usize>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> ScenarioError {
        ScenarioError {
            file: self.file.to_string(),
            line: Some(line_of(self.text, span.start)),
            key: Some(key.into()),
            message: message.into(),
        }
    }

    /// `v` when greater than zero.
    pub fn positive(&self, v: &SNum, key: &str) -> Result<f64, ScenarioError> {
        let x = v.get_ref().0;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                key,
                format!("must be greater than zero, found {x}"),
            ))
        }
    }

    /// `v` when not negative.
    pub fn non_negative(&self, v: &SNum, key: &str) -> Result<f64, ScenarioError> {
        let x = v.get_ref().0;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(v.span(), key, format!("must not be negative, found {x}")))
        }
    }

    /// A core constructor's refusal as the error of key `prefix.NAME`.
    pub fn config(&self, e: ConfigError, span: Range<usize>, prefix: &str) -> ScenarioError {
        let (name, message) = match e {
            ConfigError::NotFinite("observer gains (from observer_bandwidth)") => (
                "observer_bandwidth",
                "too large: the observer gains 3·a·eps_o, 3·a²·eps_o, a³·eps_o overflow"
                    .to_string(),
            ),
            ConfigError::NotPositive("|b0|") => ("b0", "must not be zero".to_string()),
            ConfigError::NotFinite(p) => (p, "must be a finite number".to_string()),
            ConfigError::NotPositive(p) => (p, "must be greater than zero".to_string()),
            ConfigError::Negative(p) => (p, "must not be negative".to_string()),
            ConfigError::InvertedRange { lower, upper } => {
                (upper, format!("must be greater than {lower}"))
            }
            ConfigError::TooSmall(p) => {
                (p, "too close to zero: its reciprocal overflows".to_string())
            }
            ConfigError::ObserverNotHurwitz => ("l", e.to_string()),
        };
        self.err(span, format!("{prefix}.{name}"), message)
    }
}

/// Requires `v` to be given, naming the table's line when it is not.
pub fn required<'v, T>(
    cx: &Cx,
    v: &'v Option<T>,
    table: Range<usize>,
    key: &str,
    what: &str,
) -> Result<&'v T, ScenarioError> {
    v.as_ref()
        .ok_or_else(|| cx.err(table, key, format!("missing key (required for {what})")))
}

/// Refuses a key that does not belong to the chosen kind.
pub fn forbidden<T>(
    cx: &Cx,
    v: &Option<Spanned<T>>,
    key: &str,
    what: &str,
) -> Result<(), ScenarioError> {
    match v {
        Some(s) => Err(cx.err(s.span(), key, format!("not a parameter of {what}"))),
        None => Ok(()),
    }
}

/// A `kind` that is none of `allowed`.
pub fn unknown_kind(cx: &Cx, kind: &Spanned<String>, key: &str, allowed: &[&str]) -> ScenarioError {
    cx.err(
        kind.span(),
        key,
        format!(
            "unknown kind `{}`; expected one of: {}",
            kind.get_ref(),
            allowed.join(", ")
        ),
    )
}

/// A list of exactly `n` numbers, one per channel.
pub fn per_channel(
    cx: &Cx,
    v: &Spanned<Vec<Num>>,
    key: &str,
    n: usize,
) -> Result<Vec<f64>, ScenarioError> {
    if v.get_ref().len() != n {
        return Err(cx.err(
            v.span(),
            key,
            format!(
                "the plant has {n} channel(s); give {n} value(s), found {}",
                v.get_ref().len()
            ),
        ));
    }
    Ok(v.get_ref().iter().map(|x| x.0).collect())
}
