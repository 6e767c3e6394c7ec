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

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use std::sync::OnceLock;

/// The embedded font (DejaVu Sans, Bitstream Vera licence, see `assets/fonts`).
static FONT: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/fonts/DejaVuSans.ttf"
));
/// The family every text element uses.
const FAMILY: &str = "sans-serif";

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

/// Registers the embedded font with plotters (once per process).
pub fn register_fonts() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        for family in [FAMILY, "serif", "monospace"] {
            for style in [FontStyle::Normal, FontStyle::Bold] {
                plotters::style::register_font(family, style, FONT)
                    .map_err(|_| "the embedded font cannot be read".to_string())?;
            }
        }
        Ok(())
    })
    .clone()
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineKind {
    /// A solid line.
    Solid,
    /// A dashed line.
    Dashed,
    /// A filled circle per point, no line.
    Markers,
}

/// One series of a line panel.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text; `None` keeps the series out of the legend.
    pub label: Option<String>,
    /// The points `(x, y)`, in data units (x not log-transformed).
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Line kind.
    pub kind: LineKind,
    /// Line width or marker radius, in pixels at 1600 px figure width.
    pub width: u32,
}

impl Series {
    /// A solid line.
    pub fn line(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: Some(label.into()),
            points,
            color,
            kind: LineKind::Solid,
            width: 3,
        }
    }

    /// A dashed line.
    pub fn dashed(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Series {
            kind: LineKind::Dashed,
            ..Series::line(label, color, points)
        }
    }

    /// Markers.
    pub fn markers(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Series {
            kind: LineKind::Markers,
            width: 9,
            ..Series::line(label, color, points)
        }
    }

    /// The same series with another width.
    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }
}

/// One bar per category of a bar panel.
#[derive(Clone, Debug)]
pub struct Bars {
    /// Legend text.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// One value per category; `None` leaves the slot empty.
    pub values: Vec<Option<f64>>,
}

/// The x axis of a line panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// Linear.
    Linear,
    /// Base-10 logarithmic (for frequencies); x values must be positive.
    Log10,
}

/// Where a panel's legend goes. Figures of several panels draw one shared
/// legend under the title instead.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Legend {
    /// The corner (or top/bottom middle) that covers the fewest data.
    Auto,
    /// Upper right corner.
    UpperRight,
    /// Lower right corner.
    LowerRight,
    /// Upper left corner.
    UpperLeft,
    /// Lower left corner.
    LowerLeft,
    /// No legend.
    None,
}

/// Candidate places of an automatic legend, in order of preference: the
/// box's anchor as fractions of the plotting area (x from the left, y from
/// the top). [`auto_position`] names them for plotters.
const AUTO_POSITIONS: [(u8, f64, f64); 6] = [
    (0, 1.0, 0.0),
    (1, 1.0, 1.0),
    (2, 0.0, 0.0),
    (3, 0.0, 1.0),
    (4, 0.5, 0.0),
    (5, 0.5, 1.0),
];

fn auto_position(i: usize) -> SeriesLabelPosition {
    match i {
        1 => SeriesLabelPosition::LowerRight,
        2 => SeriesLabelPosition::UpperLeft,
        3 => SeriesLabelPosition::LowerLeft,
        4 => SeriesLabelPosition::UpperMiddle,
        5 => SeriesLabelPosition::LowerMiddle,
        _ => SeriesLabelPosition::UpperRight,
    }
}

/// What a panel shows.
#[derive(Clone, Debug)]
pub enum Content {
    /// Line series.
    Lines(Vec<Series>),
    /// Grouped bars: one group per category, one bar per [`Bars`] in each.
    Bars {
        /// Category names (x axis).
        categories: Vec<String>,
        /// The bar series.
        bars: Vec<Bars>,
    },
}

