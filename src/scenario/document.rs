//! A scenario read from a TOML document already parsed ([`toml::Value`]), not
//! from text: the studies (`montecarlo`, `tune`) set keys in the file's
//! document and build one scenario per sample or candidate, and parsing the
//! document's text again for each (once for the document, once more for the
//! plant's table and for each controller channel's) cost more than running
//! the sample.
//!
//! [`ValueDeserializer`] presents a borrowed [`toml::Value`] to serde as the
//! text deserializer presents the same document written out: the same
//! integers, floats, strings, arrays and tables in the same order, with every
//! [`toml::Spanned`] given the empty span `0..0` (the document has no text).
//! What it accepts, the text deserializer accepts too and reads into the same
//! values; a TOML datetime, which no scenario key holds, is refused. Errors
//! carry no line: [`Scenario::from_document`] is for documents already
//! checked, and a caller wanting the file's words for a refused one reads it
//! again from its text ([`Scenario::from_toml`]).

use super::keys::Cx;
use super::locate::parse_error;
use super::{RawScenario, Scenario, ScenarioError};
use serde::de::value::{BorrowedStrDeserializer, U64Deserializer};
use serde::de::{self, DeserializeSeed, IntoDeserializer, Visitor};
use serde::forward_to_deserialize_any;
use toml::de::Error;
use toml::Value;

/// The private names by which [`toml::Spanned`] asks a deserializer for its
/// span (serde_spanned's protocol, which toml's own deserializer answers).
const SPANNED: &str = "$__serde_spanned_private_Spanned";
const SPANNED_START: &str = "$__serde_spanned_private_start";
const SPANNED_END: &str = "$__serde_spanned_private_end";
const SPANNED_VALUE: &str = "$__serde_spanned_private_value";

impl Scenario {
    /// The scenario of a parsed document; `file` names it in errors, which
    /// carry no line (see the module documentation).
    pub fn from_document(doc: &Value, file: &str) -> Result<Scenario, ScenarioError> {
        let raw: RawScenario = serde_path_to_error::deserialize(ValueDeserializer(doc))
            .map_err(|e| parse_error("", file, e))?;
        let cx = Cx {
            text: "",
            file,
            doc: Some(doc),
            parsed: None,
        };
        raw.validate(&cx)
    }
}

/// Why [`Scenario::from_generated`] refused a document.
#[derive(Debug)]
pub(crate) enum GeneratedError {
    /// The document could not be written out as text.
    Serialise(toml::ser::Error),
    /// The strict parser's words for its text, without the line.
    Scenario(ScenarioError),
}

impl Scenario {
    /// The scenario of a document the program built from a file (a sweep
    /// point, a Monte Carlo sample, a tune candidate): read from the document
    /// itself ([`Scenario::from_document`]), not written out and parsed back.
    /// A refused one is read again from its text, for the words of
    /// [`Scenario::from_toml`] under `label()`, without the line (the text is
    /// not the file's); the label is built only then.
    pub(crate) fn from_generated(
        doc: &Value,
        label: impl Fn() -> String,
    ) -> Result<Scenario, GeneratedError> {
        if let Ok(s) = Scenario::from_document(doc, "") {
            return Ok(s);
        }
        let text = toml::to_string(doc).map_err(GeneratedError::Serialise)?;
        Scenario::from_toml(&text, &label()).map_err(|mut e| {
            e.line = None;
            GeneratedError::Scenario(e)
        })
    }
}

/// A serde deserializer of a borrowed TOML value (module documentation).
#[derive(Clone, Copy)]
pub(crate) struct ValueDeserializer<'de>(pub &'de Value);

impl<'de> de::Deserializer<'de> for ValueDeserializer<'de> {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        match self.0 {
            Value::Boolean(b) => visitor.visit_bool(*b),
            Value::Integer(i) => visitor.visit_i64(*i),
            Value::Float(f) => visitor.visit_f64(*f),
            Value::String(s) => visitor.visit_borrowed_str(s),
            Value::Array(items) => visitor.visit_seq(Items(items.iter())),
            Value::Table(table) => visitor.visit_map(Entries {
                iter: table.iter(),
                value: None,
            }),
            Value::Datetime(_) => Err(de::Error::custom(
                "a datetime is not a value of a scenario key",
            )),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        visitor.visit_some(self)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, Error> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        if name == SPANNED && fields == [SPANNED_START, SPANNED_END, SPANNED_VALUE] {
            visitor.visit_map(Spanned {
                value: self,
                field: 0,
            })
        } else {
            self.deserialize_any(visitor)
        }
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        match self.0 {
            Value::String(s) => visitor.visit_enum(s.as_str().into_deserializer()),
            _ => Err(de::Error::custom("an enum is written as a string")),
        }
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        visitor.visit_unit()
    }

    forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct seq tuple tuple_struct map identifier
    }
}

/// The items of an array.
struct Items<'de>(std::slice::Iter<'de, Value>);

