//! The ESO-based sliding-mode kinds: `eso-smc` (PD surface, the paper's
//! baseline) and `eso-pidsmc` (PID surface, the paper's proposal), one law
//! ([`SlidingModeConfig`], eqs 25, 27, 35-37), stepped by forward Euler or,
//! for the observer, by its exact zero-order hold ([`Zoh`](super::Zoh)).

use super::channel::{ChannelAt, Kind};
use super::linear::{Affine, LinearLaw};
use super::KindParams;
use super::{
    euler_or_zoh, largest, observer_rate, read_eso, write_eso, ChannelLaw, ChannelParams,
    Discretisation, KindInfo, KindLaw, Quantity, RecordedTerms, ZohKind, LAW_STATE_LEN,
};
use crate::scenario::keys::{Fixed, SNum};
use crate::scenario::ScenarioError;
use esosmc_core::{
    ConfigError, EsoGains, Fault, SlidingModeConfig, SlidingModeState, SlidingModeTerms, Surface,
    ZohObserver,
};
use serde::{Deserialize, Serialize};
use std::ops::Range;
use toml::Spanned;

/// Declares the channel table of a sliding-mode kind: the keys every
/// sliding-mode kind has (`b0`, the observer's, `k`, `eps_c`, `c1`), then
/// `extra`, and the law they make.
macro_rules! sliding_mode_keys {
    ($(#[$doc:meta])* $name:ident { $($extra:ident),* }) => {
        $(#[$doc])*
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            b0: Option<SNum>,
            observer_bandwidth: Option<SNum>,
            l: Option<Spanned<Fixed<3>>>,
            eps_o: Option<SNum>,
            k: Option<SNum>,
            eps_c: Option<SNum>,
            c1: Option<SNum>,
            $($extra: Option<SNum>,)*
        }

        impl $name {
            /// The law of these keys with the surface `surface` makes of `c1`.
            fn law(
                &self,
                at: &ChannelAt,
                surface: impl FnOnce(f64) -> SurfaceOf,
            ) -> Result<(ChannelLaw, ChannelParams), ScenarioError> {
                let (cx, key) = (at.cx, at.key);
                let eps_o_n = at.need(&self.eps_o, "eps_o")?;
                let eps_o = cx.positive(&eps_o_n, &at.k("eps_o"))?;
                let (observer, bandwidth) = self.observer(at, &eps_o_n, eps_o)?;
                let c1_n = at.need(&self.c1, "c1")?;
                let c1 = cx.positive(&c1_n, &at.k("c1"))?;
                let (made, c2) = surface(c1)?;
                let surface = made.map_err(|e| cx.config(e, c1_n.span(), key))?;
                let kk = at.positive(&self.k, "k")?;
                let eps_c_n = at.need(&self.eps_c, "eps_c")?;
                let eps_c = cx.positive(&eps_c_n, &at.k("eps_c"))?;
                let b0_n = at.need(&self.b0, "b0")?;
                let b0 = b0_n.get_ref().0;
                let cfg = SlidingModeConfig::new(observer, surface, kk, eps_c, b0)
                    .map_err(|e| cx.config(e, too_small_at(e, &eps_c_n, &b0_n), key))?;
                let params = SlidingModeParams {
                    b0,
                    observer_bandwidth: bandwidth,
                    l: [observer.l1(), observer.l2(), observer.l3()],
                    eps_o,
                    k: kk,
                    eps_c,
                    c1,
                    c2,
                };
                Ok((cfg.into(), params.into()))
            }

            /// The observer gains, from `observer_bandwidth` (also returned) or `l`.
            fn observer(
                &self,
                at: &ChannelAt,
                eps_o_n: &SNum,
                eps_o: f64,
            ) -> Result<(EsoGains<f64>, Option<f64>), ScenarioError> {
                let (cx, key) = (at.cx, at.key);
                match (&self.observer_bandwidth, &self.l) {
                    (Some(a), None) => {
                        let bw = cx.positive(a, &at.k("observer_bandwidth"))?;
                        let g = EsoGains::from_bandwidth(bw, eps_o)
                            .map_err(|e| cx.config(e, too_small_at(e, eps_o_n, a), key))?;
                        Ok((g, Some(bw)))
                    }
                    (None, Some(l)) => {
                        let [l1, l2, l3] = l.get_ref().0;
                        let g = EsoGains::new(l1.0, l2.0, l3.0, eps_o)
                            .map_err(|e| cx.config(e, too_small_at(e, eps_o_n, l), key))?;
                        Ok((g, None))
                    }
                    (Some(a), Some(_)) => Err(cx.err(
                        a.span(),
                        at.k("observer_bandwidth"),
                        "give either observer_bandwidth or l, not both",
                    )),
                    (None, None) => Err(cx.err(
                        at.table.clone(),
                        at.k("observer_bandwidth"),
                        "missing key: give observer_bandwidth (rad/s) or l = [l1, l2, l3]",
                    )),
                }
            }
        }
    };
}

/// The `eso-smc` kind: PD surface.
pub struct EsoSmc;

impl Kind for EsoSmc {
    const INFO: KindInfo = KindInfo {
        name: "eso-smc",
        color: [31, 119, 180],
        linear_region: LINEAR_REGION,
    };
    type Keys = SmcKeys;

    fn foreign_hint(key: &str) -> &'static str {
        if key == "c2" {
            " (its surface is PD)"
        } else {
            ""
        }
    }

    fn channel(
        keys: &SmcKeys,
        at: &ChannelAt,
    ) -> Result<(ChannelLaw, ChannelParams), ScenarioError> {
        keys.law(at, |c1| Ok((Surface::pd(c1), None)))
    }
}

