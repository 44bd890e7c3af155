//! Helpers shared by the CLI integration tests that run the built binary: the shared mesh
//! folder, scratch folders, running `alof`.
#![allow(dead_code)] // each test file uses its own subset

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The binary under test.
pub const ALOF: &str = env!("CARGO_BIN_EXE_alof");

/// The shared mesh folder (`../shared/meshes` beside the repository), or `None` after printing
/// `SKIPPED` when it is missing; with `ALOF_REQUIRE_MESHES=1` a missing folder fails the test.
pub fn corpus() -> Option<PathBuf> {
    let dir = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/meshes"
    ));
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var("ALOF_REQUIRE_MESHES").is_ok_and(|v| v == "1") {
        panic!(
            "ALOF_REQUIRE_MESHES=1 but the shared mesh folder {} is missing",
            dir.display()
        );
    }
    eprintln!("SKIPPED: ../shared/meshes not found ({})", dir.display());
    None
}

/// A fresh, empty scratch folder for one test: `alof-{suite}-{pid}-{test}-{n}` in the
/// system's temporary folder.
pub fn scratch(suite: &str, test: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "alof-{suite}-{}-{test}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `alof ARGS` to completion.
pub fn alof(args: &[&str]) -> Output {
    Command::new(ALOF)
        .args(args)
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