/// One chart of a figure.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// x axis label, with units.
    pub x_label: String,
    /// y axis label, with units.
    pub y_label: String,
    /// x axis scale (line panels).
    pub x_axis: Axis,
    /// Fixed x range (data units); the data range when `None`.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; the padded data range when `None`.
    pub y_range: Option<(f64, f64)>,
    /// Legend position.
    pub legend: Legend,
    /// The data.
    pub content: Content,
}

impl Panel {
    /// A line panel with a linear x axis, automatic ranges and an automatic
    /// legend.
    pub fn lines(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        series: Vec<Series>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_axis: Axis::Linear,
            x_range: None,
            y_range: None,
            legend: Legend::Auto,
            content: Content::Lines(series),
        }
    }

    /// The same panel with a logarithmic x axis.
    pub fn log_x(mut self) -> Self {
        self.x_axis = Axis::Log10;
        self
    }

    /// The same panel with the legend at `legend`.
    pub fn legend(mut self, legend: Legend) -> Self {
        self.legend = legend;
        self
    }

    /// The same panel with a fixed y range.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// The same panel with a fixed x range.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }
}

/// A figure: a title over a grid of panels, filled row by row.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File stem (`fig07_case1_error`).
    pub name: String,
    /// Figure title.
    pub title: String,
    /// Panels, row by row.
    pub panels: Vec<Panel>,
    /// Number of columns of the grid.
    pub columns: usize,
    /// Size in pixels (PNG and SVG).
    pub size: (u32, u32),
}

impl Figure {
    /// A figure of `panels` stacked in one column, 1600 px wide.
    pub fn stacked(name: impl Into<String>, title: impl Into<String>, panels: Vec<Panel>) -> Self {
        let rows = panels.len().max(1) as u32;
        Figure {
            name: name.into(),
            title: title.into(),
            panels,
            columns: 1,
            size: (1600, 140 + 660 + 480 * (rows - 1)),
        }
    }

    /// A figure of `panels` in a grid of `columns` columns, 1600 px wide.
    pub fn grid(
        name: impl Into<String>,
        title: impl Into<String>,
        panels: Vec<Panel>,
        columns: usize,
    ) -> Self {
        let columns = columns.max(1);
        let rows = panels.len().div_ceil(columns).max(1) as u32;
        Figure {
            name: name.into(),
            title: title.into(),
            panels,
            columns,
            size: (1600, 110 + 460 * rows),
        }
    }

    /// Writes the figure as a PNG file.
    pub fn write_png(&self, path: &Path) -> Result<(), String> {
        register_fonts()?;
        let root = BitMapBackend::new(path, self.size).into_drawing_area();
        self.draw(&root)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        root.present()
            .map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The figure as an SVG document.
    pub fn to_svg(&self) -> Result<String, String> {
        register_fonts()?;
        let mut out = String::new();
        {
            let root = SVGBackend::with_string(&mut out, self.size).into_drawing_area();
            self.draw(&root)
                .map_err(|e| format!("{}.svg: {e}", self.name))?;
            root.present()
                .map_err(|e| format!("{}.svg: {e}", self.name))?;
        }
        Ok(out)
    }

    /// The title as drawn and its font size in pixels: 38 px at 1600 px
    /// width, smaller (down to 24 px) when it would not fit, and cut with `…`
    /// when it does not fit even then (see [`fit_text`]).
    pub fn fitted_title(&self) -> (String, f64) {
        let scale = self.size.0 as f64 / 1600.0;
        let width = self.size.0 as f64 - 40.0 * scale;
        fit_text(&self.title, width, 38.0 * scale, 24.0 * scale)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let scale = self.size.0 as f64 / 1600.0;
        let px = |v: f64| (v * scale).round().max(1.0) as u32;
        root.fill(&WHITE).map_err(err)?;
        let framed = root.margin(px(14.0), 0, 0, 0);
        let (title, size) = self.fitted_title();
        let body = framed
            .titled(&title, (FAMILY, size).into_font().color(&BLACK))
            .map_err(err)?;
        let shared = self.panels.len() > 1;
        let body = if shared {
            let entries = legend_entries(&self.panels);
            draw_legend_strip(&body, &entries, scale).map_err(err)?
        } else {
            body
        };
        let rows = self.panels.len().div_ceil(self.columns).max(1);
        let cells = body.split_evenly((rows, self.columns));
        for (panel, cell) in self.panels.iter().zip(&cells) {
            draw_panel(cell, panel, scale, !shared).map_err(err)?;
        }
        Ok(())
    }
}

/// How a legend entry's sample is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Sample {
    Line(LineKind, u32),
    Block,
}

