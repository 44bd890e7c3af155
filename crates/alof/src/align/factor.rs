//! Sparse Cholesky factorization of B + δI (faer's supernodal LLᵀ; AMD or nested-dissection
//! ordering, see [`FillOrdering`]).
//!
//! The symbolic analysis (ordering, elimination tree, supernodes) depends only on the sparsity
//! pattern and is kept apart from the numeric factor, so that a changed matrix with the same
//! pattern (another shift, added constraint weights on the diagonal) reuses it.

use std::sync::Arc;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::perm::PermRef;
use faer::sparse::SparseColMat;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::{Conj, MatMut, Par, Side};

use crate::Error;
use crate::align::ordering::nested_dissection;

/// The fill-reducing ordering of a symbolic analysis.
#[derive(Clone, Copy, Debug)]
pub enum FillOrdering<'a> {
    /// faer's approximate minimum degree ordering (needs only the pattern).
    Amd,
    /// Geometric nested dissection ([`nested_dissection`]) on one 3D point per column.
    NestedDissection(&'a [[f64; 3]]),
    /// Below [`BEST_OF_BOTH_FROM`] columns AMD; from there both AMD and nested dissection,
    /// analysed concurrently, and the one whose factorization needs fewer flops
    /// ([`Symbolic::factor_flops`]) is kept. At every size a point count other than the
    /// column count is an error. Neither wins everywhere: nested dissection on a large, nearly
    /// flat disk, AMD on the curved shared meshes (measurements: docs/method.md, "The factor's
    /// ordering").
    Best(&'a [[f64; 3]]),
}

/// Size from which [`FillOrdering::Best`] tries nested dissection as well as AMD. Below it
/// AMD alone, which gave the smaller factor on every mesh of that size measured
/// (docs/method.md, "The factor's ordering").
pub const BEST_OF_BOTH_FROM: usize = 50_000;

/// Which ordering a `Symbolic` analysis used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrderingKind {
    /// Approximate minimum degree.
    Amd,
    /// Geometric nested dissection.
    NestedDissection,
}

impl OrderingKind {
    /// Short name for reports: `amd` or `nested-dissection`.
    pub fn name(self) -> &'static str {
        match self {
            OrderingKind::Amd => "amd",
            OrderingKind::NestedDissection => "nested-dissection",
        }
    }
}

/// The symbolic analysis of a sparsity pattern, shareable between factorizations.
#[derive(Clone, Debug)]
pub struct Symbolic {
    inner: Arc<SymbolicCholesky<u32>>,
    kind: OrderingKind,
}

impl Symbolic {
    /// Analyses the pattern of `a` (its lower triangle is used) with faer's AMD ordering.
    pub fn analyze(a: &SparseColMat<u32, f64>) -> Result<Symbolic, Error> {
        Self::analyze_with(a, FillOrdering::Amd)
    }

    /// Analyses the pattern of `a` (its lower triangle is used) with the given ordering.
    pub fn analyze_with(
        a: &SparseColMat<u32, f64>,
        ordering: FillOrdering<'_>,
    ) -> Result<Symbolic, Error> {
        let points = match ordering {
            FillOrdering::Amd => None,
            FillOrdering::NestedDissection(points) | FillOrdering::Best(points) => {
                if points.len() != a.ncols() {
                    return Err(Error::Numerical(format!(
                        "nested dissection needs one point per column: {} points, {} columns",
                        points.len(),
                        a.ncols()
                    )));
                }
                Some(points)
            }
        };
        match (ordering, points) {
            (FillOrdering::NestedDissection(_), Some(points)) => {
                let perm = nested_dissection(a, points);
                let ord = SymmetricOrdering::Custom(PermRef::new_checked(
                    &perm.forward,
                    &perm.inverse,
                    a.ncols(),
                ));
                Self::analyze_ordered(a, ord, OrderingKind::NestedDissection)
            }
            (FillOrdering::Best(_), Some(points)) if a.ncols() >= BEST_OF_BOTH_FROM => {
                let (amd, nd) = rayon::join(
                    || Self::analyze_with(a, FillOrdering::Amd),
                    || Self::analyze_with(a, FillOrdering::NestedDissection(points)),
                );
                match (amd, nd) {
                    (Ok(amd), Ok(nd)) => Ok(if nd.factor_flops() < amd.factor_flops() {
                        nd
                    } else {
                        amd
                    }),
                    (Ok(one), Err(_)) | (Err(_), Ok(one)) => Ok(one),
                    (Err(e), Err(_)) => Err(e),
                }
            }
            _ => Self::analyze_ordered(a, SymmetricOrdering::Amd, OrderingKind::Amd),
        }
    }

