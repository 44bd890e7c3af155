//! `metrics::LiveMetrics` gives the L², L∞, flipped and zero-area figures of
//! `metrics::distortion`: on a synthetic mesh with a degenerate 3D triangle, and on the real
//! meshes of `../shared/meshes` (the paper's raw maps, with folds, the refined ones, and the
//! same maps jittered and with collapsed triangles). Where the folder is missing the second
//! test is ignored (see `common::shared_meshes`).

use alof::metrics::{LiveFigures, LiveMetrics, distortion};
use alof::shapes::{SplitMix64, bumpy_disk_with_holes};
use alof::{Options, parameterize};

mod common;

use common::shared_meshes;

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

/// `LiveMetrics::evaluate` of `uv` against `distortion` (L², L∞ to 1e-12 relative, the counts
/// exactly).
fn check(
    live: &LiveMetrics,
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    uv: &[[f64; 2]],
    at: &str,
) -> LiveFigures {
    let want = distortion(positions, triangles, uv, triangles);
    let got = live.evaluate(uv);
    assert!(close(got.l2, want.l2), "{at}: L2 {} vs {}", got.l2, want.l2);
    assert!(
        close(got.linf, want.linf),
        "{at}: Linf {} vs {}",
        got.linf,
        want.linf
    );
    assert_eq!(got.flipped, want.flipped, "{at}: flipped");
    assert_eq!(got.zero_area, want.zero_area, "{at}: zero-area");
    assert_eq!(got.n_triangles, want.n_triangles, "{at}: measured");
    got
}

/// A smooth map, a map with folds and a map with a zero-area triangle, on a mesh with a
/// degenerate 3D triangle; and no triangle at all.
#[test]
fn live_metrics_equal_the_distortion_on_a_synthetic_mesh() {
    let mesh = bumpy_disk_with_holes(3000, 2, 5);
    let mut positions = mesh.positions.clone();
    let mut triangles = mesh.triangles.clone();
    // A degenerate 3D triangle (three collinear new points).
    let n = positions.len() as u32;
    positions.extend([[0.0, 0.0, 5.0], [1.0, 0.0, 5.0], [2.0, 0.0, 5.0]]);
    triangles.push([n, n + 1, n + 2]);
    let base: Vec<[f64; 2]> = positions.iter().map(|p| [p[0] * 1.3, p[1] * 0.7]).collect();
    let mut folded = base.clone();
    let mut rng = SplitMix64::new(9);
    for p in folded.iter_mut().take(2000) {
        p[0] += rng.range(-0.05, 0.05);
        p[1] += rng.range(-0.05, 0.05);
    }
    // A zero-area triangle: one corner collapsed onto another.
    let mut zero = base.clone();
    let t = triangles[10];
    zero[t[1] as usize] = zero[t[0] as usize];
    let live = LiveMetrics::new(&positions, &triangles);
    check(&live, &positions, &triangles, &base, "plain");
    assert!(check(&live, &positions, &triangles, &folded, "folded").flipped > 10);
    let z = check(&live, &positions, &triangles, &zero, "zero");
    assert!(z.zero_area > 0 && z.linf.is_infinite());
    assert_eq!(
        distortion(&positions, &triangles, &base, &triangles).degenerate_3d,
        1
    );
    // Nothing to measure: the ideal figures, as `distortion` gives them.
    let none = LiveMetrics::new(&positions, &[]);
    let empty = check(&none, &positions, &[], &base, "empty");
    assert_eq!((empty.l2, empty.linf, empty.n_triangles), (1.0, 1.0, 0));
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn live_metrics_equal_the_distortion_on_shared_meshes() {
    let dir = shared_meshes();
    let mut raw_options = Options::default();
    raw_options.raw = true;
    let mut maps = 0;
    for name in [
        "hole_capsule.off",
        "face_holes.off",
        "camelhead.off",
        "beetle.off",
        "AcrossRiver.stl.gz",
        "plane_holes.obj",
    ] {
        let mesh = alof::io::read_path(&dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        for (kind, options) in [("raw", &raw_options), ("default", &Options::default())] {
            let r = parameterize(&mesh, options).unwrap_or_else(|e| panic!("{name}: {e}"));
            let positions = &r.mesh.mesh.positions;
            let triangles: Vec<[u32; 3]> = r
                .mesh
                .mesh
                .triangles
                .iter()
                .zip(&r.triangle_has_uv)
                .filter(|(_, has)| **has)
                .map(|(t, _)| *t)
                .collect();
            let live = LiveMetrics::new(positions, &triangles);
            // Every third vertex moved by up to 0.3 of the mean edge of the unit-square map:
            // folds.
            let step = 0.3 / (triangles.len().max(1) as f64).sqrt();
            let mut jittered = r.uv.clone();
            let mut rng = SplitMix64::new(7);
            for p in jittered.iter_mut().step_by(3) {
                p[0] += rng.range(-step, step);
                p[1] += rng.range(-step, step);
            }
            let mut collapsed = r.uv.clone();
            for t in triangles.iter().step_by(97) {
                collapsed[t[1] as usize] = collapsed[t[0] as usize];
            }
            for (what, uv) in [
                ("map", &r.uv),
                ("jittered", &jittered),
                ("collapsed", &collapsed),
            ] {
                let at = format!("{name} {kind} {what}");
                let got = check(&live, positions, &triangles, uv, &at);
                eprintln!(
                    "{at}: L2 {:.6} Linf {:.4} flipped {} zero-area {}",
                    got.l2, got.linf, got.flipped, got.zero_area
                );
                maps += 1;
            }
        }
    }
    assert_eq!(maps, 36);
}
