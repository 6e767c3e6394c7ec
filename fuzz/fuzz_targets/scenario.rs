//! Scenario parsing and, for short scenarios, simulation: nothing may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "../src/check.rs"]
mod check;

fuzz_target!(|data: &[u8]| check::scenario(data));
