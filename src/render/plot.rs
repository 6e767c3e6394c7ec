//! Figures of the reproduction report, drawn with plotters to PNG and SVG.
//!
//! A [`Figure`] is a title and a grid of [`Panel`]s; a panel holds line series
//! (on a linear or a base-10 logarithmic x axis) or grouped bars. Every panel
//! has a title, axis labels, a grid and a legend. Text is drawn with the DejaVu
//! Sans font compiled into the binary (`assets/fonts/`), so no system font or
//! fontconfig is needed; SVG output names the `sans-serif` family.
//!
//! Plotters does not clip lines to the plotting area, so series are clipped
//! here (Liang–Barsky), and long series are decimated for drawing with a
//! min/max-preserving rule ([`decimate`]) that keeps every peak visible.
//! Plotters' bitmap backend joins the segments of a wide line by intersecting
//! their offset edges, which, where a line turns back on itself (a chattering
//! input), puts a vertex far outside the plot; lines are therefore split at
//! such turns ([`split_at_reversals`]) and drawn as separate pieces. Titles
//! and panel captions are set in a smaller size when they would not fit the
//! width ([`fit_text`]), and cut with `…` only as a last resort.
//!
//! The parts: the figure model ([`model`]), fonts and text fitting
//! ([`fonts`]), axes and ticks (`ticks`), line geometry ([`geometry`]),
//! drawing a panel (`panel`) and its legends (`legend`), the PNG and SVG
//! backends ([`backend`]); the palette is here.

pub mod backend;
pub mod fonts;
pub mod geometry;
mod legend;
pub mod model;
mod panel;
mod ticks;

pub use backend::PlotError;
pub use fonts::{fit_text, register_fonts, FontError};
pub use geometry::{clip_polyline, decimate, split_at_reversals};
pub use model::{Axis, Bars, Content, Figure, Legend, LineKind, Panel, Series};

use plotters::style::RGBColor;

/// Most points drawn per series; longer series are decimated.
pub const MAX_DRAWN_POINTS: usize = 2000;

/// Colour of references and other signals shared by both controllers.
pub const SIGNAL_COLOR: RGBColor = RGBColor(40, 40, 40);
/// A second neutral colour (disturbances).
pub const ACCENT_COLOR: RGBColor = RGBColor(44, 140, 60);

/// The colour of a controller, keyed by its kind (`eso-smc`, `eso-pidsmc`,
/// …): the kind's own ([`crate::model::controller::ControllerKind::color`]).
pub fn controller_color(kind: &str) -> RGBColor {
    let kind = crate::model::controller::ControllerKind::parse(kind);
    kind.map_or(RGBColor(120, 120, 120), |k| {
        RGBColor(k.color()[0], k.color()[1], k.color()[2])
    })
}

