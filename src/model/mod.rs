//! The model of a scenario: its plant, its controllers, its reference and
//! disturbance signals, and the hardware effects between them.

pub mod controller;
pub mod effects;
pub mod plant;
pub mod signal;
