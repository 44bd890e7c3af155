//! The build script of `alof-io`, `alof`, `alof-cli` and `alof-bench` (one file, named by the
//! others' `build` key): sets `cfg(no_shared_meshes)` when the shared test corpus
//! (`../shared/meshes` beside the repository) is missing, so that the tests needing it,
//! marked `#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]`, show as ignored
//! in cargo's summary instead of passing; with `ALOF_REQUIRE_MESHES=1` (CI) a missing corpus
//! fails the build instead.

use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    // crates/NAME → crates → the repository → the folder beside it.
    let beside = manifest.ancestors().nth(3).unwrap_or(Path::new("/"));
    let shared = beside.join("shared");
    let meshes = shared.join("meshes");
    println!("cargo:rustc-check-cfg=cfg(no_shared_meshes)");
    println!("cargo:rerun-if-env-changed=ALOF_REQUIRE_MESHES");
    // The path from every package's root (the packages are siblings).
    println!("cargo:rerun-if-changed=../alof-io/build.rs");
    if meshes.is_dir() {
        println!("cargo:rerun-if-changed={}", meshes.display());
        return;
    }
    if std::env::var("ALOF_REQUIRE_MESHES").is_ok_and(|v| v == "1") {
        eprintln!(
            "error: ALOF_REQUIRE_MESHES=1 but the shared test meshes are missing: expected {} \
             (../shared/meshes beside the repository)",
            meshes.display()
        );
        std::process::exit(1);
    }
    println!("cargo:rustc-cfg=no_shared_meshes");
    // Run again once the folder appears: watch its parent where there is one (a new entry
    // changes it). Not the missing path itself: cargo counts a missing path as changed on
    // every build, which would rebuild alof-io and every crate above it each time.
    if shared.is_dir() {
        println!("cargo:rerun-if-changed={}", shared.display());
    }
    // One warning per build, not one per package: every other package depends on alof-io.
    if std::env::var("CARGO_PKG_NAME").is_ok_and(|name| name == "alof-io") {
        println!(
            "cargo:warning=the shared test meshes are missing ({}): the tests that need them \
             are ignored{}",
            meshes.display(),
            if shared.is_dir() {
                ""
            } else {
                " (after adding the folder, `touch crates/alof-io/build.rs` to run them)"
            }
        );
    }
}
