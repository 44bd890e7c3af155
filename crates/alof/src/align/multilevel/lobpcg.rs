//! Locally optimal block preconditioned conjugate gradients (Knyazev 2001) for the smallest
//! eigenpairs of B on 𝟏⊥.
//!
//! Every step does Rayleigh–Ritz on S = [X, W, P]: X the current Ritz vectors, W = T R the
//! preconditioned residuals R = B X − X Θ, P the previous step's search directions. S is
//! orthonormalised by SVQB (Stathopoulos–Wu 2002: scale the columns, eigendecompose the Gram
//! matrix, drop the directions whose Gram eigenvalue is below `DROP` of the largest), so the
//! Rayleigh–Ritz problem is a standard symmetric one. B S is carried along (B X and B P are
//! combinations of earlier products), so each step costs one block product with B plus one
//! application of T. Every block is kept orthogonal to 𝟏.
//!
//! With a diagonal mass M (the coarse levels' lumped mass), the problem is B x = λ M x: the
//! Gram matrix SᵀMS, the projections, the orthogonality to 𝟏 and R = B X − M X Θ use M.
//!
//! Stopping. A block has `wanted` pairs and at least one guard vector. The iteration stops
//! when the larger of two estimates of the wanted subspace's angle to the invariant one is at
//! most `tolerance`:
//! - ‖T R‖_F over the wanted columns, divided by the relative gap (θ_guard − θ_wanted) /
//!   θ_guard. For T ≈ B⁻¹, T R ≈ (1 − θ/λ) e for an error e along an eigenvector of λ, so this
//!   measures e, up to how well the V-cycle approximates B⁻¹.
//! - The tail of the step sizes, s_k ρ / (1 − ρ) with ρ = s_k / s_(k−1) (infinite while
//!   ρ ≥ 0.99), where s_k = ‖P‖ over the wanted columns is the size of step k's new directions
//!   (the part of the new X that came from W and the old P; a rotation within X is not
//!   counted). It does not trust T, which can underestimate the error on a strongly curved
//!   chart (docs/method.md, "The eigen solver").
//!
//! On the coarse levels (a mass M ≠ I) both are Euclidean norms of M-normalised vectors,
//! smaller than an angle by about √M; `coarse_tolerance` is therefore only nominal there.
//!
//! When ‖R‖ reaches its rounding floor it cannot shrink further (and the step sizes are
//! rounding): the iteration stops, converged if the Davis–Kahan bound
//! ‖R‖ / (θ_guard − θ_wanted) or the T estimate meets the tolerance (a flat mesh, whose plane
//! coordinates P reproduces exactly, ends here by the first: its T R is rounding amplified). It stops unconverged, with
//! [`Error::EigenNotConverged`] (whose `residuals` then holds the two estimates), at the
//! floor otherwise, after `STALL` steps without a new best T estimate, or after
//! `max_iterations`. Away from the floor the Davis–Kahan bound is not used: it overestimates
//! the error by orders of magnitude there (docs/method.md, "The eigen solver").

use faer::{Mat, Side};
use rayon::prelude::*;

use crate::Error;
use crate::align::multilevel::csr::{Block, MAX_BLOCK, ROW_CHUNK, ordered_sum};
use crate::align::sparse::Csr;

/// Gram eigenvalues below this fraction of the largest are dropped by SVQB.
const DROP: f64 = 1e-13;

/// Steps without a new best estimate after which the iteration stops.
const STALL: usize = 4;

/// What the iteration found.
pub(crate) struct Solution {
    /// Ritz vectors (n × block), ascending Ritz values.
    pub(crate) x: Block,
    pub(crate) theta: Vec<f64>,
    pub(crate) iterations: usize,
    /// The larger of the two subspace-angle estimates at the end (module docs).
    pub(crate) subspace_estimate: f64,
}

fn symmetric_eigen(h: &[f64], k: usize) -> Result<(Vec<f64>, Vec<f64>), Error> {
    let mat = Mat::<f64>::from_fn(k, k, |i, j| 0.5 * (h[i * k + j] + h[j * k + i]));
    let evd = mat
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| Error::Numerical(format!("Rayleigh–Ritz eigenproblem failed: {e:?}")))?;
    let s: Vec<f64> = evd.S().column_vector().iter().copied().collect();
    let u = evd.U();
    let vecs: Vec<f64> = (0..k * k).map(|ij| u[(ij / k, ij % k)]).collect();
    Ok((s, vecs))
}

