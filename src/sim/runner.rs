//! The closed-loop simulator: plant + one controller per channel + RK4.
//!
//! Two modes (see [`Mode`]):
//!
//! * **continuous**, the reproduction: the controller states (observer and
//!   integral) are integrated together with the plant by RK4 (or an adaptive
//!   method, Dormand–Prince 5(4), DOP853 or RODAS4: `simulation.integrator`),
//!   the control input being an
//!   algebraic function of the combined state at every stage, as in the paper's
//!   Simulink model;
//! * **sampled**: the controller's discrete `update` runs every `Ts` on the
//!   measured position, its output is held (zero-order hold), and the plant alone
//!   is integrated between samples.
//!
//! Steps land exactly on output samples: step `n` starts at `t = n·dt`
//! (computed, not accumulated), and the output step is a whole number of steps.
//! The step loop uses only stack arrays.

use crate::model::controller::{ChannelLaw, RecordedTerms, SliceLaw, LAW_STATE_LEN};
use crate::model::effects::{DelayLine, Effects, Gaussian};
use crate::model::plant::{PlantKind, PlantVisitor};
use crate::model::signal::Signal;
use crate::scenario::{ControllerSpec, Mode, ObserverStart, Scenario};
use crate::sim::scale::{Bounds, Quantity};
use crate::solve::rk4::rk4_step;
use std::fmt;

pub(crate) mod continuous;

pub use crate::model::plant::{MAX_CHANNELS, MAX_STATE};

/// One channel at one output sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChannelSample {
    /// Reference `r`.
    pub r: f64,
    /// Measured position `y = x1` (or `q_i`).
    pub y: f64,
    /// True velocity `x2`.
    pub velocity: f64,
    /// Tracking error `e = y - r`.
    pub e: f64,
    /// The terms of the law (u, ŝ, σ, z, x̂) at this sample, as recorded.
    pub terms: RecordedTerms,
    /// Applied input `u`.
    pub u: f64,
    /// The true extended state `x3 = ẍ - b0 u` (docs/model.md §2).
    pub x3: f64,
}

impl ChannelSample {
    /// Every field NaN: what a tracking-only sample leaves unset.
    pub const NAN: ChannelSample = ChannelSample {
        r: f64::NAN,
        y: f64::NAN,
        velocity: f64::NAN,
        e: f64::NAN,
        terms: RecordedTerms::NAN,
        u: f64::NAN,
        x3: f64::NAN,
    };
}

/// A consumer of output samples (a recorder, a metrics accumulator, or both).
pub trait Sink {
    /// True when the sink reads only the time and the tracking error `e` of a
    /// sample. The continuous-mode runner then takes `e` from the integrator's
    /// state (RK4) or dense output (the adaptive methods) without evaluating the
    /// law and the plant at the sample, and the adaptive runner hands the
    /// samples of each step over in one call, [`Self::tracking_errors`]; other
    /// runners call [`Self::sample`] with every field filled, as always.
    const TRACKING_ONLY: bool = false;

    /// Called once per output sample, in time order, with one entry per channel.
    fn sample(&mut self, t: f64, channels: &[ChannelSample]);

    /// Consecutive output samples of a [`Self::TRACKING_ONLY`] sink, in time
    /// order: `e[ch][j]` is channel `ch`'s tracking error at `t[j]`. The
    /// default passes them to [`Self::sample`] one by one, every field other
    /// than `e` NaN; a sink overrides it to keep its running sums in registers
    /// across the batch.
    fn tracking_errors(&mut self, t: &[f64], e: &[&[f64]]) {
        let channels = e.len().min(MAX_CHANNELS);
        for (j, &tj) in t.iter().enumerate() {
            let mut s = [ChannelSample::NAN; MAX_CHANNELS];
            for (sample, series) in s.iter_mut().zip(&e[..channels]) {
                sample.e = series.get(j).copied().unwrap_or(f64::NAN);
            }
            self.sample(tj, &s[..channels]);
        }
    }
}

impl<A: Sink, B: Sink> Sink for (A, B) {
    const TRACKING_ONLY: bool = A::TRACKING_ONLY && B::TRACKING_ONLY;

    fn sample(&mut self, t: f64, channels: &[ChannelSample]) {
        self.0.sample(t, channels);
        self.1.sample(t, channels);
    }

    fn tracking_errors(&mut self, t: &[f64], e: &[&[f64]]) {
        self.0.tracking_errors(t, e);
        self.1.tracking_errors(t, e);
    }
}

