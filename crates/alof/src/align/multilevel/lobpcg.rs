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
//! - The tail of the step sizes, s_k ρ / (1 − ρ) with ρ = s_k / s_(k−1), where s_k = ‖P‖ over
//!   the wanted columns is how far the subspace moved in step k. It does not trust T: on
//!   face.obj, T underestimated the error 40× and only this estimate caught it.
//!
//! It also stops, converged, when ‖R‖ reaches its rounding floor. It stops unconverged, with
//! [`Error::EigenNotConverged`], after `STALL` steps without a new best estimate, or after
//! `max_iterations`. The residual bound ‖R‖ / gap (Davis–Kahan) is not used: the error we
//! measured against the direct solve was 2.3e-6 at 1M vertices where that bound said 20.

use faer::{Mat, Side};
use rayon::prelude::*;

use crate::Error;
use crate::align::multilevel::csr::{Block, Csr, MAX_BLOCK, ROW_CHUNK};

/// Gram eigenvalues below this fraction of the largest are dropped by SVQB.
const DROP: f64 = 1e-13;

/// Steps without a new best residual after which the iteration stops.
const STALL: usize = 4;

/// What the iteration found.
pub(crate) struct Solution {
    /// Ritz vectors (n × block), ascending Ritz values.
    pub(crate) x: Block,
    pub(crate) theta: Vec<f64>,
    pub(crate) iterations: usize,
    /// ‖T R‖_F of the wanted block at the end: the estimated subspace angle.
    pub(crate) relative_residual: f64,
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

    fn gather(parts: &[&Block], i: usize, out: &mut [f64]) {
        let mut at = 0;
        for p in parts {
            out[at..at + p.m].copy_from_slice(p.row(i));
            at += p.m;
        }
    }

    /// G = SᵀS and G_B = SᵀBS in one pass over the rows (summed over chunks in order).
    fn grams(&self, mass: Option<&[f64]>) -> (Vec<f64>, Vec<f64>) {
        let k = self.k();
        let n = self.s[0].n;
        let chunks = n.div_ceil(ROW_CHUNK);
        let partial: Vec<(Vec<f64>, Vec<f64>)> = (0..chunks)
            .into_par_iter()
            .map(|c| {
                let mut g = vec![0.0; k * k];
                let mut gb = vec![0.0; k * k];
                let mut si = vec![0.0; k];
                let mut bsi = vec![0.0; k];
                for i in c * ROW_CHUNK..((c + 1) * ROW_CHUNK).min(n) {
                    Self::gather(&self.s, i, &mut si);
                    Self::gather(&self.bs, i, &mut bsi);
                    let mi = mass.map_or(1.0, |m| m[i]);
                    for a in 0..k {
                        let x = si[a];
                        let xm = x * mi;
                        let (ga, gba) = (&mut g[a * k..(a + 1) * k], &mut gb[a * k..(a + 1) * k]);
                        for b in 0..k {
                            ga[b] += xm * si[b];
                            gba[b] += x * bsi[b];
                        }
                    }
                }
                (g, gb)
            })
            .collect();
        let mut g = vec![0.0; k * k];
        let mut gb = vec![0.0; k * k];
        for (pg, pgb) in &partial {
            g.iter_mut().zip(pg).for_each(|(a, b)| *a += b);
            gb.iter_mut().zip(pgb).for_each(|(a, b)| *a += b);
        }
        (g, gb)
    }

