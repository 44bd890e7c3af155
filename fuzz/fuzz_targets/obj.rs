//! Fuzz target: the Obj reader (`alof_io::read_bytes` with `Format::Obj`) on arbitrary bytes.
//! It must return a mesh that satisfies the `RawMesh` invariants, or an error with a message;
//! never panic, hang or allocate more than the input can describe.
#![no_main]

use alof_io::{Format, read_bytes};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    match read_bytes(data, Format::Obj, "fuzz.obj") {
        Ok(mesh) => {
            assert_eq!(mesh.check_invariants(), Ok(()));
            assert!(mesh.n_faces() > 0);
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
