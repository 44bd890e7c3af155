//! Local/global minimisation of a distortion energy with a free boundary (SLIM, Rabinovich,
//! Poranne, Panozzo, Sorkine-Hornung 2017) and a line search that never inverts a triangle
//! (the injective step bound of Smith & Schaefer 2015).
//!
//! Iteration k, from a fold-free map x_k (all UV triangles counter-clockwise):
//! 1. local step: per triangle, the closest rotation R_f and SLIM weights W_f of its Jacobian
//!    ([`super::energy::local_step`]);
//! 2. global step: x* = argmin Σ_f A_f ‖W_f (J_f(x) − R_f)‖²_F + ε ‖x − x_k‖², a sparse SPD
//!    system over the 2N unknowns [u; v] (W_f couples u and v). Its pattern never changes, so
//!    the symbolic Cholesky analysis is done once and reused by every iteration; ε = 1e-9 ·
//!    mean diagonal removes the translation null space of the free boundary;
//! 3. line search along d = x* − x_k: t_max is the first t at which some triangle's signed
//!    area (a quadratic in t) reaches zero; start at min(1, 0.8 t_max) and halve until the
//!    energy decreases. Every accepted map is therefore fold-free and the energy decreases
//!    monotonically.
//!
//! A full step (t = 1) that lowers the energy is extended: t is doubled while the energy keeps
//! falling, up to `MAX_EXTENSION` and below 0.8 t_max. Near the optimum the projected Newton
//! model overestimates the curvature (its clamped modes) and SLIM's proxy does too, so their
//! steps fall short in a fixed direction; one energy evaluation per doubling costs a fraction
//! of a solve (measurements: docs/method.md, "The refinement's parameters").
//!
//! With `prevent_overlaps`, the free space around the chart is triangulated too (the scaffold
//! of [`super::scaffold`], switched on at the first step that would let the boundary cross
//! itself, re-rested at the current map before every step and rebuilt when it held a step
//! back): its triangles join the energy (with a small weight), the global step and the step
//! bound, so a step never lets a boundary vertex cross a boundary edge. From a globally
//! injective start (a Tutte map) every accepted map is then globally injective too, and the
//! boundary slides along a contact instead of stopping at it. The stop tests then measure
//! the chart's own energy (with the soft rows' penalty), without the scaffold's.
//!
//! Once a refreshed SLIM step lowers the energy by less than `newton_below` (relative), the
//! remaining iterations are projected Newton steps on the symmetric Dirichlet energy (not in
//! SLIM): the global step becomes (H + εI) d = −∇E, H = Σ_f A_f Gᵀ_f H_f G_f with H_f the
//! per-triangle Hessian with respect to J_f, its negative eigenvalues clamped to 0
//! ([`super::energy::newton_step`]), G_f the linear map x ↦ J_f. The matrix has the pattern of
//! the SLIM system, so the same symbolic analysis serves both; the line search is the same, so
//! fold-freeness and monotone decrease hold throughout. SLIM's proxy makes large progress from a
//! far start (a Tutte map) but crawls near the optimum, where the exact curvature gets further
//! per step (measurements: docs/method.md, "The refinement's parameters").
//!
//! The isotropic proxy ([`SlimOptions::isotropic`]): W_f replaced by w_f I with w_f² the mean of
//! SLIM's two w_i², the target moved to J − ∂e/∂J / (2 w_f²) so that the fixed point stays a
//! stationary point of E. u and v then share one N×N matrix instead of the coupled 2N×2N one,
//! whose 2×2 blocks cost about 8× the factorization flops. It is used from the paper's
//! near-isometric map, where the weights are nearly isotropic; from a far start (a Tutte map)
//! one scalar per triangle cannot express the anisotropy of the weights (measurements:
//! docs/method.md, "The fold-free refinement"), so there it only opens the minimisation
//! ([`SlimOptions::isotropic_until`]), until its steps slow down.
//!
//! Stops when the relative energy decrease of an iteration falls below `tolerance`, or (with
//! `excess_tolerance`) when it falls below that fraction of the energy's excess over an
//! isometry, or where a step with fresh weights and a fresh scaffold lowered only the
//! scaffold's energy (the chart pressed against itself), or after `max_iterations`. Optionally the weights and factor are refreshed only every
//! `refresh_every` iterations (a lagged Newton proxy; see [`SlimOptions::refresh_every`]).

use faer::Mat;
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use rayon::prelude::*;

use super::energy::{Energy, Frames, density_gradient, local_step, newton_step, total};
use crate::Error;
use crate::align::factor::{Factor, FillOrdering, Symbolic, parallelism};
use crate::align::sparse::diagonal_positions;
use crate::geom::quadratic_roots;
use crate::metrics::boundary_crossings;

/// Vertex count from which the isotropic global step's ordering is the nested dissection of
/// the UV layout alone, without AMD beside it: on large planar layouts it needed fewer flops
/// in half the analysis time (measurements: docs/method.md, "The factor's ordering").
const ND_ONLY_FROM: usize = 250_000;

/// Largest factor by which the line search extends a full step that lowered the energy (by
/// doubling t while the energy keeps falling, below the injective bound).
const MAX_EXTENSION: f64 = 16.0;

