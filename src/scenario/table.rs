//! One table of the document deserialized on its own, as the struct of its
//! kind, with the spans and the dotted paths of the whole document.
//!
//! A table whose keys depend on its `kind` (a plant's, a controller channel's)
//! is read twice. The document pass reads only its `kind` ([`KindOnly`]),
//! ignoring the other keys; once the kind is known, [`table_at`] reads the
//! same table again as the kind's own struct (with
//! `#[serde(deny_unknown_fields)]`): a key that is not the kind's is refused
//! because the kind does not declare it. toml's [`Spanned`] does not survive
//! serde's internally tagged enums or `flatten`, so the second pass walks the
//! document itself ([`At`]) down to the table, ignoring everything else, and
//! the toml deserializer still gives every error its line and
//! `serde_path_to_error` its dotted key. The second pass reads the document
//! the first one parsed ([`Cx::parsed`], a copy of the parsed tree for each
//! table), not the text again: parsing the text four times was about half
//! of a short run's own time.

use super::document::ValueDeserializer;
use super::error::ScenarioError;
use super::keys::Cx;
use super::locate::{parse_error, TomlError};
use serde::de::{self, DeserializeOwned, DeserializeSeed, IgnoredAny, MapAccess, SeqAccess};
use serde::{Deserialize, Deserializer};
use std::fmt;
use std::marker::PhantomData;
use toml::Spanned;

/// One step of the path from the document to a table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Step<'a> {
    /// The value of a key of a table.
    Key(&'a str),
    /// An item of an array (of tables): the path to a controller's channel
    /// table, `controller[i].channel[j]`.
    Index(usize),
}

/// The `kind` of a table, every other key ignored (they are read by the
/// kind's own struct, [`table_at`]).
pub(crate) struct KindOnly(pub Spanned<String>);

impl<'de> Deserialize<'de> for KindOnly {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> de::Visitor<'de> for V {
            type Value = KindOnly;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a table with a `kind` key")
            }
            fn visit_map<M: MapAccess<'de>>(self, mut map: M) -> Result<KindOnly, M::Error> {
                let mut kind = None;
                while let Some(key) = map.next_key::<String>()? {
                    if key == "kind" && kind.is_none() {
                        kind = Some(map.next_value::<Spanned<String>>()?);
                    } else {
                        map.next_value::<IgnoredAny>()?;
                    }
                }
                kind.map(KindOnly)
                    .ok_or_else(|| de::Error::missing_field("kind"))
            }
        }
        d.deserialize_map(V)
    }
}

/// The table reached by `path` from the top of the document, as a `T`.
/// `what` names the table's kind in the message for a key `T` does not
/// declare (`not a parameter of {what}; its keys are: …`).
pub(crate) fn table_at<T: DeserializeOwned>(
    cx: &Cx,
    path: &[Step],
    what: &str,
) -> Result<T, ScenarioError> {
    read_at(cx, path).map_err(|e| foreign_key(e, |_| what.to_string(), false))
}

/// As [`table_at`], for a table whose keys some other kind may declare (a
/// controller's channel): a key `x` that `T` does not declare is refused as
/// `unknown key `x`: not a parameter of {what(x)}; its keys are: …`.
pub(crate) fn kind_table_at<T: DeserializeOwned>(
    cx: &Cx,
    path: &[Step],
    what: impl Fn(&str) -> String,
) -> Result<T, ScenarioError> {
    read_at(cx, path).map_err(|e| foreign_key(e, what, true))
}

/// The table reached by `path` as a `T`, errors in serde's words: from the
/// document value ([`Cx::doc`]), the parsed text ([`Cx::parsed`]) or the text.
fn read_at<T: DeserializeOwned>(cx: &Cx, path: &[Step]) -> Result<T, ScenarioError> {
    match (cx.doc, cx.parsed) {
        (Some(doc), _) => read_from(cx, path, ValueDeserializer(doc)),
        (None, Some(parsed)) => {
            read_from(cx, path, toml_edit::de::Deserializer::from(parsed.clone()))
        }
        (None, None) => read_from(cx, path, toml::Deserializer::new(cx.text)),
    }
}

/// [`read_at`] from the deserializer `d` of the whole document.
fn read_from<'de, T, D>(cx: &Cx, path: &[Step], d: D) -> Result<T, ScenarioError>
where
    T: DeserializeOwned,
    D: Deserializer<'de>,
    D::Error: TomlError,
{
    let mut track = serde_path_to_error::Track::new();
    let found =
        At::<T>::new(path).deserialize(serde_path_to_error::Deserializer::new(d, &mut track));
    match found {
        Ok(Some(t)) => Ok(t),
        // The document pass found the table, so the second finds it too.
        Ok(None) => Err(cx.err(0..0, dotted(path), "missing table")),
        Err(e) => {
            let e = serde_path_to_error::Error::new(track.path(), e);
            Err(parse_error(cx.text, cx.file, e))
        }
    }
}

/// `a.b[1].c` for a path.
fn dotted(path: &[Step]) -> String {
    let mut out = String::new();
    for step in path {
        match step {
            Step::Key(k) if out.is_empty() => out.push_str(k),
            Step::Key(k) => {
                out.push('.');
                out.push_str(k);
            }
            Step::Index(i) => out.push_str(&format!("[{i}]")),
        }
    }
    out
}

