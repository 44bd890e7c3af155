//! Fold-free refinement: folded starts come out fold-free, the line search never inverts a
//! triangle, the energy decreases monotonically, developable patches reach isometry.

use alof::geom::twice_signed_area_uv;
use alof::io::RawMesh;
use alof::mesh::{Topology, TriMesh};
use alof::metrics::distortion;
use alof::refine::slim::max_injective_step;
use alof::refine::{Energy, RefineOptions, RefinePath, refine_chart};
use alof::shapes::{cylinder_patch, flat_irregular, open_tube, spherical_cap};
use alof::{Options, UvScale, parameterize};
use proptest::prelude::*;

fn signed_areas(triangles: &[[u32; 3]], uv: &[[f64; 2]]) -> Vec<f64> {
    triangles
        .iter()
        .map(|t| twice_signed_area_uv(&t.map(|v| uv[v as usize])))
        .collect()
}

/// The identity UV of a flat mesh with every vertex within `radius` of the centre mirrored
/// across the vertical line through the centre: a folded cap.
fn folded_flat_map(mesh: &TriMesh, radius: f64) -> Vec<[f64; 2]> {
    let c = [
        0.5,
        0.5 * mesh.positions.iter().map(|p| p[1]).fold(0.0, f64::max),
    ];
    mesh.positions
        .iter()
        .map(|p| {
            let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
            if dx * dx + dy * dy < radius * radius {
                [c[0] - dx, p[1]]
            } else {
                [p[0], p[1]]
            }
        })
        .collect()
}

#[test]
fn a_folded_start_comes_out_fold_free_and_near_isometric() {
    let mesh = flat_irregular(40, 30, 2, 3);
    let mut uv = folded_flat_map(&mesh, 0.2);
    let before = distortion(&mesh.positions, &mesh.triangles, &uv, &mesh.triangles);
    assert!(
        before.flipped > 20,
        "the start must be folded: {}",
        before.flipped
    );
    let loops = Topology::build(&mesh).unwrap().boundary_loops().to_vec();
    let report = refine_chart(
        &mesh.positions,
        &mesh.triangles,
        &loops,
        &mut uv,
        &RefineOptions::default(),
    )
    .unwrap();
    assert_eq!(report.path, RefinePath::RefinedFromTutte, "{report:?}");
    let after = distortion(&mesh.positions, &mesh.triangles, &uv, &mesh.triangles);
    assert_eq!((after.flipped, after.zero_area), (0, 0));
    assert!(
        after.l2 < 1.01,
        "flat mesh should relax to near isometry: L2 {}",
        after.l2
    );
    assert!(signed_areas(&mesh.triangles, &uv).iter().all(|&a| a > 0.0));
}

#[test]
fn energy_decreases_monotonically() {
    let mesh = spherical_cap(1.0, 1.4, 16);
    let raw = RawMesh::from_triangles(mesh.positions.clone(), &mesh.triangles);
    let r = parameterize(&raw, &Options::default()).unwrap();
    let refine = r.charts[0].refine.as_ref().unwrap();
    assert!(refine.iterations >= 2, "{refine:?}");
    for w in refine.energy_history.windows(2) {
        assert!(w[1] < w[0], "energy went up: {:?}", refine.energy_history);
    }
    assert_eq!(r.distortion.flipped, 0);
    // Auto kept it: its symmetric Dirichlet energy is the history's last and below the first.
    assert_eq!(refine.path, RefinePath::RefinedFromPaper);
    let last = *refine.energy_history.last().unwrap();
    assert!(last < refine.energy_history[0]);
}

#[test]
fn developable_patch_reaches_isometry_after_refinement() {
    let mesh = cylinder_patch(1.0, 3.0, 2.0, 48, 24);
    let raw = RawMesh::from_triangles(mesh.positions.clone(), &mesh.triangles);
    let r = parameterize(&raw, &Options::default().with_uv_scale(UvScale::Surface)).unwrap();
    assert!(r.distortion.l2 <= 1.001, "L2 {}", r.distortion.l2);
    assert_eq!(r.distortion.flipped, 0);
}

