//! The numbers of a result that are not finite, found by walking its
//! serialised form: whatever the fields of a metrics or analysis document
//! are, a NaN or an infinity in it is found and named by its path
//! (`responses.exact_e_over_d.magnitude_db[3]`), so that it is reported as a
//! failure instead of being printed as `inf`, or as `null` in JSON.
//!
//! `None` (an absent value, such as a margin a law does not have) is not a
//! number and is not reported.

use serde::ser::{self, Serialize};
use std::fmt;

/// A number that is not finite, and where it is.
#[derive(Clone, Debug, PartialEq)]
pub struct NonFinite {
    /// Its path in the value: field names joined by `.`, `[i]` for an element
    /// of a sequence, `[key]` for an entry of a map (empty for the value
    /// itself).
    pub path: String,
    /// The number (NaN or ±∞).
    pub value: f64,
}

impl fmt::Display for NonFinite {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let path = if self.path.is_empty() {
            "the value"
        } else {
            &self.path
        };
        write!(f, "{path} = {}", self.value)
    }
}

/// Every number of `value` that is not finite, in serialisation order.
pub fn non_finite<T: Serialize + ?Sized>(value: &T) -> Vec<NonFinite> {
    let mut w = Walker::default();
    // The walker itself never fails; a type's own `serialize` may, and then
    // what was found up to there is the answer.
    let _ = value.serialize(&mut w);
    w.found
}

/// The first number of `value` that is not finite.
pub fn first_non_finite<T: Serialize + ?Sized>(value: &T) -> Option<NonFinite> {
    non_finite(value).into_iter().next()
}

/// A serializer that records the non-finite numbers it is given.
#[derive(Default)]
struct Walker {
    path: String,
    /// Per open sequence, the index of its next element.
    indices: Vec<usize>,
    /// The key of the map entry whose value comes next.
    key: String,
    found: Vec<NonFinite>,
}

/// An error of a type's own `serialize` (the walker raises none).
#[derive(Debug)]
struct WalkError(String);

impl fmt::Display for WalkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for WalkError {}

impl ser::Error for WalkError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        WalkError(msg.to_string())
    }
}

impl Walker {
    fn number(&mut self, v: f64) {
        if !v.is_finite() {
            self.found.push(NonFinite {
                path: self.path.clone(),
                value: v,
            });
        }
    }

    /// Serialises `value` with `segment` appended to the path.
    fn under<T: Serialize + ?Sized>(&mut self, segment: &str, value: &T) -> Result<(), WalkError> {
        let len = self.path.len();
        if !segment.starts_with('[') && !self.path.is_empty() {
            self.path.push('.');
        }
        self.path.push_str(segment);
        let r = value.serialize(&mut *self);
        self.path.truncate(len);
        r
    }

    fn element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), WalkError> {
        let i = self.indices.last().copied().unwrap_or(0);
        if let Some(last) = self.indices.last_mut() {
            *last += 1;
        }
        self.under(&format!("[{i}]"), value)
    }

    fn open(&mut self) -> &mut Self {
        self.indices.push(0);
        self
    }

    fn close(&mut self) -> Result<(), WalkError> {
        self.indices.pop();
        Ok(())
    }
}

/// `Some(v)` and a newtype struct are transparent: what they hold is
/// serialised in their place.
macro_rules! transparent_wrappers {
    () => {
        fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<(), WalkError> {
            v.serialize(self)
        }
        fn serialize_newtype_struct<T: Serialize + ?Sized>(
            self,
            _: &'static str,
            v: &T,
        ) -> Result<(), WalkError> {
            v.serialize(self)
        }
    };
}

/// Writes a map key as text (strings, numbers, chars, unit variants).
struct KeyText<'a>(&'a mut String);

macro_rules! key_display {
    ($($f:ident: $t:ty),*) => {
        $(fn $f(self, v: $t) -> Result<(), WalkError> {
            self.0.push_str(&v.to_string());
            Ok(())
        })*
    };
}

/// The methods beginning a compound value, which no map key is: each
/// refuses with "a WHAT as a map key".
macro_rules! refuse_compounds {
    ($($f:ident($($arg:ty),*) -> $out:ident: $what:literal),*) => {
        $(fn $f(self, $(_: $arg),*) -> Result<Self::$out, WalkError> {
            Err(ser::Error::custom(concat!("a ", $what, " as a map key")))
        })*
    };
}

