//! The scale of a scenario, and the divergence bound derived from it.
//!
//! A run stops as diverged when a state — of the plant or of the controller,
//! the observer's included — leaves [`DIVERGENCE_FACTOR`] times the scale the
//! scenario itself gives that state (unless `simulation.divergence_bound`
//! sets one bound for every state instead). For a controller on a plant of
//! duration `T`, the scale is built from two numbers:
//!
//! * `W` (1/s), the fastest rate of the loop, the largest of `1/T` and
//!   - the plant's: `|gain|` of `velocity-cos`, `√|position_gain|` and
//!     `|velocity_gain|` of `linear`; for the arm `√(G/λ)` (gravity) and
//!     `β/λ` (friction), with `G` its largest gravity torque, `β` its largest
//!     friction coefficient and `λ` a lower bound on the eigenvalues of its
//!     inertia matrix over every configuration;
//!   - each channel's law: for the ESO-based laws `c1`, `√c2`, `K/εc` and
//!     the observer's `max(l1/εo, √(l2/εo), ∛(l3/εo))` (3·a in bandwidth
//!     form); for ADRC the observer's, `kd = 2ωc` and `√kp`; for PID, through
//!     the plant's largest acceleration per unit input `g` (`|b|`, or `1/λ`
//!     for the arm), `g·kd`, `√(g·kp)`, `∛(g·ki)`, `1/Tf` and the anti-windup
//!     gain;
//! * `P` (rad), per channel, the position scale: the largest of 1 rad, the
//!   initial `|q|` and `|q̇|/W`, and over the run `sup|r|`, `sup|ṙ|/W`,
//!   `sup|r̈|/W²` of its reference, and `A/W²` for the largest acceleration
//!   `A` the loop is driven by: `sup|d|` of every disturbance (the arm's
//!   torques through `λ`), the switching gains `K`, a PID's output limit
//!   times `g`, the arm's gravity `G/λ`.
//!
//! A state's scale follows from what it measures ([`Quantity`]): `P` for a
//! position (`q`, `x̂1`, a PID's derivative filter), `P·W` for a velocity
//! (`q̇`, `x̂2`), `P·W²` for an acceleration (`x̂3`), `P·T` for an integral of
//! the error (`z`), and for a PID's integral term, in input units,
//! `max(P·W²/g_min, output limit)` with `g_min` the smallest acceleration per
//! unit input (`|b|`, or one over the arm's largest inertia). The bound is
//! [`DIVERGENCE_FACTOR`] times that scale; its description names the numbers
//! ([`ChannelScale::describe`]).
//!
//! The rates make the bound of a derivative follow the loop's own speed (an
//! observer of bandwidth 1000 rad/s peaks at `x̂3 ~ a²`), and every term is
//! an upper bound of what it stands for, so the bound errs on the loose
//! side; the factor leaves more than ten times as much again (the largest
//! ratio of a state to its scale over every shipped scenario is 1.7, ADRC's
//! x̂1 on the hardware arm). A loop that runs away meets it early, and so
//! does one that is unstable but slow: a position twenty times the largest
//! the scenario asks for is not a tracking result.

use crate::model::controller::ChannelLaw;
use crate::model::plant::ScaleTerms;
use crate::scenario::{ControllerSpec, Scenario};
use crate::sim::runner::MAX_CHANNELS;

/// How many times its scale a state may grow before the run is stopped as
/// diverged.
pub const DIVERGENCE_FACTOR: f64 = 20.0;

/// The smallest position scale (rad): the scale of a channel whose reference
/// and initial state are zero.
pub const MIN_POSITION_SCALE: f64 = 1.0;

pub use crate::model::Quantity;

/// The scale of one channel of a loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelScale {
    /// `P`, the position scale (rad).
    pub position: f64,
    /// `W`, the fastest rate of the loop (1/s).
    pub rate: f64,
    /// `U`, the input scale (units of `u`).
    pub input: f64,
    /// `T`, the duration of the run (s).
    pub duration: f64,
}