/// Why a run did not end with a result that can be trusted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cause {
    /// A state's magnitude exceeded its bound ([`Divergence::bound`]).
    Bound,
    /// A state became NaN or infinite.
    NonFinite,
    /// An adaptive integrator needed a step shorter than its minimum
    /// ([`Divergence::value`] the step, [`Divergence::bound`] the minimum).
    StepTooSmall,
    /// An adaptive integrator used up its budget of steps
    /// ([`Divergence::value`] the steps, [`Divergence::bound`] the budget).
    StepBudget,
    /// The run ended but one of its results is not finite
    /// ([`Divergence::state`] names it).
    NonFiniteResult,
}

impl Cause {
    /// The status of such a run in a sweep's rows: `diverged` (a state out of
    /// bounds or not finite), `stopped` (an integrator's work bound) or
    /// `not-finite` (a result).
    pub fn status(&self) -> &'static str {
        match self {
            Cause::Bound | Cause::NonFinite => "diverged",
            Cause::StepTooSmall | Cause::StepBudget => "stopped",
            Cause::NonFiniteResult => "not-finite",
        }
    }
}

/// A run that stopped, or ended, without a result that can be trusted: a
/// state that left its bound or became non-finite, an integrator that hit
/// its work bound, or a result that is not finite ([`Cause`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Divergence {
    /// Why.
    pub cause: Cause,
    /// Time (s) at the end of the step where it was detected (the end of the
    /// run for a result).
    pub time: f64,
    /// Controller name.
    pub controller: String,
    /// Channel name (empty when the cause concerns no single channel).
    pub channel: String,
    /// State name (`position`, `velocity`, `xhat3`, …), the integrator's step
    /// (`dopri5 step size`, `dopri5 steps`) or the result (`rms_error_deg`).
    pub state: String,
    /// Its value.
    pub value: f64,
    /// The bound it exceeded, or the minimum it fell below.
    pub bound: f64,
    /// How the bound was set (`1e3 × the scenario's scale P = 1e0 rad`,
    /// `simulation.divergence_bound`, `1e-9 × step_s`).
    pub basis: Box<str>,
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let who = if self.channel.is_empty() {
            format!("controller '{}'", self.controller)
        } else {
            format!("controller '{}', channel {}", self.controller, self.channel)
        };
        let (state, value, bound, basis) = (&self.state, self.value, self.bound, &self.basis);
        let t = self.time;
        // A stiff loop is what the implicit method is for; a loop too fast
        // even for it needs smaller gains or a fixed step.
        let stiff = if state.starts_with("rodas4") {
            "the loop is too fast for this integrator: try smaller gains, or \
             integrator = \"rk4\" with a smaller step_s"
        } else {
            "the loop is too stiff or too fast for this integrator: try \
             integrator = \"rodas4\", or smaller gains"
        };
        match self.cause {
            Cause::Bound => write!(
                f,
                "simulation diverged at t = {t:.6} s: {who}: |{state}| = {:.6e} exceeds the \
                 bound {bound:e} ({basis}; unstable gains, or a step too large; \
                 simulation.divergence_bound sets one bound for every state)",
                value.abs()
            ),
            Cause::NonFinite => write!(
                f,
                "simulation diverged at t = {t:.6} s: {who}: {state} became {value} \
                 (unstable gains, or a step too large)"
            ),
            Cause::StepTooSmall => write!(
                f,
                "simulation stopped at t = {t:.6} s: {who}: {state} = {value:.3e} s fell \
                 below the minimum {bound:.3e} s ({basis}); {stiff}"
            ),
            Cause::StepBudget => write!(
                f,
                "simulation stopped at t = {t:.6} s: {who}: {state} = {value} reached the \
                 budget of {bound} steps ({basis}); {stiff}"
            ),
            Cause::NonFiniteResult => write!(
                f,
                "the run ended at t = {t:.6} s but a result is not finite: {who}: \
                 {state} = {value} (values beyond the range of f64; \
                 simulation.divergence_bound, when set, may be too loose)"
            ),
        }
    }
}

impl std::error::Error for Divergence {}

/// The closed loop of one controller on a scenario's plant.
pub(crate) struct Loop<'a> {
    pub(crate) scenario: &'a Scenario,
    laws: [Option<ChannelLaw>; MAX_CHANNELS],
    /// Where the laws start.
    observer_start: ObserverStart,
    n: usize,
    /// Length of the plant's state `[q (n), q̇ (n), z (k)]`.
    plant_len: usize,
    /// The divergence bound of each state of `[plant | controller]`.
    pub(crate) bounds: [f64; MAX_STATE],
    /// How they were made, for messages.
    limits: Bounds,
}