/// SVQB: Q (k × r, row-major) with (S Q)ᵀ (S Q) = I, from the Gram matrix G = Sᵀ S.
fn svqb(g: &[f64], k: usize) -> Result<(Vec<f64>, usize), Error> {
    let d: Vec<f64> = (0..k)
        .map(|i| {
            let v = g[i * k + i];
            if v > 0.0 { 1.0 / v.sqrt() } else { 0.0 }
        })
        .collect();
    let scaled: Vec<f64> = (0..k * k).map(|ij| d[ij / k] * g[ij] * d[ij % k]).collect();
    let (s, v) = symmetric_eigen(&scaled, k)?;
    let top = s.iter().fold(0.0f64, |a, &b| a.max(b));
    let keep: Vec<usize> = (0..k).filter(|&j| s[j] > DROP * top).collect();
    let r = keep.len();
    let mut q = vec![0.0; k * r];
    for i in 0..k {
        for (c, &j) in keep.iter().enumerate() {
            q[i * r + c] = d[i] * v[i * k + j] / s[j].sqrt();
        }
    }
    Ok((q, r))
}

/// Small dense product A (p × q) · B (q × r), row-major.
fn mul(a: &[f64], b: &[f64], p: usize, q: usize, r: usize) -> Vec<f64> {
    let mut c = vec![0.0; p * r];
    for i in 0..p {
        for l in 0..q {
            let x = a[i * q + l];
            for j in 0..r {
                c[i * r + j] += x * b[l * r + j];
            }
        }
    }
    c
}

fn transpose(a: &[f64], p: usize, q: usize) -> Vec<f64> {
    (0..p * q).map(|ji| a[(ji % p) * q + ji / p]).collect()
}

/// Rayleigh–Ritz of B on span(S) from the Gram matrices G = SᵀS and G_B = SᵀBS (k × k): the
/// lowest `m` Ritz values and their coefficients C (k × m) in S's columns.
fn rayleigh_ritz(g: &[f64], gb: &[f64], k: usize, m: usize) -> Result<(Vec<f64>, Vec<f64>), Error> {
    let (q, r) = svqb(g, k)?;
    if r < m {
        return Err(Error::Numerical(format!(
            "the eigen iteration's search space collapsed to {r} directions (block {m})"
        )));
    }
    let h = mul(&mul(&transpose(&q, k, r), gb, r, k, k), &q, r, k, r);
    let (theta, y) = symmetric_eigen(&h, r)?;
    let y_low: Vec<f64> = (0..r * m).map(|ij| y[(ij / m) * r + ij % m]).collect();
    Ok((theta[..m].to_vec(), mul(&q, &y_low, k, r, m)))
}

/// The blocks S = [X, W, P] and B S, by reference: row i of S is the concatenation of the
/// parts' rows.
struct Space<'a> {
    s: Vec<&'a Block>,
    bs: Vec<&'a Block>,
}

