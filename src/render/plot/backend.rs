//! Drawing a [`Figure`] and writing it as PNG (plotters' bitmap backend) or
//! SVG (its SVG backend): the title, the shared legend strip, then each
//! panel in its cell of the grid.

use super::fonts::{register_fonts, FontError, FAMILY};
use super::legend::{draw_legend_strip, legend_entries};
use super::model::Figure;
use super::panel::draw_panel;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Why a figure cannot be drawn or written.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PlotError {
    /// The embedded font cannot be registered.
    #[error(transparent)]
    Font(#[from] FontError),
    /// Drawing or writing failed: the file (`fig07.png`, `fig07.svg`) and the
    /// backend's message.
    #[error("{file}: {message}")]
    Draw {
        /// The file being drawn.
        file: String,
        /// The backend's message.
        message: String,
    },
}

impl Figure {
    /// Writes the figure as a PNG file.
    pub fn write_png(&self, path: &Path) -> Result<(), PlotError> {
        register_fonts()?;
        let failed = |message: String| PlotError::Draw {
            file: path.display().to_string(),
            message,
        };
        let root = BitMapBackend::new(path, self.size).into_drawing_area();
        self.draw(&root).map_err(|e| failed(e.to_string()))?;
        root.present().map_err(|e| failed(e.to_string()))
    }

    /// The figure as an SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        register_fonts()?;
        let failed = |message: String| PlotError::Draw {
            file: format!("{}.svg", self.name),
            message,
        };
        let mut out = String::new();
        {
            let root = SVGBackend::with_string(&mut out, self.size).into_drawing_area();
            self.draw(&root).map_err(|e| failed(e.to_string()))?;
            root.present().map_err(|e| failed(e.to_string()))?;
        }
        Ok(out)
    }

    /// Draws the figure on `root`.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let scale = self.size.0 as f64 / 1600.0;
        let px = |v: f64| (v * scale).round().max(1.0) as u32;
        root.fill(&WHITE)?;
        let framed = root.margin(px(14.0), 0, 0, 0);
        let (title, size) = self.fitted_title();
        let body = framed.titled(&title, (FAMILY, size).into_font().color(&BLACK))?;
        let shared = self.panels.len() > 1;
        let body = if shared {
            let entries = legend_entries(&self.panels);
            draw_legend_strip(&body, &entries, scale)?
        } else {
            body
        };
        let rows = self.panels.len().div_ceil(self.columns).max(1);
        let cells = body.split_evenly((rows, self.columns));
        for (panel, cell) in self.panels.iter().zip(&cells) {
            draw_panel(cell, panel, scale, !shared)?;
        }
        Ok(())
    }
}
