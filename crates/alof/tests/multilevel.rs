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
/// refinement polishes (a cap of 2.4 rad). Not where the paper's map is asked for
/// (`RefineMode::Off`), nor where the refinement would keep it as it is (a nearly flat disk).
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
