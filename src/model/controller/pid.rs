//! The `pid` kind: PID with a filtered derivative, output limits and
//! back-calculation anti-windup ([`PidConfig`]), stepped by forward Euler. It
//! has no observer and no sliding variable: those columns are NaN.

use super::{
    largest, ChannelLaw, Discretisation, KindInfo, KindLaw, Quantity, RecordedTerms, LAW_STATE_LEN,
};
use esosmc_core::{ConfigError, PidConfig, PidState, PidTerms};

/// The `pid` kind.
pub const PID: KindInfo = KindInfo {
    name: "pid",
    color: [117, 112, 179],
    linear_region: "inside the output limit, where the anti-windup term is zero",
};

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
        (
            largest(&[
                g * self.kd(),
                (g * self.kp()).sqrt(),
                (g * self.ki()).cbrt(),
                1.0 / self.tf(),
                self.kt(),
            ]),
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

    /// Itself: PID keeps Euler whatever the discretisation.
    fn discretised(self, _d: Discretisation, _ts: f64) -> Result<ChannelLaw, ConfigError> {
        Ok(ChannelLaw::Pid(self))
    }
}
