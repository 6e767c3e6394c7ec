//! The figure model: a [`Figure`] is a title over a grid of [`Panel`]s; a
//! panel holds line [`Series`] (on a linear or a base-10 logarithmic x axis)
//! or grouped [`Bars`]. Nothing here draws; see [`super::backend`].

use super::fonts::fit_text;
use plotters::style::RGBColor;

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

    /// The title as drawn and its font size in pixels: 38 px at 1600 px
    /// width, smaller (down to 24 px) when it would not fit, and cut with `…`
    /// when it does not fit even then (see [`fit_text`]).
    pub fn fitted_title(&self) -> (String, f64) {
        let scale = self.size.0 as f64 / 1600.0;
        let width = self.size.0 as f64 - 40.0 * scale;
        fit_text(&self.title, width, 38.0 * scale, 24.0 * scale)
    }
}
