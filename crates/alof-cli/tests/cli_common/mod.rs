//! Helpers shared by the CLI integration tests that run the built binary: the shared mesh
//! folder, scratch folders, running `alof`.
#![allow(dead_code, unused_imports)] // each test file uses its own subset

use std::path::Path;
use std::process::{Command, Output};

#[path = "../../../alof-io/tests/paths/mod.rs"]
mod paths;

pub use paths::{scratch, shared_meshes};

/// The binary under test.
pub const ALOF: &str = env!("CARGO_BIN_EXE_alof");

/// Runs `alof ARGS` to completion.
pub fn alof(args: &[&str]) -> Output {
    Command::new(ALOF)
        .args(args)
        .output()
        .expect("running alof")
}

/// Runs `alof ARGS` to completion in the folder `dir`.
pub fn alof_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(ALOF)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("running alof")
}

/// `out`, after asserting that the run succeeded (stdout and stderr in the message if not).
pub fn ok(out: Output) -> Output {
    assert!(
        out.status.success(),
        "alof failed ({}):\nstdout: {}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
