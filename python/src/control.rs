//! The controllers for a user's own loop: `SlidingMode`, `Pid`, `Adrc`.
//!
//! Each wraps one `esosmc_core` law (its validated configuration) and one
//! state per channel, in `f64` or `f32`. `update` is the core's discrete
//! face, `ControlLaw::update`: the output from the current state and the
//! measurement, then one forward-Euler step of the state,
//! `x_{k+1} = x_k + dt · f(x_k, y_k, r_k, u_k)`.

use crate::errors::{ControlFault, InputError};
use esosmc::core::{
    AdrcConfig, AdrcTerms, ControlLaw, EsoGains, Fault, Float, LawTerms, PidConfig, PidTerms,
    Reference, SlidingModeConfig, SlidingModeTerms, Surface,
};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The names and values of the terms one evaluation computed.
pub trait NamedTerms<T: Float>: Copy {
    /// `(name, value)` for each term, in a fixed order.
    fn named(&self) -> Vec<(&'static str, T)>;
}

impl<T: Float> NamedTerms<T> for SlidingModeTerms<T> {
    fn named(&self) -> Vec<(&'static str, T)> {
        vec![
            ("u", self.u),
            ("u_bar", self.u_bar),
            ("s_hat", self.s_hat),
            ("sigma", self.sigma),
            ("e_hat", self.e_hat),
            ("z", self.z),
            ("xhat1", self.xhat.x1),
            ("xhat2", self.xhat.x2),
            ("xhat3", self.xhat.x3),
        ]
    }
}

impl<T: Float> NamedTerms<T> for PidTerms<T> {
    fn named(&self) -> Vec<(&'static str, T)> {
        vec![
            ("u", self.u),
            ("unlimited", self.unlimited),
            ("error", self.error),
            ("proportional", self.proportional),
            ("integral", self.integral),
            ("derivative", self.derivative),
        ]
    }
}

impl<T: Float> NamedTerms<T> for AdrcTerms<T> {
    fn named(&self) -> Vec<(&'static str, T)> {
        vec![
            ("u", self.u),
            ("u0", self.u0),
            ("innovation", self.innovation),
            ("xhat1", self.xhat.x1),
            ("xhat2", self.xhat.x2),
            ("xhat3", self.xhat.x3),
        ]
    }
}

/// One law and the state of each of its channels, in the number type `T`.
pub struct Bank<T: Float, L: ControlLaw<T>> {
    law: L,
    states: Vec<L::State>,
    initial: L::State,
    /// The terms of the last update of each channel, valid when `updated`.
    last: Vec<L::Terms>,
    updated: bool,
    /// Room for the next states and terms of `update_many` (swapped in when
    /// every channel succeeded), kept so that a call allocates nothing.
    next_states: Vec<L::State>,
    next_terms: Vec<L::Terms>,
    dt: T,
}

/// The channel-update input arrays of `update_many`, as slices.
pub struct Many<'a> {
    /// Measurements.
    pub y: &'a [f64],
    /// References and their first and second derivatives (`None`: zero).
    pub r: &'a [f64],
    /// `ṙ`.
    pub dr: Option<&'a [f64]>,
    /// `r̈`.
    pub ddr: Option<&'a [f64]>,
}

/// `v` in `T` (an `f32` law rounds its inputs to the nearest `f32`).
#[inline]
fn cast<T: Float>(v: f64) -> T {
    T::from(v).unwrap_or_else(T::nan)
}

/// A fault of channel `channel` as the Python exception.
fn fault(f: Fault, channel: usize, channels: usize) -> PyErr {
    if channels == 1 {
        ControlFault::new_err(f.to_string())
    } else {
        ControlFault::new_err(format!("channel {channel}: {f}"))
    }
}

