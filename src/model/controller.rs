//! The controllers a scenario can run, behind one interface over flat state
//! slices, so that the runner integrates any of them together with the plant.

use esosmc_core::{
    AdrcConfig, ConfigError, EsoState, Fault, PidConfig, PidState, Reference, SlidingModeConfig,
    SlidingModeState, Terms, ZohObserver,
};

/// Length of every controller's state slice.
pub const LAW_STATE_LEN: usize = 4;

/// Controller kinds, as written in scenario files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ControllerKind {
    /// ESO-based SMC: PD sliding surface (the paper's baseline).
    EsoSmc,
    /// ESO-based PIDSMC: PID sliding surface (the paper's proposal).
    EsoPidSmc,
    /// PID with filtered derivative and back-calculation anti-windup.
    Pid,
    /// Second-order linear ADRC.
    Adrc,
}

impl ControllerKind {
    /// Every kind, in the order reports list them.
    pub const ALL: [ControllerKind; 4] = [
        ControllerKind::EsoSmc,
        ControllerKind::EsoPidSmc,
        ControllerKind::Pid,
        ControllerKind::Adrc,
    ];

    /// The scenario-file spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            ControllerKind::EsoSmc => "eso-smc",
            ControllerKind::EsoPidSmc => "eso-pidsmc",
            ControllerKind::Pid => "pid",
            ControllerKind::Adrc => "adrc",
        }
    }

    /// The kind spelled `s`, if any.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == s)
    }
}

/// How the discrete `update` steps an observer in sampled-data mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Discretisation {
    /// Explicit Euler of every state (the core's `update`).
    ForwardEuler,
    /// Exact zero-order hold of the observer's linear part
    /// ([`esosmc_core::zoh`]); other states by Euler. PID has no observer and
    /// keeps Euler.
    ZeroOrderHold,
}

impl Discretisation {
    /// The scenario-file spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Discretisation::ForwardEuler => "forward-euler",
            Discretisation::ZeroOrderHold => "zoh",
        }
    }
}

/// The control law of one channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ChannelLaw {
    /// An ESO-based sliding-mode law (SMC or PIDSMC, by its surface).
    SlidingMode(SlidingModeConfig<f64>),
    /// The same, with the observer discretised by zero-order hold.
    SlidingModeZoh(SlidingModeConfig<f64>, ZohObserver<f64>),
    /// PID.
    Pid(PidConfig<f64>),
    /// Linear ADRC.
    Adrc(AdrcConfig<f64>),
    /// Linear ADRC with its observer discretised by zero-order hold.
    AdrcZoh(AdrcConfig<f64>, ZohObserver<f64>),
}

fn sliding_state(s: &[f64]) -> SlidingModeState<f64> {
    SlidingModeState {
        xhat: eso_state(s),
        z: s[3],
    }
}

fn eso_state(s: &[f64]) -> EsoState<f64> {
    EsoState {
        x1: s[0],
        x2: s[1],
        x3: s[2],
    }
}

fn write_eso(v: &EsoState<f64>, out: &mut [f64]) {
    out[0] = v.x1;
    out[1] = v.x2;
    out[2] = v.x3;
}

fn write_sliding_state(v: &SlidingModeState<f64>, out: &mut [f64]) {
    write_eso(&v.xhat, out);
    out[3] = v.z;
}

fn pid_state(s: &[f64]) -> PidState<f64> {
    PidState {
        integral: s[0],
        filter: s[1],
    }
}

impl ChannelLaw {
    /// This law for sampled-data mode at period `ts` with discretisation `d`.
    pub fn discretised(self, d: Discretisation, ts: f64) -> Result<ChannelLaw, ConfigError> {
        Ok(match (self, d) {
            (ChannelLaw::SlidingMode(c), Discretisation::ZeroOrderHold) => {
                ChannelLaw::SlidingModeZoh(c, ZohObserver::new(*c.observer(), c.b0(), ts)?)
            }
            (ChannelLaw::Adrc(c), Discretisation::ZeroOrderHold) => {
                ChannelLaw::AdrcZoh(c, ZohObserver::new(*c.observer(), c.b0(), ts)?)
            }
            (law, _) => law,
        })
    }

