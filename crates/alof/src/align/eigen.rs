//! The spectral solve of §3.3 (Eqs. 5–7): the eigenvectors of the 2nd and 3rd smallest
//! eigenvalues of B.
//!
//! B is symmetric positive semi-definite with B𝟏 = 0 (the constants are its null space; on flat
//! or developable input the two affine coordinate functions are null too, so 0 is then a triple
//! eigenvalue). Minimising tr(T B Tᵀ) under T Tᵀ = I, T𝟏 = 0 (the paper's normalisation
//! ‖u‖ = ‖v‖ = 1, u ⟂ v, both ⟂ 𝟏) gives T = the eigenvectors of the two smallest eigenvalues of
//! B restricted to 𝟏⊥.
//!
//! Method: shift-invert block Lanczos with full reorthogonalisation. A = (B + δI)⁻¹ with
//! δ = `shift` · mean(diag B) (default 1e-12) is applied through one sparse Cholesky factor
//! ([`crate::align::factor`]); δ makes B + δI positive definite without changing its
//! eigenvectors (λ₂ / mean diag B as measured: docs/method.md, "The eigen solver"). The
//! constant vector is projected out of every Krylov block (deflation), so the wanted
//! eigenvalues of B become the two largest of A on 𝟏⊥, which the Krylov space finds in a few
//! steps. A block of `block_size` ≥ 2 vectors resolves the double zero eigenvalue of
//! flat/developable input (a single-vector Krylov space only ever contains one direction of a
//! multiple eigenvalue). Rayleigh–Ritz on H = Vᵀ A V picks the Ritz pairs;
//! a pair (θ, y) has the Lanczos residual ‖A y − θ y‖ = ‖R s_last‖, and the solve stops when
//! that is at most `tolerance` · θ for both wanted pairs. The eigenvalues reported are then
//! Rayleigh quotients with B itself, with their true residuals ‖B y − λ y‖.
//!
//! Small matrices (N ≤ `dense_below`) are solved densely instead: B + α 𝟏𝟏ᵀ/N (α above B's
//! spectrum) moves the constant out of the way, and a dense symmetric eigensolver returns the
//! rest, sorted ascending.

use std::time::{Duration, Instant};

use faer::sparse::SparseColMat;
use faer::{Mat, Par, Side};

use crate::Error;
use crate::align::factor::{Factor, FillOrdering, Symbolic};
use crate::align::sparse::{
    diagonal_positions, mean_diagonal, symmetric_matvec, symmetric_to_dense,
};
use crate::align::spectrum::{EigenMethod, EigenOptions, Spectrum};
use crate::geom::dot;
use crate::rng::SplitMix64;

/// Removes the mean of every column (projection onto 𝟏⊥).
fn deflate_constant(w: &mut Mat<f64>) {
    let n = w.nrows() as f64;
    for c in 0..w.ncols() {
        let col = w
            .col_mut(c)
            .try_as_col_major_mut()
            .expect("contiguous")
            .as_slice_mut();
        let mean = col.iter().sum::<f64>() / n;
        col.iter_mut().for_each(|x| *x -= mean);
    }
}

/// Rayleigh quotient and true residual of a unit vector.
fn rayleigh(b: &SparseColMat<u32, f64>, y: &[f64], by: &mut [f64]) -> (f64, f64) {
    symmetric_matvec(b, y, by);
    let lambda = dot(y, by);
    let r2: f64 = y
        .iter()
        .zip(by.iter())
        .map(|(yi, bi)| (bi - lambda * yi).powi(2))
        .sum();
    (lambda, r2.sqrt())
}

fn unit(mut v: Vec<f64>) -> Vec<f64> {
    let n = dot(&v, &v).sqrt();
    if n > 0.0 {
        v.iter_mut().for_each(|x| *x /= n);
    }
    v
}

