//! `esosmc pil`.

use super::common::{emit, input_error, output_error, run_error, stage, Failure};
use esosmc::pil::link::{Faulty, Injected, Link};
use esosmc::pil::qemu::{find_qemu, Qemu, Transport, DEFAULT_FIRMWARE, DEFAULT_MACHINE};
use esosmc::pil::report::{controller, text, PilReport};
use esosmc::pil::session::Session;
use esosmc::pil::ANSWER_TIMEOUT;
use esosmc::pil::{elf, host_f32, host_f64, run_one, ControllerRun, PilError, Setup};
use esosmc::scenario::{ObserverStart, Scenario};
use std::path::PathBuf;
use std::time::Instant;

// The command's doc comment, its help text, is on [`super::Command`].
#[derive(clap::Args)]
pub struct PilArgs {
    /// The scenario file (TOML).
    pub file: PathBuf,
    /// The QEMU machine (a Cortex-M4F STM32F4 board).
    #[arg(long, value_name = "NAME", default_value = DEFAULT_MACHINE)]
    pub machine: String,
    /// The firmware ELF (default: ESOSMC_FIRMWARE, else the release build
    /// in firmware/).
    #[arg(long, value_name = "ELF")]
    pub firmware: Option<PathBuf>,
    /// How the frames travel: `semihosting` (two FIFOs, a frame per system
    /// call) or `uart` (USART1, a byte per pass of QEMU's main loop:
    /// several times slower).
    #[arg(long, value_name = "HOW", default_value = "semihosting", value_parser = parse_transport)]
    pub link: Transport,
    /// Print the report as JSON instead of the text.
    #[arg(long)]
    pub json: bool,
    /// Write DIR/pil.json and DIR/pil.txt. DIR must be new, empty or an
    /// earlier esosmc output (it is then replaced as a whole).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// For the link's tests: inject one fault at sample N of the first
    /// controller's first channel (`corrupt:N`, `drop:N` or `stall:N`).
    #[arg(long, value_name = "FAULT:N", hide = true, value_parser = parse_injected)]
    pub inject: Option<Injected>,
}

/// `semihosting` or `uart`.
fn parse_transport(s: &str) -> Result<Transport, String> {
    Transport::from_name(s).ok_or_else(|| {
        let names: Vec<_> = Transport::ALL.iter().map(|t| t.as_str()).collect();
        format!("unknown link `{s}`: {}", names.join(" or "))
    })
}

/// `corrupt:N`, `drop:N` or `stall:N` as the fault at sample `N`, its
/// sequence number known once the channels are (see [`injected_at`]).
fn parse_injected(s: &str) -> Result<Injected, String> {
    let (kind, n) = s.split_once(':').ok_or("expected FAULT:N")?;
    let n: u16 = n.parse().map_err(|e| format!("N: {e}"))?;
    match kind {
        "corrupt" => Ok(Injected::Corrupt(n)),
        "drop" => Ok(Injected::Drop(n)),
        "stall" => Ok(Injected::Stall(n)),
        _ => Err(format!("unknown fault `{kind}`: corrupt, drop or stall")),
    }
}

/// The fault `f` at sample `N` as the fault at its frame's sequence number,
/// `n` channels (one configure frame each, then one frame per channel and
/// sample).
fn injected_at(f: Injected, n: usize) -> Injected {
    let seq = |k: u16| (n as u16).wrapping_add(k.wrapping_mul(n as u16));
    match f {
        Injected::Corrupt(k) => Injected::Corrupt(seq(k)),
        Injected::Drop(k) => Injected::Drop(seq(k)),
        Injected::Stall(k) => Injected::Stall(seq(k)),
    }
}

/// `esosmc pil FILE`: every controller of the scenario on the emulated
/// microcontroller, closed around the plant simulated here.
/// The link starts every law at zero (the firmware has no measured start), so
/// a controller with `observer_start = "measured"` is refused before any work
/// rather than run with a start other than the file's.
fn refuse_measured_start(scenario: &Scenario, file: &std::path::Path) -> Result<(), Failure> {
    match scenario
        .controllers
        .iter()
        .position(|c| c.observer_start == ObserverStart::Measured)
    {
        Some(i) => Err(input_error(format!(
            "{}: key `controller[{i}].observer_start`: `measured` is not supported by `esosmc \
             pil` (the firmware starts every law at zero); set it to \"zero\" for a \
             processor-in-the-loop run",
            file.display()
        ))),
        None => Ok(()),
    }
}

