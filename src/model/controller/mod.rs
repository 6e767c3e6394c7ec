//! The controllers a scenario can run: the registry of controller kinds, and
//! one channel's law behind one interface over flat state slices, so that the
//! runner integrates any of them together with the plant.
//!
//! Each kind lives in its own file, holding what belongs to it: its
//! [`Kind`] implementation (its [`KindInfo`]: name, colour, linear region;
//! its own channel keys, a `#[serde(deny_unknown_fields)]` struct, their
//! validation and its parameters struct) and, for its law, the [`KindLaw`]
//! implementation (state names and quantities, `b0`, observer, margin terms,
//! scale terms, its terms mapped to the recorded columns [`RecordedTerms`],
//! its linear model [`LinearLaw`], its discretisations). The `registry!`
//! invocation at the end of this file lists them: it produces
//! [`ControllerKind`] with its names and channel tables, [`ChannelLaw`] with
//! the dispatch to each law, and [`ChannelParams`].
//!
//! Adding a kind: its law in `esosmc-core` (a [`ControlLaw`]), one file here
//! (its `Kind` and `KindLaw` implementations), one line in each list of the
//! registry (`kinds`, `laws`, `params`).

pub mod adrc;
pub mod channel;
pub mod linear;
pub mod pid;
pub mod sliding_mode;

pub use crate::model::Quantity;
use crate::scenario::table::Step;
use crate::scenario::ScenarioError;
pub use adrc::AdrcParams;
pub use channel::{ChannelAt, Kind};
use esosmc_core::{
    ConfigError, ControlLaw, EsoGains, EsoState, Fault, LawTerms, Reference, ZohObserver,
};
pub use linear::LinearLaw;
pub use pid::PidParams;
use serde::Serialize;
pub use sliding_mode::SlidingModeParams;

/// Length of every controller's state slice.
pub const LAW_STATE_LEN: usize = 4;

/// A colour, `[red, green, blue]`.
pub type Rgb = [u8; 3];

/// What a controller kind is, beyond its law: the registry's entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KindInfo {
    /// The scenario-file spelling (`eso-smc`).
    pub name: &'static str,
    /// The colour it is drawn in, in every figure.
    pub color: Rgb,
    /// Where its linearisation is exact, for the Bode report.
    pub linear_region: &'static str,
}

/// The terms of one evaluation of a law that the host records (time series,
/// figures, metrics), one field per column; NaN where the law computes no such
/// term (no sliding variable, no observer).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RecordedTerms {
    /// The control input the law asks for (before any actuator limit).
    pub u: f64,
    /// The estimated sliding variable `ŝ` (eq 25).
    pub s_hat: f64,
    /// The observer innovation (`σ = sat(y - x̂1, εo)` for the ESO-based
    /// laws, `y - x̂1` for ADRC).
    pub sigma: f64,
    /// The integral of the estimated error `z` (zero for the PD surface).
    pub z: f64,
    /// The observer estimates `x̂1, x̂2, x̂3`.
    pub xhat: EsoState<f64>,
}

impl RecordedTerms {
    /// Every term NaN.
    pub const NAN: RecordedTerms = RecordedTerms {
        u: f64::NAN,
        s_hat: f64::NAN,
        sigma: f64::NAN,
        z: f64::NAN,
        xhat: EsoState {
            x1: f64::NAN,
            x2: f64::NAN,
            x3: f64::NAN,
        },
    };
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

/// One evaluation of a channel's law: the input applied and the recorded
/// terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluated {
    /// The input applied (the law's, through the caller's limit).
    pub u: f64,
    /// The terms, as recorded.
    pub terms: RecordedTerms,
}

/// The host's face of one law (a variant of [`ChannelLaw`]): its core law,
/// how its state sits in a slice of [`LAW_STATE_LEN`], and what the runner,
/// the scale and the records need to know of it.
pub trait KindLaw: Copy {
    /// The core law.
    type Core: ControlLaw<f64>;

