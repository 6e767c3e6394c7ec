//! The ESO-based sliding-mode kinds: `eso-smc` (PD surface, the paper's
//! baseline) and `eso-pidsmc` (PID surface, the paper's proposal), one law
//! ([`SlidingModeConfig`], eqs 25, 27, 35-37), stepped by forward Euler or,
//! for the observer, by its exact zero-order hold ([`SlidingModeZoh`]).

use super::{
    largest, observer_rate, read_eso, write_eso, ChannelLaw, Discretisation, KindInfo, KindLaw,
    Quantity, RecordedTerms, LAW_STATE_LEN,
};
use esosmc_core::{
    ConfigError, Fault, SlidingModeConfig, SlidingModeState, SlidingModeTerms, ZohObserver,
};

/// The `eso-smc` kind.
pub const ESO_SMC: KindInfo = KindInfo {
    name: "eso-smc",
    color: [31, 119, 180],
    linear_region: LINEAR_REGION,
};

/// The `eso-pidsmc` kind.
pub const ESO_PIDSMC: KindInfo = KindInfo {
    name: "eso-pidsmc",
    color: [217, 95, 2],
    linear_region: LINEAR_REGION,
};

const LINEAR_REGION: &str =
    "inside both boundary layers, sat(y - x̂1, εo) = (y - x̂1)/εo and sat(ŝ, εc) = ŝ/εc";

/// The state slice: `[x̂1, x̂2, x̂3, z]`.
const STATE_NAMES: [&str; LAW_STATE_LEN] = ["xhat1", "xhat2", "xhat3", "z"];
const QUANTITIES: [Quantity; LAW_STATE_LEN] = [
    Quantity::Position,
    Quantity::Velocity,
    Quantity::Acceleration,
    Quantity::ErrorIntegral,
];

#[inline(always)]
fn read(s: &[f64]) -> SlidingModeState<f64> {
    SlidingModeState {
        xhat: read_eso(s),
        z: s[3],
    }
}

#[inline(always)]
fn write(v: &SlidingModeState<f64>, out: &mut [f64]) {
    write_eso(&v.xhat, out);
    out[3] = v.z;
}

/// Every term is recorded as computed.
#[inline(always)]
fn record(t: &SlidingModeTerms<f64>) -> RecordedTerms {
    RecordedTerms {
        u: t.u,
        s_hat: t.s_hat,
        sigma: t.sigma,
        z: t.z,
        xhat: t.xhat,
    }
}

/// `(K, l1/εo)` of eq 44.
fn margin_terms(c: &SlidingModeConfig<f64>) -> Option<(f64, f64)> {
    Some((c.k(), c.observer().l1() / c.observer().eps_o()))
}

/// The fastest rate `max(c1, √c2, K/εc, the observer's)`, and the drive `K`.
fn scale_terms(c: &SlidingModeConfig<f64>) -> (f64, f64) {
    let s = c.surface();
    (
        largest(&[
            s.c1().abs(),
            s.c2().abs().sqrt(),
            (c.k() / c.eps_c()).abs(),
            observer_rate(c.observer()),
        ]),
        c.k().abs(),
    )
}

/// A sliding-mode law with its observer discretised by zero-order hold
/// ([`SlidingModeConfig::advance_zoh`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlidingModeZoh {
    /// The law.
    pub config: SlidingModeConfig<f64>,
    /// Its observer, discretised for the sample period.
    pub observer: ZohObserver<f64>,
}

impl KindLaw for SlidingModeConfig<f64> {
    type Core = SlidingModeConfig<f64>;
    const STATE_NAMES: [&'static str; LAW_STATE_LEN] = STATE_NAMES;
    const QUANTITIES: [Quantity; LAW_STATE_LEN] = QUANTITIES;
    const HAS_OBSERVER: bool = true;

    #[inline(always)]
    fn core(&self) -> &Self::Core {
        self
    }
    #[inline(always)]
    fn read(s: &[f64]) -> SlidingModeState<f64> {
        read(s)
    }
    #[inline(always)]
    fn write(state: &SlidingModeState<f64>, out: &mut [f64]) {
        write(state, out)
    }
    #[inline(always)]
    fn record(terms: &SlidingModeTerms<f64>) -> RecordedTerms {
        record(terms)
    }
    #[inline(always)]
    fn b0(&self) -> f64 {
        SlidingModeConfig::b0(self)
    }
    fn margin_terms(&self) -> Option<(f64, f64)> {
        margin_terms(self)
    }
    fn scale_terms(&self, _g: f64) -> (f64, f64) {
        scale_terms(self)
    }

    fn discretised(self, d: Discretisation, ts: f64) -> Result<ChannelLaw, ConfigError> {
        Ok(match d {
            Discretisation::ForwardEuler => ChannelLaw::SlidingMode(self),
            Discretisation::ZeroOrderHold => ChannelLaw::SlidingModeZoh(SlidingModeZoh {
                config: self,
                observer: ZohObserver::new(*self.observer(), self.b0(), ts)?,
            }),
        })
    }
}

impl KindLaw for SlidingModeZoh {
    type Core = SlidingModeConfig<f64>;
    const STATE_NAMES: [&'static str; LAW_STATE_LEN] = STATE_NAMES;
    const QUANTITIES: [Quantity; LAW_STATE_LEN] = QUANTITIES;
    const HAS_OBSERVER: bool = true;

    fn core(&self) -> &Self::Core {
        &self.config
    }
    fn read(s: &[f64]) -> SlidingModeState<f64> {
        read(s)
    }
    fn write(state: &SlidingModeState<f64>, out: &mut [f64]) {
        write(state, out)
    }
    fn record(terms: &SlidingModeTerms<f64>) -> RecordedTerms {
        record(terms)
    }
    fn b0(&self) -> f64 {
        self.config.b0()
    }
    fn margin_terms(&self) -> Option<(f64, f64)> {
        margin_terms(&self.config)
    }
    fn scale_terms(&self, _g: f64) -> (f64, f64) {
        scale_terms(&self.config)
    }

    fn discretised(self, _d: Discretisation, _ts: f64) -> Result<ChannelLaw, ConfigError> {
        Ok(ChannelLaw::SlidingModeZoh(self))
    }

    fn advance(
        &self,
        state: &mut SlidingModeState<f64>,
        terms: &SlidingModeTerms<f64>,
        y: f64,
        u_applied: f64,
        _dt: f64,
    ) -> Result<(), Fault> {
        self.config
            .advance_zoh(&self.observer, state, terms, y, u_applied)
    }
}