/// Options of [`minimize`].
#[derive(Clone, Debug, PartialEq)]
pub struct SlimOptions {
    /// Energy to minimise.
    pub energy: Energy,
    /// Maximum local/global iterations.
    pub max_iterations: usize,
    /// Stop when (E_k − E_{k+1}) / E_k falls below this (checked on refreshed steps only,
    /// unless `stop_lagged`).
    pub tolerance: f64,
    /// Recompute the weights W_f and refactor every this many iterations; in between, steps
    /// reuse the factor with fresh rotations (cheap: one solve). 1 = plain SLIM. It pays near
    /// the optimum (the paper's fold-free map), not from a far start (measurements in
    /// docs/method.md, "The refinement's parameters").
    pub refresh_every: usize,
    /// A lagged step (one solved with the factor of an earlier refresh) that gains less than
    /// `tolerance` or `excess_tolerance` ends the minimisation too; otherwise it only makes the
    /// next step refresh, and a refreshed step must confirm the stop. For starts where the
    /// weights W_f barely change, so that lagged steps gain as much as refreshed ones, and a
    /// refactorization costs many solves: the paper's fold-free map on a large chart (measured
    /// in docs/method.md, "The refinement's parameters").
    pub stop_lagged: bool,
    /// Switch to projected Newton steps (symmetric Dirichlet only) once a refreshed SLIM step
    /// lowers the energy by less than this fraction; 0 = never (plain SLIM). Newton iterations
    /// always refactor. Used from a Tutte start, where it saves SLIM's slow final iterations;
    /// not from the paper's fold-free map (docs/method.md, "The refinement's parameters").
    pub newton_below: f64,
    /// The global step with an isotropic proxy: W_f replaced by w_f I, w_f² = ½ ‖W_f‖²_F (the
    /// mean of SLIM's two w_i²), and the target moved to T_f = J_f − ∂e/∂J / (2 w_f²), so that
    /// the fixed point is still a stationary point of E. u and v then share one N×N matrix
    /// instead of the 2N×2N one, whose 2×2 blocks cost about 8× the factorization flops. Soft
    /// rows enter it isotropically too (`System::add_soft_isotropic`), exactly where
    /// [`soft_rows_isotropic`] holds; no Newton steps.
    pub isotropic: bool,
    /// From a far start (`isotropic` off, no soft rows, no cache): isotropic steps first, until
    /// a refreshed one lowers the energy by less than this fraction (or fails), then SLIM's
    /// coupled steps and, with `newton_below`, Newton's; 0 = off. The isotropic N×N factor
    /// costs about an eighth of the coupled one, and from a Tutte start its first steps gain
    /// as much; it alone can stall there, hence the switch (docs/method.md, "The
    /// refinement's parameters").
    pub isotropic_until: f64,
    /// Stop also when a refreshed step (any step, with `stop_lagged`) lowers the energy by less
    /// than this fraction of its
    /// excess over an isometry, E − E_iso (E_iso = [`Energy::isometric_density`] × area);
    /// 0 = off. The relative test of `tolerance` divides by E itself, which near an isometry
    /// is mostly the unreachable E_iso, so from a near-isometric start (the paper's fold-free
    /// map) it asks for steps far smaller than what can still be gained (docs/method.md, "The
    /// fold-free refinement").
    pub excess_tolerance: f64,
    /// Keep a globally injective start globally injective (no overlaps, no boundary
    /// self-intersection): the free space around the chart is triangulated
    /// ([`super::scaffold`]) and the scaffold's triangles join the energy and the step bound.
    pub prevent_overlaps: bool,
    /// The start is close to the minimum of the last call with the same cache
    /// ([`minimize_with_targets_cached`]: the same chart, other soft targets). Where the cache
    /// holds that call's SLIM factor (not a Newton one), the steps start from it, lagged as
    /// `refresh_every` makes them, refreshed every [`WARM_REFRESH`] steps (at least) for the
    /// whole minimisation: its weights are those of a nearby minimum. Otherwise an ordinary
    /// start.
    pub warm: bool,
    /// Return, unconverged ([`SlimOutcome::converged`] false), before the first pass that would
    /// end past this instant if it took as long as the last one; `None`: no time limit. At
    /// least one iteration is accepted.
    /// For a refined map within an interactive budget, continued by a later call from the map
    /// returned (the editor's release of a drag: docs/editor.md, "Latency").
    pub deadline: Option<std::time::Instant>,
    /// The start is the map the last call with the same cache returned, cut short by its
    /// deadline, for the same soft targets: where that minimisation had come to Newton steps
    /// (`newton_below`), it goes on with them instead of starting over with SLIM's.
    pub resume: bool,
}

/// Lagged steps of a warm start ([`SlimOptions::warm`]) between refreshes of the factor.
pub const WARM_REFRESH: usize = 4;

/// A chart's global-step system kept from one minimisation of the chart alone (no scaffold) to
/// the next ([`minimize_with_targets_cached`]): its pattern, symbolic analysis and factor are
/// built once; the next call refreshes the values. For refining one chart again and again with
/// other soft targets (the editor's refined map after each drag).
#[derive(Default)]
pub(crate) struct StepCache(std::sync::Mutex<Option<Global>>);

impl std::fmt::Debug for StepCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let held = self.0.lock().map(|g| g.is_some()).unwrap_or(false);
        f.debug_struct("StepCache").field("held", &held).finish()
    }
}

impl StepCache {
    /// The kept system, where it was built for `n` vertices, `n_triangles` triangles and the
    /// same kind of step; moved out (the cache is empty until [`StepCache::put`]).
    fn take(&self, n: usize, n_triangles: usize, isotropic: bool) -> Option<Global> {
        let mut held = self.0.lock().unwrap_or_else(|e| e.into_inner());
        let fits = held.as_ref().is_some_and(|g| {
            g.system.n == n
                && g.system.slots.len() == n_triangles * g.system.stride()
                && g.system.isotropic == isotropic
        });
        if fits { held.take() } else { None }
    }

    fn put(&self, global: Global) {
        *self.0.lock().unwrap_or_else(|e| e.into_inner()) = Some(global);
    }
}

/// A soft linear target of the refinement: the penalty w (a·x_v − d)² on the UV x_v of chart
/// vertex `vertex` (a pin is two rows, a = (1, 0) and (0, 1); a point on a line one row, a its
/// unit normal). Added to the energy, the global step (SLIM: w a aᵀ and w d a; Newton: its exact
/// gradient and Hessian) and the line search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SoftRow {
    /// Chart vertex.
    pub vertex: u32,
    /// Direction a.
    pub a: [f64; 2],
    /// Target value d of a·x (UV units).
    pub d: f64,
    /// Weight w (area units per UV unit²: the energy's units over the residual's).
    pub w: f64,
}

/// Whether every vertex's rows in `rows` sum to an isotropic penalty, Σ w a aᵀ = c I (pins and
/// segment vertices: a row along u and one along v of the same weight), so that the isotropic
/// step ([`SlimOptions::isotropic`]) carries them exactly. A point on a line (one row) is not.
pub fn soft_rows_isotropic(rows: &[SoftRow]) -> bool {
    by_vertex(rows, None).iter().all(|(_, e, _)| {
        let tol = 1e-12 * (e[0] + e[2]);
        e[1].abs() <= tol && (e[0] - e[2]).abs() <= tol
    })
}

/// The soft rows summed per vertex, in the order the vertices first appear: (vertex,
/// Σ w a aᵀ as [h00, h01, h11], and at `uv`, where given, g = Σ w (a·x − d) a, half the
/// penalty's gradient; else 0).
fn by_vertex(rows: &[SoftRow], uv: Option<&[[f64; 2]]>) -> Vec<(u32, [f64; 3], [f64; 2])> {
    let mut per_vertex: Vec<(u32, [f64; 3], [f64; 2])> = Vec::new();
    let mut at: std::collections::HashMap<u32, usize> = Default::default();
    for r in rows {
        let k = *at.entry(r.vertex).or_insert_with(|| {
            per_vertex.push((r.vertex, [0.0; 3], [0.0; 2]));
            per_vertex.len() - 1
        });
        let (_, h, g) = &mut per_vertex[k];
        h[0] += r.w * r.a[0] * r.a[0];
        h[1] += r.w * r.a[0] * r.a[1];
        h[2] += r.w * r.a[1] * r.a[1];
        if let Some(uv) = uv {
            let x = uv[r.vertex as usize];
            let res = r.w * (r.a[0] * x[0] + r.a[1] * x[1] - r.d);
            g[0] += res * r.a[0];
            g[1] += res * r.a[1];
        }
    }
    per_vertex
}

