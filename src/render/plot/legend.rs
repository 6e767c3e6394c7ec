//! Legends: the one a panel draws inside its plot (at a fixed corner, or at
//! the place that covers the fewest data), and the strip a figure of several
//! panels draws under its title, listing each label once.

use super::fonts::FAMILY;
use super::geometry::clip_segment;
use super::model::{Content, Legend, LineKind, Panel};
use super::panel::{Chart, DrawResult, Frame};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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

/// What a panel's data cover, in axis units: line segments (a marker is a
/// segment of length 0) and bar boxes, as (lower left, upper right).
#[derive(Clone, Debug, Default)]
pub(super) struct Coverage {
    /// Segments of lines and markers.
    pub(super) segments: Vec<((f64, f64), (f64, f64))>,
    /// Boxes of bars (and their value labels).
    pub(super) boxes: Vec<((f64, f64), (f64, f64))>,
}

/// How a legend entry's sample is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Sample {
    Line(LineKind, u32),
    Block,
}

/// The legend entries of all panels, first occurrence of each label.
pub(super) fn legend_entries(panels: &[Panel]) -> Vec<(String, RGBColor, Sample)> {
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
pub(super) fn draw_legend_strip<DB: DrawingBackend>(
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

/// Where a panel's automatic legend goes: of [`AUTO_POSITIONS`], the one
/// whose box crosses the fewest segments, a bar counting as a thousand.
fn auto_legend_position<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart<'_, DB>,
    panel: &Panel,
    cover: &Coverage,
    f: &Frame,
) -> DrawResult<SeriesLabelPosition, DB> {
    let font = (FAMILY, f.px(21.0)).into_font();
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
    let box_w = (text_w + f.px(90.0)) as f64 / pw.max(1) as f64;
    let box_h = (labels.len() as u32 * f.px(27.0) + f.px(34.0)) as f64 / ph.max(1) as f64;
    let (xr, yr) = (f.xr, f.yr);
    let (sx, sy) = (xr.1 - xr.0, yr.1 - yr.0);
    let score = |fx: f64, fy: f64| {
        // Box corners in axis units (fy from the top).
        let x0 = xr.0 + (fx * (1.0 - box_w)) * sx;
        let x1 = x0 + box_w * sx;
        let y1 = yr.1 - (fy * (1.0 - box_h)) * sy;
        let y0 = y1 - box_h * sy;
        let hits_seg = cover
            .segments
            .iter()
            .filter(|(a, b)| clip_segment(*a, *b, (x0, x1), (y0, y1)).is_some())
            .count();
        let hits_box = cover
            .boxes
            .iter()
            .filter(|(a, b)| a.0 < x1 && b.0 > x0 && a.1 < y1 && b.1 > y0)
            .count();
        hits_seg + 1000 * hits_box
    };
    let best = (0..AUTO_POSITIONS.len())
        .min_by_key(|&i| score(AUTO_POSITIONS[i].1, AUTO_POSITIONS[i].2))
        .unwrap_or(0);
    Ok(auto_position(best))
}

/// Draws the legend of a panel inside its plot, at the panel's
/// [`Legend`] position.
pub(super) fn draw_panel_legend<'a, DB: DrawingBackend + 'a>(
    area: &DrawingArea<DB, Shift>,
    chart: &mut Chart<'a, DB>,
    panel: &Panel,
    cover: &Coverage,
    f: &Frame,
) -> DrawResult<(), DB> {
    let position = match panel.legend {
        Legend::UpperRight => SeriesLabelPosition::UpperRight,
        Legend::LowerRight => SeriesLabelPosition::LowerRight,
        Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
        Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
        Legend::Auto | Legend::None => auto_legend_position(area, chart, panel, cover, f)?,
    };
    chart
        .configure_series_labels()
        .position(position)
        .margin(f.px(12.0))
        .legend_area_size(f.px(54.0))
        .label_font((FAMILY, f.px(21.0)).into_font())
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(150, 150, 150))
        .draw()
}
