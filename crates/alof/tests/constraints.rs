//! Point and line constraints (§4–5): basis solutions against direct solves, the μ limit,
//! known answers on flat meshes, the documented behaviour for every pin count, bad input, and
//! the paper's observation on real meshes (constrained L² a little above the free one).
//!
//! The shared-mesh tests need `../shared/meshes` beside the repository; where it is missing
//! they are ignored (see `common::shared_meshes`).

use alof::constraints::{
    ConstrainedParameterization, ConstraintError, ConstraintFile, ConstraintOptions, Constraints,
    LineConstraint, LinearRows, Method, Parameterizer, PointConstraint, PreparedLinear,
    PreparedPins, SegmentConstraint, parse_constraints, spread, write_constraints,
};
use alof::geom::triangle_area_3d;
use alof::io::RawMesh;
use alof::mesh::TriMesh;
use alof::refine::{RefineMode, RefineOptions};
use alof::shapes::{SplitMix64, bumpy_disk_with_holes, flat_irregular, grid};
use alof::{Options, UvScale, parameterize};

mod common;

use common::shared_meshes;

fn raw(mesh: &TriMesh) -> RawMesh {
    RawMesh::from_triangles(mesh.positions.clone(), &mesh.triangles)
}

fn surface() -> Options {
    Options::default().with_uv_scale(UvScale::Surface)
}

/// The paper's free map (§3, aspect-corrected, not refined): what §4's constrained maps are
/// compared with.
fn paper() -> Options {
    let mut o = Options::default();
    o.refine.mode = RefineMode::Off;
    o
}

/// Largest |a − b| over all coordinates divided by the largest |b|.
fn relative_difference(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    let num = a
        .iter()
        .zip(b)
        .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
        .fold(0.0, f64::max);
    let den = b
        .iter()
        .map(|q| q[0].abs().max(q[1].abs()))
        .fold(0.0, f64::max);
    num / den
}

/// Extent (larger side of the bounding box) of a layout.
fn extent(uv: &[[f64; 2]]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in uv {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (hi[0] - lo[0]).max(hi[1] - lo[1])
}

/// The local vertex of a single-chart layout nearest to the point at fractions (x, y) of its
/// bounding box.
fn nearest(free: &[[f64; 2]], x: f64, y: f64) -> usize {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in free {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let q = [lo[0] + x * (hi[0] - lo[0]), lo[1] + y * (hi[1] - lo[1])];
    (0..free.len())
        .min_by(|&a, &b| {
            let da = (free[a][0] - q[0]).powi(2) + (free[a][1] - q[1]).powi(2);
            let db = (free[b][0] - q[0]).powi(2) + (free[b][1] - q[1]).powi(2);
            da.total_cmp(&db)
        })
        .expect("non-empty")
}

/// Pins on the (single) chart's local vertices at the given targets.
fn pins_at(p: &Parameterizer, locals: &[usize], targets: &[[f64; 2]]) -> Constraints {
    let origin = &p.clean_mesh().vertex_origin;
    Constraints::from_points(
        locals
            .iter()
            .zip(targets)
            .map(|(&l, &t)| PointConstraint::new(u64::from(origin[l]), t))
            .collect(),
    )
}

/// 10 pins on a circle of the free layout, and targets moved off the free positions.
fn ten_pins(free: &[[f64; 2]]) -> (Vec<usize>, Vec<[f64; 2]>) {
    let mut rng = SplitMix64::new(99);
    let e = extent(free);
    let locals: Vec<usize> = (0..10)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 10.0;
            nearest(free, 0.5 + 0.35 * a.cos(), 0.5 + 0.35 * a.sin())
        })
        .collect();
    let targets = locals
        .iter()
        .map(|&l| {
            [
                free[l][0] + 0.05 * e * rng.range(-1.0, 1.0),
                free[l][1] + 0.05 * e * rng.range(-1.0, 1.0),
            ]
        })
        .collect();
    (locals, targets)
}

#[test]
fn basis_update_equals_the_direct_solve() {
    let mesh = bumpy_disk_with_holes(4000, 2, 3);
    let p = Parameterizer::new(&raw(&mesh), &surface()).unwrap();
    let chart = p.charts().next().unwrap();
    let (locals, mut targets) = ten_pins(chart.free_uv());
    let verts: Vec<u32> = locals.iter().map(|&l| l as u32).collect();
    let mu2 = 1e4 * chart.mean_diag();
    let prepared = PreparedPins::new(
        chart.b(),
        chart.symbolic().unwrap(),
        &verts,
        &[1.0; 10],
        mu2,
    )
    .unwrap();
    let mut uv = vec![[0.0; 2]; chart.n_vertices()];
    for drag in 0..3 {
        prepared.update(&targets, &mut uv);
        let direct = prepared.solve_direct(&targets);
        let rel = relative_difference(&uv, &direct);
        eprintln!("drag {drag}: basis vs direct {rel:.2e}");
        assert!(rel <= 1e-10, "drag {drag}: relative difference {rel:e}");
        targets[drag][0] += 0.1 * extent(chart.free_uv());
    }
    // A drag applied incrementally (only the moved pin's g_k) agrees with a full update.
    let mut inc = vec![[0.0; 2]; chart.n_vertices()];
    prepared.update(&targets, &mut inc);
    let old = targets.clone();
    targets[7] = [targets[7][0] - 0.05, targets[7][1] + 0.2];
    prepared.update_changed(&old, &targets, &mut inc);
    prepared.update(&targets, &mut uv);
    assert!(relative_difference(&inc, &uv) <= 1e-12);
    // Σ_k g_k = 1 (B𝟏 = 0): all targets translated translates the map.
    let shifted: Vec<[f64; 2]> = targets.iter().map(|t| [t[0] + 3.0, t[1] - 2.0]).collect();
    let mut moved = vec![[0.0; 2]; chart.n_vertices()];
    prepared.update(&shifted, &mut moved);
    prepared.update(&targets, &mut uv);
    let err = uv
        .iter()
        .zip(&moved)
        .map(|(a, b)| (b[0] - a[0] - 3.0).abs().max((b[1] - a[1] + 2.0).abs()))
        .fold(0.0, f64::max);
    assert!(err < 1e-9 * extent(&uv), "translation error {err:e}");

    // The whole-mesh object gives the same map (its live update; `solve` refines it).
    let constraints = pins_at(&p, &locals, &targets);
    let whole = p
        .prepare(&constraints, &ConstraintOptions::default())
        .unwrap();
    let mut whole_uv = vec![[0.0; 2]; p.clean_mesh().mesh.n_vertices()];
    whole.update_uv(&constraints, &mut whole_uv).unwrap();
    let solved = whole.solve(&constraints).unwrap();
    assert!(matches!(
        solved.charts[0].method,
        Method::Pins { vertices: 10 }
    ));
    let direct = prepared.solve_direct(&targets);
    assert!(relative_difference(&whole_uv, &direct) <= 1e-10);
}