/// Σ w (a·x_v − d)² over `rows`.
pub fn penalty(rows: &[SoftRow], uv: &[[f64; 2]]) -> f64 {
    rows.iter()
        .map(|r| {
            let x = uv[r.vertex as usize];
            r.w * (r.a[0] * x[0] + r.a[1] * x[1] - r.d).powi(2)
        })
        .sum()
}

/// What [`minimize`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct SlimOutcome {
    /// Iterations carried out (accepted steps).
    pub iterations: usize,
    /// Energy per unit area after each iteration, starting with the initial map's.
    pub energy_history: Vec<f64>,
    /// Scaffolds built (with `prevent_overlaps`).
    pub scaffold_rebuilds: usize,
    /// Whether it stopped by its own test (the tolerances, no step that lowers the energy with
    /// fresh weights, or one that lowers only a fresh scaffold's energy); false where
    /// `max_iterations` or the deadline cut it short.
    pub converged: bool,
    /// Whether the deadline ([`SlimOptions::deadline`]) cut it short.
    pub deadline_reached: bool,
}

/// The global step's fixed pattern and, for every triangle, where its local matrix goes: the
/// 2N×2N system over [u; v] (6×6 per triangle), or with `isotropic` the N×N matrix that u and v
/// share (3×3 per triangle).
struct System {
    n: usize,
    isotropic: bool,
    matrix: SparseColMat<u32, f64>,
    /// Per triangle, value slot of local pair (p, q) (p, q over [u_a, u_b, u_c, v_a, v_b, v_c],
    /// at p·6 + q; isotropic: over [a, b, c], at p·3 + q), or u32::MAX where that pair lies in
    /// the upper triangle: [`System::stride`] slots per triangle, one after the other.
    slots: Vec<u32>,
    diagonal: Vec<usize>,
    /// W_f of the last refresh.
    weights: Vec<[[f64; 2]; 2]>,
    /// Proximal weight ε of the last refresh.
    eps: f64,
}

/// Per vertex, its neighbours and itself, increasing: vertex v's at `start[v]..start[v + 1]`
/// of the list. Built in parallel chunks of vertices, each into one buffer.
fn vertex_neighbours(n: usize, triangles: &[[u32; 3]]) -> (Vec<usize>, Vec<u32>) {
    const CHUNK: usize = 4096;
    let around = crate::mesh::VertexTriangles::of_triangles(n, triangles);
    let chunks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let vertices = c * CHUNK..((c + 1) * CHUNK).min(n);
            let mut counts = Vec::with_capacity(vertices.len());
            let mut list = Vec::with_capacity(8 * vertices.len());
            let mut near = Vec::new();
            for v in vertices {
                near.clear();
                near.push(v as u32);
                for &t in around.of(v) {
                    near.extend(triangles[t as usize]);
                }
                near.sort_unstable();
                near.dedup();
                list.extend_from_slice(&near);
                counts.push(near.len() as u32);
            }
            (counts, list)
        })
        .collect();
    let mut start = Vec::with_capacity(n + 1);
    start.push(0);
    let mut near = Vec::with_capacity(chunks.iter().map(|c| c.1.len()).sum());
    for (counts, list) in chunks {
        for c in counts {
            start.push(start[start.len() - 1] + c as usize);
        }
        near.extend_from_slice(&list);
    }
    (start, near)
}

fn dofs(t: [u32; 3], n: usize) -> [u32; 6] {
    let n = n as u32;
    [t[0], t[1], t[2], n + t[0], n + t[1], n + t[2]]
}

impl System {
    /// Slots per triangle in [`System::slots`].
    fn stride(&self) -> usize {
        if self.isotropic { 9 } else { 36 }
    }

    fn new(n: usize, triangles: &[[u32; 3]], isotropic: bool) -> System {
        let (near_start, near) = vertex_neighbours(n, triangles);
        let adj = |i: usize| near[near_start[i]..near_start[i + 1]].iter().copied();
        // Lower-triangle CSC over [u; v] (or over the vertices alone).
        let mut col_ptr = vec![0u32];
        let mut rows = Vec::new();
        for i in 0..n {
            rows.extend(adj(i).filter(|&j| j as usize >= i));
            if !isotropic {
                rows.extend(adj(i).map(|j| n as u32 + j));
            }
            col_ptr.push(rows.len() as u32);
        }
        if !isotropic {
            for i in 0..n {
                rows.extend(adj(i).filter(|&j| j as usize >= i).map(|j| n as u32 + j));
                col_ptr.push(rows.len() as u32);
            }
        }
        let nnz = rows.len();
        let dim = if isotropic { n } else { 2 * n };
        let symbolic = SymbolicSparseColMat::new_checked(dim, dim, col_ptr, None, rows);
        let matrix = SparseColMat::new(symbolic, vec![0.0; nnz]);
        let cp = matrix.symbolic().col_ptr();
        let ri = matrix.symbolic().row_idx();
        let k = if isotropic { 3 } else { 6 };
        let mut slots = vec![u32::MAX; k * k * triangles.len()];
        slots
            .par_chunks_mut(k * k)
            .zip(triangles.par_iter())
            .for_each(|(s, &t)| {
                let d = dofs(t, n);
                for p in 0..k {
                    for q in 0..k {
                        let (row, col) = (d[p], d[q] as usize);
                        if row as usize >= col {
                            let (b, e) = (cp[col] as usize, cp[col + 1] as usize);
                            let at = ri[b..e]
                                .binary_search(&row)
                                .expect("pattern covers the triangle");
                            s[p * k + q] = (b + at) as u32;
                        }
                    }
                }
            });
        let diagonal = diagonal_positions(&matrix);
        System {
            n,
            isotropic,
            matrix,
            slots,
            diagonal,
            weights: Vec::new(),
            eps: 0.0,
        }
    }

