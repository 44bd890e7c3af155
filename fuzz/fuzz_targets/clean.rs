//! Fuzz target: cleaning, component splitting and topology on whatever a reader accepts.
//! The first byte picks the reader and the cleaning options; the rest is the file. Cleaning
//! either fails with a bad-input error (never an internal one) or returns a mesh whose
//! invariants hold, and every component then builds a `Topology` that validates.
#![no_main]

use alof::mesh::{CleanOptions, Topology, check_invariants, clean, split_components};
use alof_io::{Format, read_bytes};
use libfuzzer_sys::fuzz_target;

const FORMATS: [Format; 4] = [Format::Obj, Format::Off, Format::Ply, Format::Stl];

fuzz_target!(|data: &[u8]| {
    let Some((&selector, rest)) = data.split_first() else {
        return;
    };
    let format = FORMATS[usize::from(selector) % FORMATS.len()];
    let Ok(raw) = read_bytes(rest, format, "fuzz") else {
        return;
    };
    // Keep each run short: the target is about logic, not about size.
    if raw.face_indices.len() > 20_000 {
        return;
    }
    let mut options = CleanOptions::default();
    options.cut_nonmanifold = selector & 0x80 != 0;
    match clean(&raw, &options) {
        Ok(cleaned) => {
            check_invariants(&cleaned.mesh).unwrap();
            for component in split_components(&cleaned.mesh) {
                // Cleaning guarantees an oriented manifold with one fan per vertex, so the
                // topology builds and validates on every component.
                let topology = Topology::build(&component.mesh).unwrap();
                topology.validate(&component.mesh).unwrap();
            }
        }
        Err(e) => assert!(e.is_bad_input(), "internal error from cleaning: {e}"),
    }
});
