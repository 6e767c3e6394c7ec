//! The sampled-data loop around a firmware: the plant integrated on the host
//! in `f64` (RK4 at the scenario's step), the law on the other end of a
//! [`Link`], one exchange of frames per channel and sample.
//!
//! Every sample period `Ts`, for each channel: the measurement `y` (with the
//! scenario's noise and quantisation) and the reference go to the firmware in
//! `f32`; its answer's applied input (after the actuator's limits, on the
//! firmware) goes through the input delay and is held on the plant until the
//! next sample. A refused update holds the last input, as the host's own
//! sampled loop does.

use super::link::Link;
use super::session::{LinkFault, Session};
use super::spec::law_spec;
use crate::core::{EsoState, Reference};
use crate::model::controller::RecordedTerms;
use crate::model::effects::{DelayLine, Gaussian};
use crate::model::Quantity;
use crate::scenario::Scenario;
use crate::sim::runner::{Cause, ChannelSample, Divergence, Sink, MAX_CHANNELS, MAX_STATE};
use crate::sim::scale::Bounds;
use crate::solve::rk4::rk4_step;
use esosmc_link::{Output, Sample, Status, Terms};
use thiserror::Error;

/// Why a loop around the firmware failed (exit 1).
#[derive(Clone, Debug, PartialEq, Error)]
pub enum LoopError {
    /// The link failed at a sample.
    #[error(
        "controller '{controller}', sample {sample} (t = {time:.6} s), channel {channel}: {fault}"
    )]
    Link {
        /// The controller.
        controller: String,
        /// The sample's index (0 at t = 0).
        sample: usize,
        /// Its time (s).
        time: f64,
        /// The channel.
        channel: String,
        /// What happened.
        fault: LinkFault,
    },
    /// Configuring a channel failed.
    #[error("controller '{controller}', channel {channel}: configuring the firmware: {fault}")]
    Configure {
        /// The controller.
        controller: String,
        /// The channel.
        channel: String,
        /// What happened.
        fault: LinkFault,
    },
    /// The plant left its bound or became non-finite.
    #[error("{0}")]
    Diverged(Divergence),
}

/// The instructions of every update: `[output half, step half]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Counts {
    /// One entry per update the firmware made.
    pub halves: Vec<[u32; 2]>,
    /// The state and law bytes per channel the firmware reported.
    pub state_bytes: u16,
    /// The configuration bytes per channel.
    pub law_bytes: u16,
}

/// Runs controller `index` of `scenario` sampled at `period` on the firmware
/// behind `session`, feeding every output sample to `sink` and every update's
/// instructions to `counts`.
pub fn run<L: Link, S: Sink>(
    session: &mut Session<L>,
    scenario: &Scenario,
    index: usize,
    period: f64,
    sink: &mut S,
    counts: &mut Counts,
) -> Result<(), LoopError> {
    let spec = &scenario.controllers[index];
    let n = scenario.plant.channels();
    let name = &spec.name;
    for ch in 0..n {
        let law = law_spec(
            &spec.channels[ch],
            &spec.params[ch],
            &scenario.effects,
            ch,
            period,
        );
        let c = session
            .configure(ch as u8, law)
            .map_err(|fault| LoopError::Configure {
                controller: name.clone(),
                channel: scenario.plant.channel_name(ch),
                fault,
            })?;
        (counts.state_bytes, counts.law_bytes) = (c.state_bytes, c.law_bytes);
    }
    let mut plant = Plant::new(scenario, index);
    let (dt, steps) = (scenario.step, scenario.steps());
    let per_output = scenario.steps_per_output();
    let per_control = scenario.steps_per_control(period).max(1);
    let mut control = Control::new(scenario);
    for step in 0..=steps {
        let t = step as f64 * dt;
        if step % per_control == 0 {
            let at = Where {
                controller: name,
                sample: step / per_control,
                time: t,
            };
            control.update(session, &plant, &at, counts)?;
        }
        if step % per_output == 0 {
            let s = plant.samples(t, &control);
            sink.sample(t, &s[..n]);
        }
        if step == steps {
            break;
        }
        plant.step(t, dt, &control.u);
        plant.check((step + 1) as f64 * dt, name)?;
    }
    Ok(())
}

/// Where in the run an exchange happens.
struct Where<'a> {
    controller: &'a str,
    sample: usize,
    time: f64,
}

/// The host's side of the control: noise, delay lines, the inputs applied and
/// on the plant, the terms held.
struct Control<'a> {
    scenario: &'a Scenario,
    noise: Gaussian,
    delay: [DelayLine; MAX_CHANNELS],
    /// The input on the plant (after the delay), per channel.
    u: [f64; MAX_CHANNELS],
    terms: [RecordedTerms; MAX_CHANNELS],
}

impl<'a> Control<'a> {
    fn new(scenario: &'a Scenario) -> Self {
        let fx = &scenario.effects;
        Control {
            scenario,
            noise: Gaussian::new(fx.noise_seed),
            delay: [DelayLine::new(fx.delay_samples); MAX_CHANNELS],
            u: [0.0; MAX_CHANNELS],
            terms: [RecordedTerms::default(); MAX_CHANNELS],
        }
    }

