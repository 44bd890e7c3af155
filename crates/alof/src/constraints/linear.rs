//! General linear constraints over the 2N unknowns x = [u; v] (§5), the coupled 2N system, and
//! its basis solutions.
//!
//! Constraint rows C (m×2N) with weights W = diag(w) (m×m) and right-hand sides d = D p that
//! are linear in a short parameter vector p (D is m×P): a pin has the parameters (c_u, c_v), a
//! line a·t = d its offset d, a segment its end points (P_u, P_v, Q_u, Q_v). The problem
//!
//!   min_x xᵀ (I₂ ⊗ B) x + μ² ‖W^{1/2} (C x − d)‖²
//!
//! has the normal equations
//!
//!   K₂ x = μ² Cᵀ W d,   K₂ = blockdiag(B, B) + μ² Cᵀ W C   (2N×2N, SPD when the constraints
//!                                                           determine the map),
//!
//! so x = G p with the basis G = K₂⁻¹ μ² Cᵀ W D (2N×P, one solve with P right-hand sides).
//! Moving pins, translating lines (new offsets) and moving segment end points only change p:
//! O(2N·P) per update, no solve. Changing a line's DIRECTION changes C, hence K₂: a new numeric
//! factorization of the 2N system (the symbolic analysis is reused when the pattern is the
//! same, which it is because every line row stores both of its coefficients, even a zero one)
//! and a new basis solve — see [`PreparedLinear::refactor`]; its cost against the N×N
//! preparation of pins is in `BENCHMARKS-constraints.md` (`alof-bench bench-pins`).
//!
//! Rows that touch only u or only v, the same rows for both (pins and segments), give
//! Cᵀ W C = blockdiag(E W Eᵀ, E W Eᵀ): K₂ = I₂ ⊗ K and the 2N system splits into two N×N
//! systems with one matrix — the decoupled path of [`super::point`], 4× cheaper in basis
//! memory and update time. [`LinearRows::is_decoupled`] tells which applies.

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Mat, Side};
use rayon::prelude::*;

use crate::Error;
use crate::align::factor::{Factor, Symbolic};

use crate::align::factor::parallelism as factor_parallelism;

/// Constraint rows over x = [u; v] (index j < N is u_j, N + j is v_j), with weights and
/// right-hand sides linear in parameters.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinearRows {
    n: usize,
    n_params: usize,
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    coefs: Vec<f64>,
    weights: Vec<f64>,
    rhs_ptr: Vec<usize>,
    rhs_params: Vec<u32>,
    rhs_coefs: Vec<f64>,
}

impl LinearRows {
    /// No rows yet, for a chart of `n` vertices (2n unknowns).
    pub fn new(n: usize) -> LinearRows {
        LinearRows {
            n,
            row_ptr: vec![0],
            rhs_ptr: vec![0],
            ..LinearRows::default()
        }
    }

    /// Vertices N of the chart.
    pub fn n_vertices(&self) -> usize {
        self.n
    }

    /// Number of rows m.
    pub fn n_rows(&self) -> usize {
        self.weights.len()
    }

    /// Number of parameters P.
    pub fn n_params(&self) -> usize {
        self.n_params
    }

    /// Reserves `count` new parameters; returns the index of the first.
    pub fn add_params(&mut self, count: usize) -> usize {
        let first = self.n_params;
        self.n_params += count;
        first
    }

    /// Appends the row Σ coef·x_j = Σ coef·p_q with weight w (> 0). Terms are (unknown index
    /// < 2N, coefficient) and (parameter index, coefficient).
    pub fn push_row(&mut self, terms: &[(usize, f64)], weight: f64, rhs: &[(usize, f64)]) {
        for &(j, c) in terms {
            assert!(j < 2 * self.n, "unknown {j} out of range");
            self.cols.push(j as u32);
            self.coefs.push(c);
        }
        for &(q, c) in rhs {
            assert!(q < self.n_params, "parameter {q} not reserved");
            self.rhs_params.push(q as u32);
            self.rhs_coefs.push(c);
        }
        self.row_ptr.push(self.cols.len());
        self.rhs_ptr.push(self.rhs_params.len());
        self.weights.push(weight);
    }

    /// A pin t_i = (p_q, p_{q+1}): two rows, two new parameters; returns q.
    pub fn push_point(&mut self, vertex: usize, weight: f64) -> usize {
        let q = self.add_params(2);
        self.push_row(&[(vertex, 1.0)], weight, &[(q, 1.0)]);
        self.push_row(&[(self.n + vertex, 1.0)], weight, &[(q + 1, 1.0)]);
        q
    }

