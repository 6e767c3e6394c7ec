//! Processor in the loop (`esosmc pil`): the core's `f32` laws running as
//! firmware on an emulated Cortex-M4F (QEMU), in closed loop with the
//! scenario's plant integrated here in `f64`, compared with the host's own
//! `f32` loop (the same firmware code, [`link::InProcess`]) and with the
//! host's `f64` sampled loop ([`crate::sim::runner`]).
//!
//! * [`spec`]: a channel's law as the link carries it, in `f32`;
//! * [`link`], [`qemu`]: the byte links (in-process, the emulator over
//!   semihosting FIFOs ([`fifo`]) or its UART, faults injected);
//! * [`session`]: the protocol's questions and what a missing or bad answer
//!   means;
//! * [`closed_loop`]: the sampled-data loop around a link;
//! * [`elf`]: the firmware's flash, RAM and law code sizes;
//! * [`report`]: per controller, the metrics, the deviations, the
//!   instructions per update and the cycle estimate.

pub mod closed_loop;
pub mod elf;
#[cfg(target_os = "linux")]
pub mod fifo;
pub mod link;
pub mod qemu;
pub mod report;
pub mod session;
pub mod spec;

use crate::analysis::metrics::ChannelMetrics;
use crate::model::controller::Discretisation;
use crate::scenario::{Mode, Scenario};
use crate::sim::record::{MetricsSink, Recording};
use crate::sim::runner::Divergence;
use crate::sim::simulate::channel_names;
use closed_loop::{Counts, LoopError};
use esosmc_core::ConfigError;
use link::{InProcess, Link};
use session::{LinkFault, Session};
use std::time::Duration;
use thiserror::Error;

/// How long the host waits for each answer of the firmware.
pub const ANSWER_TIMEOUT: Duration = Duration::from_secs(2);

/// Why a processor-in-the-loop run failed (exit 1).
#[derive(Debug, Error)]
pub enum PilError {
    /// The firmware never said hello.
    #[error("starting the firmware: {0}")]
    Start(Box<LinkFault>),
    /// The loop around the firmware failed.
    #[error("on the firmware: {0}")]
    Firmware(Box<LoopError>),
    /// The host's own `f32` loop failed.
    #[error("in the host's f32 loop: {0}")]
    HostF32(Box<LoopError>),
    /// The host's `f64` loop failed.
    #[error("in the host's f64 loop: {0}")]
    HostF64(Box<Divergence>),
    /// A thread of the run panicked (a bug).
    #[error("a thread of the run panicked")]
    ThreadPanicked,
    /// The laws could not be discretised for the sample period.
    #[error("discretising the laws for Ts = {period} s: {error}")]
    Discretise {
        /// The period.
        period: f64,
        /// Why.
        error: ConfigError,
    },
    /// The firmware's instruction counter does not count instructions.
    #[error(
        "the firmware counted 100 nops as {0} instructions: its counter is not \
         QEMU's instruction count (is the machine a STM32F4 with TIM2 at 1 GHz, \
         run with -icount shift=0?)"
    )]
    Uncalibrated(u16),
}

/// How the scenario is sampled: its own period and discretisation in sampled
/// mode, else its output step with forward Euler.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup {
    /// The sample period `Ts` (s).
    pub period: f64,
    /// How the observers are stepped.
    pub discretisation: Discretisation,
}

impl Setup {
    /// The setup of `scenario`.
    pub fn of(scenario: &Scenario) -> Setup {
        match scenario.mode {
            Mode::Sampled {
                period,
                discretisation,
            } => Setup {
                period,
                discretisation,
            },
            Mode::Continuous => Setup {
                period: scenario.output_step,
                discretisation: Discretisation::ForwardEuler,
            },
        }
    }

    /// `scenario` in sampled mode with this setup, its laws discretised: the
    /// host's `f64` loop.
    pub fn sampled(&self, scenario: &Scenario) -> Result<Scenario, PilError> {
        let mut s = scenario.clone();
        s.mode = Mode::Sampled {
            period: self.period,
            discretisation: self.discretisation,
        };
        for c in s.controllers.iter_mut() {
            for law in c.channels.iter_mut() {
                *law = law
                    .discretised(self.discretisation, self.period)
                    .map_err(|error| PilError::Discretise {
                        period: self.period,
                        error,
                    })?;
            }
        }
        Ok(s)
    }
}

