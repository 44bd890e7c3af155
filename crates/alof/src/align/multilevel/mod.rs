//! A multilevel solve of the spectral problem of §3.3 (Eqs. 5–7) for large charts: the same
//! eigenvectors as [`crate::align::eigen`], without factoring the fine B.
//!
//! The sparse Cholesky factor of B grows faster than the mesh, and on large charts it dominates
//! the pipeline's time and memory (measurements: docs/method.md, "The eigen solver"). The
//! multilevel solve replaces the factorization with three steps:
//!
//! 1. **A hierarchy** (`coarsen.rs`). Each level keeps coarse vertices more than `radius`
//!    edges apart and an interpolation P that reproduces affine functions in the local tangent
//!    plane. Its operator is the Galerkin B_c = Pᵀ B P. Levels are added until one has at most
//!    `coarsest` vertices: 1M → 112k → 13k with the defaults.
//! 2. **The coarsest level** is factored (sparse Cholesky of B_L + δI). LOBPCG, with that
//!    exact inverse as its preconditioner (shift-invert in effect), finds its `block`
//!    smallest eigenpairs on 𝟏⊥.
//! 3. **Nested iteration** goes up the hierarchy. P prolongs the Ritz vectors to the next
//!    finer level, where LOBPCG (`lobpcg.rs`) improves them, preconditioned by a V-cycle
//!    (`vcycle.rs`) over the levels below. The coarse problems are generalised ones,
//!    B_c x = λ M x, with the lumped mass M = Pᵀ M_fine 𝟏. Intermediate levels stop at
//!    `coarse_tolerance`, the finest at `tolerance`.
//!
//! **Accuracy.** The wanted 2D invariant subspace is found to within an estimated angle of
//! `tolerance`; `lobpcg.rs` states the two estimates it needs to be below. The true residuals
//! ‖B y − λ y‖ are reported as on the direct path. With the aspect correction (`normalize`),
//! the layout depends only on that subspace. The eigenvalues are less accurate than the
//! subspace: a Rayleigh quotient weighs the remaining error by the energy of the modes it lies
//! in, and those are far stiffer than λ₂. The agreement with the direct solve is measured in
//! docs/method.md, "The eigen solver".
//!
//! **Where it is not used.** On strongly curved charts it converges slowly or not at all
//! (docs/method.md, "The eigen solver", has the cases). So [`Solver::Auto`] uses it only from
//! `from_vertices` vertices on, and it falls back to the direct solve when the iteration does
//! not converge.
//!
//! [`Solver::Auto`]: crate::align::spectrum::Solver::Auto

pub(crate) mod coarsen;
pub(crate) mod csr;
pub(crate) mod lobpcg;
pub(crate) mod vcycle;

use std::borrow::Cow;
use std::time::Instant;

use crate::Error;
use crate::align::sparse::Csr;
use crate::align::spectrum::{EigenMethod, EigenOptions, MultilevelOptions, Spectrum};
use crate::mesh::Topology;
use crate::rng::SplitMix64;
use coarsen::{Graph, coarsen};
use csr::Block;
use vcycle::{Level, VCycle, multiply};

/// The eigenvectors of the 2nd and 3rd smallest eigenvalues of B (both triangles, as
/// [`crate::align::assemble::assemble_full`] returns it) by the multilevel solve (module docs).
/// `points` and `topo` are the chart's; `start` optionally gives start vectors on the
/// fine level (their values at the coarsest vertices start the coarsest solve).
pub fn smallest_nonconstant_multilevel(
    b: &Csr,
    points: &[[f64; 3]],
    topo: &Topology,
    start: &[Vec<f64>],
    eigen: &EigenOptions,
    options: &MultilevelOptions,
) -> Result<Spectrum, Error> {
    smallest_nonconstant_multilevel_unless(b, points, topo, start, eigen, options, None)
}

/// The test of [`smallest_nonconstant_multilevel_unless`]: given the two prolonged coarse
/// eigenvectors on the fine vertices (mean-free, unit), whether the fine solve is not worth
/// running.
pub type SkipFine<'a> = &'a (dyn Fn(&[Vec<f64>; 2]) -> bool + Sync);

