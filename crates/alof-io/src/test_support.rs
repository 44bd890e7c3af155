//! Helpers of the readers' unit tests.

use crate::RawMesh;
use crate::error::{PResult, ParseError};

/// The mesh a reader made of its input, after checking its invariants; panics on an error.
pub(crate) fn checked_mesh(parsed: PResult<RawMesh>) -> RawMesh {
    let m = parsed.unwrap_or_else(|e| panic!("{e:?}"));
    m.check_invariants().unwrap();
    m
}

/// The error a reader gave for `src`; panics (naming the input) if it read it.
pub(crate) fn expect_error<T>(src: &[u8], parsed: PResult<T>) -> ParseError {
    match parsed {
        Ok(_) => panic!(
            "expected an error for {:?}",
            String::from_utf8_lossy(&src[..src.len().min(200)])
        ),
        Err(e) => e,
    }
}

/// Every face's vertex indices, in order.
pub(crate) fn faces(m: &RawMesh) -> Vec<Vec<u32>> {
    (0..m.n_faces()).map(|f| m.face(f).to_vec()).collect()
}