    /// Vertex i at P + s (Q − P) with (P_u, P_v, Q_u, Q_v) = parameters q..q+4: two rows.
    pub fn push_segment_point(&mut self, vertex: usize, s: f64, weight: f64, q: usize) {
        self.push_row(&[(vertex, 1.0)], weight, &[(q, 1.0 - s), (q + 2, s)]);
        self.push_row(
            &[(self.n + vertex, 1.0)],
            weight,
            &[(q + 1, 1.0 - s), (q + 3, s)],
        );
    }

    /// a·t_i = p_q for every vertex i: one row each (both coefficients stored, even a zero
    /// one, so that another direction keeps the pattern), one new parameter; returns q.
    pub fn push_line(&mut self, vertices: &[usize], normal: [f64; 2], weight: f64) -> usize {
        let q = self.add_params(1);
        for &i in vertices {
            self.push_row(
                &[(i, normal[0]), (self.n + i, normal[1])],
                weight,
                &[(q, 1.0)],
            );
        }
        q
    }

    /// The terms of row r.
    pub fn row(&self, r: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        (self.row_ptr[r]..self.row_ptr[r + 1]).map(|k| (self.cols[k] as usize, self.coefs[k]))
    }

    /// Weight of row r.
    pub fn weight(&self, r: usize) -> f64 {
        self.weights[r]
    }

    /// d = D p.
    pub fn rhs(&self, params: &[f64]) -> Vec<f64> {
        assert_eq!(params.len(), self.n_params, "one value per parameter");
        (0..self.n_rows())
            .map(|r| {
                (self.rhs_ptr[r]..self.rhs_ptr[r + 1])
                    .map(|k| self.rhs_coefs[k] * params[self.rhs_params[k] as usize])
                    .sum()
            })
            .collect()
    }

    /// C x − d for the map `uv` (length N), one value per row.
    pub fn residuals(&self, uv: &[[f64; 2]], params: &[f64]) -> Vec<f64> {
        let d = self.rhs(params);
        (0..self.n_rows())
            .map(|r| {
                let cx: f64 = self
                    .row(r)
                    .map(|(j, c)| {
                        if j < self.n {
                            c * uv[j][0]
                        } else {
                            c * uv[j - self.n][1]
                        }
                    })
                    .sum();
                cx - d[r]
            })
            .collect()
    }

    /// True when every row has one term with coefficient 1 (a pin row on u or on v), so that
    /// the rows on u and on v can be solved with one N×N matrix if they hit the same vertices
    /// with the same weights.
    pub fn is_decoupled(&self) -> bool {
        let mut u_rows: Vec<(usize, u64)> = Vec::new();
        let mut v_rows: Vec<(usize, u64)> = Vec::new();
        for r in 0..self.n_rows() {
            let mut terms = self.row(r);
            let (Some((j, c)), None) = (terms.next(), terms.next()) else {
                return false;
            };
            if c != 1.0 {
                return false;
            }
            let w = self.weights[r].to_bits();
            if j < self.n {
                u_rows.push((j, w));
            } else {
                v_rows.push((j - self.n, w));
            }
        }
        u_rows.sort_unstable();
        v_rows.sort_unstable();
        u_rows == v_rows
    }

    /// Lower triangle of μ² Cᵀ W C as (row, column, value), row ≥ column, unsorted.
    fn normal_triplets(&self, mu2: f64) -> Vec<(u32, u32, f64)> {
        let mut t = Vec::new();
        for r in 0..self.n_rows() {
            let w = mu2 * self.weights[r];
            let (s, e) = (self.row_ptr[r], self.row_ptr[r + 1]);
            for a in s..e {
                for b in s..e {
                    if self.cols[a] >= self.cols[b] {
                        t.push((
                            self.cols[a],
                            self.cols[b],
                            w * self.coefs[a] * self.coefs[b],
                        ));
                    }
                }
            }
        }
        t
    }
}

