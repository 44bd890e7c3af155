//! Fuzz target: gzip decompression in front of every reader. The input is gzip-compressed
//! first (so that the fuzzer explores the readers behind a valid stream), and also fed as is
//! (so that damaged gzip streams are explored too, the corpus holds real `.gz` files).
#![no_main]

use std::io::Write;

use alof_io::{Format, read_bytes};
use libfuzzer_sys::fuzz_target;

const FORMATS: [Format; 4] = [Format::Obj, Format::Off, Format::Ply, Format::Stl];

fn check(data: &[u8], format: Format) {
    match read_bytes(data, format, "fuzz.gz") {
        Ok(mesh) => assert_eq!(mesh.check_invariants(), Ok(())),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&selector, rest)) = data.split_first() else {
        return;
    };
    let format = FORMATS[usize::from(selector) % FORMATS.len()];
    // Raw bytes: a real or damaged gzip stream (or no gzip at all).
    check(rest, format);
    // The same bytes behind a valid gzip stream, cut short when the selector's high bit says so.
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(rest).unwrap();
    let mut zipped = e.finish().unwrap();
    if selector & 0x80 != 0 {
        zipped.truncate(zipped.len() / 2);
    }
    check(&zipped, format);
});