#[test]
fn decoupled_and_coupled_paths_agree() {
    let mesh = bumpy_disk_with_holes(3000, 1, 5);
    let p = Parameterizer::new(&raw(&mesh), &surface()).unwrap();
    let chart = p.charts().next().unwrap();
    let (locals, targets) = ten_pins(chart.free_uv());
    let verts: Vec<u32> = locals.iter().map(|&l| l as u32).collect();
    let weights: Vec<f64> = (0..10).map(|k| 1.0 + 0.2 * k as f64).collect();
    let mu2 = 1e4 * chart.mean_diag();
    let pins =
        PreparedPins::new(chart.b(), chart.symbolic().unwrap(), &verts, &weights, mu2).unwrap();
    let mut rows = LinearRows::new(chart.n_vertices());
    let mut params = Vec::new();
    for ((&l, &w), t) in locals.iter().zip(&weights).zip(&targets) {
        rows.push_point(l, w);
        params.extend(t);
    }
    assert!(rows.is_decoupled());
    let coupled = PreparedLinear::new(chart.b(), &rows, mu2).unwrap();
    let mut a = vec![[0.0; 2]; chart.n_vertices()];
    let mut b = vec![[0.0; 2]; chart.n_vertices()];
    pins.update(&targets, &mut a);
    coupled.update(&params, &mut b);
    let rel = relative_difference(&b, &a);
    eprintln!("decoupled vs 2N: {rel:.2e}");
    assert!(rel <= 1e-10, "decoupled vs coupled {rel:e}");
    let direct = coupled.solve_direct(&params);
    assert!(relative_difference(&b, &direct) <= 1e-10);
}

#[test]
fn residuals_fall_toward_zero_as_mu_grows() {
    // The paper's constrained solve (Eq. 10): refinement off.
    let mesh = bumpy_disk_with_holes(3000, 1, 11);
    let mut options = surface();
    options.refine.mode = RefineMode::Off;
    let p = Parameterizer::new(&raw(&mesh), &options).unwrap();
    let free = p.charts().next().unwrap().free_uv().to_vec();
    let (locals, targets) = ten_pins(&free);
    let constraints = pins_at(&p, &locals, &targets);
    let e = extent(&free);
    let mut last = f64::INFINITY;
    for exp in 0..=8 {
        let mu = 10f64.powi(exp);
        let map = p
            .prepare(&constraints, &ConstraintOptions::default().with_mu(mu))
            .unwrap()
            .solve(&constraints)
            .unwrap();
        let worst = map.residuals.iter().map(|r| r.max).fold(0.0, f64::max);
        eprintln!(
            "μ² = 1e{exp} · mean diag B: max residual {:.3e} of the extent, L2 {:.4}, flipped {}",
            worst / e,
            map.distortion.l2,
            map.distortion.flipped
        );
        assert!(
            worst < last,
            "μ² = 1e{exp}: residual {worst:e} did not fall ({last:e})"
        );
        last = worst;
    }
    assert!(
        last <= 1e-9 * e,
        "residual at μ² = 1e8 · mean diag: {last:e}"
    );
}

#[test]
fn flat_mesh_with_three_pins_at_its_true_coordinates_comes_back_as_itself() {
    let mesh = flat_irregular(40, 30, 2, 5);
    let r = raw(&mesh);
    let pins: Vec<PointConstraint> = [5u64, 600, 1100]
        .iter()
        .map(|&v| {
            let q = mesh.positions[v as usize];
            PointConstraint::new(v, [q[0], q[1]])
        })
        .collect();
    let constraints = Constraints::from_points(pins);
    let ConstrainedParameterization {
        parameterization: result,
        map,
    } = alof::constraints::parameterize_constrained(
        &r,
        &constraints,
        &Options::default(),
        &ConstraintOptions::default(),
    )
    .unwrap();
    let truth: Vec<[f64; 2]> = result
        .mesh
        .vertex_origin
        .iter()
        .map(|&o| {
            let q = mesh.positions[o as usize];
            [q[0], q[1]]
        })
        .collect();
    let err = relative_difference(&result.uv, &truth);
    eprintln!("flat mesh, 3 pins: relative error {err:.2e}");
    assert!(err <= 1e-8, "relative error {err:e}");
    assert!(matches!(map.charts[0].method, Method::Pins { vertices: 3 }));
    assert!((map.distortion.l2 - 1.0).abs() < 1e-8 && map.distortion.flipped == 0);
}

#[test]
fn a_line_constraint_holds_to_tolerance() {
    // The paper's coupled solve (refinement off); the refined one is
    // `a_refined_line_constraint_holds_too`.
    let mesh = bumpy_disk_with_holes(4000, 0, 2);
    let mut options = surface();
    options.refine.mode = RefineMode::Off;
    let p = Parameterizer::new(&raw(&mesh), &options).unwrap();
    let chart = p.charts().next().unwrap();
    let free = chart.free_uv();
    let origin = &p.clean_mesh().vertex_origin;
    let e = extent(free);
    // 30 vertices sampled along the middle of the free layout (not on a straight line: each
    // is the vertex nearest to its sample point) go onto the straight line v = their mean
    // height; three pins away from it fix the rest (two would leave a shear along the line
    // free: refused, see below).
    let mut chain: Vec<usize> = (0..30)
        .map(|k| nearest(free, 0.05 + 0.03 * k as f64, 0.5))
        .collect();
    chain.dedup();
    let band: Vec<u64> = chain.iter().map(|&l| u64::from(origin[l])).collect();
    let height = chain.iter().map(|&l| free[l][1]).sum::<f64>() / chain.len() as f64;
    let wobble = chain
        .iter()
        .map(|&l| (free[l][1] - height).abs())
        .fold(0.0, f64::max);
    assert!(
        band.len() >= 25 && wobble > 1e-3 * e,
        "{} vertices, wobble {wobble}",
        band.len()
    );
    let pins = [
        nearest(free, 0.2, 0.9),
        nearest(free, 0.8, 0.85),
        nearest(free, 0.5, 0.1),
    ];
    let mut constraints = pins_at(&p, &pins, &pins.map(|l| free[l]));
    constraints.lines.push(LineConstraint {
        vertices: band.clone(),
        normal: [0.0, 2.0],
        offset: 2.0 * height,
        weight: 1.0,
        name: Some("crease".into()),
    });
    let prepared = p
        .prepare(&constraints, &ConstraintOptions::default())
        .unwrap();
    let map = prepared.solve(&constraints).unwrap();
    assert!(matches!(map.charts[0].method, Method::Coupled { .. }));
    let line = &map.residuals[3];
    eprintln!(
        "line of {} vertices: max {:.2e}, rms {:.2e} of the extent; L2 {:.4}, flipped {}",
        line.vertices,
        line.max / e,
        line.rms / e,
        map.distortion.l2,
        map.distortion.flipped
    );
    assert_eq!(line.vertices, band.len());
    assert!(line.max <= 1e-6 * e, "line residual {:e}", line.max);
    for &v in &band {
        let t = map.uv[v as usize];
        assert!((t[1] - height).abs() <= 1e-6 * e);
    }
    // Translating the line is an update (offset only): still on the line, and equal to a
    // fresh preparation.
    let mut moved = constraints.clone();
    moved.lines[0].offset = 2.0 * (height + 0.02 * e);
    let updated = prepared.solve(&moved).unwrap();
    assert!(updated.residuals[3].max <= 1e-6 * e);
    let fresh = p
        .prepare(&moved, &ConstraintOptions::default())
        .unwrap()
        .solve(&moved)
        .unwrap();
    assert!(relative_difference(&updated.uv, &fresh.uv) <= 1e-10);
    // A line through a region (a band with whole triangles in it) is warned about.
    let region: Vec<u64> = (0..free.len())
        .filter(|&l| (free[l][1] - height).abs() < 0.02 * e)
        .map(|l| u64::from(origin[l]))
        .collect();
    let mut banded = constraints.clone();
    banded.lines[0].vertices = region;
    let warned = p.prepare(&banded, &ConstraintOptions::default()).unwrap();
    assert!(
        warned.warnings().iter().any(
            |w| matches!(w, alof::Warning::CollapsedTriangles { triangles, .. } if *triangles > 0)
                && w.to_string().contains("collapse to zero area")
        ),
        "{:?}",
        warned.warnings()
    );
    // Two pins and one line leave a shear free: refused.
    let mut two = constraints.clone();
    two.points.pop();
    let msg = p
        .prepare(&two, &ConstraintOptions::default())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("add pins"), "{msg}");
    // A new direction is a new structure.
    let mut turned = constraints.clone();
    turned.lines[0].normal = [0.1, 1.0];
    assert!(matches!(
        prepared.solve(&turned),
        Err(ConstraintError::StructureChanged(_))
    ));
}