/// `c` mixed with white: `f = 0` keeps it, `f = 1` gives white.
pub fn lighten(c: RGBColor, f: f64) -> RGBColor {
    let m = |v: u8| (v as f64 + (255.0 - v as f64) * f).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

/// `c` mixed with black: `f = 0` keeps it, `f = 1` gives black.
pub fn darken(c: RGBColor, f: f64) -> RGBColor {
    let m = |v: u8| (v as f64 * (1.0 - f)).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

#[cfg(test)]
mod tests {
    use super::fonts::text_width;
    use super::ticks::{fmt_decade, fmt_tick, linear_ticks, log_ticks};
    use super::*;

    #[test]
    fn decimation_keeps_extremes_and_ends() {
        let pts: Vec<(f64, f64)> = (0..10_001)
            .map(|k| {
                let t = k as f64 * 1e-3;
                (t, (7.0 * t).sin() + if k == 5003 { 3.0 } else { 0.0 })
            })
            .collect();
        let d = decimate(&pts, 2000);
        assert!(d.len() <= 2002, "{}", d.len());
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
        assert!(d.contains(&pts[5003]), "the spike survives");
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "x stays increasing");
    }

    #[test]
    fn clipping_splits_a_line_leaving_the_box() {
        let pts = [(0.0, 0.0), (1.0, 2.0), (2.0, 0.0), (3.0, 0.5)];
        let pieces = clip_polyline(&pts, (0.0, 3.0), (-1.0, 1.0));
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0], vec![(0.0, 0.0), (0.5, 1.0)]);
        assert_eq!(pieces[1], vec![(1.5, 1.0), (2.0, 0.0), (3.0, 0.5)]);
    }

    #[test]
    fn a_line_is_split_where_it_turns_back() {
        let pts: Vec<(f64, f64)> = (0..5).map(|i| (i as f64, (i % 2) as f64)).collect();
        // A zigzag a pixel wide and 400 pixels tall: every vertex turns back.
        let px: Vec<(i32, i32)> = (0..5).map(|i| (i, 400 * (i % 2))).collect();
        let pieces = split_at_reversals(&pts, &px);
        assert_eq!(pieces.len(), 4);
        assert!(pieces.iter().all(|p| p.len() == 2));
        assert_eq!(pieces[1], vec![pts[1], pts[2]]);
        // A gentle curve, with a repeated pixel, stays whole.
        let px = [(0, 0), (10, 1), (10, 1), (20, 3), (30, 6)];
        let pts: Vec<(f64, f64)> = px.iter().map(|&(x, y)| (x as f64, y as f64)).collect();
        assert_eq!(split_at_reversals(&pts, &px), vec![pts.clone()]);
        // A right angle is not a reversal.
        let px = [(0, 0), (10, 0), (10, 10)];
        let pts: Vec<(f64, f64)> = px.iter().map(|&(x, y)| (x as f64, y as f64)).collect();
        assert_eq!(split_at_reversals(&pts, &px).len(), 1);
    }

    #[test]
    fn long_titles_shrink_then_are_cut_to_fit() {
        register_fonts().unwrap();
        let short = "Figure 7: tracking error, case 1";
        assert_eq!(
            fit_text(short, 1560.0, 38.0, 24.0),
            (short.to_string(), 38.0)
        );
        let long = "Tracking error under hardware conditions: Second-order plant, case 3 \
                    signals, 1 kHz sampling, noise, 12-bit encoder, limits, 1-sample delay";
        let (text, size) = fit_text(long, 1560.0, 38.0, 24.0);
        assert_eq!(text, long);
        assert!((24.0..38.0).contains(&size), "{size}");
        assert!(text_width(&text, size) <= 1560.0);
        let (text, size) = fit_text(&long.repeat(3), 1560.0, 38.0, 24.0);
        assert_eq!(size, 24.0);
        assert!(
            text.ends_with('…') && text_width(&text, size) <= 1560.0,
            "{text}"
        );
    }

    #[test]
    fn ticks_are_round_numbers() {
        let (bold, _, dec) = linear_ticks(-0.013, 0.021, 6.0);
        assert_eq!(dec, 3);
        assert!(bold.contains(&0.0));
        assert_eq!(fmt_tick(-0.0, 2), "0.00");
        assert_eq!(fmt_decade(-1.0), "0.1");
        assert_eq!(fmt_decade(2.0), "100");
        assert_eq!(fmt_decade(2f64.log10() - 1.0), "0.2");
        assert_eq!(fmt_decade(5f64.log10()), "5");
        let (b, _) = log_ticks(0.25f64.log10(), 8f64.log10());
        let labels: Vec<String> = b.iter().map(|v| fmt_decade(*v)).collect();
        assert_eq!(labels, ["0.5", "1", "2", "5"]);
        let (b, l) = log_ticks(-1.0, 2.0);
        assert_eq!(b, vec![-1.0, 0.0, 1.0, 2.0]);
        assert_eq!(l.len(), 3 * 8);
    }
}