/// [`smallest_nonconstant_multilevel`], but where `skip_fine` is given and, before the finest
/// level's iteration, returns true for the eigenvectors of the level below prolonged to the
/// fine vertices, those are returned instead ([`Spectrum::fine_skipped`]): the finest level
/// costs most, and a caller that replaces its map anyway (a map that folds, refined from
/// another start; or a coarse map as good a start for a refinement) need not pay for it.
pub fn smallest_nonconstant_multilevel_unless(
    b: &Csr,
    points: &[[f64; 3]],
    topo: &Topology,
    start: &[Vec<f64>],
    eigen: &EigenOptions,
    options: &MultilevelOptions,
    skip_fine: Option<SkipFine<'_>>,
) -> Result<Spectrum, Error> {
    let n = b.n();
    if points.len() != n || topo.n_vertices() != n {
        return Err(Error::Numerical(format!(
            "multilevel solve: {} points and {} vertices for {n} columns",
            points.len(),
            topo.n_vertices()
        )));
    }
    let mean_diag = b.mean_diagonal();
    if !(mean_diag > 0.0 && mean_diag.is_finite()) {
        return Err(Error::Numerical(format!(
            "the alignment matrix has mean diagonal {mean_diag}: every patch is degenerate"
        )));
    }
    if !(options.alpha > 1.0 && options.degree >= 1) {
        return Err(Error::Numerical(format!(
            "multilevel solve: the smoother needs alpha > 1 and degree ≥ 1 (alpha {}, degree {})",
            options.alpha, options.degree
        )));
    }
    let m = options.block.clamp(3, csr::MAX_BLOCK);
    let t0 = Instant::now();
    let mut graph = Graph::from_topology(topo);
    let mut pts = points.to_vec();
    let mut current: Cow<'_, Csr> = Cow::Borrowed(b);
    // Fine index of every vertex of the current level (to restrict the start vectors).
    let mut origin: Vec<u32> = (0..n as u32).collect();
    let mut levels = Vec::new();
    let mut interpolations = Vec::new();
    let mut sizes = vec![n];
    // Lumped mass of every level: 1 per fine vertex, M_(l+1) = Pᵀ M_l 𝟏 (the fine vertices a
    // coarse vertex stands for). The coarse problems are B_c x = λ M x: the Rayleigh quotient
    // of P x on the fine level has Pᵀ P ≈ M in its denominator, and without it the coarse
    // eigenvectors of a nearly double λ₂ ≈ λ₃ come out far off in λ₃ (docs/method.md, "The
    // eigen solver").
    let mut masses: Vec<Vec<f64>> = vec![vec![1.0; n]];
    while current.n() > options.coarsest && levels.len() < 12 {
        let c = coarsen(&current, &pts, &graph, options.radius, options.support);
        if c.coarse.len() * 10 > current.n() * 9 || c.coarse.len() < 2 * m {
            break;
        }
        origin = c.coarse.iter().map(|&v| origin[v as usize]).collect();
        sizes.push(c.coarse.len());
        levels.push(Level::new(std::mem::replace(&mut current, Cow::Owned(c.b))));
        let fine_mass = masses.last().expect("level 0");
        masses.push(
            (0..c.coarse.len())
                .map(|a| {
                    let (rows, w) = c.p.cols.row(a);
                    rows.iter()
                        .zip(w)
                        .map(|(&i, &p)| p * fine_mass[i as usize])
                        .sum()
                })
                .collect(),
        );
        interpolations.push(c.p);
        graph = c.graph;
        pts = c.points;
    }
    levels.push(Level::new(current));
    let t1 = Instant::now();
    let cycle = VCycle::new(
        levels,
        interpolations,
        &pts,
        eigen.shift,
        options.degree,
        options.alpha,
    )?;
    let t2 = Instant::now();

    // From the coarsest level (where the "V-cycle" is the exact inverse) up: the start block
    // there, the prolonged Ritz vectors of the level below everywhere else.
    let top = cycle.levels.len() - 1;
    let mut x = Block::zeros(cycle.levels[top].b.n(), m);
    let mut rng = SplitMix64::new(eigen.seed);
    for (i, &v) in origin.iter().enumerate() {
        for c in 0..m {
            x.data[i * m + c] = match start.get(c) {
                Some(s) if s.len() == n => s[v as usize],
                _ => rng.symmetric(),
            };
        }
    }
    let mut iterations = Vec::with_capacity(top + 1);
    let mut theta = Vec::new();
    let mut estimate = f64::INFINITY;
    let mut fine_applications = 0;
    let mut fine_skipped = false;
    for l in (0..=top).rev() {
        if l < top {
            x = multiply(&cycle.interpolations[l].rows, &x);
        }
        if l == 0
            && top > 0
            && let Some(skip) = skip_fine
            && skip(&unit_mean_free([x.column(0), x.column(1)]))
        {
            iterations.push(0);
            fine_skipped = true;
            break;
        }
        let tol = if l == 0 {
            options.tolerance
        } else {
            options.coarse_tolerance
        };
        let sol = lobpcg::lobpcg(
            &cycle.levels[l].b,
            (l > 0).then(|| masses[l].as_slice()),
            x,
            2,
            tol,
            options.max_iterations,
            |r, w| {
                // V-cycles on the fine level (a direct solve there is not counted).
                if l == 0 && top > 0 {
                    fine_applications += r.m;
                }
                cycle.apply_into(l, r, w)
            },
        )?;
        iterations.push(sol.iterations);
        x = sol.x;
        theta = sol.theta;
        estimate = sol.subspace_estimate;
    }
    let t3 = Instant::now();
    let fine = &cycle.levels[0].b;
    let vectors = unit_mean_free([x.column(0), x.column(1)]);
    let mut eigenvalues = [0.0; 2];
    let mut residuals = [0.0; 2];
    for k in 0..2 {
        let v = &vectors[k];
        let bv = fine.apply(&Block {
            n,
            m: 1,
            data: v.clone(),
        });
        let lambda: f64 = v.iter().zip(&bv.data).map(|(a, b)| a * b).sum();
        eigenvalues[k] = lambda;
        residuals[k] = v
            .iter()
            .zip(&bv.data)
            .map(|(a, b)| (b - lambda * a).powi(2))
            .sum::<f64>()
            .sqrt();
    }
    Ok(Spectrum {
        vectors,
        eigenvalues,
        // A coarse level's figures are not the fine level's.
        next_eigenvalue: theta.get(2).copied().filter(|_| !fine_skipped),
        residuals,
        steps: iterations.iter().sum(),
        solves: fine_applications,
        method: EigenMethod::Multilevel,
        shift: cycle.coarsest_shift,
        factor_nnz: cycle.coarsest_symbolic.factor_nnz(),
        ordering: Some(cycle.coarsest_symbolic.ordering()),
        time_symbolic: t1 - t0,
        time_numeric: t2 - t1,
        time_iterate: t3 - t2,
        levels: sizes,
        level_iterations: iterations.into_iter().rev().collect(),
        multilevel_fell_back: false,
        fine_skipped,
        subspace_estimate: (!fine_skipped).then_some(estimate),
    })
}

