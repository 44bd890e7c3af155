//! Untangling a folded map in place: Garanzha, Kaporin, Kudryavtseva, Protais, Ray, Sokolov,
//! "Foldover-free maps in 50 lines of code" (ACM TOG 40(4), 2021), with the boundary free.
//!
//! Per triangle t with Jacobian J (UV per surface length, [`Frames`]) and D = det J, the
//! energy regularises 1/D by χ(D, ε) = (D + √(ε² + D²)) / 2, which is positive for every D and
//! tends to max(D, 0) as ε → 0:
//!
//!   F_ε(uv) = Σ_t A_t [ (1 − θ) ‖J‖²_F / χ(D, ε) + θ (D² + 1) / χ(D, ε) ]
//!
//! (A_t the 3D area; the first term is the shape energy, 2 for a similarity with D > 0, the
//! second keeps the area near the surface's, which fixes the scale of a free boundary).
//! Unlike a barrier, F_ε is finite on folded maps, so a quasi-Newton method (L-BFGS here) can
//! start from them. ε follows the paper's schedule: after each minimisation, with
//! σ = max(1 − E_k / E_{k−1}, 0.1) and μ = (1 − σ) χ(D_min, ε), ε ← 2 √(μ (μ − D_min)) while
//! D_min < μ; as the folds unfold ε falls and the minimiser of F_ε has all D > 0.
//!
//! The result is only a fold-free *start*: the symmetric Dirichlet refinement
//! ([`super::slim`]) takes it from there.

use rayon::prelude::*;

use super::energy::Frames;
use crate::geom::dot;

/// Untangling options, every field with its default.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct UntangleOptions {
    /// Weight θ of the area term (default 0.5).
    pub theta: f64,
    /// Outer iterations (ε updates), default 50.
    pub max_outer: usize,
    /// L-BFGS iterations per outer iteration (default 100). With the default 50 outer
    /// iterations this caps the work at 5,000 L-BFGS iterations (and [`Self::max_work`]
    /// may cap it lower).
    pub max_inner: usize,
    /// L-BFGS memory (default 10).
    pub memory: usize,
    /// Work budget in triangle × L-BFGS iterations (default 2e7, at least 200 iterations),
    /// set for the charts that reach the untangler (where the Tutte start failed): the folds
    /// that go, go early, so the cost is bounded by the chart's size, not by iterations alone
    /// (measurements: docs/method.md, "The fold-free refinement").
    pub max_work: f64,
}

impl Default for UntangleOptions {
    fn default() -> Self {
        UntangleOptions {
            theta: 0.5,
            max_outer: 50,
            max_inner: 100,
            memory: 10,
            max_work: 2e7,
        }
    }
}

/// Outer iteration after which the untangling gives up if it has not made progress.
const STALL_CHECK_AFTER: usize = 10;

/// "No progress": more than this fraction of the start's inverted triangles are left.
const STALL_FRACTION: f64 = 0.9;

/// What the untangling did.
#[derive(Clone, Debug, PartialEq)]
pub struct UntangleOutcome {
    /// Outer iterations (ε updates) run.
    pub outer: usize,
    /// L-BFGS iterations in all.
    pub inner: usize,
    /// Triangles with D ≤ 0 at the end (0 on success).
    pub inverted: usize,
    /// Smallest det J at the end.
    pub min_det: f64,
}

/// χ(D, ε) = (D + √(ε² + D²)) / 2 and its derivative in D, dχ/dD = χ / √(ε² + D²).
#[inline]
fn chi(d: f64, eps: f64) -> (f64, f64) {
    let r = (eps * eps + d * d).sqrt();
    // For D < 0, (D + r)/2 = ε² / (2 (r − D)): no cancellation for D ≪ 0.
    let chi = if d >= 0.0 {
        0.5 * (d + r)
    } else {
        0.5 * eps * eps / (r - d)
    };
    (chi, chi / r)
}

struct Problem<'a> {
    frames: &'a Frames,
    triangles: &'a [[u32; 3]],
    theta: f64,
}

