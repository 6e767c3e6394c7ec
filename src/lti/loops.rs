//! Linear models of a scenario's closed loops at an operating point: the
//! plant the scenario simulates, linearised exactly (analytic Jacobians), and
//! every controller kind as a linear system from the measurement `y` to the
//! input `u`, assembled into the closed loop and into the loop broken at one
//! plant input.
//!
//! **Operating point.** Positions `q*` (the scenario's initial positions, or
//! positions the user states), velocities zero, disturbance zero and the
//! holding input `u*` that makes it an equilibrium:
//!
//! ```text
//! second-order   b u* + f(x1*, 0) = 0             u* = -f(x1*, 0)/b
//! two-link arm   τ* = G(q*)                       (M q̈ + C q̇ + G = τ with q̇ = q̈ = 0)
//! ```
//!
//! **Plants** (deviations from the operating point; `d` the channel's
//! disturbance as the simulator applies it):
//!
//! ```text
//! second-order   x1' = x2,  x2' = b u + f1 x1 + f2 x2 + d,
//!                (f1, f2) = (∂f/∂x1, ∂f/∂x2) at (x1*, 0)        (Dynamics::jacobian)
//! two-link arm   q̈ = M(q*)⁻¹ (τ + d - ∂G/∂q(q*) q - B q̇)
//! nominal        x'' = b0 u + d  per channel, f = 0              (the paper's model)
//! ```
//!
//! For the arm the Jacobian is exact: `∂(M⁻¹)/∂q · (τ* - G(q*))` vanishes at the
//! holding torque, and `C(q, q̇) q̇` is quadratic in `q̇`, so its Jacobian is zero
//! at `q̇ = 0`. With `G1 = (m1 lc1 + m2 L1) g cos q1 + m2 lc2 g cos(q1 + q2)`,
//! `G2 = m2 lc2 g cos(q1 + q2)`:
//!
//! ```text
//! ∂G/∂q = -g [ (m1 lc1 + m2 L1) sin q1 + m2 lc2 sin(q1+q2)   m2 lc2 sin(q1+q2) ]
//!            [ m2 lc2 sin(q1+q2)                              m2 lc2 sin(q1+q2) ]
//! ```
//!
//! **Controllers**, reference `r = 0` (the reference held at the operating
//! point), every saturation in its linear region (the equilibrium is inside
//! it: σ = ŝ = 0 there, and the PID output equals `u*`):
//!
//! ```text
//! ESO-based SMC / PIDSMC   σ = (y - x̂1)/εo   (sat(y - x̂1, εo) inside the layer)
//!                          ŝ = x̂2 + l1 σ + c1 x̂1 + c2 z                 (c2 = 0, no z: SMC)
//!                          ū = -(K/εc) ŝ - (l2 + c1 l1) σ - c1 x̂2 - c2 x̂1  (sat(ŝ, εc) = ŝ/εc)
//!                          u = (ū - x̂3)/b0
//!                          x̂1' = x̂2 + l1 σ, x̂2' = x̂3 + l2 σ + b0 u, x̂3' = l3 σ, z' = x̂1
//! PID                      ε = -y, f' = (ε - f)/Tf, u = kp ε + I + kd (ε - f)/Tf, I' = ki ε
//!                          (inside the output limit: the anti-windup term kt (u - v) is 0)
//! linear ADRC              σ = y - x̂1, u = (-kp x̂1 - kd x̂2 - x̂3)/b0, observer as above
//! ```
//!
//! The observer is fed the controller's own output `u` (no actuator limit
//! acts at the operating point), so each controller is one linear system
//! `xc' = Ac xc + Bc y`, `u = Cc xc + Dc y`.
//!
//! **Loop broken at plant input `i`.** Input `v` replaces `u_i` at the plant;
//! the output is `w = -u_i`, the controller's computed input, negated; every
//! other channel stays closed. Then `w = L_i(s) v` and closing the loop
//! (`v = -w`) gives back the closed loop: `A_cl = A_L - B_L C_L`. On one
//! channel `L(s) = -C(s) P(s)`. Because `L` scales with the plant's input gain
//! while the controller (and its `b0`) stays fixed, a gain margin is the
//! factor by which the true input gain `b` may be multiplied.