#[test]
fn changing_a_line_direction_refactors_with_the_same_symbolic_analysis() {
    let mesh = bumpy_disk_with_holes(2000, 0, 4);
    let p = Parameterizer::new(&raw(&mesh), &surface()).unwrap();
    let chart = p.charts().next().unwrap();
    let free = chart.free_uv();
    let n = chart.n_vertices();
    let build = |normal: [f64; 2]| {
        let mut rows = LinearRows::new(n);
        for l in [nearest(free, 0.1, 0.9), nearest(free, 0.9, 0.9)] {
            rows.push_point(l, 1.0);
        }
        let line: Vec<usize> = (0..10)
            .map(|k| nearest(free, 0.1 + 0.08 * k as f64, 0.3))
            .collect();
        rows.push_line(&line, normal, 1.0);
        rows
    };
    let mu2 = 1e4 * chart.mean_diag();
    let first = PreparedLinear::new(chart.b(), &build([0.0, 1.0]), mu2).unwrap();
    let params = [free[0][0], free[0][1], free[1][0], free[1][1], 0.0];
    let turned_rows = build([0.6, 0.8]);
    let turned = first.refactor(chart.b(), &turned_rows, mu2).unwrap();
    let fresh = PreparedLinear::new(chart.b(), &turned_rows, mu2).unwrap();
    let (mut a, mut b) = (vec![[0.0; 2]; n], vec![[0.0; 2]; n]);
    turned.update(&params, &mut a);
    fresh.update(&params, &mut b);
    assert!(relative_difference(&a, &b) <= 1e-10);
    assert_eq!(
        turned.symbolic().factor_nnz(),
        first.symbolic().factor_nnz()
    );
}

#[test]
fn segments_spread_vertices_by_arc_length() {
    // The bottom row of a grid, 3D-spaced unevenly (x² spacing), mapped onto a segment.
    let mut mesh = grid(20, 10, 1.0, 0.5);
    for p in mesh.positions.iter_mut() {
        p[0] *= p[0];
    }
    let chain: Vec<u64> = (0..=20).collect();
    let (from, to) = ([0.0, 0.0], [2.0, 1.0]);
    let mut constraints = Constraints::default();
    constraints
        .segments
        .push(SegmentConstraint::new(chain.clone(), from, to));
    constraints
        .points
        .push(PointConstraint::new(220, [0.0, 1.25]));
    let ConstrainedParameterization {
        parameterization: result,
        map,
    } = alof::constraints::parameterize_constrained(
        &raw(&mesh),
        &constraints,
        &Options::default(),
        &ConstraintOptions::default(),
    )
    .unwrap();
    let seg = &map.residuals[1];
    eprintln!("segment residual max {:.2e} rms {:.2e}", seg.max, seg.rms);
    assert!(seg.max <= 1e-5, "{seg:?}");
    for &v in &chain {
        let x = mesh.positions[v as usize][0];
        let t = result.uv[v as usize];
        // Arc length along the chain is x (a straight row), normalised by the last x (1).
        assert!(
            (t[0] - 2.0 * x).abs() < 1e-5 && (t[1] - x).abs() < 1e-5,
            "{v}: {t:?}"
        );
    }
}

/// A two-chart mesh: a flat grid and a bumpy disk beside it.
fn two_charts() -> TriMesh {
    let a = flat_irregular(20, 20, 0, 1);
    let b = bumpy_disk_with_holes(1500, 0, 8);
    let offset = a.positions.len() as u32;
    let mut positions = a.positions.clone();
    positions.extend(b.positions.iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
    let mut triangles = a.triangles.clone();
    triangles.extend(b.triangles.iter().map(|t| t.map(|v| v + offset)));
    TriMesh {
        positions,
        triangles,
    }
}

#[test]
fn zero_pins_give_the_free_solution() {
    let mesh = two_charts();
    for options in [Options::default(), surface()] {
        let free = parameterize(&raw(&mesh), &options).unwrap();
        let p = Parameterizer::new(&raw(&mesh), &options).unwrap();
        let map = p
            .prepare(&Constraints::default(), &ConstraintOptions::default())
            .unwrap()
            .solve(&Constraints::default())
            .unwrap();
        assert!(map.charts.iter().all(|c| c.method == Method::Free));
        let d = relative_difference(&map.uv, &free.uv);
        assert!(d <= 1e-12, "{d:e}");
        assert!(map.residuals.is_empty());
    }
}

/// Relative error of the best similarity taking `a` to `b`.
fn similarity_error(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    let w = vec![1.0; a.len()];
    let s = alof::constraints::Similarity::fit(a, b, &w).unwrap();
    let err: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| {
            let r = s.apply(*p);
            (r[0] - q[0]).powi(2) + (r[1] - q[1]).powi(2)
        })
        .sum();
    (err / b.iter().map(|q| q[0] * q[0] + q[1] * q[1]).sum::<f64>()).sqrt()
}

#[test]
fn one_pin_translates_and_two_pins_move_the_free_map_by_a_similarity() {
    let mesh = bumpy_disk_with_holes(3000, 1, 9);
    let p = Parameterizer::new(&raw(&mesh), &surface()).unwrap();
    let chart = p.charts().next().unwrap();
    let free = chart.free_uv().to_vec();
    let (a, b) = (nearest(&free, 0.2, 0.2), nearest(&free, 0.8, 0.7));
    // 1 pin: a pure translation of the free map, the pin exact.
    let one = pins_at(&p, &[a], &[[10.0, -4.0]]);
    let map = p
        .prepare(&one, &ConstraintOptions::default())
        .unwrap()
        .solve(&one)
        .unwrap();
    assert_eq!(map.charts[0].method, Method::Translation);
    assert!(map.residuals[0].max <= 1e-12 * extent(&free));
    let shift = [map.uv[a][0] - free[a][0], map.uv[a][1] - free[a][1]];
    for (t, f) in map.uv.iter().zip(&free) {
        assert!((t[0] - f[0] - shift[0]).abs() < 1e-9 && (t[1] - f[1] - shift[1]).abs() < 1e-9);
    }
    // 2 pins: both exact, the map a similarity of the free one (rotation, scale 0.5).
    let two = pins_at(&p, &[a, b], &[[0.0, 0.0], [0.0, 0.5 * extent(&free)]]);
    let map = p
        .prepare(&two, &ConstraintOptions::default())
        .unwrap()
        .solve(&two)
        .unwrap();
    assert_eq!(map.charts[0].method, Method::Similarity);
    for r in &map.residuals {
        assert!(r.max <= 1e-9 * extent(&free), "{r:?}");
    }
    assert!(similarity_error(&free, &map.uv) < 1e-12);
    assert!((map.distortion.l2 - chart.report().distortion.l2).abs() < 1e-9);
    assert_eq!(map.distortion.flipped, chart.report().distortion.flipped);
}