    /// Fills the matrix and right-hand side of the global step at `uv` (SLIM proxy + ε proximal).
    /// With `refresh`, recomputes the weights W_f and the matrix; without, keeps both from the
    /// last refresh and builds only the right-hand side (fresh rotations R_f, stale W_f).
    fn assemble(
        &mut self,
        energy: Energy,
        frames: &Frames,
        triangles: &[[u32; 3]],
        uv: &[[f64; 2]],
        rhs: &mut [f64],
        refresh: bool,
    ) {
        if self.weights.len() != triangles.len() {
            self.weights = vec![[[1.0, 0.0], [0.0, 1.0]]; triangles.len()];
        }
        if refresh {
            self.matrix.val_mut().iter_mut().for_each(|v| *v = 0.0);
        }
        rhs.iter_mut().for_each(|v| *v = 0.0);
        // Without a refresh the shares use the weights of the last one (read here, not written).
        let stale = (!refresh).then(|| std::mem::take(&mut self.weights));
        let isotropic = self.isotropic;
        let local = |f: usize| -> Option<Local> {
            let area = frames.area[f];
            if area == 0.0 {
                return None;
            }
            let t = triangles[f];
            let g = &frames.grad[f];
            let j = frames.jacobian(f, t.map(|v| uv[v as usize]));
            let (r, fresh) = local_step(energy, j);
            let w = stale.as_ref().map_or(fresh, |w| w[f]);
            let mut out = Local {
                matrix: [0.0; 36],
                rhs: [0.0; 6],
                weight: w,
            };
            if isotropic {
                // A_f w_f² ‖J_f(x) − T_f‖², w_f² = ½ ‖W_f‖²_F (the mean of SLIM's w_i²) and
                // T_f = J_f − ∂e/∂J / (2 w_f²): the fixed point is a stationary point of E.
                let w2 = 0.5
                    * (w[0][0] * w[0][0]
                        + w[0][1] * w[0][1]
                        + w[1][0] * w[1][0]
                        + w[1][1] * w[1][1]);
                let de = density_gradient(energy, j, r);
                let target: [[f64; 2]; 2] = std::array::from_fn(|a| {
                    std::array::from_fn(|b| j[a][b] - de[a][b] / (2.0 * w2))
                });
                let s = area * w2;
                for p in 0..3 {
                    for q in 0..3 {
                        out.matrix[p * 3 + q] = s * (g[p][0] * g[q][0] + g[p][1] * g[q][1]);
                    }
                    for (row, t) in target.iter().enumerate() {
                        out.rhs[row * 3 + p] = s * (g[p][0] * t[0] + g[p][1] * t[1]);
                    }
                }
                return Some(out);
            }
            for w_row in &w {
                for c in 0..2 {
                    // Residual (W (J − R))_{row,c} = Σ_k W_{row,k} (Σ_i x_{k,i} g_{i,c}) − (W R)_{row,c}.
                    let mut a = [0.0f64; 6];
                    for k in 0..2 {
                        for i in 0..3 {
                            a[k * 3 + i] = w_row[k] * g[i][c];
                        }
                    }
                    let beta = w_row[0] * r[0][c] + w_row[1] * r[1][c];
                    for p in 0..6 {
                        out.rhs[p] += area * beta * a[p];
                        for q in 0..6 {
                            out.matrix[p * 6 + q] += area * a[p] * a[q];
                        }
                    }
                }
            }
            Some(out)
        };
        let n = self.n;
        let stride = self.stride();
        let (slots, weights) = (&self.slots, &mut self.weights);
        let vals = self.matrix.val_mut();
        for_each_local(triangles.len(), local, |f, l| {
            if refresh {
                weights[f] = l.weight;
                scatter(vals, &slots[f * stride..(f + 1) * stride], &l.matrix);
            }
            let d = dofs(triangles[f], n);
            for p in 0..6 {
                rhs[d[p] as usize] += l.rhs[p];
            }
        });
        if let Some(w) = stale {
            self.weights = w;
        }
        if refresh {
            self.add_proximal();
        }
        for (i, r) in rhs.iter_mut().enumerate() {
            *r += self.eps * uv[i % self.n][i / self.n];
        }
    }
}

impl System {
    /// Fills the matrix H + εI and the right-hand side −∇E of a projected Newton step at `uv`
    /// (symmetric Dirichlet): per triangle A_f Σ_k λ_k a_k a_kᵀ and −A_f g, where a_k = G_fᵀ E_k
    /// and g = G_fᵀ ∂e/∂J over [u_a, u_b, u_c, v_a, v_b, v_c] ((G_fᵀ M)_{(r, i)} = Σ_c M_{r,c}
    /// ∇φ_{i,c}); ε as in [`System::assemble`].
    fn assemble_newton(
        &mut self,
        frames: &Frames,
        triangles: &[[u32; 3]],
        uv: &[[f64; 2]],
        rhs: &mut [f64],
    ) {
        self.matrix.val_mut().iter_mut().for_each(|v| *v = 0.0);
        rhs.iter_mut().for_each(|v| *v = 0.0);
        let local = |f: usize| -> Option<Local> {
            let area = frames.area[f];
            if area == 0.0 {
                return None;
            }
            let t = triangles[f];
            let g = &frames.grad[f];
            let j = frames.jacobian(f, t.map(|v| uv[v as usize]));
            let (grad, eig) = newton_step(j);
            let apply = |m: &[[f64; 2]; 2]| -> [f64; 6] {
                std::array::from_fn(|p| {
                    let (r, i) = (p / 3, p % 3);
                    m[r][0] * g[i][0] + m[r][1] * g[i][1]
                })
            };
            let mut out = Local {
                matrix: [0.0; 36],
                rhs: [0.0; 6],
                weight: [[0.0; 2]; 2],
            };
            for (lambda, e) in &eig {
                if *lambda == 0.0 {
                    continue;
                }
                let a = apply(e);
                let s = area * lambda;
                for p in 0..6 {
                    for q in 0..6 {
                        out.matrix[p * 6 + q] += s * a[p] * a[q];
                    }
                }
            }
            let gx = apply(&grad);
            out.rhs = gx.map(|x| -area * x);
            Some(out)
        };
        let n = self.n;
        let stride = self.stride();
        let slots = &self.slots;
        let vals = self.matrix.val_mut();
        for_each_local(triangles.len(), local, |f, l| {
            scatter(vals, &slots[f * stride..(f + 1) * stride], &l.matrix);
            let d = dofs(triangles[f], n);
            for p in 0..6 {
                rhs[d[p] as usize] += l.rhs[p];
            }
        });
        self.add_proximal();
    }

    /// Value slot of the stored entry (row, col), row ≥ col, of the pattern.
    fn slot(&self, row: usize, col: usize) -> usize {
        let cp = self.matrix.symbolic().col_ptr();
        let ri = self.matrix.symbolic().row_idx();
        let (b, e) = (cp[col] as usize, cp[col + 1] as usize);
        b + ri[b..e]
            .binary_search(&(row as u32))
            .expect("the pattern holds every vertex's own u-v block")
    }