/// Computes the eigenvectors of the 2nd and 3rd smallest eigenvalues of B (the smallest, 0, is
/// the constant vector and is deflated). `b` must be symmetric PSD with B𝟏 = 0, N ≥ 3.
///
/// `points`, the vertices' 3D positions, let the factorization's ordering be chosen between
/// AMD and nested dissection ([`FillOrdering::Best`]); without them it is AMD.
///
/// `start` optionally gives the start block (at least one vector of length N; the block is
/// filled up with seeded random vectors): a good guess, like the mesh's coordinates in its best-fit
/// plane, saves Krylov steps. `b` is shifted in place by δ for the factorization and its diagonal
/// restored exactly before returning, which saves a copy of B.
pub fn smallest_nonconstant(
    b: &mut SparseColMat<u32, f64>,
    start: &[Vec<f64>],
    points: Option<&[[f64; 3]]>,
    options: &EigenOptions,
) -> Result<Spectrum, Error> {
    let n = b.ncols();
    if n < 3 {
        return Err(Error::EmptyMesh(format!(
            "{n} vertices: at least 3 are needed"
        )));
    }
    if n <= options
        .dense_below
        .max(options.block_size * (options.max_steps + 1) + 2)
    {
        return dense(b);
    }
    let mean_diag = mean_diagonal(b);
    if !(mean_diag > 0.0 && mean_diag.is_finite()) {
        return Err(Error::Numerical(format!(
            "the alignment matrix has mean diagonal {mean_diag}: every patch is degenerate"
        )));
    }
    let delta = options.shift * mean_diag;
    let diagonal = diagonal_positions(b);
    let saved: Vec<f64> = diagonal.iter().map(|&k| b.val()[k]).collect();
    for &k in &diagonal {
        b.val_mut()[k] += delta;
    }
    let result = lanczos(b, delta, start, points, options);
    for (&k, &x) in diagonal.iter().zip(&saved) {
        b.val_mut()[k] = x;
    }
    result
}

/// Parallelism for the numeric factorization: `options.par`, or by size
/// (`crate::align::factor::parallelism`).
fn factor_parallelism(n: usize, options: &EigenOptions) -> Par {
    options
        .par
        .unwrap_or_else(|| crate::align::factor::parallelism(n))
}

/// The random part of each given start vector, relative to the vector's root mean square.
const START_NOISE: f64 = 0.1;

