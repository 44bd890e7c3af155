//! The multilevel eigen solve in the pipeline: the same map as the direct solve, the report
//! says which ran, and `Solver::Auto` falls back to the direct solve where the multilevel one
//! does not converge.

use alof::io::RawMesh;
use alof::shapes::bumpy_disk_with_holes;
use alof::{EigenMethod, Solver};
use alof::{Options, Parameterization, parameterize};

mod common;

fn run(mesh: &alof::mesh::TriMesh, options: &Options) -> Parameterization {
    parameterize(
        &RawMesh::from_triangles(mesh.positions.clone(), &mesh.triangles),
        options,
    )
    .unwrap()
}

fn with_solver(solver: Solver) -> Options {
    let mut options = Options::default();
    options.eigen.solver = solver;
    options.eigen.multilevel.coarsest = 2_000;
    options
}

#[test]
fn multilevel_and_direct_give_the_same_map_quality() {
    let mesh = bumpy_disk_with_holes(40_000, 3, 11);
    let ml = run(&mesh, &with_solver(Solver::Multilevel));
    let direct = run(&mesh, &with_solver(Solver::Direct));
    let (c, d) = (&ml.charts[0], &direct.charts[0]);
    assert_eq!(c.eigen_method, EigenMethod::Multilevel);
    assert_eq!(d.eigen_method, EigenMethod::ShiftInvertLanczos);
    assert!(c.eigen_levels.len() >= 3 && c.eigen_levels[0] == mesh.n_vertices());
    assert_eq!(c.eigen_level_iterations.len(), c.eigen_levels.len());
    assert!(d.eigen_levels.is_empty() && !c.eigen_fell_back && !c.eigen_fine_skipped);
    // The paper's map itself (before refinement) and the final one.
    for (a, b) in [
        (&c.distortion_raw, &d.distortion_raw),
        (&ml.distortion, &direct.distortion),
    ] {
        assert!(
            (a.l2 - b.l2).abs() < 1e-5 * b.l2,
            "L² {} against {}",
            a.l2,
            b.l2
        );
        assert!(
            (a.linf - b.linf).abs() < 1e-3 * b.linf,
            "L∞ {} against {}",
            a.linf,
            b.linf
        );
        assert_eq!(a.flipped, b.flipped);
    }
    assert_eq!(ml.distortion.flipped, 0);
}

#[test]
fn auto_falls_back_to_the_direct_solve_when_the_iteration_fails() {
    let mesh = bumpy_disk_with_holes(20_000, 2, 5);
    let mut auto = with_solver(Solver::Auto);
    auto.eigen.multilevel.from_vertices = 0;
    auto.eigen.multilevel.max_iterations = 1;
    let fell_back = run(&mesh, &auto);
    let direct = run(&mesh, &with_solver(Solver::Direct));
    let c = &fell_back.charts[0];
    assert!(c.eigen_fell_back);
    assert_eq!(c.eigen_method, EigenMethod::ShiftInvertLanczos);
    assert_eq!(
        fell_back.uv, direct.uv,
        "the fallback is the direct solve, bit for bit"
    );
    // Forced, the same failure is an error.
    let mut forced = auto.clone();
    forced.eigen.solver = Solver::Multilevel;
    let err = parameterize(
        &RawMesh::from_triangles(mesh.positions.clone(), &mesh.triangles),
        &forced,
    )
    .unwrap_err();
    assert!(err.to_string().contains("did not converge"), "{err}");
}

#[test]
fn auto_picks_the_solver_by_chart_size() {
    let options = Options::default();
    let e = &options.eigen;
    assert!(!Solver::Auto.multilevel_for(100_000, e));
    assert!(Solver::Auto.multilevel_for(e.multilevel.from_vertices, e));
    assert!(Solver::Multilevel.multilevel_for(5_000, e));
    assert!(
        !Solver::Multilevel.multilevel_for(50, e),
        "tiny charts stay dense"
    );
    assert!(!Solver::Direct.multilevel_for(10_000_000, e));
}

/// Where the refinement runs, the paper's map is only its start, so the multilevel solve skips
/// its finest level where the prolonged coarse map settles what the refinement does: it folds
/// (`bun_zipper.ply`, whose paper's map flips about half its triangles uncut, a third after its
/// seams: a refined Tutte map replaces it), or it is a fold-free, injective start that the
/// refinement polishes (the next test). Not where the paper's map is asked for
/// (`RefineMode::Off`).
#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn the_finest_level_is_skipped_only_where_the_refinement_replaces_its_map() {
    let mut options = with_solver(Solver::Multilevel);
    // The default hierarchy (35k -> 9k vertices): with a 2k coarsest level the forced
    // multilevel solve of the paper's map below does not converge in 40 iterations.
    options.eigen.multilevel.coarsest = alof::MultilevelOptions::default().coarsest;
    let raw = alof::io::read_path(&common::shared_meshes().join("bun_zipper.ply")).unwrap();
    let r = parameterize(&raw, &options).unwrap();
    let c = &r.charts[0];
    assert!(c.eigen_fine_skipped && !c.eigen_fell_back);
    assert!(c.distortion_raw.flipped * 4 > c.n_triangles);
    assert_eq!(c.eigen_level_iterations[0], 0);
    assert_eq!((r.distortion.flipped, r.distortion.zero_area), (0, 0));
    assert_eq!(
        r.overlaps.overlapping_pairs + r.overlaps.boundary_intersections,
        0
    );

    let mut paper = options.clone();
    paper.refine.mode = alof::refine::RefineMode::Off;
    let r = parameterize(&raw, &paper).unwrap();
    assert!(!r.charts[0].eigen_fine_skipped);
    assert!(r.charts[0].eigen_level_iterations[0] > 0);
}