    /// One sample: each channel's measurement to the firmware, its applied
    /// input back through the delay.
    fn update<L: Link>(
        &mut self,
        session: &mut Session<L>,
        plant: &Plant,
        at: &Where,
        counts: &mut Counts,
    ) -> Result<(), LoopError> {
        let (sc, fx) = (self.scenario, &self.scenario.effects);
        for ch in 0..sc.plant.channels() {
            let r = sc.references[ch].reference(at.time);
            let n_k = if fx.noise_std > 0.0 {
                self.noise.sample()
            } else {
                0.0
            };
            let y = fx.measure(plant.x[ch], n_k);
            let sample = Sample {
                channel: ch as u8,
                y: y as f32,
                r: Reference {
                    r: r.r as f32,
                    dr: r.dr as f32,
                    ddr: r.ddr as f32,
                },
            };
            let out: Output = session.sample(sample).map_err(|fault| LoopError::Link {
                controller: at.controller.to_string(),
                sample: at.sample,
                time: at.time,
                channel: sc.plant.channel_name(ch),
                fault,
            })?;
            counts.halves.push(out.instructions);
            if out.status == Status::Ok as u8 {
                self.terms[ch] = recorded(&out.terms);
            }
            self.u[ch] = self.delay[ch].push(f64::from(out.terms.applied));
        }
        Ok(())
    }
}

/// The host's record of the firmware's terms.
pub fn recorded(t: &Terms) -> RecordedTerms {
    let [s_hat, sigma, z, x1, x2, x3] = t.recorded.map(f64::from);
    RecordedTerms {
        u: f64::from(t.u),
        s_hat,
        sigma,
        z,
        xhat: EsoState { x1, x2, x3 },
    }
}

/// The plant's state `[positions | velocities]` and what checks it.
struct Plant<'a> {
    scenario: &'a Scenario,
    x: [f64; MAX_STATE],
    n: usize,
    /// Length of the plant's state `[q, q̇, z]` (`z` its internal states).
    len: usize,
    bounds: Bounds,
    b0: [f64; MAX_CHANNELS],
}

impl<'a> Plant<'a> {
    fn new(scenario: &'a Scenario, index: usize) -> Self {
        let n = scenario.plant.channels();
        let mut x = [0.0; MAX_STATE];
        x[..n].copy_from_slice(&scenario.initial_position);
        x[n..2 * n].copy_from_slice(&scenario.initial_velocity);
        let len = scenario.plant.state_len();
        scenario.plant.initial_internal(&mut x[2 * n..len]);
        let spec = &scenario.controllers[index];
        let mut b0 = [1.0; MAX_CHANNELS];
        for (b, law) in b0.iter_mut().zip(&spec.channels) {
            *b = law.b0();
        }
        Plant {
            scenario,
            x,
            n,
            len,
            bounds: Bounds::new(scenario, spec),
            b0,
        }
    }

    /// The plant's derivative `[q̈, ż]` at time `t`, state `x` and inputs
    /// `u` into `out` (length `n + k`).
    fn derivative(&self, t: f64, x: &[f64], u: &[f64; MAX_CHANNELS], out: &mut [f64]) {
        let n = self.n;
        let mut d = [0.0; MAX_CHANNELS];
        for (ch, dv) in d.iter_mut().enumerate().take(n) {
            *dv = self.scenario.disturbances[ch].value(t);
        }
        let plant = &self.scenario.plant;
        plant.derivative(t, &x[..self.len], &u[..n], &d[..n], out);
    }

    /// The accelerations at time `t`, state `x` and inputs `u`.
    fn acc(&self, t: f64, x: &[f64], u: &[f64; MAX_CHANNELS]) -> [f64; MAX_CHANNELS] {
        let mut out = [0.0; MAX_STATE];
        self.derivative(t, x, u, &mut out[..self.len - self.n]);
        let mut acc = [0.0; MAX_CHANNELS];
        acc[..self.n].copy_from_slice(&out[..self.n]);
        acc
    }

    /// One RK4 step of `dt` from `t` with the inputs `u` held.
    fn step(&mut self, t: f64, dt: f64, u: &[f64; MAX_CHANNELS]) {
        let (n, len) = (self.n, self.len);
        let mut f = |t: f64, x: &[f64; MAX_STATE], dx: &mut [f64; MAX_STATE]| {
            dx[..n].copy_from_slice(&x[n..2 * n]);
            self.derivative(t, x, u, &mut dx[n..len]);
        };
        let mut x = self.x;
        rk4_step(&mut f, t, dt, &mut x);
        self.x = x;
    }

    /// The output sample at `t`.
    fn samples(&self, t: f64, c: &Control) -> [ChannelSample; MAX_CHANNELS] {
        let n = self.n;
        let acc = self.acc(t, &self.x, &c.u);
        let mut out = [ChannelSample::default(); MAX_CHANNELS];
        for (ch, s) in out.iter_mut().enumerate().take(n) {
            let r = self.scenario.references[ch].value(t);
            *s = ChannelSample {
                r,
                y: self.x[ch],
                velocity: self.x[n + ch],
                e: self.x[ch] - r,
                terms: c.terms[ch],
                u: c.u[ch],
                x3: acc[ch] - self.b0[ch] * c.u[ch],
            };
        }
        out
    }

    /// The first position or velocity beyond its bound or not finite.
    fn check(&self, t: f64, controller: &str) -> Result<(), LoopError> {
        for i in 0..2 * self.n {
            let (ch, q, state) = if i < self.n {
                (i, Quantity::Position, "position")
            } else {
                (i - self.n, Quantity::Velocity, "velocity")
            };
            let (v, bound) = (self.x[i], self.bounds.of(ch, q));
            // NaN is within no bound.
            if v.abs() <= bound {
                continue;
            }
            return Err(LoopError::Diverged(Divergence {
                cause: if v.is_finite() {
                    Cause::Bound
                } else {
                    Cause::NonFinite
                },
                time: t,
                controller: controller.to_string(),
                channel: self.scenario.plant.channel_name(ch),
                state: state.to_string(),
                value: v,
                bound,
                basis: self.bounds.describe(ch, q).into(),
            }));
        }
        Ok(())
    }
}
