//! The multigrid V-cycle that preconditions the fine-level eigen iteration.
//!
//! On every level but the coarsest: Chebyshev smoothing with Jacobi scaling (degree `degree`,
//! on the interval [λ_max/`alpha`, λ_max] of D⁻¹B, λ_max bounded by Gershgorin's theorem),
//! the residual restricted by Pᵀ, the coarse correction prolonged by P, and the same smoothing
//! again. On the coarsest level, an exact solve with the sparse Cholesky factor of B_L + δI.
//! Pre- and post-smoothing apply the same polynomial, so the cycle is a symmetric positive
//! definite operator, as the eigen iteration needs.
//!
//! Why Chebyshev: B is a discrete Hessian energy (it measures how far each 1-ring is from an
//! affine image), a fourth-order operator, so the modes a coarse level cannot represent start
//! far lower in the spectrum of D⁻¹B than for a Laplacian; a polynomial smoother damps the
//! whole band [λ_max/α, λ_max] evenly, where damped Jacobi damps only its top.

use std::borrow::Cow;
use std::cell::RefCell;

use faer::{Mat, Par};
use rayon::prelude::*;

use crate::Error;
use crate::align::factor::{Factor, FillOrdering, Symbolic};
use crate::align::multilevel::coarsen::{Interpolation, Sparse};
use crate::align::multilevel::csr::{Block, MAX_BLOCK, ROW_CHUNK};
use crate::align::sparse::{Csr, diagonal_positions, mean_diagonal};

/// One smoothed level (the finest borrows the caller's matrix).
pub(crate) struct Level<'a> {
    pub(crate) b: Cow<'a, Csr>,
    inv_diag: Vec<f64>,
    lambda_max: f64,
}

impl<'a> Level<'a> {
    pub(crate) fn new(b: Cow<'a, Csr>) -> Level<'a> {
        let inv_diag: Vec<f64> = b
            .diagonal()
            .iter()
            .map(|&d| if d > 0.0 { 1.0 / d } else { 0.0 })
            .collect();
        // Gershgorin: λ_max(D⁻¹B) ≤ max_i Σ_j |b_ij| / b_ii, a guaranteed bound: an estimate
        // from below lets the Chebyshev polynomial amplify the modes above it, and the
        // iteration stalls (docs/method.md, "The eigen solver").
        let lambda_max = (0..b.n())
            .into_par_iter()
            .with_min_len(ROW_CHUNK)
            .map(|i| {
                inv_diag[i]
                    * b.val[b.ptr[i]..b.ptr[i + 1]]
                        .iter()
                        .map(|v| v.abs())
                        .sum::<f64>()
            })
            .reduce(|| 0.0, f64::max);
        Level {
            b,
            inv_diag,
            lambda_max,
        }
    }
}

/// Work vectors of one level, kept between cycles (fresh allocations of this size cost more
/// in page faults than the products themselves).
struct Work {
    x: Block,
    res: Block,
    d: Block,
    dn: Block,
    rc: Block,
    xc: Block,
}

impl Work {
    fn new(n: usize, nc: usize, m: usize) -> Work {
        Work {
            x: Block::zeros(n, m),
            res: Block::zeros(n, m),
            d: Block::zeros(n, m),
            dn: Block::zeros(n, m),
            rc: Block::zeros(nc, m),
            xc: Block::zeros(nc, m),
        }
    }
}

/// The whole hierarchy.
pub(crate) struct VCycle<'a> {
    pub(crate) levels: Vec<Level<'a>>,
    pub(crate) interpolations: Vec<Interpolation>,
    coarsest: Factor,
    pub(crate) coarsest_symbolic: Symbolic,
    /// The absolute shift δ added to the coarsest level before factoring.
    pub(crate) coarsest_shift: f64,
    pub(crate) degree: usize,
    pub(crate) alpha: f64,
    work: RefCell<Vec<Option<Work>>>,
}

