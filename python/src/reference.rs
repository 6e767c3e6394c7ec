//! The test oracle for the controllers: a law of `esosmc_core` stepped in a
//! plain Rust loop, built straight from the core's constructors (not through
//! the Python classes), for the tests to compare the classes' sequences with.

use crate::errors::{ControlFault, InputError};
use esosmc::core::{
    AdrcConfig, ControlLaw, EsoGains, Float, LawTerms, PidConfig, Reference, SlidingModeConfig,
    Surface,
};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

/// `u_k` of `law` from the zero state for the samples `y_k`, `r_k`
/// (`ṙ = r̈ = 0`), period `dt`, in `T`.
fn sequence<T: Float + Default, L: ControlLaw<T>>(
    law: &L,
    y: &[f64],
    r: &[f64],
    dt: f64,
) -> PyResult<Vec<f64>>
where
    L::State: Default,
{
    let to = |v: f64| T::from(v).unwrap_or_else(T::nan);
    let mut state = L::State::default();
    y.iter()
        .zip(r)
        .map(|(&y, &r)| {
            let terms = law
                .update(&mut state, to(y), &Reference::constant(to(r)), to(dt))
                .map_err(|f| ControlFault::new_err(f.to_string()))?;
            Ok(terms.u().to_f64().unwrap_or(f64::NAN))
        })
        .collect()
}

/// The sequence of one law in `T`: `kind` is `smc` (p = ωo, εo, c1, K, εc,
/// b0), `pidsmc` (the same, then c2), `pid` (kp, ki, kd, Tf, kt, limit) or
/// `adrc` (ωo, ωc, b0).
fn of_kind<T: Float + Default>(
    kind: &str,
    p: &[f64],
    y: &[f64],
    r: &[f64],
    dt: f64,
) -> PyResult<Vec<f64>> {
    let to = |v: f64| T::from(v).unwrap_or_else(T::nan);
    let bad = |e: esosmc::core::ConfigError| InputError::new_err(e.to_string());
    let need = |n: usize| {
        (p.len() == n)
            .then_some(())
            .ok_or_else(|| InputError::new_err(format!("{kind}: expected {n} parameters")))
    };
    match kind {
        "smc" | "pidsmc" => {
            need(if kind == "smc" { 6 } else { 7 })?;
            let surface = match p.get(6) {
                None => Surface::pd(to(p[2])),
                Some(&c2) => Surface::pid(to(p[2]), to(c2)),
            }
            .map_err(bad)?;
            let eso = EsoGains::from_bandwidth(to(p[0]), to(p[1])).map_err(bad)?;
            let law =
                SlidingModeConfig::new(eso, surface, to(p[3]), to(p[4]), to(p[5])).map_err(bad)?;
            sequence(&law, y, r, dt)
        }
        "pid" => {
            need(6)?;
            let [kp, ki, kd, tf, kt, limit] = [p[0], p[1], p[2], p[3], p[4], p[5]].map(to);
            let law = PidConfig::new(kp, ki, kd, tf, kt, -limit, limit).map_err(bad)?;
            sequence(&law, y, r, dt)
        }
        "adrc" => {
            need(3)?;
            let law = AdrcConfig::from_bandwidths(to(p[0]), to(p[1]), to(p[2])).map_err(bad)?;
            sequence(&law, y, r, dt)
        }
        other => Err(InputError::new_err(format!("unknown law {other:?}"))),
    }
}

/// `u_k` of the core's law `kind` with parameters `params` ([`of_kind`]) in
/// `precision` (`"f64"` or `"f32"`), stepped from zero over `y`, `r`.
#[pyfunction]
pub fn core_sequence<'py>(
    py: Python<'py>,
    kind: &str,
    params: Vec<f64>,
    precision: &str,
    y: PyReadonlyArray1<'py, f64>,
    r: PyReadonlyArray1<'py, f64>,
    dt: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (y, r) = (y.as_slice()?, r.as_slice()?);
    let u = match precision {
        "f64" => of_kind::<f64>(kind, &params, y, r, dt)?,
        "f32" => of_kind::<f32>(kind, &params, y, r, dt)?,
        other => return Err(InputError::new_err(format!("unknown precision {other:?}"))),
    };
    Ok(u.into_pyarray(py))
}
