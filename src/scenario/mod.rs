//! Scenario files (TOML): the plant, initial state, references, disturbances,
//! timing and the controllers to compare.
//!
//! Parsing is strict. Unknown keys, missing keys, wrong types, non-finite numbers
//! (`nan`, `inf`), integers that an `f64` cannot hold exactly (beyond ±2⁵³: such
//! a value is refused, never rounded), arrays of the wrong length, and
//! out-of-range values are refused with a [`ScenarioError`] naming the file, the
//! line and the full dotted key (`controller[1].channel[0].k`), on one line. The
//! format is documented in the README.
//!
//! # Units
//!
//! Keys carry their unit as a suffix where it has one: `_s` seconds, `_rad_s`
//! rad/s, `_rad` rad, `_kg` kilograms, `_m` metres, `_kg_m2` kg·m², `_m_s2` m/s².
//! The other keys:
//!
//! | key | unit |
//! | --- | --- |
//! | `initial.position`, reference `value`/`before`/`after`/`offset`/`amplitude`/`from`/`to` | rad (the channel's position) |
//! | `initial.velocity`, reference `slope` | rad/s |
//! | disturbance values, second-order plant | rad/s² (added to `x2'`) |
//! | disturbance values, two-link arm | N·m (added to the joint torque) |
//! | `plant.input_gain` (`b`), `controller.channel.b0` | (rad/s²) per unit of `u` |
//! | `plant.dynamics.gain` (`f = gain·x2·cos x1`), `velocity_gain` | 1/s |
//! | `plant.dynamics.position_gain` | 1/s² |
//! | `plant.viscous_friction` | N·m·s/rad |
//! | `controller.channel.observer_bandwidth` (`a`) | rad/s |
//! | `controller.channel.l` (`l1, l2, l3`) | `l1`: rad/s, `l2`: rad/s², `l3`: rad/s³ (for `eps_o` in rad) |
//! | `controller.channel.eps_o` (observer boundary layer) | rad |
//! | `controller.channel.k` (switching gain `K`) | rad/s² |
//! | `controller.channel.eps_c` (reaching-law boundary layer on `ŝ`) | rad/s |
//! | `controller.channel.c1`, `c2` | 1/s, 1/s² |
//! | `simulation.divergence_bound` | the states' own units (default: each state's own, from the scenario's scale: [`crate::sim::scale`]) |
//!
//! "rad" above is the channel's unit: `plant.unit = "m"` declares a
//! second-order channel a linear axis (positions in m, velocities in m/s, and
//! so on); its errors are then reported in m, not degrees. The two-link arm's
//! joints are rad.

use crate::analysis::metrics::Unit;
use crate::model::controller::{ChannelLaw, ControllerKind, Discretisation};
use crate::model::effects::{Effects, MAX_DELAY_SAMPLES};
use crate::model::plant::{Dynamics, Plant, SecondOrder, TwoLinkArm};
use crate::model::signal::Signal;
use crate::solve::{Method, Tolerances};
use esosmc_core::{AdrcConfig, ConfigError, EsoGains, PidConfig, SlidingModeConfig, Surface};
use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

pub mod build;

/// The longest simulated duration accepted (s): a day of simulated time.
pub const MAX_DURATION_S: f64 = 86_400.0;
/// The most integration steps accepted in one run.
pub const MAX_STEPS: u64 = 10_000_000_000;
/// The largest input file accepted (bytes): 16 MiB.
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// How the controller runs against the plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// Controller states integrated with the plant (the paper's Simulink model).
    Continuous,
    /// Controller `update` every `period` s with zero-order hold.
    Sampled {
        /// Sample period `Ts` (s), a whole number of integration steps.
        period: f64,
        /// How the observers are stepped.
        discretisation: Discretisation,
    },
}

/// Default relative tolerance of the adaptive integrators (`dopri5`, `dop853`, `rodas4`).
pub const DEFAULT_RTOL: f64 = 1e-6;
/// Default absolute tolerance of the adaptive integrators (`dopri5`, `dop853`, `rodas4`).
pub const DEFAULT_ATOL: f64 = 1e-9;
/// The smallest relative tolerance accepted (a few units of round-off).
pub const MIN_RTOL: f64 = 1e-14;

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

/// A validated scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Short name (used in reports and JSON).
    pub name: String,
    /// One-line description.
    pub description: String,
    /// The plant.
    pub plant: Plant,
    /// Initial positions, one per channel.
    pub initial_position: Vec<f64>,
    /// Initial velocities, one per channel.
    pub initial_velocity: Vec<f64>,
    /// References, one per channel.
    pub references: Vec<Signal>,
    /// Disturbances, one per channel (zero when not given).
    pub disturbances: Vec<Signal>,
    /// Duration `T` (s).
    pub duration: f64,
    /// Integration step (s).
    pub step: f64,
    /// Output sample spacing (s), a whole number of steps.
    pub output_step: f64,
    /// Controller mode.
    pub mode: Mode,
    /// Integrator of continuous mode.
    pub integrator: Method,
    /// One bound for every state (`simulation.divergence_bound`): a state
    /// whose magnitude exceeds it stops the run as diverged. `None` (the
    /// default) bounds each state by the scenario's own scale instead
    /// ([`crate::sim::scale`]).
    pub divergence_bound: Option<f64>,
    /// The unit of each channel's position (`plant.unit`: rad by default, `m`
    /// for a linear second-order axis; the arm's joints are rad).
    pub units: Vec<Unit>,
    /// Controllers to compare, run one after the other on the same plant.
    pub controllers: Vec<ControllerSpec>,
    /// Effects between controller and plant (noise, quantisation, limits,
    /// delay), the same for every controller.
    pub effects: Effects,
}

impl Scenario {
    /// Number of integration steps, `T / dt`.
    pub fn steps(&self) -> usize {
        (self.duration / self.step).round() as usize
    }
    /// Integration steps per output sample.
    pub fn steps_per_output(&self) -> usize {
        (self.output_step / self.step).round() as usize
    }
    /// Integration steps per control period.
    pub fn steps_per_control(&self, period: f64) -> usize {
        (period / self.step).round() as usize
    }
    /// Number of output samples, `T / output_step + 1`.
    pub fn output_samples(&self) -> usize {
        self.steps() / self.steps_per_output() + 1
    }

    /// Reads and validates a scenario file (at most [`MAX_INPUT_BYTES`]).
    pub fn from_file(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = read_input(path)?;
        Scenario::from_toml(&text, &path.display().to_string())
    }

    /// Parses and validates scenario text; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        bare_carriage_return(text, file)?;
        let de = toml::Deserializer::new(text);
        let raw: RawScenario =
            serde_path_to_error::deserialize(de).map_err(|e| parse_error(text, file, e))?;
        let cx = Cx { text, file };
        raw.validate(&cx)
    }
}