    /// Names of the state slice entries, for messages (`-` for unused).
    const STATE_NAMES: [&'static str; LAW_STATE_LEN];
    /// What each entry of the state slice measures (unused entries stay
    /// zero).
    const QUANTITIES: [Quantity; LAW_STATE_LEN];
    /// True when the law estimates the extended state (an observer).
    const HAS_OBSERVER: bool;

    /// The core law.
    fn core(&self) -> &Self::Core;

    /// The core state held in slice `s`.
    fn read(s: &[f64]) -> <Self::Core as ControlLaw<f64>>::State;

    /// Writes `state` into slice `out`.
    fn write(state: &<Self::Core as ControlLaw<f64>>::State, out: &mut [f64]);

    /// The terms the host records, from the law's own.
    fn record(terms: &<Self::Core as ControlLaw<f64>>::Terms) -> RecordedTerms;

    /// Nominal input gain `b0`: the true extended state of the channel is
    /// `x3 = q̈ - b0 u`. A law without one uses 1 for its `x3` column.
    fn b0(&self) -> f64;

    /// `(K, l1/εo)` for the stability margin of eq 44 (sliding-mode laws
    /// only).
    fn margin_terms(&self) -> Option<(f64, f64)> {
        None
    }

    /// The law's fastest rate and the acceleration it can drive the plant
    /// with, `g` being the plant's largest acceleration per unit input (for
    /// the divergence scale, [`crate::sim::scale`]).
    fn scale_terms(&self, g: f64) -> (f64, f64);

    /// The largest magnitude of the law's own output limit, 0 for none (for
    /// the input scale).
    fn output_limit(&self) -> f64 {
        0.0
    }

    /// The law as a linear system from `y` to `u`, reference zero, inside
    /// every saturation (for `crate::lti::loops`).
    fn linear(&self) -> LinearLaw;

    /// This law for sampled-data mode at period `ts` with discretisation
    /// `d` (itself unless it has another one).
    fn discretised(self, d: Discretisation, ts: f64) -> Result<ChannelLaw, ConfigError>;

    /// One discrete step of period `dt`, given the measurement `y` the terms
    /// were computed from and the applied input (the core's forward Euler
    /// unless the law is discretised otherwise).
    #[inline]
    fn advance(
        &self,
        state: &mut <Self::Core as ControlLaw<f64>>::State,
        terms: &<Self::Core as ControlLaw<f64>>::Terms,
        y: f64,
        u_applied: f64,
        dt: f64,
    ) -> Result<(), Fault> {
        let _ = y;
        self.core().advance(state, terms, u_applied, dt)
    }
}

/// A kind's channel parameters, as given, for reports.
pub trait KindParams {
    /// The parameters in one line (`b0 = 1, ωo = 20, ωc = 5`).
    fn text(&self) -> String;
    /// The nominal input gain `b0`, for the kinds that have one.
    fn b0(&self) -> Option<f64>;
}

/// A computation on a law of any kind, monomorphised per kind.
pub trait KindVisitor {
    /// What the computation returns.
    type Output;
    /// Runs on law `law`.
    fn visit<K: KindLaw>(self, law: &K) -> Self::Output;
}

/// A law's two faces on its state slice: any [`KindLaw`], or a
/// [`ChannelLaw`] dispatching to its variant's. Each face is written once,
/// as a [`KindVisitor`] the law runs on its kind.
pub trait SliceLaw: Copy {
    /// Runs `v` on the law, monomorphised for its kind.
    fn visit<V: KindVisitor>(&self, v: V) -> V::Output;

    /// Continuous-time face: the terms at state `s` for the measurement `y`
    /// and reference `r`, the input `limit` makes of the law's, and the state
    /// derivative for that input into `ds`.
    #[inline(always)]
    fn evaluate(
        &self,
        s: &[f64],
        y: f64,
        r: &Reference<f64>,
        limit: impl FnOnce(f64) -> f64,
        ds: &mut [f64],
    ) -> Evaluated {
        self.visit(Evaluate {
            at: Sample { s, y, r, limit },
            ds,
        })
    }

    /// Discrete-time face: the terms at state `s`, the input `limit` makes of
    /// the law's, and one [`KindLaw::advance`] of period `dt` with it, in
    /// place. On a fault the state is unchanged.
    #[inline(always)]
    fn step(
        &self,
        s: &mut [f64],
        y: f64,
        r: &Reference<f64>,
        limit: impl FnOnce(f64) -> f64,
        dt: f64,
    ) -> (Evaluated, Result<(), Fault>) {
        self.visit(StepOnce {
            at: Sample { s, y, r, limit },
            dt,
        })
    }