use crate::lti::paper::StateSpace;
use crate::model::controller::ChannelLaw;
pub use crate::model::plant::ArmJacobian;
use crate::model::plant::{Plant, Rest};
use nalgebra::{DMatrix, DVector};
use std::fmt;

/// Why a loop could not be linearised.
#[derive(Clone, Debug, PartialEq)]
pub enum LinearisationError {
    /// The operating point has the wrong number of positions.
    Positions {
        /// The plant's channels.
        expected: usize,
        /// Positions given.
        found: usize,
    },
    /// A position is NaN or infinite.
    NotFinite {
        /// The channel.
        channel: usize,
    },
    /// The plant's input gain is zero and `f(x1*, 0) ≠ 0`: no input holds the
    /// operating point.
    NoHoldingInput,
}

impl fmt::Display for LinearisationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinearisationError::Positions { expected, found } => write!(
                f,
                "the operating point needs one position per channel ({expected}), found {found}"
            ),
            LinearisationError::NotFinite { channel } => {
                write!(
                    f,
                    "the operating position of channel {channel} is not finite"
                )
            }
            LinearisationError::NoHoldingInput => write!(
                f,
                "the input gain is zero and f(x1, 0) is not: no input holds this operating point"
            ),
        }
    }
}

impl std::error::Error for LinearisationError {}

/// An equilibrium of the plant: positions `q*`, velocities zero, and the
/// input `u*` that holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct OperatingPoint {
    /// `q*`, one per channel.
    pub position: Vec<f64>,
    /// `u*`, one per channel.
    pub holding_input: Vec<f64>,
    /// `z*`, the plant's internal states at rest (none for most kinds).
    pub internal: Vec<f64>,
}

impl OperatingPoint {
    /// The equilibrium of `plant` at positions `position` (see the module
    /// documentation for `u*`).
    pub fn at(plant: &Plant, position: &[f64]) -> Result<Self, LinearisationError> {
        if position.len() != plant.channels() {
            return Err(LinearisationError::Positions {
                expected: plant.channels(),
                found: position.len(),
            });
        }
        if let Some(channel) = position.iter().position(|q| !q.is_finite()) {
            return Err(LinearisationError::NotFinite { channel });
        }
        let rest = plant
            .rest(position)
            .ok_or(LinearisationError::NoHoldingInput)?;
        Ok(OperatingPoint {
            position: position.to_vec(),
            holding_input: rest.input,
            internal: rest.internal,
        })
    }
}

/// A linear plant `x' = A x + Bu u + Bd d`, `y = C x`, one input, one
/// disturbance and one output per channel.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantModel {
    /// State names.
    pub states: Vec<String>,
    /// `A`.
    pub a: DMatrix<f64>,
    /// `Bu` (one column per channel).
    pub b_u: DMatrix<f64>,
    /// `Bd` (one column per channel).
    pub b_d: DMatrix<f64>,
    /// `C` (one row per channel).
    pub c: DMatrix<f64>,
}

impl PlantModel {
    /// Number of channels.
    pub fn channels(&self) -> usize {
        self.c.nrows()
    }

    /// `plant` linearised at `op` (module documentation): `x = [q, q̇, z]`,
    /// `A`, `Bu`, `Bd` the plant's Jacobian at the rest point
    /// ([`crate::model::plant::PlantKind::linearisation`]), `C = [I, 0, 0]`.
    pub fn linearise(plant: &Plant, op: &OperatingPoint) -> Self {
        let rest = Rest {
            input: op.holding_input.clone(),
            internal: op.internal.clone(),
        };
        let j = plant.linearisation(&op.position, &rest);
        let (n, len) = (plant.channels(), plant.state_len());
        let mut c = DMatrix::zeros(n, len);
        for i in 0..n {
            c[(i, i)] = 1.0;
        }
        PlantModel {
            states: plant.state_names(),
            a: j.a,
            b_u: j.b_u,
            b_d: j.b_d,
            c,
        }
    }

    /// The nominal channel `x'' = b0 u + d` (`f = 0`).
    pub fn nominal(b0: f64) -> Self {
        PlantModel {
            states: vec!["x1".into(), "x2".into()],
            a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            b_u: DMatrix::from_row_slice(2, 1, &[0.0, b0]),
            b_d: DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            c: DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        }
    }
}

