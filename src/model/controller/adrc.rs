//! The `adrc` kind: second-order linear ADRC ([`AdrcConfig`]), stepped by
//! forward Euler or, for its observer, by the exact zero-order hold
//! ([`AdrcZoh`]). It has no sliding variable (`s_hat` is NaN) and no error
//! integral (`z` is zero).

use super::{
    largest, observer_rate, read_eso, write_eso, ChannelLaw, Discretisation, KindInfo, KindLaw,
    Quantity, RecordedTerms, LAW_STATE_LEN,
};
use esosmc_core::{AdrcConfig, AdrcTerms, ConfigError, EsoState, Fault, ZohObserver};

/// The `adrc` kind.
pub const ADRC: KindInfo = KindInfo {
    name: "adrc",
    color: [231, 41, 138],
    linear_region: "the whole law (it has no saturation)",
};

/// The state slice: `[x̂1, x̂2, x̂3, -]`.
const STATE_NAMES: [&str; LAW_STATE_LEN] = ["xhat1", "xhat2", "xhat3", "-"];
const QUANTITIES: [Quantity; LAW_STATE_LEN] = [
    Quantity::Position,
    Quantity::Velocity,
    Quantity::Acceleration,
    Quantity::Position,
];

/// `u`, the innovation `y - x̂1` as σ, `x̂`; `z` zero, `ŝ` NaN.
#[inline(always)]
fn record(t: &AdrcTerms<f64>) -> RecordedTerms {
    RecordedTerms {
        u: t.u,
        s_hat: f64::NAN,
        sigma: t.innovation,
        z: 0.0,
        xhat: t.xhat,
    }
}

/// The fastest rate `max(the observer's, kd, √kp)`; no switching drive.
fn scale_terms(c: &AdrcConfig<f64>) -> (f64, f64) {
    (
        largest(&[
            observer_rate(c.observer()),
            c.kd().abs(),
            c.kp().abs().sqrt(),
        ]),
        0.0,
    )
}

/// Linear ADRC with its observer discretised by zero-order hold
/// ([`AdrcConfig::advance_zoh`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdrcZoh {
    /// The law.
    pub config: AdrcConfig<f64>,
    /// Its observer, discretised for the sample period.
    pub observer: ZohObserver<f64>,
}

impl KindLaw for AdrcConfig<f64> {
    type Core = AdrcConfig<f64>;
    const STATE_NAMES: [&'static str; LAW_STATE_LEN] = STATE_NAMES;
    const QUANTITIES: [Quantity; LAW_STATE_LEN] = QUANTITIES;
    const HAS_OBSERVER: bool = true;

    #[inline(always)]
    fn core(&self) -> &Self::Core {
        self
    }
    #[inline(always)]
    fn read(s: &[f64]) -> EsoState<f64> {
        read_eso(s)
    }
    #[inline(always)]
    fn write(state: &EsoState<f64>, out: &mut [f64]) {
        write_eso(state, out)
    }
    #[inline(always)]
    fn record(terms: &AdrcTerms<f64>) -> RecordedTerms {
        record(terms)
    }
    fn b0(&self) -> f64 {
        AdrcConfig::b0(self)
    }
    fn scale_terms(&self, _g: f64) -> (f64, f64) {
        scale_terms(self)
    }

    fn discretised(self, d: Discretisation, ts: f64) -> Result<ChannelLaw, ConfigError> {
        Ok(match d {
            Discretisation::ForwardEuler => ChannelLaw::Adrc(self),
            Discretisation::ZeroOrderHold => ChannelLaw::AdrcZoh(AdrcZoh {
                config: self,
                observer: ZohObserver::new(*self.observer(), self.b0(), ts)?,
            }),
        })
    }
}

impl KindLaw for AdrcZoh {
    type Core = AdrcConfig<f64>;
    const STATE_NAMES: [&'static str; LAW_STATE_LEN] = STATE_NAMES;
    const QUANTITIES: [Quantity; LAW_STATE_LEN] = QUANTITIES;
    const HAS_OBSERVER: bool = true;

    fn core(&self) -> &Self::Core {
        &self.config
    }
    fn read(s: &[f64]) -> EsoState<f64> {
        read_eso(s)
    }
    fn write(state: &EsoState<f64>, out: &mut [f64]) {
        write_eso(state, out)
    }
    fn record(terms: &AdrcTerms<f64>) -> RecordedTerms {
        record(terms)
    }
    fn b0(&self) -> f64 {
        self.config.b0()
    }
    fn scale_terms(&self, _g: f64) -> (f64, f64) {
        scale_terms(&self.config)
    }

    fn discretised(self, _d: Discretisation, _ts: f64) -> Result<ChannelLaw, ConfigError> {
        Ok(ChannelLaw::AdrcZoh(self))
    }

    fn advance(
        &self,
        state: &mut EsoState<f64>,
        terms: &AdrcTerms<f64>,
        y: f64,
        u_applied: f64,
        _dt: f64,
    ) -> Result<(), Fault> {
        self.config
            .advance_zoh(&self.observer, state, terms, y, u_applied)
    }
}