#[test]
fn collinear_pins_are_refused_and_nearly_collinear_ones_warned_about() {
    let mesh = flat_irregular(30, 30, 0, 3);
    let r = raw(&mesh);
    // Boundary vertices 0, 10, 20 of the bottom row are exactly collinear.
    let row = Constraints::from_points(vec![
        PointConstraint::new(0, [0.0, 0.0]),
        PointConstraint::new(10, [1.0, 0.0]),
        PointConstraint::new(20, [2.0, 0.1]),
    ]);
    let p = Parameterizer::new(&r, &Options::default()).unwrap();
    let e = p.prepare(&row, &ConstraintOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("collinear in the free layout") && msg.contains("add a pin"),
        "{msg}"
    );
    // Free layout fine, targets on a line.
    let flat_targets = Constraints::from_points(vec![
        PointConstraint::new(0, [0.0, 0.0]),
        PointConstraint::new(20, [1.0, 0.0]),
        PointConstraint::new(31 * 20 + 10, [2.0, 0.0]),
    ]);
    let msg = p
        .prepare(&flat_targets, &ConstraintOptions::default())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("the targets are (nearly) collinear"), "{msg}");
    // A thin triangle (spread about 0.1): solved, with a warning.
    let thin = Constraints::from_points(vec![
        PointConstraint::new(0, [0.0, 0.0]),
        PointConstraint::new(30, [1.0, 0.0]),
        PointConstraint::new(31 * 3 + 15, [0.5, 0.1]),
    ]);
    let prepared = p.prepare(&thin, &ConstraintOptions::default()).unwrap();
    assert!(
        prepared
            .warnings()
            .iter()
            .any(|w| matches!(w, alof::Warning::NearlyCollinear { .. })
                && w.to_string().contains("close to collinear")),
        "{:?}",
        prepared.warnings()
    );
}

#[test]
fn coincident_two_pins_are_refused() {
    let mesh = flat_irregular(12, 12, 0, 3);
    let p = Parameterizer::new(&raw(&mesh), &Options::default()).unwrap();
    let same_target = Constraints::from_points(vec![
        PointConstraint::new(0, [0.5, 0.5]),
        PointConstraint::new(12, [0.5, 0.5]),
    ]);
    let msg = p
        .prepare(&same_target, &ConstraintOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("same target") && msg.contains("collapse"),
        "{msg}"
    );
}

#[test]
fn lines_without_enough_pins_are_refused() {
    let mesh = bumpy_disk_with_holes(2000, 0, 4);
    let p = Parameterizer::new(&raw(&mesh), &surface()).unwrap();
    let free = p.charts().next().unwrap().free_uv().to_vec();
    let origin = &p.clean_mesh().vertex_origin;
    let line: Vec<u64> = (0..8)
        .map(|k| u64::from(origin[nearest(&free, 0.1 + 0.1 * k as f64, 0.5)]))
        .collect();
    let mut c = Constraints::default();
    c.lines
        .push(LineConstraint::through(line, [0.0, 0.0], [1.0, 0.0]));
    let msg = p
        .prepare(&c, &ConstraintOptions::default())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("add pins"), "{msg}");
}

#[test]
fn a_pin_on_a_split_pinched_vertex_pins_every_copy() {
    // Two squares touching at one corner (input vertex 8): cleaning splits it, the squares
    // become two charts, each with one copy of the pinned vertex.
    let a = grid(2, 2, 1.0, 1.0); // vertices 0..9, corner (1, 1) is vertex 8
    let b = grid(2, 2, 1.0, 1.0);
    let mut positions = a.positions.clone();
    positions.extend(b.positions.iter().map(|p| [p[0] + 1.0, p[1] + 1.0, p[2]]));
    let map_b = |v: u32| if v == 0 { 8 } else { v + 9 };
    let mut triangles = a.triangles.clone();
    triangles.extend(b.triangles.iter().map(|t| t.map(map_b)));
    let mesh = TriMesh {
        positions,
        triangles,
    };
    let c = Constraints::from_points(vec![PointConstraint::new(8, [3.0, 3.0])]);
    let ConstrainedParameterization {
        parameterization: result,
        map,
    } = alof::constraints::parameterize_constrained(
        &raw(&mesh),
        &c,
        &Options::default(),
        &ConstraintOptions::default(),
    )
    .unwrap();
    let copies: Vec<usize> = (0..result.uv.len())
        .filter(|&v| result.mesh.vertex_origin[v] == 8)
        .collect();
    assert_eq!(copies.len(), 2);
    assert_eq!(map.residuals[0].vertices, 2);
    for v in copies {
        let t = result.uv[v];
        assert!(
            (t[0] - 3.0).abs() < 1e-12 && (t[1] - 3.0).abs() < 1e-12,
            "{t:?}"
        );
    }
    assert!(map.charts.iter().all(|c| c.method == Method::Translation));
}

#[test]
fn unconstrained_charts_are_placed_beside_the_constrained_ones() {
    let mesh = two_charts();
    let r = raw(&mesh);
    let n_a = 21 * 21;
    // Pin the flat chart (vertices < n_a) at its own coordinates scaled by 10.
    let c = Constraints::from_points(
        [0u64, 20, 21 * 20 + 10]
            .iter()
            .map(|&v| {
                let q = mesh.positions[v as usize];
                PointConstraint::new(v, [10.0 * q[0], 10.0 * q[1]])
            })
            .collect(),
    );
    let ConstrainedParameterization {
        parameterization: result,
        map,
    } = alof::constraints::parameterize_constrained(
        &r,
        &c,
        &Options::default(),
        &ConstraintOptions::default(),
    )
    .unwrap();
    assert_eq!(map.charts[1].method, Method::Free);
    let origin = &result.mesh.vertex_origin;
    let (mut a_hi, mut b_lo) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut a_area, mut b_area) = (0.0, 0.0);
    for (v, t) in result.uv.iter().enumerate() {
        if (origin[v] as usize) < n_a {
            a_hi = a_hi.max(t[0]);
        } else {
            b_lo = b_lo.min(t[0]);
        }
    }
    for tri in &result.mesh.mesh.triangles {
        let q = tri.map(|v| result.uv[v as usize]);
        let area = 0.5
            * ((q[1][0] - q[0][0]) * (q[2][1] - q[0][1])
                - (q[2][0] - q[0][0]) * (q[1][1] - q[0][1]));
        if (origin[tri[0] as usize] as usize) < n_a {
            a_area += area;
        } else {
            b_area += area;
        }
    }
    assert!(
        b_lo > a_hi,
        "free chart starts at {b_lo}, constrained ends at {a_hi}"
    );
    // Same texel density: UV area / surface area is 100 on both.
    let b_3d: f64 = p_area(&mesh, n_a);
    assert!((a_area - 100.0).abs() < 1e-6, "{a_area}");
    assert!(
        (b_area / b_3d - 100.0).abs() < 1e-6 * 100.0,
        "{}",
        b_area / b_3d
    );
}

/// Surface area of the triangles whose first vertex is at or after `first`.
fn p_area(mesh: &TriMesh, first: usize) -> f64 {
    mesh.triangles
        .iter()
        .filter(|t| t[0] as usize >= first)
        .map(|t| triangle_area_3d(t.map(|v| mesh.positions[v as usize])))
        .sum()
}