    /// X' = S C, BX' = BS C, P' = S C', BP' = BS C' with C' = C with its first m rows
    /// zeroed (the part of the step that came from W and P), in one pass.
    fn combine(&self, c: &[f64], m: usize, out: [&mut Block; 4]) {
        let k = self.k();
        let [x, bx, p, bp] = out;
        x.data
            .par_chunks_mut(ROW_CHUNK * m)
            .zip(bx.data.par_chunks_mut(ROW_CHUNK * m))
            .zip(p.data.par_chunks_mut(ROW_CHUNK * m))
            .zip(bp.data.par_chunks_mut(ROW_CHUNK * m))
            .enumerate()
            .for_each(|(chunk, (((xc, bxc), pc), bpc))| {
                let mut si = vec![0.0; k];
                let mut bsi = vec![0.0; k];
                for r in 0..xc.len() / m {
                    let i = chunk * ROW_CHUNK + r;
                    Self::gather(&self.s, i, &mut si);
                    Self::gather(&self.bs, i, &mut bsi);
                    for j in 0..m {
                        let (mut a, mut b, mut pa, mut pb) = (0.0, 0.0, 0.0, 0.0);
                        for l in 0..k {
                            let cl = c[l * m + j];
                            a += si[l] * cl;
                            b += bsi[l] * cl;
                            if l >= m {
                                pa += si[l] * cl;
                                pb += bsi[l] * cl;
                            }
                        }
                        xc[r * m + j] = a;
                        bxc[r * m + j] = b;
                        pc[r * m + j] = pa;
                        bpc[r * m + j] = pb;
                    }
                }
            });
    }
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
    // over `wanted` unit columns that is about ε ‖B‖_∞ √wanted, taken generously (×64: the
    // plateau we measured at 30k vertices was 1.5× the bare estimate).
    let floor = 64.0 * f64::EPSILON * b.max_abs_row_sum() * (wanted as f64).sqrt();
    let mut estimate = f64::INFINITY;
    let mut best: Option<(f64, usize)> = None;
    let (mut step, mut previous_step): (Option<f64>, Option<f64>) = (None, None);
    for it in 0..=max_iterations {
        // R = BX − XΘ, and ‖R‖_F over the wanted columns.
        let norm2: f64 = r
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
                s
            })
            .sum();
        let norm = norm2.sqrt();
        if norm <= floor {
            return Ok(Solution {
                x,
                theta,
                iterations: it,
                relative_residual: estimate,
            });
        }
        precondition(&r, &mut w);
        w.deflate_constant_weighted(mass);
        // ‖T R‖ over the wanted columns estimates their distance to the invariant subspace.
        estimate = w
            .data
            .par_chunks(ROW_CHUNK * m)
            .map(|wc| {
                wc.chunks_exact(m)
                    .map(|row| row[..wanted].iter().map(|v| v * v).sum::<f64>())
                    .sum::<f64>()
            })
            .sum::<f64>()
            .sqrt();
        // Modes just above the wanted ones are damped by T only by their relative gap
        // (T R ≈ (1 − θ/λ) e for T ≈ B⁻¹), so the estimate is divided by it.
        let relgap = ((theta[wanted] - theta[wanted - 1])
            / theta[wanted].abs().max(f64::MIN_POSITIVE))
        .clamp(f64::MIN_POSITIVE, 1.0);
        estimate /= relgap;
        // A second estimate that does not trust T: with the subspace moving by s_k in step k
        // and contracting by ρ = s_k / s_(k−1), what is left to move is s_k ρ / (1 − ρ).
        let tail = match (step, previous_step) {
            (Some(s), Some(p)) if p > 0.0 => {
                let rho = (s / p).min(0.99);
                s * rho / (1.0 - rho)
            }
            _ => f64::INFINITY,
        };
        estimate = estimate.max(tail);
        if estimate <= tolerance {
            return Ok(Solution {
                x,
                theta,
                iterations: it,
                relative_residual: estimate,
            });
        }
        // Past the point where rounding dominates, LOBPCG's search space degenerates and the
        // estimate grows again: stop (unconverged) when it has not improved for `STALL` steps.
        if best.is_none_or(|(e, _)| estimate < e) {
            best = Some((estimate, it));
        } else if it - best.expect("set").1 >= STALL {
            break;
        }
        if it == max_iterations {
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
        step = Some(
            p2.data
                .par_chunks(ROW_CHUNK * m)
                .map(|pc| {
                    pc.chunks_exact(m)
                        .map(|row| row[..wanted].iter().map(|v| v * v).sum::<f64>())
                        .sum::<f64>()
                })
                .sum::<f64>()
                .sqrt(),
        );
        theta = t;
        std::mem::swap(&mut x, &mut x2);
        std::mem::swap(&mut bx, &mut bx2);
        std::mem::swap(&mut p, &mut p2);
        std::mem::swap(&mut bp, &mut bp2);
        have_p = true;
    }
    Err(Error::EigenNotConverged {
        iterations: max_iterations,
        residuals: vec![estimate],
        tolerance,
    })
}
