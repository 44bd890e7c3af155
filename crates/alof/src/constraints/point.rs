//! Point constraints on the decoupled N×N system (§4, Eqs. 9–10) and the basis solutions g_k
//! that make moving pins cost O(sN).
//!
//! With s constrained vertices i_1 … i_s, weights w_k and targets c_k ∈ ℝ², the soft problem
//!
//!   min_T tr(T B Tᵀ) + μ² Σ_k w_k ‖c_k − t_{i_k}‖²                                  (Eq. 9)
//!
//! (T = [u v]ᵀ is 2×N) has the normal equations, one per coordinate with the same matrix,
//!
//!   K Tᵀ = μ² E W Cᵀ,   K = B + μ² Σ_k w_k e_{i_k} e_{i_k}ᵀ = B + μ² E W Eᵀ,          (Eq. 10)
//!
//! E = [e_{i_1} … e_{i_s}] (N×s), W = diag(w), C = [c_1 … c_s] (2×s). K only changes B's
//! diagonal, which B always stores, so K has B's sparsity pattern and one symbolic analysis of
//! B serves every set of pins. Solving K G = μ² E W once, s right-hand sides, gives the basis
//! G = [g_1 … g_s] (N×s), and then for ANY targets
//!
//!   Tᵀ = G Cᵀ,  i.e.  T = Σ_k c_k g_kᵀ,  u = G c_u,  v = G c_v:
//!
//! moving pins costs 2sN multiply-adds and no solve. Since B𝟏 = 0, K𝟏 = μ² E W 𝟏_s, so
//! Σ_k g_k = 𝟏 exactly: the map is an affine combination of the targets (translating all
//! targets translates the map, and any affine change of the targets changes the map by the
//! same affine map).

use faer::sparse::SparseColMat;
use faer::{Mat, MatMut};
use rayon::prelude::*;

use crate::Error;
use crate::align::factor::{Factor, Symbolic};

use crate::align::factor::parallelism as factor_parallelism;
use crate::align::sparse::diagonal_position;

/// Rows per parallel work unit of the basis product (small enough that 2 cores share a
/// 100k-vertex chart evenly, large enough to amortise rayon's scheduling).
const ROWS_PER_TASK: usize = 8192;

/// K = B + μ² E W Eᵀ factored once, with the basis G = K⁻¹ μ² E W, for one set of constrained
/// vertices and weights (see the module docs).
///
/// Memory: the factor plus G, 8·N·s bytes (s the constrained vertices).
#[derive(Debug)]
pub struct PreparedPins {
    n: usize,
    vertices: Vec<u32>,
    weights: Vec<f64>,
    mu2: f64,
    factor: Factor,
    /// G column-major (`basis[k * N + i]` = g_k[i]): one contiguous vector per pin, so a
    /// single dragged pin costs one pass over its g_k ([`PreparedPins::update_changed`]).
    basis: Vec<f64>,
}

impl PreparedPins {
    /// Factors K = B + μ² Σ_k w_k e_{i_k} e_{i_k}ᵀ with the symbolic analysis `symbolic` of B's
    /// pattern and solves K G = μ² E W (all s columns in one call).
    ///
    /// `vertices` are chart-local (< N); a vertex may appear more than once (its weights add up
    /// in K and it gets one basis vector per appearance). `mu2` is the absolute μ² (area
    /// units, like B); weights must be finite and > 0. Fails with [`Error::Numerical`] when K
    /// is not numerically positive definite: on a flat or developable chart B's null space
    /// holds the affine functions, so fewer than 3 non-collinear pins leave K singular.
    pub fn new(
        b: &SparseColMat<u32, f64>,
        symbolic: &Symbolic,
        vertices: &[u32],
        weights: &[f64],
        mu2: f64,
    ) -> Result<PreparedPins, Error> {
        let n = b.ncols();
        assert_eq!(
            vertices.len(),
            weights.len(),
            "one weight per pinned vertex"
        );
        assert!(
            vertices.iter().all(|&v| (v as usize) < n),
            "pinned vertex out of range"
        );
        let mut k = b.clone();
        for (&v, &w) in vertices.iter().zip(weights) {
            let pos = diagonal_position(b, v as usize).ok_or_else(|| {
                Error::Invariant(format!("B stores no diagonal entry in column {v}"))
            })?;
            k.val_mut()[pos] += mu2 * w;
        }
        let factor = Factor::new(symbolic, &k, factor_parallelism(n))?;
        drop(k);
        let s = vertices.len();
        let mut g = Mat::<f64>::zeros(n, s);
        for (col, (&v, &w)) in vertices.iter().zip(weights).enumerate() {
            g[(v as usize, col)] = mu2 * w;
        }
        factor.solve_in_place(g.as_mut());
        let mut basis = Vec::with_capacity(n * s);
        for col in 0..s {
            basis.extend_from_slice(
                g.col(col)
                    .try_as_col_major()
                    .expect("contiguous")
                    .as_slice(),
            );
        }
        drop(g);
        Ok(PreparedPins {
            n,
            vertices: vertices.to_vec(),
            weights: weights.to_vec(),
            mu2,
            factor,
            basis,
        })
    }