#[test]
fn bad_constraints_name_the_constraint_and_the_vertex() {
    let mesh = flat_irregular(10, 10, 0, 1);
    let p = Parameterizer::new(&raw(&mesh), &Options::default()).unwrap();
    let o = ConstraintOptions::default();
    let pin = |v: u64, uv: [f64; 2]| PointConstraint::new(v, uv);
    let cases: Vec<(Constraints, &[&str])> = vec![
        (
            Constraints::from_points(vec![pin(0, [0.0, 0.0]), pin(121, [1.0, 1.0])]),
            &["point #1 (vertex 121)", "does not exist", "121 vertices"],
        ),
        (
            Constraints::from_points(vec![
                pin(3, [0.0, 0.0]),
                pin(7, [1.0, 1.0]),
                pin(3, [2.0, 0.0]),
            ]),
            &["point #2 repeats vertex 3 of point #0"],
        ),
        (
            Constraints::from_points(vec![pin(4, [f64::NAN, 0.0])]),
            &["point #0 (vertex 4)", "not finite"],
        ),
        (
            Constraints::from_points(vec![pin(4, [0.0, f64::INFINITY])]),
            &["point #0 (vertex 4)", "not finite"],
        ),
        (
            Constraints::from_points(vec![PointConstraint {
                weight: -1.0,
                ..pin(4, [0.0, 0.0])
            }]),
            &["point #0 (vertex 4)", "weight -1"],
        ),
        (
            Constraints::from_points(vec![PointConstraint {
                weight: f64::NAN,
                name: Some("eye".into()),
                ..pin(4, [0.0, 0.0])
            }]),
            &["point #0 (eye) (vertex 4)", "weight NaN"],
        ),
    ];
    for (c, needles) in cases {
        let msg = p.prepare(&c, &o).unwrap_err().to_string();
        for needle in needles {
            assert!(msg.contains(needle), "{msg:?} lacks {needle:?}");
        }
    }
    let mut line = Constraints::default();
    line.lines.push(LineConstraint {
        vertices: vec![1, 2, 1],
        normal: [0.0, 1.0],
        offset: 0.0,
        weight: 1.0,
        name: None,
    });
    let msg = p.prepare(&line, &o).unwrap_err().to_string();
    assert!(
        msg.contains("entry 2 repeats vertex 1 of line #0, entry 0"),
        "{msg}"
    );
    line.lines[0].vertices = vec![1, 2];
    line.lines[0].normal = [0.0, 0.0];
    let msg = p.prepare(&line, &o).unwrap_err().to_string();
    assert!(
        msg.contains("line #0") && msg.contains("no direction"),
        "{msg}"
    );
    let mut seg = Constraints::default();
    seg.segments
        .push(SegmentConstraint::new(vec![5], [0.0, 0.0], [1.0, 0.0]));
    let msg = p.prepare(&seg, &o).unwrap_err().to_string();
    assert!(
        msg.contains("segment #0") && msg.contains("at least 2"),
        "{msg}"
    );
    seg.segments[0].vertices = vec![5, 500];
    let msg = p.prepare(&seg, &o).unwrap_err().to_string();
    assert!(
        msg.contains("segment #0, entry 1") && msg.contains("vertex 500 does not exist"),
        "{msg}"
    );
    let msg = p
        .prepare(
            &Constraints::default(),
            &ConstraintOptions::default().with_mu(f64::NAN),
        )
        .unwrap_err()
        .to_string();
    assert!(msg.contains("mu") && msg.contains("NaN"), "{msg}");
    // Unreferenced input vertex.
    let mut r = raw(&mesh);
    r.positions.push([9.0, 9.0, 0.0]);
    let p = Parameterizer::new(&r, &Options::default()).unwrap();
    let c = Constraints::from_points(vec![pin(121, [0.0, 0.0])]);
    let msg = p.prepare(&c, &o).unwrap_err().to_string();
    assert!(msg.contains("vertex 121 is used by no triangle"), "{msg}");
}

