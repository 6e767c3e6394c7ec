//! Plants: the paper's second-order channel (eq 1) and the two-link arm
//! (section 3.2).
//!
//! Every plant has `n` channels and the state layout `[q_1 … q_n, q̇_1 … q̇_n]`:
//! positions first, then velocities. A plant computes accelerations from the
//! state, the inputs `u` and the disturbances `d`.

/// The known-but-unmodelled dynamics `f(x1, x2)` of the second-order channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dynamics {
    /// `f = 0`.
    None,
    /// `f = gain · x2 · cos(x1)`; the paper's cases 1-4 use `gain = 5` (as printed).
    VelocityCos {
        /// The gain (1/s).
        gain: f64,
    },
    /// `f = position_gain · x1 + velocity_gain · x2`.
    Linear {
        /// Coefficient of `x1` (1/s²).
        position_gain: f64,
        /// Coefficient of `x2` (1/s).
        velocity_gain: f64,
    },
}

impl Dynamics {
    /// `f(x1, x2)`.
    pub fn eval(&self, x1: f64, x2: f64) -> f64 {
        match *self {
            Dynamics::None => 0.0,
            Dynamics::VelocityCos { gain } => gain * x2 * x1.cos(),
            Dynamics::Linear {
                position_gain,
                velocity_gain,
            } => position_gain * x1 + velocity_gain * x2,
        }
    }

    /// The Jacobian `(∂f/∂x1, ∂f/∂x2)` at `(x1, x2)`.
    pub fn jacobian(&self, x1: f64, x2: f64) -> (f64, f64) {
        match *self {
            Dynamics::None => (0.0, 0.0),
            Dynamics::VelocityCos { gain } => (-gain * x2 * x1.sin(), gain * x1.cos()),
            Dynamics::Linear {
                position_gain,
                velocity_gain,
            } => (position_gain, velocity_gain),
        }
    }
}

/// The paper's channel (eq 1) with `Δf = 0`: `x1' = x2`,
/// `x2' = b u + f(x1, x2) + d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrder {
    /// The true input gain `b`.
    pub input_gain: f64,
    /// `f(x1, x2)`.
    pub dynamics: Dynamics,
}

/// Parameters of the planar two-link revolute arm in a vertical plane
/// (docs/model.md §6). Lengths in m, masses in kg, inertias in kg·m².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLinkArm {
    /// Link masses `m1, m2`.
    pub mass: [f64; 2],
    /// Link lengths `L1, L2`.
    pub length: [f64; 2],
    /// Distance of each centre of mass from its joint, `lc1, lc2`.
    pub com: [f64; 2],
    /// Inertia of each link about its centre of mass, `I1, I2`.
    pub inertia: [f64; 2],
    /// Gravitational acceleration `g` (m/s²).
    pub gravity: f64,
    /// Viscous friction per joint (N·m·s/rad): torque `-b_i q̇_i`.
    pub viscous_friction: [f64; 2],
}

impl TwoLinkArm {
    /// The paper's arm as docs/scenarios.md §3 fixes it: m = (2, 1.5) kg, L = (0.5,
    /// 0.4) m, uniform rods (lc = L/2, I = m L²/12), g = 9.81, no friction.
    pub fn paper() -> Self {
        let mass = [2.0, 1.5];
        let length = [0.5, 0.4];
        TwoLinkArm {
            mass,
            length,
            com: [length[0] / 2.0, length[1] / 2.0],
            inertia: [
                mass[0] * length[0] * length[0] / 12.0,
                mass[1] * length[1] * length[1] / 12.0,
            ],
            gravity: 9.81,
            viscous_friction: [0.0, 0.0],
        }
    }

    /// The inertia matrix `M(q)` as `[M11, M12, M22]` (symmetric).
    pub fn mass_matrix(&self, q: [f64; 2]) -> [f64; 3] {
        let [m1, m2] = self.mass;
        let [l1, _] = self.length;
        let [lc1, lc2] = self.com;
        let [i1, i2] = self.inertia;
        let c2 = q[1].cos();
        let m11 = m1 * lc1 * lc1 + i1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i2;
        let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let m22 = m2 * lc2 * lc2 + i2;
        [m11, m12, m22]
    }

    /// The Coriolis and centrifugal torques `C(q, q̇) q̇`.
    pub fn coriolis(&self, q: [f64; 2], dq: [f64; 2]) -> [f64; 2] {
        let h = -self.mass[1] * self.length[0] * self.com[1] * q[1].sin();
        [
            h * dq[1] * dq[0] + h * (dq[0] + dq[1]) * dq[1],
            -h * dq[0] * dq[0],
        ]
    }

