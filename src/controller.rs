//! The controllers a scenario can run, behind one interface over flat state
//! slices, so that the runner integrates any of them together with the plant.

use esosmc_core::{Fault, Reference, SlidingModeConfig, SlidingModeState, Terms};

/// Length of every controller's state slice.
pub const LAW_STATE_LEN: usize = 4;

/// Controller kinds, as written in scenario files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ControllerKind {
    /// ESO-based SMC: PD sliding surface (the paper's baseline).
    EsoSmc,
    /// ESO-based PIDSMC: PID sliding surface (the paper's proposal).
    EsoPidSmc,
}

impl ControllerKind {
    /// The scenario-file spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            ControllerKind::EsoSmc => "eso-smc",
            ControllerKind::EsoPidSmc => "eso-pidsmc",
        }
    }
}

/// The control law of one channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ChannelLaw {
    /// An ESO-based sliding-mode law (SMC or PIDSMC, by its surface).
    SlidingMode(SlidingModeConfig<f64>),
}

fn sliding_state(s: &[f64]) -> SlidingModeState<f64> {
    SlidingModeState {
        xhat: esosmc_core::EsoState {
            x1: s[0],
            x2: s[1],
            x3: s[2],
        },
        z: s[3],
    }
}

fn write_sliding_state(v: &SlidingModeState<f64>, out: &mut [f64]) {
    out[0] = v.xhat.x1;
    out[1] = v.xhat.x2;
    out[2] = v.xhat.x3;
    out[3] = v.z;
}

impl ChannelLaw {
    /// Names of the state slice entries, for messages.
    pub fn state_names(&self) -> [&'static str; LAW_STATE_LEN] {
        match self {
            ChannelLaw::SlidingMode(_) => ["xhat1", "xhat2", "xhat3", "z"],
        }
    }

    /// Nominal input gain `b0`: the true extended state of the channel is
    /// `x3 = q̈ - b0 u`.
    pub fn b0(&self) -> f64 {
        match self {
            ChannelLaw::SlidingMode(c) => c.b0(),
        }
    }

    /// `(K, l1/εo)` for the stability margin of eq 44.
    pub fn margin_terms(&self) -> Option<(f64, f64)> {
        match self {
            ChannelLaw::SlidingMode(c) => Some((c.k(), c.observer().l1() / c.observer().eps_o())),
        }
    }

    /// The law's output at state `s` for measurement `y` and reference `r`.
    #[inline]
    pub fn output(&self, s: &[f64], y: f64, r: &Reference<f64>) -> Terms<f64> {
        match self {
            ChannelLaw::SlidingMode(c) => c.output(&sliding_state(s), y, r),
        }
    }

    /// The state derivative for the applied input `u_applied`, into `ds`.
    #[inline]
    pub fn derivative(&self, s: &[f64], terms: &Terms<f64>, u_applied: f64, ds: &mut [f64]) {
        match self {
            ChannelLaw::SlidingMode(c) => {
                write_sliding_state(&c.derivative(&sliding_state(s), terms, u_applied), ds)
            }
        }
    }

    /// One discrete step of period `dt` (the deployment face), in place.
    pub fn advance(
        &self,
        s: &mut [f64],
        terms: &Terms<f64>,
        u_applied: f64,
        dt: f64,
    ) -> Result<(), Fault> {
        match self {
            ChannelLaw::SlidingMode(c) => {
                let mut st = sliding_state(s);
                c.advance(&mut st, terms, u_applied, dt)?;
                write_sliding_state(&st, s);
                Ok(())
            }
        }
    }
}