    /// As [`KindLaw::b0`].
    #[inline(always)]
    fn b0(&self) -> f64 {
        self.visit(B0)
    }

    /// Writes into `s` the state the law starts in from its first
    /// measurement `y` and reference `r` (the core's
    /// [`ControlLaw::measured_start`]); on a fault `s` is unchanged.
    fn start_measured(&self, s: &mut [f64], y: f64, r: &Reference<f64>) -> Result<(), Fault> {
        self.visit(StartMeasured { s, y, r })
    }
}

impl<K: KindLaw> SliceLaw for K {
    #[inline(always)]
    fn visit<V: KindVisitor>(&self, v: V) -> V::Output {
        v.visit(self)
    }
}

/// Where a law is evaluated: its state slice `s`, the measurement `y`, the
/// reference `r`, and what the caller's `limit` makes of its input.
struct Sample<'a, S, F> {
    s: S,
    y: f64,
    r: &'a Reference<f64>,
    limit: F,
}

/// [`SliceLaw::evaluate`].
struct Evaluate<'a, F> {
    at: Sample<'a, &'a [f64], F>,
    ds: &'a mut [f64],
}

impl<F: FnOnce(f64) -> f64> KindVisitor for Evaluate<'_, F> {
    type Output = Evaluated;
    #[inline(always)]
    fn visit<K: KindLaw>(self, law: &K) -> Evaluated {
        let Sample { s, y, r, limit } = self.at;
        let state = K::read(s);
        let terms = law.core().output(&state, y, r);
        let u = limit(terms.u());
        K::write(&law.core().derivative(&state, &terms, u), self.ds);
        Evaluated {
            u,
            terms: K::record(&terms),
        }
    }
}

/// [`SliceLaw::step`].
struct StepOnce<'a, F> {
    at: Sample<'a, &'a mut [f64], F>,
    dt: f64,
}

impl<F: FnOnce(f64) -> f64> KindVisitor for StepOnce<'_, F> {
    type Output = (Evaluated, Result<(), Fault>);
    #[inline(always)]
    fn visit<K: KindLaw>(self, law: &K) -> (Evaluated, Result<(), Fault>) {
        let Sample { s, y, r, limit } = self.at;
        let mut state = K::read(s);
        let terms = law.core().output(&state, y, r);
        let u = limit(terms.u());
        let stepped = law.advance(&mut state, &terms, y, u, self.dt);
        if stepped.is_ok() {
            K::write(&state, s);
        }
        let evaluated = Evaluated {
            u,
            terms: K::record(&terms),
        };
        (evaluated, stepped)
    }
}

/// [`SliceLaw::start_measured`].
struct StartMeasured<'a> {
    s: &'a mut [f64],
    y: f64,
    r: &'a Reference<f64>,
}

impl KindVisitor for StartMeasured<'_> {
    type Output = Result<(), Fault>;
    fn visit<K: KindLaw>(self, law: &K) -> Result<(), Fault> {
        let state = law.core().measured_start(self.y, self.r)?;
        K::write(&state, self.s);
        Ok(())
    }
}

/// [`SliceLaw::b0`].
struct B0;

impl KindVisitor for B0 {
    type Output = f64;
    #[inline(always)]
    fn visit<K: KindLaw>(self, law: &K) -> f64 {
        KindLaw::b0(law)
    }
}

/// An observer-based law whose observer can be stepped exactly for a
/// zero-order hold ([`Zoh`]).
pub trait ZohKind: KindLaw<Core = Self> + ControlLaw<f64> {
    /// Its observer discretised for the sample period `ts`.
    fn zoh_observer(&self, ts: f64) -> Result<ZohObserver<f64>, ConfigError>;

    /// The step with the observer stepped by `zoh` (the core's
    /// `advance_zoh`).
    fn advance_zoh(
        &self,
        zoh: &ZohObserver<f64>,
        state: &mut <Self as ControlLaw<f64>>::State,
        terms: &<Self as ControlLaw<f64>>::Terms,
        y: f64,
        u_applied: f64,
    ) -> Result<(), Fault>;
}

/// A law with its observer discretised by zero-order hold for sampled-data
/// mode ([`ZohKind`]); in every other respect the law itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Zoh<C> {
    /// The law.
    pub config: C,
    /// Its observer, discretised for the sample period.
    pub observer: ZohObserver<f64>,
}

