//! What `esosmc pil` reports: per controller, the metrics, the deviations
//! from the host's `f32` and `f64` loops, the instructions per update with
//! their breakdown and the cycles estimated on a real STM32F4; for the
//! firmware, its flash, RAM, law code and deepest stack.

use super::closed_loop::Counts;
use super::elf::Sizes;
use super::{ControllerRun, Deviation};
use crate::analysis::metrics::ChannelMetrics;
use serde::Serialize;
use std::fmt::Write;

/// How instructions are counted, written beside every count.
pub const COUNTING: &str = "QEMU's -icount shift=0 (one instruction retired = 1 ns of \
    virtual time), read by the firmware from TIM2, which QEMU clocks at 1 GHz of virtual \
    time; the two clock reads' own cost is measured at boot and subtracted; checked at \
    boot: 100 nops count as 100";

/// The clock of the STM32F4 the estimate is for (Hz).
pub const STM32F4_HZ: f64 = 168e6;
/// Cycles per instruction assumed for the estimate.
pub const ASSUMED_CPI: f64 = 1.25;
/// The assumption behind [`ASSUMED_CPI`].
pub const CPI_ASSUMPTION: &str = "an estimate, not a measurement: 1.25 cycles per \
    instruction on a Cortex-M4F at 168 MHz, from single-cycle integer and FPU \
    add/multiply, 2-cycle loads and stores, 1-3-cycle taken branches and flash wait states \
    hidden by the ART accelerator (a VDIV.F32 alone takes 14)";

/// Statistics of a count over the updates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    /// The fewest.
    pub min: u32,
    /// The median.
    pub median: u32,
    /// The most.
    pub max: u32,
    /// The mean.
    pub mean: f64,
}

impl Spread {
    /// The spread of `values`.
    pub fn of(mut values: Vec<u32>) -> Spread {
        if values.is_empty() {
            return Spread::default();
        }
        values.sort_unstable();
        let sum: f64 = values.iter().map(|&v| f64::from(v)).sum();
        Spread {
            min: values[0],
            median: values[values.len() / 2],
            max: values[values.len() - 1],
            mean: sum / values.len() as f64,
        }
    }
}

/// The instructions of one controller's updates.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Instructions {
    /// The updates counted.
    pub updates: usize,
    /// One whole update: checks, output and step.
    pub update: Spread,
    /// The breakdown, first half: the checks of `y` and `r` and the output
    /// (observer innovation, surface, reaching law, `u`).
    pub checks_and_output: Spread,
    /// The breakdown, second half: the actuator limit and the step (the
    /// observer's and the integral's, with their finiteness checks).
    pub limit_and_step: Spread,
    /// How they were counted.
    pub counting: &'static str,
    /// The cycles of the worst update on a real STM32F4, estimated.
    pub estimated_cycles: f64,
    /// The same in microseconds at 168 MHz.
    pub estimated_us: f64,
    /// The estimate's assumption.
    pub estimate: &'static str,
}

impl Instructions {
    /// The statistics of `counts`.
    pub fn of(counts: &Counts) -> Instructions {
        let first: Vec<u32> = counts.halves.iter().map(|h| h[0]).collect();
        let second: Vec<u32> = counts.halves.iter().map(|h| h[1]).collect();
        let whole: Vec<u32> = counts.halves.iter().map(|h| h[0] + h[1]).collect();
        let update = Spread::of(whole);
        let cycles = f64::from(update.max) * ASSUMED_CPI;
        Instructions {
            updates: counts.halves.len(),
            update,
            checks_and_output: Spread::of(first),
            limit_and_step: Spread::of(second),
            counting: COUNTING,
            estimated_cycles: cycles,
            estimated_us: cycles / STM32F4_HZ * 1e6,
            estimate: CPI_ASSUMPTION,
        }
    }
}

/// One controller of the report.
#[derive(Clone, Debug, Serialize)]
pub struct ControllerReport {
    /// Its name.
    pub name: String,
    /// Its kind.
    pub kind: &'static str,
    /// Its metrics per channel, on the firmware.
    pub metrics: Vec<ChannelMetrics>,
    /// The largest deviation from the host's `f32` loop (the same code on the
    /// host's processor): expected none.
    pub deviation_from_host_f32: Deviation,
    /// The largest deviation from the host's `f64` sampled loop.
    pub deviation_from_host_f64: Deviation,
    /// Its instructions per update.
    pub instructions: Instructions,
    /// The bytes of one channel's state on the firmware.
    pub state_bytes_per_channel: u16,
    /// The bytes of one channel's law configuration on the firmware.
    pub law_bytes_per_channel: u16,
}

