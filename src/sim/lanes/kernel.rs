//! The closed loop of the lanes: one second-order channel (`x2' = b u + f(x1,
//! x2) + d`) under an ESO-based sliding-mode law (SMC or PIDSMC), with a
//! constant or sine reference and disturbance, four runs at once.
//!
//! Each lane computes exactly what the scalar loop computes (the runner's
//! continuous-mode kernel with the core's `SlidingModeConfig::output` and
//! `derivative`, the plant's `derivative`, `Signal::eval` and `value`), the
//! same operations in the same order, so that a lane's derivative equals the
//! scalar one bit for bit but for the sine and cosine ([`super::v4`], within
//! one ulp): a test below holds it to that.

use super::v4::{cos, sin, sin_cos, V4};
use crate::model::controller::ChannelLaw;
use crate::model::plant::{Dynamics, Plant};
use crate::model::signal::Signal;
use crate::scenario::{Mode, Scenario};
use crate::solve::{Method, Tolerances};
use esosmc_core::SlidingModeConfig;

/// The combined state of one lane: `[x1, x2, x̂1, x̂2, x̂3, z]`.
pub(crate) const STATE: usize = 6;

/// The lanes' state, one [`V4`] per entry.
pub(crate) type State = [V4; STATE];

/// The kind of a signal the lanes run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum SignalKind {
    /// `v`.
    Constant,
    /// `offset + amplitude · sin(ω t + φ)`.
    Sine,
}

/// The kind of `f(x1, x2)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum DynamicsKind {
    /// `0`.
    None,
    /// `gain · x2 · cos x1`.
    VelocityCos,
    /// `position_gain · x1 + velocity_gain · x2`.
    Linear,
}

/// What the runs of one lane group share: the kinds of their parts. Runs
/// with equal shapes can share lanes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Shape {
    pub(crate) dynamics: DynamicsKind,
    pub(crate) reference: SignalKind,
    pub(crate) disturbance: SignalKind,
    /// The PID surface (with the integral state `z`).
    pub(crate) integral: bool,
}

/// One run's numbers, as the lanes read them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Numbers {
    b: f64,
    /// `gain`, or `(position_gain, velocity_gain)`.
    f: [f64; 2],
    reference: [f64; 4],
    disturbance: [f64; 4],
    law: SlidingModeConfig<f64>,
    limit: f64,
}

/// The methods the lanes integrate with.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Stepping {
    /// Fixed-step RK4 ([`super::rk4`]).
    Rk4,
    /// Dormand–Prince 5(4) with these tolerances ([`super::dopri5`]).
    Dopri5(Tolerances),
}

/// The lanes' shape, numbers and method of controller `c` of `scenario`, or
/// `None` when the lanes do not run it: continuous mode, RK4 or
/// Dormand–Prince 5(4), the second-order plant, a sliding-mode law, constant
/// or sine signals.
pub(crate) fn plan(scenario: &Scenario, c: usize) -> Option<(Shape, Numbers, Stepping)> {
    let Mode::Continuous = scenario.mode else {
        return None;
    };
    let stepping = match scenario.integrator {
        Method::Rk4 => Stepping::Rk4,
        Method::Dopri5(tol) => Stepping::Dopri5(tol),
        _ => return None,
    };
    let Plant::SecondOrder(p) = &scenario.plant else {
        return None;
    };
    let [ChannelLaw::SlidingMode(law)] = scenario.controllers.get(c)?.channels.as_slice() else {
        return None;
    };
    let (dynamics, f) = match p.dynamics {
        Dynamics::None => (DynamicsKind::None, [0.0; 2]),
        Dynamics::VelocityCos { gain } => (DynamicsKind::VelocityCos, [gain, 0.0]),
        Dynamics::Linear {
            position_gain,
            velocity_gain,
        } => (DynamicsKind::Linear, [position_gain, velocity_gain]),
    };
    let (reference, r) = signal(scenario.references.first()?)?;
    let (disturbance, d) = signal(scenario.disturbances.first()?)?;
    let limit = match &scenario.effects.input_limit {
        Some(l) => *l.first()?,
        None => f64::INFINITY,
    };
    let shape = Shape {
        dynamics,
        reference,
        disturbance,
        integral: law.surface().has_integral(),
    };
    let numbers = Numbers {
        b: p.input_gain,
        f,
        reference: r,
        disturbance: d,
        law: *law,
        limit,
    };
    Some((shape, numbers, stepping))
}