/// What one evaluation of the loop produced, per channel.
struct Evaluation {
    terms: [RecordedTerms; MAX_CHANNELS],
    u: [f64; MAX_CHANNELS],
    acc: [f64; MAX_CHANNELS],
}

impl<'a> Loop<'a> {
    pub(crate) fn new(scenario: &'a Scenario, controller: &ControllerSpec) -> Self {
        let mut laws = [None; MAX_CHANNELS];
        for (slot, law) in laws.iter_mut().zip(&controller.channels) {
            *slot = Some(*law);
        }
        let layout = scenario.plant.layout();
        let n = layout.channels;
        let limits = Bounds::new(scenario, controller);
        let mut lp = Loop {
            scenario,
            laws,
            observer_start: controller.observer_start,
            n,
            plant_len: layout.state_len(),
            bounds: [f64::INFINITY; MAX_STATE],
            limits,
        };
        for i in 0..layout.loop_len().min(MAX_STATE) {
            // An internal state has no scale: it is bounded by finiteness.
            if let Some((ch, q)) = lp.quantity(i) {
                lp.bounds[i] = lp.limits.of(ch, q);
            }
        }
        lp
    }

    /// Channel and quantity of entry `i` of the combined state; `None` for
    /// an internal state of the plant.
    fn quantity(&self, i: usize) -> Option<(usize, Quantity)> {
        let (n, p) = (self.n, self.plant_len);
        if i < n {
            Some((i, Quantity::Position))
        } else if i < 2 * n {
            Some((i - n, Quantity::Velocity))
        } else if i < p {
            None
        } else {
            let ch = (i - p) / LAW_STATE_LEN;
            let k = (i - p) % LAW_STATE_LEN;
            let q = self
                .laws
                .get(ch)
                .copied()
                .flatten()
                .map(|l| l.quantities()[k]);
            Some((ch, q.unwrap_or(Quantity::Position)))
        }
    }

    /// Channel (`None` for an internal state of the plant), name and bound
    /// with how it was made, of entry `i` of the combined state.
    fn state(&self, i: usize) -> (Option<usize>, String, f64, String) {
        let (n, p) = (self.n, self.plant_len);
        let Some((ch, q)) = self.quantity(i) else {
            let name = self.scenario.plant.state_names().get(i).cloned();
            let name = name.unwrap_or_else(|| format!("state {i}"));
            return (None, name, f64::INFINITY, "finite".to_string());
        };
        let name = if i < n {
            "position".to_string()
        } else if i < 2 * n {
            "velocity".to_string()
        } else {
            let k = (i - p) % LAW_STATE_LEN;
            match self.laws.get(ch).copied().flatten() {
                Some(law) => law.state_names()[k].to_string(),
                None => format!("state {i}"),
            }
        };
        (
            Some(ch),
            name,
            self.limits.of(ch, q),
            self.limits.describe(ch, q),
        )
    }

    /// Starts every channel's law from its measurement `y[ch]` at `t` when
    /// the controller's `observer_start` is `measured`; the laws keep their
    /// zero state otherwise. A non-finite measurement leaves the state zero
    /// (the divergence check names it).
    pub(crate) fn start_laws(&self, t: f64, y: &[f64], x: &mut [f64]) {
        if self.observer_start != ObserverStart::Measured {
            return;
        }
        for (ch, &y) in y.iter().enumerate().take(self.n) {
            let r = self.scenario.references[ch].reference(t);
            let range = self.ctrl_range(ch);
            let _ = self.law(ch).start_measured(&mut x[range], y, &r);
        }
    }

    #[inline]
    fn law(&self, ch: usize) -> &ChannelLaw {
        // Scenario validation guarantees one law per plant channel.
        self.laws[ch].as_ref().expect("one law per channel")
    }

    #[inline]
    fn ctrl_range(&self, ch: usize) -> std::ops::Range<usize> {
        let base = self.plant_len + LAW_STATE_LEN * ch;
        base..base + LAW_STATE_LEN
    }

    #[inline]
    fn disturbance(signals: &[Signal], ch: usize, t: f64) -> f64 {
        signals[ch].value(t)
    }

    /// The plant's derivative `[q̈, ż]` for inputs `u` at time `t` into
    /// `out` (length `n + k`).
    #[inline]
    fn plant_derivative(&self, t: f64, x: &[f64], u: &[f64; MAX_CHANNELS], out: &mut [f64]) {
        let mut d = [0.0; MAX_CHANNELS];
        for (ch, dv) in d.iter_mut().enumerate().take(self.n) {
            *dv = Self::disturbance(&self.scenario.disturbances, ch, t);
        }
        self.scenario
            .plant
            .derivative(t, &x[..self.plant_len], &u[..self.n], &d[..self.n], out);
    }