/// One channel's controller as a linear system from `y` to `u` (reference
/// zero, inside every saturation): `xc' = A xc + B y`, `u = C·xc + D y`.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerModel {
    /// State names.
    pub states: Vec<&'static str>,
    /// `A`.
    pub a: DMatrix<f64>,
    /// `B`.
    pub b: DVector<f64>,
    /// `C` (as a column).
    pub c: DVector<f64>,
    /// `D`.
    pub d: f64,
}

impl ControllerModel {
    /// The linear model of `law` (module documentation), as its kind writes
    /// it ([`ChannelLaw::linear`]). The sampled-data variants are modelled by
    /// their continuous-time law.
    pub fn of(law: &ChannelLaw) -> Self {
        let l = law.linear();
        let n = l.states.len();
        ControllerModel {
            a: DMatrix::from_fn(n, n, |i, j| l.a[i][j]),
            b: DVector::from_vec(l.b),
            c: DVector::from_vec(l.c),
            d: l.d,
            states: l.states,
        }
    }
}

/// A plant with one controller per channel, as one linear system.
#[derive(Clone, Debug, PartialEq)]
pub struct Loop {
    /// The plant.
    pub plant: PlantModel,
    /// One controller per channel.
    pub controllers: Vec<ControllerModel>,
}

impl Loop {
    /// Plant states first, then each channel's controller states.
    pub fn state_names(&self, channel_names: &[String]) -> Vec<String> {
        let mut out = self.plant.states.clone();
        let several = self.controllers.len() > 1;
        for (k, name) in self.controllers.iter().zip(channel_names) {
            for s in &k.states {
                out.push(if several {
                    format!("{name}.{s}")
                } else {
                    s.to_string()
                });
            }
        }
        out
    }

    fn offsets(&self) -> (usize, Vec<usize>) {
        let mut o = self.plant.a.nrows();
        let mut offsets = Vec::new();
        for k in &self.controllers {
            offsets.push(o);
            o += k.a.nrows();
        }
        (o, offsets)
    }