impl Space<'_> {
    fn k(&self) -> usize {
        self.s.iter().map(|b| b.m).sum()
    }

    /// Row i of S (or B S) into a fixed-size array.
    #[inline]
    fn gather_k<const K: usize>(parts: &[&Block], i: usize) -> [f64; K] {
        let mut out = [0.0; K];
        let mut at = 0;
        for p in parts {
            out[at..at + p.m].copy_from_slice(p.row(i));
            at += p.m;
        }
        out
    }

    /// G = SᵀMS and G_B = SᵀBS in one pass over the rows (summed over chunks in order). Both
    /// are symmetric (G_B up to rounding, which Rayleigh–Ritz symmetrises away): only the upper
    /// triangles are accumulated, then mirrored.
    fn grams(&self, mass: Option<&[f64]>) -> (Vec<f64>, Vec<f64>) {
        match self.k() {
            3 => self.grams_k::<3>(mass),
            4 => self.grams_k::<4>(mass),
            6 => self.grams_k::<6>(mass),
            8 => self.grams_k::<8>(mass),
            9 => self.grams_k::<9>(mass),
            12 => self.grams_k::<12>(mass),
            k => panic!("search space of {k} columns"),
        }
    }

    fn grams_k<const K: usize>(&self, mass: Option<&[f64]>) -> (Vec<f64>, Vec<f64>) {
        let n = self.s[0].n;
        let chunks = n.div_ceil(ROW_CHUNK);
        type Pair<const K: usize> = ([[f64; K]; K], [[f64; K]; K]);
        let partial: Vec<Pair<K>> = (0..chunks)
            .into_par_iter()
            .map(|c| {
                let mut g = [[0.0; K]; K];
                let mut gb = [[0.0; K]; K];
                for i in c * ROW_CHUNK..((c + 1) * ROW_CHUNK).min(n) {
                    let si = Self::gather_k::<K>(&self.s, i);
                    let bsi = Self::gather_k::<K>(&self.bs, i);
                    let mi = mass.map_or(1.0, |m| m[i]);
                    for a in 0..K {
                        let x = si[a];
                        let xm = x * mi;
                        for b in a..K {
                            g[a][b] += xm * si[b];
                            gb[a][b] += x * bsi[b];
                        }
                    }
                }
                (g, gb)
            })
            .collect();
        let mut g = vec![0.0; K * K];
        let mut gb = vec![0.0; K * K];
        for (pg, pgb) in &partial {
            for a in 0..K {
                for b in a..K {
                    g[a * K + b] += pg[a][b];
                    gb[a * K + b] += pgb[a][b];
                }
            }
        }
        for a in 0..K {
            for b in 0..a {
                g[a * K + b] = g[b * K + a];
                gb[a * K + b] = gb[b * K + a];
            }
        }
        (g, gb)
    }

    /// X' = S C, BX' = BS C, P' = S C', BP' = BS C' with C' = C with its first m rows
    /// zeroed (the part of the step that came from W and P), in one pass.
    fn combine(&self, c: &[f64], m: usize, out: [&mut Block; 4]) {
        match (self.k(), m) {
            (3, 3) => self.combine_k::<3, 3>(c, out),
            (6, 3) => self.combine_k::<6, 3>(c, out),
            (9, 3) => self.combine_k::<9, 3>(c, out),
            (4, 4) => self.combine_k::<4, 4>(c, out),
            (8, 4) => self.combine_k::<8, 4>(c, out),
            (12, 4) => self.combine_k::<12, 4>(c, out),
            (k, m) => panic!("search space of {k} columns, block {m}"),
        }
    }

    fn combine_k<const K: usize, const M: usize>(&self, c: &[f64], out: [&mut Block; 4]) {
        let mut cf = [[0.0; M]; K];
        for (l, row) in cf.iter_mut().enumerate() {
            row.copy_from_slice(&c[l * M..(l + 1) * M]);
        }
        let [x, bx, p, bp] = out;
        x.data
            .par_chunks_mut(ROW_CHUNK * M)
            .zip(bx.data.par_chunks_mut(ROW_CHUNK * M))
            .zip(p.data.par_chunks_mut(ROW_CHUNK * M))
            .zip(bp.data.par_chunks_mut(ROW_CHUNK * M))
            .enumerate()
            .for_each(|(chunk, (((xc, bxc), pc), bpc))| {
                for r in 0..xc.len() / M {
                    let i = chunk * ROW_CHUNK + r;
                    let si = Self::gather_k::<K>(&self.s, i);
                    let bsi = Self::gather_k::<K>(&self.bs, i);
                    let (mut pa, mut pb) = ([0.0; M], [0.0; M]);
                    for l in M..K {
                        for j in 0..M {
                            pa[j] += si[l] * cf[l][j];
                            pb[j] += bsi[l] * cf[l][j];
                        }
                    }
                    let (mut a, mut b) = (pa, pb);
                    for l in 0..M {
                        for j in 0..M {
                            a[j] += si[l] * cf[l][j];
                            b[j] += bsi[l] * cf[l][j];
                        }
                    }
                    xc[r * M..(r + 1) * M].copy_from_slice(&a);
                    bxc[r * M..(r + 1) * M].copy_from_slice(&b);
                    pc[r * M..(r + 1) * M].copy_from_slice(&pa);
                    bpc[r * M..(r + 1) * M].copy_from_slice(&pb);
                }
            });
    }
}

/// ‖V‖_F over the first `wanted` columns, summed in chunk order (deterministic).
fn wanted_norm(v: &Block, wanted: usize) -> f64 {
    let m = v.m;
    let partial: Vec<Vec<f64>> = v
        .data
        .par_chunks(ROW_CHUNK * m)
        .map(|c| {
            vec![
                c.chunks_exact(m)
                    .map(|row| row[..wanted].iter().map(|x| x * x).sum::<f64>())
                    .sum::<f64>(),
            ]
        })
        .collect();
    ordered_sum(&partial, 1)[0].sqrt()
}