impl<T: Float, L: ControlLaw<T>> Bank<T, L>
where
    L::Terms: NamedTerms<T> + Default,
{
    /// `channels` channels of `law`, each starting from `initial`, sampled
    /// every `dt` seconds.
    pub fn new(law: L, initial: L::State, channels: usize, dt: f64) -> PyResult<Self> {
        if channels == 0 {
            return Err(InputError::new_err("channels must be at least 1"));
        }
        let dt = check_dt(dt)?;
        Ok(Bank {
            law,
            states: vec![initial; channels],
            initial,
            last: vec![L::Terms::default(); channels],
            updated: false,
            next_states: vec![initial; channels],
            next_terms: vec![L::Terms::default(); channels],
            dt: cast(dt),
        })
    }

    /// The period of one call: `dt` when given (checked), else the bank's.
    #[inline]
    fn period(&self, dt: Option<f64>) -> PyResult<T> {
        match dt {
            None => Ok(self.dt),
            Some(dt) => Ok(cast(check_dt(dt)?)),
        }
    }

    /// One update of the single channel; returns `u`.
    #[inline]
    pub fn update(&mut self, y: f64, r: f64, dr: f64, ddr: f64, dt: Option<f64>) -> PyResult<f64> {
        if self.states.len() != 1 {
            return Err(InputError::new_err(format!(
                "update steps one channel; this controller has {}: use update_many",
                self.states.len()
            )));
        }
        let dt = self.period(dt)?;
        let reference = Reference {
            r: cast(r),
            dr: cast(dr),
            ddr: cast(ddr),
        };
        let terms = self
            .law
            .update(&mut self.states[0], cast(y), &reference, dt)
            .map_err(|f| fault(f, 0, 1))?;
        self.last[0] = terms;
        self.updated = true;
        Ok(terms.u().to_f64().unwrap_or(f64::NAN))
    }

    /// One update of every channel; all or nothing (on a fault every state
    /// is left as it was).
    pub fn update_many(&mut self, input: &Many<'_>, dt: Option<f64>) -> PyResult<Vec<f64>> {
        let n = self.states.len();
        let lens = [
            Some(input.y.len()),
            Some(input.r.len()),
            input.dr.map(<[f64]>::len),
            input.ddr.map(<[f64]>::len),
        ];
        if let Some(bad) = lens.iter().flatten().find(|&&l| l != n) {
            return Err(InputError::new_err(format!(
                "update_many: every array must have one value per channel ({n}), found {bad}"
            )));
        }
        let dt = self.period(dt)?;
        let mut u = Vec::with_capacity(n);
        let next = self.next_states.iter_mut().zip(self.next_terms.iter_mut());
        for (ch, (state, next)) in self.states.iter().zip(next).enumerate() {
            let reference = Reference {
                r: cast(input.r[ch]),
                dr: input.dr.map_or(T::zero(), |d| cast(d[ch])),
                ddr: input.ddr.map_or(T::zero(), |d| cast(d[ch])),
            };
            let mut s = *state;
            let t = self
                .law
                .update(&mut s, cast(input.y[ch]), &reference, dt)
                .map_err(|f| fault(f, ch, n))?;
            (*next.0, *next.1) = (s, t);
            u.push(t.u().to_f64().unwrap_or(f64::NAN));
        }
        std::mem::swap(&mut self.states, &mut self.next_states);
        std::mem::swap(&mut self.last, &mut self.next_terms);
        self.updated = true;
        Ok(u)
    }

    /// The terms of the last update of channel `channel` (`None` before the
    /// first).
    pub fn terms<'py>(&self, py: Python<'py>, channel: usize) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        let last = self.last.get(channel).ok_or_else(|| {
            InputError::new_err(format!(
                "channel {channel}: this controller has {} channel(s)",
                self.last.len()
            ))
        })?;
        if self.updated {
            for (name, v) in last.named() {
                dict.set_item(name, v.to_f64().unwrap_or(f64::NAN))?;
            }
        }
        Ok(dict)
    }

    /// Every channel back to its initial state, no terms.
    pub fn reset(&mut self) {
        self.states.fill(self.initial);
        self.updated = false;
    }

    /// The number of channels.
    pub fn channels(&self) -> usize {
        self.states.len()
    }

    /// The bank's sample period (s).
    pub fn dt(&self) -> f64 {
        self.dt.to_f64().unwrap_or(f64::NAN)
    }
}

/// A sample period: finite and greater than zero.
fn check_dt(dt: f64) -> PyResult<f64> {
    if dt.is_finite() && dt > 0.0 {
        Ok(dt)
    } else {
        Err(InputError::new_err(format!(
            "dt must be a finite number greater than zero, found {dt}"
        )))
    }
}

/// A refused configuration as the Python exception.
fn config(e: esosmc::core::ConfigError) -> PyErr {
    InputError::new_err(e.to_string())
}

/// `precision` as `true` for `f32`, `false` for `f64`.
fn is_f32(precision: &str) -> PyResult<bool> {
    match precision {
        "f64" => Ok(false),
        "f32" => Ok(true),
        other => Err(InputError::new_err(format!(
            "precision must be \"f64\" or \"f32\", found {other:?}"
        ))),
    }
}