impl Problem<'_> {
    fn jacobian(&self, t: usize, x: &[f64]) -> [[f64; 2]; 2] {
        let q = self.triangles[t].map(|v| [x[2 * v as usize], x[2 * v as usize + 1]]);
        self.frames.jacobian(t, q)
    }

    /// F_ε(x) and, when `grad` is given, its gradient (x = [u0, v0, u1, v1, ...]).
    fn eval(&self, x: &[f64], eps: f64, grad: Option<&mut [f64]>) -> f64 {
        let theta = self.theta;
        let want_grad = grad.is_some();
        let per = |t: usize| -> (f64, [[f64; 2]; 3]) {
            let a = self.frames.area[t];
            if a == 0.0 {
                return (0.0, [[0.0; 2]; 3]);
            }
            let j = self.jacobian(t, x);
            let d = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            let frob =
                j[0][0] * j[0][0] + j[0][1] * j[0][1] + j[1][0] * j[1][0] + j[1][1] * j[1][1];
            let (c, dc) = chi(d, eps);
            let e = a * ((1.0 - theta) * frob / c + theta * (d * d + 1.0) / c);
            if !want_grad {
                return (e, [[0.0; 2]; 3]);
            }
            // dE/dJ = A [ (1−θ)(2J/χ − ‖J‖² χ'/χ² dD/dJ) + θ (2D/χ − (D²+1) χ'/χ²) dD/dJ ].
            let k_d = (1.0 - theta) * (-frob * dc / (c * c))
                + theta * (2.0 * d / c - (d * d + 1.0) * dc / (c * c));
            let k_j = (1.0 - theta) * 2.0 / c;
            let cof = [[j[1][1], -j[1][0]], [-j[0][1], j[0][0]]];
            let mut de = [[0.0; 2]; 2];
            for r in 0..2 {
                for s in 0..2 {
                    de[r][s] = a * (k_j * j[r][s] + k_d * cof[r][s]);
                }
            }
            // J[r][s] = Σ_i q_i[r] g_i[s]  ⇒  ∂E/∂q_i[r] = Σ_s dE/dJ[r][s] g_i[s].
            let g = &self.frames.grad[t];
            let corner = std::array::from_fn(|i| {
                [
                    de[0][0] * g[i][0] + de[0][1] * g[i][1],
                    de[1][0] * g[i][0] + de[1][1] * g[i][1],
                ]
            });
            (e, corner)
        };
        match grad {
            None => (0..self.triangles.len())
                .into_par_iter()
                .map(|t| per(t).0)
                .sum(),
            Some(grad) => {
                // Per-triangle corner gradients in parallel, then one sequential scatter (3 adds
                // per triangle: cheaper than a parallel reduction of 2N-vectors).
                let per_triangle: Vec<(f64, [[f64; 2]; 3])> =
                    (0..self.triangles.len()).into_par_iter().map(per).collect();
                grad.iter_mut().for_each(|g| *g = 0.0);
                let mut e = 0.0;
                for (t, (et, ct)) in self.triangles.iter().zip(&per_triangle) {
                    e += et;
                    for (i, &v) in t.iter().enumerate() {
                        grad[2 * v as usize] += ct[i][0];
                        grad[2 * v as usize + 1] += ct[i][1];
                    }
                }
                e
            }
        }
    }

    /// Smallest det J and the number of triangles with det J ≤ 0 (zero-area 3D triangles
    /// skipped).
    fn min_det(&self, x: &[f64]) -> (f64, usize) {
        (0..self.triangles.len())
            .into_par_iter()
            .filter(|&t| self.frames.area[t] > 0.0)
            .map(|t| {
                let j = self.jacobian(t, x);
                let d = j[0][0] * j[1][1] - j[0][1] * j[1][0];
                // NaN counts as inverted and wins the minimum: a NaN map is never a success.
                (d, usize::from(d.is_nan() || d <= 0.0))
            })
            .reduce(
                || (f64::INFINITY, 0),
                |a, b| {
                    let d = if a.0.is_nan() || b.0.is_nan() {
                        f64::NAN
                    } else {
                        a.0.min(b.0)
                    };
                    (d, a.1 + b.1)
                },
            )
    }
}

