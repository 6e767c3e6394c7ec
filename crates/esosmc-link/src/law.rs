//! A law as it travels over the link ([`LawSpec`]: its kind, discretisation,
//! sample period and parameters in `f32`), and the `f32` law built from it by
//! the core's own constructors ([`Law`]), with its state ([`LawState`]).
//!
//! [`Law::step`] is the core's discrete update, `terms_k = output(state_k,
//! y_k, r_k)`, then `state_k+1 = advance(state_k, terms_k, u_k)` (forward
//! Euler, or the observer's exact zero-order hold), with a clock read between
//! the two halves so the firmware can count the instructions of each.

use esosmc_core::{
    AdrcConfig, ConfigError, ControlLaw, EsoGains, EsoState, Fault, LawTerms, PidConfig, PidState,
    Reference, SlidingModeConfig, SlidingModeState, Surface, ZohObserver,
};

/// The parameters a [`LawSpec`] carries (the longest law's).
pub const SPEC_PARAMS: usize = 9;

/// Which law of the core.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LawKind {
    /// ESO-based SMC or PIDSMC: parameters `[l1, l2, l3, εo, K, εc, b0, c1,
    /// c2]`, `c2 = 0` for the PD surface (SMC).
    SlidingMode = 1,
    /// PID: `[kp, ki, kd, Tf, kt, u_min, u_max]`.
    Pid = 2,
    /// Linear ADRC: `[ωo, ωc, b0]`.
    Adrc = 3,
}

/// How the observer is stepped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Discretisation {
    /// Forward Euler of every state (the core's `update`).
    ForwardEuler = 0,
    /// The observer's exact zero-order hold ([`ZohObserver`]); PID has none
    /// and keeps Euler.
    ZeroOrderHold = 1,
}

/// The actuator between the law and the plant: `|u| ≤ limit`, then
/// `|u - u_prev| ≤ rate · Ts` (infinite for none), as the host's effects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuator {
    /// The input limit `u_max`.
    pub limit: f32,
    /// The rate limit (units per second).
    pub rate: f32,
}

impl Actuator {
    /// No limit.
    pub const NONE: Actuator = Actuator {
        limit: f32::INFINITY,
        rate: f32::INFINITY,
    };

    /// `clamp(clamp(u, -limit, limit), previous - rate·ts, previous + rate·ts)`,
    /// each clamp written as two comparisons (NaN passes through, nothing
    /// can panic).
    #[inline]
    pub fn apply(&self, u: f32, previous: f32, ts: f32) -> f32 {
        if self.limit == f32::INFINITY && self.rate == f32::INFINITY {
            return u;
        }
        let u = clamp(u, -self.limit, self.limit);
        if self.rate == f32::INFINITY {
            return u;
        }
        let step = self.rate * ts;
        clamp(u, previous - step, previous + step)
    }
}

/// `lo` below it, `hi` above it, else `v`.
#[inline]
fn clamp(v: f32, lo: f32, hi: f32) -> f32 {
    if v < lo {
        lo
    } else if v > hi {
        hi
    } else {
        v
    }
}

/// A law as sent over the link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawSpec {
    /// Which law.
    pub kind: LawKind,
    /// How its observer is stepped.
    pub discretisation: Discretisation,
    /// The sample period `Ts` (s).
    pub dt: f32,
    /// Its parameters, in the order [`LawKind`] gives.
    pub params: [f32; SPEC_PARAMS],
    /// The actuator's limits.
    pub actuator: Actuator,
}

/// Why a [`LawSpec`] made no law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpecError {
    /// The kind or discretisation byte names none.
    UnknownKind,
    /// The core refused the parameters.
    Config(ConfigError),
    /// The sample period is not finite and positive.
    Period,
}

impl From<ConfigError> for SpecError {
    fn from(e: ConfigError) -> Self {
        SpecError::Config(e)
    }
}

impl SpecError {
    /// Its code on the wire (never 0, which means success).
    pub fn code(self) -> u8 {
        match self {
            SpecError::UnknownKind => 1,
            SpecError::Config(_) => 2,
            SpecError::Period => 3,
        }
    }
}

impl LawSpec {
    /// The spec's law kind and discretisation bytes, as sent.
    pub fn bytes(&self) -> [u8; 2] {
        [self.kind as u8, self.discretisation as u8]
    }

    /// The spec of kind byte `kind`, discretisation byte `disc`, period and
    /// parameters.
    pub fn from_bytes(
        kind: u8,
        disc: u8,
        dt: f32,
        params: [f32; SPEC_PARAMS],
        actuator: Actuator,
    ) -> Result<Self, SpecError> {
        let kind = match kind {
            1 => LawKind::SlidingMode,
            2 => LawKind::Pid,
            3 => LawKind::Adrc,
            _ => return Err(SpecError::UnknownKind),
        };
        let discretisation = match disc {
            0 => Discretisation::ForwardEuler,
            1 => Discretisation::ZeroOrderHold,
            _ => return Err(SpecError::UnknownKind),
        };
        Ok(LawSpec {
            kind,
            discretisation,
            dt,
            params,
            actuator,
        })
    }