/// Reads an input file as text: at most [`MAX_INPUT_BYTES`], checked before
/// the file is read whole (by its size when the file system tells it, and by
/// reading no more than one byte past the limit when it does not: a device or
/// a pipe), and valid UTF-8.
pub fn read_input(path: &Path) -> Result<String, ScenarioError> {
    use std::io::Read;
    let file = path.display().to_string();
    let fail = |message: String| ScenarioError {
        file: file.clone(),
        line: None,
        key: None,
        message,
    };
    let limit = format!(
        "more than the {} MiB ({MAX_INPUT_BYTES} bytes) accepted for an input file",
        MAX_INPUT_BYTES >> 20
    );
    let f = std::fs::File::open(path).map_err(|e| fail(format!("cannot read the file: {e}")))?;
    let size = f.metadata().map(|m| m.len()).unwrap_or(0);
    if size > MAX_INPUT_BYTES {
        return Err(fail(format!("the file is {size} bytes, {limit}")));
    }
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    f.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| fail(format!("cannot read the file: {e}")))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(fail(format!("the input is {limit}")));
    }
    String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let valid = e.utf8_error().valid_up_to();
        let before = std::str::from_utf8(bytes.get(..valid).unwrap_or_default()).unwrap_or("");
        ScenarioError {
            file: file.clone(),
            line: Some(line_of(before, valid)),
            key: key_at(before, valid),
            message: format!("the file is not valid UTF-8 (byte offset {valid})"),
        }
    })
}

/// A refused scenario: where, and why. Displays as one line,
/// `FILE:LINE: key `KEY`: MESSAGE`.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    /// The file (as given on the command line) or a label for embedded text.
    pub file: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// Dotted key path, when known (`controller[0].channel[1].k`).
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        write!(f, ": ")?;
        if let Some(k) = &self.key {
            write!(f, "key `{}`: ", clip(k))?;
        }
        // One line, whatever the underlying message, with any text it echoes
        // from the file cut short.
        let msg: String = self
            .message
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        write!(f, "{}", clip_quoted(&msg))
    }
}

/// The most characters of the user's text an error message repeats.
pub const ECHO_CHARS: usize = 60;

/// `text` cut to [`ECHO_CHARS`] characters, with `…` when cut: for repeating
/// user text (a key, a value, a name) in an error message.
pub fn clip(text: &str) -> std::borrow::Cow<'_, str> {
    match text.char_indices().nth(ECHO_CHARS) {
        Some((at, _)) => format!("{}…", &text[..at]).into(),
        None => text.into(),
    }
}

/// `message` with every quoted part (between backticks or double quotes) and
/// every word longer than [`ECHO_CHARS`] cut short by [`clip`].
pub fn clip_quoted(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(4 * ECHO_CHARS));
    let mut rest = message;
    while let Some(open) = rest.find(['`', '"']) {
        let quote = &rest[open..open + 1];
        out.push_str(&clip_words(&rest[..=open]));
        let tail = &rest[open + 1..];
        match tail.find(quote) {
            Some(close) => {
                out.push_str(&clip(&tail[..close]));
                out.push_str(quote);
                rest = &tail[close + 1..];
            }
            None => {
                rest = tail;
            }
        }
    }
    out.push_str(&clip_words(rest));
    out
}

fn clip_words(text: &str) -> String {
    text.split(' ').map(clip).collect::<Vec<_>>().join(" ")
}

/// TOML ends a line with LF or CRLF only: a carriage return not followed by a
/// line feed is refused with its line and column (editors of old Macs wrote
/// bare CRs; the parser would otherwise report a bare position).
fn bare_carriage_return(text: &str, file: &str) -> Result<(), ScenarioError> {
    let bytes = text.as_bytes();
    let Some(at) =
        (0..bytes.len()).find(|&i| bytes[i] == b'\r' && bytes.get(i + 1) != Some(&b'\n'))
    else {
        return Ok(());
    };
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let column = text[line_start..at].chars().count() + 1;
    Err(ScenarioError {
        file: file.to_string(),
        line: Some(line_of(text, at)),
        key: key_at(text, at),
        message: format!(
            "column {column}: a carriage return (CR) not followed by a line feed; TOML ends \
             lines with LF or CRLF only, so a bare CR is not a line ending (save the file \
             with LF or CRLF line endings)"
        ),
    })
}

impl std::error::Error for ScenarioError {}

fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()
        .iter()
        .take(offset.min(text.len()))
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Turns a deserialisation error (syntax, wrong type, unknown or missing key)
/// into a one-line [`ScenarioError`] naming the line and the full dotted key.
fn parse_error(
    text: &str,
    file: &str,
    e: serde_path_to_error::Error<toml::de::Error>,
) -> ScenarioError {
    let mut key = dotted(e.path());
    let inner = e.into_inner();
    let span = inner.span();
    let mut message = one_line(inner.message());
    if let Some(field) = quoted_after(&message, "missing field `") {
        // serde names the table; the key is the missing field inside it.
        key = Some(match key {
            Some(table) => format!("{table}.{field}"),
            None => field.to_string(),
        });
        message = "missing key (required)".to_string();
    } else if let Some(rest) = message.strip_prefix("unknown field") {
        message = format!("unknown key{rest}");
    } else if message.contains("number too large to fit")
        || message.contains("number too small to fit")
    {
        message = "integer out of range (beyond the 64-bit integers of TOML): a real \
                   number can be written as a float, e.g. 1e20; a whole-number key (a seed, \
                   a count of samples) must lie within 0 … 9223372036854775807"
            .to_string();
    }
    // serde's data-model words, in TOML's.
    for (from, to) in [
        ("invalid type: map", "invalid type: table"),
        ("invalid type: sequence", "invalid type: array"),
        ("expected a sequence", "expected an array"),
        ("expected a map", "expected a table"),
        ("expected u64", "expected a non-negative integer"),
        ("expected u32", "expected a non-negative integer"),
        ("expected usize", "expected a non-negative integer"),
    ] {
        message = message.replace(from, to);
    }
    let offset = span.as_ref().map_or(0, |s| s.start);
    if key.is_none() {
        // Syntax errors carry no path: name the key written at the error.
        key = key_at(text, offset);
    }
    ScenarioError {
        file: file.to_string(),
        line: Some(line_of(text, offset)),
        key,
        message,
    }
}

/// The dotted key of a serde path (`controller[0].channel[1].k`), without the
/// private segments of [`Spanned`]; `None` for the document itself.
fn dotted(path: &serde_path_to_error::Path) -> Option<String> {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in path {
        match seg {
            Segment::Seq { index } => out.push_str(&format!("[{index}]")),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                if key.starts_with("$__serde_spanned_private") {
                    continue;
                }
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(key);
            }
            Segment::Unknown => {}
        }
    }
    (!out.is_empty()).then_some(out)
}

/// A message on one line: its lines trimmed and joined with `; `.
fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// The text between `prefix` and the next backtick.
fn quoted_after<'m>(message: &'m str, prefix: &str) -> Option<&'m str> {
    let rest = message.strip_prefix(prefix)?;
    rest.split('`').next()
}

