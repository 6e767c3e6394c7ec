//! The processor-in-the-loop firmware: the core's discrete laws in `f32` on
//! an STM32F405 (Cortex-M4F with its FPU), as QEMU's `netduinoplus2` machine
//! emulates it.
//!
//! It speaks the link of `esosmc-link`: a `Hello` frame once it can
//! receive, then for every frame of the host the answer of
//! [`esosmc_link::Responder`]. The bytes go one of two ways ([`Port`]):
//! through ARM semihosting, a whole read or frame per call on two FIFOs the
//! host made in QEMU's working directory (`to-firmware`, `from-firmware`),
//! when the first of them opens; else over USART1, a byte at a time. QEMU
//! must run with semihosting enabled (`-semihosting-config
//! enable=on,target=native`): without it the `bkpt 0xAB` of the first call
//! is a fault. Instructions are counted with TIM2, which
//! QEMU clocks at 1 GHz of virtual time: under `-icount shift=0` (one
//! instruction, one nanosecond) a count of TIM2 is one instruction. The
//! stack is painted at boot and its deepest use reported on a ping. A
//! panic writes its message on the port in use and halts. There is no
//! allocator.
#![no_std]
#![no_main]

use core::fmt::Write;
use core::ptr::{read_volatile, write_volatile};
use core::sync::atomic::{AtomicU32, Ordering};
use cortex_m_rt::entry;
use esosmc_link::{Probe, Responder};

/// USART1 (the machine's first serial port).
const USART1: usize = 0x4001_1000;
const USART_SR: usize = USART1;
const USART_DR: usize = USART1 + 0x04;
const USART_CR1: usize = USART1 + 0x0C;
const SR_RXNE: u32 = 1 << 5;
const SR_TXE: u32 = 1 << 7;
/// CR1: UE (enable), RXNEIE (interrupt on a byte received), TE (transmit),
/// RE (receive).
const CR1_UE_RXNEIE_TE_RE: u32 = (1 << 13) | (1 << 5) | (1 << 3) | (1 << 2);
/// USART1's interrupt, 37: bit 5 of the NVIC's second enable and clear-pending
/// registers.
const NVIC_ISER1: usize = 0xE000_E104;
const NVIC_ICPR1: usize = 0xE000_E284;
const USART1_IRQ_BIT: u32 = 1 << 5;

/// TIM2, a 32-bit timer.
const TIM2: usize = 0x4000_0000;
const TIM_CR1: usize = TIM2;
const TIM_CNT: usize = TIM2 + 0x24;
const TIM_PSC: usize = TIM2 + 0x28;
const TIM_ARR: usize = TIM2 + 0x2C;

/// The word painted over the free stack at boot.
const PAINT: u32 = 0xC0FF_EE11;

extern "C" {
    /// The top of the stack (cortex-m-rt).
    static _stack_start: u32;
    /// The end of the static RAM, where the free stack ends (cortex-m-rt).
    static __sheap: u32;
}

fn reg_read(addr: usize) -> u32 {
    // SAFETY: `addr` is one of the memory-mapped registers above.
    unsafe { read_volatile(addr as *const u32) }
}

fn reg_write(addr: usize, v: u32) {
    // SAFETY: `addr` is one of the memory-mapped registers above.
    unsafe { write_volatile(addr as *mut u32, v) }
}

/// The serial port: blocking byte reads and writes.
///
/// A read sleeps (`wfi`) until a byte arrives: interrupts stay masked
/// (PRIMASK), so USART1's interrupt is never taken, but as it becomes
/// pending it wakes the core. Sleeping, not polling, leaves the emulator's
/// thread free to deliver the next byte at once.
struct Uart;

impl Uart {
    fn enable() -> Self {
        cortex_m::interrupt::disable();
        reg_write(USART_CR1, CR1_UE_RXNEIE_TE_RE);
        reg_write(NVIC_ISER1, USART1_IRQ_BIT);
        Uart
    }

    fn read(&self) -> u8 {
        loop {
            if reg_read(USART_SR) & SR_RXNE != 0 {
                let b = reg_read(USART_DR) as u8;
                reg_write(NVIC_ICPR1, USART1_IRQ_BIT);
                return b;
            }
            cortex_m::asm::wfi();
        }
    }