    /// Adds the soft rows to the global step at `uv`: to the matrix (`matrix`: where it was
    /// rebuilt) s w a aᵀ, and to the right-hand side w d a (SLIM, s = 1: the step solves for
    /// the new map) or −2 w (a·x − d) a (`newton`, s = 2: for the step itself). In the
    /// isotropic step, their isotropic proxy instead ([`System::add_soft_isotropic`]).
    fn add_soft(
        &mut self,
        soft: &[SoftRow],
        uv: &[[f64; 2]],
        rhs: &mut [f64],
        matrix: bool,
        newton: bool,
    ) {
        let n = self.n;
        if self.isotropic {
            self.add_soft_isotropic(soft, uv, rhs, matrix);
            return;
        }
        let s = if newton { 2.0 } else { 1.0 };
        for r in soft {
            let v = r.vertex as usize;
            if matrix {
                let slots = [
                    self.slot(v, v),
                    self.slot(n + v, v),
                    self.slot(n + v, n + v),
                ];
                let vals = self.matrix.val_mut();
                vals[slots[0]] += s * r.w * r.a[0] * r.a[0];
                vals[slots[1]] += s * r.w * r.a[0] * r.a[1];
                vals[slots[2]] += s * r.w * r.a[1] * r.a[1];
            }
            let scale = if newton {
                let x = uv[v];
                -2.0 * r.w * (r.a[0] * x[0] + r.a[1] * x[1] - r.d)
            } else {
                r.w * r.d
            };
            rhs[v] += scale * r.a[0];
            rhs[n + v] += scale * r.a[1];
        }
    }

    /// The soft rows in the isotropic step: per vertex v with rows, the penalty's Hessian
    /// H_v = Σ 2 w a aᵀ is replaced by 2 c_v I, c_v = λ_max(Σ w a aᵀ) (exact for a pin, whose
    /// two rows make Σ w a aᵀ = w I; a majorant for a line), and its target moved to
    /// y_v = x_v − g_v / c_v, g_v = Σ w (a·x_v − d) a, so that the proxy c_v ‖x − y_v‖² has the
    /// penalty's gradient at the current map: the fixed point is still a stationary point of
    /// the energy plus the penalty. Adds c_v to the shared matrix (`matrix`) and c_v y_v to the
    /// right-hand sides of u and v.
    fn add_soft_isotropic(
        &mut self,
        soft: &[SoftRow],
        uv: &[[f64; 2]],
        rhs: &mut [f64],
        matrix: bool,
    ) {
        let n = self.n;
        for (v, h, g) in by_vertex(soft, Some(uv)) {
            let v = v as usize;
            // λ_max of the symmetric 2×2 [h00 h01; h01 h11].
            let mean = 0.5 * (h[0] + h[2]);
            let c = mean + (0.25 * (h[0] - h[2]).powi(2) + h[1] * h[1]).sqrt();
            if c.is_nan() || c <= 0.0 {
                continue;
            }
            if matrix {
                let slot = self.slot(v, v);
                self.matrix.val_mut()[slot] += c;
            }
            rhs[v] += c * uv[v][0] - g[0];
            rhs[n + v] += c * uv[v][1] - g[1];
        }
    }

    /// Sets ε = 1e-9 · mean diagonal and adds it to the diagonal (removes the translation null
    /// space of the free boundary).
    fn add_proximal(&mut self) {
        let vals = self.matrix.val_mut();
        let mean_diag =
            self.diagonal.iter().map(|&k| vals[k]).sum::<f64>() / self.diagonal.len().max(1) as f64;
        self.eps = 1e-9 * mean_diag.max(f64::MIN_POSITIVE);
        for &k in &self.diagonal {
            vals[k] += self.eps;
        }
    }
}

/// One triangle's share of the global step, over [u_a, u_b, u_c, v_a, v_b, v_c].
struct Local {
    matrix: [f64; 36],
    rhs: [f64; 6],
    /// The SLIM weight W_f the share was built with.
    weight: [[f64; 2]; 2],
}

/// Triangles per block of [`for_each_local`]: 16k shares are 0.7 MB.
const LOCAL_BLOCK: usize = 1 << 14;

/// Computes every triangle's share `local(f)` in parallel, a block at a time, and hands them to
/// `add` in triangle order (so the sums, and the step, do not depend on the threads).
fn for_each_local(
    count: usize,
    local: impl Fn(usize) -> Option<Local> + Sync,
    mut add: impl FnMut(usize, &Local),
) {
    let mut block: Vec<Option<Local>> = Vec::with_capacity(LOCAL_BLOCK.min(count));
    for start in (0..count).step_by(LOCAL_BLOCK) {
        let end = (start + LOCAL_BLOCK).min(count);
        (start..end)
            .into_par_iter()
            .map(&local)
            .collect_into_vec(&mut block);
        for (k, l) in block.iter().enumerate() {
            if let Some(l) = l {
                add(start + k, l);
            }
        }
    }
}

/// Adds a triangle's local 6×6 matrix (isotropic: 3×3, its first 9 values) into the stored
/// lower triangle (`slots`: the triangle's slots in [`System::slots`]; upper-triangle pairs are
/// skipped).
fn scatter(vals: &mut [f64], slots: &[u32], local: &[f64; 36]) {
    for (&slot, &v) in slots.iter().zip(local) {
        if slot != u32::MAX {
            vals[slot as usize] += v;
        }
    }
}

/// The global step's system, its pattern analysed once.
struct Global {
    system: System,
    symbolic: Symbolic,
    factor: Option<Factor>,
    /// Iterations since the last refresh of W_f and the factor.
    age: usize,
    /// Refresh every this many iterations (1 = every iteration: plain SLIM).
    refresh_every: usize,
    /// Projected Newton steps instead of SLIM's (always refreshed).
    newton: bool,
    /// The factor is kept for its storage only: the next step must refresh.
    stale: bool,
}

impl Global {
    /// Writes the step direction d = x* − x_k into `dir`; returns whether W_f and the factor
    /// were refreshed for it.
    fn solve(
        &mut self,
        energy: Energy,
        frames: &Frames,
        triangles: &[[u32; 3]],
        uv: &[[f64; 2]],
        soft: &[SoftRow],
        dir: &mut [[f64; 2]],
    ) -> Result<bool, Error> {
        let n = uv.len();
        let mut rhs = vec![0.0; 2 * n];
        let refresh = self.refresh_due();
        if self.newton {
            self.system.assemble_newton(frames, triangles, uv, &mut rhs);
        } else {
            self.system
                .assemble(energy, frames, triangles, uv, &mut rhs, refresh);
        }
        self.system
            .add_soft(soft, uv, &mut rhs, refresh, self.newton);
        if refresh {
            // The factor's storage is reused from the previous refresh (same pattern). A failure
            // ends the minimisation, so a half-written factor is never solved with.
            let par = parallelism(self.system.matrix.ncols());
            match self.factor.as_mut() {
                Some(factor) => factor.refactor(&self.system.matrix, par)?,
                None => {
                    self.factor = Some(Factor::new(&self.symbolic, &self.system.matrix, par)?);
                }
            }
            self.stale = false;
            self.age = 0;
        } else {
            self.age += 1;
        }
        let factor = self
            .factor
            .as_ref()
            .filter(|_| !self.stale)
            .expect("factored above");
        // SLIM solves for the new map x*, Newton for the step itself.
        let from = if self.newton { 0.0 } else { 1.0 };
        // [u; v] as one column of the 2N×2N system, or (isotropic) as two right-hand sides of
        // the one N×N matrix: the same column-major layout, entry k at (k % rows, k / rows).
        let (rows, cols) = if self.system.isotropic {
            (n, 2)
        } else {
            (2 * n, 1)
        };
        let mut x = Mat::<f64>::from_fn(rows, cols, |i, c| rhs[c * rows + i]);
        factor.solve_in_place(x.as_mut());
        let at = |k: usize| x[(k % rows, k / rows)];
        for v in 0..n {
            dir[v] = [at(v) - from * uv[v][0], at(n + v) - from * uv[v][1]];
        }
        Ok(refresh)
    }

