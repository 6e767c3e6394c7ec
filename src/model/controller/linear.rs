//! A law as a linear system from the measurement `y` to the input `u`
//! (reference zero, inside every saturation): `xc' = A xc + B y`,
//! `u = C·xc + D y`, in plain arrays ([`LinearLaw`]). Each kind writes its own
//! ([`KindLaw::linear`](super::KindLaw::linear)) with the affine forms
//! [`Affine`]; `crate::lti::loops` assembles them with the plant.

use std::ops::{Add, Mul};

/// A law as a linear system `xc' = A xc + B y`, `u = C·xc + D y`.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearLaw {
    /// State names.
    pub states: Vec<&'static str>,
    /// `A`, row by row.
    pub a: Vec<Vec<f64>>,
    /// `B`.
    pub b: Vec<f64>,
    /// `C`.
    pub c: Vec<f64>,
    /// `D`.
    pub d: f64,
}

impl LinearLaw {
    /// The system whose state derivatives are `rows` and whose output is
    /// `u`, each an affine form over the states named `states` and `y`.
    pub fn new(states: Vec<&'static str>, rows: &[Affine], u: &Affine) -> Self {
        LinearLaw {
            states,
            a: rows.iter().map(|r| r.x.clone()).collect(),
            b: rows.iter().map(|r| r.y).collect(),
            c: u.x.clone(),
            d: u.y,
        }
    }
}

/// A signal as an affine form `x·xc + y·y` over a law's `n` states and its
/// input `y`.
#[derive(Clone, Debug, PartialEq)]
pub struct Affine {
    x: Vec<f64>,
    y: f64,
}

impl Affine {
    /// State `i` of `n`.
    pub fn state(n: usize, i: usize) -> Self {
        let mut x = vec![0.0; n];
        x[i] = 1.0;
        Affine { x, y: 0.0 }
    }

    /// The input `y`.
    pub fn input(n: usize) -> Self {
        Affine {
            x: vec![0.0; n],
            y: 1.0,
        }
    }

    /// Zero.
    pub fn zero(n: usize) -> Self {
        Affine {
            x: vec![0.0; n],
            y: 0.0,
        }
    }
}

impl Add<&Affine> for Affine {
    type Output = Affine;
    fn add(self, o: &Affine) -> Affine {
        Affine {
            x: self.x.iter().zip(&o.x).map(|(a, b)| a + b).collect(),
            y: self.y + o.y,
        }
    }
}

impl Mul<f64> for &Affine {
    type Output = Affine;
    fn mul(self, k: f64) -> Affine {
        Affine {
            x: self.x.iter().map(|a| a * k).collect(),
            y: self.y * k,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_add_and_scale_term_by_term_into_rows_and_output() {
        let (x0, x1, y) = (Affine::state(2, 0), Affine::state(2, 1), Affine::input(2));
        let row = (&x0 * 2.0) + &(&y * -3.0);
        let u = x1.clone() + &(&x0 * 0.5) + &Affine::zero(2);
        let law = LinearLaw::new(vec!["a", "b"], &[row, x1], &u);
        assert_eq!(law.a, vec![vec![2.0, 0.0], vec![0.0, 1.0]]);
        assert_eq!(
            (law.b, law.c, law.d),
            (vec![-3.0, 0.0], vec![0.5, 1.0], 0.0)
        );
    }
}