/// Shift-invert block Lanczos on `shifted` = B + δI (see the module docs).
fn lanczos(
    shifted: &SparseColMat<u32, f64>,
    delta: f64,
    start: &[Vec<f64>],
    points: Option<&[[f64; 3]]>,
    options: &EigenOptions,
) -> Result<Spectrum, Error> {
    let n = shifted.ncols();
    let p = options.block_size.max(2);
    let t0 = Instant::now();
    let ordering = points.map_or(FillOrdering::Amd, FillOrdering::Best);
    let symbolic = Symbolic::analyze_with(shifted, ordering)?;
    let t1 = Instant::now();
    let factor = Factor::new(&symbolic, shifted, factor_parallelism(n, options))?;
    let t2 = Instant::now();
    let start_rms: Vec<f64> = (0..p)
        .map(|j| match start.get(j) {
            Some(s) if s.len() == n && n > 0 => {
                (s.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt()
            }
            _ => 0.0,
        })
        .collect();

    let mut rng = SplitMix64::new(options.seed);
    // A start vector gets a random part (uniform, up to a tenth of its root mean square): a
    // start that lies in a few symmetry classes of B (the principal-axis coordinates of a
    // rotationally symmetric cap: one of them along the axis) spans no Krylov space that
    // reaches the others, and the iteration would converge to the smallest eigenvalues of
    // those classes only, missing the second copy of a double eigenvalue (docs/method.md,
    // "The eigen solver").
    let mut block = Mat::<f64>::from_fn(n, p, |i, j| match start.get(j) {
        Some(s) if s.len() == n => {
            let rms = start_rms[j];
            s[i] + START_NOISE * rms * rng.symmetric()
        }
        _ => rng.symmetric(),
    });
    deflate_constant(&mut block);
    let empty = Mat::<f64>::zeros(n, 0);
    orthonormalize_block(&mut block, empty.as_ref(), &mut rng);
    // The Krylov basis V (n × m) grows block by block; H = Vᵀ A V.
    let mut v = block;
    let mut h = Mat::<f64>::zeros(0, 0);
    let mut solves = 0;
    let mut last_rel = [f64::INFINITY; 2];

    for step in 1..=options.max_steps {
        let m = v.ncols();
        h.resize_with(m, m, |_, _| 0.0);
        let mut w = v.as_ref().subcols(m - p, p).to_owned();
        factor.solve_in_place(w.as_mut());
        solves += p;
        deflate_constant(&mut w);
        // Full reorthogonalisation, classical Gram–Schmidt twice; the coefficients of both
        // passes are H's new columns.
        for _ in 0..2 {
            let c = v.transpose() * &w;
            w -= &v * &c;
            let mut hcols = h.as_mut().submatrix_mut(0, m - p, m, p);
            hcols += &c;
        }
        deflate_constant(&mut w);
        let r = orthonormalize_block(&mut w, v.as_ref(), &mut rng);
        for i in 0..m - p {
            for j in m - p..m {
                h[(j, i)] = h[(i, j)];
            }
        }
        let hm = Mat::from_fn(m, m, |i, j| 0.5 * (h[(i, j)] + h[(j, i)]));
        let evd = hm
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| Error::Numerical(format!("projected eigenproblem failed: {e:?}")))?;
        let s = evd.S().column_vector();
        let u = evd.U();
        // Lanczos residual of a Ritz pair: ‖A y − θ y‖ = ‖R s_last‖.
        let mut rel = [0.0; 2];
        for (k, idx) in [m - 1, m - 2].into_iter().enumerate() {
            let theta = s[idx];
            let res2: f64 = (0..p)
                .map(|row| {
                    (0..p)
                        .map(|col| r[(row, col)] * u[(m - p + col, idx)])
                        .sum::<f64>()
                        .powi(2)
                })
                .sum();
            rel[k] = if theta > 0.0 {
                res2.sqrt() / theta
            } else {
                f64::INFINITY
            };
        }
        last_rel = rel;
        if rel[0] <= options.tolerance && rel[1] <= options.tolerance {
            let t3 = Instant::now();
            let mut vectors = [Vec::new(), Vec::new()];
            for (k, idx) in [m - 1, m - 2].into_iter().enumerate() {
                let y = &v * u.col(idx);
                vectors[k] = unit(y.iter().copied().collect());
            }
            let next_eigenvalue = (m >= 3).then(|| 1.0 / s[m - 3] - delta);
            // Rayleigh quotients with B = shifted − δI; the residual is the same for both.
            let mut by = vec![0.0; n];
            let (l0, r0) = rayleigh(shifted, &vectors[0], &mut by);
            let (l1, r1) = rayleigh(shifted, &vectors[1], &mut by);
            return Ok(Spectrum {
                vectors,
                eigenvalues: [l0 - delta, l1 - delta],
                next_eigenvalue,
                residuals: [r0, r1],
                steps: step,
                solves,
                method: EigenMethod::ShiftInvertLanczos,
                shift: delta,
                factor_nnz: symbolic.factor_nnz(),
                ordering: Some(symbolic.ordering()),
                time_symbolic: t1 - t0,
                time_numeric: t2 - t1,
                time_iterate: t3 - t2,
                levels: Vec::new(),
                level_iterations: Vec::new(),
                multilevel_fell_back: false,
                fine_skipped: false,
                subspace_estimate: None,
            });
        }
        v.resize_with(n, m + p, |_, _| 0.0);
        v.subcols_mut(m, p).copy_from(&w);
    }
    Err(Error::EigenNotConverged {
        iterations: options.max_steps,
        residuals: last_rel.to_vec(),
        tolerance: options.tolerance,
    })
}

