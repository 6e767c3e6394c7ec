//! Drawing one [`Panel`]: its ranges and axes, its mesh, its data (lines,
//! markers or bars) and its own legend.

use super::fonts::{fit_text, FAMILY};
use super::geometry::{clip_polyline, decimate, split_at_reversals};
use super::legend::{draw_panel_legend, Coverage};
use super::model::{Axis, Bars, Content, Legend, LineKind, Panel, Series};
use super::ticks::{fmt_decade, fmt_tick, linear_ticks, log_ticks, padded_range, Ticked};
use super::MAX_DRAWN_POINTS;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The chart of a panel: both axes with their own ticks.
pub(super) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Ticked, Ticked>>;

/// A drawing error of backend `DB`.
pub(super) type DrawResult<T, DB> =
    Result<T, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// How a panel is laid out on its axes: ranges in axis units (x in log10 for
/// a log axis) and the figure's scale (1 at 1600 px width).
#[derive(Clone, Copy, Debug)]
pub(super) struct Frame {
    /// x range, axis units.
    pub(super) xr: (f64, f64),
    /// y range.
    pub(super) yr: (f64, f64),
    /// Pixels per pixel at 1600 px figure width.
    pub(super) scale: f64,
    /// Whether the x axis is logarithmic.
    log: bool,
}

impl Frame {
    /// `v` pixels at 1600 px width, scaled and at least 1.
    pub(super) fn px(&self, v: f64) -> u32 {
        (v * self.scale).round().max(1.0) as u32
    }

    /// An x value in axis units.
    fn tx(&self, x: f64) -> f64 {
        if self.log {
            x.log10()
        } else {
            x
        }
    }

    /// The points of `s` in axis units.
    fn axis_points(&self, s: &Series) -> Vec<(f64, f64)> {
        s.points.iter().map(|p| (self.tx(p.0), p.1)).collect()
    }

    /// Whether `p` (axis units) is finite and inside both ranges.
    fn contains(&self, p: (f64, f64)) -> bool {
        p.0.is_finite()
            && p.1.is_finite()
            && p.0 >= self.xr.0
            && p.0 <= self.xr.1
            && p.1 >= self.yr.0
            && p.1 <= self.yr.1
    }
}

