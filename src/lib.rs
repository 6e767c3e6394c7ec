//! esosmc: simulation, analysis and reporting for ESO-based sliding-mode control.
//!
//! The control laws themselves live in the `no_std` crate [`esosmc_core`]; this
//! crate is the host side. Each folder holds one concept, and data flows one way
//! (ARCHITECTURE.md draws the map):
//!
//! ```text
//! scenario (TOML) → model (plant, controllers, signals) + solve (integrators)
//!                 → sim (the closed loop, every controller of a scenario)
//!                 → analysis (metrics, step response) and lti (linear models)
//!                 → studies (sweep, sampling study, Bode) → render (CSV, JSON,
//!                   tables, figures) → files (outputs that never replace a
//!                   user's own) → suites (the paper's and the hardware report)
//! ```
//!
//! * [`scenario`]: strict TOML parsing with file/line/key errors.
//! * [`model`]: plants, controllers, reference and disturbance signals,
//!   hardware effects.
//! * [`solve`]: the integrators (RK4, Dormand–Prince 5(4) and 8(5,3), RODAS4).
//! * [`sim`]: the closed loop, continuous-time or sampled-data; every controller
//!   of a scenario; the divergence bound; the thread pool.
//! * [`analysis`]: what a run yields (tracking metrics, step metrics).
//! * [`lti`]: the paper's transfer functions and exact linearisation, the
//!   scenario's loop linearised at an operating point, stability margins.
//! * [`studies`]: sweeps over keys, the sampling study, Bode documents.
//! * [`render`]: CSV, JSON, text tables, figures.
//! * [`pil`]: processor in the loop: the `f32` laws as firmware on an
//!   emulated Cortex-M4F, closed around the simulated plant.
//! * [`files`]: output folders and files, staged and committed atomically.
//! * [`suites`]: `esosmc reproduce`: the paper's suite and the hardware suite.
#![deny(missing_docs)]

pub mod analysis;
pub mod files;
pub mod lti;
pub mod model;
pub mod pil;
pub mod render;
pub mod scenario;
pub mod sim;
pub mod solve;
pub mod studies;
pub mod suites;

pub use esosmc_core as core;
