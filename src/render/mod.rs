//! Rendering: CSV, JSON and text tables ([`output`]), figures ([`plot`]),
//! report documents ([`report`]) and the rows of their per-channel tables
//! ([`table`]).

pub mod output;
pub mod plot;
pub mod report;
pub mod table;