    /// Number of constrained vertices s.
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    /// True when no vertex is constrained.
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }

    /// The constrained (chart-local) vertices, in basis order.
    pub fn vertices(&self) -> &[u32] {
        &self.vertices
    }

    /// Their weights.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The absolute μ².
    pub fn mu2(&self) -> f64 {
        self.mu2
    }

    /// Basis vector g_k (length N).
    pub fn basis_vector(&self, k: usize) -> &[f64] {
        &self.basis[k * self.n..(k + 1) * self.n]
    }

    /// T = Σ_k c_k g_kᵀ into `uv` (length N): u = G c_u, v = G c_v. O(sN), no solve;
    /// parallel over blocks of rows, each block accumulating over the s basis vectors while
    /// it stays in cache (G is read once). `targets` has one entry per constrained vertex, in
    /// the order of [`PreparedPins::vertices`].
    pub fn update(&self, targets: &[[f64; 2]], uv: &mut [[f64; 2]]) {
        let s = self.len();
        assert_eq!(targets.len(), s, "one target per constrained vertex");
        assert_eq!(uv.len(), self.n, "one output per chart vertex");
        let n = self.n;
        uv.par_chunks_mut(ROWS_PER_TASK)
            .enumerate()
            .for_each(|(block, out)| {
                let start = block * ROWS_PER_TASK;
                let len = out.len();
                let col = |k: usize| &self.basis[k * n + start..k * n + start + len];
                out.iter_mut().for_each(|p| *p = [0.0, 0.0]);
                // Four basis vectors per pass: a quarter of the traffic on the output block.
                let mut k = 0;
                while k + 4 <= s {
                    let (g0, g1, g2, g3) = (col(k), col(k + 1), col(k + 2), col(k + 3));
                    let c = &targets[k..k + 4];
                    for (i, o) in out.iter_mut().enumerate() {
                        let (a, b, d, e) = (g0[i], g1[i], g2[i], g3[i]);
                        o[0] += a * c[0][0] + b * c[1][0] + d * c[2][0] + e * c[3][0];
                        o[1] += a * c[0][1] + b * c[1][1] + d * c[2][1] + e * c[3][1];
                    }
                    k += 4;
                }
                for (k, c) in targets.iter().enumerate().skip(k) {
                    for (o, &gi) in out.iter_mut().zip(col(k)) {
                        o[0] += gi * c[0];
                        o[1] += gi * c[1];
                    }
                }
            });
    }

    /// Moves the map `uv` (the result of [`PreparedPins::update`] for `old` targets) to the
    /// map of `new` targets by T += Σ_{k: c_k changed} (c_k^new − c_k^old) g_kᵀ: O(N) per
    /// moved pin, whatever s — the drag of one pin costs one pass over one g_k. Agrees with a
    /// full update up to rounding (which does not build up: each step adds a few ulps).
    pub fn update_changed(&self, old: &[[f64; 2]], new: &[[f64; 2]], uv: &mut [[f64; 2]]) {
        let s = self.len();
        assert!(
            old.len() == s && new.len() == s,
            "one target per constrained vertex"
        );
        assert_eq!(uv.len(), self.n, "one output per chart vertex");
        let n = self.n;
        for (k, (a, b)) in old.iter().zip(new).enumerate() {
            let d = [b[0] - a[0], b[1] - a[1]];
            if d == [0.0, 0.0] {
                continue;
            }
            let g = &self.basis[k * n..(k + 1) * n];
            uv.par_chunks_mut(ROWS_PER_TASK)
                .zip(g.par_chunks(ROWS_PER_TASK))
                .for_each(|(out, g)| {
                    for (o, &gi) in out.iter_mut().zip(g) {
                        o[0] += gi * d[0];
                        o[1] += gi * d[1];
                    }
                });
        }
    }

    /// The same map by a direct solve K Tᵀ = μ² E W Cᵀ (two right-hand sides, one solve with
    /// the stored factor): the reference [`PreparedPins::update`] is tested against.
    pub fn solve_direct(&self, targets: &[[f64; 2]]) -> Vec<[f64; 2]> {
        assert_eq!(
            targets.len(),
            self.len(),
            "one target per constrained vertex"
        );
        let mut rhs = Mat::<f64>::zeros(self.n, 2);
        for ((&v, &w), c) in self.vertices.iter().zip(&self.weights).zip(targets) {
            rhs[(v as usize, 0)] += self.mu2 * w * c[0];
            rhs[(v as usize, 1)] += self.mu2 * w * c[1];
        }
        self.solve_in_place(rhs.as_mut());
        (0..self.n).map(|i| [rhs[(i, 0)], rhs[(i, 1)]]).collect()
    }

    /// Solves K X = R in place with the stored factor (any number of columns).
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
        self.factor.solve_in_place(rhs);
    }
}