impl<'a> VCycle<'a> {
    /// `levels[0]` is the finest; `interpolations[l]` maps level l+1 to level l; the last
    /// level is factored with the shift `shift` · mean(diag).
    pub(crate) fn new(
        levels: Vec<Level<'a>>,
        interpolations: Vec<Interpolation>,
        coarsest_points: &[[f64; 3]],
        shift: f64,
        degree: usize,
        alpha: f64,
    ) -> Result<VCycle<'a>, Error> {
        let last = levels.last().expect("at least one level");
        let mut lower = last.b.to_lower();
        let delta = shift * mean_diagonal(&lower);
        for k in diagonal_positions(&lower) {
            lower.val_mut()[k] += delta;
        }
        let symbolic = Symbolic::analyze_with(&lower, FillOrdering::Best(coarsest_points))?;
        let coarsest = Factor::new(&symbolic, &lower, Par::Seq)?;
        let work = RefCell::new((0..levels.len()).map(|_| None).collect());
        Ok(VCycle {
            levels,
            interpolations,
            coarsest,
            coarsest_symbolic: symbolic,
            coarsest_shift: delta,
            degree: degree.max(1),
            alpha,
            work,
        })
    }

    /// The exact solve with the coarsest factor (constants projected out before and after).
    fn coarsest_into(&self, r: &Block, out: &mut Block) {
        let (n, m) = (r.n, r.m);
        let mut rhs = r.clone();
        rhs.deflate_constant();
        let mut mat = Mat::<f64>::from_fn(n, m, |i, c| rhs.data[i * m + c]);
        self.coarsest.solve_in_place(mat.as_mut());
        for (k, v) in out.data.iter_mut().enumerate() {
            *v = mat[(k / m, k % m)];
        }
        out.deflate_constant();
    }

    /// One V-cycle from level `l` applied to `r`, written to `out` (from the coarsest level,
    /// the exact solve).
    pub(crate) fn apply_into(&self, l: usize, r: &Block, out: &mut Block) {
        if l + 1 == self.levels.len() {
            self.coarsest_into(r, out);
            return;
        }
        let m = r.m;
        let mut work = {
            let mut all = self.work.borrow_mut();
            match all[l].take() {
                Some(w) if w.x.m == m => w,
                _ => Work::new(r.n, self.levels[l + 1].b.n(), m),
            }
        };
        let level = &self.levels[l];
        out.data.iter_mut().for_each(|v| *v = 0.0);
        self.chebyshev(level, r, out, true, &mut work);
        level.b.residual_into(r, out, &mut work.res);
        let p = &self.interpolations[l];
        multiply_into(&p.cols, &work.res, &mut work.rc);
        let Work { rc, xc, .. } = &mut work;
        self.apply_into(l + 1, rc, xc);
        multiply_add(&p.rows, &work.xc, out);
        self.chebyshev(level, r, out, false, &mut work);
        self.work.borrow_mut()[l] = Some(work);
    }

    /// Chebyshev iteration for B x = r with Jacobi scaling, `degree` steps from `x`
    /// (Saad, Iterative Methods for Sparse Linear Systems, Alg. 12.1), each step one fused
    /// pass over the rows: (B d)_i, then x_i += d_i, r_i −= (B d)_i and the next direction.
    fn chebyshev(&self, level: &Level, b: &Block, x: &mut Block, from_zero: bool, w: &mut Work) {
        let hi = level.lambda_max;
        let lo = level.lambda_max / self.alpha;
        let theta = 0.5 * (hi + lo);
        let delta = 0.5 * (hi - lo);
        let sigma = theta / delta;
        let mut rho = 1.0 / sigma;
        let m = b.m;
        if from_zero {
            w.res.data.copy_from_slice(&b.data);
        } else {
            level.b.residual_into(b, x, &mut w.res);
        }
        let inv = &level.inv_diag;
        w.d.data
            .par_chunks_mut(ROW_CHUNK * m)
            .zip(w.res.data.par_chunks(ROW_CHUNK * m))
            .zip(inv.par_chunks(ROW_CHUNK))
            .for_each(|((dc, rc), ic)| {
                for ((drow, rrow), &s) in dc.chunks_exact_mut(m).zip(rc.chunks_exact(m)).zip(ic) {
                    drow.iter_mut()
                        .zip(rrow)
                        .for_each(|(d, &r)| *d = r * s / theta);
                }
            });
        for _ in 1..self.degree {
            let rho_new = 1.0 / (2.0 * sigma - rho);
            let (c1, c2) = (rho_new * rho, 2.0 * rho_new / delta);
            chebyshev_step(&level.b, inv, &w.d, x, &mut w.res, &mut w.dn, c1, c2);
            std::mem::swap(&mut w.d, &mut w.dn);
            rho = rho_new;
        }
        x.axpy(1.0, &w.d);
    }
}

