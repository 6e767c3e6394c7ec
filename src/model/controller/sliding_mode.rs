//! The ESO-based sliding-mode kinds: `eso-smc` (PD surface, the paper's
//! baseline) and `eso-pidsmc` (PID surface, the paper's proposal), one law
//! ([`SlidingModeConfig`], eqs 25, 27, 35-37), stepped by forward Euler or,
//! for the observer, by its exact zero-order hold ([`Zoh`](super::Zoh)).

use super::{
    euler_or_zoh, largest, observer_rate, read_eso, write_eso, ChannelLaw, Discretisation,
    KindInfo, KindLaw, Quantity, RecordedTerms, ZohKind, LAW_STATE_LEN,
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

impl KindLaw for SlidingModeConfig<f64> {
    type Core = SlidingModeConfig<f64>;
    /// The state slice: `[x̂1, x̂2, x̂3, z]`.
    const STATE_NAMES: [&'static str; LAW_STATE_LEN] = ["xhat1", "xhat2", "xhat3", "z"];
    const QUANTITIES: [Quantity; LAW_STATE_LEN] = [
        Quantity::Position,
        Quantity::Velocity,
        Quantity::Acceleration,
        Quantity::ErrorIntegral,
    ];
    const HAS_OBSERVER: bool = true;

    #[inline(always)]
    fn core(&self) -> &Self::Core {
        self
    }
    #[inline(always)]
    fn read(s: &[f64]) -> SlidingModeState<f64> {
        SlidingModeState {
            xhat: read_eso(s),
            z: s[3],
        }
    }
    #[inline(always)]
    fn write(state: &SlidingModeState<f64>, out: &mut [f64]) {
        write_eso(&state.xhat, out);
        out[3] = state.z;
    }

    /// Every term as computed.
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
    #[inline(always)]
    fn b0(&self) -> f64 {
        SlidingModeConfig::b0(self)
    }

    /// `(K, l1/εo)` of eq 44.
    fn margin_terms(&self) -> Option<(f64, f64)> {
        Some((self.k(), self.observer().l1() / self.observer().eps_o()))
    }

    /// The fastest rate `max(c1, √c2, K/εc, the observer's)`, and the drive
    /// `K`.
    fn scale_terms(&self, _g: f64) -> (f64, f64) {
        let s = self.surface();
        (
            largest(&[
                s.c1().abs(),
                s.c2().abs().sqrt(),
                (self.k() / self.eps_c()).abs(),
                observer_rate(self.observer()),
            ]),
            self.k().abs(),
        )
    }

    /// Forward Euler, or the observer by zero-order hold ([`Zoh`](super::Zoh)).
    fn discretised(self, d: Discretisation, ts: f64) -> Result<ChannelLaw, ConfigError> {
        euler_or_zoh(self, d, ts)
    }
}

impl ZohKind for SlidingModeConfig<f64> {
    fn zoh_observer(&self, ts: f64) -> Result<ZohObserver<f64>, ConfigError> {
        ZohObserver::new(*self.observer(), self.b0(), ts)
    }

    fn advance_zoh(
        &self,
        zoh: &ZohObserver<f64>,
        state: &mut SlidingModeState<f64>,
        terms: &SlidingModeTerms<f64>,
        y: f64,
        u_applied: f64,
    ) -> Result<(), Fault> {
        SlidingModeConfig::advance_zoh(self, zoh, state, terms, y, u_applied)
    }
}
