//! A report suite's figures, each declared once: its file stem, the caption
//! the report shows it with, and how it is built from the suite's results.
//!
//! A suite lists its [`FigureDef`]s in one array; it builds every figure of
//! the array ([`FigureDef::build`]) and its report places each where it
//! belongs ([`FigureDef::show`]), so a figure's name is typed once.

use crate::render::plot::Figure;
use crate::render::report::Document;

/// One figure of a suite whose results are an `I`.
pub struct FigureDef<I: ?Sized> {
    /// The file stem (`fig07_case1_error`), or the part of it after the run's
    /// prefix for a figure drawn once per run.
    pub name: &'static str,
    /// The caption the report shows it with.
    pub caption: &'static str,
    /// The figure's title (the part of it that does not depend on the
    /// results).
    pub title: &'static str,
    /// Builds the figure from its file stem, its title and the results.
    pub draw: fn(&str, &str, &I) -> Figure,
}

impl<I: ?Sized> FigureDef<I> {
    /// The figure built from `inputs`, named [`FigureDef::name`].
    pub fn build(&self, inputs: &I) -> Figure {
        (self.draw)(self.name, self.title, inputs)
    }

    /// The figure built from `inputs` with the file stem `stem`.
    pub fn build_as(&self, stem: &str, inputs: &I) -> Figure {
        (self.draw)(stem, self.title, inputs)
    }

    /// Places the figure in `d` with its caption.
    pub fn show(&self, d: &mut Document) {
        d.figure(self.name, self.caption);
    }

    /// Places the figure with the file stem `stem` in `d`, with its caption.
    pub fn show_as(&self, stem: &str, d: &mut Document) {
        d.figure(stem, self.caption);
    }
}
