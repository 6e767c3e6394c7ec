//! A controller kind's `[[controller.channel]]` tables: the [`Kind`] trait
//! (its own keys and their validation) and where a channel table is
//! ([`ChannelAt`]), for its errors.

use super::{ChannelLaw, ChannelParams, KindInfo};
use crate::scenario::keys::{required, Cx, SNum};
use crate::scenario::table::{kind_table_at, Step};
use crate::scenario::ScenarioError;
use serde::de::DeserializeOwned;
use std::ops::Range;

/// A controller kind: its registry entry, its own channel keys and how they
/// make its law.
pub trait Kind {
    /// Its name, colour and linear region.
    const INFO: KindInfo;
    /// The kind's own channel table, with `#[serde(deny_unknown_fields)]`:
    /// the keys it declares are the only ones accepted.
    type Keys: DeserializeOwned;

    /// Words added after `not a parameter of KIND` when the table holds
    /// `key`, which the kind does not declare (empty unless the kind has
    /// something to say).
    fn foreign_hint(key: &str) -> &'static str {
        let _ = key;
        ""
    }

    /// The law and the parameters of one validated channel table.
    fn channel(
        keys: &Self::Keys,
        at: &ChannelAt,
    ) -> Result<(ChannelLaw, ChannelParams), ScenarioError>;
}

/// Where a channel table is (its span and dotted key) and its controller's
/// kind, for its errors.
pub struct ChannelAt<'a> {
    /// The error context.
    pub cx: &'a Cx<'a>,
    /// The table's span.
    pub table: Range<usize>,
    /// The table's dotted key, `controller[i].channel[j]`.
    pub key: &'a str,
    /// The kind's name.
    pub kind: &'static str,
}

impl ChannelAt<'_> {
    /// The dotted key of `name` in this table.
    pub fn k(&self, name: &str) -> String {
        format!("{}.{name}", self.key)
    }

    /// A required number.
    pub fn need(&self, v: &Option<SNum>, name: &str) -> Result<SNum, ScenarioError> {
        required(self.cx, v, self.table.clone(), &self.k(name), self.kind).cloned()
    }

    /// A required number greater than zero.
    pub fn positive(&self, v: &Option<SNum>, name: &str) -> Result<f64, ScenarioError> {
        self.cx.positive(&self.need(v, name)?, &self.k(name))
    }

    /// A required number not negative.
    pub fn non_negative(&self, v: &Option<SNum>, name: &str) -> Result<f64, ScenarioError> {
        self.cx.non_negative(&self.need(v, name)?, &self.k(name))
    }

    /// An optional number not negative.
    pub fn optional_non_negative(
        &self,
        v: &Option<SNum>,
        name: &str,
    ) -> Result<Option<f64>, ScenarioError> {
        v.as_ref()
            .map(|v| self.cx.non_negative(v, &self.k(name)))
            .transpose()
    }

    /// An optional number greater than zero.
    pub fn optional_positive(
        &self,
        v: &Option<SNum>,
        name: &str,
    ) -> Result<Option<f64>, ScenarioError> {
        v.as_ref()
            .map(|v| self.cx.positive(v, &self.k(name)))
            .transpose()
    }
}

/// The channel table at `path` (`controller[i].channel[j]`, placed by `at`)
/// read as kind `K`'s own keys, and the law and parameters they make.
pub(crate) fn read_channel<K: Kind>(
    at: &ChannelAt,
    path: &[Step],
) -> Result<(ChannelLaw, ChannelParams), ScenarioError> {
    let keys = kind_table_at::<K::Keys>(at.cx, path, |key| {
        format!("{}{}", K::INFO.name, K::foreign_hint(key))
    })?;
    K::channel(&keys, at)
}