/// `law` stepped by forward Euler, or with its observer by zero-order hold
/// ([`KindLaw::discretised`] of an observer-based law).
pub(crate) fn euler_or_zoh<C: ZohKind>(
    law: C,
    d: Discretisation,
    ts: f64,
) -> Result<ChannelLaw, ConfigError>
where
    ChannelLaw: From<C> + From<Zoh<C>>,
{
    Ok(match d {
        Discretisation::ForwardEuler => law.into(),
        Discretisation::ZeroOrderHold => Zoh {
            config: law,
            observer: law.zoh_observer(ts)?,
        }
        .into(),
    })
}

impl<C: ZohKind> KindLaw for Zoh<C>
where
    ChannelLaw: From<Zoh<C>>,
{
    type Core = C;
    const STATE_NAMES: [&'static str; LAW_STATE_LEN] = C::STATE_NAMES;
    const QUANTITIES: [Quantity; LAW_STATE_LEN] = C::QUANTITIES;
    const HAS_OBSERVER: bool = C::HAS_OBSERVER;

    fn core(&self) -> &C {
        &self.config
    }
    fn read(s: &[f64]) -> <C as ControlLaw<f64>>::State {
        C::read(s)
    }
    fn write(state: &<C as ControlLaw<f64>>::State, out: &mut [f64]) {
        C::write(state, out)
    }
    fn record(terms: &<C as ControlLaw<f64>>::Terms) -> RecordedTerms {
        C::record(terms)
    }
    fn b0(&self) -> f64 {
        KindLaw::b0(&self.config)
    }
    fn margin_terms(&self) -> Option<(f64, f64)> {
        self.config.margin_terms()
    }
    fn scale_terms(&self, g: f64) -> (f64, f64) {
        self.config.scale_terms(g)
    }
    fn output_limit(&self) -> f64 {
        self.config.output_limit()
    }
    /// The continuous-time law's.
    fn linear(&self) -> LinearLaw {
        self.config.linear()
    }

    /// Itself: already discretised.
    fn discretised(self, _d: Discretisation, _ts: f64) -> Result<ChannelLaw, ConfigError> {
        Ok(self.into())
    }

    fn advance(
        &self,
        state: &mut <C as ControlLaw<f64>>::State,
        terms: &<C as ControlLaw<f64>>::Terms,
        y: f64,
        u_applied: f64,
        _dt: f64,
    ) -> Result<(), Fault> {
        self.config
            .advance_zoh(&self.observer, state, terms, y, u_applied)
    }
}

/// The observer estimates held in the first three entries of `s`.
#[inline(always)]
pub(crate) fn read_eso(s: &[f64]) -> EsoState<f64> {
    EsoState {
        x1: s[0],
        x2: s[1],
        x3: s[2],
    }
}

/// Writes observer estimates into the first three entries of `out`.
#[inline(always)]
pub(crate) fn write_eso(v: &EsoState<f64>, out: &mut [f64]) {
    out[0] = v.x1;
    out[1] = v.x2;
    out[2] = v.x3;
}

/// An observer's fastest rate, `max(l1/εo, √(l2/εo), ∛(l3/εo))`.
pub(crate) fn observer_rate(g: &EsoGains<f64>) -> f64 {
    let e = g.eps_o();
    let faster = (g.l1() / e).abs().max((g.l2() / e).abs().sqrt());
    max_cbrt(faster, (g.l3() / e).abs())
}

/// `max(m, ∛c)` for `m ≥ 0` (or NaN), the cube root taken only when it can be
/// the larger: an ESO's `∛(l3/εo)` is rarely its fastest rate, and the first
/// cube root of a process asks the processor for its features (the `cbrt`
/// linked here, compiler-builtins' port of a correctly rounded one, picks
/// its fused multiply-add with `cpuid`), an instruction a hypervisor makes
/// slow (about 40 µs of a short run, measured with `perf`). The same bits as
/// `m.max(c.cbrt())`: the root is skipped only when `m³` is a normal number
/// and `c ≤ m³ (1 − 8ε)`, a margin that covers the rounding of `m³` (1.5ε)
/// and a root up to 2 ulp off.
pub(crate) fn max_cbrt(m: f64, c: f64) -> f64 {
    let cube = m * m * m;
    if cube.is_normal() && c <= cube * (1.0 - 8.0 * f64::EPSILON) {
        m
    } else {
        m.max(c.cbrt())
    }
}

/// The largest of `values` (`f64::max` passes over a NaN).
pub(crate) fn largest(values: &[f64]) -> f64 {
    values.iter().copied().fold(0.0, f64::max)
}

/// Declares the controller kinds, the channel laws and their parameters:
/// `kinds` lists each kind's variant with its [`Kind`] type; `laws` each
/// law's variant with its [`KindLaw`] type; `params` each parameters'
/// variant with its type. Produces [`ControllerKind`] (with `ALL`, names,
/// colour, channel tables), [`ChannelLaw`] (with the dispatch of every
/// [`KindLaw`] method) and [`ChannelParams`].
macro_rules! registry {
    (
        kinds { $($(#[$kdoc:meta])* $kind:ident($kty:ty),)+ }
        laws { $($(#[$ldoc:meta])* $law:ident($ty:ty),)+ }
        params { $($(#[$pdoc:meta])* $param:ident($pty:ty),)+ }
    ) => {
        /// Controller kinds, as written in scenario files.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum ControllerKind {
            $($(#[$kdoc])* $kind,)+
        }

        impl ControllerKind {
            /// Every kind, in the order reports list them.
            pub const ALL: &'static [ControllerKind] = &[$(ControllerKind::$kind,)+];

            /// The registry's entry of this kind.
            pub fn info(&self) -> &'static KindInfo {
                match self {
                    $(ControllerKind::$kind => &<$kty as Kind>::INFO,)+
                }
            }

            /// The law and parameters of the channel table at `path`
            /// (placed by `at`), read as this kind's own keys.
            pub(crate) fn channel(
                &self,
                at: &ChannelAt,
                path: &[Step],
            ) -> Result<(ChannelLaw, ChannelParams), ScenarioError> {
                match self {
                    $(ControllerKind::$kind => channel::read_channel::<$kty>(at, path),)+
                }
            }
        }

        /// The parameters of one channel of a controller, as given (for
        /// reports).
        #[derive(Clone, Debug, PartialEq, Serialize)]
        #[serde(untagged)]
        pub enum ChannelParams {
            $($(#[$pdoc])* $param($pty),)+
        }

        $(impl From<$pty> for ChannelParams {
            fn from(p: $pty) -> Self {
                ChannelParams::$param(p)
            }
        })+

        impl KindParams for ChannelParams {
            fn text(&self) -> String {
                match self {
                    $(ChannelParams::$param(p) => p.text(),)+
                }
            }
            fn b0(&self) -> Option<f64> {
                match self {
                    $(ChannelParams::$param(p) => p.b0(),)+
                }
            }
        }

        /// The control law of one channel.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum ChannelLaw {
            $($(#[$ldoc])* $law($ty),)+
        }

        $(impl From<$ty> for ChannelLaw {
            fn from(law: $ty) -> Self {
                ChannelLaw::$law(law)
            }
        })+

        impl ChannelLaw {
            /// This law for sampled-data mode at period `ts` with
            /// discretisation `d`.
            pub fn discretised(self, d: Discretisation, ts: f64) -> Result<ChannelLaw, ConfigError> {
                match self {
                    $(ChannelLaw::$law(l) => l.discretised(d, ts),)+
                }
            }

            /// Names of the state slice entries, for messages.
            pub fn state_names(&self) -> [&'static str; LAW_STATE_LEN] {
                match self {
                    $(ChannelLaw::$law(_) => <$ty as KindLaw>::STATE_NAMES,)+
                }
            }

            /// What each entry of the state slice measures.
            pub fn quantities(&self) -> [Quantity; LAW_STATE_LEN] {
                match self {
                    $(ChannelLaw::$law(_) => <$ty as KindLaw>::QUANTITIES,)+
                }
            }

            /// True when the law estimates the extended state.
            pub fn has_observer(&self) -> bool {
                match self {
                    $(ChannelLaw::$law(_) => <$ty as KindLaw>::HAS_OBSERVER,)+
                }
            }

            /// As [`KindLaw::b0`].
            pub fn b0(&self) -> f64 {
                match self {
                    $(ChannelLaw::$law(l) => KindLaw::b0(l),)+
                }
            }

            /// As [`KindLaw::margin_terms`].
            pub fn margin_terms(&self) -> Option<(f64, f64)> {
                match self {
                    $(ChannelLaw::$law(l) => l.margin_terms(),)+
                }
            }

            /// As [`KindLaw::scale_terms`].
            pub fn scale_terms(&self, g: f64) -> (f64, f64) {
                match self {
                    $(ChannelLaw::$law(l) => l.scale_terms(g),)+
                }
            }

            /// As [`KindLaw::output_limit`].
            pub fn output_limit(&self) -> f64 {
                match self {
                    $(ChannelLaw::$law(l) => l.output_limit(),)+
                }
            }

            /// As [`KindLaw::linear`].
            pub fn linear(&self) -> LinearLaw {
                match self {
                    $(ChannelLaw::$law(l) => l.linear(),)+
                }
            }

        }

        impl SliceLaw for ChannelLaw {
            #[inline]
            fn visit<V: KindVisitor>(&self, v: V) -> V::Output {
                match self {
                    $(ChannelLaw::$law(l) => v.visit(l),)+
                }
            }
        }
    };
}

impl ControllerKind {
    /// The scenario-file spelling.
    pub fn as_str(&self) -> &'static str {
        self.info().name
    }

    /// The kind spelled `s`, if any.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|k| k.as_str() == s)
    }

    /// The colour the kind is drawn in.
    pub fn color(&self) -> Rgb {
        self.info().color
    }

    /// Where its linearisation is exact.
    pub fn linear_region(&self) -> &'static str {
        self.info().linear_region
    }
}

registry! {
    kinds {
        /// ESO-based SMC: PD sliding surface (the paper's baseline).
        EsoSmc(sliding_mode::EsoSmc),
        /// ESO-based PIDSMC: PID sliding surface (the paper's proposal).
        EsoPidSmc(sliding_mode::EsoPidSmc),
        /// PID with filtered derivative and back-calculation anti-windup.
        Pid(pid::Pid),
        /// Second-order linear ADRC.
        Adrc(adrc::Adrc),
    }
    laws {
        /// An ESO-based sliding-mode law (SMC or PIDSMC, by its surface).
        SlidingMode(esosmc_core::SlidingModeConfig<f64>),
        /// The same, with the observer discretised by zero-order hold.
        SlidingModeZoh(Zoh<esosmc_core::SlidingModeConfig<f64>>),
        /// PID.
        Pid(esosmc_core::PidConfig<f64>),
        /// Linear ADRC.
        Adrc(esosmc_core::AdrcConfig<f64>),
        /// Linear ADRC with its observer discretised by zero-order hold.
        AdrcZoh(Zoh<esosmc_core::AdrcConfig<f64>>),
    }
    params {
        /// `eso-smc` and `eso-pidsmc`.
        SlidingMode(SlidingModeParams),
        /// `pid`.
        Pid(PidParams),
        /// `adrc`.
        Adrc(AdrcParams),
    }
}

impl ChannelParams {
    /// The sliding-mode parameters, for the kinds that have them.
    pub fn sliding_mode(&self) -> Option<&SlidingModeParams> {
        match self {
            ChannelParams::SlidingMode(p) => Some(p),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use esosmc_core::{
        AdrcConfig, PidConfig, SlidingModeConfig, SlidingModeState, StateVector, Surface,
    };

    fn pidsmc() -> SlidingModeConfig<f64> {
        let observer = EsoGains::from_bandwidth(15.0, 1.0).unwrap();
        SlidingModeConfig::new(observer, Surface::pid(5.0, 2.5).unwrap(), 50.0, 1.0, 1.0).unwrap()
    }

    #[test]
    fn max_cbrt_is_the_larger_of_m_and_the_cube_root() {
        // Over magnitudes from 1e-300 to 1e300 on both sides, near equality
        // (c = m³ and its neighbours), and the special values: the same bits
        // as taking the cube root every time.
        let mut values = vec![0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN];
        for k in -60..=60 {
            for m in [1.0, 2.7, 9.3] {
                let v = m * 10f64.powi(5 * k);
                values.extend([v, -v]);
            }
        }
        let mut compared = 0;
        for &m in values.iter().filter(|m| m.is_nan() || **m >= 0.0) {
            let cube = m * m * m;
            let below = cube * (1.0 - 8.0 * f64::EPSILON);
            let near = [
                cube,
                f64::from_bits(cube.to_bits() + 1),
                f64::from_bits(cube.to_bits().saturating_sub(1)),
                below,
                f64::from_bits(below.to_bits() + 1),
                1.5 * cube,
                0.5 * cube,
            ];
            for &c in values.iter().chain(&near) {
                let want = m.max(c.cbrt());
                let got = max_cbrt(m, c);
                assert!(
                    got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                    "max_cbrt({m:e}, {c:e}) = {got:e}, want {want:e}"
                );
                compared += 1;
            }
        }
        assert!(compared > 100_000, "{compared}");
    }

    #[test]
    fn the_slice_faces_are_the_core_faces_with_the_limited_input() {
        let c = pidsmc();
        let law = ChannelLaw::from(c);
        let s = [0.1, -0.2, 0.7, 0.05];
        let state = SlidingModeState {
            xhat: read_eso(&s),
            z: s[3],
        };
        let (y, r) = (0.6, Reference::constant(0.3));
        let limit = |u: f64| u.clamp(-2.0, 2.0);
        let terms = c.output(&state, y, &r);
        assert!(terms.u.abs() > 2.0, "the limit acts: u = {}", terms.u);
        let mut ds = [0.0; LAW_STATE_LEN];
        let ev = law.evaluate(&s, y, &r, limit, &mut ds);
        assert_eq!(ev.u, limit(terms.u));
        assert_eq!(
            (ev.terms.u, ev.terms.s_hat, ev.terms.z),
            (terms.u, terms.s_hat, 0.05)
        );
        let d = c.derivative(&state, &terms, ev.u);
        assert_eq!(ds, [d.xhat.x1, d.xhat.x2, d.xhat.x3, d.z]);
        let mut stepped = s;
        let (ev, ok) = law.step(&mut stepped, y, &r, limit, 1e-3);
        assert_eq!((ok, ev.u), (Ok(()), limit(terms.u)));
        let next = state.zip_map(&d, |x, dx| x + 1e-3 * dx);
        assert_eq!(stepped, [next.xhat.x1, next.xhat.x2, next.xhat.x3, next.z]);
    }

    #[test]
    fn a_refused_step_leaves_the_slice_as_it_was() {
        let adrc = AdrcConfig::from_bandwidths(20.0, 4.0, 2.0).unwrap();
        // Forward Euler sees the NaN through its innovation; the exact step
        // checks the measurement it steps with.
        let zoh = ChannelLaw::from(adrc).discretised(Discretisation::ZeroOrderHold, 1e-2);
        for (law, fault) in [
            (ChannelLaw::from(adrc), Fault::Overflow),
            (zoh.unwrap(), Fault::NonFiniteMeasurement),
        ] {
            let mut s = [0.5, 0.1, 3.0, 0.0];
            let (_, ok) = law.step(&mut s, f64::NAN, &Reference::constant(1.0), |u| u, 1e-2);
            assert_eq!(ok, Err(fault), "{law:?}");
            assert_eq!(s, [0.5, 0.1, 3.0, 0.0]);
        }
    }

    #[test]
    fn pid_records_its_input_and_nan_for_what_it_does_not_compute() {
        let law = ChannelLaw::from(PidConfig::new(2.0, 1.0, 0.5, 0.01, 0.0, -1.0, 1.0).unwrap());
        let mut ds = [0.0; LAW_STATE_LEN];
        let ev = law.evaluate(&[0.0; 4], 0.2, &Reference::constant(0.5), |u| u, &mut ds);
        assert!(ev.terms.u.is_finite() && ev.terms.u == ev.u);
        assert!(ev.terms.s_hat.is_nan() && ev.terms.sigma.is_nan() && ev.terms.z.is_nan());
        assert!(!ev.terms.xhat.is_finite() && !law.has_observer());
        assert_eq!((law.b0(), law.output_limit()), (1.0, 1.0));
    }

    #[test]
    fn every_kind_has_its_own_name_and_colour() {
        for (i, a) in ControllerKind::ALL.iter().enumerate() {
            assert_eq!(ControllerKind::parse(a.as_str()), Some(*a));
            for b in &ControllerKind::ALL[i + 1..] {
                assert_ne!(a.as_str(), b.as_str());
                assert_ne!(a.color(), b.color(), "{a:?} and {b:?}");
            }
        }
        assert_eq!(ControllerKind::parse("lqr"), None);
    }
}
