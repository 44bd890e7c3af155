//! `alof::atlas` (issue 16): any mesh in — closed, with handles, non-manifold, several parts,
//! zero-area faces — a valid packed atlas out. Each test asserts the properties of a usable
//! atlas (no flip, no zero-area triangle, no overlap within or between charts, the padding
//! kept on the texel grid, every UV in [0, 1]²), not a recorded figure.

use alof::io::RawMesh;
use alof::mesh::TriMesh;
use alof::shapes::{grid, torus, uv_sphere};
use alof::{Atlas, AtlasOptions, Error, TexelOptions, atlas};

fn raw(mesh: &TriMesh) -> RawMesh {
    RawMesh::from_triangles(mesh.positions.clone(), &mesh.triangles)
}

/// Several meshes side by side as one (vertex numbers offset), each moved by `shift · i`
/// along x.
fn side_by_side(meshes: &[TriMesh], shift: f64) -> TriMesh {
    let mut all = TriMesh {
        positions: Vec::new(),
        triangles: Vec::new(),
    };
    for (i, m) in meshes.iter().enumerate() {
        let base = all.positions.len() as u32;
        all.positions.extend(
            m.positions
                .iter()
                .map(|p| [p[0] + shift * i as f64, p[1], p[2]]),
        );
        all.triangles
            .extend(m.triangles.iter().map(|t| t.map(|v| v + base)));
    }
    all
}

/// Asserts what makes an atlas usable, and returns it.
fn assert_valid(name: &str, a: Atlas) -> Atlas {
    let d = &a.map.distortion;
    assert_eq!(d.flipped, 0, "{name}: flipped triangles");
    assert_eq!(d.zero_area, 0, "{name}: zero-area triangles");
    assert_eq!(a.map.overlaps.overlapping_pairs, 0, "{name}: overlaps");
    assert_eq!(
        a.map.overlaps.boundary_intersections, 0,
        "{name}: boundary intersections"
    );
    assert!(a.padding_check.is_ok(), "{name}: {:?}", a.padding_check);
    assert!(
        a.map.triangle_has_uv.iter().all(|&h| h),
        "{name}: every triangle charted"
    );
    for p in &a.map.uv {
        assert!(
            (0.0..=1.0).contains(&p[0]) && (0.0..=1.0).contains(&p[1]),
            "{name}: UV {p:?} outside the unit square"
        );
    }
    assert_eq!(a.packing.rotations.len(), a.map.charts.len());
    assert!(
        a.packing.utilization > 0.0 && a.packing.utilization <= 1.0,
        "{name}: utilization {}",
        a.packing.utilization
    );
    a
}

#[test]
fn a_flat_sheet_is_one_chart_kept_isometric() {
    let mesh = grid(20, 10, 2.0, 1.0);
    let a = assert_valid(
        "sheet",
        atlas(&raw(&mesh), &AtlasOptions::default()).unwrap(),
    );
    assert_eq!(a.map.charts.len(), 1);
    assert_eq!(a.splits, 0);
    assert!(a.seam_length == 0.0, "seams {}", a.seam_length);
    assert!(a.map.distortion.l2 < 1.0 + 1e-9, "{}", a.map.distortion.l2);
    // One chart at the largest density: its long side spans nearly the whole atlas.
    assert!(a.packing.utilization > 0.4, "{}", a.packing.utilization);
}

#[test]
fn a_sphere_is_split_into_charts_within_the_stretch_bound() {
    let mesh = uv_sphere(1.0, 48, 24);
    let options = AtlasOptions::default();
    let a = assert_valid("sphere", atlas(&raw(&mesh), &options).unwrap());
    assert!(a.map.charts.len() >= 2, "a closed surface needs a seam");
    assert!(a.splits >= 1);
    assert!(a.seam_length > 0.0);
    // Every chart big enough to be split meets the bound.
    for (i, c) in a.map.charts.iter().enumerate() {
        if c.n_triangles >= alof::atlas::MIN_SPLIT_TRIANGLES {
            assert!(
                c.distortion.l2 <= options.max_stretch,
                "chart {i}: L² {}",
                c.distortion.l2
            );
        }
    }
    assert!(a.map.distortion.l2 <= options.max_stretch);
}

#[test]
fn a_torus_with_its_handle_gets_a_valid_atlas() {
    let mesh = torus(2.0, 0.7, 48, 24);
    let a = assert_valid(
        "torus",
        atlas(&raw(&mesh), &AtlasOptions::default()).unwrap(),
    );
    assert!(a.map.charts.len() >= 2);
}