    /// The gravity torques `G(q)`.
    pub fn gravity_torque(&self, q: [f64; 2]) -> [f64; 2] {
        let [m1, m2] = self.mass;
        let g = self.gravity;
        let c12 = (q[0] + q[1]).cos();
        [
            (m1 * self.com[0] + m2 * self.length[0]) * g * q[0].cos() + m2 * self.com[1] * g * c12,
            m2 * self.com[1] * g * c12,
        ]
    }

    /// Joint accelerations `q̈ = M⁻¹ (τ - C q̇ - G - B q̇)`, by the closed-form
    /// inverse of the symmetric 2×2 matrix `M`.
    pub fn acceleration(&self, q: [f64; 2], dq: [f64; 2], tau: [f64; 2]) -> [f64; 2] {
        let [m11, m12, m22] = self.mass_matrix(q);
        let c = self.coriolis(q, dq);
        let g = self.gravity_torque(q);
        let rhs0 = tau[0] - c[0] - g[0] - self.viscous_friction[0] * dq[0];
        let rhs1 = tau[1] - c[1] - g[1] - self.viscous_friction[1] * dq[1];
        let det = m11 * m22 - m12 * m12;
        [
            (m22 * rhs0 - m12 * rhs1) / det,
            (m11 * rhs1 - m12 * rhs0) / det,
        ]
    }

    /// Total mechanical energy `½ q̇ᵀ M q̇ + P(q)` with
    /// `P = m1 g lc1 sin q1 + m2 g (L1 sin q1 + lc2 sin(q1 + q2))`.
    pub fn energy(&self, q: [f64; 2], dq: [f64; 2]) -> f64 {
        let [m11, m12, m22] = self.mass_matrix(q);
        let kinetic = 0.5 * (m11 * dq[0] * dq[0] + 2.0 * m12 * dq[0] * dq[1] + m22 * dq[1] * dq[1]);
        let [m1, m2] = self.mass;
        let g = self.gravity;
        let potential = m1 * g * self.com[0] * q[0].sin()
            + m2 * g * (self.length[0] * q[0].sin() + self.com[1] * (q[0] + q[1]).sin());
        kinetic + potential
    }
}

/// A plant of the simulator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Plant {
    /// One second-order channel.
    SecondOrder(SecondOrder),
    /// The two-link arm: two channels (joints); the disturbance of each channel
    /// is a torque added to the joint's input torque.
    TwoLinkArm(TwoLinkArm),
}

impl Plant {
    /// Number of channels (inputs = measured positions).
    pub fn channels(&self) -> usize {
        match self {
            Plant::SecondOrder(_) => 1,
            Plant::TwoLinkArm(_) => 2,
        }
    }

    /// Length of the state `[q…, q̇…]`.
    pub fn state_len(&self) -> usize {
        2 * self.channels()
    }

    /// Name of channel `ch` for messages and column headers.
    pub fn channel_name(&self, ch: usize) -> String {
        match self {
            Plant::SecondOrder(_) => "x".to_string(),
            Plant::TwoLinkArm(_) => format!("q{}", ch + 1),
        }
    }

    /// Accelerations for state `x`, inputs `u` and disturbances `d` into `acc`
    /// (all of length [`Self::channels`]).
    #[inline]
    pub fn acceleration(&self, x: &[f64], u: &[f64], d: &[f64], acc: &mut [f64]) {
        match self {
            Plant::SecondOrder(p) => {
                acc[0] = p.input_gain * u[0] + p.dynamics.eval(x[0], x[1]) + d[0];
            }
            Plant::TwoLinkArm(arm) => {
                let a = arm.acceleration([x[0], x[1]], [x[2], x[3]], [u[0] + d[0], u[1] + d[1]]);
                acc[..2].copy_from_slice(&a);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mass_matrix_is_symmetric_positive_definite() {
        let arm = TwoLinkArm::paper();
        for k in 0..=360 {
            let q2 = (k as f64).to_radians();
            let [m11, m12, m22] = arm.mass_matrix([0.3, q2]);
            // Sylvester's criterion for the symmetric 2x2 matrix.
            assert!(m11 > 0.0 && m22 > 0.0);
            assert!(m11 * m22 - m12 * m12 > 0.0, "q2 = {q2}");
        }
    }

    #[test]
    fn gravity_is_the_gradient_of_the_potential() {
        let arm = TwoLinkArm::paper();
        let q = [0.4, -1.1];
        let h = 1e-6;
        let p = |q: [f64; 2]| arm.energy(q, [0.0, 0.0]);
        let g = arm.gravity_torque(q);
        let d1 = (p([q[0] + h, q[1]]) - p([q[0] - h, q[1]])) / (2.0 * h);
        let d2 = (p([q[0], q[1] + h]) - p([q[0], q[1] - h])) / (2.0 * h);
        assert!((d1 - g[0]).abs() < 1e-8 && (d2 - g[1]).abs() < 1e-8);
    }
}
