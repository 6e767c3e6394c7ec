//! The `pid` kind: PID with a filtered derivative, output limits and
//! back-calculation anti-windup ([`PidConfig`]), stepped by forward Euler. It
//! has no observer and no sliding variable: those columns are NaN.

use super::channel::{ChannelAt, Kind};
use super::linear::{Affine, LinearLaw};
use super::KindParams;
use super::{
    largest, max_cbrt, ChannelLaw, ChannelParams, Discretisation, KindInfo, KindLaw, Quantity,
    RecordedTerms, LAW_STATE_LEN,
};
use crate::scenario::keys::SNum;
use crate::scenario::ScenarioError;
use esosmc_core::{ConfigError, PidConfig, PidState, PidTerms};
use serde::{Deserialize, Serialize};

/// The `pid` kind.
pub struct Pid;

impl Kind for Pid {
    const INFO: KindInfo = KindInfo {
        name: "pid",
        color: [117, 112, 179],
        linear_region: "inside the output limit, where the anti-windup term is zero",
    };
    type Keys = PidKeys;

    fn channel(
        keys: &PidKeys,
        at: &ChannelAt,
    ) -> Result<(ChannelLaw, ChannelParams), ScenarioError> {
        let (kp, ki, kd) = (
            at.non_negative(&keys.kp, "kp")?,
            at.non_negative(&keys.ki, "ki")?,
            at.non_negative(&keys.kd, "kd")?,
        );
        let tf = at.positive(&keys.derivative_filter_s, "derivative_filter_s")?;
        let kt = at
            .optional_non_negative(&keys.anti_windup_gain, "anti_windup_gain")?
            .unwrap_or(0.0);
        let limit = at.optional_positive(&keys.output_limit, "output_limit")?;
        let lim = limit.unwrap_or(f64::INFINITY);
        let cfg = PidConfig::new(kp, ki, kd, tf, kt, -lim, lim)
            .map_err(|e| at.cx.config(e, at.table.clone(), at.key))?;
        let params = PidParams {
            kp,
            ki,
            kd,
            derivative_filter_s: tf,
            anti_windup_gain: kt,
            output_limit: limit,
        };
        Ok((cfg.into(), params.into()))
    }
}

/// The keys of a `pid` channel table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidKeys {
    kp: Option<SNum>,
    ki: Option<SNum>,
    kd: Option<SNum>,
    derivative_filter_s: Option<SNum>,
    anti_windup_gain: Option<SNum>,
    output_limit: Option<SNum>,
}

/// Parameters of a PID channel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PidParams {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain.
    pub ki: f64,
    /// Derivative gain.
    pub kd: f64,
    /// Derivative filter time constant (s).
    pub derivative_filter_s: f64,
    /// Back-calculation anti-windup gain (1/s).
    pub anti_windup_gain: f64,
    /// Output limit `|u| ≤ output_limit`, if any.
    pub output_limit: Option<f64>,
}

impl KindParams for PidParams {
    fn text(&self) -> String {
        format!(
            "kp = {}, ki = {}, kd = {}, Tf = {:.4} s, kt = {}, |u| ≤ {}",
            self.kp,
            self.ki,
            self.kd,
            self.derivative_filter_s,
            self.anti_windup_gain,
            self.output_limit.map_or("∞".into(), |l| l.to_string())
        )
    }
    /// None: PID has no `b0`.
    fn b0(&self) -> Option<f64> {
        None
    }
}

impl KindLaw for PidConfig<f64> {
    type Core = PidConfig<f64>;
    /// The state slice: `[I, f, -, -]`.
    const STATE_NAMES: [&'static str; LAW_STATE_LEN] = ["integral", "derivative filter", "-", "-"];
    /// The integral term is in input units, the filter in error units.
    const QUANTITIES: [Quantity; LAW_STATE_LEN] = [
        Quantity::Input,
        Quantity::Position,
        Quantity::Position,
        Quantity::Position,
    ];
    const HAS_OBSERVER: bool = false;

    #[inline(always)]
    fn core(&self) -> &Self::Core {
        self
    }
    #[inline(always)]
    fn read(s: &[f64]) -> PidState<f64> {
        PidState {
            integral: s[0],
            filter: s[1],
        }
    }
    #[inline(always)]
    fn write(state: &PidState<f64>, out: &mut [f64]) {
        out[0] = state.integral;
        out[1] = state.filter;
    }

    /// Only `u`: no sliding variable, no observer, no error integral.
    #[inline(always)]
    fn record(terms: &PidTerms<f64>) -> RecordedTerms {
        RecordedTerms {
            u: terms.u,
            ..RecordedTerms::NAN
        }
    }

    /// PID has no `b0`: 1 for its `x3` column.
    fn b0(&self) -> f64 {
        1.0
    }

    /// `max(g·kd, √(g·kp), ∛(g·ki), 1/Tf, kt)`, and the drive `g` times the
    /// output limit (0 for none).
    fn scale_terms(&self, g: f64) -> (f64, f64) {
        let others = largest(&[
            g * self.kd(),
            (g * self.kp()).sqrt(),
            1.0 / self.tf(),
            self.kt(),
        ]);
        (
            max_cbrt(others, g * self.ki()),
            match self.output_limit() {
                0.0 => 0.0,
                limit => g * limit,
            },
        )
    }

    /// The upper output limit, when there is one.
    fn output_limit(&self) -> f64 {
        if self.u_max().is_finite() {
            self.u_max()
        } else {
            0.0
        }
    }

    /// `I' = ki ε`, `f' = (ε - f)/Tf`, `u = kp ε + I + kd (ε - f)/Tf` with
    /// `ε = -y`.
    fn linear(&self) -> LinearLaw {
        let n = 2;
        let x = |i| Affine::state(n, i);
        let eps = &Affine::input(n) * -1.0;
        let rate = &(eps.clone() + &(&x(1) * -1.0)) * (1.0 / self.tf());
        let u = (&eps * self.kp()) + &x(0) + &(&rate * self.kd());
        LinearLaw::new(vec!["integral", "filter"], &[&eps * self.ki(), rate], &u)
    }

    /// Itself: PID keeps Euler whatever the discretisation.
    fn discretised(self, _d: Discretisation, _ts: f64) -> Result<ChannelLaw, ConfigError> {
        Ok(ChannelLaw::Pid(self))
    }
}
