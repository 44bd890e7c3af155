//! `alof metrics` end to end, running the built binary.
//!
//! Tests on the shared meshes (`../shared/meshes` beside the repository) are ignored when the
//! folder is missing (see `cli_common::shared_meshes`).

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;

mod cli_common;
use cli_common::{alof, ok, scratch, shared_meshes};

fn json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs `alof metrics FILE --json` and returns the report.
fn metrics(dir: &Path, obj: &Path, name: &str) -> Value {
    let report = dir.join(name);
    ok(alof(&[
        "metrics",
        path_str(obj),
        "--json",
        path_str(&report),
    ]));
    json(&report)
}

const DISTORTION_FIELDS: [&str; 9] = [
    "l2",
    "linf",
    "flipped",
    "zero_area",
    "degenerate_3d",
    "triangles",
    "angle_distortion_deg",
    "conformal",
    "area_distortion",
];

/// The same distortion figures (to 1e-12 relative for the real numbers).
fn assert_same_distortion(a: &Value, b: &Value) {
    for f in DISTORTION_FIELDS {
        let (x, y) = (&a[f], &b[f]);
        match (x.as_f64(), y.as_f64()) {
            (Some(x), Some(y)) => {
                assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0), "{f}: {x} vs {y}")
            }
            _ => assert_eq!(x, y, "{f}"),
        }
    }
}