    /// Plant accelerations for inputs `u` at time `t`.
    fn plant_acc(&self, t: f64, x: &[f64], u: &[f64; MAX_CHANNELS]) -> [f64; MAX_CHANNELS] {
        let mut out = [0.0; MAX_STATE];
        self.plant_derivative(t, x, u, &mut out[..self.plant_len - self.n]);
        let mut acc = [0.0; MAX_CHANNELS];
        acc[..self.n].copy_from_slice(&out[..self.n]);
        acc
    }

    fn samples(&self, t: f64, x: &[f64], ev: &Evaluation) -> [ChannelSample; MAX_CHANNELS] {
        let mut out = [ChannelSample::default(); MAX_CHANNELS];
        for (ch, s) in out.iter_mut().enumerate().take(self.n) {
            let r = self.scenario.references[ch].value(t);
            *s = ChannelSample {
                r,
                y: x[ch],
                velocity: x[self.n + ch],
                e: x[ch] - r,
                terms: ev.terms[ch],
                u: ev.u[ch],
                x3: ev.acc[ch] - self.law(ch).b0() * ev.u[ch],
            };
        }
        out
    }

    /// First state that is non-finite or beyond its bound, as a [`Divergence`].
    pub(crate) fn check(&self, t: f64, x: &[f64], name: &str) -> Result<(), Divergence> {
        let len = self.plant_len + LAW_STATE_LEN * self.n;
        // NaN is not within any bound.
        let within = |i: usize| x[i].abs() <= self.bounds[i];
        match (0..len).find(|&i| !within(i)) {
            None => Ok(()),
            Some(i) => {
                let (ch, state, bound, basis) = self.state(i);
                Err(Divergence {
                    cause: if x[i].is_finite() {
                        Cause::Bound
                    } else {
                        Cause::NonFinite
                    },
                    time: t,
                    controller: name.to_string(),
                    channel: ch.map_or_else(String::new, |ch| self.scenario.plant.channel_name(ch)),
                    state,
                    value: x[i],
                    bound,
                    basis: basis.into(),
                })
            }
        }
    }
}

/// Work counters of one run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct RunStats {
    /// Accepted integration steps.
    pub steps: u64,
    /// Rejected step attempts (adaptive integration only).
    pub rejected: u64,
    /// Evaluations of the loop's derivative by the integrator (output samples
    /// not included).
    pub evaluations: u64,
    /// Output samples.
    pub samples: u64,
}

/// Runs controller `controller` of `scenario`, feeding every output sample to
/// `sink`. Stops with a [`Divergence`] as soon as a state is non-finite or
/// exceeds its bound (`scenario.divergence_bound`, or the scenario's scale:
/// [`crate::sim::scale`]), or an adaptive integrator reaches its work bound.
pub fn run<S: Sink>(
    scenario: &Scenario,
    controller: usize,
    sink: &mut S,
) -> Result<(), Divergence> {
    run_counted(scenario, controller, sink).map(|_| ())
}

/// [`run`], returning the work done.
pub fn run_counted<S: Sink>(
    scenario: &Scenario,
    controller: usize,
    sink: &mut S,
) -> Result<RunStats, Divergence> {
    let spec = &scenario.controllers[controller];
    let lp = Loop::new(scenario, spec);
    match scenario.mode {
        Mode::Continuous => continuous::run(scenario, &spec.channels, &lp, &spec.name, sink),
        Mode::Sampled { period, .. } => run_sampled(&lp, &spec.name, period, sink),
    }
}

/// The sampled mode: every `period` the controllers update on the measured
/// positions, their inputs are held, and RK4 integrates the plant alone in
/// between. Runs on the loop's state length `N` of the plant's layout
/// ([`crate::model::plant::PlantVisitor`]).
fn run_sampled<S: Sink>(
    lp: &Loop,
    name: &str,
    period: f64,
    sink: &mut S,
) -> Result<RunStats, Divergence> {
    lp.scenario.plant.with(Sampled {
        lp,
        name,
        period,
        sink,
    })
}

/// [`sampled`] for the scenario's plant layout.
struct Sampled<'a, S> {
    lp: &'a Loop<'a>,
    name: &'a str,
    period: f64,
    sink: &'a mut S,
}