/// The whole report.
#[derive(Clone, Debug, Serialize)]
pub struct PilReport {
    /// The scenario's name.
    pub scenario: String,
    /// The QEMU machine.
    pub machine: String,
    /// How the frames travelled (`semihosting` or `uart`).
    pub link: &'static str,
    /// The firmware file.
    pub firmware: String,
    /// The sample period (s).
    pub sample_period_s: f64,
    /// The observers' discretisation.
    pub discretisation: &'static str,
    /// Per controller.
    pub controllers: Vec<ControllerReport>,
    /// The firmware's sizes.
    pub sizes: Sizes,
    /// The deepest stack over the run (bytes, from the painted stack).
    pub worst_stack_bytes: u32,
    /// Wall time of the run on the emulator (s).
    pub wall_s: f64,
}

/// One controller's report from its runs on the firmware, on the host in
/// `f32` and the host's `f64` recording.
pub fn controller(
    mcu: &ControllerRun,
    f32_run: &ControllerRun,
    f64_rec: &crate::sim::record::Recording,
) -> ControllerReport {
    ControllerReport {
        name: mcu.name.clone(),
        kind: mcu.kind,
        metrics: mcu.metrics.clone(),
        deviation_from_host_f32: super::deviation(&mcu.recording, &f32_run.recording),
        deviation_from_host_f64: super::deviation(&mcu.recording, f64_rec),
        instructions: Instructions::of(&mcu.counts),
        state_bytes_per_channel: mcu.counts.state_bytes,
        law_bytes_per_channel: mcu.counts.law_bytes,
    }
}

/// The report as a text table.
pub fn text(r: &PilReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} on {} (Cortex-M4F, f32, link: {}), Ts = {} s, {}; plant on the host in f64",
        r.scenario, r.machine, r.link, r.sample_period_s, r.discretisation
    );
    for c in &r.controllers {
        let _ = writeln!(s, "\n{} ({})", c.name, c.kind);
        for m in &c.metrics {
            let [mean, rms, max] = m.tracking.errors();
            let unit = m.tracking.unit.display();
            let _ = writeln!(
                s,
                "  {}: mean |e| {mean:.6} {unit}, RMS e {rms:.6} {unit}, max |e| {max:.6} {unit}",
                m.tracking.channel
            );
        }
        let (d32, d64) = (&c.deviation_from_host_f32, &c.deviation_from_host_f64);
        let same = if d32.identical {
            "bit-identical"
        } else {
            "NOT identical"
        };
        let _ = writeln!(
            s,
            "  vs host f32 loop: {same}, max |Δy| {:.3e}, max |Δu| {:.3e}",
            d32.max_position, d32.max_input
        );
        let _ = writeln!(
            s,
            "  vs host f64 loop: max |Δy| {:.3e}, max |Δu| {:.3e}",
            d64.max_position, d64.max_input
        );
        let i = &c.instructions;
        let _ = writeln!(
            s,
            "  instructions per update: median {}, max {} (checks + output {}, limit + step {} at \
             the median; {} updates)",
            i.update.median,
            i.update.max,
            i.checks_and_output.median,
            i.limit_and_step.median,
            i.updates
        );
        let _ = writeln!(
            s,
            "  estimated on a 168 MHz STM32F4: ~{:.0} cycles, ~{:.2} µs per worst update \
             (ESTIMATE: {} cycles per instruction assumed)",
            i.estimated_cycles, i.estimated_us, ASSUMED_CPI
        );
        let _ = writeln!(
            s,
            "  state {} B and law {} B per channel",
            c.state_bytes_per_channel, c.law_bytes_per_channel
        );
    }
    let z = &r.sizes;
    let _ = writeln!(
        s,
        "\nfirmware: flash {} B, static RAM {} B, worst stack {} B; law update code {} B:",
        z.flash_bytes, z.ram_static_bytes, r.worst_stack_bytes, z.law_update_code_bytes
    );
    for (name, size) in &z.law_update_functions {
        let _ = writeln!(s, "  {name}: {size} B");
    }
    let _ = writeln!(
        s,
        "law construction code {} B; wall time {:.2} s",
        z.law_build_code_bytes, r.wall_s
    );
    let _ = writeln!(s, "instructions counted with {COUNTING}");
    s
}