/// K₂ = blockdiag(B, B) + μ² Cᵀ W C, lower triangle, CSC with sorted rows.
fn coupled_matrix(
    b: &SparseColMat<u32, f64>,
    rows: &LinearRows,
    mu2: f64,
) -> Result<SparseColMat<u32, f64>, Error> {
    let n = b.ncols();
    let nn = 2 * n;
    if nn > u32::MAX as usize / 2 {
        return Err(Error::MalformedInput {
            reason: format!("{n} vertices: too many for the coupled 2N system"),
        });
    }
    let mut extra = rows.normal_triplets(mu2);
    extra.sort_unstable_by_key(|&(r, c, _)| (c, r));
    let bp = b.symbolic().col_ptr();
    let bi = b.symbolic().row_idx();
    let bv = b.val();
    let mut col_ptr = Vec::with_capacity(nn + 1);
    let mut row_idx = Vec::with_capacity(2 * bv.len() + extra.len());
    let mut vals = Vec::with_capacity(2 * bv.len() + extra.len());
    col_ptr.push(0u32);
    let mut e = 0;
    for j in 0..nn {
        let (jb, off) = if j < n { (j, 0) } else { (j - n, n) };
        let mut merged: Vec<(u32, f64)> = (bp[jb] as usize..bp[jb + 1] as usize)
            .filter(|&k| bi[k] as usize >= jb)
            .map(|k| ((bi[k] as usize + off) as u32, bv[k]))
            .collect();
        while e < extra.len() && extra[e].1 as usize == j {
            merged.push((extra[e].0, extra[e].2));
            e += 1;
        }
        merged.sort_by_key(|p| p.0);
        let before = row_idx.len();
        for (r, v) in merged {
            if row_idx.len() > before && *row_idx.last().expect("non-empty") == r {
                *vals.last_mut().expect("non-empty") += v;
            } else {
                row_idx.push(r);
                vals.push(v);
            }
        }
        col_ptr.push(row_idx.len() as u32);
    }
    let symbolic = SymbolicSparseColMat::new_checked(nn, nn, col_ptr, None, row_idx);
    Ok(SparseColMat::new(symbolic, vals))
}

/// The coupled 2N system factored once for given rows, weights and μ², with the basis
/// G = K₂⁻¹ μ² Cᵀ W D (see the module docs).
#[derive(Debug)]
pub struct PreparedLinear {
    n: usize,
    n_params: usize,
    mu2: f64,
    rows: LinearRows,
    symbolic: Symbolic,
    pattern: (Vec<u32>, Vec<u32>),
    factor: Factor,
    /// Per vertex i: G[i, 0..P] then G[N + i, 0..P].
    basis: Vec<f64>,
}

impl PreparedLinear {
    /// Builds and factors K₂ (a new symbolic analysis of its pattern) and solves for G.
    pub fn new(
        b: &SparseColMat<u32, f64>,
        rows: &LinearRows,
        mu2: f64,
    ) -> Result<PreparedLinear, Error> {
        let k2 = coupled_matrix(b, rows, mu2)?;
        let symbolic = Symbolic::analyze(&k2)?;
        Self::with_symbolic(b, rows, mu2, k2, symbolic)
    }

    /// The same chart with other rows (e.g. a line turned to a new direction): reuses this
    /// system's symbolic analysis when K₂'s pattern did not change, analyses anew otherwise.
    /// Costs one numeric factorization of the 2N system and one basis solve.
    pub fn refactor(
        &self,
        b: &SparseColMat<u32, f64>,
        rows: &LinearRows,
        mu2: f64,
    ) -> Result<PreparedLinear, Error> {
        let k2 = coupled_matrix(b, rows, mu2)?;
        let same = k2.symbolic().col_ptr() == self.pattern.0.as_slice()
            && k2.symbolic().row_idx() == self.pattern.1.as_slice();
        let symbolic = if same {
            self.symbolic.clone()
        } else {
            Symbolic::analyze(&k2)?
        };
        Self::with_symbolic(b, rows, mu2, k2, symbolic)
    }

