//! The error of a refused scenario ([`ScenarioError`]: file, line, dotted key,
//! message, displayed on one line) and the clipping of user text it echoes.

use std::fmt;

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

pub(crate) fn clip_words(text: &str) -> String {
    text.split(' ').map(clip).collect::<Vec<_>>().join(" ")
}

impl std::error::Error for ScenarioError {}
