//! `alof-bench` end to end, running the built binary on small cases: every subcommand writes
//! its table, `bench` through its `bench-case` child processes, and bad requests exit 1.
//!
//! The test on the shared meshes (`../shared/meshes` beside the repository) is ignored when
//! the folder is missing: the build script sets `cfg(no_shared_meshes)` then (and fails with
//! `ALOF_REQUIRE_MESHES=1`).

use std::path::Path;
use std::process::{Command, Output};

#[path = "../../alof-io/tests/paths/mod.rs"]
mod paths;

use paths::{scratch, shared_meshes};

const ALOF_BENCH: &str = env!("CARGO_BIN_EXE_alof-bench");

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs `alof-bench ARGS` and asserts success; returns the table it wrote to `out`.
fn table(args: &[&str], out: &Path) -> String {
    let run = alof_bench(args);
    assert!(
        run.status.success(),
        "alof-bench {args:?} failed ({}):\n{}",
        run.status,
        String::from_utf8_lossy(&run.stderr)
    );
    let md = std::fs::read_to_string(out).unwrap();
    // The table is also printed.
    assert_eq!(String::from_utf8_lossy(&run.stdout), md);
    md
}

fn alof_bench(args: &[&str]) -> Output {
    Command::new(ALOF_BENCH)
        .args(args)
        .output()
        .expect("running alof-bench")
}