    fn analyze_ordered(
        a: &SparseColMat<u32, f64>,
        ord: SymmetricOrdering<'_, u32>,
        kind: OrderingKind,
    ) -> Result<Symbolic, Error> {
        // Always supernodal: faer's default takes the simplicial factorization below 40 flops
        // per factor value, which was slower on the refinement's systems and never faster
        // (measurements: docs/method.md, "The factor's ordering").
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let inner = factorize_symbolic_cholesky(a.symbolic(), Side::Lower, ord, params)
            .map_err(|e| Error::Numerical(format!("symbolic Cholesky analysis failed: {e:?}")))?;
        Ok(Symbolic {
            inner: Arc::new(inner),
            kind,
        })
    }

    /// The ordering this analysis used.
    pub fn ordering(&self) -> OrderingKind {
        self.kind
    }

    /// Number of stored values of the factor L (its fill).
    pub fn factor_nnz(&self) -> usize {
        self.inner.len_val()
    }

    /// Multiply-adds of the numeric factorization, Σ_j c_j² over the columns of L with c_j
    /// stored entries each (supernodes count their dense diagonal blocks in full): the cost
    /// model by which orderings are compared, independent of the machine's load.
    pub fn factor_flops(&self) -> f64 {
        match self.inner.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => {
                let rows = s.col_ptr_for_row_idx();
                let (begin, end) = (s.supernode_begin(), s.supernode_end());
                (0..s.n_supernodes())
                    .map(|k| {
                        let w = (end[k] - begin[k]) as f64;
                        let r = (rows[k + 1] - rows[k]) as f64;
                        // Σ_{j=1..w} (j + r)².
                        w * (w + 1.0) * (2.0 * w + 1.0) / 6.0 + r * w * (w + 1.0) + r * r * w
                    })
                    .sum()
            }
            SymbolicCholeskyRaw::Simplicial(s) => s
                .col_ptr()
                .windows(2)
                .map(|c| ((c[1] - c[0]) as f64).powi(2))
                .sum(),
        }
    }
}

/// Parallelism of a numeric factorization of an n-column matrix: sequential below 500k
/// columns, all cores from there, where faer's parallel supernodal factorization starts to
/// pay (measurements: docs/method.md, "The factor's ordering").
pub(crate) fn parallelism(n: usize) -> Par {
    if n >= 500_000 {
        Par::rayon(0)
    } else {
        Par::Seq
    }
}

/// A numeric LLᵀ factor of a symmetric positive definite matrix.
///
/// Solves run sequentially: faer's parallel supernodal solve was slower at every size
/// measured (docs/method.md, "The factor's ordering").
pub struct Factor {
    symbolic: Symbolic,
    values: Vec<f64>,
    /// The factorization's workspace, kept for [`Factor::refactor`] with the same parallelism.
    workspace: Option<(Par, MemBuffer)>,
}

impl std::fmt::Debug for Factor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Factor")
            .field("symbolic", &self.symbolic)
            .field("values", &self.values.len())
            .finish_non_exhaustive()
    }
}

impl Factor {
    /// Factors `a` (lower triangle used; its pattern must be the one `symbolic` analysed).
    /// Fails with [`Error::Numerical`] when `a` is not numerically positive definite.
    pub fn new(symbolic: &Symbolic, a: &SparseColMat<u32, f64>, par: Par) -> Result<Factor, Error> {
        let mut factor = Factor {
            symbolic: symbolic.clone(),
            values: Vec::new(),
            workspace: None,
        };
        factor.refactor(a, par)?;
        Ok(factor)
    }

    /// Factors `a`, a matrix of the pattern this factor's analysis was made for, in place of
    /// the current factor, reusing its storage: an iteration that refactors a changed matrix
    /// (the refinement's global step) then pays neither the allocation nor the first touch of
    /// the factor's pages (measurements: docs/method.md, "The refinement's parameters").
    /// On failure the factor holds no valid values until the next successful call.
    pub fn refactor(&mut self, a: &SparseColMat<u32, f64>, par: Par) -> Result<(), Error> {
        let s = &self.symbolic.inner;
        if self.values.len() != s.len_val() {
            self.values = Vec::new();
            self.values.try_reserve_exact(s.len_val()).map_err(|_| {
                Error::Numerical(format!(
                    "out of memory for a factor of {} values",
                    s.len_val()
                ))
            })?;
            // faer's supernodal factorization (the only one used: `Symbolic::analyze_with`)
            // zeroes the values itself; this fill only sets the length.
            self.values.resize(s.len_val(), 0.0);
        }
        if !matches!(self.workspace, Some((p, _)) if p == par) {
            let buffer =
                MemBuffer::try_new(s.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
                    .map_err(|_| {
                        Error::Numerical("out of memory for the factorization workspace".into())
                    })?;
            self.workspace = Some((par, buffer));
        }
        let (_, buffer) = self.workspace.as_mut().expect("set above");
        s.factorize_numeric_llt(
            &mut self.values,
            a.as_ref(),
            Side::Lower,
            LltRegularization::default(),
            par,
            MemStack::new(buffer),
            Default::default(),
        )
        .map_err(|e| {
            Error::Numerical(format!(
                "Cholesky factorization failed (matrix not positive definite): {e:?}"
            ))
        })?;
        Ok(())
    }

    /// Solves (LLᵀ) X = RHS in place, all columns of `rhs` at once.
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
        let s = &self.symbolic.inner;
        let mut mem = MemBuffer::new(s.solve_in_place_scratch::<f64>(rhs.ncols(), Par::Seq));
        LltRef::new(s, &self.values).solve_in_place_with_conj(
            Conj::No,
            rhs,
            Par::Seq,
            MemStack::new(&mut mem),
        );
    }