/// The full dotted key being written at byte `offset` of `text` (for errors
/// that carry no path, such as syntax errors): the table of the closest header
/// above, with array-of-tables indices, and the key of the line (or of the
/// multi-line value the line continues). A best effort on text that does not
/// parse; `None` at the top level outside any key.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let target = line_of(text, offset);
    // Arrays of tables seen so far (resolved path -> count).
    let mut arrays: Vec<(String, usize)> = Vec::new();
    let mut table = String::new();
    let mut last_key: Option<String> = None;
    let mut depth: i64 = 0;
    let mut in_multiline: Option<&str> = None;
    for (n, line) in text.lines().enumerate() {
        let here = n + 1 == target;
        if let Some(delim) = in_multiline {
            if line.matches(delim).count() % 2 == 1 {
                in_multiline = None;
            }
            if here {
                return join_key(&table, last_key.as_deref());
            }
            continue;
        }
        let code = strip_comment(line);
        let trimmed = code.trim();
        if depth > 0 {
            depth = (depth + bracket_balance(trimmed)).max(0);
            if here {
                return join_key(&table, last_key.as_deref());
            }
            continue;
        }
        if trimmed.starts_with('[') {
            let is_array = trimmed.starts_with("[[");
            let inner = trimmed.trim_start_matches('[');
            let inner = inner.split(']').next().unwrap_or("");
            table = resolve_header(&mut arrays, inner, is_array);
            last_key = None;
            if here {
                return (!table.is_empty()).then(|| table.clone());
            }
            continue;
        }
        let key_part = match trimmed.split_once('=') {
            Some((k, _)) => k,
            None => trimmed.split_whitespace().next().unwrap_or(""),
        };
        let key = clean_key(key_part);
        if !key.is_empty() {
            last_key = Some(key);
        }
        if let Some((_, value)) = trimmed.split_once('=') {
            let v = value.trim_start();
            for delim in ["\"\"\"", "'''"] {
                if v.starts_with(delim) && v.matches(delim).count() % 2 == 1 {
                    in_multiline = Some(delim);
                }
            }
            if in_multiline.is_none() {
                depth = bracket_balance(v).max(0);
            }
        }
        if here {
            if key_part.trim().is_empty() {
                return (!table.is_empty()).then(|| table.clone());
            }
            return join_key(&table, last_key.as_deref());
        }
    }
    (!table.is_empty()).then_some(table)
}

fn join_key(table: &str, key: Option<&str>) -> Option<String> {
    match (table.is_empty(), key) {
        (_, None) if table.is_empty() => None,
        (_, None) => Some(table.to_string()),
        (true, Some(k)) => Some(k.to_string()),
        (false, Some(k)) => Some(format!("{table}.{k}")),
    }
}

/// A key as written (`a . "b"`) in dotted form (`a.b`).
fn clean_key(raw: &str) -> String {
    raw.split('.')
        .map(|p| p.trim().trim_matches(|c| c == '"' || c == '\''))
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join(".")
}

/// The resolved path of a table header, counting arrays of tables so that
/// `[[controller.channel]]` resolves to `controller[1].channel[0]`.
fn resolve_header(arrays: &mut Vec<(String, usize)>, inner: &str, is_array: bool) -> String {
    let parts: Vec<String> = clean_key(inner).split('.').map(str::to_string).collect();
    let mut resolved = String::new();
    let last = parts.len().saturating_sub(1);
    for (i, part) in parts.iter().enumerate() {
        let path = if resolved.is_empty() {
            part.clone()
        } else {
            format!("{resolved}.{part}")
        };
        let slot = arrays.iter().position(|(p, _)| *p == path);
        resolved = if i == last && is_array {
            let index = match slot.and_then(|s| arrays.get_mut(s)) {
                Some((_, count)) => {
                    *count += 1;
                    *count - 1
                }
                None => {
                    arrays.push((path.clone(), 1));
                    0
                }
            };
            format!("{path}[{index}]")
        } else {
            match slot.and_then(|s| arrays.get(s)) {
                Some((_, count)) => format!("{path}[{}]", count.saturating_sub(1)),
                None => path,
            }
        };
    }
    resolved
}

/// Walks `code` outside quoted strings (basic strings honour `\"`), calling
/// `f(index, char)` for every character outside quotes; stops when `f` says so.
fn outside_quotes(code: &str, mut f: impl FnMut(usize, char) -> bool) {
    let mut quote: Option<char> = None;
    let mut escaped = false;
    for (i, c) in code.char_indices() {
        match quote {
            Some('"') if escaped => escaped = false,
            Some('"') if c == '\\' => escaped = true,
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == '"' || c == '\'' => quote = Some(c),
            None => {
                if !f(i, c) {
                    return;
                }
            }
        }
    }
}

/// The line without its comment (a `#` outside quotes).
fn strip_comment(line: &str) -> &str {
    let mut end = line.len();
    outside_quotes(line, |i, c| {
        if c == '#' {
            end = i;
            false
        } else {
            true
        }
    });
    line.get(..end).unwrap_or(line)
}

/// Opening minus closing brackets and braces outside quotes.
fn bracket_balance(code: &str) -> i64 {
    let mut balance = 0;
    outside_quotes(code, |_, c| {
        match c {
            '[' | '{' => balance += 1,
            ']' | '}' => balance -= 1,
            _ => {}
        }
        true
    });
    balance
}

/// A finite `f64`. Integers are accepted when an `f64` holds them exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Num(f64);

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

type SNum = Spanned<Num>;

/// Exactly `N` finite numbers (an array of any other length is refused, not
/// truncated).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Fixed<const N: usize>([Num; N]);

