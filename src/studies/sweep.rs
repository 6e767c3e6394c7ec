//! Parameter sweeps: one scenario file run over a grid of values of its keys
//! (`esosmc sweep FILE --set KEY=VALUES …`).
//!
//! * A key is a path in the file, written as errors name it:
//!   `controller[1].channel[0].k`, `simulation.integrator`; `[*]` stands for
//!   every element of an array (`controller[*].channel[*].k`). Every table and
//!   array on the way must exist in the file; the last key may be new (a
//!   scenario key the file leaves at its default). Two axes may not set a
//!   common key (the same key, or a table or array and a key inside it, `[*]`
//!   standing for each element): the later would overwrite the earlier.
//! * VALUES is a list `v1,v2,…` (each a TOML value; a bare word is a string:
//!   `rk4,dopri5`), a linear range `start:stop:count` (both ends included) or a
//!   geometric one `start:stop:count:log`.
//! * The grid is the Cartesian product of the axes, the first axis varying
//!   slowest. Every point is built and validated as a scenario before anything
//!   runs, so a bad value is refused up front with the point and the key; then
//!   every (point, controller) pair runs in parallel and the rows come out in
//!   grid order, the same bytes whatever the thread count.
//! * A run that diverges is a result of the sweep, not a failure of it: its
//!   rows say `diverged` (a state beyond its bound: [`crate::sim::scale`], or not
//!   finite), `stopped` (an adaptive integrator's work bound) or
//!   `not-finite` (a metric), with when, where and why, and no metric.

use crate::analysis::metrics::{ChannelMetrics, Tracked, TrackingMetrics, Unit};
use crate::analysis::step::STEP_KEYS;
use crate::scenario::{clip, clip_quoted, GeneratedError, Scenario, ScenarioError};
use crate::sim::lanes;
use crate::sim::runner::Divergence;
use crate::sim::simulate::{run_controller, Keep};
use rayon::prelude::*;
use std::path::Path;

/// Why the key or the values of a `--set KEY=VALUES` spec cannot be read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// No `=`.
    #[error("expected KEY=VALUES")]
    NoEquals,
    /// A part of the key that is not a name.
    #[error(
        "`{}` is not a key (letters, digits, `_` and `-`, then optional [index] or [*])",
        clip(.0)
    )]
    NotAKey(String),
    /// A `[` not closed, or text after a `]`.
    #[error("`{}`: expected [index] or [*]", clip(.0))]
    ExpectedIndex(String),
    /// Brackets around something other than a number or `*`.
    #[error("`{}`: `{}` is not an index (0, 1, … or *)", clip(.part), clip(.inner))]
    NotAnIndex {
        /// The part of the key.
        part: String,
        /// What stands between the brackets.
        inner: String,
    },
    /// Nothing after `=`.
    #[error("no values")]
    NoValues,
    /// Colons, but not a range.
    #[error("expected v1,v2,…, start:stop:count or start:stop:count:log")]
    NotARange,
    /// An end of a range that is not a finite number.
    #[error("`{}` is not a finite number", clip(.0))]
    NotFinite(String),
    /// A range's count that is not a whole number ≥ 1.
    #[error("count `{}` must be a whole number ≥ 1", clip(.0))]
    BadCount(String),
    /// A range of more than [`MAX_POINTS`] values.
    #[error("count {0} exceeds {MAX_POINTS}")]
    TooManyValues(usize),
    /// A geometric range with an end at or below zero.
    #[error("a geometric range needs start and stop greater than zero")]
    GeometricNotPositive,
    /// An empty element of a list.
    #[error("an empty value in the list")]
    EmptyValue,
    /// An element of a list that is neither TOML nor a bare word.
    #[error("`{}` is not a TOML value", clip(.0))]
    NotToml(String),
}

/// Why a key cannot be set in the scenario file; each names the path walked
/// so far.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum KeyError {
    /// A single value for an array.
    #[error("`{0}` is an array: set its elements, `{0}[0]`, …, or all of them, `{0}[*]`")]
    WholeArray(String),
    /// A key inside something that is not a table.
    #[error("`{0}` is not a table")]
    NotATable(String),
    /// A table or array on the way that the file does not have.
    #[error("`{0}` is not in the file")]
    NotInFile(String),
    /// An index into something that is not an array.
    #[error("`{0}` is not an array")]
    NotAnArray(String),
    /// An index past the end.
    #[error("`{at}` has {len} element(s), no [{index}]")]
    NoElement {
        /// The array.
        at: String,
        /// Its length.
        len: usize,
        /// The index asked for.
        index: usize,
    },
    /// `[*]` over an empty array.
    #[error("`{0}[*]` matches nothing: the array is empty")]
    EmptyArray(String),
}

/// Why a sweep cannot be built, written or drawn.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A `--set` spec that cannot be read.
    #[error("--set `{}`: {why}", clip(.spec))]
    Spec {
        /// The spec as given.
        spec: String,
        /// What is wrong with it.
        why: SpecError,
    },
    /// The scenario file, or the scenario of a point, is not valid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The scenario file is not a TOML table.
    #[error("{name}: {error}")]
    Toml {
        /// The file.
        name: String,
        /// The parser's message.
        error: toml::de::Error,
    },
    /// No `--set`.
    #[error("give at least one --set KEY=VALUES")]
    NoAxes,
    /// Two specs that set a common key.
    #[error(
        "--set `{}` sets `{}`, which --set `{}` sets too",
        clip(.later),
        clip(.key),
        clip(.earlier)
    )]
    Overlap {
        /// The later spec.
        later: String,
        /// The key both set.
        key: String,
        /// The earlier spec.
        earlier: String,
    },
    /// More than [`MAX_POINTS`] points.
    #[error("the grid has more than {MAX_POINTS} points; sweep fewer values")]
    TooManyPoints,
    /// A key that cannot be set in the file.
    #[error("{name}: --set `{}`: {}", clip(.key), clip_quoted(&.error.to_string()))]
    Key {
        /// The file.
        name: String,
        /// The key as written.
        key: String,
        /// Why.
        error: KeyError,
    },
    /// A point's table that cannot be written as TOML.
    #[error("{label}: {error}")]
    Serialise {
        /// The point.
        label: String,
        /// The serialiser's message.
        error: toml::ser::Error,
    },
    /// `--plot` on a sweep with no varying axis.
    #[error("--plot needs an axis with two or more values")]
    NothingToPlot,
    /// `--plot` on a sweep with more than two varying axes.
    #[error("--plot draws one or two axes with several values; this sweep has {0}")]
    TooManyToPlot(usize),
    /// `--plot` with a first varying axis that is not numeric.
    #[error("--plot: the first varying axis, `{key}`, must be numeric (found `{value}`)")]
    NotNumeric {
        /// The axis.
        key: String,
        /// Its first value that is not a number.
        value: String,
    },
    /// The CSV cannot be written.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// The CSV cannot be flushed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// Parts of a sharded sweep that do not merge.
    #[error("{0}")]
    Merge(String),
}