    fn write(&self, bytes: &[u8]) {
        for &b in bytes {
            while reg_read(USART_SR) & SR_TXE == 0 {}
            reg_write(USART_DR, u32::from(b));
        }
    }
}

/// ARM semihosting (`bkpt 0xAB` on M-profile): the host's files, through
/// QEMU.
mod semihosting {
    const SYS_OPEN: u32 = 0x01;
    const SYS_WRITE: u32 = 0x05;
    const SYS_READ: u32 = 0x06;
    const SYS_EXIT: u32 = 0x18;
    /// `ADP_Stopped_ApplicationExit`: SYS_EXIT's reason for a normal end.
    const APPLICATION_EXIT: u32 = 0x2_0026;
    /// SYS_OPEN's mode `"rb"`.
    pub const READ: u32 = 1;
    /// SYS_OPEN's mode `"wb"`.
    pub const WRITE: u32 = 5;

    /// Semihosting call `op` with the parameter block (or value) `arg`.
    fn call(op: u32, arg: usize) -> i32 {
        let r: u32;
        // SAFETY: the semihosting trap; QEMU reads and writes only the
        // parameter block and the buffers it names, all live here.
        unsafe {
            core::arch::asm!("bkpt 0xAB", inout("r0") op => r, in("r1") arg, options(nostack));
        }
        r as i32
    }

    /// Opens the host's file `path` (NUL-terminated) in `mode`: its handle,
    /// or `None` if the host refused.
    pub fn open(path: &[u8], mode: u32) -> Option<u32> {
        let block = [path.as_ptr() as u32, mode, path.len() as u32 - 1];
        let h = call(SYS_OPEN, block.as_ptr() as usize);
        (h >= 0).then_some(h as u32)
    }

    /// Reads what is there (waiting for at least a byte) into `buf`: the
    /// bytes read, 0 at the file's end.
    pub fn read(handle: u32, buf: &mut [u8]) -> usize {
        let block = [handle, buf.as_mut_ptr() as u32, buf.len() as u32];
        let not_read = call(SYS_READ, block.as_ptr() as usize);
        buf.len().saturating_sub(not_read.max(0) as usize)
    }

    /// Writes all of `bytes` (a write the host cut short is resumed; a
    /// refused one gives up).
    pub fn write(handle: u32, mut bytes: &[u8]) {
        while !bytes.is_empty() {
            let block = [handle, bytes.as_ptr() as u32, bytes.len() as u32];
            let not_written = call(SYS_WRITE, block.as_ptr() as usize);
            let written = bytes.len().saturating_sub(not_written.max(0) as usize);
            if not_written < 0 || written == 0 {
                return;
            }
            bytes = &bytes[written..];
        }
    }

    /// Ends the emulation.
    pub fn exit() -> ! {
        call(SYS_EXIT, APPLICATION_EXIT as usize);
        loop {
            cortex_m::asm::wfi();
        }
    }
}

/// The host's FIFO to the firmware, in QEMU's working directory.
const TO_FIRMWARE: &[u8] = b"to-firmware\0";
/// The firmware's FIFO to the host.
const FROM_FIRMWARE: &[u8] = b"from-firmware\0";

/// The handle the firmware writes to through semihosting, plus one (0: the
/// UART), for the panic handler.
static SEMIHOSTING_OUT: AtomicU32 = AtomicU32::new(0);

/// The way the bytes go.
enum Port {
    /// USART1, a byte at a time.
    Uart(Uart),
    /// Two host FIFOs through semihosting, a whole read or frame per call.
    Semihosting {
        /// The host's frames.
        input: u32,
        /// The firmware's.
        output: u32,
    },
}

impl Port {
    /// Semihosting if the host made its FIFOs, else the UART.
    fn open() -> Port {
        let Some(input) = semihosting::open(TO_FIRMWARE, semihosting::READ) else {
            return Port::Uart(Uart::enable());
        };
        let Some(output) = semihosting::open(FROM_FIRMWARE, semihosting::WRITE) else {
            panic!("the host's {FROM_FIRMWARE:?} FIFO would not open");
        };
        SEMIHOSTING_OUT.store(output + 1, Ordering::Relaxed);
        Port::Semihosting { input, output }
    }