/// Spread of a weighted point set: σ_min/σ_max of the centred 2×k matrix
/// [√w_1 (p_1 − p̄) … √w_k (p_k − p̄)] (p̄ the weighted mean), in [0, 1]: 1 for points spread
/// evenly in both directions (e.g. an equilateral triangle), 0 for collinear (or coincident)
/// points. Scale- and rotation-invariant.
pub fn spread(points: &[[f64; 2]], weights: &[f64]) -> f64 {
    let [sxx, sxy, syy] = weighted_covariance(points, weights);
    let half_tr = 0.5 * (sxx + syy);
    let disc = (0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy).sqrt();
    let (l1, l2) = (half_tr + disc, (half_tr - disc).max(0.0));
    if l1 > 0.0 && l1.is_finite() {
        (l2 / l1).sqrt()
    } else {
        0.0
    }
}

/// Weighted covariance (Σ w (p − p̄)(p − p̄)ᵀ) as [xx, xy, yy].
fn weighted_covariance(points: &[[f64; 2]], weights: &[f64]) -> [f64; 3] {
    let wsum: f64 = weights.iter().sum();
    if wsum <= 0.0 || wsum.is_nan() {
        return [0.0; 3];
    }
    let mut c = [0.0; 2];
    for (p, &w) in points.iter().zip(weights) {
        c[0] += w * p[0] / wsum;
        c[1] += w * p[1] / wsum;
    }
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (p, &w) in points.iter().zip(weights) {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        sxx += w * dx * dx;
        sxy += w * dx * dy;
        syy += w * dy * dy;
    }
    [sxx, sxy, syy]
}

/// An orientation-preserving similarity z ↦ a z + b of the plane in complex form (a = scale ·
/// e^{iθ}, b the translation): (u, v) ↦ (a₀u − a₁v + b₀, a₁u + a₀v + b₁).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similarity {
    /// a as (re, im).
    pub a: [f64; 2],
    /// b.
    pub b: [f64; 2],
}

impl Similarity {
    /// Applies the map.
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.a[0] * p[0] - self.a[1] * p[1] + self.b[0],
            self.a[1] * p[0] + self.a[0] * p[1] + self.b[1],
        ]
    }

    /// The uniform scale |a|.
    pub fn scale(&self) -> f64 {
        self.a[0].hypot(self.a[1])
    }

    /// The translation minimising Σ w_k |f_k + b − c_k|² (b = weighted mean of c − f): the
    /// 1-pin rule. Exact for a single point.
    pub fn fit_translation(free: &[[f64; 2]], targets: &[[f64; 2]], weights: &[f64]) -> Similarity {
        let wsum: f64 = weights.iter().sum();
        let mut b = [0.0; 2];
        for ((f, c), &w) in free.iter().zip(targets).zip(weights) {
            b[0] += w * (c[0] - f[0]) / wsum;
            b[1] += w * (c[1] - f[1]) / wsum;
        }
        Similarity { a: [1.0, 0.0], b }
    }

    /// The similarity minimising Σ w_k |a f_k + b − c_k|² (complex least squares about the
    /// weighted means): the 2-pin rule, exact for two points. `None` when the free points
    /// coincide (no similarity is determined).
    pub fn fit(free: &[[f64; 2]], targets: &[[f64; 2]], weights: &[f64]) -> Option<Similarity> {
        let wsum: f64 = weights.iter().sum();
        let mean = |pts: &[[f64; 2]]| {
            let mut m = [0.0; 2];
            for (p, &w) in pts.iter().zip(weights) {
                m[0] += w * p[0] / wsum;
                m[1] += w * p[1] / wsum;
            }
            m
        };
        let (mf, mc) = (mean(free), mean(targets));
        let (mut re, mut im, mut den) = (0.0, 0.0, 0.0);
        for ((f, c), &w) in free.iter().zip(targets).zip(weights) {
            let (fr, fi) = (f[0] - mf[0], f[1] - mf[1]);
            let (cr, ci) = (c[0] - mc[0], c[1] - mc[1]);
            // Σ w (c − c̄) conj(f − f̄) / Σ w |f − f̄|².
            re += w * (cr * fr + ci * fi);
            im += w * (ci * fr - cr * fi);
            den += w * (fr * fr + fi * fi);
        }
        let extent = free
            .iter()
            .map(|f| f[0].abs().max(f[1].abs()))
            .fold(0.0, f64::max);
        if den <= 1e-24 * extent * extent * wsum || den.is_nan() {
            return None;
        }
        let a = [re / den, im / den];
        let b = [
            mc[0] - (a[0] * mf[0] - a[1] * mf[1]),
            mc[1] - (a[1] * mf[0] + a[0] * mf[1]),
        ];
        Some(Similarity { a, b })
    }
}