/// The arrays of `update_many` as slices (contiguous or not: copied only
/// when not contiguous).
fn many<'a>(
    y: &'a PyReadonlyArray1<'_, f64>,
    r: &'a PyReadonlyArray1<'_, f64>,
    dr: Option<&'a PyReadonlyArray1<'_, f64>>,
    ddr: Option<&'a PyReadonlyArray1<'_, f64>>,
) -> PyResult<Many<'a>> {
    let slice = |a: &'a PyReadonlyArray1<'_, f64>| {
        a.as_slice()
            .map_err(|_| InputError::new_err("update_many needs contiguous float64 arrays"))
    };
    Ok(Many {
        y: slice(y)?,
        r: slice(r)?,
        dr: dr.map(slice).transpose()?,
        ddr: ddr.map(slice).transpose()?,
    })
}

/// A law in `f64` or in `f32`.
pub enum Either<L64, L32> {
    /// Double precision.
    F64(L64),
    /// Single precision (the inputs rounded to `f32`, the outputs widened).
    F32(L32),
}

/// Dispatches `$body` on the precision of `$self.0` with the bank bound to
/// `$b`.
macro_rules! dispatch {
    ($self:expr, $b:ident => $body:expr) => {
        match &mut $self.inner {
            Either::F64($b) => $body,
            Either::F32($b) => $body,
        }
    };
}

/// The Python methods every controller shares (`update`, `update_many`,
/// `terms`, `reset`, `channels`, `dt`, `precision`).
macro_rules! controller_methods {
    ($ty:ident, $($constructor:tt)*) => {
        #[pymethods]
        impl $ty {
            $($constructor)*

            /// One sample of the single channel: the control input `u`.
            #[pyo3(signature = (y, r, dr=0.0, ddr=0.0, dt=None))]
            fn update(
                &mut self,
                y: f64,
                r: f64,
                dr: f64,
                ddr: f64,
                dt: Option<f64>,
            ) -> PyResult<f64> {
                dispatch!(self, b => b.update(y, r, dr, ddr, dt))
            }

            /// One sample of every channel: `u` per channel, as an array.
            #[pyo3(signature = (y, r, dr=None, ddr=None, dt=None))]
            fn update_many<'py>(
                &mut self,
                py: Python<'py>,
                y: PyReadonlyArray1<'py, f64>,
                r: PyReadonlyArray1<'py, f64>,
                dr: Option<PyReadonlyArray1<'py, f64>>,
                ddr: Option<PyReadonlyArray1<'py, f64>>,
                dt: Option<f64>,
            ) -> PyResult<Bound<'py, PyArray1<f64>>> {
                let input = many(&y, &r, dr.as_ref(), ddr.as_ref())?;
                let u = dispatch!(self, b => b.update_many(&input, dt))?;
                Ok(u.into_pyarray(py))
            }

            /// The terms of the last update of channel 0 (empty before it).
            #[getter]
            fn terms<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                dispatch!(self, b => b.terms(py, 0))
            }

            /// The terms of the last update of `channel`.
            fn channel_terms<'py>(
                &mut self,
                py: Python<'py>,
                channel: usize,
            ) -> PyResult<Bound<'py, PyDict>> {
                dispatch!(self, b => b.terms(py, channel))
            }

            /// Every channel back to its initial state.
            fn reset(&mut self) {
                dispatch!(self, b => b.reset())
            }

            /// The number of channels.
            #[getter]
            fn channels(&mut self) -> usize {
                dispatch!(self, b => b.channels())
            }

            /// The sample period (s).
            #[getter]
            fn dt(&mut self) -> f64 {
                dispatch!(self, b => b.dt())
            }

            /// `"f64"` or `"f32"`.
            #[getter]
            fn precision(&self) -> &'static str {
                match self.inner {
                    Either::F64(_) => "f64",
                    Either::F32(_) => "f32",
                }
            }
        }
    };
}

type SmcBank<T> = Bank<T, SlidingModeConfig<T>>;

/// The ESO-based SMC (PD surface) or ESO-based PIDSMC (PID surface, with
/// `c2`) law: `u = (ū − x̂3) / b0` (eq 37).
#[pyclass(module = "esosmc._native")]
pub struct SlidingMode {
    inner: Either<SmcBank<f64>, SmcBank<f32>>,
}

/// The sliding-mode law in `T`.
fn sliding_mode<T: Float>(
    [observer_bandwidth, eps_o, c1, k, eps_c, b0]: [f64; 6],
    c2: Option<f64>,
) -> Result<SlidingModeConfig<T>, esosmc::core::ConfigError> {
    let surface = match c2 {
        None => Surface::pd(cast(c1))?,
        Some(c2) => Surface::pid(cast(c1), cast(c2))?,
    };
    SlidingModeConfig::new(
        EsoGains::from_bandwidth(cast(observer_bandwidth), cast(eps_o))?,
        surface,
        cast(k),
        cast(eps_c),
        cast(b0),
    )
}

