//! Rendering: CSV, JSON and text tables ([`output`]), figures ([`plot`]),
//! report documents ([`report`]).

pub mod output;
pub mod plot;
pub mod report;