/// One fused Chebyshev pass: x += d, r −= B d, dn = c1 d + c2 D⁻¹ r (the updated r).
#[allow(clippy::too_many_arguments)]
fn chebyshev_step(
    a: &Csr,
    inv: &[f64],
    d: &Block,
    x: &mut Block,
    r: &mut Block,
    dn: &mut Block,
    c1: f64,
    c2: f64,
) {
    fn go<const M: usize>(
        a: &Csr,
        inv: &[f64],
        d: &[f64],
        x: &mut [f64],
        r: &mut [f64],
        dn: &mut [f64],
        c1: f64,
        c2: f64,
    ) {
        x.par_chunks_mut(ROW_CHUNK * M)
            .zip(r.par_chunks_mut(ROW_CHUNK * M))
            .zip(dn.par_chunks_mut(ROW_CHUNK * M))
            .enumerate()
            .for_each(|(chunk, ((xc, rc), dc))| {
                let start = chunk * ROW_CHUNK;
                for k in 0..xc.len() / M {
                    let i = start + k;
                    let ad = a.row_product::<M>(i, d);
                    let s = inv[i];
                    for c in 0..M {
                        let di = d[i * M + c];
                        xc[k * M + c] += di;
                        let ri = rc[k * M + c] - ad[c];
                        rc[k * M + c] = ri;
                        dc[k * M + c] = c1 * di + c2 * s * ri;
                    }
                }
            });
    }
    type Step = fn(&Csr, &[f64], &[f64], &mut [f64], &mut [f64], &mut [f64], f64, f64);
    let step: Step = match d.m {
        1 => go::<1>,
        2 => go::<2>,
        3 => go::<3>,
        4 => go::<4>,
        m => panic!("block of {m} columns: at most {MAX_BLOCK}"),
    };
    step(
        a,
        inv,
        &d.data,
        &mut x.data,
        &mut r.data,
        &mut dn.data,
        c1,
        c2,
    );
}

/// Y = A X for a rectangular sparse A in compressed rows.
pub(crate) fn multiply(a: &Sparse, x: &Block) -> Block {
    let mut y = Block::zeros(a.ptr.len() - 1, x.m);
    multiply_into(a, x, &mut y);
    y
}

/// y = A x, overwriting `y`.
pub(crate) fn multiply_into(a: &Sparse, x: &Block, y: &mut Block) {
    y.data.iter_mut().for_each(|v| *v = 0.0);
    multiply_add(a, x, y);
}

/// y += A x.
pub(crate) fn multiply_add(a: &Sparse, x: &Block, y: &mut Block) {
    let m = x.m;
    y.data
        .par_chunks_mut(ROW_CHUNK * m)
        .enumerate()
        .for_each(|(chunk, out)| {
            for (r, yr) in out.chunks_exact_mut(m).enumerate() {
                let (cols, vals) = a.row(chunk * ROW_CHUNK + r);
                for (&j, &v) in cols.iter().zip(vals) {
                    let xj = x.row(j as usize);
                    yr.iter_mut().zip(xj).for_each(|(y, &x)| *y += v * x);
                }
            }
        });
}