/// The legend entries of all panels, first occurrence of each label.
fn legend_entries(panels: &[Panel]) -> Vec<(String, RGBColor, Sample)> {
    let mut out: Vec<(String, RGBColor, Sample)> = Vec::new();
    let mut push = |label: &str, color: RGBColor, sample: Sample| {
        if !out.iter().any(|e| e.0 == label) {
            out.push((label.to_string(), color, sample));
        }
    };
    for p in panels {
        match &p.content {
            Content::Lines(series) => {
                for s in series {
                    if let Some(l) = &s.label {
                        push(l, s.color, Sample::Line(s.kind, s.width));
                    }
                }
            }
            Content::Bars { bars, .. } => {
                for b in bars {
                    push(&b.label, b.color, Sample::Block);
                }
            }
        }
    }
    out
}

/// The sample of a legend entry centred vertically on `y`, starting at `x`,
/// `w` pixels wide.
fn draw_sample<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    w: i32,
    color: RGBColor,
    sample: Sample,
    scale: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let px = |v: f64| (v * scale).round().max(1.0) as u32;
    match sample {
        Sample::Block => area.draw(&Rectangle::new(
            [(x, y - px(10.0) as i32), (x + w, y + px(10.0) as i32)],
            color.filled(),
        )),
        Sample::Line(LineKind::Markers, r) => {
            let r = px(r as f64);
            area.draw(&Circle::new((x + w / 2, y), r, color.filled()))?;
            area.draw(&Circle::new((x + w / 2, y), r, BLACK.stroke_width(1)))
        }
        Sample::Line(kind, width) => {
            let style = color.stroke_width(px(width as f64));
            if kind == LineKind::Dashed {
                let dash = w / 4;
                for k in 0..3 {
                    let x0 = x + k * (dash + dash / 2);
                    area.draw(&PathElement::new(vec![(x0, y), (x0 + dash, y)], style))?;
                }
                Ok(())
            } else {
                area.draw(&PathElement::new(vec![(x, y), (x + w, y)], style))
            }
        }
    }
}

/// Draws the entries in centred rows under the title; returns the area left
/// below the strip.
fn draw_legend_strip<DB: DrawingBackend>(
    body: &DrawingArea<DB, Shift>,
    entries: &[(String, RGBColor, Sample)],
    scale: f64,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    if entries.is_empty() {
        return Ok(body.clone());
    }
    let px = |v: f64| (v * scale).round().max(1.0) as i32;
    let font = (FAMILY, px(22.0) as u32).into_font();
    let (width, _) = body.dim_in_pixel();
    let (sample_w, gap, spacing, margin) = (px(44.0), px(10.0), px(34.0), px(30.0));
    let row_h = px(34.0);
    // Lay out: rows of (entry index, width).
    let mut rows: Vec<Vec<(usize, i32)>> = vec![Vec::new()];
    let mut used = 0;
    for (i, e) in entries.iter().enumerate() {
        let (tw, _) = body.estimate_text_size(&e.0, &TextStyle::from(font.clone()))?;
        let w = sample_w + gap + tw as i32;
        let row = rows.last_mut().expect("one row");
        if !row.is_empty() && used + spacing + w > width as i32 - 2 * margin {
            rows.push(vec![(i, w)]);
            used = w;
        } else {
            used += if row.is_empty() { w } else { spacing + w };
            row.push((i, w));
        }
    }
    let strip_h = row_h * rows.len() as i32 + px(14.0);
    let (strip, rest) = body.split_vertically(strip_h as u32);
    let text_style = font.color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
    for (r, row) in rows.iter().enumerate() {
        let total: i32 = row.iter().map(|(_, w)| w).sum::<i32>() + spacing * (row.len() as i32 - 1);
        let mut x = (width as i32 - total) / 2;
        let y = px(6.0) + row_h * r as i32 + row_h / 2;
        for &(i, w) in row {
            let (label, color, sample) = &entries[i];
            draw_sample(&strip, (x, y), sample_w, *color, *sample, scale)?;
            strip.draw(&Text::new(
                label.clone(),
                (x + sample_w + gap, y),
                text_style.clone(),
            ))?;
            x += w + spacing;
        }
    }
    Ok(rest)
}