#[test]
fn bad_constraint_files_give_clear_errors() {
    let cases: &[(&str, &[&str])] = &[
        (
            r#"{"points": []}"#,
            &["version", "missing field \"version\""],
        ),
        (
            r#"{"version": 2}"#,
            &["version", "unsupported version 2", "reads version 1"],
        ),
        (r#"{"version": "1"}"#, &["unsupported version \"1\""]),
        (
            r#"{"version": 1, "points": [{"vertex": 3}]}"#,
            &["points[0]", "missing field \"uv\""],
        ),
        (
            r#"{"version": 1, "points": [{"uv": [0, 0]}]}"#,
            &["points[0]", "missing field \"vertex\""],
        ),
        (
            r#"{"version": 1, "points": [{"vertex": -1, "uv": [0, 0]}]}"#,
            &["points[0].vertex", "-1 is negative"],
        ),
        (
            r#"{"version": 1, "points": [{"vertex": 1.5, "uv": [0, 0]}]}"#,
            &["points[0].vertex", "1.5 is not an integer"],
        ),
        (
            r#"{"version": 1, "points": [{"vertex": "a", "uv": [0, 0]}]}"#,
            &["points[0].vertex", "found a string"],
        ),
        (
            r#"{"version": 1, "points": [{"vertex": 1, "uv": [0, 0]}, {"vertex": 1, "uv": [1, 0]}]}"#,
            &["point #1 repeats vertex 1 of point #0"],
        ),
        (
            r#"{"version": 1, "points": [{"vertex": 1, "uv": [NaN, 0]}]}"#,
            &["document", "expected value"],
        ),
        (
            r#"{"version": 1, "points": [{"vertex": 1, "uv": [1e999, 0]}]}"#,
            &["document", "number out of range"],
        ),
        (
            r#"{"version": 1, "points": [{"vertex": 1, "uv": [0]}]}"#,
            &["points[0].uv", "2 numbers"],
        ),
        (
            r#"{"version": 1, "points": [{"vertex": 1, "uv": [0, 0], "weight": 0}]}"#,
            &["points[0].weight", "must be > 0"],
        ),
        (
            r#"{"version": 1, "pointz": []}"#,
            &["unknown key \"pointz\""],
        ),
        (
            r#"{"version": 1, "lines": [{"vertices": [1, 2]}]}"#,
            &["lines[0]", "missing field \"through\""],
        ),
        (
            r#"{"version": 1, "lines": [{"vertices": [1, 2], "through": [[0, 0], [0, 0]]}]}"#,
            &["lines[0].through", "coincide"],
        ),
        (
            r#"{"version": 1, "lines": [{"vertices": [1], "normal": [0, 1]}]}"#,
            &["lines[0]", "missing field \"offset\""],
        ),
        (
            r#"{"version": 1, "segments": [{"vertices": [1, 2], "from": [0, 0]}]}"#,
            &["segments[0]", "missing field \"to\""],
        ),
        (r#"[1, 2]"#, &["document", "expected an object"]),
        (r#"{"version": 1,"#, &["document", "EOF"]),
    ];
    for (text, needles) in cases {
        let msg = match parse_constraints(text) {
            Ok(c) => panic!("{text}: parsed as {c:?}"),
            Err(e) => e.to_string(),
        };
        for needle in *needles {
            assert!(msg.contains(needle), "{text}: {msg:?} lacks {needle:?}");
        }
    }
}

#[test]
fn constraint_files_round_trip_and_the_example_parses() {
    let example = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/constraints.json"
    ))
    .unwrap();
    let file = parse_constraints(&example).unwrap();
    assert!(!file.constraints.points.is_empty());
    assert!(!file.constraints.lines.is_empty());
    assert!(!file.constraints.segments.is_empty());
    let again = parse_constraints(&write_constraints(&file)).unwrap();
    // Lines are written as normal + offset: compare their unit forms.
    assert_eq!(again.constraints.points, file.constraints.points);
    assert_eq!(again.constraints.segments, file.constraints.segments);
    assert_eq!(again.mu, file.mu);
    for (a, b) in again.constraints.lines.iter().zip(&file.constraints.lines) {
        assert_eq!(a.vertices, b.vertices);
        assert_eq!(a.unit(), b.unit());
    }
    let hand = ConstraintFile {
        constraints: Constraints::from_points(vec![PointConstraint {
            weight: 2.5,
            name: Some("tip".into()),
            ..PointConstraint::new(7, [0.25, -1.0])
        }]),
        mu: Some(100.0),
    };
    assert_eq!(parse_constraints(&write_constraints(&hand)).unwrap(), hand);
}

/// Free vs constrained L² on a shared mesh with 3, 5 and 10 pins at their free positions.
/// `strict` (the default, refined maps): assert constrained = free within 0.1% (else only
/// ≤ free + 0.05).
fn l2_free_vs_constrained(name: &str, dir: &std::path::Path, options: &Options, strict: bool) {
    let r = alof::io::read_path(&dir.join(name)).unwrap();
    let p = Parameterizer::new(&r, options).unwrap();
    let label = if strict {
        "default free map"
    } else {
        "paper's free map"
    };
    let chart = p.charts().next().unwrap();
    let free = chart.free_uv().to_vec();
    let free_l2 = chart.report().distortion.l2;
    let placements: [&[(f64, f64)]; 3] = [
        &[(0.2, 0.3), (0.8, 0.3), (0.5, 0.8)],
        &[(0.2, 0.2), (0.8, 0.2), (0.8, 0.8), (0.2, 0.8), (0.5, 0.5)],
        &[
            (0.85, 0.5),
            (0.78, 0.71),
            (0.61, 0.83),
            (0.39, 0.83),
            (0.22, 0.71),
            (0.15, 0.5),
            (0.22, 0.29),
            (0.39, 0.17),
            (0.61, 0.17),
            (0.78, 0.29),
        ],
    ];
    for placement in placements {
        let locals: Vec<usize> = placement
            .iter()
            .map(|&(x, y)| nearest(&free, x, y))
            .collect();
        let targets: Vec<[f64; 2]> = locals.iter().map(|&l| free[l]).collect();
        let c = pins_at(&p, &locals, &targets);
        let map = p
            .prepare(&c, &ConstraintOptions::default())
            .unwrap()
            .solve(&c)
            .unwrap();
        let l2 = map.charts[0].distortion.l2;
        let worst = map.residuals.iter().map(|r| r.max).fold(0.0, f64::max);
        eprintln!(
            "{name:<20} {label}, {:>2} pins: L2 free {free_l2:.4}, constrained {l2:.4} \
             (flipped {}), max residual {:.1e} of the extent",
            locals.len(),
            map.distortion.flipped,
            worst / extent(&free)
        );
        if strict {
            // Pins where the refined free map has them: the refined constrained map is that
            // map again, up to the refinement's stopping tolerance.
            assert!(
                (l2 - free_l2).abs() <= 1e-3 * free_l2,
                "{name}: constrained {l2} against free {free_l2}"
            );
        }
        assert!(
            l2 <= free_l2 + 0.05,
            "{name}: constrained {l2} > free {free_l2} + 0.05"
        );
        assert_eq!(map.distortion.flipped, 0, "{name}");
    }
}

/// Pins where the free map has them cost (almost) nothing. The paper observes that pinning
/// costs a little L² (its Table 1: 1.0279 constrained vs 1.0224 free on the beetle); against
/// the paper's own free map (§3, not refined, which is not L²-optimal) its constrained map
/// lands on either side of it (within 0.003 here), so only an upper bound is asserted there;
/// by default both maps are refined and agree within 0.1%.
#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn pins_at_the_free_positions_cost_little_l2_on_shared_meshes() {
    let dir = shared_meshes();
    for name in ["face_holes.off", "AcrossRiver.stl.gz"] {
        l2_free_vs_constrained(name, &dir, &Options::default(), true);
        l2_free_vs_constrained(name, &dir, &paper(), false);
    }
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn nearly_collinear_pins_on_the_beetle_are_refused() {
    let dir = shared_meshes();
    let r = alof::io::read_path(&dir.join("beetle.off")).unwrap();
    let p = Parameterizer::new(&r, &paper()).unwrap();
    let chart = p.charts().next().unwrap();
    let free = chart.free_uv().to_vec();
    let t = chart.mesh().n_triangles();
    // Two pins at the far left and the far right of the free layout, the third the vertex
    // between them whose spread with them is closest to 0.03: nearly collinear, pinned where
    // they are.
    let by_u = |x: &usize, y: &usize| free[*x][0].total_cmp(&free[*y][0]);
    let a = (0..free.len()).min_by(by_u).unwrap();
    let b = (0..free.len()).max_by(by_u).unwrap();
    let third = |c: usize| spread(&[free[a], free[b], free[c]], &[1.0; 3]);
    let c = (0..free.len())
        .filter(|&c| {
            let t = (free[c][0] - free[a][0]) / (free[b][0] - free[a][0]);
            (0.3..0.7).contains(&t)
        })
        .min_by(|&x, &y| (third(x) - 0.03).abs().total_cmp(&(third(y) - 0.03).abs()))
        .unwrap();
    let locals = [a, b, c];
    let targets: Vec<[f64; 2]> = locals.iter().map(|&l| free[l]).collect();
    let s = spread(&targets, &[1.0; 3]);
    let cons = pins_at(&p, &locals, &targets);
    let err = p
        .prepare(&cons, &ConstraintOptions::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("collinear"), "{err}");
    // Forced through, the map collapses onto a line.
    let forced = p
        .prepare(
            &cons,
            &ConstraintOptions::default().with_spread_thresholds(0.0, 0.0),
        )
        .unwrap()
        .solve(&cons)
        .unwrap();
    eprintln!(
        "beetle, 3 nearly collinear pins (spread {s:.4}): refused by default; forced: {} of {t} \
         triangles flipped, L2 {:.1}",
        forced.distortion.flipped, forced.distortion.l2
    );
    assert!(
        forced.distortion.flipped > t / 5,
        "{}",
        forced.distortion.flipped
    );
    // Well-spread pins inside the layout are accepted (the beetle, strongly curved with 11
    // boundary loops, still pays for them in L²: printed for the record, the paper's Table 1
    // has 1.0279 constrained vs 1.0224 free on its beetle).
    for placement in [
        &[(0.2, 0.3), (0.8, 0.3), (0.5, 0.8)][..],
        &[(0.2, 0.2), (0.8, 0.2), (0.8, 0.8), (0.2, 0.8), (0.5, 0.5)][..],
    ] {
        let locals: Vec<usize> = placement
            .iter()
            .map(|&(x, y)| nearest(&free, x, y))
            .collect();
        let targets: Vec<[f64; 2]> = locals.iter().map(|&l| free[l]).collect();
        let ok = pins_at(&p, &locals, &targets);
        let map = p
            .prepare(&ok, &ConstraintOptions::default())
            .unwrap()
            .solve(&ok)
            .unwrap();
        eprintln!(
            "beetle, {} well-spread pins (spread {:.3}): L2 free {:.4}, constrained {:.4}, \
             flipped {}",
            locals.len(),
            map.charts[0].free_spread.unwrap(),
            chart.report().distortion.l2,
            map.distortion.l2,
            map.distortion.flipped
        );
    }
}

/// Pins on well-spread vertices (on a circle of the free layout, or the three corners of a
/// triangle in it), each target moved off its free position by 5% of the extent.
fn spread_pins(free: &[[f64; 2]], count: usize, seed: u64) -> (Vec<usize>, Vec<[f64; 2]>) {
    let mut rng = SplitMix64::new(seed);
    let e = extent(free);
    let locals: Vec<usize> = (0..count)
        .map(|k| {
            let a = 0.3 + k as f64 * std::f64::consts::TAU / count as f64;
            nearest(free, 0.5 + 0.3 * a.cos(), 0.5 + 0.3 * a.sin())
        })
        .collect();
    let targets = locals
        .iter()
        .map(|&l| {
            let a = rng.range(0.0, std::f64::consts::TAU);
            [
                free[l][0] + 0.05 * e * a.cos(),
                free[l][1] + 0.05 * e * a.sin(),
            ]
        })
        .collect();
    (locals, targets)
}

/// The refined constrained map (issue 14's target): 3 and 10 pins on face.obj and
/// camelhead.off moved by 5% of the extent give no flip, no overlap, every residual at most
/// 1e-3 of the extent, and an L² within 10% of the free map's.
#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn pinned_maps_are_refined_fold_free_and_overlap_free_on_shared_meshes() {
    let dir = shared_meshes();
    for name in ["face.obj", "camelhead.off"] {
        let r = alof::io::read_path(&dir.join(name)).unwrap();
        let p = Parameterizer::new(&r, &surface()).unwrap();
        let chart = p.charts().next().unwrap();
        let free = chart.free_uv().to_vec();
        let free_l2 = chart.report().distortion.l2;
        let e = extent(&free);
        for count in [3, 10] {
            let (locals, targets) = spread_pins(&free, count, 7 + count as u64);
            let c = pins_at(&p, &locals, &targets);
            let prepared = p.prepare(&c, &ConstraintOptions::default()).unwrap();
            let mut paper_uv = vec![[0.0; 2]; p.clean_mesh().mesh.n_vertices()];
            prepared.update_uv(&c, &mut paper_uv).unwrap();
            let m = &p.clean_mesh().mesh;
            let paper =
                alof::metrics::distortion(&m.positions, &m.triangles, &paper_uv, &m.triangles);
            let map = prepared.solve(&c).unwrap();
            let worst = map.residuals.iter().map(|r| r.max).fold(0.0, f64::max);
            let o = &map.overlaps;
            let refined = map.charts[0].refined.clone();
            eprintln!(
                "{name} {count} pins: paper L2 {:.4} flipped {}; refined L2 {:.4} (free {free_l2:.4}), \
                 flipped {}, overlaps {} + {}, max residual {:.1e} of the extent, {refined:?}",
                paper.l2,
                paper.flipped,
                map.distortion.l2,
                map.distortion.flipped,
                o.overlapping_pairs,
                o.boundary_intersections,
                worst / e
            );
            assert!(matches!(refined, Some(Ok(_))), "{name}: {refined:?}");
            assert_eq!(
                (map.distortion.flipped, map.distortion.zero_area),
                (0, 0),
                "{name}"
            );
            assert_eq!(
                (o.overlapping_pairs, o.boundary_intersections),
                (0, 0),
                "{name}"
            );
            assert!(
                worst <= 1e-3 * e,
                "{name} {count}: residual {:e} of the extent",
                worst / e
            );
            assert!(
                map.distortion.l2 <= 1.1 * free_l2,
                "{name}: L2 {}",
                map.distortion.l2
            );
        }
    }
}