/// The fold-free half of the test above, without shared meshes: a cap of 2.4 rad, whose
/// prolonged map is a fold-free start, skips the finest level and is refined from it; a nearly
/// flat disk, whose paper's map the refinement keeps as it is, does not skip it.
#[test]
fn the_finest_level_is_skipped_where_the_refinement_polishes_the_coarse_map() {
    // A 2k coarsest level, so that the 11k-vertex cap has levels to skip. Its prolonged map is
    // fold-free: refined from it, the map is as good as refined from the direct solve's (its
    // stretch excess L² − 1 within 1%: 0.12864 against 0.12835 when this was written).
    let cap = alof::shapes::spherical_cap(1.0, 2.4, 60);
    let polished = run(&cap, &with_solver(Solver::Multilevel));
    let c = &polished.charts[0];
    assert!(c.eigen_levels.len() >= 2);
    assert!(c.eigen_fine_skipped && c.eigen_level_iterations[0] == 0);
    assert_eq!(c.distortion_raw.flipped, 0);
    let refine = c.refine.as_ref().unwrap();
    assert_eq!(refine.path, alof::refine::RefinePath::RefinedFromPaper);
    assert!(refine.overlaps_prevented);
    let direct = run(&cap, &with_solver(Solver::Direct));
    let (a, b) = (&polished.distortion, &direct.distortion);
    assert_eq!((a.flipped, a.zero_area), (0, 0));
    assert_eq!(
        polished.overlaps.overlapping_pairs + polished.overlaps.boundary_intersections,
        0
    );
    assert!(
        (a.l2 - b.l2).abs() < 1e-2 * (b.l2 - 1.0),
        "L² {} against {} from the direct solve",
        a.l2,
        b.l2
    );

    // With ARAP, `Auto` may keep the start (judged by the symmetric Dirichlet energy): the
    // finest level is solved.
    let mut arap = with_solver(Solver::Multilevel);
    arap.refine.energy = alof::refine::Energy::Arap;
    let kept = run(&cap, &arap);
    assert!(!kept.charts[0].eigen_fine_skipped);
    assert!(kept.charts[0].eigen_level_iterations[0] > 0);

    // A nearly flat disk: its paper's map is kept as it is, so its finest level is solved.
    let flat = run(
        &bumpy_disk_with_holes(40_000, 3, 11),
        &with_solver(Solver::Multilevel),
    );
    let c = &flat.charts[0];
    assert!(!c.eigen_fine_skipped && c.eigen_level_iterations[0] > 0);
    assert_eq!(
        c.refine.as_ref().unwrap().path,
        alof::refine::RefinePath::NearIsometric
    );
}

/// A cap of 2.9 rad (nearly a sphere, rotationally symmetric) has a double λ₂ = λ₃. Its
/// principal-axis coordinates, the start of both solvers, lie in two symmetry classes of B
/// only (one is the axis); from them alone the direct solve's Krylov space missed the second
/// copy and paired λ₂ with the next class's eigenvalue, a map that flipped half the
/// triangles. The random part of the start (`START_NOISE` in `align/eigen.rs`) and the
/// multilevel block's random guard vector both find the pair.
#[test]
fn both_solvers_find_both_copies_of_a_double_eigenvalue() {
    let cap = alof::shapes::spherical_cap(1.0, 2.9, 60);
    let mut options = with_solver(Solver::Direct);
    options.refine.mode = alof::refine::RefineMode::Off;
    let direct = run(&cap, &options);
    options.eigen.solver = Solver::Multilevel;
    let ml = run(&cap, &options);
    for r in [&direct, &ml] {
        let c = &r.charts[0];
        let [l2, l3] = c.eigenvalues;
        assert!(
            (l3 - l2).abs() <= 1e-6 * l2,
            "{:?}: {l2:e} {l3:e}",
            c.eigen_method
        );
        assert!(
            c.next_eigenvalue.is_some_and(|l4| l4 > 1.5 * l3),
            "{:?}",
            c.next_eigenvalue
        );
        assert_eq!(c.distortion_raw.flipped, 0, "{:?}", c.eigen_method);
    }
    let (a, b) = (direct.charts[0].eigenvalues[0], ml.charts[0].eigenvalues[0]);
    assert!((a - b).abs() <= 1e-6 * a, "direct {a:e}, multilevel {b:e}");
}
