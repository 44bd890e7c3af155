//! The folders of the integration tests: the shared mesh corpus and scratch folders. One file
//! for the tests of every crate (the others reach it with `#[path]`).
#![allow(dead_code)] // each test file uses its own subset

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The shared mesh folder (`../shared/meshes` beside the repository).
///
/// Every test that calls this carries `#[cfg_attr(no_shared_meshes, ignore = "needs
/// ../shared/meshes")]`: the build script (`crates/alof-io/build.rs`, every crate's) sets
/// `no_shared_meshes` when the folder is missing, so that such tests show as ignored in
/// cargo's summary (and fails the build when `ALOF_REQUIRE_MESHES=1`). The folder was there
/// at build time; gone now, this panics.
pub fn shared_meshes() -> PathBuf {
    let dir = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/meshes"
    ));
    assert!(
        dir.is_dir(),
        "the shared mesh folder {} was there when the tests were built and is gone now \
         (build again to mark the tests that need it as ignored)",
        dir.display()
    );
    dir
}

/// A fresh, empty scratch folder for one test: `alof-{suite}-{pid}-{test}-{n}` in the
/// system's temporary folder, `suite` the test file's crate name.
pub fn scratch(test: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "alof-{}-{}-{test}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
