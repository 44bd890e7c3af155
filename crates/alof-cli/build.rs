//! The build script of `alof-cli` and `alof-bench`: sets `cfg(no_shared_meshes)` when the
//! shared test corpus (`../shared/meshes` beside the repository) is missing, so that the tests
//! needing it, marked `#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]`, show
//! as ignored in cargo's summary instead of passing; with `ALOF_REQUIRE_MESHES=1` (CI) a
//! missing corpus fails the build instead.

use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    // crates/NAME → crates → the repository → the folder beside it.
    let beside = manifest.ancestors().nth(3).unwrap_or(Path::new("/"));
    let shared = beside.join("shared");
    let meshes = shared.join("meshes");
    println!("cargo:rustc-check-cfg=cfg(no_shared_meshes)");
    println!("cargo:rerun-if-env-changed=ALOF_REQUIRE_MESHES");
    // The path from either package's root (alof-bench builds with this script too).
    println!("cargo:rerun-if-changed=../alof-cli/build.rs");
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
    // Run again once the folder appears: watch its parent where there is one (a new entry
    // changes it), else the missing path itself, which cargo counts as changed on every build
    // (so the crate is rebuilt each time until the corpus is there).
    let watched = if shared.is_dir() { &shared } else { &meshes };
    println!("cargo:rerun-if-changed={}", watched.display());
    println!("cargo:rustc-cfg=no_shared_meshes");
    println!(
        "cargo:warning=the shared test meshes are missing ({}): the tests that need them are \
         ignored",
        meshes.display()
    );
}