#[test]
fn non_manifold_parts_and_zero_area_faces_are_charted() {
    // Three sheets on one edge (non-manifold), a closed sphere, and a closed sphere with
    // zero-area faces (a degenerate fan squashed onto a point), side by side.
    let mut fin = grid(6, 6, 1.0, 1.0);
    // Two more sheets hinged on the first sheet's edge y = 0 (its vertices 0..=6), one going
    // down in z, one along −y: three faces on each hinge edge.
    for dir in [[0.0, -1.0], [-1.0, 0.0]] {
        let n = fin.positions.len() as u32;
        let sheet = grid(6, 3, 1.0, 0.5);
        fin.positions.extend(
            sheet
                .positions
                .iter()
                .map(|p| [p[0], dir[0] * p[1], dir[1] * p[1]]),
        );
        fin.triangles.extend(
            sheet
                .triangles
                .iter()
                // Row 0 of the sheet is the hinge: the first sheet's vertices.
                .map(|t| t.map(|v| if v <= 6 { v } else { v + n })),
        );
    }
    let mut squashed = uv_sphere(0.4, 12, 8);
    squashed.positions[0] = squashed.positions[1];
    let mesh = side_by_side(&[fin, uv_sphere(0.4, 12, 8), squashed], 3.0);
    let a = assert_valid(
        "parts",
        atlas(&raw(&mesh), &AtlasOptions::default()).unwrap(),
    );
    let r = &a.map.mesh.report;
    assert!(r.nonmanifold_edges_cut > 0, "{r:?}");
    assert!(r.zero_area_triangles > 0, "{r:?}");
    assert!(a.map.charts.len() >= 4);
}

#[test]
fn the_atlas_is_deterministic() {
    let mesh = side_by_side(&[uv_sphere(1.0, 24, 12), torus(1.0, 0.4, 24, 12)], 4.0);
    let one = atlas(&raw(&mesh), &AtlasOptions::default()).unwrap();
    let two = atlas(&raw(&mesh), &AtlasOptions::default()).unwrap();
    assert_eq!(one.map.uv.len(), two.map.uv.len());
    for (p, q) in one.map.uv.iter().zip(&two.map.uv) {
        assert_eq!(p[0].to_bits(), q[0].to_bits());
        assert_eq!(p[1].to_bits(), q[1].to_bits());
    }
}

#[test]
fn a_density_that_does_not_fit_is_an_error_naming_what_to_do() {
    let mesh = uv_sphere(1.0, 24, 12);
    let mut options = AtlasOptions::default();
    options.packing = TexelOptions::default()
        .with_resolution(64)
        .with_texels_per_unit(Some(1000.0));
    match atlas(&raw(&mesh), &options) {
        Err(e @ Error::Packing(_)) => {
            let text = e.to_string();
            assert!(text.contains("resolution"), "{text}");
            assert!(e.is_bad_input());
        }
        other => panic!(
            "expected a packing error, got {:?}",
            other.map(|a| a.splits)
        ),
    }
}

#[test]
fn padding_is_kept_at_the_resolution_asked_for() {
    let mesh = side_by_side(
        &[
            uv_sphere(1.0, 24, 12),
            uv_sphere(0.5, 16, 8),
            torus(1.0, 0.3, 24, 12),
        ],
        4.0,
    );
    for (resolution, padding) in [(256, 0), (512, 4), (1024, 8)] {
        let mut options = AtlasOptions::default();
        options.packing = TexelOptions::default()
            .with_resolution(resolution)
            .with_padding(padding);
        let a = assert_valid(
            &format!("{resolution}/{padding}"),
            atlas(&raw(&mesh), &options).unwrap(),
        );
        assert_eq!(a.packing.resolution, resolution);
        assert_eq!(a.packing.padding, padding);
    }
}