/// The `eso-pidsmc` kind: PID surface, its integral weight `c2`.
pub struct EsoPidSmc;

impl Kind for EsoPidSmc {
    const INFO: KindInfo = KindInfo {
        name: "eso-pidsmc",
        color: [217, 95, 2],
        linear_region: LINEAR_REGION,
    };
    type Keys = PidSmcKeys;

    fn channel(
        keys: &PidSmcKeys,
        at: &ChannelAt,
    ) -> Result<(ChannelLaw, ChannelParams), ScenarioError> {
        let c2 = &keys.c2;
        keys.law(at, |c1| {
            let v = at.non_negative(c2, "c2")?;
            Ok((Surface::pid(c1, v), Some(v)))
        })
    }
}

const LINEAR_REGION: &str =
    "inside both boundary layers, sat(y - x̂1, εo) = (y - x̂1)/εo and sat(ŝ, εc) = ŝ/εc";

sliding_mode_keys! {
    /// The keys of an `eso-smc` channel table.
    SmcKeys {}
}

sliding_mode_keys! {
    /// The keys of an `eso-pidsmc` channel table: those of `eso-smc` and `c2`.
    PidSmcKeys { c2 }
}

/// Parameters of an ESO-based sliding-mode channel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SlidingModeParams {
    /// Nominal input gain `b0`.
    pub b0: f64,
    /// Observer bandwidth `a` (rad/s), when the gains were given that way.
    pub observer_bandwidth: Option<f64>,
    /// Observer gains `l1, l2, l3`.
    pub l: [f64; 3],
    /// Observer boundary layer `εo`.
    pub eps_o: f64,
    /// Switching gain `K`.
    pub k: f64,
    /// Reaching-law boundary layer `εc`.
    pub eps_c: f64,
    /// Surface weight `c1`.
    pub c1: f64,
    /// Surface integral weight `c2` (PIDSMC only).
    pub c2: Option<f64>,
}

impl KindParams for SlidingModeParams {
    fn text(&self) -> String {
        format!(
            "b0 = {}, a = {}, εo = {}, K = {}, εc = {}, c1 = {}{}",
            self.b0,
            self.observer_bandwidth
                .map_or("-".into(), |a| a.to_string()),
            self.eps_o,
            self.k,
            self.eps_c,
            self.c1,
            self.c2.map_or(String::new(), |c| format!(", c2 = {c}"))
        )
    }
    fn b0(&self) -> Option<f64> {
        Some(self.b0)
    }
}

/// A sliding surface of weight `c1` and its `c2`, if it has one.
type SurfaceOf = Result<(Result<Surface<f64>, ConfigError>, Option<f64>), ScenarioError>;

/// Where a constructor's error points: at `width` when it refused that width
/// as too small to invert, else at `other` (the key the error is about).
fn too_small_at<A, B>(e: ConfigError, width: &Spanned<A>, other: &Spanned<B>) -> Range<usize> {
    if e == ConfigError::TooSmall("eps_o") || e == ConfigError::TooSmall("eps_c") {
        width.span()
    } else {
        other.span()
    }
}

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

    /// Inside both boundary layers (module documentation of
    /// `crate::lti::loops`): `σ = (y - x̂1)/εo`, `ŝ = x̂2 + l1 σ + c1 x̂1 + c2 z`,
    /// `u = (-(K/εc) ŝ - (l2 + c1 l1) σ - c1 x̂2 - c2 x̂1 - x̂3)/b0`, the
    /// observer of eq 25 and `z' = x̂1` for the PID surface.
    fn linear(&self) -> LinearLaw {
        let o = self.observer();
        let (l1, l2, l3, eps_o) = (o.l1(), o.l2(), o.l3(), o.eps_o());
        let (c1, c2) = (self.surface().c1(), self.surface().c2());
        let (k, eps_c, b0) = (self.k(), self.eps_c(), SlidingModeConfig::b0(self));
        let pid = self.surface().has_integral();
        let n = if pid { 4 } else { 3 };
        let x = |i| Affine::state(n, i);
        let z = if pid { x(3) } else { Affine::zero(n) };
        let sigma = &(Affine::input(n) + &(&x(0) * -1.0)) * (1.0 / eps_o);
        let s_hat = x(1) + &(&sigma * l1) + &(&x(0) * c1) + &(&z * c2);
        let u_bar =
            (&s_hat * -(k / eps_c)) + &(&sigma * -(l2 + c1 * l1)) + &(&x(1) * -c1) + &(&x(0) * -c2);
        let u = &(u_bar + &(&x(2) * -1.0)) * (1.0 / b0);
        let mut rows = vec![
            x(1) + &(&sigma * l1),
            x(2) + &(&sigma * l2) + &(&u * b0),
            &sigma * l3,
        ];
        let mut states = vec!["xhat1", "xhat2", "xhat3"];
        if pid {
            rows.push(x(0));
            states.push("z");
        }
        LinearLaw::new(states, &rows, &u)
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
