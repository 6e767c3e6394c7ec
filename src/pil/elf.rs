//! The firmware's sizes, read from its ELF file (no tool needed): flash and
//! static RAM from the allocated sections, and the law's own code from the
//! sizes of its functions in the symbol table.

use object::{Object, ObjectSection, ObjectSymbol, SectionFlags, SymbolKind};
use serde::Serialize;
use std::path::Path;
use thiserror::Error;

/// Why the sizes could not be read.
#[derive(Debug, Error)]
pub enum ElfError {
    /// The file could not be read.
    #[error("{path}: {error}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        error: String,
    },
}

/// The mangled-name fragment of the law's update functions (the link's
/// `step_sliding_mode`, `step_pid`, `step_adrc`, into which the core's update
/// is inlined).
const UPDATE_MODULE: &str = "esosmc_link3law";
/// The mangled-name fragments of the core's update, should a part of it stay
/// out of line.
const CORE_UPDATE: [&str; 5] = [
    "6output",
    "7advance",
    "10derivative",
    "6update",
    "11advance_zoh",
];
/// The core's own functions.
const CORE: &str = "11esosmc_core";

/// What a function is to the law: part of one update, part of building it,
/// or neither.
fn role(name: &str) -> Option<bool> {
    if name.contains(UPDATE_MODULE) && name.contains("step") {
        Some(true)
    } else if name.contains(CORE) {
        Some(CORE_UPDATE.iter().any(|f| name.contains(f)))
    } else if name.contains("esosmc_link3law7LawSpec5build") {
        Some(false)
    } else {
        None
    }
}

/// The firmware's memory, in bytes.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Sizes {
    /// Flash: code, constants, vector table and the initial values of data.
    pub flash_bytes: u64,
    /// Static RAM: data, bss and uninitialised sections (the stack not
    /// included).
    pub ram_static_bytes: u64,
    /// The code of one update of a law (every law, both discretisations).
    pub law_update_code_bytes: u64,
    /// The code that builds a law from its parameters (once, at configuration).
    pub law_build_code_bytes: u64,
    /// The functions counted in `law_update_code_bytes`, with their sizes.
    pub law_update_functions: Vec<(String, u64)>,
}

/// The sizes of the firmware ELF at `path`.
pub fn sizes(path: &Path) -> Result<Sizes, ElfError> {
    let err = |e: &dyn std::fmt::Display| ElfError::Read {
        path: path.display().to_string(),
        error: e.to_string(),
    };
    let data = std::fs::read(path).map_err(|e| err(&e))?;
    let file = object::File::parse(&*data).map_err(|e| err(&e))?;
    let mut s = Sizes::default();
    for section in file.sections() {
        let SectionFlags::Elf { sh_flags } = section.flags() else {
            continue;
        };
        // SHF_ALLOC: the section occupies memory on the target.
        if sh_flags & u64::from(object::elf::SHF_ALLOC) == 0 {
            continue;
        }
        let name = section.name().unwrap_or("");
        let in_ram = section.address() >= 0x2000_0000;
        let initialised = section.kind() != object::SectionKind::UninitializedData
            && !name.starts_with(".uninit");
        if in_ram {
            s.ram_static_bytes += section.size();
        }
        // Initialised RAM sections keep their initial values in flash.
        if !in_ram || (initialised && name.starts_with(".data")) {
            s.flash_bytes += section.size();
        }
    }
    for sym in file.symbols() {
        if sym.kind() != SymbolKind::Text {
            continue;
        }
        let name = sym.name().unwrap_or("");
        match role(name) {
            Some(true) => {
                s.law_update_code_bytes += sym.size();
                s.law_update_functions.push((demangled(name), sym.size()));
            }
            Some(false) => s.law_build_code_bytes += sym.size(),
            None => {}
        }
    }
    s.law_update_functions.sort();
    Ok(s)
}

/// A legacy-mangled Rust path (`_ZN4core3fmt5write17h…E`) as `core::fmt::write`.
fn demangled(name: &str) -> String {
    let Some(mut rest) = name.strip_prefix("_ZN") else {
        return name.to_string();
    };
    let mut parts = Vec::new();
    while let Some(digits) = rest.find(|c: char| !c.is_ascii_digit()).filter(|&i| i > 0) {
        let Ok(len) = rest[..digits].parse::<usize>() else {
            break;
        };
        let Some(part) = rest.get(digits..digits + len) else {
            break;
        };
        if !part.starts_with('h') || part.len() != 17 {
            parts.push(part.replace("$LT$", "<").replace("$GT$", ">"));
        }
        rest = &rest[digits + len..];
    }
    parts.join("::")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legacy_names_demangle_to_their_path() {
        assert_eq!(
            demangled("_ZN11esosmc_link3law9step_adrc17h0123456789abcdefE"),
            "esosmc_link::law::step_adrc"
        );
        assert_eq!(demangled("main"), "main");
    }

    #[test]
    fn update_and_build_functions_are_told_apart() {
        assert_eq!(
            role("_ZN11esosmc_link3law17step_sliding_mode17h0123456789abcdefE"),
            Some(true)
        );
        assert_eq!(
            role("_ZN11esosmc_core3zoh6matmul17h0123456789abcdefE"),
            Some(false)
        );
        assert_eq!(
            role("_ZN11esosmc_core3smc6output17h0123456789abcdefE"),
            Some(true)
        );
        assert_eq!(role("_ZN4core3fmt5write17h0123456789abcdefE"), None);
    }
}