impl ser::Serializer for KeyText<'_> {
    type Ok = ();
    type Error = WalkError;
    type SerializeSeq = ser::Impossible<(), WalkError>;
    type SerializeTuple = ser::Impossible<(), WalkError>;
    type SerializeTupleStruct = ser::Impossible<(), WalkError>;
    type SerializeTupleVariant = ser::Impossible<(), WalkError>;
    type SerializeMap = ser::Impossible<(), WalkError>;
    type SerializeStruct = ser::Impossible<(), WalkError>;
    type SerializeStructVariant = ser::Impossible<(), WalkError>;

    key_display!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_u8: u8, serialize_u16: u16, serialize_u32: u32,
        serialize_u64: u64, serialize_f32: f32, serialize_f64: f64, serialize_char: char,
        serialize_str: &str);
    transparent_wrappers!();

    fn serialize_bytes(self, _: &[u8]) -> Result<(), WalkError> {
        self.0.push_str("bytes");
        Ok(())
    }
    fn serialize_none(self) -> Result<(), WalkError> {
        self.0.push_str("none");
        Ok(())
    }
    fn serialize_unit(self) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_unit_struct(self, name: &'static str) -> Result<(), WalkError> {
        self.0.push_str(name);
        Ok(())
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
    ) -> Result<(), WalkError> {
        self.0.push_str(variant);
        Ok(())
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: &T,
    ) -> Result<(), WalkError> {
        self.0.push_str(variant);
        Ok(())
    }

    refuse_compounds!(
        serialize_seq(Option<usize>) -> SerializeSeq: "sequence",
        serialize_tuple(usize) -> SerializeTuple: "tuple",
        serialize_tuple_struct(&'static str, usize) -> SerializeTupleStruct: "tuple struct",
        serialize_tuple_variant(&'static str, u32, &'static str, usize)
            -> SerializeTupleVariant: "tuple variant",
        serialize_map(Option<usize>) -> SerializeMap: "map",
        serialize_struct(&'static str, usize) -> SerializeStruct: "struct",
        serialize_struct_variant(&'static str, u32, &'static str, usize)
            -> SerializeStructVariant: "struct variant"
    );
}

macro_rules! ignore {
    ($($f:ident: $t:ty),*) => {
        $(fn $f(self, _: $t) -> Result<(), WalkError> { Ok(()) })*
    };
}

impl ser::Serializer for &mut Walker {
    type Ok = ();
    type Error = WalkError;
    type SerializeSeq = Self;
    type SerializeTuple = Self;
    type SerializeTupleStruct = Self;
    type SerializeTupleVariant = Self;
    type SerializeMap = Self;
    type SerializeStruct = Self;
    type SerializeStructVariant = Self;

    ignore!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_u8: u8, serialize_u16: u16, serialize_u32: u32,
        serialize_u64: u64, serialize_char: char, serialize_str: &str, serialize_bytes: &[u8]);
    transparent_wrappers!();

    fn serialize_f32(self, v: f32) -> Result<(), WalkError> {
        self.number(f64::from(v));
        Ok(())
    }
    fn serialize_f64(self, v: f64) -> Result<(), WalkError> {
        self.number(v);
        Ok(())
    }
    fn serialize_none(self) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_unit(self) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<(), WalkError> {
        self.under(variant, v)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Self, WalkError> {
        Ok(self.open())
    }
    fn serialize_tuple(self, _: usize) -> Result<Self, WalkError> {
        Ok(self.open())
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self, WalkError> {
        Ok(self.open())
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self, WalkError> {
        Ok(self.open())
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self, WalkError> {
        Ok(self)
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, WalkError> {
        Ok(self)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self, WalkError> {
        Ok(self)
    }
}

/// The sequence-like compounds: each element is the next `[i]` of the open
/// sequence.
macro_rules! sequence_like {
    ($($trait:ident::$method:ident),*) => {$(
        impl ser::$trait for &mut Walker {
            type Ok = ();
            type Error = WalkError;
            fn $method<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
                self.element(v)
            }
            fn end(self) -> Result<(), WalkError> {
                self.close()
            }
        }
    )*};
}

sequence_like!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field
);

impl ser::SerializeMap for &mut Walker {
    type Ok = ();
    type Error = WalkError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), WalkError> {
        let mut text = String::new();
        key.serialize(KeyText(&mut text))?;
        self.key = text;
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
        let key = std::mem::take(&mut self.key);
        self.under(&format!("[{key}]"), v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

/// The struct-like compounds: each field is a named segment of the path.
macro_rules! struct_like {
    ($($trait:ident),*) => {$(
        impl ser::$trait for &mut Walker {
            type Ok = ();
            type Error = WalkError;
            fn serialize_field<T: Serialize + ?Sized>(
                &mut self,
                name: &'static str,
                v: &T,
            ) -> Result<(), WalkError> {
                self.under(name, v)
            }
            fn end(self) -> Result<(), WalkError> {
                Ok(())
            }
        }
    )*};
}

struct_like!(SerializeStruct, SerializeStructVariant);

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Serialize;
    use std::collections::BTreeMap;

    #[derive(Serialize)]
    struct Inner {
        a: f64,
        list: Vec<[f64; 2]>,
        maybe: Option<f64>,
    }

    #[derive(Serialize)]
    enum Kind {
        Unit,
        Wrapped(f64),
        Fields { x: f32 },
    }

    #[derive(Serialize)]
    struct Doc {
        name: String,
        inner: Vec<Inner>,
        by_name: BTreeMap<&'static str, f64>,
        kinds: Vec<Kind>,
        count: u64,
    }

    #[test]
    fn every_non_finite_number_is_found_by_its_path() {
        let doc = Doc {
            name: "x".into(),
            inner: vec![
                Inner {
                    a: 1.0,
                    list: vec![[0.0, 1.0]],
                    maybe: None,
                },
                Inner {
                    a: f64::INFINITY,
                    list: vec![[0.0, 1.0], [f64::NAN, 2.0]],
                    maybe: Some(f64::NEG_INFINITY),
                },
            ],
            by_name: BTreeMap::from([("fine", 1.0), ("bad", f64::NAN)]),
            kinds: vec![
                Kind::Unit,
                Kind::Wrapped(f64::NAN),
                Kind::Fields { x: f32::NAN },
            ],
            count: 3,
        };
        let found: Vec<String> = non_finite(&doc).iter().map(|n| n.to_string()).collect();
        assert_eq!(
            found,
            [
                "inner[1].a = inf",
                "inner[1].list[1][0] = NaN",
                "inner[1].maybe = -inf",
                "by_name[bad] = NaN",
                "kinds[1].Wrapped = NaN",
                "kinds[2].x = NaN",
            ]
        );
        assert_eq!(
            first_non_finite(&doc).map(|n| n.path),
            Some("inner[1].a".to_string())
        );
    }

    /// `key` written as a map key, or the refusal's message.
    fn key_text<T: Serialize>(key: &T) -> Result<String, String> {
        let mut out = String::new();
        key.serialize(KeyText(&mut out))
            .map(|()| out)
            .map_err(|e| e.to_string())
    }

    #[derive(Serialize)]
    struct Pair(i32, i32);

    #[derive(Serialize)]
    struct Point {
        x: i32,
    }

    #[derive(Serialize)]
    enum Shape {
        Tuple(i32, i32),
    }

    #[test]
    fn map_keys_are_text_and_compound_keys_are_refused() {
        assert_eq!(key_text(&Kind::Unit), Ok("Unit".to_string()));
        assert_eq!(key_text(&Kind::Wrapped(1.0)), Ok("Wrapped".to_string()));
        assert_eq!(key_text(&2.5f64), Ok("2.5".to_string()));
        assert_eq!(key_text(&Some('c')), Ok("c".to_string()));
        let refusals = [
            (key_text(&vec![1]), "sequence"),
            (key_text(&(1, 2)), "tuple"),
            (key_text(&Pair(1, 2)), "tuple struct"),
            (key_text(&Shape::Tuple(1, 2)), "tuple variant"),
            (key_text(&BTreeMap::from([(1, 2)])), "map"),
            (key_text(&Point { x: 1 }), "struct"),
            (key_text(&Kind::Fields { x: 1.0 }), "struct variant"),
        ];
        for (got, what) in refusals {
            assert_eq!(got, Err(format!("a {what} as a map key")));
        }
    }

    #[test]
    fn finite_values_and_absent_ones_pass() {
        assert_eq!(first_non_finite(&[1.0, -2.5, f64::MAX]), None);
        assert_eq!(first_non_finite(&None::<f64>), None);
        assert_eq!(
            first_non_finite(&f64::NAN).map(|n| n.to_string()),
            Some("the value = NaN".to_string())
        );
    }
}
