//! End-to-end tests of the paper's method against analytic answers: flat meshes come back as a
//! similarity of themselves, developable patches as isometries, the 10:1 rectangle keeps its
//! aspect, and the result is invariant under rigid motion, scale and relabelling.

mod common;
use common::similarity_error;

use alof::io::RawMesh;
use alof::mesh::TriMesh;
use alof::shapes::{
    cone_patch, cylinder_patch, flat_irregular, grid, spherical_cap, twisted_strip,
};
use alof::{Options, Parameterization, UvScale, parameterize};

fn run(mesh: &TriMesh, options: &Options) -> Parameterization {
    parameterize(
        &RawMesh::from_triangles(mesh.positions.clone(), &mesh.triangles),
        options,
    )
    .unwrap()
}

fn surface() -> Options {
    Options::default().with_uv_scale(UvScale::Surface)
}

fn xy(mesh: &TriMesh) -> Vec<[f64; 2]> {
    mesh.positions.iter().map(|p| [p[0], p[1]]).collect()
}

#[test]
fn flat_irregular_mesh_with_holes_comes_back_as_a_similarity() {
    for (holes, seed) in [(0, 1), (3, 2)] {
        let mesh = flat_irregular(64, 48, holes, seed);
        let result = run(&mesh, &Options::default());
        assert_eq!(result.charts[0].boundary_loops, 1 + holes);
        let err = similarity_error(&result.uv, &xy(&mesh));
        assert!(err <= 1e-8, "holes {holes}: similarity error {err:e}");
        let d = &result.distortion;
        assert!((d.l2 - 1.0).abs() < 1e-8 && d.flipped == 0, "{d:?}");
    }
}

#[test]
fn small_flat_mesh_on_the_dense_path_is_a_similarity_too() {
    let mesh = flat_irregular(16, 16, 0, 5);
    let result = run(&mesh, &Options::default());
    assert!(similarity_error(&result.uv, &xy(&mesh)) <= 1e-8);
}

#[test]
fn developable_patches_come_back_as_isometries() {
    let cylinder = cylinder_patch(1.0, 2.5, 1.5, 40, 20);
    let cone = cone_patch(0.6, 0.5, 2.0, 2.0, 40, 20);
    for (name, mesh) in [("cylinder", cylinder), ("cone", cone)] {
        let result = run(&mesh, &surface());
        let d = &result.distortion;
        assert!(d.l2 <= 1.001, "{name}: L2 {}", d.l2);
        assert!(d.linf <= 1.001, "{name}: Linf {}", d.linf);
        assert_eq!(d.flipped, 0, "{name}");
    }
}

#[test]
fn ten_to_one_rectangle_keeps_its_aspect_only_with_the_correction() {
    let mesh = grid(100, 10, 10.0, 1.0);
    let corrected = run(&mesh, &Options::default());
    assert!(
        corrected.distortion.l2 <= 1.0001,
        "corrected L2 {}",
        corrected.distortion.l2
    );
    let raw = run(&mesh, &Options::default().with_raw(true));
    // The paper's normalisation ‖u‖ = ‖v‖ = 1 squashes it towards a square.
    assert!(raw.distortion.l2 > 1.5, "raw L2 {}", raw.distortion.l2);
    assert!(similarity_error(&corrected.uv, &xy(&mesh)) <= 1e-8);
}

#[test]
fn invariant_under_rigid_motion_scale_and_relabelling() {
    let mesh = spherical_cap(1.0, 1.1, 12);
    let base = run(&mesh, &surface());
    // Rotation about a tilted axis, translation, scale 1e3.
    let (c, s) = (0.3f64.cos(), 0.3f64.sin());
    let moved = TriMesh {
        positions: mesh
            .positions
            .iter()
            .map(|p| {
                [
                    1e3 * (c * p[0] - s * p[2]) + 5.0,
                    1e3 * p[1] - 2.0,
                    1e3 * (s * p[0] + c * p[2]) + 1.0,
                ]
            })
            .collect(),
        triangles: mesh.triangles.clone(),
    };
    let moved_result = run(&moved, &surface());
    assert!(similarity_error(&moved_result.uv, &base.uv) <= 1e-8);
    assert!((moved_result.distortion.l2 - base.distortion.l2).abs() < 1e-9);
    // Relabel vertices by a fixed permutation (reverse) and rotate each triangle's corners.
    let n = mesh.n_vertices();
    let perm = |v: u32| (n as u32 - 1) - v;
    let mut positions = vec![[0.0; 3]; n];
    for (v, p) in mesh.positions.iter().enumerate() {
        positions[perm(v as u32) as usize] = *p;
    }
    let relabelled = TriMesh {
        positions,
        triangles: mesh
            .triangles
            .iter()
            .rev()
            .map(|&[a, b, c]| [perm(b), perm(c), perm(a)])
            .collect(),
    };
    let r = run(&relabelled, &surface());
    let back: Vec<[f64; 2]> = (0..n).map(|v| r.uv[perm(v as u32) as usize]).collect();
    assert!(
        similarity_error(&back, &base.uv) <= 1e-7,
        "{}",
        similarity_error(&back, &base.uv)
    );
}