    /// The next bytes received into `buf` (at least one): how many. At the
    /// end of the host's FIFO (the host is gone), the emulation ends.
    fn read(&self, buf: &mut [u8]) -> usize {
        match self {
            Port::Uart(uart) => {
                buf[0] = uart.read();
                1
            }
            Port::Semihosting { input, .. } => match semihosting::read(*input, buf) {
                0 => semihosting::exit(),
                n => n,
            },
        }
    }

    fn write(&self, bytes: &[u8]) {
        match self {
            Port::Uart(uart) => uart.write(bytes),
            Port::Semihosting { output, .. } => semihosting::write(*output, bytes),
        }
    }
}

/// The firmware's measurements of itself: TIM2 and the painted stack.
struct Hardware;

impl Probe for Hardware {
    #[inline(always)]
    fn instructions(&self) -> u32 {
        reg_read(TIM_CNT)
    }

    fn stack_bytes(&self) -> u32 {
        let (bottom, top) = stack_bounds();
        let mut p = bottom;
        // SAFETY: `bottom..top` is RAM between the statics and the stack top.
        while p < top && unsafe { read_volatile(p) } == PAINT {
            p = p.wrapping_add(1);
        }
        (top as usize - p as usize) as u32
    }
}

/// The free stack: from the end of the statics to the top of the stack.
fn stack_bounds() -> (*mut u32, *mut u32) {
    // Only the addresses of the linker's symbols are taken.
    (
        core::ptr::addr_of!(__sheap) as *mut u32,
        core::ptr::addr_of!(_stack_start) as *mut u32,
    )
}

/// Paints the free stack below the current frame (leaving 256 bytes).
fn paint_stack() {
    let (bottom, _) = stack_bounds();
    let here = cortex_m::register::msp::read() as usize - 256;
    let mut p = bottom;
    while (p as usize) < here {
        // SAFETY: below the live stack and above the statics: unused RAM.
        unsafe { write_volatile(p, PAINT) };
        p = p.wrapping_add(1);
    }
}

/// Runs TIM2 free at its full rate.
fn start_counter() {
    reg_write(TIM_PSC, 0);
    reg_write(TIM_ARR, u32::MAX);
    reg_write(TIM_CR1, 1);
}

/// The instructions counted for 100 `nop`s, the clock's own cost removed: the
/// host checks it is 100 (QEMU started with `-icount shift=0`).
#[inline(never)]
fn calibrate() -> u32 {
    let a = reg_read(TIM_CNT);
    let b = reg_read(TIM_CNT);
    macro_rules! nop10 {
        () => {
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
        };
    }
    let c = reg_read(TIM_CNT);
    nop10!();
    nop10!();
    nop10!();
    nop10!();
    nop10!();
    nop10!();
    nop10!();
    nop10!();
    nop10!();
    nop10!();
    let d = reg_read(TIM_CNT);
    d.wrapping_sub(c).wrapping_sub(b.wrapping_sub(a))
}

#[entry]
fn main() -> ! {
    paint_stack();
    start_counter();
    let nops = calibrate();
    let port = Port::open();
    let mut responder = Responder::new(Hardware);
    let responder_hello = responder.hello(nops.min(0xFFFF) as u16);
    port.write(responder_hello.as_bytes());
    let mut received = [0u8; 256];
    loop {
        let n = port.read(&mut received);
        for &b in &received[..n] {
            if let Some(a) = responder.push(b) {
                port.write(a.as_bytes());
            }
        }
    }
}

/// The panic handler's text sink: the semihosting FIFO if open, else the
/// UART.
struct PanicSink;

impl Write for PanicSink {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        match SEMIHOSTING_OUT.load(Ordering::Relaxed) {
            0 => Uart::enable().write(s.as_bytes()),
            h => semihosting::write(h - 1, s.as_bytes()),
        }
        Ok(())
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    let _ = write!(PanicSink, "\npanic: {info}\n");
    loop {
        cortex_m::asm::wfi();
    }
}