/// A signal's kind and `[offset or value, amplitude, ω, φ]`.
fn signal(s: &Signal) -> Option<(SignalKind, [f64; 4])> {
    match *s {
        Signal::Constant { value } => Some((SignalKind::Constant, [value, 0.0, 0.0, 0.0])),
        Signal::Sine {
            amplitude,
            omega,
            phase,
            offset,
        } => Some((SignalKind::Sine, [offset, amplitude, omega, phase])),
        _ => None,
    }
}

/// A signal on four lanes, its products of constants taken once (the same
/// values as the scalar code's, which takes them left to right).
#[derive(Clone, Copy, Debug, Default)]
struct SignalLanes {
    offset: V4,
    amplitude: V4,
    omega: V4,
    phase: V4,
    /// `amplitude · ω`.
    a_w: V4,
    /// `-amplitude · ω · ω`.
    a_ww: V4,
}

impl SignalLanes {
    fn set(&mut self, lane: usize, [offset, amplitude, omega, phase]: [f64; 4]) {
        self.offset.0[lane] = offset;
        self.amplitude.0[lane] = amplitude;
        self.omega.0[lane] = omega;
        self.phase.0[lane] = phase;
        self.a_w.0[lane] = amplitude * omega;
        self.a_ww.0[lane] = -amplitude * omega * omega;
    }

    /// `(v, v', v'')` at `t`, as `Signal::eval`.
    #[inline(always)]
    fn eval(&self, kind: SignalKind, t: V4) -> [V4; 3] {
        match kind {
            SignalKind::Constant => [self.offset, V4::splat(0.0), V4::splat(0.0)],
            SignalKind::Sine => {
                let (s, c) = sin_cos(self.omega * t + self.phase);
                [
                    self.offset + self.amplitude * s,
                    self.a_w * c,
                    self.a_ww * s,
                ]
            }
        }
    }

    /// `v` at `t`, as `Signal::value`.
    #[inline(always)]
    fn value(&self, kind: SignalKind, t: V4) -> V4 {
        match kind {
            SignalKind::Constant => self.offset,
            SignalKind::Sine => self.offset + self.amplitude * sin(self.omega * t + self.phase),
        }
    }
}

/// The loop's numbers on four lanes (a free lane holds zeros, or the numbers
/// of the run that ended on it, on a zeroed state: its values are computed
/// and never read).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Kernel {
    b: V4,
    f0: V4,
    f1: V4,
    reference: SignalLanes,
    disturbance: SignalLanes,
    l1: V4,
    l2: V4,
    l3: V4,
    inv_eps_o: V4,
    k: V4,
    inv_eps_c: V4,
    b0: V4,
    inv_b0: V4,
    c1: V4,
    c2: V4,
    /// `l2 + c1 l1`.
    l2_c1l1: V4,
    limit: V4,
}

impl Kernel {
    /// Puts a run's numbers on lane `lane`.
    pub(crate) fn set(&mut self, lane: usize, n: &Numbers) {
        let law = &n.law;
        let g = law.observer();
        let (c1, c2) = (law.surface().c1(), law.surface().c2());
        let lanes = [
            (&mut self.b, n.b),
            (&mut self.f0, n.f[0]),
            (&mut self.f1, n.f[1]),
            (&mut self.l1, g.l1()),
            (&mut self.l2, g.l2()),
            (&mut self.l3, g.l3()),
            (&mut self.inv_eps_o, g.inv_eps_o()),
            (&mut self.k, law.k()),
            (&mut self.inv_eps_c, law.inv_eps_c()),
            (&mut self.b0, law.b0()),
            (&mut self.inv_b0, law.inv_b0()),
            (&mut self.c1, c1),
            (&mut self.c2, c2),
            (&mut self.l2_c1l1, g.l2() + c1 * g.l1()),
            (&mut self.limit, n.limit),
        ];
        for (v, x) in lanes {
            v.0[lane] = x;
        }
        self.reference.set(lane, n.reference);
        self.disturbance.set(lane, n.disturbance);
    }