    /// The law, built by the core's constructors from these parameters.
    pub fn build(&self) -> Result<Law, SpecError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(SpecError::Period);
        }
        let [p0, p1, p2, p3, p4, p5, p6, p7, p8] = self.params;
        let zoh = self.discretisation == Discretisation::ZeroOrderHold;
        let law = match self.kind {
            LawKind::SlidingMode => {
                let observer = EsoGains::new(p0, p1, p2, p3)?;
                let surface = if p8 == 0.0 {
                    Surface::pd(p7)?
                } else {
                    Surface::pid(p7, p8)?
                };
                let config = SlidingModeConfig::new(observer, surface, p4, p5, p6)?;
                let observer = if zoh {
                    Some(ZohObserver::new(observer, p6, self.dt)?)
                } else {
                    None
                };
                Law::SlidingMode { config, observer }
            }
            LawKind::Pid => Law::Pid(PidConfig::new(p0, p1, p2, p3, p4, p5, p6)?),
            LawKind::Adrc => {
                let config = AdrcConfig::from_bandwidths(p0, p1, p2)?;
                let observer = if zoh {
                    Some(ZohObserver::new(*config.observer(), p2, self.dt)?)
                } else {
                    None
                };
                Law::Adrc { config, observer }
            }
        };
        Ok(law)
    }
}

/// A law of the core in `f32`, ready to step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    /// ESO-based SMC or PIDSMC, its observer exact for a zero-order hold when
    /// `observer` is set.
    SlidingMode {
        /// The law.
        config: SlidingModeConfig<f32>,
        /// The observer's zero-order-hold discretisation, if used.
        observer: Option<ZohObserver<f32>>,
    },
    /// PID.
    Pid(PidConfig<f32>),
    /// Linear ADRC, its observer exact for a zero-order hold when `observer`
    /// is set.
    Adrc {
        /// The law.
        config: AdrcConfig<f32>,
        /// The observer's zero-order-hold discretisation, if used.
        observer: Option<ZohObserver<f32>>,
    },
}

/// The state of one channel's law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LawState {
    /// Observer estimates and integral state.
    SlidingMode(SlidingModeState<f32>),
    /// Integral and derivative-filter states.
    Pid(PidState<f32>),
    /// Observer estimates.
    Adrc(EsoState<f32>),
}

/// What one update computed, as the host records it: `u`, the input applied
/// (after the actuator), and
/// `[ŝ, σ, z, x̂1, x̂2, x̂3]`, NaN where the law has no such term (PID has none;
/// ADRC's σ is its unsaturated innovation `y - x̂1` and its `z` is 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Terms {
    /// The control input the law asks for.
    pub u: f32,
    /// The input applied: `u` through the actuator.
    pub applied: f32,
    /// `[ŝ, σ, z, x̂1, x̂2, x̂3]`.
    pub recorded: [f32; 6],
}

impl Terms {
    /// Every term NaN.
    pub const NAN: Terms = Terms {
        u: f32::NAN,
        applied: f32::NAN,
        recorded: [f32::NAN; 6],
    };
}

/// The clock readings around the two halves of an update: before the output,
/// between output and step, after the step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Split {
    /// Before the checks and the output.
    pub start: u32,
    /// After the output, before the step.
    pub output_done: u32,
    /// After the step.
    pub end: u32,
}

impl Law {
    /// The zero state of this law.
    pub fn zero_state(&self) -> LawState {
        match self {
            Law::SlidingMode { .. } => LawState::SlidingMode(SlidingModeState::zero()),
            Law::Pid(_) => LawState::Pid(PidState::zero()),
            Law::Adrc { .. } => LawState::Adrc(EsoState::zero()),
        }
    }

    /// One discrete update of period `dt` on `state` for measurement `y` and
    /// reference `r`: the core's [`ControlLaw::update`] (the checks of `y`
    /// and `r`, the output, then the forward-Euler or zero-order-hold step)
    /// with the input `limit` makes of the law's applied, reading `clock` at
    /// the start, between the halves and at the end. On a fault the state is
    /// unchanged.
    #[inline(never)]
    pub fn step(
        &self,
        state: &mut LawState,
        y: f32,
        r: &Reference<f32>,
        dt: f32,
        limit: impl FnOnce(f32) -> f32,
        clock: &impl Fn() -> u32,
    ) -> (Result<Terms, Fault>, Split) {
        let at = (y, r);
        match (self, state) {
            (Law::SlidingMode { config, observer }, LawState::SlidingMode(s)) => {
                step_sliding_mode(config, observer.as_ref(), s, at, dt, limit, clock)
            }
            (Law::Pid(config), LawState::Pid(s)) => step_pid(config, s, at, dt, limit, clock),
            (Law::Adrc { config, observer }, LawState::Adrc(s)) => {
                step_adrc(config, observer.as_ref(), s, at, dt, limit, clock)
            }
            // A state of another law: refused as the core refuses a bad input.
            _ => (Err(Fault::NonFiniteInput), Split::default()),
        }
    }
}