    /// The next step refreshes W_f and the factor.
    fn refresh_due(&self) -> bool {
        self.newton || self.stale || self.factor.is_none() || self.age + 1 >= self.refresh_every
    }

    /// Makes the next step refresh W_f and the factor (whose storage is kept).
    fn expire(&mut self) {
        self.stale = true;
    }

    /// A kept system made ready for a new minimisation: SLIM steps; with `warm`, where the kept
    /// factor is a current SLIM factor, the steps start from it (lagged, refreshed every
    /// [`WARM_REFRESH`] steps at least), otherwise the first step refreshes.
    fn reset(&mut self, refresh_every: usize, warm: bool) {
        self.age = 0;
        let lagged = warm && !self.newton && !self.stale && self.factor.is_some();
        self.newton = false;
        self.stale = !lagged;
        self.refresh_every = if lagged {
            refresh_every.max(WARM_REFRESH)
        } else {
            refresh_every
        };
    }
}

/// Largest step t ∈ (0, ∞] along `dir` before some triangle's signed UV area reaches zero.
pub fn max_injective_step(triangles: &[[u32; 3]], uv: &[[f64; 2]], dir: &[[f64; 2]]) -> f64 {
    let mut t_max = f64::INFINITY;
    for t in triangles {
        let [a, b, c] = t.map(|v| v as usize);
        // Edges e1 = q_b − q_a, e2 = q_c − q_a and their directions.
        let e1 = [uv[b][0] - uv[a][0], uv[b][1] - uv[a][1]];
        let e2 = [uv[c][0] - uv[a][0], uv[c][1] - uv[a][1]];
        let d1 = [dir[b][0] - dir[a][0], dir[b][1] - dir[a][1]];
        let d2 = [dir[c][0] - dir[a][0], dir[c][1] - dir[a][1]];
        // 2 A(t) = (e1 + t d1) × (e2 + t d2) = c0 + c1 t + c2 t².
        let c0 = e1[0] * e2[1] - e1[1] * e2[0];
        let c1 = e1[0] * d2[1] - e1[1] * d2[0] + d1[0] * e2[1] - d1[1] * e2[0];
        let c2 = d1[0] * d2[1] - d1[1] * d2[0];
        if let Some(root) = smallest_positive_root(c2, c1, c0) {
            t_max = t_max.min(root);
        }
    }
    t_max
}

/// Smallest positive root of c2 t² + c1 t + c0.
fn smallest_positive_root(c2: f64, c1: f64, c0: f64) -> Option<f64> {
    quadratic_roots(c2, c1, c0, 0.0)
        .into_iter()
        .filter(|&t| t > 0.0 && t.is_finite())
        .reduce(f64::min)
}

/// Minimises the energy from the fold-free map `uv` (see the module docs); `uv` is updated in
/// place and stays fold-free (and, with [`SlimOptions::prevent_overlaps`], globally injective).
/// Fails with [`Error::Numerical`] if the start has a flipped or degenerate triangle (infinite
/// energy) or a factorization fails, and, with `prevent_overlaps`, if the start is not globally
/// injective (no scaffold can be built around it).
pub fn minimize(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    uv: &mut [[f64; 2]],
    options: &SlimOptions,
) -> Result<SlimOutcome, Error> {
    minimize_with_targets(positions, triangles, uv, options, &[])
}

/// [`minimize`] of the energy plus the penalty of the soft targets `soft` ([`SoftRow`]): the
/// refinement of a constrained map.
pub fn minimize_with_targets(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    uv: &mut [[f64; 2]],
    options: &SlimOptions,
    soft: &[SoftRow],
) -> Result<SlimOutcome, Error> {
    minimize_with_targets_cached(positions, triangles, uv, options, soft, None)
}

