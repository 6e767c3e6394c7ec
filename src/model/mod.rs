//! The model of a scenario: its plant, its controllers, its reference and
//! disturbance signals, and the hardware effects between them.

pub mod controller;
pub mod effects;
pub mod inspect;
pub mod plant;
pub mod rigid_body;
pub mod signal;

/// What a state measures, for its scale ([`crate::sim::scale`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// A position (rad): `P`.
    Position,
    /// A velocity (rad/s): `P·W`.
    Velocity,
    /// An acceleration (rad/s²): `P·W²`.
    Acceleration,
    /// A time integral of the position error (rad·s): `P·T`.
    ErrorIntegral,
    /// A quantity in the units of the plant's input: `U`.
    Input,
}