impl<'de> de::SeqAccess<'de> for Items<'de> {
    type Error = Error;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, Error> {
        self.0
            .next()
            .map(|v| seed.deserialize(ValueDeserializer(v)))
            .transpose()
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.0.len())
    }
}

/// The entries of a table, in the document's order.
struct Entries<'de, I> {
    iter: I,
    value: Option<&'de Value>,
}

impl<'de, I: Iterator<Item = (&'de String, &'de Value)>> de::MapAccess<'de> for Entries<'de, I> {
    type Error = Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Error> {
        let Some((key, value)) = self.iter.next() else {
            return Ok(None);
        };
        self.value = Some(value);
        seed.deserialize(KeyDeserializer(key)).map(Some)
    }

    fn next_value_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<T::Value, Error> {
        match self.value.take() {
            Some(v) => seed.deserialize(ValueDeserializer(v)),
            None => Err(de::Error::custom("a value asked for before its key")),
        }
    }
}

/// A key of a table: a string, or a [`toml::Spanned`] string.
#[derive(Clone, Copy)]
struct KeyDeserializer<'de>(&'de str);

impl<'de> de::Deserializer<'de> for KeyDeserializer<'de> {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        visitor.visit_borrowed_str(self.0)
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        if name == SPANNED && fields == [SPANNED_START, SPANNED_END, SPANNED_VALUE] {
            visitor.visit_map(Spanned {
                value: self,
                field: 0,
            })
        } else {
            self.deserialize_any(visitor)
        }
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        visitor.visit_enum(self.0.into_deserializer())
    }

    forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf option unit unit_struct newtype_struct seq tuple
        tuple_struct map identifier ignored_any
    }
}

/// A [`toml::Spanned`] value (or key): its span `0..0`, then the value.
struct Spanned<D> {
    value: D,
    field: usize,
}

impl<'de, D: de::Deserializer<'de, Error = Error> + Copy> de::MapAccess<'de> for Spanned<D> {
    type Error = Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Error> {
        let key = match self.field {
            0 => SPANNED_START,
            1 => SPANNED_END,
            2 => SPANNED_VALUE,
            _ => return Ok(None),
        };
        seed.deserialize(BorrowedStrDeserializer::new(key))
            .map(Some)
    }

    fn next_value_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<T::Value, Error> {
        self.field += 1;
        match self.field {
            1 | 2 => seed.deserialize(U64Deserializer::new(0)),
            _ => seed.deserialize(self.value),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every scenario file of the repository (the shipped ones and the test
    /// corpus, the refused ones too) that is a TOML document reads from its
    /// document as from the document written out as text: accepted by both into the same scenario, or
    /// refused by the document path whenever the text path refuses it.
    #[test]
    fn every_scenario_file_reads_alike_from_its_document() {
        let mut files = Vec::new();
        let mut dirs = vec![
            std::path::PathBuf::from("scenarios"),
            std::path::PathBuf::from("tests"),
        ];
        while let Some(dir) = dirs.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    dirs.push(path);
                } else if path.extension().is_some_and(|e| e == "toml") {
                    files.push(path);
                }
            }
        }
        let (mut accepted, mut refused) = (0, 0);
        for path in files {
            let Ok(text) = std::fs::read_to_string(&path) else {
                continue;
            };
            let Ok(table) = toml::from_str::<toml::Table>(&text) else {
                continue;
            };
            let name = path.display().to_string();
            let doc = Value::Table(table);
            // The document written out (its tables' keys sorted, as a study
            // writes a sample's), read by the strict parser.
            let written = toml::to_string(&doc).unwrap();
            match (
                Scenario::from_toml(&written, &name),
                Scenario::from_document(&doc, &name),
            ) {
                (Ok(t), Ok(d)) => {
                    assert_eq!(format!("{d:?}"), format!("{t:?}"), "{name}");
                    accepted += 1;
                }
                (Err(_), Err(_)) => refused += 1,
                (Ok(_), Err(e)) => panic!("{name}: refused from its document: {e}"),
                (Err(e), Ok(_)) => panic!("{name}: accepted from its document, not its text: {e}"),
            }
        }
        assert!(accepted >= 14 && refused >= 20, "{accepted} {refused}");
    }

    /// A refused document is refused from its value too, naming the key.
    #[test]
    fn a_bad_document_is_refused_with_its_key() {
        let text = std::fs::read_to_string("scenarios/paper/case2.toml").unwrap();
        let mut doc: Value = toml::from_str::<toml::Table>(&text).unwrap().into();
        doc["controller"][0]["channel"][0]["k"] = Value::Float(-1.0);
        let e = Scenario::from_document(&doc, "x.toml").unwrap_err();
        assert_eq!(e.key.as_deref(), Some("controller[0].channel[0].k"), "{e}");
        doc["simulation"]["duration_s"] = Value::String("long".into());
        let e = Scenario::from_document(&doc, "x.toml").unwrap_err();
        assert_eq!(e.key.as_deref(), Some("simulation.duration_s"), "{e}");
    }
}
