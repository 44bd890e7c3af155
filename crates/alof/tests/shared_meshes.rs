//! Every file in `../shared/meshes` is either parameterized or rejected with a clear error, and
//! the quality targets of the paper's method hold where it is expected to work.
//!
//! The corpus lives beside the repository, not in it. Where it is missing the tests are
//! ignored (see `common::shared_meshes`); with `ALOF_REQUIRE_MESHES=1` (as `.ci/run` sets) the build
//! fails instead.

use alof::mesh::CleanOptions;
use alof::{Error, Options, parameterize};

mod common;

use common::shared_meshes;

/// What a file must give with the default options.
enum Expect {
    /// Parameterized; `Some((max L², max flips))` where a quality target applies.
    Ok(Option<(f64, usize)>),
    /// A non-manifold edge error (bad input).
    NonManifold,
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn every_shared_mesh_is_parameterized_or_rejected_clearly() {
    let dir = shared_meshes();
    use Expect::*;
    let cases = [
        ("hole_capsule.off", Ok(None)),
        ("bun_zipper_res4.ply", NonManifold),
        ("beetle.obj", NonManifold),
        // Targets after refinement: at or below libigl SLIM / Blender Minimum Stretch as
        // measured independently (face_holes SLIM 1.0040, AcrossRiver SLIM 1.0001, camelhead
        // Blender 1.396, face.obj SLIM 1.087; AcrossRiver: 1.0001 at 4 decimals).
        ("face_holes.off", Ok(Some((1.0045, 0)))),
        ("beetle.off", Ok(None)),
        ("plane_holes.obj", Ok(None)),
        ("camelhead.off", Ok(Some((1.396, 0)))),
        ("human_neutral.obj", Ok(Some((1.08, 0)))),
        ("AcrossRiver.stl.gz", Ok(Some((1.00015, 0)))),
        ("face.obj", Ok(Some((1.087, 0)))),
        ("bifurcation.off", Ok(None)),
        ("bun_zipper.ply", Ok(None)),
        ("42400-IDGH.stl", Ok(None)),
        ("turbineblade.ply", Ok(None)),
        ("motorBike.obj.gz", NonManifold),
    ];
    let mut listed = 0;
    for (name, expect) in cases {
        let path = dir.join(name);
        let raw = alof::io::read_path(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        listed += 1;
        let result = parameterize(&raw, &Options::default());
        match (expect, result) {
            (Ok(target), Result::Ok(r)) => {
                let d = &r.distortion;
                eprintln!(
                    "{name:<22} V {:>6} T {:>6} charts {} L2 {:.4} Linf {:.3} flipped {}",
                    r.mesh.mesh.n_vertices(),
                    r.mesh.mesh.n_triangles(),
                    r.charts.len(),
                    d.l2,
                    d.linf,
                    d.flipped
                );
                assert!(d.l2.is_finite() && d.l2 >= 1.0, "{name}: L2 {}", d.l2);
                // The default output is fold-free on every open manifold mesh.
                assert_eq!(
                    (d.flipped, d.zero_area),
                    (0, 0),
                    "{name}: flipped / zero-area"
                );
                for c in &r.charts {
                    let refine = c.refine.as_ref().expect("refinement report");
                    // Where the refined map was kept, it lowered the energy minimised.
                    if let (Some(a), Some(b)) =
                        (refine.energy_history.first(), refine.energy_history.last())
                    {
                        assert!(b <= a, "{name}: energy {a} -> {b}");
                    }
                }
                assert!(
                    r.uv.iter().all(|p| p[0].is_finite() && p[1].is_finite()),
                    "{name}"
                );
                // Valid means globally injective: no overlap at all, by the check of
                // `alof metrics`, which the report carries.
                let o = alof::metrics::overlaps(&r.uv, &r.mesh.mesh.triangles);
                assert_eq!(
                    (o.overlapping_pairs, o.boundary_intersections),
                    (0, 0),
                    "{name}: overlaps"
                );
                assert_eq!(
                    (
                        r.overlaps.overlapping_pairs,
                        r.overlaps.boundary_intersections
                    ),
                    (0, 0),
                    "{name}: reported overlaps"
                );
                for c in &r.charts {
                    let scale = c.mean_diag_b;
                    assert!(
                        c.residuals[0] < 1e-8 * scale && c.residuals[1] < 1e-8 * scale,
                        "{name}: residuals {:?}",
                        c.residuals
                    );
                }
                if let Some((max_l2, max_flips)) = target {
                    assert!(d.l2 <= max_l2, "{name}: L2 {} > {max_l2}", d.l2);
                    assert!(d.flipped <= max_flips, "{name}: {} flipped", d.flipped);
                }
            }
            (NonManifold, Err(e @ Error::NonManifoldEdge { .. })) => {
                eprintln!("{name:<22} rejected: {e}");
                assert!(e.is_bad_input());
            }
            (_, Result::Ok(_)) => panic!("{name}: parameterized, but an error was expected"),
            (_, Err(e)) => panic!("{name}: unexpected error: {e}"),
        }
    }
    assert_eq!(listed, 15);
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn non_manifold_and_multi_component_files_work_with_the_options() {
    let dir = shared_meshes();
    let mut clean = CleanOptions::default();
    clean.cut_nonmanifold = true;
    let options = Options::default()
        .with_clean(clean.clone())
        .with_skip_closed(true);
    for name in ["bun_zipper_res4.ply", "beetle.obj", "human_neutral.obj"] {
        let raw = alof::io::read_path(&dir.join(name)).unwrap();
        let r = parameterize(&raw, &options).unwrap_or_else(|e| panic!("{name}: {e}"));
        eprintln!(
            "{name:<22} (cut, skip closed) charts {} skipped {} L2 {:.4} flipped {}",
            r.charts.len(),
            r.skipped_closed.len(),
            r.distortion.l2,
            r.distortion.flipped
        );
        assert!(r.distortion.l2.is_finite());
        // Fold-free everywhere: human_neutral's body (a uniform Tutte start of a body with
        // one small hole underflows) gets seams, its closed eyeballs are cut open.
        assert_eq!(
            (r.distortion.flipped, r.distortion.zero_area),
            (0, 0),
            "{name}"
        );
    }
    // Without skipping: bun_zipper_res4's closed-looking pieces (a boundary that is a slit of
    // coincident vertices) are split into charts, nothing is left out.
    let raw = alof::io::read_path(&dir.join("bun_zipper_res4.ply")).unwrap();
    let r = parameterize(&raw, &Options::default().with_clean(clean.clone())).unwrap();
    assert_eq!(r.skipped_closed.len(), 0);
    assert_eq!((r.distortion.flipped, r.distortion.zero_area), (0, 0));
    let o = alof::metrics::overlaps(&r.uv, &r.mesh.mesh.triangles);
    assert_eq!((o.overlapping_pairs, o.boundary_intersections), (0, 0));
    // human_neutral: the body is open, the two eyeballs are closed: cut open by default,
    // skipped without cutting.
    let raw = alof::io::read_path(&dir.join("human_neutral.obj")).unwrap();
    let r = parameterize(&raw, &options).unwrap();
    assert_eq!((r.charts.len(), r.skipped_closed.len()), (3, 0));
    let closed: Vec<bool> = r
        .charts
        .iter()
        .map(|c| c.cut.as_ref().is_some_and(|k| k.closed))
        .collect();
    assert_eq!(closed, [false, true, true]);
    // Without cutting, the body has no valid map (its Tutte start underflows and untangling
    // fails): an error naming the component, not a folded map written with exit 0.
    let off = options.clone().with_cut(alof::cut::CutMode::Off);
    match parameterize(&raw, &off) {
        Err(Error::DegenerateChart {
            component: 0,
            flipped,
            ..
        }) => assert!(flipped > 0),
        other => panic!("human_neutral.obj uncut: expected DegenerateChart, got {other:?}"),
    }
}

/// motorBike.obj.gz: 32 components after cutting its non-manifold edges, 6 of them with
/// handles (genus 1 to 13), 2 closed. Every chart comes out fold-free and overlap-free, the
/// handles cut.
#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn motorbike_handles_are_cut_and_every_chart_is_fold_free() {
    let dir = shared_meshes();
    let raw = alof::io::read_path(&dir.join("motorBike.obj.gz")).unwrap();
    let mut clean = CleanOptions::default();
    clean.cut_nonmanifold = true;
    let r = parameterize(&raw, &Options::default().with_clean(clean)).unwrap();
    let d = &r.distortion;
    eprintln!(
        "motorBike.obj.gz charts {} L2 {:.4} Linf {:.3} flipped {} zero-area {}",
        r.charts.len(),
        d.l2,
        d.linf,
        d.flipped,
        d.zero_area
    );
    assert_eq!((d.flipped, d.zero_area), (0, 0));
    // Overlap-free too: the chart that no seam made injective is split in two.
    let o = alof::metrics::overlaps(&r.uv, &r.mesh.mesh.triangles);
    assert_eq!((o.overlapping_pairs, o.boundary_intersections), (0, 0));
    let mut genera: Vec<usize> = r
        .charts
        .iter()
        .filter_map(|c| c.cut.as_ref().map(|k| (c.component, k.genus)))
        .collect::<std::collections::BTreeMap<_, _>>()
        .into_values()
        .filter(|&g| g > 0)
        .collect();
    genera.sort_unstable();
    assert_eq!(genera, [1, 1, 1, 3, 3, 13]);
    assert!(d.l2 < 1.2, "L2 {}", d.l2);
}

/// hole_capsule.off: refined from its Tutte start without the scaffold its map overlaps
/// itself (6 triangle pairs, 2 boundary intersections measured); with it (the default), not
/// at all, and at no more than 1% more L².
#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn the_scaffold_removes_the_overlaps_of_hole_capsule() {
    let dir = shared_meshes();
    let raw = alof::io::read_path(&dir.join("hole_capsule.off")).unwrap();
    let count = |prevent: bool| {
        let mut options = Options::default();
        options.refine.prevent_overlaps = prevent;
        let r = parameterize(&raw, &options).unwrap();
        assert_eq!((r.distortion.flipped, r.distortion.zero_area), (0, 0));
        let o = alof::metrics::overlaps(&r.uv, &r.mesh.mesh.triangles);
        let prevented = r.charts[0].refine.as_ref().unwrap().overlaps_prevented;
        (
            o.overlapping_pairs + o.boundary_intersections,
            prevented,
            r.distortion.l2,
        )
    };
    let (free, free_flag, free_l2) = count(false);
    let (bounded, flag, l2) = count(true);
    assert!(free > 0 && !free_flag, "{free} {free_flag}");
    assert_eq!((bounded, flag), (0, true));
    assert!(l2 <= free_l2 * 1.01, "{l2} vs {free_l2}");
}

/// `bifurcation.off` (a vessel of two loops once cut): its copy's refined boundary presses
/// against itself, the boundary carried freely crosses it, and the map carried with its
/// boundary on the copy's is refined to the fine Tutte path's L², fold-free and overlap-free.
#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn bifurcation_is_carried_from_its_copy_with_the_boundary_on_the_copys() {
    use alof::refine::RefinePath;
    let dir = shared_meshes();
    let raw = alof::io::read_path(&dir.join("bifurcation.off")).unwrap();
    let run = |from: usize| {
        let mut options = Options::default();
        options.refine.coarse_to_fine_from = from;
        let r = parameterize(&raw, &options).unwrap();
        assert_eq!((r.distortion.flipped, r.distortion.zero_area), (0, 0));
        let o = alof::metrics::overlaps(&r.uv, &r.mesh.mesh.triangles);
        assert_eq!((o.overlapping_pairs, o.boundary_intersections), (0, 0));
        assert_eq!(r.charts.len(), 1);
        (r.charts[0].refine.clone().unwrap(), r.distortion.l2)
    };
    let (coarse, l2) = run(10_000);
    let (fine, fine_l2) = run(usize::MAX);
    assert_eq!(coarse.path, RefinePath::RefinedFromCoarse, "{coarse:?}");
    assert_eq!(fine.path, RefinePath::RefinedFromTutte, "{fine:?}");
    let copy = coarse.coarse.as_ref().unwrap();
    assert!(copy.boundary_on_copy, "{copy:?}");
    assert!(coarse.iterations > 0);
    assert!(
        l2 <= fine_l2 * 1.005,
        "L² {l2} against {fine_l2} on the fine path"
    );
}