    fn with_symbolic(
        b: &SparseColMat<u32, f64>,
        rows: &LinearRows,
        mu2: f64,
        k2: SparseColMat<u32, f64>,
        symbolic: Symbolic,
    ) -> Result<PreparedLinear, Error> {
        let n = b.ncols();
        assert_eq!(rows.n_vertices(), n, "rows built for another chart");
        let factor = Factor::new(&symbolic, &k2, factor_parallelism(2 * n))?;
        let pattern = (
            k2.symbolic().col_ptr().to_vec(),
            k2.symbolic().row_idx().to_vec(),
        );
        drop(k2);
        let p = rows.n_params();
        // Column q of μ² Cᵀ W D: Σ_r μ² w_r D_rq C_rᵀ.
        let mut g = Mat::<f64>::zeros(2 * n, p);
        for r in 0..rows.n_rows() {
            let w = mu2 * rows.weights[r];
            for k in rows.rhs_ptr[r]..rows.rhs_ptr[r + 1] {
                let (q, dc) = (rows.rhs_params[k] as usize, rows.rhs_coefs[k]);
                for (j, c) in rows.row(r) {
                    g[(j, q)] += w * dc * c;
                }
            }
        }
        factor.solve_in_place(g.as_mut());
        let mut basis = vec![0.0; 2 * n * p];
        for q in 0..p {
            let gc = g.col(q).try_as_col_major().expect("contiguous").as_slice();
            for i in 0..n {
                basis[i * 2 * p + q] = gc[i];
                basis[i * 2 * p + p + q] = gc[n + i];
            }
        }
        Ok(PreparedLinear {
            n,
            n_params: p,
            mu2,
            rows: rows.clone(),
            symbolic,
            pattern,
            factor,
            basis,
        })
    }

    /// The rows this system was built for.
    pub fn rows(&self) -> &LinearRows {
        &self.rows
    }

    /// The absolute μ².
    pub fn mu2(&self) -> f64 {
        self.mu2
    }

    /// The symbolic analysis of K₂'s pattern.
    pub fn symbolic(&self) -> &Symbolic {
        &self.symbolic
    }

    /// x = G p into `uv` (length N). O(2NP), no solve.
    pub fn update(&self, params: &[f64], uv: &mut [[f64; 2]]) {
        let p = self.n_params;
        assert_eq!(params.len(), p, "one value per parameter");
        assert_eq!(uv.len(), self.n, "one output per chart vertex");
        if p == 0 {
            uv.iter_mut().for_each(|x| *x = [0.0, 0.0]);
            return;
        }
        uv.par_chunks_mut(4096)
            .zip(self.basis.par_chunks(4096 * 2 * p))
            .for_each(|(out, rows)| {
                for (o, row) in out.iter_mut().zip(rows.chunks_exact(2 * p)) {
                    let (gu, gv) = row.split_at(p);
                    let u: f64 = gu.iter().zip(params).map(|(g, c)| g * c).sum();
                    let v: f64 = gv.iter().zip(params).map(|(g, c)| g * c).sum();
                    *o = [u, v];
                }
            });
    }

    /// The same map by a direct solve K₂ x = μ² Cᵀ W d (one right-hand side).
    pub fn solve_direct(&self, params: &[f64]) -> Vec<[f64; 2]> {
        let d = self.rows.rhs(params);
        let mut rhs = Mat::<f64>::zeros(2 * self.n, 1);
        for (r, dr) in d.iter().enumerate() {
            let w = self.mu2 * self.rows.weights[r];
            for (j, c) in self.rows.row(r) {
                rhs[(j, 0)] += w * c * dr;
            }
        }
        self.factor.solve_in_place(rhs.as_mut());
        (0..self.n)
            .map(|i| [rhs[(i, 0)], rhs[(self.n + i, 0)]])
            .collect()
    }
}

/// How well constraint rows determine the map, measured on the free layout f (see the
/// module docs of [`super`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gauge {
    /// Spread-equivalent conditioning of the affine gauge: with Φ the 6 affine functions of the
    /// free layout (1, f̃_u, f̃_v on u and on v, f̃ centred at the weighted centroid of the
    /// constrained vertices and scaled to unit RMS radius) and M = W^{1/2} C Φ (m×6),
    /// γ = σ_min(M)/σ_max(M) and this is γ/√(1 − γ²), capped at 1. For pins it equals the
    /// spread of the pins' free positions exactly. 0: the rows leave an affine motion free.
    pub free_spread: f64,
    /// Spread of the images of the constrained vertices under the least-squares affine map
    /// the rows ask for (the targets themselves for pins that it fits exactly); 0 when the
    /// rows ask for a map that collapses them onto a line. 0 also when `free_spread` is 0.
    pub target_spread: f64,
    /// The affine map asked for reverses orientation (det < 0): the output is mirrored.
    pub mirrored: bool,
}