mod common;

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn every_shared_mesh_gets_a_valid_atlas_within_the_stretch_bound() {
    let dir = common::shared_meshes();
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "MANIFEST.md")
        .collect();
    names.sort();
    assert!(names.len() >= 15, "the corpus: {names:?}");
    let options = AtlasOptions::default();
    for name in names {
        let raw = alof::io::read_path(&dir.join(&name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let a = atlas(&raw, &options).unwrap_or_else(|e| panic!("{name}: {e}"));
        eprintln!(
            "{name:<22} charts {:>4} L2 {:.4} Linf {:.3} utilization {:.3} seams {:.4}",
            a.map.charts.len(),
            a.map.distortion.l2,
            a.map.distortion.linf,
            a.packing.utilization,
            a.seam_length
        );
        let a = assert_valid(&name, a);
        assert!(
            a.map.distortion.l2 <= options.max_stretch,
            "{name}: L² {}",
            a.map.distortion.l2
        );
        // The one known exception: a 12-triangle chart around a sliver of 42400-IDGH.stl (L∞
        // 4.75) that only a single-triangle chart would bring under the bound.
        if name != "42400-IDGH.stl" {
            assert!(
                a.map.distortion.linf <= options.max_stretch_inf,
                "{name}: L∞ {}",
                a.map.distortion.linf
            );
        }
    }
}

/// The merges after the splits (`atlas/merge.rs`) on `42400-IDGH.stl` (genus 10, many splits):
/// fewer charts and shorter seams than without them, every merged chart within both bounds
/// (the whole map's L∞ stays that of the one sliver chart the splits leave).
#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn merging_after_the_splits_leaves_fewer_charts_and_shorter_seams() {
    let raw = alof::io::read_path(&common::shared_meshes().join("42400-IDGH.stl")).unwrap();
    // The packing cuts off in both, so that the charts are those of the splits and merges.
    let mut options = AtlasOptions::default();
    options.compact = false;
    let merged = atlas(&raw, &options).unwrap();
    let mut no_merge = options.clone();
    no_merge.merge = false;
    let split = atlas(&raw, &no_merge).unwrap();
    let (m, s) = (merged.map.charts.len(), split.map.charts.len());
    eprintln!(
        "charts {s} -> {m} ({} merges), seams {:.1} -> {:.1}, L2 {:.4} -> {:.4}, Linf {:.3} -> {:.3}",
        merged.merges,
        split.seam_length,
        merged.seam_length,
        split.map.distortion.l2,
        merged.map.distortion.l2,
        split.map.distortion.linf,
        merged.map.distortion.linf
    );
    assert_eq!(split.merges, 0);
    assert_eq!(m + merged.merges, s, "each merge removes one chart");
    assert!(merged.merges >= 10, "{} merges", merged.merges);
    assert!(merged.seam_length < 0.95 * split.seam_length);
    assert_eq!(merged.splits, split.splits);
    let merged = assert_valid("42400-IDGH.stl", merged);
    assert!(merged.map.distortion.l2 <= 1.03);
    // The whole map's L∞ is the sliver chart's in both, up to the area normalisation over all
    // charts, which the merged charts' refined maps move in the 4th digit.
    assert!(
        merged.map.distortion.linf <= split.map.distortion.linf * (1.0 + 1e-3),
        "L∞ {} against {}",
        merged.map.distortion.linf,
        split.map.distortion.linf
    );
}

/// The packing cuts (`atlas/compact.rs`) on `plane_holes.obj` (three airliner-shaped charts
/// with wings, tails and rows of window holes): a far denser atlas than without them, the
/// same stretch on every triangle (the pieces keep their UVs, and the whole map's figures are
/// area-normalised), and still valid.
#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn packing_cuts_pack_denser_at_the_same_stretch() {
    let raw = alof::io::read_path(&common::shared_meshes().join("plane_holes.obj")).unwrap();
    let cut = atlas(&raw, &AtlasOptions::default()).unwrap();
    let mut whole = AtlasOptions::default();
    whole.compact = false;
    let whole = atlas(&raw, &whole).unwrap();
    eprintln!(
        "charts {} -> {}, utilization {:.3} -> {:.3}, seams {:.1} -> {:.1}",
        whole.map.charts.len(),
        cut.map.charts.len(),
        whole.packing.utilization,
        cut.packing.utilization,
        whole.seam_length,
        cut.seam_length
    );
    assert_eq!(whole.packing_cuts, 0);
    assert_eq!(
        cut.map.charts.len(),
        whole.map.charts.len() + cut.packing_cuts
    );
    assert!(cut.packing_cuts >= 3, "{} packing cuts", cut.packing_cuts);
    assert!(
        cut.packing.utilization > whole.packing.utilization + 0.2,
        "utilization {} against {}",
        cut.packing.utilization,
        whole.packing.utilization
    );
    assert!(cut.seam_length > whole.seam_length);
    let (c, w) = (&cut.map.distortion, &whole.map.distortion);
    assert!(
        (c.l2 - w.l2).abs() <= 1e-9 * w.l2,
        "L² {} against {}",
        c.l2,
        w.l2
    );
    assert!(
        (c.linf - w.linf).abs() <= 1e-9 * w.linf,
        "L∞ {} against {}",
        c.linf,
        w.linf
    );
    assert_valid("plane_holes.obj", cut);
}