/// Pins pulled far enough to fold the paper's constrained map (Eq. 10): the refined map is
/// fold-free, starting from the free map moved onto the pins.
#[test]
fn pins_that_fold_the_paper_map_give_a_fold_free_refined_map() {
    let mesh = grid(30, 30, 1.0, 1.0);
    let p = Parameterizer::new(&raw(&mesh), &surface()).unwrap();
    let free = p.charts().next().unwrap().free_uv().to_vec();
    // Four corners where they are, the centre dragged past the right edge.
    let corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.5, 0.5)];
    let locals: Vec<usize> = corners.iter().map(|&(x, y)| nearest(&free, x, y)).collect();
    let mut targets: Vec<[f64; 2]> = locals.iter().map(|&l| free[l]).collect();
    let e = extent(&free);
    targets[4][0] += 0.9 * e;
    let c = pins_at(&p, &locals, &targets);
    let prepared = p.prepare(&c, &ConstraintOptions::default()).unwrap();
    let mut paper_uv = vec![[0.0; 2]; p.clean_mesh().mesh.n_vertices()];
    prepared.update_uv(&c, &mut paper_uv).unwrap();
    let m = &p.clean_mesh().mesh;
    let paper = alof::metrics::distortion(&m.positions, &m.triangles, &paper_uv, &m.triangles);
    assert!(paper.flipped > 0, "the paper's map should fold here");
    let map = prepared.solve(&c).unwrap();
    let refined = map.charts[0].refined.clone();
    eprintln!(
        "paper flipped {}, refined {:?}, L2 {}",
        paper.flipped, refined, map.distortion.l2
    );
    assert!(
        matches!(refined, Some(Ok(ref r)) if r.start == alof::constraints::PinnedStart::FreeMoved),
        "{refined:?}"
    );
    assert_eq!((map.distortion.flipped, map.distortion.zero_area), (0, 0));
    assert_eq!(
        map.overlaps.overlapping_pairs + map.overlaps.boundary_intersections,
        0
    );
}

/// A line and three pins, refined (the default): fold-free, overlap-free, every vertex of the
/// line on it within 1e-4 of the extent, the pins where asked.
#[test]
fn a_refined_line_constraint_holds_too() {
    let mesh = bumpy_disk_with_holes(4000, 0, 2);
    let p = Parameterizer::new(&raw(&mesh), &surface()).unwrap();
    let free = p.charts().next().unwrap().free_uv().to_vec();
    let origin = &p.clean_mesh().vertex_origin;
    let e = extent(&free);
    let mut chain: Vec<usize> = (0..30)
        .map(|k| nearest(&free, 0.05 + 0.03 * k as f64, 0.5))
        .collect();
    chain.dedup();
    let height = chain.iter().map(|&l| free[l][1]).sum::<f64>() / chain.len() as f64;
    let pins = [
        nearest(&free, 0.2, 0.9),
        nearest(&free, 0.8, 0.85),
        nearest(&free, 0.5, 0.1),
    ];
    // The pins moved by 3% of the extent, the line 2% above the chain's mean height.
    let targets = pins.map(|l| [free[l][0] + 0.03 * e, free[l][1] - 0.03 * e]);
    let mut constraints = pins_at(&p, &pins, &targets);
    constraints.lines.push(LineConstraint {
        vertices: chain.iter().map(|&l| u64::from(origin[l])).collect(),
        normal: [0.0, 1.0],
        offset: height + 0.02 * e,
        weight: 1.0,
        name: None,
    });
    let map = p
        .prepare(&constraints, &ConstraintOptions::default())
        .unwrap()
        .solve(&constraints)
        .unwrap();
    assert!(matches!(map.charts[0].method, Method::Coupled { .. }));
    let refined = map.charts[0].refined.clone();
    let worst = map.residuals.iter().map(|r| r.max).fold(0.0, f64::max);
    eprintln!(
        "line + 3 pins refined: {refined:?}, L2 {:.4}, max residual {:.1e} of the extent",
        map.distortion.l2,
        worst / e
    );
    assert!(matches!(refined, Some(Ok(_))), "{refined:?}");
    assert_eq!((map.distortion.flipped, map.distortion.zero_area), (0, 0));
    assert_eq!(
        map.overlaps.overlapping_pairs + map.overlaps.boundary_intersections,
        0
    );
    assert!(worst <= 1e-4 * e, "residual {:e} of the extent", worst / e);
}