/// Measures [`Gauge`] for `rows` with right-hand side parameters `params` on the free layout.
pub fn gauge(rows: &LinearRows, params: &[f64], free: &[[f64; 2]]) -> Gauge {
    let n = rows.n_vertices();
    let vertex = |j: usize| if j < n { j } else { j - n };
    // Weighted centroid and RMS radius of the constrained vertices.
    let (mut wsum, mut c) = (0.0, [0.0; 2]);
    for r in 0..rows.n_rows() {
        for (j, _) in rows.row(r) {
            let f = free[vertex(j)];
            wsum += rows.weight(r);
            c[0] += rows.weight(r) * f[0];
            c[1] += rows.weight(r) * f[1];
        }
    }
    let none = Gauge {
        free_spread: 0.0,
        target_spread: 0.0,
        mirrored: false,
    };
    if wsum <= 0.0 || wsum.is_nan() {
        return none;
    }
    c = [c[0] / wsum, c[1] / wsum];
    let mut r2 = 0.0;
    let mut cov = [0.0; 3];
    for r in 0..rows.n_rows() {
        for (j, _) in rows.row(r) {
            let f = free[vertex(j)];
            let d = [f[0] - c[0], f[1] - c[1]];
            let w = rows.weight(r);
            r2 += w * (d[0] * d[0] + d[1] * d[1]);
            cov[0] += w * d[0] * d[0];
            cov[1] += w * d[0] * d[1];
            cov[2] += w * d[1] * d[1];
        }
    }
    let scale = (r2 / wsum).sqrt();
    if scale <= 0.0 || scale.is_nan() {
        return none;
    }
    let phi = |i: usize| {
        [
            1.0,
            (free[i][0] - c[0]) / scale,
            (free[i][1] - c[1]) / scale,
        ]
    };
    let d = rows.rhs(params);
    let mut mtm = Mat::<f64>::zeros(6, 6);
    let mut mtd = [0.0; 6];
    for (r, dr) in d.iter().enumerate() {
        let mut m = [0.0; 6];
        for (j, coef) in rows.row(r) {
            let (block, i) = if j < n { (0, j) } else { (3, j - n) };
            let p = phi(i);
            for a in 0..3 {
                m[block + a] += coef * p[a];
            }
        }
        let w = rows.weight(r);
        for a in 0..6 {
            mtd[a] += w * m[a] * dr;
            for b in 0..6 {
                mtm[(a, b)] += w * m[a] * m[b];
            }
        }
    }
    let Ok(evd) = mtm.self_adjoint_eigen(Side::Lower) else {
        return none;
    };
    let s = evd.S().column_vector();
    let (lmin, lmax) = (s[0].max(0.0), s[5]);
    if lmax <= 0.0 || lmax.is_nan() {
        return none;
    }
    let g2 = lmin / lmax;
    let free_spread = if g2 >= 0.5 {
        1.0
    } else {
        (g2 / (1.0 - g2)).sqrt()
    };
    if g2 <= 1e-14 || g2.is_nan() {
        return Gauge {
            free_spread,
            ..none
        };
    }
    // θ = (MᵀWM)⁻¹ MᵀW d through the eigendecomposition.
    let u = evd.U();
    let mut theta = [0.0; 6];
    for k in 0..6 {
        let proj: f64 = (0..6).map(|a| u[(a, k)] * mtd[a]).sum::<f64>() / s[k];
        for a in 0..6 {
            theta[a] += proj * u[(a, k)];
        }
    }
    // Linear part w.r.t. the unscaled free coordinates, then the images' covariance L F Lᵀ.
    let l = [
        [theta[1] / scale, theta[2] / scale],
        [theta[4] / scale, theta[5] / scale],
    ];
    let lf = [
        [
            l[0][0] * cov[0] + l[0][1] * cov[1],
            l[0][0] * cov[1] + l[0][1] * cov[2],
        ],
        [
            l[1][0] * cov[0] + l[1][1] * cov[1],
            l[1][0] * cov[1] + l[1][1] * cov[2],
        ],
    ];
    let img = [
        lf[0][0] * l[0][0] + lf[0][1] * l[0][1],
        lf[0][0] * l[1][0] + lf[0][1] * l[1][1],
        lf[1][0] * l[1][0] + lf[1][1] * l[1][1],
    ];
    let half_tr = 0.5 * (img[0] + img[2]);
    let disc = (0.25 * (img[0] - img[2]).powi(2) + img[1] * img[1]).sqrt();
    let (i1, i2) = (half_tr + disc, (half_tr - disc).max(0.0));
    let target_spread = if i1 > 0.0 && i1.is_finite() {
        (i2 / i1).sqrt()
    } else {
        0.0
    };
    Gauge {
        free_spread,
        target_spread,
        mirrored: l[0][0] * l[1][1] - l[0][1] * l[1][0] < 0.0,
    }
}