/// L-BFGS on F_ε from `x` (in place), at most `max_iter` iterations; returns (F, iterations).
fn lbfgs(p: &Problem<'_>, x: &mut [f64], eps: f64, max_iter: usize, memory: usize) -> (f64, usize) {
    let m = x.len();
    let mut g = vec![0.0; m];
    let mut f = p.eval(x, eps, Some(&mut g));
    let mut s_hist: Vec<Vec<f64>> = Vec::new();
    let mut y_hist: Vec<Vec<f64>> = Vec::new();
    let mut x_new = vec![0.0; m];
    let mut g_new = vec![0.0; m];
    let mut iterations = 0;
    for _ in 0..max_iter {
        // Two-loop recursion: d = −H g.
        let mut d: Vec<f64> = g.iter().map(|v| -v).collect();
        let k = s_hist.len();
        let mut alpha = vec![0.0; k];
        for i in (0..k).rev() {
            let rho = 1.0 / dot(&y_hist[i], &s_hist[i]);
            alpha[i] = rho * dot(&s_hist[i], &d);
            d.iter_mut()
                .zip(&y_hist[i])
                .for_each(|(a, b)| *a -= alpha[i] * b);
        }
        let gamma = if k > 0 {
            dot(&s_hist[k - 1], &y_hist[k - 1]) / dot(&y_hist[k - 1], &y_hist[k - 1])
        } else {
            1.0 / dot(&g, &g).sqrt().max(1e-300)
        };
        d.iter_mut().for_each(|v| *v *= gamma);
        for i in 0..k {
            let rho = 1.0 / dot(&y_hist[i], &s_hist[i]);
            let beta = rho * dot(&y_hist[i], &d);
            d.iter_mut()
                .zip(&s_hist[i])
                .for_each(|(a, b)| *a += (alpha[i] - beta) * b);
        }
        let mut slope = dot(&g, &d);
        if slope.is_nan() || slope >= 0.0 {
            // Not a descent direction: restart from steepest descent.
            s_hist.clear();
            y_hist.clear();
            let scale = 1.0 / dot(&g, &g).sqrt().max(1e-300);
            d = g.iter().map(|v| -v * scale).collect();
            slope = dot(&g, &d);
            if slope.is_nan() || slope >= 0.0 {
                break;
            }
        }
        // Backtracking line search (Armijo).
        let mut step = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            x_new
                .iter_mut()
                .zip(x.iter().zip(&d))
                .for_each(|(xn, (xv, dv))| *xn = xv + step * dv);
            let f_new = p.eval(&x_new, eps, Some(&mut g_new));
            if f_new.is_finite() && f_new <= f + 1e-4 * step * slope {
                let s: Vec<f64> = x_new.iter().zip(x.iter()).map(|(a, b)| a - b).collect();
                let y: Vec<f64> = g_new.iter().zip(&g).map(|(a, b)| a - b).collect();
                if dot(&s, &y) > 1e-12 * dot(&y, &y).sqrt() * dot(&s, &s).sqrt() {
                    if s_hist.len() == memory {
                        s_hist.remove(0);
                        y_hist.remove(0);
                    }
                    s_hist.push(s);
                    y_hist.push(y);
                }
                let decrease = f - f_new;
                x.copy_from_slice(&x_new);
                g.copy_from_slice(&g_new);
                f = f_new;
                accepted = true;
                iterations += 1;
                if decrease <= 1e-9 * f.abs() {
                    return (f, iterations);
                }
                break;
            }
            step *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    (f, iterations)
}

/// Untangles `uv` (one point per vertex, surface units, as the aspect correction leaves it) in
/// place. Success is `outcome.inverted == 0`; the map is changed either way (the caller keeps a
/// copy if it wants the original back).
pub fn untangle(
    frames: &Frames,
    triangles: &[[u32; 3]],
    uv: &mut [[f64; 2]],
    options: &UntangleOptions,
) -> UntangleOutcome {
    let p = Problem {
        frames,
        triangles,
        theta: options.theta,
    };
    let mut x: Vec<f64> = uv.iter().flat_map(|q| [q[0], q[1]]).collect();
    let (mut d_min, mut inverted) = p.min_det(&x);
    let inverted_start = inverted;
    let mut eps = (1e-12 + 0.04 * d_min.min(0.0).powi(2)).sqrt();
    let mut e_prev = p.eval(&x, eps, None);
    let mut outer = 0;
    let mut inner = 0;
    let budget = ((options.max_work / triangles.len().max(1) as f64) as usize).max(200);
    while outer < options.max_outer && inner < budget {
        outer += 1;
        let max_inner = options.max_inner.min(budget - inner);
        let (e, it) = lbfgs(&p, &mut x, eps, max_inner, options.memory);
        inner += it;
        (d_min, inverted) = p.min_det(&x);
        if inverted == 0 {
            break;
        }
        if outer >= STALL_CHECK_AFTER && inverted as f64 > STALL_FRACTION * inverted_start as f64 {
            // Stalled: a chart that untangles sheds most of its folds in fewer steps than this
            // (measurements: docs/method.md, "The fold-free refinement").
            break;
        }
        let sigma = (1.0 - e / e_prev).max(0.1);
        let mu = (1.0 - sigma) * chi(d_min, eps).0;
        eps = if d_min < mu {
            2.0 * (mu * (mu - d_min)).sqrt()
        } else {
            1e-10
        };
        e_prev = p.eval(&x, eps, None);
    }
    for (q, c) in uv.iter_mut().zip(x.chunks_exact(2)) {
        *q = [c[0], c[1]];
    }
    UntangleOutcome {
        outer,
        inner,
        inverted,
        min_det: d_min,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::grid;

    fn numeric_gradient(p: &Problem<'_>, x: &[f64], eps: f64) -> Vec<f64> {
        let h = 1e-7;
        (0..x.len())
            .map(|i| {
                let mut a = x.to_vec();
                let mut b = x.to_vec();
                a[i] += h;
                b[i] -= h;
                (p.eval(&a, eps, None) - p.eval(&b, eps, None)) / (2.0 * h)
            })
            .collect()
    }

    #[test]
    fn gradient_matches_finite_differences_on_folded_and_unfolded_maps() {
        let mesh = grid(3, 3, 1.0, 1.0);
        let frames = Frames::new(&mesh.positions, &mesh.triangles);
        let p = Problem {
            frames: &frames,
            triangles: &mesh.triangles,
            theta: 0.5,
        };
        let mut x: Vec<f64> = mesh
            .positions
            .iter()
            .enumerate()
            .flat_map(|(i, q)| {
                [
                    q[0] * 1.3 + 0.01 * i as f64,
                    q[1] * 0.8 - 0.02 * (i % 3) as f64,
                ]
            })
            .collect();
        // Fold the middle vertex over its neighbours.
        x[2 * 5] += 0.9;
        for eps in [1.0, 0.1, 0.01] {
            let mut g = vec![0.0; x.len()];
            p.eval(&x, eps, Some(&mut g));
            let num = numeric_gradient(&p, &x, eps);
            for (a, b) in g.iter().zip(&num) {
                assert!(
                    (a - b).abs() <= 1e-5 * (1.0 + b.abs()),
                    "{a} vs {b} (ε {eps})"
                );
            }
        }
    }

    #[test]
    fn a_nan_map_is_never_untangled() {
        let mesh = grid(4, 4, 1.0, 1.0);
        let frames = Frames::new(&mesh.positions, &mesh.triangles);
        let mut uv: Vec<[f64; 2]> = mesh.positions.iter().map(|q| [q[0], q[1]]).collect();
        uv[7] = [f64::NAN, 0.5];
        let out = untangle(
            &frames,
            &mesh.triangles,
            &mut uv,
            &UntangleOptions::default(),
        );
        assert!(out.inverted > 0, "{out:?}");
        assert!(out.min_det.is_nan(), "{out:?}");
    }

    #[test]
    fn unfolds_a_grid_with_folded_vertices() {
        let mesh = grid(12, 12, 1.0, 1.0);
        let frames = Frames::new(&mesh.positions, &mesh.triangles);
        let mut uv: Vec<[f64; 2]> = mesh.positions.iter().map(|q| [q[0], q[1]]).collect();
        // Throw three interior vertices across their 1-rings.
        for (v, shift) in [
            (40usize, [0.25, 0.1]),
            (80, [-0.2, 0.22]),
            (100, [0.3, -0.3]),
        ] {
            uv[v][0] += shift[0];
            uv[v][1] += shift[1];
        }
        let p = Problem {
            frames: &frames,
            triangles: &mesh.triangles,
            theta: 0.5,
        };
        let x: Vec<f64> = uv.iter().flat_map(|q| [q[0], q[1]]).collect();
        assert!(p.min_det(&x).1 > 0, "the start must be folded");
        let out = untangle(
            &frames,
            &mesh.triangles,
            &mut uv,
            &UntangleOptions::default(),
        );
        assert_eq!(out.inverted, 0, "{out:?}");
        assert!(out.min_det > 0.0);
        assert!(uv.iter().all(|q| q[0].is_finite() && q[1].is_finite()));
    }
}