/// A drag in the editor: after a refined solve, the targets move a little and the refinement
/// starts from the last refined map (`solve_following`, the kept factor first). It must land
/// near the minimum a solve from scratch reaches: fold-free, overlap-free, residuals as small,
/// L² and the map within a small fraction of the cold one's.
#[test]
fn a_following_solve_reaches_the_minimum_of_a_solve_from_scratch() {
    let mesh = bumpy_disk_with_holes(6000, 3, 7);
    let p = Parameterizer::new(&raw(&mesh), &surface()).unwrap();
    let free = p.charts().next().unwrap().free_uv().to_vec();
    let e = extent(&free);
    let spots = [
        [0.15, 0.15],
        [0.85, 0.2],
        [0.5, 0.85],
        [0.3, 0.5],
        [0.7, 0.6],
    ];
    // A line (the coupled 2N step, Newton's factor not reused) across the chart's middle.
    let origin = &p.clean_mesh().vertex_origin;
    let mut chain: Vec<usize> = (0..20)
        .map(|k| nearest(&free, 0.2 + 0.03 * k as f64, 0.5))
        .collect();
    chain.dedup();
    let height = chain.iter().map(|&l| free[l][1]).sum::<f64>() / chain.len() as f64;
    let line = LineConstraint {
        vertices: chain.iter().map(|&l| u64::from(origin[l])).collect(),
        normal: [0.0, 1.0],
        offset: height + 0.01 * e,
        weight: 1.0,
        name: None,
    };
    for (count, with_line) in [(3, false), (5, false), (3, true)] {
        let locals: Vec<usize> = spots[..count]
            .iter()
            .map(|q| nearest(&free, q[0], q[1]))
            .collect();
        let mut targets: Vec<[f64; 2]> = locals.iter().map(|&l| free[l]).collect();
        let with = |c: Constraints| {
            let mut c = c;
            if with_line {
                c.lines.push(line.clone());
            }
            c
        };
        let start = with(pins_at(&p, &locals, &targets));
        let following = p.prepare(&start, &ConstraintOptions::default()).unwrap();
        let cold = p.prepare(&start, &ConstraintOptions::default()).unwrap();
        following.solve(&start).unwrap();
        for k in 0..4 {
            let a = k as f64 * 1.3;
            targets[0] = [
                targets[0][0] + 0.02 * e * a.cos(),
                targets[0][1] + 0.02 * e * a.sin(),
            ];
            let c = with(pins_at(&p, &locals, &targets));
            let warm = following.solve_following(&c).unwrap();
            let fresh = cold.solve(&c).unwrap();
            let (w, f) = (&warm.charts[0], &fresh.charts[0]);
            let started = w
                .refined
                .as_ref()
                .and_then(|r| r.as_ref().ok())
                .map(|r| r.start);
            assert_eq!(
                started,
                Some(alof::constraints::PinnedStart::Previous),
                "{count} pins, drag {k}"
            );
            assert_eq!((w.distortion.flipped, w.distortion.zero_area), (0, 0));
            assert_eq!(
                w.overlaps.overlapping_pairs + w.overlaps.boundary_intersections,
                0
            );
            let worst = |m: &alof::constraints::ConstrainedMap| {
                m.residuals.iter().map(|r| r.max).fold(0.0, f64::max)
            };
            let moved = relative_difference(&warm.uv, &fresh.uv);
            eprintln!(
                "{count} pins (line {with_line}), drag {k}: L2 {:.6} (from scratch {:.6}), \
                 residual {:.1e} ({:.1e}) of the extent, maps {moved:.1e} apart",
                w.distortion.l2,
                f.distortion.l2,
                worst(&warm) / e,
                worst(&fresh) / e
            );
            assert!(
                worst(&warm) <= 1e-3 * e,
                "drag {k}: residual {:e}",
                worst(&warm)
            );
            assert!(
                (w.distortion.l2 - f.distortion.l2).abs() <= 1e-3 * f.distortion.l2,
                "drag {k}: L2 {} against {} from scratch",
                w.distortion.l2,
                f.distortion.l2
            );
            assert!(
                moved <= 1e-2,
                "drag {k}: the maps differ by {moved:e} of their extent"
            );
        }
    }
}

/// `solve_following_until` with a deadline that has passed already: one refinement iteration
/// per call, each map fold-free, overlap-free and holding the pins; calls with the same targets
/// continue until the refinement converges (bounded by its iteration limit), which then comes
/// back unchanged, at the minimum of a solve from scratch.
#[test]
fn a_refinement_cut_short_by_its_deadline_continues_to_the_minimum() {
    let mesh = bumpy_disk_with_holes(6000, 3, 7);
    let p = Parameterizer::new(&raw(&mesh), &surface()).unwrap();
    let free = p.charts().next().unwrap().free_uv().to_vec();
    let e = extent(&free);
    let locals: Vec<usize> = [[0.15, 0.15], [0.85, 0.2], [0.5, 0.85], [0.3, 0.5]]
        .iter()
        .map(|q| nearest(&free, q[0], q[1]))
        .collect();
    let mut targets: Vec<[f64; 2]> = locals.iter().map(|&l| free[l]).collect();
    let prepared = p
        .prepare(
            &pins_at(&p, &locals, &targets),
            &ConstraintOptions::default(),
        )
        .unwrap();
    let max_iterations = RefineOptions::default().max_iterations;
    for drag in 0..2 {
        targets[0] = [targets[0][0] + 0.03 * e, targets[0][1] - 0.02 * e];
        let c = pins_at(&p, &locals, &targets);
        let mut calls = 0;
        let map = loop {
            let m = prepared
                .solve_following_until(&c, std::time::Instant::now())
                .unwrap();
            calls += 1;
            let chart = &m.charts[0];
            let r = chart.refined.clone().unwrap().unwrap();
            assert_eq!(
                (chart.distortion.flipped, chart.distortion.zero_area),
                (0, 0)
            );
            assert_eq!(
                chart.overlaps.overlapping_pairs + chart.overlaps.boundary_intersections,
                0,
                "drag {drag}, call {calls}"
            );
            let worst = m.residuals.iter().map(|r| r.max).fold(0.0, f64::max);
            assert!(
                worst <= 1e-3 * e,
                "drag {drag}, call {calls}: residual {worst:e}"
            );
            // One iteration per call (none in a last call that finds no step), counted over
            // the calls.
            assert!(
                r.iterations <= calls && r.iterations + 1 >= calls,
                "drag {drag}: {} iterations in {calls} calls",
                r.iterations
            );
            assert_eq!(m.refinement_cut_short(), r.cut_short);
            if !r.cut_short {
                break m;
            }
            assert!(
                calls < max_iterations,
                "drag {drag}: still cut short at the limit"
            );
        };
        assert!(
            calls > 1,
            "drag {drag}: the deadline never cut the refinement short"
        );
        // Finished: the same targets again give the same map, with nothing more done.
        let again = prepared
            .solve_following_until(&c, std::time::Instant::now())
            .unwrap();
        assert_eq!(again.uv, map.uv, "drag {drag}");
        assert_eq!(
            again.charts[0].refined.clone().unwrap().unwrap(),
            map.charts[0].refined.clone().unwrap().unwrap()
        );
        let fresh = prepared.solve(&c).unwrap();
        let (l2, l2_fresh) = (map.distortion.l2, fresh.distortion.l2);
        eprintln!("drag {drag}: {calls} calls, L2 {l2:.6} (from scratch {l2_fresh:.6})");
        assert!(
            (l2 - l2_fresh).abs() <= 1e-3 * l2_fresh,
            "drag {drag}: L2 {l2} against {l2_fresh} from scratch"
        );
    }
}