/// The largest grid a sweep accepts (every point's scenario is built before
/// the runs: a larger sweep is better split).
pub const MAX_POINTS: usize = 100_000;

/// One step of a key path.
#[derive(Clone, Debug, PartialEq)]
enum Segment {
    /// A table key.
    Key(String),
    /// One element of an array.
    Index(usize),
    /// Every element of an array (`[*]`).
    Every,
}

/// One axis of the grid: a key and the values it takes.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The key as written (`controller[1].channel[0].k`).
    pub key: String,
    path: Vec<Segment>,
    /// The values, in order.
    pub values: Vec<toml::Value>,
    /// Whether the values are a geometric range (`start:stop:count:log`).
    pub geometric: bool,
}

impl Axis {
    /// Parses `KEY=VALUES` (see the module documentation).
    pub fn parse(spec: &str) -> Result<Axis, SweepError> {
        let fail = |why: SpecError| SweepError::Spec {
            spec: spec.to_string(),
            why,
        };
        let (key, values) = spec
            .split_once('=')
            .ok_or_else(|| fail(SpecError::NoEquals))?;
        let key = key.trim();
        let path = parse_path(key).map_err(fail)?;
        let values = values.trim();
        let geometric = values.ends_with(":log");
        let values = parse_values(values).map_err(fail)?;
        Ok(Axis {
            key: key.to_string(),
            path,
            values,
            geometric,
        })
    }
}

/// Sets `key` (a path as for `--set`, `[*]` for every element) to `value` in
/// the scenario table `doc`, as one point of a sweep would; `name` names the
/// file in errors.
pub fn set_key(
    doc: &mut toml::Value,
    key: &str,
    value: &toml::Value,
    name: &str,
) -> Result<(), SweepError> {
    let path = parse_path(key.trim()).map_err(|why| SweepError::Spec {
        spec: key.to_string(),
        why,
    })?;
    set(doc, &path, value, "").map_err(|error| SweepError::Key {
        name: name.to_string(),
        key: key.to_string(),
        error,
    })
}

/// `name(.name | [index] | [*])*`.
fn parse_path(key: &str) -> Result<Vec<Segment>, SpecError> {
    let mut path = Vec::new();
    for part in key.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        let valid = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
        if name.is_empty() || !name.chars().all(valid) {
            return Err(SpecError::NotAKey(part.to_string()));
        }
        path.push(Segment::Key(name.to_string()));
        while !rest.is_empty() {
            let close = rest
                .find(']')
                .filter(|_| rest.starts_with('['))
                .ok_or_else(|| SpecError::ExpectedIndex(part.to_string()))?;
            let inner = &rest[1..close];
            path.push(if inner == "*" {
                Segment::Every
            } else {
                Segment::Index(inner.parse().map_err(|_| SpecError::NotAnIndex {
                    part: part.to_string(),
                    inner: inner.to_string(),
                })?)
            });
            rest = &rest[close + 1..];
        }
    }
    Ok(path)
}

/// A list, `start:stop:count` or `start:stop:count:log`.
fn parse_values(text: &str) -> Result<Vec<toml::Value>, SpecError> {
    if text.is_empty() {
        return Err(SpecError::NoValues);
    }
    let parts: Vec<&str> = text.split(':').map(str::trim).collect();
    if parts.len() == 1 {
        return text
            .split(',')
            .map(|v| parse_literal(v.trim()))
            .collect::<Result<Vec<_>, _>>();
    }
    let log = match parts.len() {
        3 => false,
        4 if parts[3] == "log" => true,
        _ => return Err(SpecError::NotARange),
    };
    let number = |s: &str| -> Result<f64, SpecError> {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| SpecError::NotFinite(s.to_string()))
    };
    let (start, stop) = (number(parts[0])?, number(parts[1])?);
    let count: usize = parts[2]
        .parse()
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| SpecError::BadCount(parts[2].to_string()))?;
    if count > MAX_POINTS {
        return Err(SpecError::TooManyValues(count));
    }
    if log && !(start > 0.0 && stop > 0.0) {
        return Err(SpecError::GeometricNotPositive);
    }
    Ok((0..count)
        .map(|i| {
            // Both ends exactly; a single value is `start`.
            let v = if i == 0 {
                start
            } else if i + 1 == count {
                stop
            } else {
                let f = i as f64 / (count - 1) as f64;
                let v = if log {
                    // start^(1-f) · stop^f: no overflow of stop/start over
                    // many decades (1e-170 to 1e170 has its middle at 1).
                    start.powf(1.0 - f) * stop.powf(f)
                } else {
                    start + (stop - start) * f
                };
                fifteen_digits(v)
            };
            toml::Value::Float(v)
        })
        .collect())
}

/// `v` rounded to 15 significant digits: an interior point of a range as
/// its label reads (`5:80:5:log` is 5, 10, 20, 40, 80, not
/// 20.000000000000004; `0:1:11` has 0.3). The change is below 5e-15
/// relative, under the rounding of the range's own arithmetic.
fn fifteen_digits(v: f64) -> f64 {
    format!("{v:.14e}").parse().unwrap_or(v)
}

/// A TOML literal (`5`, `2.5`, `true`, `"x"`), or a bare word as a string.
fn parse_literal(text: &str) -> Result<toml::Value, SpecError> {
    if text.is_empty() {
        return Err(SpecError::EmptyValue);
    }
    match toml::from_str::<toml::Table>(&format!("v = {text}")) {
        Ok(mut t) => Ok(t
            .remove("v")
            .unwrap_or(toml::Value::String(text.to_string()))),
        Err(_) if !text.contains(['"', '\'', '[', '{', '=']) => {
            Ok(toml::Value::String(text.to_string()))
        }
        Err(_) => Err(SpecError::NotToml(text.to_string())),
    }
}

/// A key of a scenario file as `--set`, `[tune]` and `[uncertainty]` name
/// it (`controller[1].channel[*].k`), parsed once.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyPath {
    /// The key as written.
    pub key: String,
    path: Vec<Segment>,
}

