//! Fuzz target: the OBJ reader with texture coordinates (`read_obj_bytes_with_uv`, the reader
//! of `alof metrics`). Whatever it accepts has one texture index per face corner, each in range.
#![no_main]

use alof_io::read_obj_bytes_with_uv;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    match read_obj_bytes_with_uv(data, "fuzz.obj") {
        Ok((mesh, uv)) => {
            assert_eq!(mesh.check_invariants(), Ok(()));
            if let Some(uv) = uv {
                assert_eq!(uv.face_uv_indices.len(), mesh.face_indices.len());
                assert!(
                    uv.face_uv_indices
                        .iter()
                        .all(|&i| (i as usize) < uv.uv.len())
                );
            }
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