impl ChannelScale {
    /// The scale of a state measuring `q`.
    pub fn of(&self, q: Quantity) -> f64 {
        let (p, w) = (self.position, self.rate);
        let s = match q {
            Quantity::Position => p,
            Quantity::Velocity => p * w,
            Quantity::Acceleration => p * w * w,
            Quantity::ErrorIntegral => p * self.duration,
            Quantity::Input => self.input,
        };
        // (A NaN scale, of numbers that overflowed, bounds nothing.)
        if s.is_nan() {
            f64::INFINITY
        } else {
            s
        }
    }

    /// The divergence bound of a state measuring `q`:
    /// [`DIVERGENCE_FACTOR`] × [`Self::of`].
    pub fn bound(&self, q: Quantity) -> f64 {
        DIVERGENCE_FACTOR * self.of(q)
    }

    /// How [`Self::bound`] is made, for messages: `2e1 × P·W (P = 1 rad, W =
    /// 50 /s)`.
    pub fn describe(&self, q: Quantity) -> String {
        let (p, w, t) = (self.position, self.rate, self.duration);
        let what = match q {
            Quantity::Position => format!("P = {p:e} rad"),
            Quantity::Velocity => format!("P·W, P = {p:e} rad, W = {w:e} /s"),
            Quantity::Acceleration => format!("P·W², P = {p:e} rad, W = {w:e} /s"),
            Quantity::ErrorIntegral => format!("P·T, P = {p:e} rad, T = {t:e} s"),
            Quantity::Input => format!("U = {:e} (the input scale)", self.input),
        };
        format!("{DIVERGENCE_FACTOR:e} × the scenario's scale {what}")
    }
}

/// The scale of each channel of `controller` on `scenario` (entries past
/// the plant's channels unused). Allocates nothing.
pub fn channel_scales(
    scenario: &Scenario,
    controller: &ControllerSpec,
) -> [ChannelScale; MAX_CHANNELS] {
    let t = scenario.duration;
    let ScaleTerms {
        rate: mut w,
        drift: mut drive,
        gain_max: g_max,
        gain_min: g_min,
        disturbance_gain: d_gain,
    } = scenario.plant.scale();
    w = w.max(1.0 / t);
    for law in &controller.channels {
        let (r, a) = law.scale_terms(g_max);
        w = w.max(r);
        drive = drive.max(a);
    }
    for d in &scenario.disturbances {
        drive = drive.max(d_gain * d.magnitude(t)[0]);
    }
    let w2 = w * w;
    std::array::from_fn(|ch| {
        let [r0, r1, r2] = scenario
            .references
            .get(ch)
            .map_or([0.0; 3], |r| r.magnitude(t));
        let q0 = scenario.initial_position.get(ch).map_or(0.0, |v| v.abs());
        let v0 = scenario.initial_velocity.get(ch).map_or(0.0, |v| v.abs());
        let p = [q0, v0 / w, r0, r1 / w, r2 / w2, drive / w2]
            .into_iter()
            .fold(MIN_POSITION_SCALE, f64::max);
        let limit = controller
            .channels
            .get(ch)
            .map_or(0.0, ChannelLaw::output_limit);
        ChannelScale {
            position: p,
            rate: w,
            input: (p * w2 / g_min).max(limit),
            duration: t,
        }
    })
}

/// Whether the bounds come from the scale or from `simulation.divergence_bound`.
#[derive(Clone, Debug, PartialEq)]
// (One per run, on the stack: the size difference costs nothing.)
#[allow(clippy::large_enum_variant)]
pub enum Bounds {
    /// Derived from the scale of each channel.
    Scale([ChannelScale; MAX_CHANNELS]),
    /// One bound for every state (`simulation.divergence_bound`).
    Fixed(f64),
}