/// Width in pixels of `text` set in the embedded font at `size` px.
fn text_width(text: &str, size: f64) -> f64 {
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

/// Splits a polyline where it turns back sharply, so that each piece can be
/// drawn wide without the bitmap backend's joins shooting out of the plot.
/// `pixels` are the points in backend pixels (as plotters will draw them,
/// one per point); a vertex where the line turns by more than 120° (an inner
/// angle under 60°) ends one piece and starts the next. Repeated pixels are
/// skipped when measuring the turn, as the backend skips them.
pub fn split_at_reversals(points: &[(f64, f64)], pixels: &[(i32, i32)]) -> Vec<Vec<(f64, f64)>> {
    let n = points.len().min(pixels.len());
    let mut pieces = Vec::new();
    let mut start = 0;
    // The last two points with distinct pixels.
    let (mut a, mut b): (Option<usize>, Option<usize>) = (None, None);
    for i in 0..n {
        let q = pixels[i];
        if b.is_some_and(|b| pixels[b] == q) {
            continue;
        }
        if let (Some(a), Some(b)) = (a, b) {
            let (pa, pb) = (pixels[a], pixels[b]);
            let u = ((pb.0 - pa.0) as f64, (pb.1 - pa.1) as f64);
            let v = ((q.0 - pb.0) as f64, (q.1 - pb.1) as f64);
            let cos = (u.0 * v.0 + u.1 * v.1) / (u.0.hypot(u.1) * v.0.hypot(v.1));
            if cos < -0.5 {
                // End the piece at the vertex (and its repeats); the next
                // piece starts there.
                pieces.push(points[start..i].to_vec());
                start = i - 1;
            }
        }
        a = b;
        b = Some(i);
    }
    if n > start + 1 {
        pieces.push(points[start..n].to_vec());
    }
    pieces
}

/// Keeps at most about `max_points` of a series (x increasing): the first and
/// last points and, in each of `max_points / 2` equal index buckets, the
/// minimum and the maximum in index order. Peaks and the envelope survive.
pub fn decimate(points: &[(f64, f64)], max_points: usize) -> Vec<(f64, f64)> {
    let n = points.len();
    if n <= max_points.max(4) {
        return points.to_vec();
    }
    let buckets = (max_points / 2).max(2);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    out.push(points[0]);
    for b in 0..buckets {
        let lo = (1 + b * (n - 2) / buckets).max(1);
        let hi = (1 + (b + 1) * (n - 2) / buckets).min(n - 1);
        if lo >= hi {
            continue;
        }
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if points[i].1 < points[imin].1 {
                imin = i;
            }
            if points[i].1 > points[imax].1 {
                imax = i;
            }
        }
        let (a, b) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push(points[a]);
        if b != a {
            out.push(points[b]);
        }
    }
    out.push(points[n - 1]);
    out
}

/// The segment `a`–`b` clipped to the box, or `None` when it is outside
/// (Liang–Barsky).
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
    Some((at(t0), at(t1)))
}