impl KeyPath {
    /// Parses `name(.name | [index] | [*])*`.
    pub fn parse(key: &str) -> Result<KeyPath, SpecError> {
        Ok(KeyPath {
            key: key.to_string(),
            path: parse_path(key)?,
        })
    }

    /// Sets `value` at this key of `doc` (every element for `[*]`), in the
    /// number type of the value it replaces; the last key may be new.
    pub fn set(&self, doc: &mut toml::Value, value: &toml::Value) -> Result<(), KeyError> {
        set(doc, &self.path, value, "")
    }

    /// Replaces the value at this key of `doc` (each element for `[*]`) by
    /// `f(old)`, `old` being `None` for a new last key.
    pub fn update(
        &self,
        doc: &mut toml::Value,
        f: &mut dyn FnMut(Option<&toml::Value>) -> toml::Value,
    ) -> Result<(), KeyError> {
        set_by(doc, &self.path, f, "")
    }
}

/// A key with no `[*]`: one place in a file.
#[derive(Clone, Debug, PartialEq)]
pub struct ConcreteKey(Vec<Segment>);

impl std::fmt::Display for ConcreteKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&path_text(&self.0))
    }
}

impl KeyPath {
    /// The places this key names in `doc` (each `[*]` for every element).
    pub fn concrete(&self, doc: &toml::Value) -> Vec<ConcreteKey> {
        let mut out = Vec::new();
        concrete(Some(doc), &self.path, Vec::new(), &mut out);
        out.into_iter().map(ConcreteKey).collect()
    }
}

/// A place of a `toml_edit` document on the way down a key.
enum Node<'a> {
    Item(&'a mut toml_edit::Item),
    Value(&'a mut toml_edit::Value),
    Table(&'a mut dyn toml_edit::TableLike),
}

/// Sets the number `v` at `key` of an editable document, keeping its
/// comments and layout (a whole `v` stays an integer where the file has
/// one, as [`KeyPath::set`] does); the last key may be new.
pub fn set_in_document(
    doc: &mut toml_edit::DocumentMut,
    key: &ConcreteKey,
    v: f64,
) -> Result<(), KeyError> {
    let missing = || KeyError::NotInFile(key.to_string());
    let mut node = Node::Table(doc.as_table_mut());
    for (i, seg) in key.0.iter().enumerate() {
        let last = i + 1 == key.0.len();
        node = match (node, seg) {
            (Node::Item(toml_edit::Item::ArrayOfTables(a)), Segment::Index(j)) => {
                a.get_mut(*j).map(|t| Node::Table(t))
            }
            (Node::Item(toml_edit::Item::Value(v)), seg) => descend(Node::Value(v), seg, last)?,
            (Node::Item(item), seg) => match item.as_table_like_mut() {
                Some(t) => descend(Node::Table(t), seg, last)?,
                None => return Err(missing()),
            },
            (n, seg) => descend(n, seg, last)?,
        }
        .ok_or_else(missing)?;
    }
    let number = |old: Option<&toml_edit::Value>| match old {
        Some(toml_edit::Value::Integer(_)) if v.fract() == 0.0 && v.abs() <= 2f64.powi(53) => {
            toml_edit::Value::from(v as i64)
        }
        _ => toml_edit::Value::from(v),
    };
    let place = match node {
        Node::Item(toml_edit::Item::Value(x)) | Node::Value(x) => x,
        Node::Item(item @ toml_edit::Item::None) => {
            *item = toml_edit::Item::Value(number(None));
            return Ok(());
        }
        _ => return Err(missing()),
    };
    let decor = place.decor().clone();
    *place = number(Some(place));
    *place.decor_mut() = decor;
    Ok(())
}

/// One step down from `node` by `seg`; a missing last key is created empty.
fn descend<'a>(node: Node<'a>, seg: &Segment, last: bool) -> Result<Option<Node<'a>>, KeyError> {
    Ok(match (node, seg) {
        (Node::Table(t), Segment::Key(k)) => {
            if last && t.get(k).is_none() {
                t.insert(k, toml_edit::Item::None);
            }
            t.get_mut(k).map(Node::Item)
        }
        (Node::Value(toml_edit::Value::InlineTable(t)), Segment::Key(k)) => {
            if last && t.get(k).is_none() {
                t.insert(k, toml_edit::Value::from(0.0));
            }
            t.get_mut(k).map(Node::Value)
        }
        (Node::Value(toml_edit::Value::Array(a)), Segment::Index(j)) => {
            a.get_mut(*j).map(Node::Value)
        }
        _ => None,
    })
}

/// Sets `value` at `path` in `v` (every element for `[*]`); `at` names the
/// path walked so far, for errors.
fn set(
    v: &mut toml::Value,
    path: &[Segment],
    value: &toml::Value,
    at: &str,
) -> Result<(), KeyError> {
    set_by(
        v,
        path,
        &mut |old| old.map_or_else(|| value.clone(), |old| like(value, old)),
        at,
    )
}

/// Replaces the value at `path` in `v` by `f(old)` (every element for
/// `[*]`; `old` is `None` for a new last key); `at` names the path walked so
/// far, for errors.
fn set_by(
    v: &mut toml::Value,
    path: &[Segment],
    f: &mut dyn FnMut(Option<&toml::Value>) -> toml::Value,
    at: &str,
) -> Result<(), KeyError> {
    let Some((first, rest)) = path.split_first() else {
        let new = f(Some(v));
        if v.is_array() && !new.is_array() {
            return Err(KeyError::WholeArray(at.to_string()));
        }
        *v = new;
        return Ok(());
    };
    match first {
        Segment::Key(k) => {
            let toml::Value::Table(t) = v else {
                return Err(KeyError::NotATable(at.to_string()));
            };
            let here = if at.is_empty() {
                k.clone()
            } else {
                format!("{at}.{k}")
            };
            match t.get_mut(k.as_str()) {
                Some(child) => set_by(child, rest, f, &here),
                None if rest.is_empty() => {
                    t.insert(k.clone(), f(None));
                    Ok(())
                }
                None => Err(KeyError::NotInFile(here)),
            }
        }
        Segment::Index(i) => {
            let toml::Value::Array(a) = v else {
                return Err(KeyError::NotAnArray(at.to_string()));
            };
            let len = a.len();
            let child = a.get_mut(*i).ok_or_else(|| KeyError::NoElement {
                at: at.to_string(),
                len,
                index: *i,
            })?;
            set_by(child, rest, f, &format!("{at}[{i}]"))
        }
        Segment::Every => {
            let toml::Value::Array(a) = v else {
                return Err(KeyError::NotAnArray(at.to_string()));
            };
            if a.is_empty() {
                return Err(KeyError::EmptyArray(at.to_string()));
            }
            for (i, child) in a.iter_mut().enumerate() {
                set_by(child, rest, f, &format!("{at}[{i}]"))?;
            }
            Ok(())
        }
    }
}