/// V ← V − X (Xᵀ V) (X orthonormal); `bv` = B V follows with B X. The explicit projection
/// keeps the search space well conditioned as the residuals shrink (Duersch–Shao–Yang–Gu
/// 2018), where the Gram matrix of [X, W, P] alone would lose the small directions to
/// rounding.
fn project_out(x: &Block, v: &mut Block, bv: Option<(&Block, &mut Block)>, mass: Option<&[f64]>) {
    let (m, k) = (x.m, v.m);
    let c = match mass {
        None => Block::gram(x, v),
        Some(w) => {
            let mut wv = v.clone();
            wv.data
                .par_chunks_mut(ROW_CHUNK * k)
                .zip(w.par_chunks(ROW_CHUNK))
                .for_each(|(c, wc)| {
                    for (row, &wi) in c.chunks_exact_mut(k).zip(wc) {
                        row.iter_mut().for_each(|v| *v *= wi);
                    }
                });
            Block::gram(x, &wv)
        }
    };
    let update = |out: &mut Block, from: &Block| {
        out.data
            .par_chunks_mut(ROW_CHUNK * k)
            .zip(from.data.par_chunks(ROW_CHUNK * m))
            .for_each(|(o, f)| {
                for (orow, frow) in o.chunks_exact_mut(k).zip(f.chunks_exact(m)) {
                    for (a, &fa) in frow.iter().enumerate() {
                        for (b, ob) in orow.iter_mut().enumerate() {
                            *ob -= fa * c[a * k + b];
                        }
                    }
                }
            });
    };
    update(v, x);
    if let Some((bx, bv)) = bv {
        update(bv, bx);
    }
}