impl<S: Sink> PlantVisitor for Sampled<'_, S> {
    type Output = Result<RunStats, Divergence>;
    fn visit<const C: usize, const N: usize, P: PlantKind>(self, p: &P) -> Self::Output {
        sampled::<S, N>(self.lp, p, self.name, self.period, self.sink)
    }
}

fn sampled<S: Sink, const N: usize>(
    lp: &Loop,
    plant: &impl PlantKind,
    name: &str,
    period: f64,
    sink: &mut S,
) -> Result<RunStats, Divergence> {
    let scenario = lp.scenario;
    let (n, p) = (lp.n, lp.plant_len);
    let mut x = [0.0; N];
    x[..n].copy_from_slice(&scenario.initial_position);
    x[n..2 * n].copy_from_slice(&scenario.initial_velocity);
    plant.initial_internal(&mut x[2 * n..p]);
    let dt = scenario.step;
    let steps = scenario.steps();
    let per_output = scenario.steps_per_output();
    let per_control = scenario.steps_per_control(period);
    let mut control = SampledControl::new(scenario, period);
    for step in 0..=steps {
        let t = step as f64 * dt;
        if step % per_control == 0 {
            control.update(lp, t, &mut x, name)?;
        }
        if step % per_output == 0 {
            control.held.acc = lp.plant_acc(t, &x, &control.held.u);
            let s = lp.samples(t, &x, &control.held);
            sink.sample(t, &s[..n]);
        }
        if step == steps {
            break;
        }
        let u = control.held.u;
        let mut f = |t: f64, x: &[f64; N], dx: &mut [f64; N]| {
            dx[..n].copy_from_slice(&x[n..2 * n]);
            lp.plant_derivative(t, x, &u, &mut dx[n..p]);
        };
        rk4_step(&mut f, t, dt, &mut x);
        lp.check((step + 1) as f64 * dt, &x, name)?;
    }
    Ok(RunStats {
        steps: steps as u64,
        rejected: 0,
        evaluations: 4 * steps as u64,
        samples: scenario.output_samples() as u64,
    })
}

/// What the sampled mode keeps between control instants: the measurement
/// noise, the input delay lines, the inputs last applied and the held
/// evaluation.
struct SampledControl<'a> {
    effects: &'a Effects,
    period: f64,
    noise: Gaussian,
    delay: [DelayLine; MAX_CHANNELS],
    /// The input the controller last applied (after limits), per channel.
    applied: [f64; MAX_CHANNELS],
    held: Evaluation,
    /// Whether the laws have taken their first measurement.
    started: bool,
}

impl<'a> SampledControl<'a> {
    fn new(scenario: &'a Scenario, period: f64) -> Self {
        let fx = &scenario.effects;
        SampledControl {
            effects: fx,
            period,
            noise: Gaussian::new(fx.noise_seed),
            delay: [DelayLine::new(fx.delay_samples); MAX_CHANNELS],
            applied: [0.0; MAX_CHANNELS],
            held: Evaluation {
                terms: [RecordedTerms::default(); MAX_CHANNELS],
                u: [0.0; MAX_CHANNELS],
                acc: [0.0; MAX_CHANNELS],
            },
            started: false,
        }
    }

    /// One control instant at `t`: each channel measures its position (with
    /// noise), steps its law and sends the limited input through its delay.
    fn update(&mut self, lp: &Loop, t: f64, x: &mut [f64], name: &str) -> Result<(), Divergence> {
        let (fx, period) = (self.effects, self.period);
        let mut y = [0.0; MAX_CHANNELS];
        for (ch, y) in y.iter_mut().enumerate().take(lp.n) {
            let n_k = if fx.noise_std > 0.0 {
                self.noise.sample()
            } else {
                0.0
            };
            *y = fx.measure(x[ch], n_k);
        }
        if !self.started {
            // The first measurement, with its noise and quantisation.
            lp.start_laws(t, &y, x);
            self.started = true;
        }
        for (ch, &y) in y.iter().enumerate().take(lp.n) {
            let r = lp.scenario.references[ch].reference(t);
            let range = lp.ctrl_range(ch);
            let last = self.applied[ch];
            let limit = |u| fx.limit(ch, u, last, period);
            let (ev, stepped) = lp.law(ch).step(&mut x[range], y, &r, limit, period);
            match stepped {
                Ok(()) => {
                    self.applied[ch] = ev.u;
                    self.held.terms[ch] = ev.terms;
                }
                // A refused step leaves the controller state as it was and
                // the last input is held; the divergence check names the
                // offending value if it persists.
                Err(_) => lp.check(t, x, name)?,
            }
            self.held.u[ch] = self.delay[ch].push(self.applied[ch]);
        }
        Ok(())
    }
}