/// Orthonormalises the columns of `w` in place (modified Gram–Schmidt, twice), keeping them
/// orthogonal to `basis` and to 𝟏, and returns R with W_in = W_out R (up to the part of W_in in
/// span(basis)). A column that vanishes (the Krylov space is exhausted) is replaced by a fresh
/// random direction with a zero column in R, so the basis keeps growing.
fn orthonormalize_block(
    w: &mut Mat<f64>,
    basis: faer::MatRef<'_, f64>,
    rng: &mut SplitMix64,
) -> Mat<f64> {
    let (n, p) = (w.nrows(), w.ncols());
    let mut cols: Vec<Vec<f64>> = (0..p).map(|c| w.col(c).iter().copied().collect()).collect();
    let mut r = Mat::<f64>::zeros(p, p);
    for c in 0..p {
        let (done, rest) = cols.split_at_mut(c);
        let wc = &mut rest[0];
        let before = dot(wc, wc).sqrt();
        for _ in 0..2 {
            for (d, wd) in done.iter().enumerate() {
                let coef = dot(wd, wc);
                r[(d, c)] += coef;
                wc.iter_mut().zip(wd).for_each(|(x, y)| *x -= coef * y);
            }
        }
        let norm = dot(wc, wc).sqrt();
        if norm > 1e-12 * before && norm.is_finite() {
            wc.iter_mut().for_each(|x| *x /= norm);
            r[(c, c)] = norm;
            continue;
        }
        // Breakdown: restart this column from a random vector orthogonal to everything.
        let mut fresh = Mat::<f64>::from_fn(n, 1, |_, _| rng.symmetric());
        deflate_constant(&mut fresh);
        for _ in 0..2 {
            let proj = basis.transpose() * &fresh;
            fresh -= basis * &proj;
        }
        *wc = fresh.col(0).iter().copied().collect();
        for _ in 0..2 {
            for wd in done.iter() {
                let coef = dot(wd, wc);
                wc.iter_mut().zip(wd).for_each(|(x, y)| *x -= coef * y);
            }
        }
        let norm = dot(wc, wc).sqrt();
        wc.iter_mut().for_each(|x| *x /= norm);
        for d in 0..=c {
            r[(d, c)] = 0.0;
        }
    }
    for (c, col) in cols.iter().enumerate() {
        w.col_mut(c).iter_mut().zip(col).for_each(|(x, y)| *x = *y);
    }
    r
}