/// A flat 6 × 6 grid as OBJ.
fn write_grid(path: &Path) {
    let m = alof::shapes::grid(6, 6, 1.0, 1.0);
    let mut text = String::new();
    for p in &m.positions {
        text.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    for t in &m.triangles {
        text.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn bench_runs_each_case_in_a_bench_case_child() {
    let dir = scratch("bench");
    let meshes = dir.join("meshes");
    std::fs::create_dir(&meshes).unwrap();
    write_grid(&meshes.join("grid.obj"));
    std::fs::write(meshes.join("broken.off"), "OFF\n3 1 0\n").unwrap();
    let out = dir.join("BENCHMARKS.md");
    let md = table(
        &[
            "bench",
            "--meshes",
            s(&meshes),
            "--sizes",
            "2000",
            "--quick",
            "--out",
            s(&out),
        ],
        &out,
    );
    assert!(md.contains("Written by `alof-bench bench`"), "{md}");
    assert!(md.contains("| grid.obj | 49 | 72 | 1 | 1 |"), "{md}");
    assert!(md.contains("| broken.off | 0 | 0 | rejected: "), "{md}");
    assert!(md.contains("| bumpy disk 0 holes (procedural) |"), "{md}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_subdivided_cases_are_named_by_mesh_and_scheme_and_fitted_per_group() {
    let dir = scratch("subdivided");
    let grid = dir.join("grid.obj");
    write_grid(&grid);
    let missing = dir.join("missing.off");
    let list = [
        format!("{}@loop:2", s(&grid)),
        format!("{}@mid:1", s(&grid)),
        format!("{}@mid:2", s(&grid)),
        format!("{}@loop:1", s(&missing)),
    ]
    .join(",");
    let out = dir.join("BENCHMARKS.md");
    let md = table(
        &["bench", "--subdivided", &list, "--quick", "--out", s(&out)],
        &out,
    );
    // 49 vertices, 120 edges, 72 triangles: (V, F) → (V + E, 4F), E → 2E + 3F.
    assert!(
        md.contains("| grid.obj, Loop ×2 | 625 | 1152 | 1 | 1 |"),
        "{md}"
    );
    assert!(
        md.contains("| grid.obj, midpoint ×1 | 169 | 288 | 1 | 1 |"),
        "{md}"
    );
    assert!(
        md.contains("| grid.obj, midpoint ×2 | 625 | 1152 | 1 | 1 |"),
        "{md}"
    );
    assert!(
        md.contains("| missing.off, Loop ×1 | 0 | 0 | rejected: "),
        "{md}"
    );
    // --subdivided alone runs no procedural case.
    assert!(!md.contains("procedural"), "{md}");
    assert!(md.contains("| ordering | eigen path |"), "{md}");
    let row = |name: &str| {
        md.lines()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap_or_else(|| panic!("no row {name}:\n{md}"))
            .to_string()
    };
    assert!(
        row("grid.obj, midpoint ×1").contains("| dense | dense |"),
        "{md}"
    );
    assert!(row("grid.obj, midpoint ×2").contains("| direct |"), "{md}");
    // Two midpoint cases give a fit; one Loop case that ran does not.
    assert!(
        md.contains("per base mesh and scheme: grid.obj, midpoint: k = "),
        "{md}"
    );
    assert!(!md.contains("grid.obj, Loop: k ="), "{md}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_pins_and_bench_edit_write_their_tables() {
    let dir = scratch("pins-edit");
    let out = dir.join("pins.md");
    let md = table(
        &[
            "bench-pins",
            "--vertices",
            "3000",
            "--updates",
            "10",
            "--out",
            s(&out),
        ],
        &out,
    );
    assert!(md.contains("Written by `alof-bench bench-pins`"), "{md}");
    assert!(md.contains("| 100 pins: whole-mesh `Prepared::update_uv` (median) |"));
    let out = dir.join("edit.md");
    let md = table(
        &[
            "bench-edit",
            "--vertices",
            "3000",
            "--updates",
            "10",
            "--out",
            s(&out),
        ],
        &out,
    );
    assert!(md.contains("Written by `alof-bench bench-edit`"), "{md}");
    assert!(
        md.contains("| 10 pins: drag round trip, `?format=f32`"),
        "{md}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs `bench-peers` with alof and uvunwrap on the meshes of `meshes` named `only`.
fn peers(dir: &Path, meshes: &Path, only: &str) -> String {
    let out = dir.join("peers.md");
    table(
        &[
            "bench-peers",
            "--meshes",
            s(meshes),
            "--only",
            only,
            "--methods",
            "alof,uvunwrap",
            "--work",
            s(&dir.join("work")),
            "--out",
            s(&out),
        ],
        &out,
    )
}

#[test]
fn bench_peers_scores_alof_like_alof_metrics() {
    let dir = scratch("peers");
    let meshes = dir.join("meshes");
    std::fs::create_dir(&meshes).unwrap();
    write_grid(&meshes.join("grid.obj"));
    let md = peers(&dir, &meshes, "grid.obj");
    assert!(md.contains("Written by `alof-bench bench-peers`"), "{md}");
    // A flat grid flattens isometrically: L² 1, no flips, no overlaps, one chart.
    assert!(
        md.contains("| grid.obj | 49 | 72 | alof |")
            && md.contains("| 1.0000 | 1.000 | 0 | 0 | 0 | 1 |"),
        "{md}"
    );
    if !cfg!(feature = "peers") {
        assert!(md.contains("| uvunwrap | – |"), "{md}");
        assert!(md.contains("--features peers"), "{md}");
    }
    assert!(dir.join("work/grid_obj/alof.obj").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn bench_peers_on_a_shared_mesh() {
    let meshes = shared_meshes();
    let dir = scratch("peers-shared");
    let md = peers(&dir, &meshes, "face_holes.off");
    assert!(md.contains("| face_holes.off |"), "{md}");
    let row = md
        .lines()
        .find(|l| l.contains("| alof |"))
        .unwrap_or_else(|| panic!("no alof row:\n{md}"));
    assert!(
        row.contains("| 0 | 0 | 0 | 1 |"),
        "flips, overlaps, crossings, charts: {row}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_requests_exit_1_before_any_work() {
    let dir = scratch("bad");
    for (args, needle) in [
        (
            vec!["bench-pins", "--updates", "0"],
            "--updates must be at least 1",
        ),
        (
            vec!["bench-edit", "--updates", "3"],
            "--updates must be at least 10",
        ),
        (vec!["bench-peers", "--methods", "nope"], "unknown method"),
        (
            vec!["bench", "--sizes", "2000", "--out", "/proc/self/b.md"],
            "cannot create a file in folder /proc/self",
        ),
        (
            vec!["bench-pins", "--out", "/no/such/folder/p.md"],
            "does not exist",
        ),
        (vec!["bench", "--frobnicate"], "unexpected argument"),
        (
            vec!["bench", "--subdivided", "mesh.off"],
            "expected PATH@mid:K or PATH@loop:K",
        ),
        (
            vec!["bench", "--subdivided", "mesh.off@loop:x"],
            "expected PATH@mid:K or PATH@loop:K",
        ),
    ] {
        let out = alof_bench(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // The benchmarks left the user's binary.
    let alof = Path::new(ALOF_BENCH).with_file_name("alof");
    if alof.is_file() {
        let out = Command::new(&alof)
            .args(["bench", "--quick"])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