/// The concrete keys `path` names in `v`: each `[*]` stands for every index
/// of the array there. Where the file has no such table or array the rest of
/// the path is kept as written (setting it fails later, with its own message).
fn concrete(
    v: Option<&toml::Value>,
    path: &[Segment],
    at: Vec<Segment>,
    out: &mut Vec<Vec<Segment>>,
) {
    let Some((first, rest)) = path.split_first() else {
        out.push(at);
        return;
    };
    let step = |s: Segment| {
        let mut at = at.clone();
        at.push(s);
        at
    };
    match first {
        Segment::Key(k) => {
            let child = v.and_then(|v| v.as_table()).and_then(|t| t.get(k.as_str()));
            concrete(child, rest, step(first.clone()), out);
        }
        Segment::Index(i) => {
            let child = v.and_then(|v| v.as_array()).and_then(|a| a.get(*i));
            concrete(child, rest, step(first.clone()), out);
        }
        Segment::Every => match v.and_then(|v| v.as_array()) {
            Some(a) if !a.is_empty() => {
                for (i, child) in a.iter().enumerate() {
                    concrete(Some(child), rest, step(Segment::Index(i)), out);
                }
            }
            _ => concrete(None, rest, step(Segment::Every), out),
        },
    }
}

/// A key path as errors name it (`controller[0].channel[0].k`).
fn path_text(path: &[Segment]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Segment::Key(k) if s.is_empty() => s.push_str(k),
            Segment::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Segment::Index(i) => s.push_str(&format!("[{i}]")),
            Segment::Every => s.push_str("[*]"),
        }
    }
    s
}

/// Refuses two axes that set a common key of `base` (the same key, or a
/// table or array and a key inside it): the later would overwrite the earlier
/// at every point and the rows would be labelled with values that never ran.
fn overlap(base: &toml::Value, axes: &[Axis], specs: &[String]) -> Result<(), SweepError> {
    let keys: Vec<Vec<Vec<Segment>>> = axes
        .iter()
        .map(|a| {
            let mut out = Vec::new();
            concrete(Some(base), &a.path, Vec::new(), &mut out);
            out
        })
        .collect();
    for (j, later) in keys.iter().enumerate() {
        for (i, earlier) in keys[..j].iter().enumerate() {
            for a in earlier {
                for b in later {
                    let n = a.len().min(b.len());
                    if a[..n] == b[..n] {
                        // The deeper key: the one both set.
                        let key = if a.len() > b.len() { a } else { b };
                        return Err(SweepError::Overlap {
                            later: specs[j].clone(),
                            key: path_text(key),
                            earlier: specs[i].clone(),
                        });
                    }
                }
            }
        }
    }
    Ok(())
}

/// `new` in the number type of the value it replaces: `3` for a float key is
/// `3.0`, and a whole `2048.0` from a range for an integer key is `2048`.
fn like(new: &toml::Value, old: &toml::Value) -> toml::Value {
    match (old, new) {
        (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(*i as f64),
        (toml::Value::Integer(_), toml::Value::Float(f))
            if f.fract() == 0.0 && f.abs() <= 2f64.powi(53) =>
        {
            toml::Value::Integer(*f as i64)
        }
        _ => new.clone(),
    }
}

/// A value as it appears in the CSV and in messages.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f}"),
        other => other.to_string(),
    }
}

/// A validated grid: the axes and the scenario of every point.
#[derive(Debug)]
pub struct Grid {
    /// The axes, first varying slowest.
    pub axes: Vec<Axis>,
    /// The scenario of each point, in grid order.
    pub scenarios: Vec<Scenario>,
}

impl Grid {
    /// Reads `file`, parses the `--set` specs and builds and validates the
    /// scenario of every point. Errors are one line naming the file, the spec
    /// or the point and key.
    pub fn new(file: &Path, specs: &[String]) -> Result<Grid, SweepError> {
        let text = crate::scenario::read_input(file)?;
        Self::from_text(&text, &file.display().to_string(), specs)
    }

    /// [`Self::new`] for scenario text `text`, named `name` in errors.
    pub fn from_text(text: &str, name: &str, specs: &[String]) -> Result<Grid, SweepError> {
        // The file itself first, with its own line and key on error.
        let name = name.to_string();
        Scenario::from_toml(text, &name)?;
        let base: toml::Value = toml::from_str::<toml::Table>(text)
            .map(toml::Value::Table)
            .map_err(|error| SweepError::Toml {
                name: name.clone(),
                error,
            })?;
        if specs.is_empty() {
            return Err(SweepError::NoAxes);
        }
        let axes = specs
            .iter()
            .map(|s| Axis::parse(s))
            .collect::<Result<Vec<_>, _>>()?;
        overlap(&base, &axes, specs)?;
        let points = axes.iter().try_fold(1usize, |n, a| {
            n.checked_mul(a.values.len()).filter(|&n| n <= MAX_POINTS)
        });
        let points = points.ok_or(SweepError::TooManyPoints)?;
        let mut scenarios = Vec::with_capacity(points);
        for i in 0..points {
            let values = Self::values_of(&axes, i);
            let label = || {
                let set: Vec<String> = axes
                    .iter()
                    .zip(&values)
                    .map(|(a, v)| format!("{} = {}", clip(&a.key), clip(&value_text(v))))
                    .collect();
                format!("{name} (sweep point {i}: {})", set.join(", "))
            };
            let mut doc = base.clone();
            for (a, v) in axes.iter().zip(&values) {
                set(&mut doc, &a.path, v, "").map_err(|error| SweepError::Key {
                    name: name.clone(),
                    key: a.key.clone(),
                    error,
                })?;
            }
            scenarios.push(Self::point_scenario(&doc, label)?);
        }
        Ok(Grid { axes, scenarios })
    }

    /// The scenario of a point's document ([`Scenario::from_generated`]: read
    /// from the document, not written out and parsed back, which took most of
    /// a sweep's setup), its errors named by the point's `label`.
    fn point_scenario(
        doc: &toml::Value,
        label: impl Fn() -> String,
    ) -> Result<Scenario, SweepError> {
        Scenario::from_generated(doc, &label).map_err(|e| match e {
            GeneratedError::Serialise(error) => SweepError::Serialise {
                label: label(),
                error,
            },
            GeneratedError::Scenario(e) => e.into(),
        })
    }