/// The least-squares affine map f ↦ L f + t taking the weighted points `free` to `targets`, as
/// (L row-major, t); `None` when the free points are collinear (L not determined).
pub fn fit_affine(
    free: &[[f64; 2]],
    targets: &[[f64; 2]],
    weights: &[f64],
) -> Option<([[f64; 2]; 2], [f64; 2])> {
    let wsum: f64 = weights.iter().sum();
    let mean = |pts: &[[f64; 2]]| {
        let mut m = [0.0; 2];
        for (p, &w) in pts.iter().zip(weights) {
            m[0] += w * p[0] / wsum;
            m[1] += w * p[1] / wsum;
        }
        m
    };
    let (mf, mc) = (mean(free), mean(targets));
    let [sxx, sxy, syy] = weighted_covariance(free, weights);
    let det = sxx * syy - sxy * sxy;
    if det <= 1e-14 * (sxx + syy) * (sxx + syy) || det.is_nan() {
        return None;
    }
    // L = (Σ w c̃ f̃ᵀ)(Σ w f̃ f̃ᵀ)⁻¹.
    let mut cf = [[0.0; 2]; 2];
    for ((f, c), &w) in free.iter().zip(targets).zip(weights) {
        let ft = [f[0] - mf[0], f[1] - mf[1]];
        let ct = [c[0] - mc[0], c[1] - mc[1]];
        for r in 0..2 {
            for q in 0..2 {
                cf[r][q] += w * ct[r] * ft[q];
            }
        }
    }
    let inv = [[syy / det, -sxy / det], [-sxy / det, sxx / det]];
    let mut l = [[0.0; 2]; 2];
    for r in 0..2 {
        for q in 0..2 {
            l[r][q] = cf[r][0] * inv[0][q] + cf[r][1] * inv[1][q];
        }
    }
    let t = [
        mc[0] - (l[0][0] * mf[0] + l[0][1] * mf[1]),
        mc[1] - (l[1][0] * mf[0] + l[1][1] * mf[1]),
    ];
    Some((l, t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_is_one_for_a_square_and_zero_on_a_line() {
        let w = [1.0; 4];
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!((spread(&square, &w) - 1.0).abs() < 1e-12);
        let line = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [5.0, 5.0]];
        assert!(spread(&line, &w) < 1e-7);
        assert_eq!(spread(&[[1.0, 1.0]; 4], &w), 0.0);
    }

    #[test]
    fn similarity_and_affine_fits_are_exact_where_determined() {
        let w = [1.0, 1.0];
        let f = [[0.0, 0.0], [1.0, 0.0]];
        let c = [[2.0, 1.0], [2.0, 3.0]];
        let s = Similarity::fit(&f, &c, &w).unwrap();
        for (p, q) in f.iter().zip(&c) {
            let r = s.apply(*p);
            assert!((r[0] - q[0]).abs() < 1e-14 && (r[1] - q[1]).abs() < 1e-14);
        }
        assert!((s.scale() - 2.0).abs() < 1e-14);
        assert!(Similarity::fit(&[[1.0, 1.0]; 2], &c, &w).is_none());
        let f3 = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let c3 = [[1.0, 2.0], [3.0, 2.5], [0.5, 4.0]];
        let (l, t) = fit_affine(&f3, &c3, &[1.0; 3]).unwrap();
        for (p, q) in f3.iter().zip(&c3) {
            let r = [
                l[0][0] * p[0] + l[0][1] * p[1] + t[0],
                l[1][0] * p[0] + l[1][1] * p[1] + t[1],
            ];
            assert!((r[0] - q[0]).abs() < 1e-13 && (r[1] - q[1]).abs() < 1e-13);
        }
    }
}