    /// Names of the state slice entries, for messages.
    pub fn state_names(&self) -> [&'static str; LAW_STATE_LEN] {
        match self {
            ChannelLaw::SlidingMode(_) | ChannelLaw::SlidingModeZoh(..) => {
                ["xhat1", "xhat2", "xhat3", "z"]
            }
            ChannelLaw::Pid(_) => ["integral", "derivative filter", "-", "-"],
            ChannelLaw::Adrc(_) | ChannelLaw::AdrcZoh(..) => ["xhat1", "xhat2", "xhat3", "-"],
        }
    }

    /// Nominal input gain `b0`: the true extended state of the channel is
    /// `x3 = q̈ - b0 u`. PID has none; 1 is used for its `x3` column.
    pub fn b0(&self) -> f64 {
        match self {
            ChannelLaw::SlidingMode(c) | ChannelLaw::SlidingModeZoh(c, _) => c.b0(),
            ChannelLaw::Adrc(c) | ChannelLaw::AdrcZoh(c, _) => c.b0(),
            ChannelLaw::Pid(_) => 1.0,
        }
    }

    /// True when the law estimates the extended state (ESO-based and ADRC).
    pub fn has_observer(&self) -> bool {
        !matches!(self, ChannelLaw::Pid(_))
    }

    /// `(K, l1/εo)` for the stability margin of eq 44 (sliding-mode laws only).
    pub fn margin_terms(&self) -> Option<(f64, f64)> {
        match self {
            ChannelLaw::SlidingMode(c) | ChannelLaw::SlidingModeZoh(c, _) => {
                Some((c.k(), c.observer().l1() / c.observer().eps_o()))
            }
            _ => None,
        }
    }

    /// The law's output at state `s` for measurement `y` and reference `r`.
    #[inline]
    pub fn output(&self, s: &[f64], y: f64, r: &Reference<f64>) -> Terms<f64> {
        match self {
            ChannelLaw::SlidingMode(c) | ChannelLaw::SlidingModeZoh(c, _) => {
                c.output(&sliding_state(s), y, r)
            }
            ChannelLaw::Pid(c) => c.output(&pid_state(s), y, r),
            ChannelLaw::Adrc(c) | ChannelLaw::AdrcZoh(c, _) => c.output(&eso_state(s), y, r),
        }
    }

    /// The state derivative for the applied input `u_applied`, into `ds`
    /// (continuous-time face).
    #[inline]
    pub fn derivative(&self, s: &[f64], terms: &Terms<f64>, u_applied: f64, ds: &mut [f64]) {
        match self {
            ChannelLaw::SlidingMode(c) | ChannelLaw::SlidingModeZoh(c, _) => {
                write_sliding_state(&c.derivative(&sliding_state(s), terms, u_applied), ds)
            }
            ChannelLaw::Pid(c) => {
                let d = c.derivative(&pid_state(s), terms, u_applied);
                ds[0] = d.integral;
                ds[1] = d.filter;
            }
            ChannelLaw::Adrc(c) | ChannelLaw::AdrcZoh(c, _) => {
                write_eso(&c.derivative(&eso_state(s), terms, u_applied), ds)
            }
        }
    }

    /// One discrete step of period `dt` (the deployment face), in place, given
    /// the measurement `y` the terms were computed from and the applied input.
    pub fn advance(
        &self,
        s: &mut [f64],
        terms: &Terms<f64>,
        y: f64,
        u_applied: f64,
        dt: f64,
    ) -> Result<(), Fault> {
        match self {
            ChannelLaw::SlidingMode(c) => {
                let mut st = sliding_state(s);
                c.advance(&mut st, terms, u_applied, dt)?;
                write_sliding_state(&st, s);
            }
            ChannelLaw::SlidingModeZoh(c, zoh) => {
                let mut st = sliding_state(s);
                c.advance_zoh(zoh, &mut st, terms, y, u_applied)?;
                write_sliding_state(&st, s);
            }
            ChannelLaw::Pid(c) => {
                let mut st = pid_state(s);
                c.advance(&mut st, terms, u_applied, dt)?;
                s[0] = st.integral;
                s[1] = st.filter;
            }
            ChannelLaw::Adrc(c) => {
                let mut st = eso_state(s);
                c.advance(&mut st, terms, u_applied, dt)?;
                write_eso(&st, s);
            }
            ChannelLaw::AdrcZoh(_, zoh) => {
                if !(y.is_finite() && u_applied.is_finite()) {
                    return Err(Fault::NonFiniteInput);
                }
                let next = zoh.step_linear(&eso_state(s), y, u_applied);
                if !next.is_finite() {
                    return Err(Fault::Overflow);
                }
                write_eso(&next, s);
            }
        }
        Ok(())
    }
}