    /// The value of each axis at point `i` (first axis slowest).
    fn values_of(axes: &[Axis], mut i: usize) -> Vec<toml::Value> {
        let mut out = vec![toml::Value::Boolean(false); axes.len()];
        for (k, a) in axes.iter().enumerate().rev() {
            out[k] = a.values[i % a.values.len()].clone();
            i /= a.values.len();
        }
        out
    }

    /// The value of each axis at point `i`.
    pub fn point(&self, i: usize) -> Vec<toml::Value> {
        Self::values_of(&self.axes, i)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.scenarios.len()
    }

    /// Whether the grid has no point (never, once built).
    pub fn is_empty(&self) -> bool {
        self.scenarios.is_empty()
    }
}

/// The metrics of one run, per channel.
#[derive(Clone, Debug)]
pub enum Metrics {
    /// Tracking-error metrics only (the default).
    Tracking(Vec<TrackingMetrics>),
    /// Every metric (`--full`).
    Full(Vec<ChannelMetrics>),
}

/// One controller at one point.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Grid point.
    pub point: usize,
    /// Controller name.
    pub controller: String,
    /// Its metrics, or where it diverged.
    pub result: Result<Metrics, Divergence>,
}

/// Runs every controller at every point, in parallel; `done` is called after
/// each run (for a progress bar). The outcomes are in grid order, then the
/// scenario's controller order.
pub fn run(grid: &Grid, full: bool, done: impl Fn() + Sync) -> Vec<Outcome> {
    run_points(grid, full, 0..grid.len(), done)
}

/// Runs per chunk of work of a tracking-only sweep: enough to fill the
/// lanes, few enough to keep both threads busy to the end.
const CHUNK: usize = 64;

/// [`run`] for the points in `points` only (a shard of the grid:
/// [`crate::studies::shard::Shard::range`]).
///
/// With the tracking-error metrics only, the runs go in chunks of 64 to
/// the threads, and in a chunk the runs the lanes support run
/// four at a time ([`lanes::run_tracking`], within 1e-12 of the scalar
/// runs), the others one by one. A run's metrics do not depend on its
/// chunk, so neither on the shard nor on the threads.
pub fn run_points(
    grid: &Grid,
    full: bool,
    points: std::ops::Range<usize>,
    done: impl Fn() + Sync,
) -> Vec<Outcome> {
    let pairs: Vec<(usize, usize)> = points
        .flat_map(|p| (0..grid.scenarios[p].controllers.len()).map(move |c| (p, c)))
        .collect();
    let outcome = |(p, c): (usize, usize), result| Outcome {
        point: p,
        controller: grid.scenarios[p].controllers[c].name.clone(),
        result,
    };
    if full {
        return pairs
            .into_par_iter()
            .map(|(p, c)| {
                let run = run_controller(&grid.scenarios[p], c, Keep::MetricsOnly);
                done();
                outcome((p, c), run.map(|r| Metrics::Full(r.metrics)))
            })
            .collect();
    }
    pairs
        .par_chunks(CHUNK)
        .flat_map_iter(|chunk| {
            let runs: Vec<(&Scenario, usize)> = chunk
                .iter()
                .map(|&(p, c)| (&grid.scenarios[p], c))
                .collect();
            let results = lanes::run_tracking(&runs);
            let outcomes: Vec<Outcome> = chunk
                .iter()
                .zip(results)
                .map(|(&pc, run)| {
                    done();
                    outcome(pc, run.map(|r| Metrics::Tracking(r.metrics)))
                })
                .collect();
            outcomes
        })
        .collect()
}

/// The tracking-error metric columns (the `_deg` ones empty for a linear
/// channel; the errors in the channel's `unit`; the step metrics of
/// [`crate::analysis::step`], empty where undefined, with the reason), then the ones
/// `--full` adds.
fn tracking_columns() -> Vec<&'static str> {
    let mut v = vec![
        "mean_abs_error_deg",
        "rms_error_deg",
        "max_abs_error_deg",
        "iae",
        "itae",
        "samples",
        "unit",
        "mean_abs_error",
        "rms_error",
        "max_abs_error",
    ];
    v.extend(STEP_KEYS);
    v
}
const FULL_COLUMNS: [&str; 5] = [
    "control_tv",
    "control_energy",
    "max_abs_control",
    "x3_rms_estimation_error",
    "stability_margin",
];

/// A number as CSV text: Rust's shortest round trip; empty when undefined.
fn text(v: Option<f64>) -> String {
    v.filter(|v| !v.is_nan())
        .map_or(String::new(), |v| v.to_string())
}

/// The [`tracking_columns`] of one channel.
fn tracking_row(c: &TrackingMetrics) -> Vec<String> {
    let deg = |v: f64| text(c.unit.is_angle().then_some(v));
    let mut row: Vec<String> = c.errors_deg().into_iter().map(deg).collect();
    row.extend([
        text(Some(c.iae)),
        text(Some(c.itae)),
        c.samples.to_string(),
        c.unit.as_str().to_string(),
    ]);
    row.extend(c.errors().map(|v| text(Some(v))));
    row.extend(c.step.numbers().map(text));
    row.push(c.step.note.map_or(String::new(), |n| n.to_string()));
    row
}

impl Metrics {
    /// Per channel: its name and the values of its columns, as text.
    fn rows(&self) -> Vec<(String, Vec<String>)> {
        match self {
            Metrics::Tracking(m) => m
                .iter()
                .map(|c| (c.channel.clone(), tracking_row(c.tracked())))
                .collect(),
            Metrics::Full(m) => m
                .iter()
                .map(|c| {
                    let mut v = tracking_row(c.tracked());
                    let more = [
                        c.control_tv,
                        c.control_energy,
                        c.max_abs_control,
                        c.x3_rms_estimation_error,
                    ];
                    v.extend(more.into_iter().map(|x| text(Some(x))));
                    v.push(text(c.stability_margin));
                    (c.channel.clone(), v)
                })
                .collect(),
        }
    }

    /// Mean |e| in the display unit (degrees for an angle channel, else the
    /// channel's unit), the mean over the channels; and that unit.
    fn mean_abs_error(&self) -> (f64, &'static str) {
        let v: Vec<(f64, Unit)> = match self {
            Metrics::Tracking(m) => m.iter().map(|c| (c.mean_abs_error, c.unit)).collect(),
            Metrics::Full(m) => m.iter().map(|c| (c.mean_abs_error, c.unit)).collect(),
        };
        let unit = v.first().map_or(Unit::Rad, |c| c.1);
        let sum: f64 = v.iter().map(|(e, u)| u.to_display(*e)).sum();
        (sum / v.len() as f64, unit.display())
    }
}