/// The polyline clipped to the box, as the pieces that remain inside.
/// Non-finite points break the line.
pub fn clip_polyline(
    points: &[(f64, f64)],
    xr: (f64, f64),
    yr: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    if points.len() == 1 && finite(&points[0]) {
        let p = points[0];
        if p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1 {
            return vec![vec![p]];
        }
    }
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let clipped = if finite(&a) && finite(&b) {
            clip_segment(a, b, xr, yr)
        } else {
            None
        };
        match clipped {
            Some((ca, cb)) => {
                if current.last() != Some(&ca) {
                    if current.len() > 1 {
                        pieces.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(ca);
                }
                current.push(cb);
            }
            None => {
                if current.len() > 1 {
                    pieces.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() > 1 {
        pieces.push(current);
    }
    pieces
}

/// A "nice" tick step for a span: 1, 2 or 5 times a power of ten, giving
/// about `target` intervals.
fn nice_step(span: f64, target: f64) -> f64 {
    let raw = span / target;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let m = if f < 1.5 {
        1.0
    } else if f < 3.5 {
        2.0
    } else if f < 7.5 {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// Ticks of a linear axis: (bold points, light points, decimals of labels).
fn linear_ticks(lo: f64, hi: f64, target: f64) -> (Vec<f64>, Vec<f64>, usize) {
    let step = nice_step(hi - lo, target);
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let mut bold = Vec::new();
    let mut k = (lo / step).ceil();
    while k * step <= hi + step * 1e-9 {
        let v = k * step;
        bold.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
        k += 1.0;
    }
    let minor = step / 5.0;
    let mut light = Vec::new();
    let mut k = (lo / minor).ceil();
    while k * minor <= hi + minor * 1e-9 {
        light.push(k * minor);
        k += 1.0;
    }
    (bold, light, decimals)
}

/// Ticks of a log axis in log10 units: decades bold, 2…9 light. An axis that
/// spans fewer than three decade ticks also labels 2 and 5 times each decade.
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let mut bold = Vec::new();
    let mut light = Vec::new();
    let mut d = lo.floor() as i32;
    while (d as f64) <= hi + 1e-9 {
        if d as f64 >= lo - 1e-9 {
            bold.push(d as f64);
        }
        for m in 2..10 {
            let v = d as f64 + (m as f64).log10();
            if v >= lo && v <= hi {
                light.push(v);
            }
        }
        d += 1;
    }
    if bold.len() < 3 {
        let (two, five) = (2f64.log10(), 5f64.log10());
        let promoted: Vec<f64> = light
            .iter()
            .copied()
            .filter(|v| {
                let f = v - v.floor();
                (f - two).abs() < 1e-9 || (f - five).abs() < 1e-9
            })
            .collect();
        light.retain(|v| !promoted.contains(v));
        bold.extend(promoted);
        bold.sort_by(f64::total_cmp);
    }
    (bold, light)
}

/// A linear f64 axis with given bold (labelled) and light grid points.
#[derive(Clone, Debug)]
struct Ticked {
    lo: f64,
    hi: f64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ranged for Ticked {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        if self.hi == self.lo {
            return (limit.0 + limit.1) / 2;
        }
        let f = (v - self.lo) / (self.hi - self.lo);
        let px = limit.0 as f64 + f * (limit.1 - limit.0) as f64;
        px.round().clamp(-1e7, 1e7) as i32
    }

    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Label of a tick: fixed decimals, no "-0".
fn fmt_tick(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// Label of a log tick `10^v` (a decade, or 2 or 5 times one).
fn fmt_decade(v: f64) -> String {
    let d = v.floor() as i32;
    let m = 10f64.powf(v - d as f64).round();
    if d >= 0 {
        format!("{}", m * 10f64.powi(d))
    } else {
        format!("{:.*}", (-d) as usize, m * 10f64.powi(d))
    }
}

/// The data range of the finite values, padded by 5 % (a unit span around a
/// constant).
fn padded_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo <= 1e-12 * (1.0 + lo.abs()) {
        let h = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - h, hi + h);
    }
    let p = (hi - lo) * pad;
    (lo - p, hi + p)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    scale: f64,
    own_legend: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let px = |v: f64| (v * scale).round().max(1.0) as u32;
    let log = panel.x_axis == Axis::Log10;
    let tx = |x: f64| if log { x.log10() } else { x };

    // Ranges (x in axis units: log10 for a log axis).
    let (xr, yr) = match &panel.content {
        Content::Lines(series) => {
            let xs = series.iter().flat_map(|s| s.points.iter().map(|p| tx(p.0)));
            let xr = match panel.x_range {
                Some((a, b)) => (tx(a), tx(b)),
                None => padded_range(xs, 0.0),
            };
            let yr = match panel.y_range {
                Some(r) => r,
                None => padded_range(
                    series.iter().flat_map(|s| {
                        s.points
                            .iter()
                            .filter(|p| tx(p.0) >= xr.0 && tx(p.0) <= xr.1)
                            .map(|p| p.1)
                    }),
                    0.06,
                ),
            };
            (xr, yr)
        }
        Content::Bars { categories, bars } => {
            let n = categories.len().max(1) as f64;
            let top = bars
                .iter()
                .flat_map(|b| b.values.iter().flatten().copied())
                .fold(0.0f64, f64::max);
            let top = if top > 0.0 { top * 1.15 } else { 1.0 };
            ((-0.5, n - 0.5), panel.y_range.unwrap_or((0.0, top)))
        }
    };

    let (xbold, xlight, xdec) = match (&panel.content, log) {
        (Content::Bars { categories, .. }, _) => {
            ((0..categories.len()).map(|i| i as f64).collect(), vec![], 0)
        }
        (_, true) => {
            let (b, l) = log_ticks(xr.0, xr.1);
            (b, l, 0)
        }
        (_, false) => linear_ticks(xr.0, xr.1, 10.0),
    };
    let (ybold, ylight, ydec) = linear_ticks(yr.0, yr.1, 6.0);
    let xrange = Ticked {
        lo: xr.0,
        hi: xr.1,
        bold: xbold,
        light: xlight,
    };
    let yrange = Ticked {
        lo: yr.0,
        hi: yr.1,
        bold: ybold,
        light: ylight,
    };

    let y_label_width = {
        let widest = [yr.0, yr.1]
            .iter()
            .map(|v| fmt_tick(*v, ydec).len())
            .max()
            .unwrap_or(4);
        px(60.0 + 14.0 * widest as f64)
    };
    let (caption, caption_px) = fit_text(
        &panel.title,
        area.dim_in_pixel().0 as f64 - 44.0 * scale,
        28.0 * scale,
        20.0 * scale,
    );
    let mut chart = ChartBuilder::on(area)
        .caption(&caption, (FAMILY, caption_px).into_font())
        .margin_top(px(6.0))
        .margin_bottom(px(10.0))
        .margin_left(px(14.0))
        .margin_right(px(30.0))
        .x_label_area_size(px(72.0))
        .y_label_area_size(y_label_width)
        .build_cartesian_2d(xrange, yrange)?;

    let categories: Vec<String> = match &panel.content {
        Content::Bars { categories, .. } => categories.clone(),
        Content::Lines(_) => Vec::new(),
    };
    let x_fmt = |v: &f64| -> String {
        if !categories.is_empty() {
            categories
                .get(v.round().max(0.0) as usize)
                .cloned()
                .unwrap_or_default()
        } else if log {
            fmt_decade(*v)
        } else {
            fmt_tick(*v, xdec)
        }
    };
    let y_fmt = |v: &f64| fmt_tick(*v, ydec);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style((FAMILY, px(21.0)).into_font())
        .axis_desc_style((FAMILY, px(24.0)).into_font())
        .bold_line_style(RGBColor(200, 200, 200).stroke_width(px(1.0)))
        .light_line_style(RGBColor(236, 236, 236).stroke_width(px(1.0)))
        .axis_style(BLACK.stroke_width(px(2.0)));
    if !categories.is_empty() {
        mesh.disable_x_mesh();
    }
    mesh.draw()?;

    let show_legend = own_legend && panel.legend != Legend::None;
    // What the data cover, for placing an automatic legend: segments and
    // boxes in axis units.
    let mut segments: Vec<((f64, f64), (f64, f64))> = Vec::new();
    let mut boxes: Vec<((f64, f64), (f64, f64))> = Vec::new();
    match &panel.content {
        Content::Lines(series) => {
            for s in series {
                let pts: Vec<(f64, f64)> = s.points.iter().map(|p| (tx(p.0), p.1)).collect();
                let style = s.color.stroke_width(px(s.width as f64));
                let label = s.label.as_deref().filter(|_| show_legend);
                if s.kind == LineKind::Markers {
                    let r = px(s.width as f64);
                    let inside: Vec<(f64, f64)> = pts
                        .into_iter()
                        .filter(|p| {
                            p.0.is_finite()
                                && p.1.is_finite()
                                && p.0 >= xr.0
                                && p.0 <= xr.1
                                && p.1 >= yr.0
                                && p.1 <= yr.1
                        })
                        .collect();
                    segments.extend(inside.iter().map(|&p| (p, p)));
                    let color = s.color;
                    let ann = chart.draw_series(inside.into_iter().map(|p| {
                        EmptyElement::at(p)
                            + Circle::new((0, 0), r, color.filled())
                            + Circle::new((0, 0), r, BLACK.stroke_width(px(1.5)))
                    }))?;
                    if let Some(l) = label {
                        ann.label(l).legend(move |(x, y)| {
                            EmptyElement::at((x + 18, y))
                                + Circle::new((0, 0), r, color.filled())
                                + Circle::new((0, 0), r, BLACK.stroke_width(1))
                        });
                    }
                    continue;
                }
                let pts = decimate(&pts, MAX_DRAWN_POINTS);
                let mut labelled = false;
                let pieces = clip_polyline(&pts, xr, yr).into_iter().flat_map(|piece| {
                    let pixels: Vec<(i32, i32)> =
                        piece.iter().map(|p| chart.backend_coord(p)).collect();
                    split_at_reversals(&piece, &pixels)
                });
                for piece in pieces.collect::<Vec<_>>() {
                    segments.extend(piece.windows(2).map(|w| (w[0], w[1])));
                    let ann = match s.kind {
                        LineKind::Dashed => chart.draw_series(DashedLineSeries::new(
                            piece,
                            px(14.0),
                            px(8.0),
                            style,
                        ))?,
                        _ => chart.draw_series(LineSeries::new(piece, style))?,
                    };
                    if let (Some(l), false) = (label, labelled) {
                        labelled = true;
                        let dashed = s.kind == LineKind::Dashed;
                        let unit = px(1.0) as i32;
                        ann.label(l).legend(move |(x, y)| {
                            let seg = |a: i32, b: i32| {
                                PathElement::new(vec![(x + a * unit, y), (x + b * unit, y)], style)
                            };
                            if dashed {
                                EmptyElement::at((0, 0)) + seg(0, 10) + seg(15, 25) + seg(30, 40)
                            } else {
                                EmptyElement::at((0, 0)) + seg(0, 14) + seg(13, 27) + seg(26, 40)
                            }
                        });
                    }
                }
            }
        }
        Content::Bars { categories, bars } => {
            let m = bars.len().max(1) as f64;
            let group = 0.8;
            let w = group / m;
            for (j, b) in bars.iter().enumerate() {
                let color = b.color;
                let rects: Vec<_> = b
                    .values
                    .iter()
                    .enumerate()
                    .take(categories.len())
                    .filter_map(|(i, v)| v.map(|v| (i, v)))
                    .map(|(i, v)| {
                        let x0 = i as f64 - group / 2.0 + j as f64 * w + 0.08 * w;
                        let x1 = x0 + 0.84 * w;
                        (x0, x1, v)
                    })
                    .collect();
                boxes.extend(
                    rects
                        .iter()
                        .map(|&(x0, x1, v)| ((x0, 0.0), (x1, v + 0.1 * (yr.1 - yr.0)))),
                );
                let ann = chart.draw_series(rects.iter().map(|&(x0, x1, v)| {
                    Rectangle::new([(x0, 0.0), (x1, v.min(yr.1))], color.filled())
                }))?;
                if show_legend {
                    let unit = px(1.0) as i32;
                    ann.label(b.label.as_str()).legend(move |(x, y)| {
                        Rectangle::new(
                            [(x, y - 9 * unit), (x + 36 * unit, y + 9 * unit)],
                            color.filled(),
                        )
                    });
                }
                let font = (FAMILY, px(20.0))
                    .into_font()
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Center, VPos::Bottom));
                chart.draw_series(rects.iter().map(|&(x0, x1, v)| {
                    Text::new(
                        format_bar_value(v),
                        (0.5 * (x0 + x1), v.min(yr.1)),
                        font.clone(),
                    )
                }))?;
            }
        }
    }
    if !show_legend {
        return Ok(());
    }

    let font = (FAMILY, px(21.0)).into_font();
    let position = match panel.legend {
        Legend::UpperRight => SeriesLabelPosition::UpperRight,
        Legend::LowerRight => SeriesLabelPosition::LowerRight,
        Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
        Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
        Legend::Auto | Legend::None => {
            // The legend box in fractions of the plotting area.
            let labels = legend_entries(std::slice::from_ref(panel));
            let mut text_w = 0u32;
            for (l, _, _) in &labels {
                text_w = text_w.max(
                    area.estimate_text_size(l, &TextStyle::from(font.clone()))?
                        .0,
                );
            }
            let (pw, ph) = chart.plotting_area().dim_in_pixel();
            let box_w = (text_w + px(90.0)) as f64 / pw.max(1) as f64;
            let box_h = (labels.len() as u32 * px(27.0) + px(34.0)) as f64 / ph.max(1) as f64;
            let (sx, sy) = (xr.1 - xr.0, yr.1 - yr.0);
            let score = |fx: f64, fy: f64| {
                // Box corners in axis units (fy from the top).
                let x0 = xr.0 + (fx * (1.0 - box_w)) * sx;
                let x1 = x0 + box_w * sx;
                let y1 = yr.1 - (fy * (1.0 - box_h)) * sy;
                let y0 = y1 - box_h * sy;
                let hits_seg = segments
                    .iter()
                    .filter(|(a, b)| clip_segment(*a, *b, (x0, x1), (y0, y1)).is_some())
                    .count();
                let hits_box = boxes
                    .iter()
                    .filter(|(a, b)| a.0 < x1 && b.0 > x0 && a.1 < y1 && b.1 > y0)
                    .count();
                hits_seg + 1000 * hits_box
            };
            let best = (0..AUTO_POSITIONS.len())
                .min_by_key(|&i| score(AUTO_POSITIONS[i].1, AUTO_POSITIONS[i].2))
                .unwrap_or(0);
            auto_position(best)
        }
    };
    chart
        .configure_series_labels()
        .position(position)
        .margin(px(12.0))
        .legend_area_size(px(54.0))
        .label_font(font)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(150, 150, 150))
        .draw()?;
    Ok(())
}

/// A bar's value label: four significant digits.
fn format_bar_value(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}

#[cfg(test)]
mod tests {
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