/// The vectors with their means removed, scaled to unit length.
fn unit_mean_free(mut vectors: [Vec<f64>; 2]) -> [Vec<f64>; 2] {
    for v in &mut vectors {
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        v.iter_mut().for_each(|a| *a -= mean);
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        v.iter_mut().for_each(|a| *a /= norm);
    }
    vectors
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::align::assemble::{assemble, assemble_full};
    use crate::align::eigen::smallest_nonconstant;
    use crate::align::patch::Patches;
    use crate::shapes::{bumpy_disk_with_holes, flat_irregular};

    /// ‖(I − Q Qᵀ) V‖_F for orthonormal bases: the distance between the spans.
    fn distance(v: &[Vec<f64>], q: &[Vec<f64>]) -> f64 {
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let mut total = 0.0;
        for vi in v {
            let mut r = vi.clone();
            for qj in q {
                let c = dot(qj, vi);
                r.iter_mut().zip(qj).for_each(|(a, b)| *a -= c * b);
            }
            total += dot(&r, &r);
        }
        total.sqrt()
    }

    /// Orthonormal basis of the given vectors with their means removed (Gram–Schmidt).
    fn basis(mut vs: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
        for k in 0..vs.len() {
            let mean = vs[k].iter().sum::<f64>() / vs[k].len() as f64;
            vs[k].iter_mut().for_each(|x| *x -= mean);
            for j in 0..k {
                let c: f64 = vs[j].iter().zip(&vs[k]).map(|(a, b)| a * b).sum();
                let (done, rest) = vs.split_at_mut(k);
                rest[0]
                    .iter_mut()
                    .zip(&done[j])
                    .for_each(|(a, b)| *a -= c * b);
            }
            let norm = vs[k].iter().map(|x| x * x).sum::<f64>().sqrt();
            vs[k].iter_mut().for_each(|x| *x /= norm);
        }
        vs
    }

    fn solve(mesh: &crate::mesh::TriMesh, options: &MultilevelOptions) -> Result<Spectrum, Error> {
        let topo = Topology::build(mesh).unwrap();
        let full = assemble_full(&Patches::build(mesh, &topo), &topo);
        smallest_nonconstant_multilevel(
            &full,
            &mesh.positions,
            &topo,
            &[],
            &EigenOptions::default(),
            options,
        )
    }

    #[test]
    fn flat_mesh_gives_its_plane_coordinates_through_three_levels() {
        let mesh = flat_irregular(120, 100, 3, 5);
        let options = MultilevelOptions {
            coarsest: 300,
            ..Default::default()
        };
        let s = solve(&mesh, &options).unwrap();
        assert!(s.levels.len() >= 3, "levels {:?}", s.levels);
        assert_eq!(s.method, EigenMethod::Multilevel);
        let plane = basis(vec![
            mesh.positions.iter().map(|p| p[0]).collect(),
            mesh.positions.iter().map(|p| p[1]).collect(),
        ]);
        let d = distance(&s.vectors, &plane);
        assert!(d < 1e-6, "distance to the plane coordinates {d:e}");
        let topo = Topology::build(&mesh).unwrap();
        let b = assemble(&Patches::build(&mesh, &topo), &topo);
        let mean_diag = crate::align::sparse::mean_diagonal(&b);
        for (l, r) in s.eigenvalues.iter().zip(&s.residuals) {
            assert!(
                l.abs() < 1e-12 * mean_diag && *r < 1e-9 * mean_diag,
                "λ {l:e}, residual {r:e}"
            );
        }
    }

    #[test]
    fn agrees_with_the_direct_solve_on_a_curved_disk() {
        let mesh = bumpy_disk_with_holes(30_000, 3, 7);
        let options = MultilevelOptions {
            coarsest: 2_000,
            ..Default::default()
        };
        let ml = solve(&mesh, &options).unwrap();
        assert!(ml.levels.len() >= 3, "levels {:?}", ml.levels);
        let topo = Topology::build(&mesh).unwrap();
        let mut b = assemble(&Patches::build(&mesh, &topo), &topo);
        let direct =
            smallest_nonconstant(&mut b, &[], Some(&mesh.positions), &EigenOptions::default())
                .unwrap();
        let d = distance(&ml.vectors, &direct.vectors);
        assert!(d < 1e-4, "subspace distance {d:e}");
        for (a, b) in ml.eigenvalues.iter().zip(&direct.eigenvalues) {
            // Rayleigh quotients: the less converged one is the larger.
            assert!(
                a >= &(b * (1.0 - 1e-9)) && (a - b) / b < 1e-2,
                "λ {a:e} against {b:e}"
            );
        }
        // Deterministic: the same figures twice.
        let again = solve(&mesh, &options).unwrap();
        assert_eq!(again.vectors, ml.vectors);
    }

    #[test]
    fn an_unconverged_iteration_is_an_error_and_bad_sizes_are_rejected() {
        let mesh = bumpy_disk_with_holes(20_000, 2, 3);
        let options = MultilevelOptions {
            coarsest: 2_000,
            max_iterations: 1,
            ..Default::default()
        };
        match solve(&mesh, &options) {
            Err(Error::EigenNotConverged { iterations, .. }) => assert_eq!(iterations, 1),
            other => panic!(
                "expected EigenNotConverged, got {:?}",
                other.map(|s| s.levels)
            ),
        }
        let topo = Topology::build(&mesh).unwrap();
        let full = assemble_full(&Patches::build(&mesh, &topo), &topo);
        let err = smallest_nonconstant_multilevel(
            &full,
            &mesh.positions[1..],
            &topo,
            &[],
            &EigenOptions::default(),
            &MultilevelOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(err, Error::Numerical(_)), "{err}");
    }
}