impl<'de, const N: usize> Deserialize<'de> for Fixed<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<Num>::deserialize(d)?;
        let len = v.len();
        <[Num; N]>::try_from(v).map(Fixed).map_err(|_| {
            de::Error::custom(format!("expected an array of {N} numbers, found {len}"))
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Spanned<String>,
    #[serde(default)]
    description: String,
    simulation: RawSimulation,
    plant: RawPlant,
    initial: Option<RawInitial>,
    reference: Spanned<Vec<Spanned<RawSignal>>>,
    disturbance: Option<Spanned<Vec<Spanned<RawSignal>>>>,
    controller: Spanned<Vec<RawController>>,
    effects: Option<RawEffects>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEffects {
    noise_std: Option<SNum>,
    noise_seed: Option<Spanned<u64>>,
    quantisation_step: Option<SNum>,
    encoder_counts_per_rev: Option<Spanned<u64>>,
    input_limit: Option<Spanned<Vec<Num>>>,
    rate_limit: Option<Spanned<Vec<Num>>>,
    delay_samples: Option<Spanned<u64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSimulation {
    duration_s: SNum,
    step_s: SNum,
    output_step_s: SNum,
    mode: Option<Spanned<String>>,
    sample_period_s: Option<SNum>,
    discretisation: Option<Spanned<String>>,
    divergence_bound: Option<SNum>,
    integrator: Option<Spanned<String>>,
    rtol: Option<SNum>,
    atol: Option<SNum>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlant {
    kind: Spanned<String>,
    // second-order
    input_gain: Option<SNum>,
    dynamics: Option<RawDynamics>,
    // either (the arm: rad only)
    unit: Option<Spanned<String>>,
    // two-link-arm
    masses_kg: Option<Spanned<Fixed<2>>>,
    lengths_m: Option<Spanned<Fixed<2>>>,
    com_m: Option<Spanned<Fixed<2>>>,
    inertias_kg_m2: Option<Spanned<Fixed<2>>>,
    gravity_m_s2: Option<SNum>,
    viscous_friction: Option<Spanned<Fixed<2>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDynamics {
    kind: Spanned<String>,
    gain: Option<SNum>,
    position_gain: Option<SNum>,
    velocity_gain: Option<SNum>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInitial {
    position: Spanned<Vec<Num>>,
    velocity: Spanned<Vec<Num>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSignal {
    kind: Spanned<String>,
    value: Option<SNum>,
    time_s: Option<SNum>,
    before: Option<SNum>,
    after: Option<SNum>,
    slope: Option<SNum>,
    start_s: Option<SNum>,
    offset: Option<SNum>,
    amplitude: Option<SNum>,
    omega_rad_s: Option<SNum>,
    phase_rad: Option<SNum>,
    terms: Option<Vec<Spanned<RawSignal>>>,
    breaks_s: Option<Spanned<Vec<Num>>>,
    pieces: Option<Vec<Spanned<RawSignal>>>,
    duration_s: Option<SNum>,
    from: Option<SNum>,
    to: Option<SNum>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    name: Spanned<String>,
    kind: Spanned<String>,
    channel: Spanned<Vec<Spanned<RawChannel>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChannel {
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

/// Error context: the text (for line numbers) and the file label.
struct Cx<'a> {
    text: &'a str,
    file: &'a str,
}

impl Cx<'_> {
    fn err(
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

    fn positive(&self, v: &SNum, key: &str) -> Result<f64, ScenarioError> {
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

    fn non_negative(&self, v: &SNum, key: &str) -> Result<f64, ScenarioError> {
        let x = v.get_ref().0;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(v.span(), key, format!("must not be negative, found {x}")))
        }
    }

    fn config(&self, e: ConfigError, span: Range<usize>, prefix: &str) -> ScenarioError {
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

/// Where a constructor's error points: at `width` when it refused that width
/// as too small to invert, else at `other` (the key the error is about).
fn too_small_at<A, B>(e: ConfigError, width: &Spanned<A>, other: &Spanned<B>) -> Range<usize> {
    if e == ConfigError::TooSmall("eps_o") || e == ConfigError::TooSmall("eps_c") {
        width.span()
    } else {
        other.span()
    }
}

/// Requires `v` to be given, naming the table's line when it is not.
fn required<'v, T>(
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
fn forbidden<T>(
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

fn unknown_kind(cx: &Cx, kind: &Spanned<String>, key: &str, allowed: &[&str]) -> ScenarioError {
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

const SIGNAL_KINDS: &[&str] = &[
    "constant",
    "step",
    "ramp",
    "sine",
    "sum",
    "piecewise",
    "quintic",
];

impl RawSignal {
    fn validate(&self, cx: &Cx, table: Range<usize>, key: &str) -> Result<Signal, ScenarioError> {
        let kind = self.kind.get_ref().as_str();
        let what = format!("a {kind} signal");
        let k = |name: &str| format!("{key}.{name}");
        let num = |v: &Option<SNum>, name: &str| -> Result<f64, ScenarioError> {
            Ok(required(cx, v, table.clone(), &k(name), &what)?.get_ref().0)
        };
        let opt = |v: &Option<SNum>, default: f64| v.as_ref().map_or(default, |s| s.get_ref().0);
        // Which keys each kind takes; every other key is refused.
        let allowed: &[&str] = match kind {
            "constant" => &["value"],
            "step" => &["time_s", "before", "after"],
            "ramp" => &["slope", "start_s", "offset"],
            "sine" => &["amplitude", "omega_rad_s", "phase_rad", "offset"],
            "sum" => &["terms"],
            "piecewise" => &["breaks_s", "pieces"],
            "quintic" => &["start_s", "duration_s", "from", "to"],
            _ => return Err(unknown_kind(cx, &self.kind, &k("kind"), SIGNAL_KINDS)),
        };
        for (name, span) in self.given() {
            if !allowed.contains(&name) {
                return Err(cx.err(span, k(name), format!("not a parameter of {what}")));
            }
        }
        let sub = |list: &Option<Vec<Spanned<RawSignal>>>,
                   name: &str|
         -> Result<Vec<Signal>, ScenarioError> {
            let list = required(cx, list, table.clone(), &k(name), &what)?;
            list.iter()
                .enumerate()
                .map(|(i, s)| {
                    s.get_ref()
                        .validate(cx, s.span(), &format!("{key}.{name}[{i}]"))
                })
                .collect()
        };
        Ok(match kind {
            "constant" => Signal::Constant {
                value: num(&self.value, "value")?,
            },
            "step" => Signal::Step {
                time: num(&self.time_s, "time_s")?,
                before: num(&self.before, "before")?,
                after: num(&self.after, "after")?,
            },
            "ramp" => Signal::Ramp {
                slope: num(&self.slope, "slope")?,
                start: opt(&self.start_s, 0.0),
                offset: opt(&self.offset, 0.0),
            },
            "sine" => {
                let omega = required(
                    cx,
                    &self.omega_rad_s,
                    table.clone(),
                    &k("omega_rad_s"),
                    &what,
                )?;
                Signal::Sine {
                    amplitude: num(&self.amplitude, "amplitude")?,
                    omega: cx.non_negative(omega, &k("omega_rad_s"))?,
                    phase: opt(&self.phase_rad, 0.0),
                    offset: opt(&self.offset, 0.0),
                }
            }
            "sum" => {
                let terms = sub(&self.terms, "terms")?;
                if terms.is_empty() {
                    return Err(cx.err(table, k("terms"), "a sum needs at least one term"));
                }
                Signal::Sum(terms)
            }
            "piecewise" => {
                let breaks = required(cx, &self.breaks_s, table.clone(), &k("breaks_s"), &what)?;
                let pieces = sub(&self.pieces, "pieces")?;
                let b: Vec<f64> = breaks.get_ref().iter().map(|n| n.0).collect();
                if b.windows(2).any(|w| w[0] >= w[1]) {
                    return Err(cx.err(
                        breaks.span(),
                        k("breaks_s"),
                        "breaks must be strictly increasing",
                    ));
                }
                if pieces.len() != b.len() + 1 {
                    return Err(cx.err(
                        table,
                        k("pieces"),
                        format!(
                            "{} breaks need {} pieces, found {}",
                            b.len(),
                            b.len() + 1,
                            pieces.len()
                        ),
                    ));
                }
                Signal::Piecewise { breaks: b, pieces }
            }
            "quintic" => {
                let d = required(cx, &self.duration_s, table.clone(), &k("duration_s"), &what)?;
                Signal::Quintic {
                    start: opt(&self.start_s, 0.0),
                    duration: cx.positive(d, &k("duration_s"))?,
                    from: opt(&self.from, 0.0),
                    to: num(&self.to, "to")?,
                }
            }
            _ => return Err(unknown_kind(cx, &self.kind, &k("kind"), SIGNAL_KINDS)),
        })
    }

    /// The keys given, with their spans (list-valued keys by their first item).
    fn given(&self) -> Vec<(&'static str, Range<usize>)> {
        let mut out = Vec::new();
        let nums: [(&'static str, &Option<SNum>); 14] = [
            ("value", &self.value),
            ("time_s", &self.time_s),
            ("before", &self.before),
            ("after", &self.after),
            ("slope", &self.slope),
            ("start_s", &self.start_s),
            ("offset", &self.offset),
            ("amplitude", &self.amplitude),
            ("omega_rad_s", &self.omega_rad_s),
            ("phase_rad", &self.phase_rad),
            ("duration_s", &self.duration_s),
            ("from", &self.from),
            ("to", &self.to),
            ("value", &None),
        ];
        for (name, v) in nums {
            if let Some(s) = v {
                out.push((name, s.span()));
            }
        }
        if let Some(b) = &self.breaks_s {
            out.push(("breaks_s", b.span()));
        }
        for (name, list) in [("terms", &self.terms), ("pieces", &self.pieces)] {
            if let Some(l) = list {
                let span = l.first().map_or(self.kind.span(), |s| s.span());
                out.push((name, span));
            }
        }
        out
    }
}

impl RawPlant {
    /// `plant.unit`: `rad` (the default) or, for a second-order plant, `m`.
    fn unit(&self, cx: &Cx) -> Result<Unit, ScenarioError> {
        let Some(u) = &self.unit else {
            return Ok(Unit::Rad);
        };
        let arm = self.kind.get_ref() == "two-link-arm";
        match u.get_ref().as_str() {
            "rad" => Ok(Unit::Rad),
            "m" if !arm => Ok(Unit::M),
            "m" => Err(cx.err(
                u.span(),
                "plant.unit",
                "the two-link arm's joints are revolute: their unit is `rad`",
            )),
            other => Err(cx.err(
                u.span(),
                "plant.unit",
                format!("expected `rad` (an angle) or `m` (a linear axis), found `{other}`"),
            )),
        }
    }

    fn validate(&self, cx: &Cx) -> Result<Plant, ScenarioError> {
        let table = self.kind.span();
        match self.kind.get_ref().as_str() {
            "second-order" => {
                let what = "a second-order plant";
                forbidden(cx, &self.masses_kg, "plant.masses_kg", what)?;
                forbidden(cx, &self.lengths_m, "plant.lengths_m", what)?;
                forbidden(cx, &self.com_m, "plant.com_m", what)?;
                forbidden(cx, &self.inertias_kg_m2, "plant.inertias_kg_m2", what)?;
                forbidden(cx, &self.gravity_m_s2, "plant.gravity_m_s2", what)?;
                forbidden(cx, &self.viscous_friction, "plant.viscous_friction", what)?;
                let b = required(
                    cx,
                    &self.input_gain,
                    table.clone(),
                    "plant.input_gain",
                    what,
                )?;
                if b.get_ref().0 == 0.0 {
                    return Err(cx.err(b.span(), "plant.input_gain", "must not be zero"));
                }
                let dynamics = match &self.dynamics {
                    None => Dynamics::None,
                    Some(d) => d.validate(cx)?,
                };
                Ok(Plant::SecondOrder(SecondOrder {
                    input_gain: b.get_ref().0,
                    dynamics,
                }))
            }
            "two-link-arm" => {
                let what = "a two-link-arm plant";
                forbidden(cx, &self.input_gain, "plant.input_gain", what)?;
                if self.dynamics.is_some() {
                    return Err(cx.err(
                        table,
                        "plant.dynamics",
                        format!("not a parameter of {what}"),
                    ));
                }
                let pair = |v: &Option<Spanned<Fixed<2>>>,
                            key: &str,
                            strict: bool|
                 -> Result<[f64; 2], ScenarioError> {
                    let s = required(cx, v, table.clone(), key, what)?;
                    let [a, b] = s.get_ref().0;
                    let ok = |x: f64| if strict { x > 0.0 } else { x >= 0.0 };
                    if ok(a.0) && ok(b.0) {
                        Ok([a.0, b.0])
                    } else {
                        let rel = if strict {
                            "greater than zero"
                        } else {
                            "not negative"
                        };
                        Err(cx.err(s.span(), key, format!("both values must be {rel}")))
                    }
                };
                let g = required(
                    cx,
                    &self.gravity_m_s2,
                    table.clone(),
                    "plant.gravity_m_s2",
                    what,
                )?;
                Ok(Plant::TwoLinkArm(TwoLinkArm {
                    mass: pair(&self.masses_kg, "plant.masses_kg", true)?,
                    length: pair(&self.lengths_m, "plant.lengths_m", true)?,
                    com: pair(&self.com_m, "plant.com_m", false)?,
                    inertia: pair(&self.inertias_kg_m2, "plant.inertias_kg_m2", false)?,
                    gravity: cx.non_negative(g, "plant.gravity_m_s2")?,
                    viscous_friction: match &self.viscous_friction {
                        None => [0.0, 0.0],
                        Some(_) => pair(&self.viscous_friction, "plant.viscous_friction", false)?,
                    },
                }))
            }
            _ => Err(unknown_kind(
                cx,
                &self.kind,
                "plant.kind",
                &["second-order", "two-link-arm"],
            )),
        }
    }
}

impl RawDynamics {
    fn validate(&self, cx: &Cx) -> Result<Dynamics, ScenarioError> {
        let table = self.kind.span();
        let kind = self.kind.get_ref().as_str();
        let what = format!("{kind} dynamics");
        let allowed: &[&str] = match kind {
            "none" => &[],
            "velocity-cos" => &["gain"],
            "linear" => &["position_gain", "velocity_gain"],
            _ => {
                return Err(unknown_kind(
                    cx,
                    &self.kind,
                    "plant.dynamics.kind",
                    &["none", "velocity-cos", "linear"],
                ))
            }
        };
        // Every key the kind does not take is refused, in declaration order.
        let given = [
            ("gain", &self.gain),
            ("position_gain", &self.position_gain),
            ("velocity_gain", &self.velocity_gain),
        ];
        for (name, v) in given {
            if !allowed.contains(&name) {
                forbidden(cx, v, &format!("plant.dynamics.{name}"), &what)?;
            }
        }
        let num = |v: &Option<SNum>, key: &str| -> Result<f64, ScenarioError> {
            Ok(required(cx, v, table.clone(), key, &what)?.get_ref().0)
        };
        Ok(match kind {
            "velocity-cos" => Dynamics::VelocityCos {
                gain: num(&self.gain, "plant.dynamics.gain")?,
            },
            "linear" => Dynamics::Linear {
                position_gain: num(&self.position_gain, "plant.dynamics.position_gain")?,
                velocity_gain: num(&self.velocity_gain, "plant.dynamics.velocity_gain")?,
            },
            _ => Dynamics::None,
        })
    }
}

impl RawController {
    fn validate(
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
    fn given(&self) -> Vec<(&'static str, Range<usize>)> {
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

    fn validate(
        &self,
        cx: &Cx,
        table: Range<usize>,
        key: &str,
        kind: ControllerKind,
    ) -> Result<(ChannelLaw, ChannelParams), ScenarioError> {
        let k = |name: &str| format!("{key}.{name}");
        let what = kind.as_str();
        let allowed: &[&str] = match kind {
            ControllerKind::EsoSmc => {
                &["b0", "observer_bandwidth", "l", "eps_o", "k", "eps_c", "c1"]
            }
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
        };
        for (name, span) in self.given() {
            if !allowed.contains(&name) {
                let hint = if name == "c2" && kind == ControllerKind::EsoSmc {
                    " (its surface is PD)"
                } else {
                    ""
                };
                return Err(cx.err(span, k(name), format!("not a parameter of {what}{hint}")));
            }
        }
        let need = |v: &Option<SNum>, name: &str| -> Result<SNum, ScenarioError> {
            required(cx, v, table.clone(), &k(name), what).cloned()
        };
        let pos = |v: &Option<SNum>, name: &str| -> Result<f64, ScenarioError> {
            cx.positive(&need(v, name)?, &k(name))
        };
        let nonneg = |v: &Option<SNum>, name: &str| -> Result<f64, ScenarioError> {
            cx.non_negative(&need(v, name)?, &k(name))
        };
        match kind {
            ControllerKind::Pid => {
                let (kp, ki, kd) = (
                    nonneg(&self.kp, "kp")?,
                    nonneg(&self.ki, "ki")?,
                    nonneg(&self.kd, "kd")?,
                );
                let tf = pos(&self.derivative_filter_s, "derivative_filter_s")?;
                let kt = match &self.anti_windup_gain {
                    None => 0.0,
                    Some(v) => cx.non_negative(v, &k("anti_windup_gain"))?,
                };
                let limit = match &self.output_limit {
                    None => None,
                    Some(v) => Some(cx.positive(v, &k("output_limit"))?),
                };
                let lim = limit.unwrap_or(f64::INFINITY);
                let cfg = PidConfig::new(kp, ki, kd, tf, kt, -lim, lim)
                    .map_err(|e| cx.config(e, table.clone(), key))?;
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
            ControllerKind::Adrc => {
                let b0 = need(&self.b0, "b0")?;
                let wo = pos(&self.observer_bandwidth, "observer_bandwidth")?;
                let wc = pos(&self.controller_bandwidth, "controller_bandwidth")?;
                let cfg = AdrcConfig::from_bandwidths(wo, wc, b0.get_ref().0)
                    .map_err(|e| cx.config(e, b0.span(), key))?;
                Ok((
                    ChannelLaw::Adrc(cfg),
                    ChannelParams::Adrc(AdrcParams {
                        b0: b0.get_ref().0,
                        observer_bandwidth: wo,
                        controller_bandwidth: wc,
                    }),
                ))
            }
            ControllerKind::EsoSmc | ControllerKind::EsoPidSmc => {
                self.sliding_mode(cx, table, key, kind)
            }
        }
    }

    fn sliding_mode(
        &self,
        cx: &Cx,
        table: Range<usize>,
        key: &str,
        kind: ControllerKind,
    ) -> Result<(ChannelLaw, ChannelParams), ScenarioError> {
        let k = |name: &str| format!("{key}.{name}");
        let what = kind.as_str();
        let need = |v: &Option<SNum>, name: &str| -> Result<SNum, ScenarioError> {
            required(cx, v, table.clone(), &k(name), what).cloned()
        };
        let eps_o_n = need(&self.eps_o, "eps_o")?;
        let eps_o = cx.positive(&eps_o_n, &k("eps_o"))?;
        let (observer, bandwidth) = match (&self.observer_bandwidth, &self.l) {
            (Some(a), None) => {
                let bw = cx.positive(a, &k("observer_bandwidth"))?;
                let g = EsoGains::from_bandwidth(bw, eps_o)
                    .map_err(|e| cx.config(e, too_small_at(e, &eps_o_n, a), key))?;
                (g, Some(bw))
            }
            (None, Some(l)) => {
                let [l1, l2, l3] = l.get_ref().0;
                let g = EsoGains::new(l1.0, l2.0, l3.0, eps_o)
                    .map_err(|e| cx.config(e, too_small_at(e, &eps_o_n, l), key))?;
                (g, None)
            }
            (Some(a), Some(_)) => {
                return Err(cx.err(
                    a.span(),
                    k("observer_bandwidth"),
                    "give either observer_bandwidth or l, not both",
                ))
            }
            (None, None) => {
                return Err(cx.err(
                    table,
                    k("observer_bandwidth"),
                    "missing key: give observer_bandwidth (rad/s) or l = [l1, l2, l3]",
                ))
            }
        };
        let c1_n = need(&self.c1, "c1")?;
        let c1 = cx.positive(&c1_n, &k("c1"))?;
        let (surface, c2) = match (kind, &self.c2) {
            (ControllerKind::EsoPidSmc, Some(c2)) => {
                let v = cx.non_negative(c2, &k("c2"))?;
                (Surface::pid(c1, v), Some(v))
            }
            (ControllerKind::EsoPidSmc, None) => {
                return Err(cx.err(table, k("c2"), "missing key (required for eso-pidsmc)"))
            }
            _ => (Surface::pd(c1), None),
        };
        let surface = surface.map_err(|e| cx.config(e, c1_n.span(), key))?;
        let kk = cx.positive(&need(&self.k, "k")?, &k("k"))?;
        let eps_c_n = need(&self.eps_c, "eps_c")?;
        let eps_c = cx.positive(&eps_c_n, &k("eps_c"))?;
        let b0_n = need(&self.b0, "b0")?;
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
}

impl RawEffects {
    fn validate(&self, cx: &Cx, n: usize, mode: Mode) -> Result<Effects, ScenarioError> {
        let per_channel =
            |v: &Option<Spanned<Vec<Num>>>, key: &str| -> Result<Option<Vec<f64>>, ScenarioError> {
                let Some(list) = v else { return Ok(None) };
                if list.get_ref().len() != n {
                    return Err(cx.err(
                        list.span(),
                        key,
                        format!(
                            "the plant has {n} channel(s); give {n} value(s), found {}",
                            list.get_ref().len()
                        ),
                    ));
                }
                let vals: Vec<f64> = list.get_ref().iter().map(|x| x.0).collect();
                if vals.iter().any(|v| *v <= 0.0) {
                    return Err(cx.err(list.span(), key, "every value must be greater than zero"));
                }
                Ok(Some(vals))
            };
        let quantisation_step = match (&self.quantisation_step, &self.encoder_counts_per_rev) {
            (Some(_), Some(c)) => {
                return Err(cx.err(
                    c.span(),
                    "effects.encoder_counts_per_rev",
                    "give either quantisation_step or encoder_counts_per_rev, not both",
                ))
            }
            (Some(q), None) => cx.positive(q, "effects.quantisation_step")?,
            (None, Some(c)) => {
                if *c.get_ref() == 0 {
                    return Err(cx.err(
                        c.span(),
                        "effects.encoder_counts_per_rev",
                        "must be greater than zero",
                    ));
                }
                std::f64::consts::TAU / *c.get_ref() as f64
            }
            (None, None) => 0.0,
        };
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
            input_limit: per_channel(&self.input_limit, "effects.input_limit")?,
            rate_limit: per_channel(&self.rate_limit, "effects.rate_limit")?,
            delay_samples: delay as usize,
        };
        if mode == Mode::Continuous && effects.needs_samples() {
            let span = [
                self.noise_std.as_ref().map(|v| v.span()),
                self.quantisation_step.as_ref().map(|v| v.span()),
                self.encoder_counts_per_rev.as_ref().map(|v| v.span()),
                self.rate_limit.as_ref().map(|v| v.span()),
                self.delay_samples.as_ref().map(|v| v.span()),
            ]
            .into_iter()
            .flatten()
            .next()
            .unwrap_or(0..0);
            return Err(cx.err(
                span,
                "effects",
                "noise, quantisation, rate limit and delay need sampled mode (simulation.mode = \"sampled\")",
            ));
        }
        Ok(effects)
    }
}

/// The controllers' laws for sampled mode at period `ts`.
fn discretise(
    cx: &Cx,
    controllers: Vec<ControllerSpec>,
    ts: f64,
    d: Discretisation,
    sim: &RawSimulation,
) -> Result<Vec<ControllerSpec>, ScenarioError> {
    let span = sim.sample_period_s.as_ref().map_or(0..0, |s| s.span());
    controllers
        .into_iter()
        .map(|mut c| {
            for law in c.channels.iter_mut() {
                *law = law
                    .discretised(d, ts)
                    .map_err(|e| cx.config(e, span.clone(), "simulation"))?;
            }
            Ok(c)
        })
        .collect()
}

impl RawScenario {
    fn validate(&self, cx: &Cx) -> Result<Scenario, ScenarioError> {
        let name = self.name.get_ref().trim().to_string();
        if name.is_empty() {
            return Err(cx.err(self.name.span(), "name", "must not be empty"));
        }
        let plant = self.plant.validate(cx)?;
        let n = plant.channels();
        let units = vec![self.plant.unit(cx)?; n];

        // Timing.
        let sim = &self.simulation;
        let duration = cx.positive(&sim.duration_s, "simulation.duration_s")?;
        if duration > MAX_DURATION_S {
            return Err(cx.err(
                sim.duration_s.span(),
                "simulation.duration_s",
                format!("{duration} s is more than the {MAX_DURATION_S} s accepted"),
            ));
        }
        let step = cx.positive(&sim.step_s, "simulation.step_s")?;
        let output_step = cx.positive(&sim.output_step_s, "simulation.output_step_s")?;
        let whole = |a: f64, b: f64| {
            let q = a / b;
            (q - q.round()).abs() <= 1e-9 * q.max(1.0) && q.round() >= 1.0
        };
        let steps = duration / step;
        if steps > MAX_STEPS as f64 {
            return Err(cx.err(
                sim.step_s.span(),
                "simulation.step_s",
                format!(
                    "{steps:.3e} steps (duration_s / step_s) is more than the {MAX_STEPS} accepted"
                ),
            ));
        }
        if !whole(output_step, step) {
            return Err(cx.err(
                sim.output_step_s.span(),
                "simulation.output_step_s",
                format!("must be a whole multiple of step_s = {step}, found {output_step}"),
            ));
        }
        if !whole(duration, output_step) {
            return Err(cx.err(
                sim.duration_s.span(),
                "simulation.duration_s",
                format!(
                    "must be a whole multiple of output_step_s = {output_step}, found {duration}"
                ),
            ));
        }
        let mode = match sim.mode.as_ref().map(|m| m.get_ref().as_str()) {
            None | Some("continuous") => {
                forbidden(
                    cx,
                    &sim.sample_period_s,
                    "simulation.sample_period_s",
                    "continuous mode",
                )?;
                if let Some(d) = &sim.discretisation {
                    return Err(cx.err(
                        d.span(),
                        "simulation.discretisation",
                        "only used in sampled mode (mode = \"sampled\")",
                    ));
                }
                Mode::Continuous
            }
            Some("sampled") => {
                let span = sim.mode.as_ref().map_or(0..0, |m| m.span());
                let p = required(
                    cx,
                    &sim.sample_period_s,
                    span,
                    "simulation.sample_period_s",
                    "sampled mode",
                )?;
                let period = cx.positive(p, "simulation.sample_period_s")?;
                if !whole(period, step) {
                    return Err(cx.err(
                        p.span(),
                        "simulation.sample_period_s",
                        format!("must be a whole multiple of step_s = {step}, found {period}"),
                    ));
                }
                let discretisation = match sim.discretisation.as_ref() {
                    None => Discretisation::ForwardEuler,
                    Some(d) => match d.get_ref().as_str() {
                        "forward-euler" => Discretisation::ForwardEuler,
                        "zoh" => Discretisation::ZeroOrderHold,
                        _ => {
                            return Err(cx.err(
                                d.span(),
                                "simulation.discretisation",
                                "expected `forward-euler` or `zoh`",
                            ))
                        }
                    },
                };
                Mode::Sampled {
                    period,
                    discretisation,
                }
            }
            Some(_) => {
                let m = sim.mode.as_ref().map_or(0..0, |m| m.span());
                return Err(cx.err(m, "simulation.mode", "expected `continuous` or `sampled`"));
            }
        };
        let divergence_bound = match &sim.divergence_bound {
            None => None,
            Some(b) => Some(cx.positive(b, "simulation.divergence_bound")?),
        };
        let (method, span) = sim
            .integrator
            .as_ref()
            .map_or(("rk4", 0..0), |i| (i.get_ref().as_str(), i.span()));
        // Which method, before its tolerances are read (then the method with them).
        let default_tol = Tolerances {
            rtol: DEFAULT_RTOL,
            atol: DEFAULT_ATOL,
        };
        let integrator = match Method::named(method, default_tol) {
            None => {
                return Err(cx.err(
                    span,
                    "simulation.integrator",
                    format!("expected {}", Method::choices()),
                ));
            }
            Some(fixed) if fixed.tolerances().is_none() => {
                forbidden(
                    cx,
                    &sim.rtol,
                    "simulation.rtol",
                    &format!("integrator {method}"),
                )?;
                forbidden(
                    cx,
                    &sim.atol,
                    "simulation.atol",
                    &format!("integrator {method}"),
                )?;
                fixed
            }
            Some(adaptive) => {
                if mode != Mode::Continuous {
                    return Err(cx.err(
                        span,
                        "simulation.integrator",
                        format!(
                            "{method} integrates continuous mode only (sampled mode steps \
                             the plant with RK4 between samples)"
                        ),
                    ));
                }
                let rtol = match &sim.rtol {
                    None => DEFAULT_RTOL,
                    Some(r) => {
                        let v = cx.positive(r, "simulation.rtol")?;
                        if !(MIN_RTOL..1.0).contains(&v) {
                            return Err(cx.err(
                                r.span(),
                                "simulation.rtol",
                                format!("must lie in [{MIN_RTOL:e}, 1), found {v}"),
                            ));
                        }
                        v
                    }
                };
                let atol = match &sim.atol {
                    None => DEFAULT_ATOL,
                    Some(a) => cx.positive(a, "simulation.atol")?,
                };
                Method::named(method, Tolerances { rtol, atol }).unwrap_or(adaptive)
            }
        };

        // Initial state.
        let (initial_position, initial_velocity) = match &self.initial {
            None => (vec![0.0; n], vec![0.0; n]),
            Some(init) => {
                let check = |v: &Spanned<Vec<Num>>, key: &str| -> Result<Vec<f64>, ScenarioError> {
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
                };
                (
                    check(&init.position, "initial.position")?,
                    check(&init.velocity, "initial.velocity")?,
                )
            }
        };

        // Signals, one per channel.
        let signals = |list: &Spanned<Vec<Spanned<RawSignal>>>,
                       key: &str|
         -> Result<Vec<Signal>, ScenarioError> {
            if list.get_ref().len() != n {
                let span = list.get_ref().get(n).map_or(list.span(), |s| s.span());
                return Err(cx.err(
                    span,
                    key,
                    format!(
                        "the plant has {n} channel(s) but {} [[{key}]] table(s) are given",
                        list.get_ref().len()
                    ),
                ));
            }
            list.get_ref()
                .iter()
                .enumerate()
                .map(|(i, s)| s.get_ref().validate(cx, s.span(), &format!("{key}[{i}]")))
                .collect()
        };
        let references = signals(&self.reference, "reference")?;
        let disturbances = match &self.disturbance {
            None => vec![Signal::zero(); n],
            Some(d) => signals(d, "disturbance")?,
        };

        // Controllers.
        let list = self.controller.get_ref();
        if list.is_empty() {
            return Err(cx.err(
                self.controller.span(),
                "controller",
                "at least one [[controller]] is required",
            ));
        }
        let mut controllers: Vec<ControllerSpec> = Vec::new();
        for (i, c) in list.iter().enumerate() {
            let spec = c.validate(cx, i, n)?;
            if controllers.iter().any(|o| o.name == spec.name) {
                return Err(cx.err(
                    c.name.span(),
                    format!("controller[{i}].name"),
                    format!("duplicate controller name `{}`", spec.name),
                ));
            }
            // The name also names the controller's columns in timeseries.csv.
            let column = crate::render::output::slug(&spec.name);
            if column.is_empty() {
                return Err(cx.err(
                    c.name.span(),
                    format!("controller[{i}].name"),
                    format!(
                        "the name `{}` has no letter or digit, so it cannot name the \
                         controller's columns in timeseries.csv",
                        spec.name
                    ),
                ));
            }
            if let Some(j) = controllers
                .iter()
                .position(|o| crate::render::output::slug(&o.name) == column)
            {
                return Err(cx.err(
                    c.name.span(),
                    format!("controller[{i}].name"),
                    format!(
                        "controllers `{}` (controller[{j}]) and `{}` would both write the \
                         columns `{column}.…` of timeseries.csv; give them names that differ \
                         in their letters or digits",
                        controllers[j].name, spec.name
                    ),
                ));
            }
            controllers.push(spec);
        }

        Ok(Scenario {
            name,
            description: self.description.clone(),
            plant,
            initial_position,
            initial_velocity,
            references,
            disturbances,
            duration,
            step,
            output_step,
            mode,
            integrator,
            divergence_bound,
            effects: match &self.effects {
                None => Effects::default(),
                Some(e) => {
                    if let (Some(Unit::M), Some(c)) = (units.first(), &e.encoder_counts_per_rev) {
                        return Err(cx.err(
                            c.span(),
                            "effects.encoder_counts_per_rev",
                            "a rotary encoder needs an angle channel (plant.unit = \"rad\"); \
                             give quantisation_step for a linear axis",
                        ));
                    }
                    e.validate(cx, n, mode)?
                }
            },
            units,
            controllers: match mode {
                Mode::Continuous => controllers,
                Mode::Sampled {
                    period,
                    discretisation,
                } => discretise(cx, controllers, period, discretisation, &self.simulation)?,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key_on_line(text: &str, line: usize) -> Option<String> {
        let offset: usize = text.lines().take(line - 1).map(|l| l.len() + 1).sum();
        key_at(text, offset)
    }

    #[test]
    fn key_at_resolves_arrays_of_tables() {
        let text = "name = \"x\"\n\
                    [[controller]]\n\
                    name = \"a\"\n\
                    [[controller.channel]]\n\
                    k = 1\n\
                    [[controller]]\n\
                    [[controller.channel]]\n\
                    k = 2\n\
                    [[controller.channel]]\n\
                    \"eps_c\" = = 1 # comment\n";
        assert_eq!(key_on_line(text, 1).as_deref(), Some("name"));
        assert_eq!(key_on_line(text, 3).as_deref(), Some("controller[0].name"));
        assert_eq!(
            key_on_line(text, 4).as_deref(),
            Some("controller[0].channel[0]")
        );
        assert_eq!(
            key_on_line(text, 5).as_deref(),
            Some("controller[0].channel[0].k")
        );
        assert_eq!(
            key_on_line(text, 8).as_deref(),
            Some("controller[1].channel[0].k")
        );
        assert_eq!(
            key_on_line(text, 10).as_deref(),
            Some("controller[1].channel[1].eps_c")
        );
    }

    #[test]
    fn key_at_follows_multi_line_values_and_strings() {
        let text = "[plant]\n\
                    masses_kg = [\n\
                      2.0, # ]\n\
                      x,\n\
                    ]\n\
                    description = \"\"\"\n\
                    a [ b\n\
                    \"\"\"\n\
                    name = \"a \\\" [ # \"\n\
                    gravity_m_s2 = @\n";
        assert_eq!(key_on_line(text, 4).as_deref(), Some("plant.masses_kg"));
        assert_eq!(key_on_line(text, 7).as_deref(), Some("plant.description"));
        assert_eq!(key_on_line(text, 10).as_deref(), Some("plant.gravity_m_s2"));
        assert_eq!(key_at("", 0), None);
        assert_eq!(key_at("# only a comment\n", 3), None);
        assert_eq!(key_at("x = 1", 999).as_deref(), Some("x"));
    }

    #[test]
    fn errors_display_on_one_line() {
        for text in ["[simulation", "name = \"x\nfoo", "a = [1,\n2,\n", "\u{0}"] {
            let e = Scenario::from_toml(text, "t.toml").expect_err("bad text");
            let shown = e.to_string();
            assert!(!shown.contains('\n'), "{shown}");
            assert!(shown.starts_with("t.toml:"), "{shown}");
            assert!(e.line.is_some(), "{shown}");
        }
    }
}