impl Bounds {
    /// The bounds of `controller` on `scenario`.
    pub fn new(scenario: &Scenario, controller: &ControllerSpec) -> Bounds {
        match scenario.divergence_bound {
            Some(b) => Bounds::Fixed(b),
            None => Bounds::Scale(channel_scales(scenario, controller)),
        }
    }

    /// The bound of one state, `q` of channel `ch`.
    pub fn of(&self, ch: usize, q: Quantity) -> f64 {
        match self {
            Bounds::Fixed(b) => *b,
            Bounds::Scale(s) => s.get(ch).map_or(f64::INFINITY, |s| s.bound(q)),
        }
    }

    /// How [`Self::of`] was made, for messages.
    pub fn describe(&self, ch: usize, q: Quantity) -> String {
        match self {
            Bounds::Fixed(_) => "simulation.divergence_bound".to_string(),
            Bounds::Scale(s) => s.get(ch).map_or("no scale".to_string(), |s| s.describe(q)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case1() -> Scenario {
        Scenario::from_toml(
            include_str!(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/scenarios/paper/case1.toml"
            )),
            "case1.toml",
        )
        .unwrap()
    }

    #[test]
    fn case1_has_the_scale_of_its_reference_and_fastest_rate() {
        let s = case1();
        let c = channel_scales(&s, &s.controllers[0])[0];
        // P: the 1 rad reference (K/W² = 50/2500 is below it).
        assert_eq!(c.position, 1.0);
        // W: K/εc = 50 /s, above 3a = 45, c1 = 5 and the plant's gain 5.
        assert_eq!(c.rate, 50.0);
        assert_eq!(c.bound(Quantity::Position), 20.0);
        assert_eq!(c.bound(Quantity::Velocity), 1e3);
        assert_eq!(c.bound(Quantity::Acceleration), 5e4);
        assert_eq!(c.bound(Quantity::ErrorIntegral), 200.0);
        assert_eq!(
            c.describe(Quantity::Velocity),
            "2e1 × the scenario's scale P·W, P = 1e0 rad, W = 5e1 /s"
        );
    }

    #[test]
    fn the_scale_grows_with_what_the_scenario_asks_for() {
        let mut s = case1();
        let base = channel_scales(&s, &s.controllers[0])[0];
        s.references[0] = crate::model::signal::Signal::Constant { value: -20.0 };
        assert_eq!(channel_scales(&s, &s.controllers[0])[0].position, 20.0);
        s.initial_position[0] = 30.0;
        assert_eq!(channel_scales(&s, &s.controllers[0])[0].position, 30.0);
        // A disturbance of 1e6 rad/s² moves the scale by 1e6/W².
        s.disturbances[0] = crate::model::signal::Signal::Constant { value: 1e6 };
        assert_eq!(channel_scales(&s, &s.controllers[0])[0].position, 400.0);
        // An explicit bound replaces the scale.
        s.divergence_bound = Some(7.0);
        let b = Bounds::new(&s, &s.controllers[0]);
        assert_eq!(b.of(0, Quantity::Acceleration), 7.0);
        assert_eq!(
            b.describe(0, Quantity::Acceleration),
            "simulation.divergence_bound"
        );
        assert!(base.rate > 0.0);
    }

    #[test]
    fn the_arm_inertia_bounds_hold_in_every_configuration() {
        let arm = crate::model::plant::TwoLinkArm::paper();
        let (lo, hi) = arm.inertia_bounds();
        for k in 0..=720 {
            let q2 = (k as f64 * 0.5).to_radians();
            let [m11, m12, m22] = arm.mass_matrix([0.0, q2]);
            let tr = m11 + m22;
            let det = m11 * m22 - m12 * m12;
            let disc = (tr * tr - 4.0 * det).max(0.0).sqrt();
            let (l1, l2) = ((tr - disc) / 2.0, (tr + disc) / 2.0);
            assert!(lo <= l1 && l2 <= hi, "q2 = {q2}: {l1}, {l2} vs {lo}, {hi}");
        }
        assert!(lo > 0.0);
    }
}
