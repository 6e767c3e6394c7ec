//! Reading an input file: its size limit, UTF-8, and TOML's line endings.

use super::error::ScenarioError;
use super::locate::{key_at, line_of};
use std::path::Path;

/// The largest input file accepted (bytes): 16 MiB.
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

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

/// TOML ends a line with LF or CRLF only: a carriage return not followed by a
/// line feed is refused with its line and column (editors of old Macs wrote
/// bare CRs; the parser would otherwise report a bare position).
pub(crate) fn bare_carriage_return(text: &str, file: &str) -> Result<(), ScenarioError> {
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