    /// The state matrix with every channel closed except `open` (whose plant
    /// input is then left unconnected).
    fn matrix(&self, open: Option<usize>) -> DMatrix<f64> {
        let np = self.plant.a.nrows();
        let (n, offsets) = self.offsets();
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (np, np)).copy_from(&self.plant.a);
        for (i, (k, &o)) in self.controllers.iter().zip(&offsets).enumerate() {
            let nc = k.a.nrows();
            let c_row = self.plant.c.row(i);
            let bu = self.plant.b_u.column(i);
            a.view_mut((o, o), (nc, nc)).copy_from(&k.a);
            a.view_mut((o, 0), (nc, np))
                .copy_from(&(&k.b * c_row.clone_owned()));
            if open != Some(i) {
                // u_i = Cc xc + Dc y_i enters the plant through Bu[:, i].
                let mut top = a.view_mut((0, o), (np, nc));
                top += bu * k.c.transpose();
                let mut plant = a.view_mut((0, 0), (np, np));
                plant += bu * c_row * k.d;
            }
        }
        a
    }

    /// The closed loop from the disturbance of channel `ch` to its error
    /// `e = y_ch` (reference zero).
    pub fn disturbance_to_error(&self, ch: usize) -> StateSpace {
        let (n, _) = self.offsets();
        let np = self.plant.a.nrows();
        let mut b = DVector::zeros(n);
        b.rows_mut(0, np).copy_from(&self.plant.b_d.column(ch));
        let mut c = DVector::zeros(n);
        c.rows_mut(0, np)
            .copy_from(&self.plant.c.row(ch).transpose());
        StateSpace {
            a: self.matrix(None),
            b,
            c,
            states: Vec::new(),
        }
    }

    /// The loop broken at plant input `ch`, the others closed: input `v`
    /// (the plant's input `u_ch`), output `w = -u_ch` as the controller
    /// computes it, so that `A_cl = A_L - B_L C_L` (module documentation).
    pub fn broken_at_input(&self, ch: usize) -> StateSpace {
        let (n, offsets) = self.offsets();
        let np = self.plant.a.nrows();
        let k = &self.controllers[ch];
        let mut b = DVector::zeros(n);
        b.rows_mut(0, np).copy_from(&self.plant.b_u.column(ch));
        let mut c = DVector::zeros(n);
        c.rows_mut(0, np)
            .copy_from(&(self.plant.c.row(ch).transpose() * -k.d));
        c.rows_mut(offsets[ch], k.c.len()).copy_from(&(-&k.c));
        StateSpace {
            a: self.matrix(Some(ch)),
            b,
            c,
            states: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::paper::{exact_linearisation, LinearPlant, LoopParams};
    use crate::model::plant::TwoLinkArm;
    use crate::model::plant::{Dynamics, SecondOrder};
    use esosmc_core::{AdrcConfig, EsoGains, PidConfig, SlidingModeConfig, Surface};

    fn smc(p: &LoopParams) -> ChannelLaw {
        let o = EsoGains::new(p.l1, p.l2, p.l3, p.eps_o).unwrap();
        let s = match p.c2 {
            Some(c2) => Surface::pid(p.c1, c2).unwrap(),
            None => Surface::pd(p.c1).unwrap(),
        };
        ChannelLaw::SlidingMode(SlidingModeConfig::new(o, s, p.k, p.eps_c, p.b0).unwrap())
    }

    #[test]
    fn sliding_mode_loop_on_the_nominal_plant_is_the_exact_linearisation() {
        for c2 in [None, Some(2.5)] {
            let p = LoopParams::from_bandwidth(15.0, 50.0, 0.7, 1.3, 5.0, c2);
            let l = Loop {
                plant: PlantModel::nominal(1.0),
                controllers: vec![ControllerModel::of(&smc(&p))],
            };
            let ours = l.disturbance_to_error(0);
            let theirs = exact_linearisation(&p, &LinearPlant::nominal(1.0));
            assert!((&ours.a - &theirs.a).abs().max() < 1e-9, "{c2:?}");
            assert_eq!(ours.b, theirs.b);
            assert_eq!(ours.c, theirs.c);
        }
    }

    fn loops() -> Vec<Loop> {
        let p = LoopParams::from_bandwidth(20.0, 100.0, 1.0, 1.0, 10.0, Some(2.5));
        let pid = ChannelLaw::Pid(
            PidConfig::new(
                75.0,
                125.0,
                15.0,
                0.05,
                5.0,
                f64::NEG_INFINITY,
                f64::INFINITY,
            )
            .unwrap(),
        );
        let adrc = ChannelLaw::Adrc(AdrcConfig::from_bandwidths(18.0, 5.0, 1.5).unwrap());
        let arm = Plant::TwoLinkArm(TwoLinkArm::paper());
        let op = OperatingPoint::at(&arm, &[0.4, 0.9]).unwrap();
        vec![
            Loop {
                plant: PlantModel::linearise(&arm, &op),
                controllers: vec![ControllerModel::of(&smc(&p)), ControllerModel::of(&adrc)],
            },
            Loop {
                plant: PlantModel::linearise(&arm, &op),
                controllers: vec![ControllerModel::of(&pid), ControllerModel::of(&smc(&p))],
            },
            Loop {
                plant: PlantModel::nominal(2.0),
                controllers: vec![ControllerModel::of(&pid)],
            },
        ]
    }

    #[test]
    fn closing_the_broken_loop_gives_the_closed_loop() {
        for l in loops() {
            for ch in 0..l.controllers.len() {
                let open = l.broken_at_input(ch);
                let closed = l.disturbance_to_error(ch);
                let back = &open.a - &open.b * open.c.transpose();
                assert!((back - &closed.a).abs().max() < 1e-9);
            }
        }
    }

    #[test]
    fn adrc_on_its_nominal_plant_has_the_bandwidth_poles() {
        // Separation: -ωc (twice) from the law, -ωo (three times) from the observer.
        let (wo, wc) = (12.0, 3.0);
        let law = ChannelLaw::Adrc(AdrcConfig::from_bandwidths(wo, wc, 2.0).unwrap());
        let l = Loop {
            plant: PlantModel::nominal(2.0),
            controllers: vec![ControllerModel::of(&law)],
        };
        let poles = l.disturbance_to_error(0).poles();
        // Characteristic polynomial (s + ωc)² (s + ωo)³ at a probe point.
        let probe = num_complex::Complex64::new(0.5, 2.0);
        let ours: num_complex::Complex64 = poles.iter().map(|p| probe - p).product();
        let theirs = (probe + wc).powi(2) * (probe + wo).powi(3);
        assert!((ours - theirs).norm() < 1e-9 * theirs.norm());
    }

    #[test]
    fn pid_model_matches_the_law() {
        // u(s)/y(s) = -(kp + ki/s + kd s/(Tf s + 1)).
        let (kp, ki, kd, tf) = (3.0, 2.0, 0.5, 0.1);
        let law = ChannelLaw::Pid(
            PidConfig::new(kp, ki, kd, tf, 1.0, f64::NEG_INFINITY, f64::INFINITY).unwrap(),
        );
        let k = ControllerModel::of(&law);
        let ss = StateSpace {
            a: k.a.clone(),
            b: k.b.clone(),
            c: k.c.clone(),
            states: Vec::new(),
        };
        for w in [0.1, 1.0, 30.0] {
            let s = num_complex::Complex64::new(0.0, w);
            let ours = ss.response(w) + k.d;
            let theirs = -(kp + ki / s + kd * s / (tf * s + 1.0));
            assert!((ours - theirs).norm() < 1e-12 * theirs.norm());
        }
    }

    /// The analytic arm Jacobian against central differences of the plant's
    /// own accelerations, at equilibria with gravity stiffness and friction.
    #[test]
    fn arm_jacobian_matches_finite_differences() {
        let mut arm = TwoLinkArm::paper();
        arm.viscous_friction = [0.3, 0.1];
        for q in [[0.0, 0.0], [0.7, -1.2], [2.0, 0.5]] {
            let j = ArmJacobian::at(&arm, q);
            let tau = arm.gravity_torque(q);
            let acc = |q: [f64; 2], dq: [f64; 2], t: [f64; 2]| arm.acceleration(q, dq, t);
            let h = 1e-6;
            for k in 0..2 {
                let mut qp = q;
                let mut qm = q;
                qp[k] += h;
                qm[k] -= h;
                let mut dp = [0.0; 2];
                let mut dm = [0.0; 2];
                dp[k] = h;
                dm[k] = -h;
                let mut tp = tau;
                let mut tm = tau;
                tp[k] += h;
                tm[k] -= h;
                let (aq_p, aq_m) = (acc(qp, [0.0; 2], tau), acc(qm, [0.0; 2], tau));
                let (av_p, av_m) = (acc(q, dp, tau), acc(q, dm, tau));
                let (at_p, at_m) = (acc(q, [0.0; 2], tp), acc(q, [0.0; 2], tm));
                for i in 0..2 {
                    let fd = |p: f64, m: f64| (p - m) / (2.0 * h);
                    assert!((fd(aq_p[i], aq_m[i]) - j.kq[i][k]).abs() < 1e-6, "{q:?}");
                    assert!((fd(av_p[i], av_m[i]) - j.kv[i][k]).abs() < 1e-6, "{q:?}");
                    assert!((fd(at_p[i], at_m[i]) - j.m_inv[i][k]).abs() < 1e-6, "{q:?}");
                }
            }
            // The holding torque is an equilibrium.
            let a = arm.acceleration(q, [0.0; 2], tau);
            assert!(a[0].abs() < 1e-12 && a[1].abs() < 1e-12);
        }
    }

    #[test]
    fn second_order_plant_uses_its_true_parameters() {
        let plant = Plant::SecondOrder(SecondOrder {
            input_gain: 8.0,
            dynamics: Dynamics::VelocityCos { gain: 5.0 },
        });
        let op = OperatingPoint::at(&plant, &[1.0]).unwrap();
        assert_eq!(op.holding_input, vec![0.0]);
        let m = PlantModel::linearise(&plant, &op);
        assert_eq!(m.b_u[(1, 0)], 8.0);
        assert_eq!(m.a[(1, 0)], 0.0);
        assert!((m.a[(1, 1)] - 5.0 * 1f64.cos()).abs() < 1e-15);
        let linear = Plant::SecondOrder(SecondOrder {
            input_gain: 2.0,
            dynamics: Dynamics::Linear {
                position_gain: -3.0,
                velocity_gain: 0.5,
            },
        });
        let op = OperatingPoint::at(&linear, &[0.4]).unwrap();
        // 2 u* - 3·0.4 = 0.
        assert!((op.holding_input[0] - 0.6).abs() < 1e-15);
        assert_eq!(
            OperatingPoint::at(&linear, &[0.0, 1.0]),
            Err(LinearisationError::Positions {
                expected: 1,
                found: 2
            })
        );
    }
}