/// One controller's run around a link.
#[derive(Clone, Debug)]
pub struct ControllerRun {
    /// Its name.
    pub name: String,
    /// Its kind.
    pub kind: &'static str,
    /// Its metrics per channel.
    pub metrics: Vec<ChannelMetrics>,
    /// Its samples.
    pub recording: Recording,
    /// The instructions of its updates.
    pub counts: Counts,
}

/// Every controller of `scenario` (sampled-data, laws from `setup`'s
/// scenario) on the firmware behind `session`, one after the other.
pub fn run_all<L: Link>(
    session: &mut Session<L>,
    scenario: &Scenario,
    setup: &Setup,
) -> Result<Vec<ControllerRun>, LoopError> {
    (0..scenario.controllers.len())
        .map(|i| run_one(session, scenario, setup, i))
        .collect()
}

/// Controller `index` of `scenario` (sampled-data, laws from `setup`'s
/// scenario) on the firmware behind `session`.
pub fn run_one<L: Link>(
    session: &mut Session<L>,
    scenario: &Scenario,
    setup: &Setup,
    index: usize,
) -> Result<ControllerRun, LoopError> {
    let names = channel_names(scenario);
    let spec = &scenario.controllers[index];
    let mut sink = (
        MetricsSink::new(scenario, index),
        Recording::with_capacity(names.len(), scenario.output_samples()),
    );
    let mut counts = Counts::default();
    closed_loop::run(
        session,
        scenario,
        index,
        setup.period,
        &mut sink,
        &mut counts,
    )?;
    Ok(ControllerRun {
        name: spec.name.clone(),
        kind: spec.kind.as_str(),
        metrics: sink.0.finish(&names),
        recording: sink.1,
        counts,
    })
}

/// The host's `f32` loop: the firmware's code run in this process.
pub fn host_f32(scenario: &Scenario, setup: &Setup) -> Result<Vec<ControllerRun>, PilError> {
    let (mut session, _) = Session::open(InProcess::new(), ANSWER_TIMEOUT)
        .map_err(|e| PilError::Start(Box::new(e)))?;
    run_all(&mut session, scenario, setup).map_err(|e| PilError::HostF32(Box::new(e)))
}

/// The host's `f64` sampled loop, one recording per controller.
pub fn host_f64(scenario: &Scenario, setup: &Setup) -> Result<Vec<Recording>, PilError> {
    let sampled = setup.sampled(scenario)?;
    let n = sampled.plant.channels();
    (0..sampled.controllers.len())
        .map(|i| {
            let mut rec = Recording::with_capacity(n, sampled.output_samples());
            crate::sim::runner::run(&sampled, i, &mut rec)
                .map_err(|e| PilError::HostF64(Box::new(e)))?;
            Ok(rec)
        })
        .collect()
}

/// The largest difference of two runs' samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Deviation {
    /// The largest `|y_a - y_b|` over samples and channels (position units).
    pub max_position: f64,
    /// The largest `|u_a - u_b|` of the applied inputs.
    pub max_input: f64,
    /// True when positions, inputs and every recorded term are the same bits.
    pub identical: bool,
}

/// The deviation of run `a` from run `b`.
pub fn deviation(a: &Recording, b: &Recording) -> Deviation {
    let mut d = Deviation {
        identical: a.times.len() == b.times.len(),
        ..Deviation::default()
    };
    for (ca, cb) in a.channels.iter().zip(&b.channels) {
        for (sa, sb) in ca.iter().zip(cb) {
            d.max_position = d.max_position.max((sa.y - sb.y).abs());
            d.max_input = d.max_input.max((sa.u - sb.u).abs());
            d.identical &= same_bits(sa, sb);
        }
    }
    d
}

/// Every field of two samples the same bits.
fn same_bits(a: &crate::sim::runner::ChannelSample, b: &crate::sim::runner::ChannelSample) -> bool {
    let bits = |s: &crate::sim::runner::ChannelSample| {
        let t = &s.terms;
        [
            s.y, s.velocity, s.u, t.u, t.s_hat, t.sigma, t.z, t.xhat.x1, t.xhat.x2, t.xhat.x3,
        ]
        .map(f64::to_bits)
    };
    bits(a) == bits(b)
}