#[test]
fn refinement_off_gives_the_paper_map() {
    let mesh = spherical_cap(1.0, 1.4, 10);
    let raw = RawMesh::from_triangles(mesh.positions.clone(), &mesh.triangles);
    let mut off = RefineOptions::default();
    off.mode = alof::refine::RefineMode::Off;
    let a = parameterize(&raw, &Options::default().with_refine(off)).unwrap();
    let b = parameterize(&raw, &Options::default().with_raw(false)).unwrap();
    assert_eq!(a.charts[0].refine.as_ref().unwrap().path, RefinePath::Off);
    let before = a.charts[0].refine.as_ref().unwrap().before.l2;
    assert!((a.distortion.l2 - before).abs() <= 1e-12 * before);
    // Auto keeps the refined map only where it lowers the energy it minimises (per unit area,
    // the same in surface and unit-square scale: symmetric Dirichlet is scale-dependent, so
    // both maps are compared in surface units).
    let sd = |r: &alof::Parameterization| {
        let mut uv = r.uv.clone();
        let m = &r.mesh.mesh;
        alof::align::aspect::normalize(&m.positions, &m.triangles, &mut uv, false);
        let frames = alof::refine::energy::Frames::new(&m.positions, &m.triangles);
        alof::refine::energy::total(Energy::SymmetricDirichlet, &frames, &m.triangles, &uv)
    };
    assert!(sd(&b) <= sd(&a) * (1.0 + 1e-9), "{} {}", sd(&b), sd(&a));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, .. ProptestConfig::default() })]

    /// Every step strictly inside the injective bound keeps all triangles positively oriented.
    #[test]
    fn the_injective_step_bound_never_lets_a_triangle_invert(
        seed in 0u64..1000,
        dirs in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 121),
        frac in 0.0f64..0.999,
    ) {
        let mesh = flat_irregular(10, 10, 0, seed);
        prop_assume!(mesh.n_vertices() == 121);
        let uv: Vec<[f64; 2]> = mesh.positions.iter().map(|p| [p[0], p[1]]).collect();
        let dir: Vec<[f64; 2]> = dirs.iter().map(|&(x, y)| [0.3 * x, 0.3 * y]).collect();
        let t_max = max_injective_step(&mesh.triangles, &uv, &dir);
        let t = if t_max.is_finite() { frac * t_max } else { 10.0 * frac };
        let moved: Vec<[f64; 2]> = uv.iter().zip(&dir).map(|(p, d)| [p[0] + t * d[0], p[1] + t * d[1]]).collect();
        for a in signed_areas(&mesh.triangles, &moved) {
            prop_assert!(a > 0.0, "area {} at t = {} of t_max {}", a, t, t_max);
        }
        if t_max.is_finite() {
            // Just past the bound, some triangle has inverted or degenerated.
            let past: Vec<[f64; 2]> = uv.iter().zip(&dir).map(|(p, d)| [p[0] + 1.001 * t_max * d[0], p[1] + 1.001 * t_max * d[1]]).collect();
            prop_assert!(signed_areas(&mesh.triangles, &past).iter().any(|&a| a <= 1e-12));
        }
    }
}

/// A folded map of a tube along z: every ring (x, y) scaled by 1 + z/10 (concentric rings,
/// each a little wider than the last), and mirrored (x → −x) beyond `mirror_from`, so that
/// the map folds over along the ring there.
fn folded_tube_start(mesh: &TriMesh, mirror_from: f64) -> Vec<[f64; 2]> {
    mesh.positions
        .iter()
        .map(|p| {
            let s = 1.0 + 0.1 * p[2];
            let mirror = if p[2] > mirror_from { -1.0 } else { 1.0 };
            [mirror * p[0] * s, p[1] * s]
        })
        .collect()
}
#[test]
fn a_folded_long_tube_is_untangled_where_the_tutte_start_underflows() {
    let mesh = open_tube(24, 120, 40.0);
    let loops = Topology::build(&mesh).unwrap().boundary_loops().to_vec();
    assert_eq!(loops.len(), 2);
    // A folded start: the rings stacked concentrically, each a little wider than the last,
    // and the far half of the tube mirrored, so that the map folds over along the middle ring.
    let mut uv = folded_tube_start(&mesh, 20.0);
    let report = refine_chart(
        &mesh.positions,
        &mesh.triangles,
        &loops,
        &mut uv,
        &RefineOptions::default(),
    )
    .unwrap();
    assert!(
        (2000..4000).contains(&report.before.flipped),
        "{}",
        report.before.flipped
    );
    // The Tutte start of a tube 40/2π ≈ 6.4 circumferences long underflows (zero-area
    // triangles after refinement), so the untangler must have run.
    assert_eq!(report.path, RefinePath::RefinedFromUntangled, "{report:?}");
    let after = distortion(&mesh.positions, &mesh.triangles, &uv, &mesh.triangles);
    assert_eq!((after.flipped, after.zero_area), (0, 0));
    assert!(signed_areas(&mesh.triangles, &uv).iter().all(|&a| a > 0.0));
}