/// `AtlasOptions::seam_weight` prices the packing cuts' seams: a weight no cut's gain can pay
/// for (each gain is at most 1, each seam at least one edge long) gives the atlas without
/// cuts, and so do the weights that mean no cut (negative, NaN, infinite); a free seam (0) cuts at least as much as the default weight on `plane_holes.obj`,
/// whose default atlas already cuts (measured, not a theorem: the two weights choose other
/// cuts, and the later rounds cut other pieces).
#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn the_seam_weight_prices_the_packing_cuts() {
    let raw = alof::io::read_path(&common::shared_meshes().join("plane_holes.obj")).unwrap();
    let with = |w: f64| {
        let mut o = AtlasOptions::default();
        o.seam_weight = w;
        atlas(&raw, &o).unwrap()
    };
    let mut whole = AtlasOptions::default();
    whole.compact = false;
    let whole = atlas(&raw, &whole).unwrap();
    let priced_out = with(1e12);
    assert_eq!(priced_out.packing_cuts, 0);
    assert_eq!(priced_out.map.charts.len(), whole.map.charts.len());
    assert_eq!(priced_out.packing.utilization, whole.packing.utilization);
    assert_eq!(priced_out.map.uv, whole.map.uv);
    for w in [-1.0, f64::NAN, f64::INFINITY] {
        let none = with(w);
        assert_eq!(none.packing_cuts, 0, "weight {w}");
        assert_eq!(none.map.uv, whole.map.uv, "weight {w}");
    }
    let (free, default) = (with(0.0), with(alof::atlas::SEAM_WEIGHT));
    eprintln!(
        "packing cuts: weight 0 {} ({} charts, utilization {:.3}), default {} ({}, {:.3})",
        free.packing_cuts,
        free.map.charts.len(),
        free.packing.utilization,
        default.packing_cuts,
        default.map.charts.len(),
        default.packing.utilization
    );
    assert!(default.packing_cuts >= 3, "{}", default.packing_cuts);
    assert!(free.packing_cuts >= default.packing_cuts);
    assert_valid("plane_holes.obj (seam weight 0)", free);
}

#[test]
fn a_bound_no_chart_can_meet_ends_in_small_valid_charts() {
    // L² ≤ 1 exactly is out of reach for any curved chart: every part of 64 triangles or more
    // is split, down to the size and depth bounds, and the run still ends with a valid atlas.
    let mesh = uv_sphere(1.0, 32, 16);
    let mut options = AtlasOptions::default();
    options.max_stretch = 1.0;
    let a = assert_valid("sphere at 1.0", atlas(&raw(&mesh), &options).unwrap());
    let largest = a.map.charts.iter().map(|c| c.n_triangles).max().unwrap();
    assert!(
        largest < 2 * alof::atlas::MIN_SPLIT_TRIANGLES,
        "a chart of {largest} triangles was not split"
    );
}

/// A steep cone of 3 triangles (apex 1 over the thin triangle 0, 2, 5) with a fan of 2 more
/// on one side: every split by normals or by distance leaves a single triangle, and no
/// flattening of the cone is near an isometry. The atlas cuts it into a fan without an
/// interior vertex and a pair (both isometric), within the L∞ bound, with no
/// single-triangle chart.
#[test]
fn a_steep_cone_is_split_within_the_linf_bound() {
    let mesh = TriMesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [0.5, 0.02, 1.0],
            [1.0, 0.0, 0.0],
            [0.5, -0.8, 0.0],
            [-0.5, -0.5, 0.0],
            [0.5, 0.05, 0.0],
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [5, 1, 0], [2, 1, 5]],
    };
    let a = assert_valid(
        "steep cone",
        atlas(&raw(&mesh), &AtlasOptions::default()).unwrap(),
    );
    // Both pieces unfold isometrically (2.52 without the pair candidates: the split by
    // distance keeps the cone whole, in a piece too small to split again).
    assert!(
        a.map.distortion.linf < 1.0 + 1e-6,
        "L∞ {}",
        a.map.distortion.linf
    );
    assert!(a.map.charts.iter().all(|c| c.n_triangles >= 2));
}