/// Writes one row per point, controller and channel:
/// `point, <axis keys…>, controller, channel, status, <metrics…>, detail`.
/// A run without a result has the status of its [`crate::sim::runner::Cause`]
/// (`diverged`, `stopped`, `not-finite`), empty metrics and the message in
/// `detail`.
pub fn write_csv<W: std::io::Write>(
    w: W,
    grid: &Grid,
    outcomes: &[Outcome],
    full: bool,
) -> Result<(), SweepError> {
    let mut out = csv::Writer::from_writer(w);
    let mut metrics = tracking_columns();
    if full {
        metrics.extend(FULL_COLUMNS);
    }
    let mut header: Vec<&str> = vec!["point"];
    header.extend(grid.axes.iter().map(|a| a.key.as_str()));
    header.extend(["controller", "channel", "status"]);
    header.extend(&metrics);
    header.push("detail");
    out.write_record(&header)?;
    for o in outcomes {
        let s = &grid.scenarios[o.point];
        let mut lead: Vec<String> = vec![o.point.to_string()];
        lead.extend(grid.point(o.point).iter().map(value_text));
        lead.push(o.controller.clone());
        let rows: Vec<(String, &str, Vec<String>, String)> = match &o.result {
            Ok(m) => m
                .rows()
                .into_iter()
                .map(|(channel, v)| (channel, "ok", v, String::new()))
                .collect(),
            Err(d) => (0..s.plant.channels())
                .map(|ch| {
                    (
                        s.plant.channel_name(ch),
                        d.cause.status(),
                        vec![String::new(); metrics.len()],
                        d.to_string(),
                    )
                })
                .collect(),
        };
        for (channel, status, values, detail) in rows {
            let mut rec = lead.clone();
            rec.push(channel);
            rec.push(status.to_string());
            rec.extend(values);
            rec.push(detail);
            out.write_record(&rec)?;
        }
    }
    Ok(out.flush()?)
}

/// Merges the CSVs of a sharded sweep (`(name, bytes)` of each part, written
/// by `sweep --shard`) into the CSV of the unsharded sweep: the same header,
/// the rows in point order. Refused: differing headers, a point in two
/// parts, and points missing between 0 and the last.
pub fn merge_csv(parts: &[(String, Vec<u8>)]) -> Result<Vec<u8>, SweepError> {
    let fail = |m: String| SweepError::Merge(m);
    let mut header: Option<(String, csv::StringRecord)> = None;
    let mut rows: Vec<(usize, usize, csv::StringRecord)> = Vec::new();
    let mut owner: std::collections::BTreeMap<usize, &str> = Default::default();
    for (k, (name, bytes)) in parts.iter().enumerate() {
        let mut r = csv::Reader::from_reader(bytes.as_slice());
        let h = r.headers()?.clone();
        match &header {
            Some((first, h0)) if h0 != &h => {
                return Err(fail(format!("{name}: its columns differ from {first}'s")))
            }
            Some(_) => {}
            None => header = Some((name.clone(), h)),
        }
        for rec in r.records() {
            let rec = rec?;
            let point: usize = rec
                .get(0)
                .and_then(|p| p.parse().ok())
                .ok_or_else(|| fail(format!("{name}: a row without a point")))?;
            match owner.get(&point) {
                Some(other) if *other != name.as_str() => {
                    return Err(fail(format!("{name} and {other} both hold point {point}")))
                }
                _ => {
                    owner.insert(point, name);
                }
            }
            rows.push((point, k, rec));
        }
    }
    if let Some(missing) = (0..owner.len()).find(|p| !owner.contains_key(p)) {
        return Err(fail(format!("no part holds point {missing}")));
    }
    rows.sort_by_key(|(p, k, _)| (*p, *k));
    let mut w = csv::Writer::from_writer(Vec::new());
    if let Some((_, h)) = header {
        w.write_record(&h)?;
    }
    for (_, _, rec) in rows {
        w.write_record(&rec)?;
    }
    w.into_inner().map_err(|e| SweepError::Io(e.into_error()))
}

/// Per controller: the point with the smallest mean |e| (averaged over the
/// channels) among the runs with a result, and how many runs have none, by
/// status ([`crate::sim::runner::Cause::status`]). One line each.
pub fn summary(grid: &Grid, outcomes: &[Outcome]) -> String {
    let mut names: Vec<&str> = Vec::new();
    for o in outcomes {
        if !names.contains(&o.controller.as_str()) {
            names.push(&o.controller);
        }
    }
    let mut text = String::new();
    for name in names {
        let mine: Vec<&Outcome> = outcomes.iter().filter(|o| o.controller == name).collect();
        let failed = failures(&mine);
        let mean = |o: &Outcome| o.result.as_ref().ok().map(Metrics::mean_abs_error);
        // The first of equal bests, in grid order.
        let best = mine
            .iter()
            .filter_map(|o| mean(o).map(|(m, unit)| (m, o.point, unit)))
            .fold(None, |b: Option<(f64, usize, &str)>, x| match b {
                Some(b) if b.0 <= x.0 => Some(b),
                _ => Some(x),
            });
        let runs = mine.len();
        match best {
            Some((m, p, unit)) => {
                let at: Vec<String> = grid
                    .axes
                    .iter()
                    .zip(grid.point(p))
                    .map(|(a, v)| format!("{} = {}", a.key, value_text(&v)))
                    .collect();
                text += &format!(
                    "{name}: best mean |e| {m:.6} {unit} at point {p} ({}); {}\n",
                    at.join(", "),
                    if failed.is_empty() {
                        format!("all {runs} runs ok")
                    } else {
                        format!("of {runs} runs, {failed}")
                    }
                );
            }
            None => text += &format!("{name}: no result in {runs} runs: {failed}\n"),
        }
    }
    text
}

/// How many of `runs` have no result, by status: `2 diverged, 1 stopped by
/// an integrator's work bound, 1 not finite` (only the statuses that occur;
/// empty when every run has a result).
fn failures(runs: &[&Outcome]) -> String {
    [
        ("diverged", "diverged"),
        ("stopped", "stopped by an integrator's work bound"),
        ("not-finite", "not finite"),
    ]
    .iter()
    .filter_map(|&(status, words)| {
        let n = runs
            .iter()
            .filter(|o| matches!(&o.result, Err(d) if d.cause.status() == status))
            .count();
        (n > 0).then(|| format!("{n} {words}"))
    })
    .collect::<Vec<_>>()
    .join(", ")
}