/// serde's `unknown key `x`, expected one of `a`, `b`` in the words of a
/// kind: `not a parameter of {what(x)}; its keys are: a, b`, after
/// `unknown key `x`: ` when `keep_head`.
fn foreign_key(
    mut e: ScenarioError,
    what: impl Fn(&str) -> String,
    keep_head: bool,
) -> ScenarioError {
    if let Some(rest) = e.message.strip_prefix("unknown key `") {
        let (name, tail) = rest.split_once('`').unwrap_or((rest, ""));
        let keys = tail
            .split_once(", expected one of ")
            .or_else(|| tail.split_once(", expected "))
            .map_or(String::new(), |(_, keys)| keys.replace('`', ""));
        let what = what(name);
        let head = if keep_head {
            format!("unknown key `{name}`: ")
        } else {
            String::new()
        };
        e.message = if keys.is_empty() || keys.starts_with("nothing") {
            format!("{head}not a parameter of {what}")
        } else {
            format!("{head}not a parameter of {what}; its keys are: {keys}")
        };
    }
    e
}

/// Any table, its keys ignored (read by its kind's own struct, [`table_at`]
/// or [`kind_table_at`]); anything but a table is refused.
pub(crate) struct AnyTable;

impl<'de> Deserialize<'de> for AnyTable {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> de::Visitor<'de> for V {
            type Value = AnyTable;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a table")
            }
            fn visit_map<M: MapAccess<'de>>(self, mut map: M) -> Result<AnyTable, M::Error> {
                while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(AnyTable)
            }
        }
        d.deserialize_map(V)
    }
}

/// A seed that walks `path` down the document and deserializes the value
/// there as a `T` (`None` when the path leads nowhere), ignoring the rest.
struct At<'p, T> {
    path: &'p [Step<'p>],
    found: PhantomData<T>,
}

impl<'p, T> At<'p, T> {
    fn new(path: &'p [Step<'p>]) -> Self {
        At {
            path,
            found: PhantomData,
        }
    }
}

impl<'de, T: DeserializeOwned> DeserializeSeed<'de> for At<'_, T> {
    type Value = Option<T>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Option<T>, D::Error> {
        match self.path.first() {
            None => T::deserialize(d).map(Some),
            Some(Step::Key(_)) => d.deserialize_map(self),
            Some(Step::Index(_)) => d.deserialize_seq(self),
        }
    }
}

impl<'de, T: DeserializeOwned> de::Visitor<'de> for At<'_, T> {
    type Value = Option<T>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a table or an array of tables")
    }

    fn visit_map<M: MapAccess<'de>>(self, mut map: M) -> Result<Option<T>, M::Error> {
        let (Some(Step::Key(want)), rest) = (self.path.first(), self.path.get(1..)) else {
            return Ok(None);
        };
        let mut found = None;
        while let Some(key) = map.next_key::<String>()? {
            if key == *want && found.is_none() {
                found = map.next_value_seed(At::<T>::new(rest.unwrap_or_default()))?;
            } else {
                map.next_value::<IgnoredAny>()?;
            }
        }
        Ok(found)
    }

    fn visit_seq<S: SeqAccess<'de>>(self, mut seq: S) -> Result<Option<T>, S::Error> {
        let (Some(Step::Index(want)), rest) = (self.path.first(), self.path.get(1..)) else {
            return Ok(None);
        };
        for _ in 0..*want {
            if seq.next_element::<IgnoredAny>()?.is_none() {
                return Ok(None);
            }
        }
        let found = seq
            .next_element_seed(At::<T>::new(rest.unwrap_or_default()))?
            .flatten();
        while seq.next_element::<IgnoredAny>()?.is_some() {}
        Ok(found)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct K {
        k: i64,
    }

    /// Two controllers, of one and two channels; line 10 holds `kk`.
    const DOC: &str = concat!(
        "name = 'x'\n",
        "[[controller]]\n[[controller.channel]]\nk = 1\n",
        "[[controller]]\n[[controller.channel]]\nk = 2\n",
        "[[controller.channel]]\nk = 3\nkk = 4\n",
    );

    /// Channel `j` of controller `i`, read from the text and from the text
    /// parsed once ([`Cx::parsed`]), which must agree.
    fn channel(i: usize, j: usize) -> Result<K, ScenarioError> {
        let parsed = toml_edit::ImDocument::parse(DOC).unwrap();
        let (mut cx, path) = (
            Cx {
                text: DOC,
                file: "t.toml",
                doc: None,
                parsed: None,
            },
            [
                Step::Key("controller"),
                Step::Index(i),
                Step::Key("channel"),
                Step::Index(j),
            ],
        );
        let from_text = table_at::<K>(&cx, &path, "a test channel");
        cx.parsed = Some(&parsed);
        assert_eq!(table_at::<K>(&cx, &path, "a test channel"), from_text);
        from_text
    }

    #[test]
    fn a_path_of_keys_and_indices_reaches_its_table() {
        assert_eq!(channel(0, 0), Ok(K { k: 1 }));
        assert_eq!(channel(1, 0), Ok(K { k: 2 }));
        assert_eq!(
            channel(2, 0).map_err(|e| e.message),
            Err("missing table".into())
        );
    }

    #[test]
    fn a_foreign_key_is_refused_with_its_line_path_and_the_kind_s_keys() {
        let e = channel(1, 1).expect_err("kk is not a key of K");
        assert_eq!(e.line, Some(10));
        assert_eq!(e.key.as_deref(), Some("controller[1].channel[1].kk"));
        assert_eq!(
            e.message,
            "not a parameter of a test channel; its keys are: k"
        );
    }
}