pub(crate) fn pil(args: PilArgs) -> Result<(), Failure> {
    let scenario = Scenario::from_file(&args.file).map_err(input_error)?;
    refuse_measured_start(&scenario, &args.file)?;
    let qemu = find_qemu().map_err(input_error)?;
    let firmware = args
        .firmware
        .or_else(|| std::env::var_os("ESOSMC_FIRMWARE").map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from(DEFAULT_FIRMWARE));
    if !firmware.is_file() {
        let e = esosmc::pil::qemu::StartError::NoFirmware(firmware);
        return Err(input_error(e));
    }
    let sizes = elf::sizes(&firmware).map_err(input_error)?;
    let staged = stage(args.out.as_deref())?;
    let setup = Setup::of(&scenario);
    let start = Instant::now();
    // One emulator per controller, all started before any work.
    let links = (0..scenario.controllers.len())
        .map(|_| Qemu::start(&qemu, &args.machine, &firmware, args.link))
        .collect::<Result<Vec<_>, _>>()
        .map_err(input_error)?;
    let inject = args.inject;
    let (scenario, setup) = (&scenario, &setup);
    // The emulators mostly wait for their answers: the controllers run on
    // theirs side by side, the host's two loops beside them; every run is
    // the same bits whichever finishes first.
    let (on_mcu, wall_s, f64_runs, f32_runs) = std::thread::scope(|scope| {
        let f64_runs = scope.spawn(move || host_f64(scenario, setup));
        let f32_runs = scope.spawn(move || host_f32(scenario, setup));
        let on_mcu: Vec<_> = links
            .into_iter()
            .enumerate()
            .map(|(i, link)| {
                // A fault is injected on the first controller's link.
                let fault = inject
                    .filter(|_| i == 0)
                    .map(|f| injected_at(f, scenario.plant.channels()));
                scope.spawn(move || match fault {
                    None => on_firmware(link, scenario, setup, i),
                    Some(fault) => on_firmware(Faulty { inner: link, fault }, scenario, setup, i),
                })
            })
            .collect();
        let on_mcu: Vec<_> = on_mcu.into_iter().map(joined).collect();
        let wall_s = start.elapsed().as_secs_f64();
        (on_mcu, wall_s, joined(f64_runs), joined(f32_runs))
    });
    // A failure of the host's loops is told first, as when they ran before
    // the emulator's; then the controllers' in their order.
    let f64_runs = f64_runs.map_err(run_error)?;
    let f32_runs = f32_runs.map_err(run_error)?;
    let (mcu, stacks): (Vec<_>, Vec<_>) = on_mcu
        .into_iter()
        .collect::<Result<Vec<_>, _>>()
        .map_err(run_error)?
        .into_iter()
        .unzip();
    let stack = stacks.into_iter().max().unwrap_or(0);
    let controllers = mcu
        .iter()
        .zip(&f32_runs)
        .zip(&f64_runs)
        .map(|((m, a), b)| controller(m, a, b))
        .collect();
    let report = PilReport {
        scenario: scenario.name.clone(),
        machine: args.machine,
        link: args.link.as_str(),
        firmware: firmware.display().to_string(),
        sample_period_s: setup.period,
        discretisation: setup.discretisation.as_str(),
        controllers,
        sizes,
        worst_stack_bytes: stack,
        wall_s,
    };
    let json = serde_json::to_string_pretty(&report).map_err(run_error)?;
    let table = text(&report);
    if let Some(dir) = staged {
        dir.write("pil.json", format!("{json}\n").as_bytes())
            .map_err(output_error)?;
        dir.write("pil.txt", table.as_bytes())
            .map_err(output_error)?;
        dir.commit().map_err(output_error)?;
    }
    emit(&if args.json {
        format!("{json}\n")
    } else {
        table
    })
}

/// The result of a thread of the run (its panic, a bug, as an error).
fn joined<T>(
    thread: std::thread::ScopedJoinHandle<'_, Result<T, PilError>>,
) -> Result<T, PilError> {
    thread.join().unwrap_or(Err(PilError::ThreadPanicked))
}

/// Controller `index` on the firmware behind `link`, and the firmware's
/// deepest stack.
fn on_firmware<L: Link>(
    link: L,
    scenario: &Scenario,
    setup: &Setup,
    index: usize,
) -> Result<(ControllerRun, u32), PilError> {
    let (mut session, hello) =
        Session::open(link, ANSWER_TIMEOUT).map_err(|e| PilError::Start(Box::new(e)))?;
    if hello.nops != 100 {
        return Err(PilError::Uncalibrated(hello.nops));
    }
    let run = run_one(&mut session, scenario, setup, index)
        .map_err(|e| PilError::Firmware(Box::new(e)))?;
    let stack = session
        .report()
        .map_err(|e| PilError::Start(Box::new(e)))?
        .stack_bytes;
    Ok((run, stack))
}
