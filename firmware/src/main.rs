//! The processor-in-the-loop firmware: the core's discrete laws in `f32` on
//! an STM32F405 (Cortex-M4F with its FPU), as QEMU's `netduinoplus2` machine
//! emulates it.
//!
//! It speaks the link of `esosmc-link` over USART1: a `Hello` frame once
//! the UART receives, then for every frame of the host the answer of
//! [`esosmc_link::Responder`]. Instructions are counted with TIM2, which
//! QEMU clocks at 1 GHz of virtual time: under `-icount shift=0` (one
//! instruction, one nanosecond) a count of TIM2 is one instruction. The
//! stack is painted at boot and its deepest use reported on a ping. A
//! panic writes its message over the UART and halts. There is no allocator.
#![no_std]
#![no_main]

use core::fmt::Write;
use core::ptr::{read_volatile, write_volatile};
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

impl Write for Uart {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        Uart::write(self, s.as_bytes());
        Ok(())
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
    let uart = Uart::enable();
    let mut responder = Responder::new(Hardware);
    let responder_hello = responder.hello(nops.min(0xFFFF) as u16);
    uart.write(responder_hello.as_bytes());
    loop {
        if let Some(a) = responder.push(uart.read()) {
            uart.write(a.as_bytes());
        }
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    let mut uart = Uart::enable();
    let _ = write!(uart, "\npanic: {info}\n");
    loop {
        cortex_m::asm::wfi();
    }
}
