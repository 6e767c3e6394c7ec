//! The integrators: fixed-step RK4 ([`rk4`]), Dormand–Prince 5(4) ([`dopri5`]),
//! Dormand–Prince 8(5,3) ([`dop853`]) and RODAS4 for stiff loops ([`rodas4`]).

pub mod dop853;
pub mod dopri5;
pub mod rk4;
pub mod rodas4;