    /// The symbolic analysis this factor uses.
    pub fn symbolic(&self) -> &Symbolic {
        &self.symbolic
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    /// The lower triangle of the tridiagonal matrix with `diag` on the diagonal and −1 beside it.
    fn tridiagonal(n: usize, diag: f64) -> SparseColMat<u32, f64> {
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i as u32, i as u32, diag));
            if i + 1 < n {
                t.push(Triplet::new(i as u32 + 1, i as u32, -1.0));
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    #[test]
    fn an_indefinite_matrix_is_a_numerical_error_not_garbage() {
        // diag 1 with −1 off the diagonal: eigenvalues 1 − 2cos(kπ/(n+1)) < 0 for small k.
        let a = tridiagonal(50, 1.0);
        let s = Symbolic::analyze(&a).unwrap();
        let err = Factor::new(&s, &a, Par::Seq).unwrap_err();
        assert!(matches!(err, Error::Numerical(_)), "{err:?}");
        assert!(err.to_string().contains("not positive definite"), "{err}");
        // NaN in the matrix: an error too.
        let mut b = tridiagonal(50, 3.0);
        b.val_mut()[7] = f64::NAN;
        assert!(Factor::new(&s, &b, Par::Seq).is_err());
    }

    #[test]
    fn a_positive_definite_matrix_solves_to_rounding() {
        let a = tridiagonal(200, 2.5);
        let s = Symbolic::analyze(&a).unwrap();
        let f = Factor::new(&s, &a, Par::Seq).unwrap();
        let x: Vec<f64> = (0..200).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut rhs = faer::Mat::<f64>::from_fn(200, 1, |i, _| {
            2.5 * x[i] - if i > 0 { x[i - 1] } else { 0.0 } - if i < 199 { x[i + 1] } else { 0.0 }
        });
        f.solve_in_place(rhs.as_mut());
        let err = (0..200)
            .map(|i| (rhs[(i, 0)] - x[i]).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-12, "{err:e}");
    }

    /// The lower triangle of the 5-point Laplacian of a k×k grid plus `shift`·I (dense enough
    /// at k = 40 to exercise many supernodes; the tridiagonal one has chains of them).
    fn grid(k: usize, shift: f64) -> SparseColMat<u32, f64> {
        let id = |i: usize, j: usize| (i * k + j) as u32;
        let mut t = Vec::new();
        for i in 0..k {
            for j in 0..k {
                t.push(Triplet::new(id(i, j), id(i, j), 4.0 + shift));
                if i + 1 < k {
                    t.push(Triplet::new(id(i + 1, j), id(i, j), -1.0));
                }
                if j + 1 < k {
                    t.push(Triplet::new(id(i, j + 1), id(i, j), -1.0));
                }
            }
        }
        SparseColMat::try_new_from_triplets(k * k, k * k, &t).unwrap()
    }

    #[test]
    fn a_refactored_matrix_solves_like_a_fresh_factor_of_it() {
        for (first, second) in [
            (tridiagonal(300, 2.5), tridiagonal(300, 3.7)),
            (grid(40, 0.1), grid(40, 2.0)),
        ] {
            let s = Symbolic::analyze(&first).unwrap();
            let mut reused = Factor::new(&s, &first, Par::Seq).unwrap();
            // A failed refactor in between must not leave anything behind either.
            let mut bad = second.clone();
            bad.val_mut().iter_mut().for_each(|v| *v = -v.abs());
            assert!(reused.refactor(&bad, Par::Seq).is_err());
            reused.refactor(&second, Par::Seq).unwrap();
            let fresh = Factor::new(&s, &second, Par::Seq).unwrap();
            let n = second.ncols();
            let rhs = faer::Mat::<f64>::from_fn(n, 2, |i, c| ((i + 7 * c) as f64 * 0.61).cos());
            let (mut a, mut b) = (rhs.clone(), rhs);
            reused.solve_in_place(a.as_mut());
            fresh.solve_in_place(b.as_mut());
            let diff = (0..n)
                .flat_map(|i| [(i, 0), (i, 1)])
                .map(|ij| (a[ij] - b[ij]).abs())
                .fold(0.0, f64::max);
            assert!(diff < 1e-13, "{diff:e}");
        }
    }
}
