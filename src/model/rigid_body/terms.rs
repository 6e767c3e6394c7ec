//! The rigid-body terms of a model at one state, as `esosmc model` reports
//! them: `M(q)`, `C(q, q̇) q̇ + g(q)`, `g(q)` and `q̈` for an input `τ`, all
//! without the passive joint torque.

use super::{LengthError, RigidBodyModel};

/// The rigid-body terms at one state `(q, q̇)` and input `τ`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RigidBodyTerms {
    /// `M(q)`, by rows.
    pub mass_matrix: Vec<Vec<f64>>,
    /// `C(q, q̇) q̇ + g(q)`.
    pub bias: Vec<f64>,
    /// `g(q)`.
    pub gravity: Vec<f64>,
    /// `q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q))` (ABA).
    pub acceleration: Vec<f64>,
}

impl RigidBodyModel {
    /// The terms at `(q, dq)` for the input `tau` (allocates: for reports,
    /// not for a simulation loop).
    pub fn terms(&self, q: &[f64], dq: &[f64], tau: &[f64]) -> Result<RigidBodyTerms, LengthError> {
        let n = self.dof();
        let mut ws = self.workspace();
        let mut m = vec![0.0; n * n];
        let (mut bias, mut gravity, mut acceleration) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.crba(&mut ws, q, &mut m)?;
        self.bias(&mut ws, q, dq, &mut bias)?;
        self.gravity_torque(&mut ws, q, &mut gravity)?;
        self.aba(&mut ws, q, dq, tau, &mut acceleration)?;
        Ok(RigidBodyTerms {
            mass_matrix: m.chunks(n.max(1)).map(<[f64]>::to_vec).collect(),
            bias,
            gravity,
            acceleration,
        })
    }
}