/// Runs LOBPCG from `x0` (n × m, `wanted` < m ≤ [`MAX_BLOCK`]) with the preconditioner
/// `precondition(r, w)`, which writes T r into `w`.
pub(crate) fn lobpcg(
    b: &Csr,
    mass: Option<&[f64]>,
    x0: Block,
    wanted: usize,
    tolerance: f64,
    max_iterations: usize,
    mut precondition: impl FnMut(&Block, &mut Block),
) -> Result<Solution, Error> {
    let (n, m) = (x0.n, x0.m);
    assert!(
        m > wanted && m <= MAX_BLOCK,
        "LOBPCG block {m}, wanted {wanted}"
    );
    let mut x = x0;
    x.deflate_constant_weighted(mass);
    let mut bx = b.apply(&x);
    let mut p = Block::zeros(n, m);
    let mut bp = Block::zeros(n, m);
    let mut x2 = Block::zeros(n, m);
    let mut bx2 = Block::zeros(n, m);
    let mut p2 = Block::zeros(n, m);
    let mut bp2 = Block::zeros(n, m);
    let mut w = Block::zeros(n, m);
    let mut bw = Block::zeros(n, m);
    let mut r = Block::zeros(n, m);
    let mut theta = {
        let space = Space {
            s: vec![&x],
            bs: vec![&bx],
        };
        let (g, gb) = space.grams(mass);
        let (t, c) = rayleigh_ritz(&g, &gb, m, m)?;
        space.combine(&c, m, [&mut x2, &mut bx2, &mut p2, &mut bp2]);
        std::mem::swap(&mut x, &mut x2);
        std::mem::swap(&mut bx, &mut bx2);
        t
    };
    let mut have_p = false;
    // Rounding floor of ‖R‖: every entry of B X carries an error of about ε Σ_j |b_ij| |x_j|;
    // over `wanted` unit columns that is about ε ‖B‖_∞ √wanted, taken generously (×64, well
    // above the plateau measured: docs/method.md, "The eigen solver").
    let floor = 64.0 * f64::EPSILON * b.max_abs_row_sum() * (wanted as f64).sqrt();
    let mut estimate = f64::INFINITY;
    let mut best: Option<(f64, usize)> = None;
    let mut t_estimate = f64::INFINITY;
    let mut stalled_at = max_iterations;
    let (mut step, mut previous_step): (Option<f64>, Option<f64>) = (None, None);
    for it in 0..=max_iterations {
        // R = BX − XΘ, and ‖R‖_F over the wanted columns.
        let norm2 = r
            .data
            .par_chunks_mut(ROW_CHUNK * m)
            .zip(bx.data.par_chunks(ROW_CHUNK * m))
            .zip(x.data.par_chunks(ROW_CHUNK * m))
            .enumerate()
            .map(|(chunk, ((rc, bc), xc))| {
                let mut s = 0.0;
                for (row, ((rr, br), xr)) in rc
                    .chunks_exact_mut(m)
                    .zip(bc.chunks_exact(m))
                    .zip(xc.chunks_exact(m))
                    .enumerate()
                {
                    let mi = mass.map_or(1.0, |w| w[chunk * ROW_CHUNK + row]);
                    for c in 0..m {
                        rr[c] = br[c] - theta[c] * mi * xr[c];
                        if c < wanted {
                            s += rr[c] * rr[c];
                        }
                    }
                }
                vec![s]
            })
            .collect::<Vec<_>>();
        let norm = ordered_sum(&norm2, 1)[0].sqrt();
        precondition(&r, &mut w);
        w.deflate_constant_weighted(mass);
        // ‖T R‖ over the wanted columns estimates their distance to the invariant subspace.
        estimate = wanted_norm(&w, wanted);
        // Modes just above the wanted ones are damped by T only by their relative gap
        // (T R ≈ (1 − θ/λ) e for T ≈ B⁻¹), so the estimate is divided by it.
        let relgap = ((theta[wanted] - theta[wanted - 1])
            / theta[wanted].abs().max(f64::MIN_POSITIVE))
        .clamp(f64::MIN_POSITIVE, 1.0);
        estimate /= relgap;
        // A second estimate that does not trust T: with the subspace moving by s_k in step k
        // and contracting by ρ = s_k / s_(k−1), what is left to move is s_k ρ / (1 − ρ).
        let tail = match (step, previous_step) {
            // ρ near 1: too slow to tell what is left.
            (Some(s), Some(p)) if p > 0.0 && s < 0.99 * p => {
                let rho = s / p;
                s * rho / (1.0 - rho)
            }
            _ => f64::INFINITY,
        };
        // At the rounding floor ‖R‖ cannot shrink further, and the step sizes are rounding:
        // converged if the Davis–Kahan bound ‖R‖ / gap meets the tolerance (a flat mesh,
        // whose coordinates P reproduces exactly, where T R is rounding amplified) or the T
        // estimate does, else stuck.
        let gap = theta[wanted] - theta[wanted - 1];
        if norm <= floor {
            if (gap > 0.0 && norm <= tolerance * gap) || estimate <= tolerance {
                return Ok(Solution {
                    x,
                    theta,
                    iterations: it,
                    subspace_estimate: estimate,
                });
            }
            stalled_at = it;
            break;
        }
        t_estimate = estimate;
        estimate = estimate.max(tail);
        if estimate <= tolerance {
            return Ok(Solution {
                x,
                theta,
                iterations: it,
                subspace_estimate: estimate,
            });
        }
        // Past the point where rounding dominates, LOBPCG's search space degenerates and the
        // estimate grows again: stop (unconverged) when it has not improved for `STALL` steps.
        // (On the T estimate: the tail is infinite while ρ ≥ 0.99, which step sizes that
        // fluctuate reach now and then.)
        if best.is_none_or(|(e, _)| t_estimate < e) {
            best = Some((t_estimate, it));
        } else if it - best.expect("set").1 >= STALL {
            stalled_at = it;
            break;
        }
        if it == max_iterations {
            stalled_at = it;
            break;
        }
        project_out(&x, &mut w, None, mass);
        b.apply_into(&w, &mut bw);
        let space = if have_p {
            project_out(&x, &mut p, Some((&bx, &mut bp)), mass);
            Space {
                s: vec![&x, &w, &p],
                bs: vec![&bx, &bw, &bp],
            }
        } else {
            Space {
                s: vec![&x, &w],
                bs: vec![&bx, &bw],
            }
        };
        let (g, gb) = space.grams(mass);
        let (t, c) = rayleigh_ritz(&g, &gb, space.k(), m)?;
        space.combine(&c, m, [&mut x2, &mut bx2, &mut p2, &mut bp2]);
        previous_step = step;
        step = Some(wanted_norm(&p2, wanted));
        theta = t;
        std::mem::swap(&mut x, &mut x2);
        std::mem::swap(&mut bx, &mut bx2);
        std::mem::swap(&mut p, &mut p2);
        std::mem::swap(&mut bp, &mut bp2);
        have_p = true;
    }
    // `residuals` holds the subspace estimates (the last T-based one, and the last one
    // checked) here, not ‖Bv − λv‖.
    Err(Error::EigenNotConverged {
        iterations: stalled_at,
        residuals: vec![t_estimate, estimate],
        tolerance,
    })
}
