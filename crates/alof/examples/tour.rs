//! The tour of docs/library.md: per-chart reports, the user's vertex numbering, the paper's
//! exact output, the refinement's options and pins, on face_holes.off of the shared meshes.
//! Run from the repository root: `cargo run --release -p alof --example tour`.

use std::path::Path;

use alof::constraints::{ConstraintOptions, PointConstraint, parameterize_constrained};
use alof::{
    CleanOptions, Constraints, Energy, Options, RefineMode, RefineOptions, UvScale, parameterize,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let raw = alof::io::read_path(Path::new("../shared/meshes/face_holes.off"))?;
    let result = parameterize(&raw, &Options::default())?;

    let d = &result.distortion;
    println!(
        "L² {:.4}  L∞ {:.3}  flipped {} of {}",
        d.l2, d.linf, d.flipped, d.n_triangles
    );
    for c in &result.charts {
        let r = c.refine.as_ref().expect("refinement report unless raw");
        println!(
            "chart: {} v, λ2 {:.3e}, λ3 {:.3e}; paper map L² {:.4}, {:?} after {} iterations",
            c.n_vertices, c.eigenvalues[0], c.eigenvalues[1], r.before.l2, r.path, r.iterations
        );
    }

    // result.uv[i] belongs to vertex i of the cleaned mesh result.mesh.mesh;
    // result.mesh.vertex_origin[i] is that vertex's index in the input file,
    // result.mesh.face_origin[t] the input face of cleaned triangle t.
    let clean = &result.mesh;
    for (i, uv) in result.uv.iter().enumerate().take(2) {
        println!("input vertex {} -> uv {:?}", clean.vertex_origin[i], uv);
    }

    // The paper's exact output (no aspect correction, no refinement) in surface units, with
    // non-manifold edges cut apart and closed components skipped (their vertices get NaN UVs,
    // result.triangle_has_uv says which triangles have UVs).
    let mut cut = CleanOptions::default();
    cut.cut_nonmanifold = true;
    let options = Options::default()
        .with_raw(true)
        .with_uv_scale(UvScale::Surface)
        .with_clean(cut)
        .with_skip_closed(true);
    println!("raw L² {:.4}", parameterize(&raw, &options)?.distortion.l2);

    // Refinement with ARAP instead of symmetric Dirichlet, at most 20 iterations.
    let mut refine = RefineOptions::default();
    refine.mode = RefineMode::Always;
    refine.energy = Energy::Arap;
    refine.max_iterations = 20;
    let arap = parameterize(&raw, &Options::default().with_refine(refine))?;
    println!("ARAP L² {:.4}", arap.distortion.l2);

    // Three pins (input vertex numbers, targets in output UV units).
    let pins = Constraints::from_points(vec![
        PointConstraint::new(4123, [0.1457, 0.4603]),
        PointConstraint::new(3173, [0.8514, 0.4517]),
        PointConstraint::new(2594, [0.4964, 0.8183]),
    ]);
    let pinned = parameterize_constrained(
        &raw,
        &pins,
        &Options::default(),
        &ConstraintOptions::default(),
    )?;
    let d = &pinned.parameterization.distortion;
    println!("pinned L² {:.4}, flipped {}", d.l2, d.flipped);
    for r in &pinned.map.residuals {
        println!(
            "{} #{}: max residual {:.1e}",
            r.kind.as_str(),
            r.index,
            r.max
        );
    }
    Ok(())
}