/// Rewrites an OBJ with UVs so that every face corner has its own `vt` line (the same
/// coordinates): seams everywhere, as some exporters write them.
fn duplicate_vt_per_corner(src: &Path, dst: &Path) {
    let text = std::fs::read_to_string(src).unwrap();
    let mut vt: Vec<&str> = Vec::new();
    let mut out = String::new();
    let mut faces = String::new();
    let mut corners = 0usize;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("vt ") {
            vt.push(rest);
        } else if let Some(rest) = line.strip_prefix("f ") {
            faces.push('f');
            for corner in rest.split_whitespace() {
                let mut parts = corner.split('/');
                let v = parts.next().unwrap();
                let t: usize = parts.next().unwrap().parse().unwrap();
                corners += 1;
                let _ = writeln!(out, "vt {}", vt[t - 1]);
                let _ = write!(faces, " {v}/{corners}");
            }
            faces.push('\n');
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    out.push_str(&faces);
    std::fs::write(dst, out).unwrap();
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn metrics_reproduces_the_figures_flatten_reported() {
    let meshes = shared_meshes();
    let dir = scratch("flatten");
    for mesh in ["face_holes.off", "camelhead.off"] {
        let obj = dir.join(format!("{mesh}.uv.obj"));
        let flat = dir.join(format!("{mesh}.flatten.json"));
        ok(alof(&[
            "flatten",
            path_str(&meshes.join(mesh)),
            "-o",
            path_str(&obj),
            "--json",
            path_str(&flat),
            "--quiet",
        ]));
        let flat = json(&flat);
        let m = metrics(&dir, &obj, &format!("{mesh}.metrics.json"));
        assert_same_distortion(&flat["distortion"], &m["distortion"]);
        assert_eq!(m["charts"], 1, "{mesh}");
        assert_eq!(m["triangles"], flat["cleaning"]["triangles"], "{mesh}");
        // A flattened disk (or disk with holes) has its boundary loops as boundary edges.
        assert!(m["overlap"]["boundary_edges"].as_u64().unwrap() > 0);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn duplicated_vt_give_the_same_figures() {
    let dir = scratch("seams");
    let obj = dir.join("demo.obj");
    ok(alof(&[
        "demo",
        "-o",
        path_str(&obj),
        "--vertices",
        "3000",
        "--holes",
        "2",
        "--quiet",
    ]));
    let seams = dir.join("demo-seams.obj");
    duplicate_vt_per_corner(&obj, &seams);
    let a = metrics(&dir, &obj, "a.json");
    let b = metrics(&dir, &seams, "b.json");
    assert_eq!(b["uv_points"], 3 * b["triangles"].as_u64().unwrap());
    assert_ne!(a["uv_points"], b["uv_points"]);
    assert_same_distortion(&a["distortion"], &b["distortion"]);
    for f in [
        "overlapping_pairs",
        "boundary_intersections",
        "boundary_edges",
        "tested_triangles",
    ] {
        assert_eq!(a["overlap"][f], b["overlap"][f], "{f}");
    }
    assert_eq!(a["charts"], 1);
    assert_eq!(b["charts"], 1);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn overlapping_map_is_reported() {
    // Two unit squares (two triangles each) of one 3D strip, laid over each other in UV
    // with a seam between them (vertices 1 and 4 have two vt each).
    let dir = scratch("overlap");
    let obj = dir.join("stack.obj");
    std::fs::write(
        &obj,
        "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\n\
         vt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvt 0.5 0\nvt 1.5 0\nvt 0.5 1\nvt 1.5 1\n\
         f 1/1 2/2 5/4\nf 1/1 5/4 4/3\nf 2/5 3/6 6/8\nf 2/5 6/8 5/7\n",
    )
    .unwrap();
    let m = metrics(&dir, &obj, "m.json");
    assert_eq!(m["charts"], 2);
    assert_eq!(m["distortion"]["flipped"], 0);
    assert!(m["overlap"]["overlapping_pairs"].as_u64().unwrap() >= 2);
    let out = ok(alof(&["metrics", path_str(&obj)]));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("overlapping triangle pairs"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mesh_without_vt_is_bad_input() {
    let dir = scratch("novt");
    let obj = dir.join("plain.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let report = dir.join("r.json");
    let out = alof(&["metrics", path_str(&obj), "--json", path_str(&report)]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no texture coordinates"), "{err}");
    assert!(!report.exists());
    // Not an OBJ at all: no UV layer either.
    let off = dir.join("plain.off");
    std::fs::write(&off, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
    assert_eq!(alof(&["metrics", path_str(&off)]).status.code(), Some(1));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `flatten` keeps hole_capsule.off's map free of overlaps by default (the refinement runs with
/// the scaffold), and `--allow-overlaps` lets it overlap; `flatten` reports the counts of
/// `metrics` and warns where they are not 0.
#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn flatten_prevents_overlaps_unless_allowed() {
    let dir = shared_meshes();
    let out = scratch("allow-overlaps");
    let input = dir.join("hole_capsule.off");
    let mut counts = Vec::new();
    for (name, extra) in [
        ("default.obj", None),
        ("allowed.obj", Some("--allow-overlaps")),
    ] {
        let obj = out.join(name);
        let mut args = vec!["flatten", path_str(&input), "-o", path_str(&obj)];
        args.extend(extra);
        let run = ok(alof(&args));
        let stdout = String::from_utf8_lossy(&run.stdout).into_owned();
        let stderr = String::from_utf8_lossy(&run.stderr).into_owned();
        assert_eq!(
            stdout.contains("with the scaffold against overlaps"),
            extra.is_none(),
            "{stdout}"
        );
        let m = metrics(&out, &obj, &format!("{name}.json"));
        let o = &m["overlap"];
        let (pairs, crossings) = (
            o["overlapping_pairs"].as_u64().unwrap(),
            o["boundary_intersections"].as_u64().unwrap(),
        );
        // flatten's own count is the one of `alof metrics`, and a map that overlaps is a
        // warning.
        let line = format!(
            "  overlaps   {pairs} overlapping triangle pairs, {crossings} boundary intersections"
        );
        assert!(stdout.contains(&line), "{line}\n{stdout}");
        assert_eq!(
            stderr.contains("the map overlaps itself"),
            pairs + crossings > 0,
            "{stderr}"
        );
        counts.push(pairs + crossings);
        assert_eq!(m["distortion"]["flipped"].as_u64(), Some(0));
    }
    assert_eq!(counts[0], 0, "{counts:?}");
    assert!(counts[1] > 0, "{counts:?}");
}

#[test]
fn solver_flag_picks_the_eigen_solver_and_the_report_says_which_ran() {
    let dir = scratch("solver");
    let mut figures = Vec::new();
    for solver in ["multilevel", "direct"] {
        let obj = dir.join(format!("{solver}.obj"));
        let report = dir.join(format!("{solver}.json"));
        ok(alof(&[
            "demo",
            "-o",
            path_str(&obj),
            "--vertices",
            "20000",
            "--solver",
            solver,
            "--json",
            path_str(&report),
            "--quiet",
        ]));
        let r = json(&report);
        let chart = &r["charts"][0];
        let levels = chart["eigen_levels"].as_array().unwrap();
        if solver == "multilevel" {
            assert_eq!(chart["eigen_method"], "multilevel LOBPCG");
            assert!(levels.len() >= 2, "{levels:?}");
            assert_eq!(levels[0], chart["vertices"]);
        } else {
            assert_eq!(chart["eigen_method"], "shift-invert block Lanczos");
            assert!(levels.is_empty());
        }
        assert_eq!(chart["eigen_fell_back"], false);
        figures.push(r["distortion"]["l2"].as_f64().unwrap());
    }
    assert!(
        (figures[0] - figures[1]).abs() < 1e-5 * figures[1],
        "L² {figures:?}"
    );
    let bad = alof(&["demo", "--solver", "fast", "--quiet"]);
    assert!(!bad.status.success());
    let _ = std::fs::remove_dir_all(&dir);
}