    /// The loop's derivative at `(t, x)` into `dx`, per lane.
    #[inline(always)]
    pub(crate) fn evaluate(&self, shape: &Shape, t: V4, x: &State, dx: &mut State) {
        let [r, dr, ddr] = self.reference.eval(shape.reference, t);
        let [y, v, xh1, xh2, xh3, z] = *x;
        let z = if shape.integral { z } else { V4::splat(0.0) };
        // The core's `SlidingModeConfig::output`.
        let sigma = (y - xh1).sat_scaled(self.inv_eps_o);
        let e_hat = xh1 - r;
        let e_rate = xh2 + self.l1 * sigma - dr;
        let s_hat = if shape.integral {
            e_rate + self.c1 * e_hat + self.c2 * z
        } else {
            e_rate + self.c1 * e_hat
        };
        let u_bar = -self.k * s_hat.sat_scaled(self.inv_eps_c) - self.l2_c1l1 * sigma + ddr
            - self.c1 * (xh2 - dr)
            - self.c2 * e_hat;
        let u = ((u_bar - xh3) * self.inv_b0).clamp_symmetric(self.limit);
        // The core's `derivative` (observer and integral), then the plant's.
        dx[2] = xh2 + self.l1 * sigma;
        dx[3] = xh3 + self.l2 * sigma + self.b0 * u;
        dx[4] = self.l3 * sigma;
        dx[5] = if shape.integral {
            e_hat
        } else {
            V4::splat(0.0)
        };
        let d = self.disturbance.value(shape.disturbance, t);
        let f = match shape.dynamics {
            DynamicsKind::None => V4::splat(0.0),
            DynamicsKind::VelocityCos => self.f0 * v * cos(y),
            DynamicsKind::Linear => self.f0 * y + self.f1 * v,
        };
        dx[0] = v;
        dx[1] = self.b * u + f + d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::controller::{SliceLaw, LAW_STATE_LEN};
    use crate::model::plant::PlantKind;
    use esosmc_core::Reference;

    fn scenario(text: &str) -> Scenario {
        Scenario::from_toml(text, "test.toml").unwrap()
    }

    const BASE: &str = r#"
        name = "lanes"
        [simulation]
        duration_s = 1.0
        step_s = 1e-3
        output_step_s = 1e-3
        mode = "continuous"
        integrator = "dopri5"
        [plant]
        kind = "second-order"
        input_gain = 1.3
        dynamics = DYNAMICS
        [[reference]]
        REFERENCE
        [[disturbance]]
        kind = "sine"
        amplitude = 10.0
        omega_rad_s = 0.9
        phase_rad = 0.3
        [[controller]]
        name = "SMC"
        kind = "eso-smc"
        [[controller.channel]]
        b0 = 1.0
        observer_bandwidth = 15.0
        eps_o = 0.7
        k = 50.0
        eps_c = 0.3
        c1 = 5.0
        [[controller]]
        name = "PIDSMC"
        kind = "eso-pidsmc"
        [[controller.channel]]
        b0 = 1.5
        observer_bandwidth = 12.0
        eps_o = 1.0
        k = 40.0
        eps_c = 1.0
        c1 = 5.0
        c2 = 2.5
    "#;

    /// The scalar loop's derivative: the law of the runner's kernel and the
    /// plant, through the same entry points.
    fn scalar(s: &Scenario, c: usize, t: f64, x: &[f64; STATE]) -> [f64; STATE] {
        let law = s.controllers[c].channels[0];
        let [r, dr, ddr] = s.references[0].eval(t);
        let mut dx = [0.0; STATE];
        let limit = |u: f64| match &s.effects.input_limit {
            Some(l) => u.clamp(-l[0], l[0]),
            None => u,
        };
        let ev = law.evaluate(
            &x[2..2 + LAW_STATE_LEN],
            x[0],
            &Reference { r, dr, ddr },
            limit,
            &mut dx[2..],
        );
        let d = s.disturbances[0].value(t);
        dx[0] = x[1];
        let Plant::SecondOrder(p) = &s.plant else {
            unreachable!()
        };
        p.derivative(t, &x[..2], &[ev.u], &[d], &mut dx[1..2]);
        dx
    }

    #[test]
    fn each_lane_is_the_scalar_loop() {
        let cases = [
            (
                "{ kind = \"velocity-cos\", gain = 5.0 }",
                "kind = \"constant\"\nvalue = 0.3",
            ),
            (
                "{ kind = \"linear\", position_gain = -4.0, velocity_gain = -0.5 }",
                "kind = \"sine\"\namplitude = 0.5\nomega_rad_s = 2.0\noffset = 0.1",
            ),
            (
                "{ kind = \"none\" }",
                "kind = \"sine\"\namplitude = 1.0\nomega_rad_s = 1.0",
            ),
        ];
        let mut worst = 0.0_f64;
        let mut compared = 0;
        for (dynamics, reference) in cases {
            for limit in ["", "\n[effects]\ninput_limit = [3.0]\n"] {
                let text = BASE
                    .replace("DYNAMICS", dynamics)
                    .replace("REFERENCE", reference)
                    + limit;
                let s = scenario(&text);
                for c in 0..2 {
                    let (shape, numbers, _) = plan(&s, c).expect("lanes run it");
                    let mut k = Kernel::default();
                    for lane in 0..4 {
                        k.set(lane, &numbers);
                    }
                    for j in 0..200 {
                        let t = V4(std::array::from_fn(|l| 0.013 * (4 * j + l) as f64));
                        let x: State = std::array::from_fn(|i| {
                            V4(std::array::from_fn(|l| {
                                ((i * 7 + l * 3 + j) as f64 * 0.37).sin() * (1.0 + i as f64)
                            }))
                        });
                        let mut dx = [V4::splat(0.0); STATE];
                        k.evaluate(&shape, t, &x, &mut dx);
                        for l in 0..4 {
                            let xl = std::array::from_fn(|i| x[i].0[l]);
                            let want = scalar(&s, c, t.0[l], &xl);
                            for i in 0..STATE {
                                let (a, b) = (dx[i].0[l], want[i]);
                                worst = worst.max((a - b).abs() / b.abs().max(1.0));
                                compared += 1;
                            }
                        }
                    }
                }
            }
        }
        assert_eq!(compared, 3 * 2 * 2 * 200 * 4 * STATE);
        // Only the sine and cosine differ (by an ulp): a few ulps of the
        // largest term at most.
        assert!(worst < 1e-14, "worst relative difference {worst}");
    }

    #[test]
    fn the_lanes_refuse_what_they_do_not_run() {
        let text = BASE.replace("DYNAMICS", "{ kind = \"none\" }").replace(
            "REFERENCE",
            "kind = \"step\"\ntime_s = 0.5\nbefore = 0.0\nafter = 1.0",
        );
        assert!(plan(&scenario(&text), 0).is_none(), "a step reference");
        let text = BASE
            .replace("DYNAMICS", "{ kind = \"none\" }")
            .replace("REFERENCE", "kind = \"constant\"\nvalue = 0.0")
            .replace("\"dopri5\"", "\"dop853\"");
        assert!(plan(&scenario(&text), 0).is_none(), "dop853");
        let rk4 = text.replace("\"dop853\"", "\"rk4\"");
        assert!(matches!(
            plan(&scenario(&rk4), 0),
            Some((_, _, Stepping::Rk4))
        ));
        let ok = BASE
            .replace("DYNAMICS", "{ kind = \"none\" }")
            .replace("REFERENCE", "kind = \"constant\"\nvalue = 0.0");
        assert!(plan(&scenario(&ok), 1).is_some());
        assert!(plan(&scenario(&ok), 2).is_none(), "no such controller");
    }
}