controller_methods!(
    SlidingMode,
    #[new]
    #[pyo3(signature = (*, observer_bandwidth, c1, k, dt, c2=None, eps_o=1.0, eps_c=1.0,
        b0=1.0, channels=1, precision="f64"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        observer_bandwidth: f64,
        c1: f64,
        k: f64,
        dt: f64,
        c2: Option<f64>,
        eps_o: f64,
        eps_c: f64,
        b0: f64,
        channels: usize,
        precision: &str,
    ) -> PyResult<Self> {
        let p = [observer_bandwidth, eps_o, c1, k, eps_c, b0];
        let inner = if is_f32(precision)? {
            let law = sliding_mode::<f32>(p, c2).map_err(config)?;
            Either::F32(Bank::new(law, Default::default(), channels, dt)?)
        } else {
            let law = sliding_mode::<f64>(p, c2).map_err(config)?;
            Either::F64(Bank::new(law, Default::default(), channels, dt)?)
        };
        Ok(SlidingMode { inner })
    }
);

type PidBank<T> = Bank<T, PidConfig<T>>;

/// PID with a filtered derivative and anti-windup:
/// `u = clamp(kp ε + I + kd (ε − f)/Tf, −limit, limit)`, `ε = r − y`.
#[pyclass(module = "esosmc._native")]
pub struct Pid {
    inner: Either<PidBank<f64>, PidBank<f32>>,
}

/// The PID law in `T`.
fn pid<T: Float>(
    [kp, ki, kd, tf, kt]: [f64; 5],
    limit: Option<f64>,
) -> Result<PidConfig<T>, esosmc::core::ConfigError> {
    let limit = limit.unwrap_or(f64::INFINITY);
    PidConfig::new(
        cast(kp),
        cast(ki),
        cast(kd),
        cast(tf),
        cast(kt),
        cast(-limit),
        cast(limit),
    )
}

controller_methods!(
    Pid,
    #[new]
    #[pyo3(signature = (*, kp, ki, kd, derivative_filter_s, dt, anti_windup_gain=0.0,
        output_limit=None, channels=1, precision="f64"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        kp: f64,
        ki: f64,
        kd: f64,
        derivative_filter_s: f64,
        dt: f64,
        anti_windup_gain: f64,
        output_limit: Option<f64>,
        channels: usize,
        precision: &str,
    ) -> PyResult<Self> {
        let p = [kp, ki, kd, derivative_filter_s, anti_windup_gain];
        let inner = if is_f32(precision)? {
            let law = pid::<f32>(p, output_limit).map_err(config)?;
            Either::F32(Bank::new(law, Default::default(), channels, dt)?)
        } else {
            let law = pid::<f64>(p, output_limit).map_err(config)?;
            Either::F64(Bank::new(law, Default::default(), channels, dt)?)
        };
        Ok(Pid { inner })
    }
);

type AdrcBank<T> = Bank<T, AdrcConfig<T>>;

/// Second-order linear ADRC: `u = (kp (r − x̂1) + kd (ṙ − x̂2) + r̈ − x̂3) / b0`,
/// `kp = ωc²`, `kd = 2 ωc`, the observer's poles at `−ωo`.
#[pyclass(module = "esosmc._native")]
pub struct Adrc {
    inner: Either<AdrcBank<f64>, AdrcBank<f32>>,
}

controller_methods!(
    Adrc,
    #[new]
    #[pyo3(signature = (*, observer_bandwidth, controller_bandwidth, dt, b0=1.0, channels=1,
        precision="f64"))]
    fn new(
        observer_bandwidth: f64,
        controller_bandwidth: f64,
        dt: f64,
        b0: f64,
        channels: usize,
        precision: &str,
    ) -> PyResult<Self> {
        let (wo, wc) = (observer_bandwidth, controller_bandwidth);
        let inner = if is_f32(precision)? {
            let law = AdrcConfig::<f32>::from_bandwidths(cast(wo), cast(wc), cast(b0));
            Either::F32(Bank::new(
                law.map_err(config)?,
                Default::default(),
                channels,
                dt,
            )?)
        } else {
            let law = AdrcConfig::<f64>::from_bandwidths(wo, wc, b0);
            Either::F64(Bank::new(
                law.map_err(config)?,
                Default::default(),
                channels,
                dt,
            )?)
        };
        Ok(Adrc { inner })
    }
);