/// A ramp: the annulus sector 1 ≤ r ≤ 1.5, 0 ≤ θ ≤ 1.15·2π lifted into a gentle helix
/// (z = 0.05 θ). Its near-isometric flattening winds 1.15 times around, so it overlaps itself.
fn ramp(n_r: usize, n_t: usize) -> (TriMesh, Vec<[f64; 2]>) {
    let turn = 1.15 * std::f64::consts::TAU;
    let mut positions = Vec::new();
    let mut start = Vec::new();
    for j in 0..=n_t {
        let theta = turn * j as f64 / n_t as f64;
        for i in 0..=n_r {
            let r = 1.0 + 0.5 * i as f64 / n_r as f64;
            positions.push([r * theta.cos(), r * theta.sin(), 0.05 * theta]);
            // The start squeezes the angle to 0.8 of it: 331°, no overlap.
            let squeezed = 0.8 * theta;
            start.push([r * squeezed.cos(), r * squeezed.sin()]);
        }
    }
    let id = |i: usize, j: usize| (j * (n_r + 1) + i) as u32;
    let mut triangles = Vec::new();
    for j in 0..n_t {
        for i in 0..n_r {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (
        TriMesh {
            positions,
            triangles,
        },
        start,
    )
}

#[test]
fn the_scaffold_keeps_a_self_overlapping_ramp_overlap_free() {
    use alof::refine::slim::{SlimOptions, minimize};
    let (mesh, start) = ramp(4, 160);
    let overlaps = |uv: &[[f64; 2]]| {
        let o = alof::metrics::overlaps(uv, &mesh.triangles);
        o.overlapping_pairs + o.boundary_intersections
    };
    assert_eq!(overlaps(&start), 0);
    let d0 = distortion(&mesh.positions, &mesh.triangles, &start, &mesh.triangles);
    assert_eq!((d0.flipped, d0.zero_area), (0, 0));
    let mut results = Vec::new();
    for prevent in [false, true] {
        let options = SlimOptions {
            energy: alof::refine::Energy::SymmetricDirichlet,
            max_iterations: 100,
            tolerance: 1e-5,
            refresh_every: 1,
            stop_lagged: false,
            newton_below: 1e-2,
            excess_tolerance: 0.0,
            isotropic: false,
            isotropic_until: 0.0,
            prevent_overlaps: prevent,
            warm: false,
            deadline: None,
            resume: false,
        };
        let mut uv = start.clone();
        let outcome = minimize(&mesh.positions, &mesh.triangles, &mut uv, &options).unwrap();
        let d = distortion(&mesh.positions, &mesh.triangles, &uv, &mesh.triangles);
        assert_eq!((d.flipped, d.zero_area), (0, 0), "prevent {prevent}");
        eprintln!(
            "ramp, prevent_overlaps {prevent}: L2 {:.4}, overlaps {}, {} iterations, {} scaffolds",
            d.l2,
            overlaps(&uv),
            outcome.iterations,
            outcome.scaffold_rebuilds,
        );
        results.push((overlaps(&uv), outcome.scaffold_rebuilds, d.l2));
    }
    // Free, the ramp winds over itself; with the scaffold it slides along the contact.
    assert!(results[0].0 > 0, "{results:?}");
    assert_eq!(results[1].0, 0, "{results:?}");
    assert!(results[1].1 > 0, "{results:?}");
}

#[test]
fn the_isotropic_step_reaches_the_coupled_steps_optimum_from_a_near_isometric_start() {
    use alof::refine::slim::{SlimOptions, minimize};
    // A spherical cap (not developable: the optimum is not an isometry), started from its
    // orthographic projection (fold-free, stretched towards the rim).
    let mesh = spherical_cap(1.0, 0.9, 24);
    let start: Vec<[f64; 2]> = mesh.positions.iter().map(|p| [p[0], p[1]]).collect();
    let d0 = distortion(&mesh.positions, &mesh.triangles, &start, &mesh.triangles);
    assert_eq!((d0.flipped, d0.zero_area), (0, 0));
    let run = |isotropic: bool| {
        let options = SlimOptions {
            energy: Energy::SymmetricDirichlet,
            max_iterations: 200,
            tolerance: 1e-9,
            refresh_every: 1,
            stop_lagged: false,
            newton_below: 0.0,
            excess_tolerance: 0.0,
            isotropic,
            isotropic_until: 0.0,
            prevent_overlaps: false,
            warm: false,
            deadline: None,
            resume: false,
        };
        let mut uv = start.clone();
        let outcome = minimize(&mesh.positions, &mesh.triangles, &mut uv, &options).unwrap();
        let d = distortion(&mesh.positions, &mesh.triangles, &uv, &mesh.triangles);
        assert_eq!((d.flipped, d.zero_area), (0, 0), "isotropic {isotropic}");
        let history = &outcome.energy_history;
        assert!(history.windows(2).all(|w| w[1] <= w[0]), "{history:?}");
        (*history.last().unwrap(), d.l2)
    };
    let (e_coupled, l2_coupled) = run(false);
    let (e_iso, l2_iso) = run(true);
    // Same stationary point: energies per area within 1e-6, L² within 1e-5.
    assert!(
        ((e_iso - e_coupled) / e_coupled).abs() < 1e-6,
        "{e_iso} against {e_coupled}"
    );
    assert!(
        (l2_iso - l2_coupled).abs() < 1e-5,
        "{l2_iso} against {l2_coupled}"
    );
    assert!(l2_iso < d0.l2 - 0.01, "{l2_iso} from {}", d0.l2);
}

/// The refinement of a large chart from the paper's map keeps its first step's weights and
/// stops on a lagged step (`SlimOptions::stop_lagged`): from a near-isometric start it gets as
/// close to the optimum as the steps refreshed every third iteration.
#[test]
fn frozen_weights_reach_the_refreshed_steps_stretch_from_a_near_isometric_start() {
    use alof::refine::slim::{SlimOptions, minimize};
    let mesh = spherical_cap(1.0, 0.9, 24);
    let start: Vec<[f64; 2]> = mesh.positions.iter().map(|p| [p[0], p[1]]).collect();
    let d0 = distortion(&mesh.positions, &mesh.triangles, &start, &mesh.triangles);
    let run = |frozen: bool| {
        // The options of the refinement from the paper's map (`refine::minimize_and_score`).
        let options = SlimOptions {
            energy: Energy::SymmetricDirichlet,
            max_iterations: 100,
            tolerance: 1e-6,
            refresh_every: if frozen { usize::MAX } else { 3 },
            stop_lagged: frozen,
            newton_below: 0.0,
            excess_tolerance: 1e-2,
            isotropic: true,
            isotropic_until: 0.0,
            prevent_overlaps: true,
            warm: false,
            deadline: None,
            resume: false,
        };
        let mut uv = start.clone();
        let outcome = minimize(&mesh.positions, &mesh.triangles, &mut uv, &options).unwrap();
        let d = distortion(&mesh.positions, &mesh.triangles, &uv, &mesh.triangles);
        assert_eq!((d.flipped, d.zero_area), (0, 0), "frozen {frozen}");
        let history = &outcome.energy_history;
        assert!(history.windows(2).all(|w| w[1] <= w[0]), "{history:?}");
        eprintln!(
            "frozen {frozen}: {} iterations, L² {:.6} from {:.6}",
            outcome.iterations, d.l2, d0.l2
        );
        assert!(outcome.converged, "frozen {frozen}");
        (outcome.iterations, d.l2)
    };
    let (_, l2_refreshed) = run(false);
    let (iterations, l2_frozen) = run(true);
    assert!(iterations >= 2, "{iterations} iterations");
    assert!(
        (l2_frozen - 1.0) < 1.05 * (l2_refreshed - 1.0),
        "L² {l2_frozen} frozen against {l2_refreshed} refreshed"
    );
    assert!(l2_frozen < d0.l2 - 0.01, "{l2_frozen} from {}", d0.l2);
}

/// The distortion of `uv`, asserted fold-free and overlap-free (`report` names the run).
fn fold_free_and_injective(
    mesh: &TriMesh,
    uv: &[[f64; 2]],
    report: &alof::refine::RefineReport,
) -> alof::metrics::Distortion {
    let d = distortion(&mesh.positions, &mesh.triangles, uv, &mesh.triangles);
    let o = alof::metrics::overlaps(uv, &mesh.triangles);
    assert_eq!(
        (
            d.flipped,
            d.zero_area,
            o.overlapping_pairs,
            o.boundary_intersections
        ),
        (0, 0, 0, 0),
        "{report:?}"
    );
    d
}

#[test]
fn a_large_folded_disk_is_refined_coarse_to_fine_as_well_as_from_its_fine_tutte_start() {
    // Strongly curved (a 2.2 rad cap), 19,441 vertices, one loop; the start folds along x = 0.
    let mesh = spherical_cap(1.0, 2.2, 80);
    let loops = Topology::build(&mesh).unwrap().boundary_loops().to_vec();
    let folded: Vec<[f64; 2]> = mesh.positions.iter().map(|p| [p[0].abs(), p[1]]).collect();
    let run = |from: usize| {
        let mut uv = folded.clone();
        let mut options = RefineOptions::default();
        options.coarse_to_fine_from = from;
        let report =
            refine_chart(&mesh.positions, &mesh.triangles, &loops, &mut uv, &options).unwrap();
        let d = fold_free_and_injective(&mesh, &uv, &report);
        (report, d)
    };
    let (coarse, by_coarse) = run(10_000);
    let (direct, by_tutte) = run(usize::MAX);
    assert_eq!(coarse.path, RefinePath::RefinedFromCoarse, "{coarse:?}");
    assert_eq!(direct.path, RefinePath::RefinedFromTutte, "{direct:?}");
    let copy = coarse
        .coarse
        .as_ref()
        .expect("the decimated copy's figures");
    assert!(
        copy.vertices <= mesh.n_vertices() / 4 + 100,
        "{} vertices in the copy",
        copy.vertices
    );
    println!(
        "coarse to fine: L² {} ({} vertices in the copy, its L² {}, carried {}); fine Tutte: L² {}",
        by_coarse.l2, copy.vertices, copy.l2, copy.carried_l2, by_tutte.l2
    );
    // Within 0.5% of the fine Tutte path's L² (the bound for the large meshes).
    assert!(
        by_coarse.l2 <= by_tutte.l2 * 1.005,
        "L² {} coarse to fine against {} from the fine Tutte start",
        by_coarse.l2,
        by_tutte.l2
    );
}

#[test]
fn coarse_to_fine_takes_disks_with_and_without_holes() {
    for holes in [0, 3] {
        // 14,641 lattice vertices (fewer with holes), flat: the optimum is an isometry.
        let mesh = flat_irregular(120, 120, holes, 5);
        let loops = Topology::build(&mesh).unwrap().boundary_loops().to_vec();
        assert_eq!(loops.len(), holes + 1);
        let mut uv = folded_flat_map(&mesh, 0.2);
        let mut options = RefineOptions::default();
        options.coarse_to_fine_from = 10_000;
        let report =
            refine_chart(&mesh.positions, &mesh.triangles, &loops, &mut uv, &options).unwrap();
        let d = fold_free_and_injective(&mesh, &uv, &report);
        assert!(d.l2 < 1.01, "{holes} holes: L² {}", d.l2);
        assert_eq!(report.path, RefinePath::RefinedFromCoarse, "{report:?}");
        assert!(report.coarse.is_some());
    }
}

/// Where the decimated copy's Tutte start is degenerate, coarse to fine declines and the
/// chart takes the fine path (here a tube of 5 circumferences, whose fine Tutte start holds).
#[test]
fn a_tube_whose_copy_has_a_degenerate_tutte_start_takes_the_fine_path() {
    let mesh = open_tube(48, 240, 32.0);
    let loops = Topology::build(&mesh).unwrap().boundary_loops().to_vec();
    let mut uv = folded_tube_start(&mesh, 16.0);
    let mut options = RefineOptions::default();
    options.coarse_to_fine_from = 1000;
    let report = refine_chart(&mesh.positions, &mesh.triangles, &loops, &mut uv, &options).unwrap();
    assert!(report.before.flipped > 0);
    assert_eq!(report.path, RefinePath::RefinedFromTutte, "{report:?}");
    assert!(report.coarse.is_none());
    let d = distortion(&mesh.positions, &mesh.triangles, &uv, &mesh.triangles);
    assert_eq!((d.flipped, d.zero_area), (0, 0));
}