/// The axes a sweep's figure draws: x, the first axis with two or more
/// values (numeric), and the series, the second such axis if any. Refused
/// for a sweep with no varying axis or more than two.
pub fn plot_axes(grid: &Grid) -> Result<(usize, Option<usize>), SweepError> {
    let varying: Vec<usize> = (0..grid.axes.len())
        .filter(|&a| grid.axes[a].values.len() > 1)
        .collect();
    let (x, series) = match varying[..] {
        [] => return Err(SweepError::NothingToPlot),
        [x] => (x, None),
        [x, s] => (x, Some(s)),
        _ => return Err(SweepError::TooManyToPlot(varying.len())),
    };
    let axis = &grid.axes[x];
    if let Some(v) = axis.values.iter().find(|v| number(v).is_none()) {
        return Err(SweepError::NotNumeric {
            key: axis.key.clone(),
            value: value_text(v),
        });
    }
    Ok((x, series))
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Colours of the series of a sweep's figure (one per value of the series axis).
pub(crate) const PALETTE: [plotters::style::RGBColor; 8] = [
    plotters::style::RGBColor(31, 119, 180),
    plotters::style::RGBColor(217, 95, 2),
    plotters::style::RGBColor(27, 158, 119),
    plotters::style::RGBColor(117, 112, 179),
    plotters::style::RGBColor(231, 41, 138),
    plotters::style::RGBColor(102, 166, 30),
    plotters::style::RGBColor(166, 118, 29),
    plotters::style::RGBColor(80, 80, 80),
];

/// The sweep's figure: one panel per controller, mean |e| (the mean over the
/// channels, as in [`summary`]) against the x axis of [`plot_axes`], one line
/// per value of the series axis; runs that diverged are left out (the CSV says
/// where).
pub fn figure(
    grid: &Grid,
    outcomes: &[Outcome],
    name: &str,
    title: &str,
) -> Result<crate::render::plot::Figure, SweepError> {
    use crate::render::plot::{Figure, LineKind, Panel, Series};
    let (x, series) = plot_axes(grid)?;
    let mut controllers: Vec<&str> = Vec::new();
    for o in outcomes {
        if !controllers.contains(&o.controller.as_str()) {
            controllers.push(&o.controller);
        }
    }
    let groups: Vec<Option<&toml::Value>> = match series {
        Some(s) => grid.axes[s].values.iter().map(Some).collect(),
        None => vec![None],
    };
    let mut panels = Vec::new();
    // The unit of mean |e|, from the runs that did not diverge.
    let mut unit = "deg";
    for c in &controllers {
        let mut lines = Vec::new();
        for (g, group) in groups.iter().enumerate() {
            let points: Vec<(f64, f64)> = outcomes
                .iter()
                .filter(|o| o.controller == *c)
                .filter_map(|o| {
                    let values = grid.point(o.point);
                    if let (Some(s), Some(v)) = (series, group) {
                        if &values[s] != *v {
                            return None;
                        }
                    }
                    let (m, u) = o.result.as_ref().ok()?.mean_abs_error();
                    unit = u;
                    Some((number(&values[x])?, m))
                })
                .collect();
            let color = PALETTE[g % PALETTE.len()];
            let label = match (series, group) {
                (Some(s), Some(v)) => format!("{} = {}", grid.axes[s].key, value_text(v)),
                _ => "mean |e|".to_string(),
            };
            lines.push(Series::line(label, color, points.clone()));
            lines.push(Series {
                label: None,
                kind: LineKind::Markers,
                width: 7,
                ..Series::line("", color, points)
            });
        }
        let mut panel = Panel::lines(
            c.to_string(),
            grid.axes[x].key.clone(),
            format!("mean |e| ({unit})"),
            lines,
        );
        if grid.axes[x].geometric {
            panel = panel.log_x();
        }
        panels.push(panel);
    }
    let columns = panels.len().min(2);
    Ok(Figure::grid(name, title, panels, columns))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_points_in_order_into_near_equal_blocks() {
        use crate::studies::shard::Shard;
        for points in 0..40 {
            for count in 1..12 {
                let blocks: Vec<_> = (0..count)
                    .map(|index| Shard { index, count }.range(points))
                    .collect();
                let all: Vec<usize> = blocks.iter().flat_map(|b| b.clone()).collect();
                assert_eq!(all, (0..points).collect::<Vec<_>>(), "{points} in {count}");
                let (lo, hi) = (points / count, points.div_ceil(count));
                assert!(blocks.iter().all(|b| b.len() == lo || b.len() == hi));
            }
        }
        assert_eq!(Shard { index: 1, count: 5 }.range(12), 2..4);
    }

    #[test]
    fn set_key_sets_every_element_and_refuses_a_missing_table() {
        let mut doc: toml::Value = toml::from_str("[[c]]\nk = 1.0\n[[c]]\nk = 2.0\n").unwrap();
        set_key(&mut doc, "c[*].k", &toml::Value::Integer(3), "f").unwrap();
        let ks: Vec<_> = doc["c"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["k"].clone())
            .collect();
        assert_eq!(ks, vec![toml::Value::Float(3.0); 2]);
        let e = set_key(&mut doc, "d[0].k", &toml::Value::Integer(3), "f").unwrap_err();
        assert_eq!(e.to_string(), "f: --set `d[0].k`: `d` is not in the file");
    }

    #[test]
    fn paths_parse_with_indices_and_wildcards() {
        assert_eq!(
            parse_path("controller[1].channel[*].k").unwrap(),
            vec![
                Segment::Key("controller".into()),
                Segment::Index(1),
                Segment::Key("channel".into()),
                Segment::Every,
                Segment::Key("k".into()),
            ]
        );
        for bad in ["", "a..b", "a[", "a[x]", "a]", "a b", "a[1]x"] {
            assert!(parse_path(bad).is_err(), "{bad:?} should be refused");
        }
    }

    #[test]
    fn ranges_include_both_ends_and_lists_keep_types() {
        let v = parse_values("1:2:5").unwrap();
        let f: Vec<f64> = v.iter().map(|v| v.as_float().unwrap()).collect();
        assert_eq!(f, [1.0, 1.25, 1.5, 1.75, 2.0]);
        let g: Vec<f64> = parse_values("1:1000:4:log")
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect();
        assert_eq!(g[0], 1.0);
        assert_eq!(g[3], 1000.0);
        approx::assert_relative_eq!(g[1], 10.0, max_relative = 1e-14);
        approx::assert_relative_eq!(g[2], 100.0, max_relative = 1e-14);
        assert_eq!(parse_values("7:9:1").unwrap(), [toml::Value::Float(7.0)]);
        // Interior points read as their labels.
        let floats = |spec: &str| -> Vec<f64> {
            parse_values(spec)
                .unwrap()
                .iter()
                .map(|v| v.as_float().unwrap())
                .collect()
        };
        assert_eq!(floats("5:80:5:log"), [5.0, 10.0, 20.0, 40.0, 80.0]);
        assert_eq!(floats("0:1:11")[3], 0.3);
        assert_eq!(floats("0:1:11")[7], 0.7);
        // Over many decades the ratio stop/start overflows; the range does not.
        let wide: Vec<f64> = parse_values("1e-170:1e170:3:log")
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect();
        assert_eq!(wide[0], 1e-170);
        assert_eq!(wide[2], 1e170);
        assert!((wide[1] - 1.0).abs() <= f64::EPSILON, "{}", wide[1]);
        let wide: Vec<f64> = parse_values("1e-300:1e300:7:log")
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect();
        for (k, v) in wide.iter().enumerate() {
            let want = 10f64.powi(100 * k as i32 - 300);
            approx::assert_relative_eq!(*v, want, max_relative = 1e-13);
        }
        assert_eq!(
            parse_values("3, 2.5, rk4, \"a b\", true").unwrap(),
            [
                toml::Value::Integer(3),
                toml::Value::Float(2.5),
                toml::Value::String("rk4".into()),
                toml::Value::String("a b".into()),
                toml::Value::Boolean(true),
            ]
        );
        for bad in [
            "",
            "1:2",
            "1:2:0",
            "1:2:x",
            "0:1:3:log",
            "1:2:3:lin",
            "1,,2",
            "nan:1:2",
        ] {
            assert!(parse_values(bad).is_err(), "{bad:?} should be refused");
        }
    }

    #[test]
    fn set_reaches_every_element_and_refuses_missing_tables() {
        let mut v: toml::Value = toml::from_str::<toml::Table>(
            "[[c]]\n[[c.ch]]\nk = 1\n[[c.ch]]\nk = 2\n[[c]]\n[[c.ch]]\nk = 3\n",
        )
        .map(toml::Value::Table)
        .unwrap();
        let path = parse_path("c[*].ch[*].k").unwrap();
        set(&mut v, &path, &toml::Value::Integer(9), "").unwrap();
        let ks: Vec<i64> = v["c"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|c| c["ch"].as_array().unwrap().iter())
            .map(|ch| ch["k"].as_integer().unwrap())
            .collect();
        assert_eq!(ks, [9, 9, 9]);
        // A new last key is added; a missing table on the way is an error.
        let mut set_one = |path: &str| {
            set(
                &mut v,
                &parse_path(path).unwrap(),
                &toml::Value::Integer(1),
                "",
            )
        };
        set_one("c[1].new").unwrap();
        let e_d = set_one("d.k");
        let e_c5 = set_one("c[5].k");
        let e_ch = set_one("c[0].ch");
        assert_eq!(v["c"][1]["new"].as_integer(), Some(1));
        assert_eq!(e_d.unwrap_err().to_string(), "`d` is not in the file");
        assert_eq!(
            e_c5.unwrap_err().to_string(),
            "`c` has 2 element(s), no [5]"
        );
        assert_eq!(
            e_ch.unwrap_err().to_string(),
            "`c[0].ch` is an array: set its elements, `c[0].ch[0]`, …, or all of them, `c[0].ch[*]`"
        );
    }

    #[test]
    fn no_spec_panics() {
        // Every string of up to five characters over the spec's alphabet: each
        // is parsed or refused with a message, none panics.
        let alphabet: Vec<char> = "a[]*.=:,1-\"log é".chars().collect();
        let mut specs = vec![String::new()];
        for _ in 0..5 {
            specs = specs
                .iter()
                .flat_map(|s| alphabet.iter().map(move |c| format!("{s}{c}")))
                .collect();
            for spec in &specs {
                if let Err(e) = Axis::parse(spec) {
                    assert!(e.to_string().starts_with("--set `"), "{spec:?}: {e}");
                }
            }
        }
    }

    #[test]
    fn points_run_first_axis_slowest() {
        let axes = vec![
            Axis::parse("a=1,2").unwrap(),
            Axis::parse("b=10,20,30").unwrap(),
        ];
        let pts: Vec<(i64, i64)> = (0..6)
            .map(|i| {
                let v = Grid::values_of(&axes, i);
                (v[0].as_integer().unwrap(), v[1].as_integer().unwrap())
            })
            .collect();
        assert_eq!(pts, [(1, 10), (1, 20), (1, 30), (2, 10), (2, 20), (2, 30)]);
    }

    #[test]
    fn the_summary_counts_each_status_apart() {
        use crate::sim::runner::{Cause, Divergence};
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper/case1.toml");
        let specs = [
            "simulation.integrator=dopri5".to_string(),
            "plant.input_gain=1,1,1,1".to_string(),
        ];
        let grid = Grid::new(&file, &specs).unwrap();
        let mut outcomes = run(&grid, false, || {});
        let fail = |cause: Cause| {
            Err(Divergence {
                cause,
                time: 1.0,
                controller: String::new(),
                channel: String::new(),
                state: "position".to_string(),
                value: 1e9,
                bound: 1e3,
                basis: "test".into(),
            })
        };
        // Outcomes alternate between the two controllers, point by point.
        outcomes[2].result = fail(Cause::Bound);
        outcomes[4].result = fail(Cause::StepBudget);
        outcomes[6].result = fail(Cause::NonFiniteResult);
        outcomes[1].result = fail(Cause::NonFinite);
        outcomes[3].result = fail(Cause::Bound);
        outcomes[5].result = fail(Cause::StepTooSmall);
        outcomes[7].result = fail(Cause::NonFiniteResult);
        let text = summary(&grid, &outcomes);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2, "{text}");
        assert!(
            lines[0].starts_with("ESO-based SMC: best mean |e| ")
                && lines[0].contains(" at point 0 (")
                && lines[0].ends_with(
                    "; of 4 runs, 1 diverged, 1 stopped by an integrator's work bound, 1 not finite"
                ),
            "{text}"
        );
        assert_eq!(
            lines[1],
            "ESO-based PIDSMC: no result in 4 runs: 2 diverged, \
             1 stopped by an integrator's work bound, 1 not finite"
        );
        let text = summary(&grid, &run(&grid, false, || {}));
        assert!(
            text.lines().all(|l| l.ends_with("; all 4 runs ok")),
            "{text}"
        );
    }
}