/// Dense path for small matrices.
fn dense(b: &SparseColMat<u32, f64>) -> Result<Spectrum, Error> {
    let t0 = Instant::now();
    let n = b.ncols();
    let mut a = symmetric_to_dense(b);
    // α above the spectrum: the largest absolute column sum bounds every eigenvalue.
    let mut alpha: f64 = 0.0;
    for j in 0..n {
        alpha = alpha.max(a.col(j).iter().map(|x| x.abs()).sum());
    }
    // Relative to B's own scale (an absolute +1 would swamp a B of size 1e-60); 1 only for
    // B = 0.
    let alpha = if alpha > 0.0 { 2.0 * alpha } else { 1.0 };
    for i in 0..n {
        for j in 0..n {
            a[(i, j)] += alpha / n as f64;
        }
    }
    let evd = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| Error::Numerical(format!("dense eigendecomposition failed: {e:?}")))?;
    let u = evd.U();
    let mut vectors = [Vec::new(), Vec::new()];
    for (k, vec) in vectors.iter_mut().enumerate() {
        let mut y: Vec<f64> = u.col(k).iter().copied().collect();
        // Remove the tiny constant component rounding leaves behind.
        let mean = y.iter().sum::<f64>() / n as f64;
        y.iter_mut().for_each(|x| *x -= mean);
        *vec = unit(y);
    }
    let mut by = vec![0.0; n];
    let (l0, r0) = rayleigh(b, &vectors[0], &mut by);
    let (l1, r1) = rayleigh(b, &vectors[1], &mut by);
    let s = evd.S().column_vector();
    Ok(Spectrum {
        vectors,
        eigenvalues: [l0, l1],
        next_eigenvalue: (n >= 4).then(|| s[2]),
        residuals: [r0, r1],
        steps: 0,
        solves: 0,
        method: EigenMethod::Dense,
        shift: 0.0,
        factor_nnz: 0,
        ordering: None,
        time_symbolic: Duration::ZERO,
        time_numeric: Duration::ZERO,
        time_iterate: t0.elapsed(),
        levels: Vec::new(),
        level_iterations: Vec::new(),
        multilevel_fell_back: false,
        fine_skipped: false,
        subspace_estimate: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::align::assemble::assemble;
    use crate::align::patch::Patches;
    use crate::mesh::{Topology, TriMesh};
    use crate::shapes::{flat_irregular, spherical_cap, twisted_strip};

    fn matrix(mesh: &TriMesh) -> SparseColMat<u32, f64> {
        let topo = Topology::build(mesh).unwrap();
        assemble(&Patches::build(mesh, &topo), &topo)
    }

    /// Largest principal-angle sine between span(a) and span(b) (both orthonormal pairs).
    fn subspace_distance(a: &[Vec<f64>; 2], b: &[Vec<f64>; 2]) -> f64 {
        // ‖(I − P_b) a_k‖ for each k.
        a.iter()
            .map(|ak| {
                let mut r = ak.clone();
                for bk in b {
                    let c = dot(&r, bk);
                    r.iter_mut().zip(bk).for_each(|(x, y)| *x -= c * y);
                }
                dot(&r, &r).sqrt()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn lanczos_agrees_with_the_dense_solver() {
        let mesh = spherical_cap(1.0, 1.3, 14); // 631 vertices
        let mut b = matrix(&mesh);
        let dense = dense(&b).unwrap();
        let options = EigenOptions {
            dense_below: 0,
            ..EigenOptions::default()
        };
        let sparse = smallest_nonconstant(&mut b, &[], None, &options).unwrap();
        assert_eq!(sparse.method, EigenMethod::ShiftInvertLanczos);
        for k in 0..2 {
            let rel = (sparse.eigenvalues[k] - dense.eigenvalues[k]).abs() / dense.eigenvalues[k];
            assert!(
                rel < 1e-8,
                "λ{}: {} vs {}",
                k + 2,
                sparse.eigenvalues[k],
                dense.eigenvalues[k]
            );
        }
        assert!(sparse.eigenvalues[0] <= sparse.eigenvalues[1]);
        assert!(subspace_distance(&sparse.vectors, &dense.vectors) < 1e-6);
        let scale = mean_diagonal(&b);
        for k in 0..2 {
            assert!(
                sparse.residuals[k] < 1e-9 * scale,
                "residual {}",
                sparse.residuals[k]
            );
            let mean = sparse.vectors[k].iter().sum::<f64>() / b.ncols() as f64;
            assert!(mean.abs() < 1e-12, "not orthogonal to 1: {mean}");
        }
        assert!(dot(&sparse.vectors[0], &sparse.vectors[1]).abs() < 1e-10);
        assert!(sparse.steps < 20, "{} steps", sparse.steps);
    }

    #[test]
    fn flat_mesh_double_zero_eigenvalue_gives_the_plane_coordinates() {
        let mesh = flat_irregular(48, 32, 2, 11);
        let mut b = matrix(&mesh);
        let options = EigenOptions {
            dense_below: 0,
            ..EigenOptions::default()
        };
        let s = smallest_nonconstant(&mut b, &[], None, &options).unwrap();
        let scale = mean_diagonal(&b);
        assert!(
            s.eigenvalues[1].abs() < 1e-10 * scale,
            "{:?}",
            s.eigenvalues
        );
        assert!(s.next_eigenvalue.unwrap() > 1e-6 * scale);
        // span{u, v} = span{x − x̄, y − ȳ}.
        let n = mesh.n_vertices();
        let mut xy = [Vec::new(), Vec::new()];
        for c in 0..2 {
            let mean = mesh.positions.iter().map(|p| p[c]).sum::<f64>() / n as f64;
            xy[c] = mesh.positions.iter().map(|p| p[c] - mean).collect();
        }
        // Orthonormalise xy.
        xy[0] = unit(xy[0].clone());
        let c = dot(&xy[0], &xy[1]);
        let x0 = xy[0].clone();
        xy[1].iter_mut().zip(&x0).for_each(|(y, x)| *y -= c * x);
        xy[1] = unit(xy[1].clone());
        assert!(subspace_distance(&s.vectors, &xy) < 1e-8);
    }

    #[test]
    fn deterministic_and_non_convergence_is_an_error() {
        let mesh = twisted_strip(60, 6, 0.5);
        let mut b = matrix(&mesh);
        let options = EigenOptions {
            dense_below: 0,
            ..EigenOptions::default()
        };
        let a = smallest_nonconstant(&mut b, &[], None, &options).unwrap();
        let again = smallest_nonconstant(&mut b, &[], None, &options).unwrap();
        assert_eq!(a.vectors, again.vectors);
        let strict = EigenOptions {
            dense_below: 0,
            max_steps: 1,
            tolerance: 1e-30,
            ..options
        };
        assert!(matches!(
            smallest_nonconstant(&mut b, &[], None, &strict),
            Err(Error::EigenNotConverged { .. })
        ));
    }
}