/// [`minimize_with_targets`], with the chart's global-step system taken from `cache` where it
/// holds one for this chart and put back there at the end (while no scaffold is built, the
/// system is the chart's alone, the same from one call to the next). Without
/// [`SlimOptions::warm`], the steps are those of an uncached call up to the fill-reducing
/// ordering, which is the one chosen at the first call.
pub(crate) fn minimize_with_targets_cached(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    uv: &mut [[f64; 2]],
    options: &SlimOptions,
    soft: &[SoftRow],
    cache: Option<&StepCache>,
) -> Result<SlimOutcome, Error> {
    let n = positions.len();
    let frames = Frames::new(positions, triangles);
    let area: f64 = frames.area.iter().sum();
    if area.is_nan() || area <= 0.0 {
        return Err(Error::Numerical("refinement: the chart has no area".into()));
    }
    let chart_energy = |uv: &[[f64; 2]]| total(options.energy, &frames, triangles, uv);
    let start_energy = chart_energy(uv);
    if !start_energy.is_finite() {
        return Err(Error::Numerical(
            "refinement needs a fold-free start (a triangle is flipped or degenerate)".into(),
        ));
    }
    let mut history = vec![start_energy / area];
    let boundary = options
        .prevent_overlaps
        .then(|| super::scaffold::boundary_edges(triangles));
    // The problem solved: the chart alone, or chart + scaffold (`work` holds the chart's
    // vertices, then the scaffold's). Rebuilt with the scaffold at every refresh.
    let mut work: Vec<[f64; 2]> = uv.to_vec();
    let mut combined: Option<(Frames, Vec<[u32; 3]>)> = None;
    let mut global: Option<Global> = None;
    let refresh_every = options.refresh_every.max(1);
    // Newton's Hessian is not isotropic.
    let newton_allowed = !options.isotropic
        && options.energy == Energy::SymmetricDirichlet
        && options.newton_below > 0.0;
    // The isotropic steps that open a far start (`isotropic_until`).
    let mut opening =
        !options.isotropic && options.isotropic_until > 0.0 && soft.is_empty() && cache.is_none();
    let mut newton = false;
    let mut dir: Vec<[f64; 2]> = Vec::new();
    let mut trial: Vec<[f64; 2]> = Vec::new();
    let mut further: Vec<[f64; 2]> = Vec::new();
    let mut iterations = 0;
    let mut scaffold_rebuilds = 0;
    // Whether the scaffold was built for this step (not kept from an earlier one).
    let mut fresh_scaffold;
    let mut scaffold_blocked = false;
    // The scaffold is switched on at the first step that would let the boundary cross itself;
    // until then the chart is refined alone (a map far from any contact costs no more, and
    // stays exactly equivariant under rotations of the input).
    let mut scaffolded = false;
    let mut converged = false;
    let mut deadline_reached = false;
    // With a deadline, no pass starts that would end past it if it took as long as the last.
    let mut last_began: Option<std::time::Instant> = None;
    for _ in 0..options.max_iterations {
        let began = std::time::Instant::now();
        let pass = last_began.map_or(std::time::Duration::ZERO, |b| began - b);
        last_began = Some(began);
        if iterations > 0 && options.deadline.is_some_and(|d| began + pass >= d) {
            deadline_reached = true;
            break;
        }
        let isotropic = options.isotropic || opening;
        // The chart's own energy at the current map, where a scaffold is on (its weights, and
        // the stop tests, measure it).
        let chart_now = scaffolded.then(|| chart_energy(&work[..n]));
        // A new scaffold where the old one held the last step back (a boundary pressed
        // against it); otherwise it is kept, with the symbolic analysis of its pattern, and
        // re-rested at the current map.
        let rebuild = scaffolded && (combined.is_none() || scaffold_blocked);
        fresh_scaffold = rebuild;
        if let (Some(edges), Some(e_chart)) = (boundary.as_ref().filter(|_| rebuild), chart_now) {
            let scaffold =
                super::scaffold::Scaffold::build(&work[..n], edges, e_chart).map_err(|e| {
                    Error::Numerical(format!(
                        "the map is not globally injective, no scaffold fits around it ({e:?})"
                    ))
                })?;
            work.truncate(n);
            work.extend_from_slice(&scaffold.extra);
            let mut tris = triangles.to_vec();
            tris.extend_from_slice(&scaffold.triangles);
            combined = Some((frames.concat(&scaffold.frames), tris));
            global = None;
            scaffold_rebuilds += 1;
        } else if let (Some(edges), Some((combined_frames, tris)), Some(e_chart)) =
            (boundary.as_ref(), combined.as_mut(), chart_now)
            && global.as_ref().is_none_or(Global::refresh_due)
        {
            // Re-rested where the step refreshes its matrix: a lagged step solves with the
            // matrix of the last refresh, which holds that refresh's rest shapes. Only the
            // scaffold's frames, after the chart's, change.
            let rest = super::scaffold::Scaffold::rest_frames_at(
                &tris[triangles.len()..],
                &work,
                edges,
                e_chart,
            );
            let chart_triangles = triangles.len();
            combined_frames.grad.truncate(chart_triangles);
            combined_frames.grad.extend_from_slice(&rest.grad);
            combined_frames.area.truncate(chart_triangles);
            combined_frames.area.extend_from_slice(&rest.area);
        }
        let (fr, tr): (&Frames, &[[u32; 3]]) = match &combined {
            Some((f, t)) => (f, t),
            None => (&frames, triangles),
        };
        if global.is_none()
            && combined.is_none()
            && let Some(mut kept) = cache.and_then(|c| c.take(n, triangles.len(), isotropic))
        {
            // A resumed minimisation that had come to Newton steps goes on with them.
            let was_newton = kept.newton;
            kept.reset(refresh_every, options.warm);
            newton = options.resume && was_newton;
            global = Some(kept);
        }
        if global.is_none() {
            let system = System::new(work.len(), tr, isotropic);
            // The fill-reducing ordering: AMD, or from 50k columns the better of AMD and a
            // nested dissection of the current planar layout (the u and v of a vertex at its
            // UV point); the isotropic system of a large chart, a Laplacian of that planar
            // layout, by nested dissection alone (`ND_ONLY_FROM`).
            let points: Vec<[f64; 3]> = (0..system.matrix.ncols())
                .map(|i| {
                    let x = work[i % work.len()];
                    [x[0], x[1], 0.0]
                })
                .collect();
            let ordering = if isotropic && work.len() >= ND_ONLY_FROM {
                FillOrdering::NestedDissection(&points)
            } else {
                FillOrdering::Best(&points)
            };
            let symbolic = Symbolic::analyze_with(&system.matrix, ordering)?;
            global = Some(Global {
                system,
                symbolic,
                factor: None,
                age: 0,
                refresh_every,
                newton,
                stale: false,
            });
        }
        let g = global.as_mut().expect("built above");
        g.newton = newton;
        let energy = total(options.energy, fr, tr, &work) + penalty(soft, &work);
        // The chart's own objective (without the scaffold's energy), for the stop tests.
        let own_before = chart_now.map_or(energy, |c| c + penalty(soft, &work));
        dir.resize(work.len(), [0.0; 2]);
        trial.resize(work.len(), [0.0; 2]);
        let refreshed = g.solve(options.energy, fr, tr, &work, soft, &mut dir)?;
        let t_max = if combined.is_some() {
            // The bound over the chart and over the scaffold, apart: whether the scaffold
            // is what holds the step back.
            let t_chart = max_injective_step(triangles, &work, &dir);
            let t_scaffold = max_injective_step(&tr[triangles.len()..], &work, &dir);
            scaffold_blocked = t_scaffold < t_chart.min(1.25);
            t_chart.min(t_scaffold)
        } else {
            max_injective_step(tr, &work, &dir)
        };
        let mut t = (0.8 * t_max).min(1.0);
        let mut accepted = None;
        let step_to = |t: f64, out: &mut Vec<[f64; 2]>| {
            for v in 0..work.len() {
                out[v] = [work[v][0] + t * dir[v][0], work[v][1] + t * dir[v][1]];
            }
            total(options.energy, fr, tr, out) + penalty(soft, out)
        };
        for _ in 0..40 {
            let e = step_to(t, &mut trial);
            if e < energy {
                accepted = Some(e);
                break;
            }
            t *= 0.5;
        }
        // The chart's own energy at the accepted trial, where a scaffold is on.
        let mut chart_trial = accepted
            .filter(|_| combined.is_some())
            .map(|_| chart_energy(&trial[..n]));
        if let Some(mut best) = accepted.filter(|_| t == 1.0) {
            // A full step that lowered the energy: extended while the energy keeps falling,
            // and with it the chart's own energy (where a scaffold is on), and while the
            // boundary does not cross itself (where it is not on yet).
            further.resize(work.len(), [0.0; 2]);
            while 2.0 * t <= MAX_EXTENSION && 2.0 * t < 0.8 * t_max {
                let e = step_to(2.0 * t, &mut further);
                if e.is_nan() || e >= best {
                    break;
                }
                if let Some(c_best) = chart_trial {
                    let c = chart_energy(&further[..n]);
                    if c.is_nan() || c + penalty(soft, &further) >= c_best + penalty(soft, &trial) {
                        break;
                    }
                    chart_trial = Some(c);
                } else if let Some(edges) = boundary.as_ref()
                    && boundary_crossings(&further[..n], edges) > 0
                {
                    break;
                }
                best = e;
                t *= 2.0;
                std::mem::swap(&mut trial, &mut further);
            }
            accepted = Some(best);
        }
        let Some(new_energy) = accepted else {
            if opening && refreshed {
                // The isotropic step gets nowhere: on with the coupled ones.
                opening = false;
                global = None;
                continue;
            }
            if refreshed {
                converged = true;
                break;
            }
            g.expire();
            continue;
        };
        if let Some(edges) = boundary.as_ref().filter(|_| !scaffolded)
            && boundary_crossings(&trial[..n], edges) > 0
        {
            // The step would make the boundary cross itself: from here on, with the scaffold.
            scaffolded = true;
            if let (Some(c), Some(g)) = (cache, global.take()) {
                c.put(g);
            }
            continue;
        }
        let own_after = chart_trial.map_or(new_energy, |c| c + penalty(soft, &trial));
        if own_after >= own_before {
            // Only the scaffold's energy fell: some of its triangles are squeezed (their rest
            // shape is clamped) where the boundary presses against itself. A new scaffold
            // fits the contact; where a new one does the same, the chart cannot slide further
            // and the map before the step is kept (after the isotropic opening: the coupled
            // steps may still slide).
            if opening {
                opening = false;
                global = None;
                continue;
            }
            if refreshed && fresh_scaffold {
                converged = true;
                break;
            }
            if refreshed {
                scaffold_blocked = true;
            } else {
                g.expire();
            }
            continue;
        }
        std::mem::swap(&mut work, &mut trial);
        let decrease = (own_before - own_after) / own_before;
        let excess = own_before - options.energy.isometric_density() * area;
        let small_gain = own_before - own_after < options.excess_tolerance * excess;
        iterations += 1;
        history.push(chart_trial.unwrap_or_else(|| chart_energy(&work[..n])) / area);
        if opening && refreshed && decrease < options.isotropic_until {
            // The isotropic steps slow down: SLIM's coupled steps from here on.
            opening = false;
            global = None;
            continue;
        }
        if newton_allowed && !isotropic && refreshed && !newton && decrease < options.newton_below {
            // SLIM slows down: Newton from here on (the tolerance is checked on Newton steps).
            newton = true;
            g.expire();
            continue;
        }
        if decrease < options.tolerance || small_gain {
            // A step with stale weights may just be poor: stop only on a fresh one (unless
            // lagged steps are trusted).
            if refreshed || options.stop_lagged {
                converged = true;
                break;
            }
            g.expire();
        }
    }
    if let (Some(c), Some(g), None) = (cache, global, &combined) {
        c.put(g);
    }
    uv.copy_from_slice(&work[..n]);
    Ok(SlimOutcome {
        iterations,
        energy_history: history,
        scaffold_rebuilds,
        converged,
        deadline_reached,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smallest_positive_root_cases() {
        assert_eq!(smallest_positive_root(0.0, -2.0, 4.0), Some(2.0));
        assert_eq!(smallest_positive_root(0.0, 2.0, 4.0), None);
        let r = smallest_positive_root(1.0, -3.0, 2.0).unwrap(); // roots 1, 2
        assert!((r - 1.0).abs() < 1e-15);
        assert_eq!(smallest_positive_root(1.0, 0.0, 1.0), None);
        let r = smallest_positive_root(-1.0, 0.0, 4.0).unwrap(); // ±2
        assert!((r - 2.0).abs() < 1e-15);
    }

    /// The isotropic proxy of the soft rows has the penalty's gradient at the current map
    /// (M x − b = ½ ∇P, the system's convention), its curvature c_v bounds the penalty's from
    /// above, and a pin's proxy is the penalty itself (c = w).
    #[test]
    fn isotropic_soft_rows_carry_the_penalty_gradient() {
        let triangles = [[0, 1, 2], [0, 2, 3]];
        let uv = [[0.1, -0.2], [1.3, 0.05], [0.9, 1.1], [-0.2, 0.8]];
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let rows = [
            // A pin on vertex 1 (two rows of one weight).
            SoftRow {
                vertex: 1,
                a: [1.0, 0.0],
                d: 1.0,
                w: 3.0,
            },
            SoftRow {
                vertex: 1,
                a: [0.0, 1.0],
                d: 0.4,
                w: 3.0,
            },
            // A point of a line on vertex 3.
            SoftRow {
                vertex: 3,
                a: [h, h],
                d: 0.1,
                w: 2.0,
            },
        ];
        assert!(!soft_rows_isotropic(&rows));
        assert!(soft_rows_isotropic(&rows[..2]));
        let mut system = System::new(4, &triangles, true);
        let mut rhs = vec![0.0; 8];
        system.add_soft_isotropic(&rows, &uv, &mut rhs, true);
        let vals = system.matrix.val();
        for v in 0..4 {
            let c = vals[system.slot(v, v)];
            for k in 0..2 {
                // ½ ∂P/∂x_{v,k} by central differences.
                let step = 1e-6;
                let mut plus = uv;
                let mut minus = uv;
                plus[v][k] += step;
                minus[v][k] -= step;
                let half_grad = 0.25 * (penalty(&rows, &plus) - penalty(&rows, &minus)) / step;
                let residual = c * uv[v][k] - rhs[k * 4 + v];
                assert!(
                    (residual - half_grad).abs() < 1e-8,
                    "vertex {v}, coordinate {k}: {residual} against {half_grad}"
                );
            }
            let want = match v {
                1 => 3.0, // the pin: exact
                3 => 2.0, // the line's one row: w |a|², its largest curvature
                _ => 0.0,
            };
            assert!((c - want).abs() < 1e-12, "vertex {v}: c = {c}");
        }
    }

    #[test]
    fn step_bound_stops_exactly_where_a_triangle_degenerates() {
        let uv = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        // Move the apex straight down: area 0 at t = 1.
        let dir = vec![[0.0, 0.0], [0.0, 0.0], [0.0, -1.0]];
        let t = max_injective_step(&[[0, 1, 2]], &uv, &dir);
        assert!((t - 1.0).abs() < 1e-15);
        // Moving it up never degenerates.
        let up = vec![[0.0, 0.0], [0.0, 0.0], [0.0, 1.0]];
        assert!(max_injective_step(&[[0, 1, 2]], &uv, &up).is_infinite());
    }
}
