//! The embedded font and text fitting. Text is drawn with the DejaVu Sans
//! font compiled into the binary (`assets/fonts/`), so no system font or
//! fontconfig is needed; SVG output names the `sans-serif` family.

use plotters::style::{FontStyle, IntoFont};
use std::sync::OnceLock;

/// The embedded font (DejaVu Sans, Bitstream Vera licence, see `assets/fonts`).
static FONT: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/fonts/DejaVuSans.ttf"
));
/// The family every text element uses.
pub(super) const FAMILY: &str = "sans-serif";

/// The embedded font cannot be registered with plotters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the embedded font cannot be read")]
pub struct FontError;

/// Registers the embedded font with plotters (once per process).
pub fn register_fonts() -> Result<(), FontError> {
    static DONE: OnceLock<Result<(), FontError>> = OnceLock::new();
    *DONE.get_or_init(|| {
        for family in [FAMILY, "serif", "monospace"] {
            for style in [FontStyle::Normal, FontStyle::Bold] {
                plotters::style::register_font(family, style, FONT).map_err(|_| FontError)?;
            }
        }
        Ok(())
    })
}

/// Width in pixels of `text` set in the embedded font at `size` px.
pub(super) fn text_width(text: &str, size: f64) -> f64 {
    if register_fonts().is_err() {
        // No font: a generous estimate (0.6 em per character).
        return 0.6 * size * text.chars().count() as f64;
    }
    (FAMILY, size)
        .into_font()
        .box_size(text)
        .map_or(0.6 * size * text.chars().count() as f64, |(w, _)| w as f64)
}

/// `text` fitted to `width` pixels: at `size` px when it fits, else at the
/// size that makes it fit but not below `min_size`; at `min_size` a text that
/// is still too wide is cut at a word (or character) boundary and ends with
/// `…`. Returns the text and its size.
pub fn fit_text(text: &str, width: f64, size: f64, min_size: f64) -> (String, f64) {
    let w = text_width(text, size);
    if w <= width {
        return (text.to_string(), size);
    }
    let shrunk = (size * width / w).floor();
    if shrunk >= min_size && text_width(text, shrunk) <= width {
        return (text.to_string(), shrunk);
    }
    let chars: Vec<char> = text.chars().collect();
    let mut n = chars.len();
    while n > 0 {
        n -= 1;
        let head: String = chars[..n].iter().collect();
        let cut = match head.rfind(' ') {
            Some(i) if i > n / 2 => head[..i].trim_end().to_string(),
            _ => head.trim_end().to_string(),
        };
        let candidate = format!("{}…", cut.trim_end_matches([',', ';', ':']));
        if text_width(&candidate, min_size) <= width {
            return (candidate, min_size);
        }
    }
    ("…".to_string(), min_size)
}