#[test]
fn same_input_gives_bit_identical_output() {
    let mesh = twisted_strip(120, 8, 0.5);
    let a = run(&mesh, &Options::default());
    let b = run(&mesh, &Options::default());
    assert_eq!(a.uv, b.uv);
}

#[test]
fn uv_fit_the_unit_square_and_triangles_are_ccw() {
    let mesh = twisted_strip(120, 8, 0.5);
    let r = run(&mesh, &Options::default());
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &r.uv {
        for c in 0..2 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    assert!(lo[0].abs() < 1e-12 && lo[1].abs() < 1e-12);
    assert!((hi[0].max(hi[1]) - 1.0).abs() < 1e-12 && hi[0] <= 1.0 + 1e-12 && hi[1] <= 1.0 + 1e-12);
    assert_eq!(r.distortion.flipped, 0, "twisted strip: {:?}", r.distortion);
}

#[test]
fn several_components_are_laid_out_without_overlap() {
    let a = grid(10, 10, 1.0, 1.0);
    let mut b = cylinder_patch(1.0, 2.0, 1.0, 12, 6);
    let offset = a.positions.len() as u32;
    let mut positions = a.positions.clone();
    positions.append(&mut b.positions);
    let mut triangles = a.triangles.clone();
    triangles.extend(b.triangles.iter().map(|t| t.map(|v| v + offset)));
    let r = run(
        &TriMesh {
            positions,
            triangles,
        },
        &Options::default(),
    );
    assert_eq!(r.charts.len(), 2);
    let bbox = |range: std::ops::Range<usize>| {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &r.uv[range] {
            for c in 0..2 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        (lo, hi)
    };
    let (alo, ahi) = bbox(0..offset as usize);
    let (blo, bhi) = bbox(offset as usize..r.uv.len());
    let overlap = alo[0] < bhi[0] && blo[0] < ahi[0] && alo[1] < bhi[1] && blo[1] < ahi[1];
    assert!(!overlap, "{alo:?}-{ahi:?} vs {blo:?}-{bhi:?}");
}

#[test]
fn closed_mesh_is_an_error_naming_the_component_without_cutting() {
    let octahedron = alof::shapes::octahedron();
    let (positions, triangles) = (octahedron.positions, octahedron.triangles);
    let raw = RawMesh::from_triangles(positions, &triangles);
    let off = Options::default().with_cut(alof::cut::CutMode::Off);
    let err = parameterize(&raw, &off).unwrap_err();
    assert!(
        matches!(
            err,
            alof::Error::ClosedComponent {
                component: 0,
                n_vertices: 6,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("cut it open first"));
}

/// A small mesh runs on a one-thread pool of its own, a caller on a rayon worker keeps its
/// pool: the same map either way, bit for bit (every parallel sum is added in a fixed order).
#[test]
fn small_meshes_give_the_same_map_on_one_thread_and_on_two() {
    // 1,536 triangles (below the one-thread size), curved enough to be refined.
    let mesh = spherical_cap(1.0, 1.4, 16);
    let raw = RawMesh::from_triangles(mesh.positions.clone(), &mesh.triangles);
    let here = parameterize(&raw, &Options::default()).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let there = pool.install(|| parameterize(&raw, &Options::default()).unwrap());
    let refine = here.charts[0].refine.as_ref().expect("refinement ran");
    assert!(refine.iterations >= 2, "{refine:?}");
    assert_eq!(here.uv, there.uv);
    assert_eq!(here.distortion, there.distortion);
}