/// The panel's ranges in axis units: the fixed ones, else the data's (y
/// padded by 6 %, over the points inside the x range); bars span their
/// categories and reach 15 % above the tallest.
fn frame(panel: &Panel, scale: f64) -> Frame {
    let log = panel.x_axis == Axis::Log10;
    let mut f = Frame {
        xr: (0.0, 0.0),
        yr: (0.0, 0.0),
        scale,
        log,
    };
    let (xr, yr) = match &panel.content {
        Content::Lines(series) => {
            let xs = series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| f.tx(p.0)));
            let xr = match panel.x_range {
                Some((a, b)) => (f.tx(a), f.tx(b)),
                None => padded_range(xs, 0.0),
            };
            let yr = match panel.y_range {
                Some(r) => r,
                None => padded_range(
                    series.iter().flat_map(|s| {
                        s.points
                            .iter()
                            .filter(|p| f.tx(p.0) >= xr.0 && f.tx(p.0) <= xr.1)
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
    f.xr = xr;
    f.yr = yr;
    f
}

/// The two axes with their ticks, and the decimals of the x and y labels.
fn axes(panel: &Panel, f: &Frame) -> (Ticked, Ticked, usize, usize) {
    let (xbold, xlight, xdec) = match (&panel.content, f.log) {
        (Content::Bars { categories, .. }, _) => {
            ((0..categories.len()).map(|i| i as f64).collect(), vec![], 0)
        }
        (_, true) => {
            let (b, l) = log_ticks(f.xr.0, f.xr.1);
            (b, l, 0)
        }
        (_, false) => linear_ticks(f.xr.0, f.xr.1, 10.0),
    };
    let (ybold, ylight, ydec) = linear_ticks(f.yr.0, f.yr.1, 6.0);
    let x = Ticked {
        lo: f.xr.0,
        hi: f.xr.1,
        bold: xbold,
        light: xlight,
    };
    let y = Ticked {
        lo: f.yr.0,
        hi: f.yr.1,
        bold: ybold,
        light: ylight,
    };
    (x, y, xdec, ydec)
}

/// The category names of a bar panel (empty for lines).
fn categories(panel: &Panel) -> Vec<String> {
    match &panel.content {
        Content::Bars { categories, .. } => categories.clone(),
        Content::Lines(_) => Vec::new(),
    }
}

/// The chart of the panel on `area`: its caption fitted to the width, its
/// margins, and room for the widest y label.
fn build_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    panel: &Panel,
    f: &Frame,
    (x, y, ydec): (Ticked, Ticked, usize),
) -> DrawResult<Chart<'a, DB>, DB> {
    let y_label_width = {
        let widest = [f.yr.0, f.yr.1]
            .iter()
            .map(|v| fmt_tick(*v, ydec).len())
            .max()
            .unwrap_or(4);
        f.px(60.0 + 14.0 * widest as f64)
    };
    let (caption, caption_px) = fit_text(
        &panel.title,
        area.dim_in_pixel().0 as f64 - 44.0 * f.scale,
        28.0 * f.scale,
        20.0 * f.scale,
    );
    ChartBuilder::on(area)
        .caption(&caption, (FAMILY, caption_px).into_font())
        .margin_top(f.px(6.0))
        .margin_bottom(f.px(10.0))
        .margin_left(f.px(14.0))
        .margin_right(f.px(30.0))
        .x_label_area_size(f.px(72.0))
        .y_label_area_size(y_label_width)
        .build_cartesian_2d(x, y)
}

/// The grid, the axes and their labels (category names on a bar panel,
/// `10^k` values on a log axis).
fn draw_mesh<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    panel: &Panel,
    f: &Frame,
    (xdec, ydec): (usize, usize),
) -> DrawResult<(), DB> {
    let categories = categories(panel);
    let log = f.log;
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
        .label_style((FAMILY, f.px(21.0)).into_font())
        .axis_desc_style((FAMILY, f.px(24.0)).into_font())
        .bold_line_style(RGBColor(200, 200, 200).stroke_width(f.px(1.0)))
        .light_line_style(RGBColor(236, 236, 236).stroke_width(f.px(1.0)))
        .axis_style(BLACK.stroke_width(f.px(2.0)));
    if !categories.is_empty() {
        mesh.disable_x_mesh();
    }
    mesh.draw()
}

/// A chart being drawn on: the panel's frame, and what its data cover so
/// far (for placing an automatic legend).
struct Plot<'c, 'a, DB: DrawingBackend> {
    chart: &'c mut Chart<'a, DB>,
    f: &'c Frame,
    cover: Coverage,
}

impl<'a, DB: DrawingBackend + 'a> Plot<'_, 'a, DB> {
    /// A series drawn as markers: a filled circle with a black rim per point
    /// inside the plot.
    fn markers(&mut self, s: &Series, label: Option<&str>) -> DrawResult<(), DB> {
        let (chart, f, cover) = (&mut *self.chart, self.f, &mut self.cover);
        let pts = f.axis_points(s);
        let r = f.px(s.width as f64);
        let inside: Vec<(f64, f64)> = pts.into_iter().filter(|p| f.contains(*p)).collect();
        cover.segments.extend(inside.iter().map(|&p| (p, p)));
        let color = s.color;
        let rim = f.px(1.5);
        let ann = chart.draw_series(inside.into_iter().map(|p| {
            EmptyElement::at(p)
                + Circle::new((0, 0), r, color.filled())
                + Circle::new((0, 0), r, BLACK.stroke_width(rim))
        }))?;
        if let Some(l) = label {
            ann.label(l).legend(move |(x, y)| {
                EmptyElement::at((x + 18, y))
                    + Circle::new((0, 0), r, color.filled())
                    + Circle::new((0, 0), r, BLACK.stroke_width(1))
            });
        }
        Ok(())
    }

    /// A series drawn as a solid or dashed line: decimated, clipped to the plot
    /// and split where it turns back; the first piece carries the legend entry.
    fn line(&mut self, s: &Series, label: Option<&str>) -> DrawResult<(), DB> {
        let (chart, f, cover) = (&mut *self.chart, self.f, &mut self.cover);
        let pts = f.axis_points(s);
        let style = s.color.stroke_width(f.px(s.width as f64));
        let pts = decimate(&pts, MAX_DRAWN_POINTS);
        let mut labelled = false;
        let pieces = clip_polyline(&pts, f.xr, f.yr)
            .into_iter()
            .flat_map(|piece| {
                let pixels: Vec<(i32, i32)> =
                    piece.iter().map(|p| chart.backend_coord(p)).collect();
                split_at_reversals(&piece, &pixels)
            });
        for piece in pieces.collect::<Vec<_>>() {
            cover
                .segments
                .extend(piece.windows(2).map(|w| (w[0], w[1])));
            let ann = match s.kind {
                LineKind::Dashed => {
                    chart.draw_series(DashedLineSeries::new(piece, f.px(14.0), f.px(8.0), style))?
                }
                _ => chart.draw_series(LineSeries::new(piece, style))?,
            };
            if let (Some(l), false) = (label, labelled) {
                labelled = true;
                let dashed = s.kind == LineKind::Dashed;
                let unit = f.px(1.0) as i32;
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
        Ok(())
    }

    /// Every series of a line panel, in order.
    fn series(&mut self, series: &[Series], show_legend: bool) -> DrawResult<(), DB> {
        for s in series {
            let label = s.label.as_deref().filter(|_| show_legend);
            if s.kind == LineKind::Markers {
                self.markers(s, label)?;
            } else {
                self.line(s, label)?;
            }
        }
        Ok(())
    }

    /// The bars of a bar panel: one group per category, one bar per [`Bars`]
    /// in each, each labelled with its value.
    fn bars(
        &mut self,
        categories: &[String],
        bars: &[Bars],
        show_legend: bool,
    ) -> DrawResult<(), DB> {
        let (chart, f, cover) = (&mut *self.chart, self.f, &mut self.cover);
        let yr = f.yr;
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
            cover.boxes.extend(
                rects
                    .iter()
                    .map(|&(x0, x1, v)| ((x0, 0.0), (x1, v + 0.1 * (yr.1 - yr.0)))),
            );
            let ann = chart.draw_series(rects.iter().map(|&(x0, x1, v)| {
                Rectangle::new([(x0, 0.0), (x1, v.min(yr.1))], color.filled())
            }))?;
            if show_legend {
                let unit = f.px(1.0) as i32;
                ann.label(b.label.as_str()).legend(move |(x, y)| {
                    Rectangle::new(
                        [(x, y - 9 * unit), (x + 36 * unit, y + 9 * unit)],
                        color.filled(),
                    )
                });
            }
            let font = (FAMILY, f.px(20.0))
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
        Ok(())
    }
}

/// Draws `panel` on `area`; `own_legend` draws its legend inside the plot
/// (a figure of several panels draws one shared legend instead).
pub(super) fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    scale: f64,
    own_legend: bool,
) -> DrawResult<(), DB> {
    let f = frame(panel, scale);
    let (x, y, xdec, ydec) = axes(panel, &f);
    let mut chart = build_chart(area, panel, &f, (x, y, ydec))?;
    draw_mesh(&mut chart, panel, &f, (xdec, ydec))?;
    let show_legend = own_legend && panel.legend != Legend::None;
    let mut plot = Plot {
        chart: &mut chart,
        f: &f,
        cover: Coverage::default(),
    };
    match &panel.content {
        Content::Lines(series) => plot.series(series, show_legend)?,
        Content::Bars { categories, bars } => plot.bars(categories, bars, show_legend)?,
    }
    if !show_legend {
        return Ok(());
    }
    let cover = plot.cover;
    draw_panel_legend(area, &mut chart, panel, &cover, &f)
}

/// A bar's value label: four significant digits.
fn format_bar_value(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}
