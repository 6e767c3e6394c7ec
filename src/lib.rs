//! esosmc: simulation, analysis and reporting for ESO-based sliding-mode control.
//!
//! The control laws themselves live in the `no_std` crate [`esosmc_core`]; this
//! crate is the host side. Data flows one way:
//!
//! ```text
//! scenario (TOML) → runner (plant + controllers + RK4) → samples
//!                 → record (time series) / metrics → output (CSV, JSON, tables)
//! ```
//!
//! * [`signal`]: references and disturbances with analytic derivatives.
//! * [`plant`]: the paper's second-order channel and the two-link arm.
//! * [`integrate`]: fixed-step RK4; [`adaptive`]: Dormand–Prince 5(4);
//!   [`dop853`]: Dormand–Prince 8(5,3); [`rosenbrock`]: RODAS4 for stiff loops.
//! * [`controller`]: the laws of a scenario behind one interface.
//! * [`scenario`]: strict TOML parsing with file/line/key errors.
//! * [`runner`]: the closed loop, continuous-time or sampled-data.
//! * [`record`], [`metrics`], [`step`]: what a run produces.
//! * [`analysis`]: the paper's transfer functions and the exact linearisation.
//! * [`loops`]: the scenario's plant and controllers linearised at an operating
//!   point; [`margins`]: gain and phase margins of a loop; [`bode`]: both, per
//!   controller and channel.
//! * [`output`]: CSV, JSON and text tables; [`destination`]: output folders
//!   and files that never replace a user's own ([`spool`]: time series
//!   streamed to disk).
//! * [`simulate`]: runs every controller of a scenario.
//! * [`sweep`]: one scenario over a grid of values of its keys.
//! * [`scale`]: the scale of a scenario, and the divergence bound derived from it.
//! * [`finite`]: the non-finite numbers of a result, by path.
//! * [`threads`]: the thread pool, from `RAYON_NUM_THREADS`.
#![deny(missing_docs)]

pub mod adaptive;
pub mod analysis;
pub mod bode;
pub mod controller;
pub mod destination;
pub mod dop853;
pub mod effects;
pub mod finite;
pub mod hardware;
pub mod integrate;
pub mod loops;
pub mod margins;
pub mod metrics;
pub mod output;
pub mod plant;
pub mod plot;
pub mod record;
pub mod report;
pub mod reproduce;
pub mod rosenbrock;
pub mod runner;
pub mod scale;
pub mod scenario;
pub mod signal;
pub mod simulate;
pub mod spool;
pub mod step;
pub mod study;
pub mod sweep;
pub mod threads;

pub use esosmc_core as core;