/// [`Law::step`] of an ESO-based sliding-mode law (eqs 25, 27, 35-37).
#[inline(never)]
fn step_sliding_mode(
    config: &SlidingModeConfig<f32>,
    observer: Option<&ZohObserver<f32>>,
    s: &mut SlidingModeState<f32>,
    (y, r): (f32, &Reference<f32>),
    dt: f32,
    limit: impl FnOnce(f32) -> f32,
    clock: &impl Fn() -> u32,
) -> (Result<Terms, Fault>, Split) {
    let advance = |st: &mut SlidingModeState<f32>, t: &_, u| match observer {
        Some(zoh) => config.advance_zoh(zoh, st, t, y, u),
        None => config.advance(st, t, u, dt),
    };
    timed(config, s, (y, r), (advance, limit), clock, |t, applied| {
        Terms {
            u: t.u,
            applied,
            recorded: [t.s_hat, t.sigma, t.z, t.xhat.x1, t.xhat.x2, t.xhat.x3],
        }
    })
}

/// [`Law::step`] of PID.
#[inline(never)]
fn step_pid(
    config: &PidConfig<f32>,
    s: &mut PidState<f32>,
    (y, r): (f32, &Reference<f32>),
    dt: f32,
    limit: impl FnOnce(f32) -> f32,
    clock: &impl Fn() -> u32,
) -> (Result<Terms, Fault>, Split) {
    let advance = |st: &mut PidState<f32>, t: &_, u| config.advance(st, t, u, dt);
    timed(config, s, (y, r), (advance, limit), clock, |t, applied| {
        Terms {
            u: t.u,
            applied,
            ..Terms::NAN
        }
    })
}

/// [`Law::step`] of linear ADRC.
#[inline(never)]
fn step_adrc(
    config: &AdrcConfig<f32>,
    observer: Option<&ZohObserver<f32>>,
    s: &mut EsoState<f32>,
    (y, r): (f32, &Reference<f32>),
    dt: f32,
    limit: impl FnOnce(f32) -> f32,
    clock: &impl Fn() -> u32,
) -> (Result<Terms, Fault>, Split) {
    let advance = |st: &mut EsoState<f32>, t: &_, u| match observer {
        Some(zoh) => config.advance_zoh(zoh, st, t, y, u),
        None => config.advance(st, t, u, dt),
    };
    timed(config, s, (y, r), (advance, limit), clock, |t, applied| {
        Terms {
            u: t.u,
            applied,
            recorded: [f32::NAN, t.innovation, 0.0, t.xhat.x1, t.xhat.x2, t.xhat.x3],
        }
    })
}

/// [`ControlLaw::update`] of `law` at `(y, r)` with the step and the
/// actuator `(advance, limit)`, timed by `clock`, its terms and the applied
/// input mapped by `record`.
#[inline(always)]
fn timed<L: ControlLaw<f32>>(
    law: &L,
    state: &mut L::State,
    (y, r): (f32, &Reference<f32>),
    (advance, limit): (
        impl FnOnce(&mut L::State, &L::Terms, f32) -> Result<(), Fault>,
        impl FnOnce(f32) -> f32,
    ),
    clock: &impl Fn() -> u32,
    record: impl FnOnce(&L::Terms, f32) -> Terms,
) -> (Result<Terms, Fault>, Split) {
    let start = clock();
    // The checks of `update`, in its order, with one test on the way through.
    if !esosmc_core::all_finite([y, r.r, r.dr, r.ddr]) {
        let fault = if y.is_finite() {
            Fault::NonFiniteReference
        } else {
            Fault::NonFiniteMeasurement
        };
        return (Err(fault), Split::default());
    }
    let terms = law.output(state, y, r);
    let output_done = clock();
    // The core's step leaves the state as it was on a fault.
    let applied = limit(terms.u());
    let stepped = advance(state, &terms, applied);
    let end = clock();
    let split = Split {
        start,
        output_done,
        end,
    };
    (stepped.map(|()| record(&terms, applied)), split)
}

/// The code of fault `f` on the wire (never 0).
pub fn fault_code(f: Fault) -> u8 {
    match f {
        Fault::NonFiniteMeasurement => 1,
        Fault::NonFiniteReference => 2,
        Fault::InvalidPeriod => 3,
        Fault::NonFiniteInput => 4,
        Fault::Overflow => 5,
    }
}

/// The fault of wire code `code`, if any.
pub fn fault_of_code(code: u8) -> Option<Fault> {
    Some(match code {
        1 => Fault::NonFiniteMeasurement,
        2 => Fault::NonFiniteReference,
        3 => Fault::InvalidPeriod,
        4 => Fault::NonFiniteInput,
        5 => Fault::Overflow,
        _ => return None,
    })
}
