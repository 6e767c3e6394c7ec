//! Where an error is: the line of a byte offset, the dotted key of a serde
//! path, and the key written at an offset of text that does not parse.

use super::error::ScenarioError;

pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()
        .iter()
        .take(offset.min(text.len()))
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// What [`parse_error`] reads of a TOML deserialisation error: the error of
/// the text deserializer (`toml`) and of the parsed document's (`toml_edit`,
/// which `toml` wraps: the same messages and spans).
pub(crate) trait TomlError {
    /// serde's or the parser's words.
    fn message(&self) -> &str;
    /// Where in the text, when known.
    fn span(&self) -> Option<std::ops::Range<usize>>;
}

impl TomlError for toml::de::Error {
    fn message(&self) -> &str {
        toml::de::Error::message(self)
    }
    fn span(&self) -> Option<std::ops::Range<usize>> {
        toml::de::Error::span(self)
    }
}

impl TomlError for toml_edit::de::Error {
    fn message(&self) -> &str {
        toml_edit::de::Error::message(self)
    }
    fn span(&self) -> Option<std::ops::Range<usize>> {
        toml_edit::de::Error::span(self)
    }
}

/// Turns a deserialisation error (syntax, wrong type, unknown or missing key)
/// into a one-line [`ScenarioError`] naming the line and the full dotted key.
pub(crate) fn parse_error<E: TomlError>(
    text: &str,
    file: &str,
    e: serde_path_to_error::Error<E>,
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
/// private segments of [`toml::Spanned`]; `None` for the document itself.
pub(crate) fn dotted(path: &serde_path_to_error::Path) -> Option<String> {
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
pub(crate) fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// The text between `prefix` and the next backtick.
pub(crate) fn quoted_after<'m>(message: &'m str, prefix: &str) -> Option<&'m str> {
    let rest = message.strip_prefix(prefix)?;
    rest.split('`').next()
}

/// The full dotted key being written at byte `offset` of `text` (for errors
/// that carry no path, such as syntax errors): the table of the closest header
/// above, with array-of-tables indices, and the key of the line (or of the
/// multi-line value the line continues). A best effort on text that does not
/// parse; `None` at the top level outside any key.
pub(crate) fn key_at(text: &str, offset: usize) -> Option<String> {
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

pub(crate) fn join_key(table: &str, key: Option<&str>) -> Option<String> {
    match (table.is_empty(), key) {
        (_, None) if table.is_empty() => None,
        (_, None) => Some(table.to_string()),
        (true, Some(k)) => Some(k.to_string()),
        (false, Some(k)) => Some(format!("{table}.{k}")),
    }
}

/// A key as written (`a . "b"`) in dotted form (`a.b`).
pub(crate) fn clean_key(raw: &str) -> String {
    raw.split('.')
        .map(|p| p.trim().trim_matches(|c| c == '"' || c == '\''))
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join(".")
}

/// The resolved path of a table header, counting arrays of tables so that
/// `[[controller.channel]]` resolves to `controller[1].channel[0]`.
pub(crate) fn resolve_header(
    arrays: &mut Vec<(String, usize)>,
    inner: &str,
    is_array: bool,
) -> String {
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
pub(crate) fn outside_quotes(code: &str, mut f: impl FnMut(usize, char) -> bool) {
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
pub(crate) fn strip_comment(line: &str) -> &str {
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
pub(crate) fn bracket_balance(code: &str) -> i64 {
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
}
