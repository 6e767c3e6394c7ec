//! The simulated loop under a small sinusoidal disturbance: the steady-state
//! gain and phase from disturbance to error, measured where the exact
//! linearisation ([`crate::lti::paper::exact_linearisation`]) predicts them.

use crate::lti::paper::{exact_linearisation, LinearPlant, LoopParams};
use crate::model::controller::{ChannelLaw, ControllerKind};
use crate::model::plant::{Dynamics, Plant, SecondOrder};
use crate::model::signal::Signal;
use crate::scenario::build::ProbeTiming;
use crate::scenario::{ChannelParams, ControllerSpec, ObserverStart, Scenario, SlidingModeParams};
use crate::sim::runner::{run, ChannelSample, Divergence, Sink};
use esosmc_core::{ConfigError, EsoGains, SlidingModeConfig, Surface};
use serde::Serialize;

/// The steady-state error of the simulated loop under a small sinusoidal
/// disturbance, fitted at the disturbance frequency.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SineFit {
    /// Disturbance frequency (rad/s).
    pub omega: f64,
    /// `|e| / |d|` at `omega`: the measured gain.
    pub gain: f64,
    /// Phase of `e` relative to `d` (degrees, in (-180, 180]).
    pub phase_deg: f64,
    /// True when both saturations stayed in their linear region throughout
    /// (`|y - x̂1| < εo`, `|ŝ| < εc`), so the linearisation applies.
    pub linear: bool,
}

/// Why a sine probe has no result.
#[derive(Debug, thiserror::Error)]
pub enum SineProbeError {
    /// The parameters do not form a valid controller.
    #[error("invalid loop parameters: {0}")]
    InvalidParameters(ConfigError),
    /// The simulated loop diverged.
    #[error("{0}")]
    Diverged(#[from] Divergence),
}

impl From<ConfigError> for SineProbeError {
    fn from(e: ConfigError) -> Self {
        SineProbeError::InvalidParameters(e)
    }
}

/// How the probe samples: the step, the transient and the fitted window.
#[derive(Clone, Copy, Debug)]
struct Grid {
    dt: f64,
    per_period: usize,
    settle_periods: usize,
}

/// Periods the fit uses after the transient.
const WINDOW_PERIODS: usize = 2;

impl Grid {
    /// The transient is given `10 / |Re p|min` seconds (rounded up to whole
    /// periods) to decay, `p` the slowest pole of the exact linearisation; the
    /// step resolves both the period (≥ 200 steps) and the fastest pole
    /// (`|p|max · dt ≤ 0.05`).
    fn new(params: &LoopParams, plant: &LinearPlant, omega: f64) -> Grid {
        let poles = exact_linearisation(params, plant).poles();
        let slowest = poles
            .iter()
            .map(|p| p.re.abs())
            .fold(f64::INFINITY, f64::min);
        let fastest = poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
        let period = std::f64::consts::TAU / omega;
        let per_period = ((period * fastest / 0.05).ceil() as usize).max(200);
        Grid {
            dt: period / per_period as f64,
            per_period,
            settle_periods: (10.0 / slowest / period).ceil() as usize,
        }
    }

    fn total_steps(&self) -> usize {
        (self.settle_periods + WINDOW_PERIODS) * self.per_period
    }
}

/// The sliding-mode controller of `params`, as a scenario's one controller.
fn controller(params: &LoopParams) -> Result<ControllerSpec, ConfigError> {
    let observer = EsoGains::new(params.l1, params.l2, params.l3, params.eps_o)?;
    let surface = match params.c2 {
        Some(c2) => Surface::pid(params.c1, c2)?,
        None => Surface::pd(params.c1)?,
    };
    let law = SlidingModeConfig::new(observer, surface, params.k, params.eps_c, params.b0)?;
    Ok(ControllerSpec {
        name: "probe".into(),
        kind: if params.c2.is_some() {
            ControllerKind::EsoPidSmc
        } else {
            ControllerKind::EsoSmc
        },
        channels: vec![ChannelLaw::SlidingMode(law)],
        params: vec![ChannelParams::SlidingMode(SlidingModeParams {
            b0: params.b0,
            observer_bandwidth: None,
            l: [params.l1, params.l2, params.l3],
            eps_o: params.eps_o,
            k: params.k,
            eps_c: params.eps_c,
            c1: params.c1,
            c2: params.c2,
        })],
        observer_start: ObserverStart::Zero,
    })
}

/// The fit's running sums: `e` against `sin` and `cos` over the window, and
/// whether both saturations stayed linear.
struct Fit {
    k: usize,
    start: usize,
    end: usize,
    dt: f64,
    omega: f64,
    eps_c: f64,
    s: f64,
    c: f64,
    linear: bool,
}

impl Sink for Fit {
    fn sample(&mut self, _t: f64, ch: &[ChannelSample]) {
        let x = &ch[0];
        if x.terms.sigma.abs() >= 1.0 || x.terms.s_hat.abs() >= self.eps_c {
            self.linear = false;
        }
        if (self.start..self.end).contains(&self.k) {
            // Phase from the sample index, not the accumulated time.
            let (sn, cs) = (self.omega * self.k as f64 * self.dt).sin_cos();
            self.s += x.e * sn;
            self.c += x.e * cs;
        }
        self.k += 1;
    }
}

/// Simulates the loop of `params` on the linear plant `plant` with reference
/// zero and disturbance `d = amplitude · sin(ω t)`, with the full nonlinear
/// controller (both `sat` as implemented), and fits the steady-state error
/// `e ≈ g·amplitude·sin(ω t + φ)` over whole periods after the transient.
///
/// The fit uses two periods after the transient (`Grid`), sampled at every
/// RK4 step, by discrete orthogonality of `sin` and `cos` over whole periods.
///
/// Fails when the parameters do not form a valid controller, or the loop
/// diverges.
pub fn sine_response(
    params: &LoopParams,
    plant: &LinearPlant,
    omega: f64,
    amplitude: f64,
) -> Result<SineFit, SineProbeError> {
    let grid = Grid::new(params, plant, omega);
    let linear_plant = Plant::SecondOrder(SecondOrder {
        input_gain: plant.b,
        dynamics: Dynamics::Linear {
            position_gain: plant.f1,
            velocity_gain: plant.f2,
        },
    });
    let disturbance = Signal::Sine {
        amplitude,
        omega,
        phase: 0.0,
        offset: 0.0,
    };
    let timing = ProbeTiming {
        step: grid.dt,
        steps: grid.total_steps(),
    };
    let scenario = Scenario::probe(
        "sine-response",
        linear_plant,
        controller(params)?,
        vec![Signal::zero()],
        vec![disturbance],
        timing,
    );
    let mut fit = Fit {
        k: 0,
        start: grid.settle_periods * grid.per_period,
        end: grid.total_steps(),
        dt: grid.dt,
        omega,
        eps_c: params.eps_c,
        s: 0.0,
        c: 0.0,
        linear: true,
    };
    run(&scenario, 0, &mut fit)?;
    let n = (WINDOW_PERIODS * grid.per_period) as f64;
    // e ≈ a sin + b cos  →  gain·(cos φ sin + sin φ cos).
    let (a, b) = (2.0 * fit.s / n, 2.0 * fit.c / n);
    Ok(SineFit {
        omega,
        gain: (a * a + b * b).sqrt() / amplitude,
        phase_deg: b.atan2(a).to_degrees(),
        linear: fit.linear,
    })
}
