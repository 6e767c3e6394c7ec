//! The `adrc` kind: second-order linear ADRC ([`AdrcConfig`]), stepped by
//! forward Euler or, for its observer, by the exact zero-order hold
//! ([`Zoh`](super::Zoh)). It has no sliding variable (`s_hat` is NaN) and no error
//! integral (`z` is zero).

use super::channel::{ChannelAt, Kind};
use super::linear::{Affine, LinearLaw};
use super::KindParams;
use super::{
    euler_or_zoh, largest, observer_rate, read_eso, write_eso, ChannelLaw, ChannelParams,
    Discretisation, KindInfo, KindLaw, Quantity, RecordedTerms, ZohKind, LAW_STATE_LEN,
};
use crate::scenario::keys::SNum;
use crate::scenario::ScenarioError;
use esosmc_core::{AdrcConfig, AdrcTerms, ConfigError, EsoState, Fault, ZohObserver};
use serde::{Deserialize, Serialize};

/// The `adrc` kind.
pub struct Adrc;

impl Kind for Adrc {
    const INFO: KindInfo = KindInfo {
        name: "adrc",
        color: [231, 41, 138],
        linear_region: "the whole law (it has no saturation)",
    };
    type Keys = AdrcKeys;

    fn channel(
        keys: &AdrcKeys,
        at: &ChannelAt,
    ) -> Result<(ChannelLaw, ChannelParams), ScenarioError> {
        let b0 = at.need(&keys.b0, "b0")?;
        let wo = at.positive(&keys.observer_bandwidth, "observer_bandwidth")?;
        let wc = at.positive(&keys.controller_bandwidth, "controller_bandwidth")?;
        let cfg = AdrcConfig::from_bandwidths(wo, wc, b0.get_ref().0)
            .map_err(|e| at.cx.config(e, b0.span(), at.key))?;
        let params = AdrcParams {
            b0: b0.get_ref().0,
            observer_bandwidth: wo,
            controller_bandwidth: wc,
        };
        Ok((cfg.into(), params.into()))
    }
}

/// The keys of an `adrc` channel table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdrcKeys {
    b0: Option<SNum>,
    observer_bandwidth: Option<SNum>,
    controller_bandwidth: Option<SNum>,
}

/// Parameters of a linear ADRC channel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AdrcParams {
    /// Nominal input gain `b0`.
    pub b0: f64,
    /// Observer bandwidth `ωo` (rad/s).
    pub observer_bandwidth: f64,
    /// Controller bandwidth `ωc` (rad/s).
    pub controller_bandwidth: f64,
}

impl KindParams for AdrcParams {
    fn text(&self) -> String {
        format!(
            "b0 = {}, ωo = {}, ωc = {}",
            self.b0, self.observer_bandwidth, self.controller_bandwidth
        )
    }
    fn b0(&self) -> Option<f64> {
        Some(self.b0)
    }
}

impl KindLaw for AdrcConfig<f64> {
    type Core = AdrcConfig<f64>;
    /// The state slice: `[x̂1, x̂2, x̂3, -]`.
    const STATE_NAMES: [&'static str; LAW_STATE_LEN] = ["xhat1", "xhat2", "xhat3", "-"];
    /// (The unused entry stays zero.)
    const QUANTITIES: [Quantity; LAW_STATE_LEN] = [
        Quantity::Position,
        Quantity::Velocity,
        Quantity::Acceleration,
        Quantity::Position,
    ];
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
    fn b0(&self) -> f64 {
        AdrcConfig::b0(self)
    }

    /// The fastest rate `max(the observer's, kd, √kp)`; no switching drive.
    fn scale_terms(&self, _g: f64) -> (f64, f64) {
        (
            largest(&[
                observer_rate(self.observer()),
                self.kd().abs(),
                self.kp().abs().sqrt(),
            ]),
            0.0,
        )
    }

    /// The observer `x̂' = A x̂ + B u + L (y - x̂1)` with
    /// `u = (-kp x̂1 - kd x̂2 - x̂3)/b0`.
    fn linear(&self) -> LinearLaw {
        let n = 3;
        let x = |i| Affine::state(n, i);
        let o = self.observer();
        let sigma = Affine::input(n) + &(&x(0) * -1.0);
        let u0 = (&x(0) * -self.kp()) + &(&x(1) * -self.kd());
        let u = &(u0 + &(&x(2) * -1.0)) * (1.0 / AdrcConfig::b0(self));
        let rows = [
            x(1) + &(&sigma * o.l1()),
            x(2) + &(&sigma * o.l2()) + &(&u * AdrcConfig::b0(self)),
            &sigma * o.l3(),
        ];
        LinearLaw::new(vec!["xhat1", "xhat2", "xhat3"], &rows, &u)
    }

    /// Forward Euler, or the observer by zero-order hold ([`Zoh`](super::Zoh)).
    fn discretised(self, d: Discretisation, ts: f64) -> Result<ChannelLaw, ConfigError> {
        euler_or_zoh(self, d, ts)
    }
}

impl ZohKind for AdrcConfig<f64> {
    fn zoh_observer(&self, ts: f64) -> Result<ZohObserver<f64>, ConfigError> {
        ZohObserver::new(*self.observer(), self.b0(), ts)
    }

    fn advance_zoh(
        &self,
        zoh: &ZohObserver<f64>,
        state: &mut EsoState<f64>,
        terms: &AdrcTerms<f64>,
        y: f64,
        u_applied: f64,
    ) -> Result<(), Fault> {
        AdrcConfig::advance_zoh(self, zoh, state, terms, y, u_applied)
    }
}
