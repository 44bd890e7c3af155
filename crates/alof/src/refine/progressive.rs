//! A fold-free start for large charts whose paper map folds, made on a decimated copy of the
//! chart and carried back to every vertex (a progressive mesh, Hoppe 1996, used as Sander,
//! Snyder, Gortler and Hoppe 2001 use it for texture maps).
//!
//! From a Tutte start the refinement of a chart of N vertices needs tens of iterations, each a
//! sparse factorization of order N or 2N; at 700k vertices that is minutes. Here:
//!
//! 1. **Decimation** ([`decimate`]): half-edge collapses v → u (v removed, u kept in place),
//!    shortest 3D edge first, until `target` vertices are left. A collapse is made only where
//!    it keeps the mesh a disk with the same holes (the link condition, Dey et al. 1999: the
//!    common neighbours of u and v are the apexes of the edge's triangles; a boundary vertex
//!    goes only along its boundary edge) and a fair copy of the surface (no triangle's normal
//!    turns by more than about 26°, none gets a quality 4√3 A / Σ l² below 0.2).
//! 2. The coarse chart is refined from its own Tutte start as any chart is.
//! 3. **Vertex splits** ([`prolong`]), the collapses undone in reverse order. A split gives
//!    back v's triangles (the two or one that died, and those whose corner v had become u),
//!    with every other vertex where it is: only v's UV is to be chosen, and each of v's
//!    triangles has a signed area affine in it. The UV map stays fold-free by induction: at
//!    v = u the triangles that kept a corner u are the coarse ones, positive; the dead ones
//!    are degenerate and positive on one side of a line through u each, sides that meet in an
//!    open cone (a valid fan has no two neighbours in one direction), so some point near u
//!    makes all of them positive. v starts at the centre of its neighbours where that is
//!    valid, else in that cone, and takes a few damped Newton steps on the symmetric Dirichlet
//!    energy of its triangles, each step shortened to keep every area positive.
//!
//! The result is fold-free but not known to be overlap-free at the boundary: where the copy's
//! boundary touched itself, the finer boundary's detail may cross it. The caller checks it
//! ([`super::injective`]) and, where it overlaps, carries the map again with the boundary
//! kept on the copy's ([`Boundary::OnCopy`]), which holds it off such crossings.

use super::energy::triangle_frame;
use crate::geom::{cross3, dot3, norm3, sub3};

/// No collapse turns a triangle's normal by more than this angle's cosine (about 26°): the
/// copy's metric stays close to the surface's, and so does its map's optimum.
const MIN_NORMAL_COSINE: f64 = 0.9;

/// No collapse makes a triangle of quality 4√3 A / Σ l² below this (1 = equilateral).
const MIN_QUALITY: f64 = 0.2;

/// Damped Newton steps per vertex split.
const SPLIT_NEWTON_STEPS: usize = 6;

/// After a split, the vertex it split from and the new one are relaxed in turn this often.
const SPLIT_RELAX_ROUNDS: usize = 2;

/// Damped Newton steps per vertex in a sweep.
const SWEEP_NEWTON_STEPS: usize = 3;

/// A progressive mesh: the collapses that took a chart down to its coarse level, and that
/// level.
pub(crate) struct Decimation {
    /// Collapses in the order made: (v removed, u kept).
    steps: Vec<[u32; 2]>,
    /// Per step, the range of `changed` holding the triangles whose corner v became u.
    changed_ranges: Vec<[u32; 2]>,
    changed: Vec<u32>,
    /// Per step, the triangles that died (the second is `u32::MAX` for a boundary edge).
    dead: Vec<[u32; 2]>,
    /// Every triangle's corners after all collapses (a dead one's as it was when it died).
    corners: Vec<[u32; 3]>,
    alive: Vec<bool>,
    removed: Vec<bool>,
    /// Whether each vertex is on the boundary (at every level: a collapse keeps an interior
    /// vertex interior).
    boundary: Vec<bool>,
    /// The first step of each round; no collapse of a round has its u or v in the closed
    /// neighbourhood of another's ([`decimate`]), so their splits are independent.
    rounds: Vec<usize>,
}

impl Decimation {
    /// Vertices left at the coarse level.
    pub fn n_coarse(&self) -> usize {
        self.removed.len() - self.steps.len()
    }

    /// The coarse level: its vertices (fine indices, increasing) and its triangles over them
    /// (indices into that list).
    pub fn coarse(&self) -> (Vec<u32>, Vec<[u32; 3]>) {
        let mut index = vec![u32::MAX; self.removed.len()];
        let mut kept = Vec::with_capacity(self.n_coarse());
        for (v, &r) in self.removed.iter().enumerate() {
            if !r {
                index[v] = kept.len() as u32;
                kept.push(v as u32);
            }
        }
        let triangles = self
            .corners
            .iter()
            .zip(&self.alive)
            .filter(|(_, a)| **a)
            .map(|(t, _)| t.map(|v| index[v as usize]))
            .collect();
        (kept, triangles)
    }
}

/// Squared 3D length of edge (a, b).
fn length2(positions: &[[f64; 3]], a: u32, b: u32) -> f64 {
    let d = sub3(positions[a as usize], positions[b as usize]);
    dot3(d, d)
}

/// Normal (twice-area vector) and quality 4√3 A / Σ l² of a 3D triangle.
fn normal_and_quality(p: [[f64; 3]; 3]) -> ([f64; 3], f64) {
    let n = cross3(sub3(p[1], p[0]), sub3(p[2], p[0]));
    let l2: f64 = (0..3)
        .map(|i| {
            let d = sub3(p[(i + 1) % 3], p[i]);
            dot3(d, d)
        })
        .sum();
    let q = if l2 > 0.0 {
        2.0 * 3f64.sqrt() * norm3(n) / l2
    } else {
        0.0
    };
    (n, q)
}

/// The collapse state: triangles around each vertex, and which vertices are on the boundary.
struct State<'a> {
    positions: &'a [[f64; 3]],
    corners: Vec<[u32; 3]>,
    alive: Vec<bool>,
    removed: Vec<bool>,
    boundary: Vec<bool>,
    around: Vec<Vec<u32>>,
    /// Stamps for the link test (one per collapse tried).
    mark: Vec<u32>,
    stamp: u32,
}

impl State<'_> {
    /// The alive triangles around `v` that have `u` as a corner.
    fn shared(&self, v: u32, u: u32) -> ([u32; 2], usize) {
        let mut out = [u32::MAX; 2];
        let mut n = 0;
        for &t in &self.around[v as usize] {
            if self.corners[t as usize].contains(&u) {
                if n == 2 {
                    return (out, 3);
                }
                out[n] = t;
                n += 1;
            }
        }
        (out, n)
    }

    /// Collapses v into u where that keeps the topology and a fair geometry; the triangles
    /// changed and dead are appended to `changed` and returned.
    fn try_collapse(&mut self, v: u32, u: u32, changed: &mut Vec<u32>) -> Option<[u32; 2]> {
        let (dead, n_shared) = self.shared(v, u);
        // A boundary vertex goes only along a boundary edge (one triangle); an interior one
        // has two triangles on each edge.
        let want = if self.boundary[v as usize] { 1 } else { 2 };
        if n_shared != want {
            return None;
        }
        let apex = |t: u32| -> u32 {
            let c = self.corners[t as usize];
            c.into_iter()
                .find(|&w| w != u && w != v)
                .unwrap_or(u32::MAX)
        };
        let apexes = [
            apex(dead[0]),
            if want == 2 { apex(dead[1]) } else { u32::MAX },
        ];
        // Link condition: the common neighbours of u and v are the apexes.
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.mark.fill(0);
            self.stamp = 1;
        }
        for &t in &self.around[v as usize] {
            for w in self.corners[t as usize] {
                self.mark[w as usize] = self.stamp;
            }
        }
        for &t in &self.around[u as usize] {
            for w in self.corners[t as usize] {
                if w != u && w != v && self.mark[w as usize] == self.stamp && !apexes.contains(&w) {
                    return None;
                }
            }
        }
        // Geometry of the triangles that move from v to u.
        for &t in &self.around[v as usize] {
            if dead.contains(&t) {
                continue;
            }
            let c = self.corners[t as usize];
            let old = c.map(|w| self.positions[w as usize]);
            let new = c.map(|w| self.positions[if w == v { u } else { w } as usize]);
            let (n_old, _) = normal_and_quality(old);
            let (n_new, q_new) = normal_and_quality(new);
            if q_new < MIN_QUALITY
                || dot3(n_old, n_new) < MIN_NORMAL_COSINE * norm3(n_old) * norm3(n_new)
            {
                return None;
            }
        }
        // Collapse.
        for &t in dead.iter().take(want) {
            self.alive[t as usize] = false;
            for w in self.corners[t as usize] {
                self.around[w as usize].retain(|&x| x != t);
            }
        }
        let moved = std::mem::take(&mut self.around[v as usize]);
        for &t in &moved {
            for w in self.corners[t as usize].iter_mut() {
                if *w == v {
                    *w = u;
                }
            }
            self.around[u as usize].push(t);
            changed.push(t);
        }
        self.removed[v as usize] = true;
        Some([dead[0], if want == 2 { dead[1] } else { u32::MAX }])
    }
}

/// Decimates a chart (oriented, manifold, with boundary) by half-edge collapses to at most
/// about `target` vertices (module docs; more where no more collapses are allowed).
///
/// In rounds: every vertex left proposes its shortest edge it may go along (a boundary vertex
/// only its boundary edges), the proposals are taken shortest first, and a collapse v → u
/// makes u, v and their neighbours off limits for the rest of the round, so that no collapse
/// of a round has its u or v next to another's (a fairly even coarsening, and independent
/// splits).
pub(crate) fn decimate(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    target: usize,
) -> Decimation {
    let n = positions.len();
    let mut around: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (t, c) in triangles.iter().enumerate() {
        for &w in c {
            around[w as usize].push(t as u32);
        }
    }
    // A directed edge a → b is on the boundary where no triangle has b → a.
    let mut boundary = vec![false; n];
    for c in triangles {
        for i in 0..3 {
            let (a, b) = (c[i], c[(i + 1) % 3]);
            let twin = around[b as usize].iter().any(|&t| {
                let d = triangles[t as usize];
                (0..3).any(|j| d[j] == b && d[(j + 1) % 3] == a)
            });
            if !twin {
                boundary[a as usize] = true;
                boundary[b as usize] = true;
            }
        }
    }
    let mut state = State {
        positions,
        corners: triangles.to_vec(),
        alive: vec![true; triangles.len()],
        removed: vec![false; n],
        boundary,
        around,
        mark: vec![0; n],
        stamp: 0,
    };
    let mut steps = Vec::new();
    let mut changed_ranges = Vec::new();
    let mut changed = Vec::new();
    let mut dead = Vec::new();
    let mut left = n;
    let mut busy = vec![u32::MAX; n];
    let mut proposals: Vec<(u64, u32, u32)> = Vec::with_capacity(n);
    let mut best = vec![(u64::MAX, u32::MAX); n];
    let mut rounds = Vec::new();
    for round in 0..u32::MAX {
        if left <= target {
            break;
        }
        // Every edge once per triangle side, in memory order: each vertex keeps its
        // shortest edge it may go along (a boundary vertex only a boundary edge).
        best.fill((u64::MAX, u32::MAX));
        for (t, c) in state.corners.iter().enumerate() {
            if !state.alive[t] {
                continue;
            }
            for i in 0..3 {
                let (a, b) = (c[i], c[(i + 1) % 3]);
                let k = length2(positions, a, b).to_bits();
                for (v, u) in [(a, b), (b, a)] {
                    if k < best[v as usize].0
                        && (!state.boundary[v as usize] || state.shared(v, u).1 == 1)
                    {
                        best[v as usize] = (k, u);
                    }
                }
            }
        }
        proposals.clear();
        proposals.extend(
            best.iter()
                .enumerate()
                .filter(|(_, b)| b.1 != u32::MAX)
                .map(|(v, &(k, u))| (k, v as u32, u)),
        );
        proposals.sort_unstable();
        let made = steps.len();
        rounds.push(made);
        for &(_, v, u) in &proposals {
            if left <= target {
                break;
            }
            if busy[v as usize] == round || busy[u as usize] == round {
                continue;
            }
            let start = changed.len() as u32;
            if let Some(d) = state.try_collapse(v, u, &mut changed) {
                steps.push([v, u]);
                changed_ranges.push([start, changed.len() as u32]);
                dead.push(d);
                left -= 1;
                busy[v as usize] = round;
                for &t in &state.around[u as usize] {
                    for w in state.corners[t as usize] {
                        busy[w as usize] = round;
                    }
                }
            }
        }
        if steps.len() == made {
            rounds.pop();
            break;
        }
    }
    Decimation {
        rounds,
        steps,
        changed_ranges,
        changed,
        dead,
        corners: state.corners,
        alive: state.alive,
        removed: state.removed,
        boundary: state.boundary,
    }
}

/// One of v's triangles during a split: J = q_v g_vᵀ + C (UV per length), A its 3D area.
struct Corner {
    g: [f64; 2],
    c: [[f64; 2]; 2],
    area: f64,
}

impl Corner {
    fn jacobian(&self, q: [f64; 2]) -> [[f64; 2]; 2] {
        let mut j = self.c;
        for (r, row) in j.iter_mut().enumerate() {
            row[0] += q[r] * self.g[0];
            row[1] += q[r] * self.g[1];
        }
        j
    }
}

fn det(j: [[f64; 2]; 2]) -> f64 {
    j[0][0] * j[1][1] - j[0][1] * j[1][0]
}

/// ‖J‖²_F.
fn frobenius2(j: [[f64; 2]; 2]) -> f64 {
    j[0][0] * j[0][0] + j[0][1] * j[0][1] + j[1][0] * j[1][0] + j[1][1] * j[1][1]
}

/// Every triangle of `corners` positive at q with a margin: det J > 1e-9 ‖J‖²_F (scale-free;
/// an isometry has 1/2), so that rounding cannot pass a degenerate place (a boundary vertex
/// with one triangle, whose neighbours' centre is on the segment between them).
fn positive_with_margin(corners: &[Corner], q: [f64; 2]) -> bool {
    corners.iter().all(|c| {
        let j = c.jacobian(q);
        det(j) > 1e-9 * frobenius2(j)
    })
}

/// Symmetric Dirichlet energy Σ A (‖J‖² + ‖J⁻¹‖²) of a vertex's triangles at its UV q, its
/// gradient and its Hessian (2×2, exact where positive definite, else without the β cross
/// terms, which leaves a positive definite matrix);
/// `None` where a triangle is not positive.
///
/// With f = ‖J‖² (1 + d⁻²), d = det J, and J = q gᵀ + C: ∂J/∂q_r = e_r gᵀ, so with
/// p_r = (row r of J)·g and s_r = (row r of cof J)·g = ∂d/∂q_r (constant: d is affine in q),
/// ∂f/∂q_r = α p_r − 2 ‖J‖² d⁻³ s_r and ∂²f/∂q_r∂q_s = α |g|² δ_rs + β (p_r s_s + s_r p_s)
/// + γ s_r s_s, where α = 2 (1 + d⁻²), β = −4 d⁻³, γ = 6 ‖J‖² d⁻⁴.
fn local_energy(corners: &[Corner], q: [f64; 2]) -> Option<(f64, [f64; 2], [[f64; 2]; 2])> {
    let mut e = 0.0;
    let mut g = [0.0; 2];
    let mut h = [[0.0; 2]; 2];
    let mut h_pos = [[0.0; 2]; 2];
    for c in corners {
        let j = c.jacobian(q);
        let d = det(j);
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let f2 = frobenius2(j);
        let inv_d = 1.0 / d;
        let inv_d2 = inv_d * inv_d;
        e += c.area * f2 * (1.0 + inv_d2);
        let p = [
            j[0][0] * c.g[0] + j[0][1] * c.g[1],
            j[1][0] * c.g[0] + j[1][1] * c.g[1],
        ];
        let sr = [
            j[1][1] * c.g[0] - j[1][0] * c.g[1],
            -j[0][1] * c.g[0] + j[0][0] * c.g[1],
        ];
        let alpha = 2.0 * (1.0 + inv_d2);
        let beta = -4.0 * inv_d2 * inv_d;
        let gamma = 6.0 * f2 * inv_d2 * inv_d2;
        let gg = c.g[0] * c.g[0] + c.g[1] * c.g[1];
        for r in 0..2 {
            g[r] += c.area * (alpha * p[r] - 2.0 * f2 * inv_d2 * inv_d * sr[r]);
            for k in 0..2 {
                let diag = if r == k { alpha * gg } else { 0.0 };
                let pos = diag + gamma * sr[r] * sr[k];
                h_pos[r][k] += c.area * pos;
                h[r][k] += c.area * (pos + beta * (p[r] * sr[k] + sr[r] * p[k]));
            }
        }
    }
    let pd = |m: [[f64; 2]; 2]| m[0][0] > 0.0 && m[0][0] * m[1][1] - m[0][1] * m[1][0] > 0.0;
    Some((e, g, if pd(h) { h } else { h_pos }))
}

/// The largest step s ≤ 1 along `dir` from q that keeps every triangle positive, times 0.9
/// (det J is affine in q).
fn step_bound(corners: &[Corner], q: [f64; 2], dir: [f64; 2]) -> f64 {
    let mut s: f64 = 1.0;
    for c in corners {
        let d0 = det(c.jacobian(q));
        let d1 = det(c.jacobian([q[0] + dir[0], q[1] + dir[1]]));
        // Affine along the line: d(s) = d0 + s (d1 − d0).
        if d1 < d0 {
            s = s.min(0.9 * d0 / (d0 - d1));
        }
    }
    s
}

/// A UV near `from` (where some triangles of `corners` may be degenerate) at which all are
/// positive: the centre `centre` of the neighbours where it is valid, else a point in the cone
/// of valid directions at `from`. `None` where rounding left none.
fn valid_start(corners: &[Corner], centre: [f64; 2], from: [f64; 2]) -> Option<[f64; 2]> {
    if corners.is_empty() {
        return None;
    }
    if positive_with_margin(corners, centre) {
        return Some(centre);
    }
    // Each triangle's det is affine in q, and those positive at `from` stay so for short
    // steps; the degenerate ones (det 0 at `from`) give the directions, the sum of their unit
    // gradients one inside all.
    let mut dir = [0.0; 2];
    for c in corners {
        let d0 = det(c.jacobian(from));
        let gx = det(c.jacobian([from[0] + 1.0, from[1]])) - d0;
        let gy = det(c.jacobian([from[0], from[1] + 1.0])) - d0;
        let len = gx.hypot(gy);
        // Degenerate at `from` by the margin of [`positive_with_margin`].
        if len > 0.0 && d0 <= 1e-9 * frobenius2(c.jacobian(from)) {
            dir[0] += gx / len;
            dir[1] += gy / len;
        }
    }
    let reach = distance(centre, from);
    let len = dir[0].hypot(dir[1]);
    if !(len > 0.0 && reach > 0.0) {
        return None;
    }
    let dir = [dir[0] / len * reach, dir[1] / len * reach];
    let mut s = 0.5;
    for _ in 0..60 {
        let p = [from[0] + s * dir[0], from[1] + s * dir[1]];
        if positive_with_margin(corners, p) {
            return Some(p);
        }
        s *= 0.5;
    }
    None
}

/// Damped Newton steps on [`local_energy`] from a valid q; every step is shortened to keep
/// each triangle positive and backtracked to lower the energy. `scale` is a length of the
/// neighbourhood (the stop test).
fn relax(corners: &[Corner], q: [f64; 2], scale: f64, steps: usize) -> [f64; 2] {
    descend(corners, q, scale, steps, |g, h| {
        let dd = h[0][0] * h[1][1] - h[0][1] * h[1][0];
        [
            -(h[1][1] * g[0] - h[0][1] * g[1]) / dd,
            -(h[0][0] * g[1] - h[1][0] * g[0]) / dd,
        ]
    })
}

/// [`relax`] restricted to the line q + s·`dir`: damped Newton steps on s (the energy's
/// gradient and Hessian along `dir`), each shortened to keep every triangle positive.
fn relax_along(
    corners: &[Corner],
    q: [f64; 2],
    dir: [f64; 2],
    scale: f64,
    steps: usize,
) -> [f64; 2] {
    descend(corners, q, scale, steps, |g, h| {
        let slope = g[0] * dir[0] + g[1] * dir[1];
        let curv = dir[0] * (h[0][0] * dir[0] + h[0][1] * dir[1])
            + dir[1] * (h[1][0] * dir[0] + h[1][1] * dir[1]);
        // A non-positive curvature gives a NaN or ascending step, which ends the descent.
        let t = if curv > 0.0 { -slope / curv } else { f64::NAN };
        [t * dir[0], t * dir[1]]
    })
}

/// Up to `steps` descent steps on [`local_energy`] from a valid q along the directions
/// `newton` gives for the gradient and Hessian there: each shortened to keep every triangle
/// positive and backtracked (Armijo) to lower the energy; it stops at the first direction
/// that does not descend, or a step shorter than 1e-8 · `scale`.
fn descend(
    corners: &[Corner],
    mut q: [f64; 2],
    scale: f64,
    steps: usize,
    newton: impl Fn([f64; 2], [[f64; 2]; 2]) -> [f64; 2],
) -> [f64; 2] {
    let Some((mut e, mut g, mut h)) = local_energy(corners, q) else {
        return q;
    };
    for _ in 0..steps {
        let dir = newton(g, h);
        let slope = g[0] * dir[0] + g[1] * dir[1];
        if slope.is_nan() || slope >= 0.0 {
            break;
        }
        let mut s = step_bound(corners, q, dir);
        let mut moved = false;
        for _ in 0..30 {
            let p = [q[0] + s * dir[0], q[1] + s * dir[1]];
            if let Some((ep, gp, hp)) = local_energy(corners, p)
                && ep <= e + 1e-4 * s * slope
            {
                (q, e, g, h) = (p, ep, gp, hp);
                moved = true;
                break;
            }
            s *= 0.5;
        }
        if !moved || s * dir[0].hypot(dir[1]) < 1e-8 * scale {
            break;
        }
    }
    q
}

/// A point of the open segment from `a` to `b` at which every triangle of `corners` is
/// positive (det J is affine along it): the middle of the interval where all are, `None`
/// where that interval is empty or rounding leaves its middle degenerate.
fn valid_on_segment(corners: &[Corner], a: [f64; 2], b: [f64; 2]) -> Option<[f64; 2]> {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for c in corners {
        let d0 = det(c.jacobian(a));
        let d1 = det(c.jacobian(b));
        if d0 > 0.0 && d1 < d0 {
            hi = hi.min(d0 / (d0 - d1));
        } else if d0 <= 0.0 {
            if d1 <= 0.0 {
                return None;
            }
            lo = lo.max(-d0 / (d1 - d0));
        }
    }
    if lo >= hi {
        return None;
    }
    let s = 0.5 * (lo + hi);
    let q = [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
    positive_with_margin(corners, q).then_some(q)
}

/// How the splits treat the chart's boundary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Boundary {
    /// Boundary vertices placed and relaxed as the others: the carried boundary follows the
    /// surface's, and may cross itself where the copy's boundary touched itself.
    Free,
    /// Boundary vertices on the copy's boundary where they can be: a new one on the copy's
    /// boundary edge it splits, relaxed along it, none moved afterwards. Where every boundary
    /// vertex is on the copy's polygon, a fold-free carried map of an injective copy's map is
    /// injective too. Two exceptions leave it: an ear (a boundary vertex whose one triangle has
    /// the copy's edge as its third side) sticks out of the edge, in its 3D shape, or, with
    /// `flat_ears`, by a hundredth of the edge; and a vertex whose fan no point of the edge
    /// makes positive goes on the edge's inner side (kept in that half-plane, not clear of
    /// every other part of the boundary). The caller checks the result for overlaps.
    OnCopy { flat_ears: bool },
}

/// A triangle's barycentric gradients and 3D area for its current corners (zero for a
/// degenerate one, which carries no energy and no constraint).
type Frame = ([[f64; 2]; 3], f64);

fn frame_of(positions: &[[f64; 3]], c: [u32; 3]) -> Frame {
    triangle_frame(c.map(|w| positions[w as usize])).unwrap_or(([[0.0; 2]; 3], 0.0))
}

/// The [`Corner`]s of vertex `v`'s triangles `tris` under the UVs `uv` gives, and the centre
/// of its neighbours' UVs. Any isometric frame of a triangle gives the same energy (J changes
/// by a rotation on the right), so each triangle keeps the frame of its stored corner order.
fn corners_of(
    v: u32,
    tris: &[u32],
    corners: &[[u32; 3]],
    frames: &[Frame],
    uv: impl Fn(u32) -> [f64; 2],
    out: &mut Vec<Corner>,
) -> [f64; 2] {
    out.clear();
    let mut centre = [0.0; 2];
    let mut n = 0.0;
    for &t in tris {
        let c = corners[t as usize];
        let (grad, area) = &frames[t as usize];
        if *area == 0.0 {
            continue;
        }
        let mut cm = [[0.0; 2]; 2];
        let mut gv = [0.0; 2];
        for (&corner, gi) in c.iter().zip(grad) {
            if corner == v {
                gv = *gi;
                continue;
            }
            let q = uv(corner);
            for r in 0..2 {
                cm[r][0] += q[r] * gi[0];
                cm[r][1] += q[r] * gi[1];
            }
            centre[0] += q[0];
            centre[1] += q[1];
            n += 1.0;
        }
        out.push(Corner {
            g: gv,
            c: cm,
            area: *area,
        });
    }
    if n > 0.0 {
        [centre[0] / n, centre[1] / n]
    } else {
        [f64::NAN; 2]
    }
}

/// Distance between two UVs.
fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1])).sqrt()
}

/// `uv` with vertex v at `qv` and u at `qu`.
fn with_pair(
    uv: &[[f64; 2]],
    (v, qv): (u32, [f64; 2]),
    (u, qu): (u32, [f64; 2]),
) -> impl Fn(u32) -> [f64; 2] + '_ {
    move |w| {
        if w == v {
            qv
        } else if w == u {
            qu
        } else {
            uv[w as usize]
        }
    }
}

/// The UVs of a split's two vertices: (the new one, the one it split from).
type Split = ([f64; 2], [f64; 2]);

/// The mesh during the splits: current corners, their frames and the triangles around each
/// vertex.
struct Level<'a> {
    positions: &'a [[f64; 3]],
    corners: Vec<[u32; 3]>,
    frames: Vec<Frame>,
    around: Vec<Vec<u32>>,
    /// The boundary vertices that stay on the copy's boundary ([`Boundary::OnCopy`]).
    pinned: Option<&'a [bool]>,
    /// Ears a hundredth of their edge high instead of in their 3D shape.
    flat_ears: bool,
}

impl Level<'_> {
    /// Vertex `w`'s UV after [`relax`] (`steps` Newton steps) among its triangles.
    fn relaxed(
        &self,
        w: u32,
        uv: impl Fn(u32) -> [f64; 2],
        local: &mut Vec<Corner>,
        steps: usize,
    ) -> [f64; 2] {
        let q = uv(w);
        let centre = corners_of(
            w,
            &self.around[w as usize],
            &self.corners,
            &self.frames,
            uv,
            local,
        );
        relax(local, q, distance(centre, q).max(1e-300), steps)
    }

    /// Whether `w` stays where it is ([`Boundary::OnCopy`]).
    fn is_pinned(&self, w: u32) -> bool {
        self.pinned.is_some_and(|p| p[w as usize])
    }

    /// v's other boundary neighbour than `u` (v on the boundary, its triangles given back):
    /// the one whose edge to v has one triangle.
    fn other_boundary_neighbour(&self, v: u32, u: u32) -> Option<u32> {
        let mut seen: Vec<(u32, u32)> = Vec::new();
        for &t in &self.around[v as usize] {
            for x in self.corners[t as usize] {
                if x != v {
                    match seen.iter_mut().find(|(y, _)| *y == x) {
                        Some((_, k)) => *k += 1,
                        None => seen.push((x, 1)),
                    }
                }
            }
        }
        seen.into_iter()
            .find(|&(x, k)| k == 1 && x != u)
            .map(|(x, _)| x)
    }

    /// A [`Corner`] whose determinant is positive exactly where v lies on the inner side of
    /// the copy's boundary edge from u to w (v's boundary neighbours, v split from u): v's
    /// triangle with w, (v, w, y), was (u, w, y) on the copy, and its corners with v read as u
    /// and y as v give the triangle (u, w, v) in that orientation. Its frame is that
    /// triangle's 3D one (only the sign of its determinant matters), its area 0 (no energy).
    fn inner_side(&self, v: u32, u: u32, w: u32, uv: &[[f64; 2]]) -> Result<Corner, String> {
        let t = self.around[v as usize]
            .iter()
            .copied()
            .find(|&t| self.corners[t as usize].contains(&w))
            .ok_or_else(|| format!("boundary vertex {v} has no triangle with {w}"))?;
        let (grad, area) = &self.frames[t as usize];
        if *area == 0.0 {
            return Err(format!("triangle {t} is degenerate in 3D"));
        }
        let mut corner = Corner {
            g: [0.0; 2],
            c: [[0.0; 2]; 2],
            area: 0.0,
        };
        for (&x, gi) in self.corners[t as usize].iter().zip(grad) {
            if x == v || x == w {
                let q = uv[if x == v { u } else { w } as usize];
                for (row, qr) in corner.c.iter_mut().zip(q) {
                    row[0] += qr * gi[0];
                    row[1] += qr * gi[1];
                }
            } else {
                corner.g = *gi;
            }
        }
        Ok(corner)
    }

    /// Split `v` from `u` (the topology already undone): v's place (module docs), then u and
    /// v relaxed `relax_u` times in turn (a pinned one not). Returns (UV of v, UV of u).
    fn split(
        &self,
        v: u32,
        u: u32,
        uv: &[[f64; 2]],
        local: &mut Vec<Corner>,
        relax_u: usize,
    ) -> Result<Split, String> {
        let from = uv[u as usize];
        let centre = corners_of(
            v,
            &self.around[v as usize],
            &self.corners,
            &self.frames,
            |w| uv[w as usize],
            local,
        );
        if self.is_pinned(v) {
            // On the copy's boundary edge from u to v's other boundary neighbour w, which v
            // was collapsed into: placed there, relaxed along it, and u left where it is.
            // Where no point of that edge makes v's fan positive (a fan not star-shaped from
            // it), v is placed as an interior vertex would be, off the edge.
            let w = self
                .other_boundary_neighbour(v, u)
                .ok_or_else(|| format!("boundary vertex {v} has no second boundary edge"))?;
            let to = uv[w as usize];
            if let Some(start) = valid_on_segment(local, from, to) {
                let along = [to[0] - from[0], to[1] - from[1]];
                let qv = relax_along(
                    local,
                    start,
                    along,
                    distance(from, to).max(1e-300),
                    SPLIT_NEWTON_STEPS,
                );
                return Ok((qv, from));
            }
            // It must then stay on the inner side of that edge, where the copy's triangle on
            // it lies: the triangle (u, w, v) in the orientation of the copy's triangle
            // (u, w, y) joins v's as one more constraint. An ear (v's one triangle is
            // (u, w, v), the copy's edge its third side) must stick out instead
            // ([`Boundary::OnCopy`]), and is not relaxed: that would push it further out.
            // (A fan of one triangle is (u, w, v): its two ends are u and w.)
            if self.around[v as usize].len() == 1 {
                let [pu, pw, pv] = [u, w, v].map(|x| self.positions[x as usize]);
                let base = sub3(pw, pu);
                let len2 = dot3(base, base);
                let (along, high) = if self.flat_ears || len2 == 0.0 {
                    (0.5, 0.01)
                } else {
                    let rel = sub3(pv, pu);
                    (dot3(rel, base) / len2, norm3(cross3(rel, base)) / len2)
                };
                let d = [to[0] - from[0], to[1] - from[1]];
                // The outward side is where the ear is positive.
                for side in [1.0, -1.0] {
                    let q = [
                        from[0] + along * d[0] - side * high * d[1],
                        from[1] + along * d[1] + side * high * d[0],
                    ];
                    if local.iter().all(|c| det(c.jacobian(q)) > 0.0) {
                        return Ok((q, from));
                    }
                }
                return Err(format!("no fold-free place for the ear vertex {v}"));
            }
            local.push(self.inner_side(v, u, w, uv)?);
            let start = valid_start(local, centre, from).ok_or_else(|| {
                format!("no fold-free place for boundary vertex {v} between {u} and {w}")
            })?;
            // Relaxed with that constraint as a barrier (it carries no energy).
            let qv = relax(
                local,
                start,
                distance(centre, from).max(1e-300),
                SPLIT_NEWTON_STEPS,
            );
            return Ok((qv, from));
        }
        let start = valid_start(local, centre, from)
            .ok_or_else(|| format!("no fold-free place for vertex {v} when split from {u}"))?;
        let mut qv = relax(
            local,
            start,
            distance(centre, from).max(1e-300),
            SPLIT_NEWTON_STEPS,
        );
        let mut qu = from;
        let relax_u = if self.is_pinned(u) { 0 } else { relax_u };
        for _ in 0..relax_u {
            qu = self.relaxed(
                u,
                with_pair(uv, (v, qv), (u, qu)),
                local,
                SPLIT_NEWTON_STEPS / 2,
            );
            qv = self.relaxed(
                v,
                with_pair(uv, (v, qv), (u, qu)),
                local,
                SPLIT_NEWTON_STEPS / 2,
            );
        }
        Ok((qv, qu))
    }

    /// Relaxes every vertex of `present` `times` times, Gauss–Seidel by colours: vertices of
    /// one colour share no triangle, so they move at once (in parallel) without folding.
    fn sweep(&self, present: &[u32], uv: &mut [[f64; 2]], times: usize, steps: usize) {
        use rayon::prelude::*;
        if times == 0 {
            return;
        }
        // Greedy colouring (at most 64 colours; a vertex of higher degree gets its own
        // sweep turn at the end).
        let mut colour = vec![u8::MAX; uv.len()];
        let mut classes: Vec<Vec<u32>> = Vec::new();
        for &w in present.iter().filter(|&&w| !self.is_pinned(w)) {
            let mut used: u64 = 0;
            for &t in &self.around[w as usize] {
                for x in self.corners[t as usize] {
                    let c = colour[x as usize];
                    if x != w && c < 64 {
                        used |= 1 << c;
                    }
                }
            }
            let c = (!used).trailing_zeros().min(64) as usize;
            if c < 64 {
                colour[w as usize] = c as u8;
            }
            if classes.len() <= c {
                classes.resize(c + 1, Vec::new());
            }
            classes[c].push(w);
        }
        let mut moved: Vec<[f64; 2]> = Vec::new();
        for _ in 0..times {
            for (c, class) in classes.iter().enumerate() {
                if c == 64 {
                    // Uncoloured: one at a time.
                    let mut local = Vec::new();
                    for &w in class {
                        let q = self.relaxed(w, |x| uv[x as usize], &mut local, steps);
                        uv[w as usize] = q;
                    }
                    continue;
                }
                let uv_ref = &*uv;
                class
                    .par_iter()
                    .map_init(Vec::new, |local, &w| {
                        self.relaxed(w, |x| uv_ref[x as usize], local, steps)
                    })
                    .collect_into_vec(&mut moved);
                for (&w, &q) in class.iter().zip(&moved) {
                    uv[w as usize] = q;
                }
            }
        }
    }
}

/// Undoes the collapses of `dec` in reverse order, giving every removed vertex a UV (module
/// docs). `uv` has one entry per fine vertex, set on the coarse ones (fold-free there); the
/// result is fold-free on the fine triangles. After each split the vertex it split from is
/// relaxed too; the splits of one round are placed in parallel. At the end every vertex is
/// relaxed `sweeps` times ([`Level::sweep`]). With [`Boundary::OnCopy`] the boundary
/// vertices are placed by the copy's boundary (see there) and relaxed only when placed.
/// Fails, naming the vertex, where rounding left no valid place.
pub(crate) fn prolong(
    dec: &Decimation,
    positions: &[[f64; 3]],
    uv: &mut [[f64; 2]],
    sweeps: usize,
    boundary: Boundary,
) -> Result<(), String> {
    use rayon::prelude::*;
    let n = positions.len();
    let corners = dec.corners.clone();
    let frames: Vec<Frame> = corners
        .par_iter()
        .map(|&c| frame_of(positions, c))
        .collect();
    let mut around: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (t, c) in corners.iter().enumerate() {
        if dec.alive[t] {
            for &w in c {
                around[w as usize].push(t as u32);
            }
        }
    }
    let mut level = Level {
        positions,
        corners,
        frames,
        around,
        pinned: matches!(boundary, Boundary::OnCopy { .. }).then_some(&dec.boundary[..]),
        flat_ears: boundary == Boundary::OnCopy { flat_ears: true },
    };
    let mut present: Vec<u32> = (0..n as u32)
        .filter(|&v| !dec.removed[v as usize])
        .collect();
    let mut placed: Vec<Result<Split, String>> = Vec::new();
    for r in (0..dec.rounds.len()).rev() {
        let first = dec.rounds[r];
        let end = dec.rounds.get(r + 1).copied().unwrap_or(dec.steps.len());
        // The topology, one split after the other (cheap; the lists of a common neighbour
        // may change in two splits).
        for k in (first..end).rev() {
            let [v, u] = dec.steps[k];
            let [c0, c1] = dec.changed_ranges[k];
            let changed = &dec.changed[c0 as usize..c1 as usize];
            for &t in changed {
                for w in level.corners[t as usize].iter_mut() {
                    if *w == u {
                        *w = v;
                    }
                }
                level.frames[t as usize] = frame_of(level.positions, level.corners[t as usize]);
            }
            level.around[u as usize].retain(|t| !changed.contains(t));
            level.around[v as usize].extend_from_slice(changed);
            for t in dec.dead[k] {
                if t != u32::MAX {
                    for w in level.corners[t as usize] {
                        level.around[w as usize].push(t);
                    }
                }
            }
        }
        // The places, in parallel: a split writes its u and v and reads their neighbours, and
        // no split's u or v neighbours another's.
        let uv_ref = &*uv;
        let level_ref = &level;
        dec.steps[first..end]
            .par_iter()
            .map_init(Vec::new, |local, &[v, u]| {
                level_ref.split(v, u, uv_ref, local, SPLIT_RELAX_ROUNDS)
            })
            .collect_into_vec(&mut placed);
        for (&[v, u], p) in dec.steps[first..end].iter().zip(placed.drain(..)) {
            let (qv, qu) = p?;
            uv[v as usize] = qv;
            uv[u as usize] = qu;
            present.push(v);
        }
    }
    level.sweep(&present, uv, sweeps, SWEEP_NEWTON_STEPS);
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::collections::HashSet;

    use super::*;
    use crate::geom::twice_signed_area_uv;
    use crate::mesh::{Topology, TriMesh};
    use crate::metrics::distortion;
    use crate::shapes::flat_irregular;

    /// V − E + F of a triangle list.
    fn euler(n_vertices: usize, triangles: &[[u32; 3]]) -> i64 {
        let edges: HashSet<(u32, u32)> = triangles
            .iter()
            .flat_map(|t| (0..3).map(move |i| (t[i].min(t[(i + 1) % 3]), t[i].max(t[(i + 1) % 3]))))
            .collect();
        n_vertices as i64 - edges.len() as i64 + triangles.len() as i64
    }

    #[test]
    fn decimation_keeps_the_disk_and_its_holes() {
        for holes in [0, 3] {
            let mesh = flat_irregular(90, 90, holes, 7);
            let n = mesh.n_vertices();
            let dec = decimate(&mesh.positions, &mesh.triangles, n / 10);
            let (kept, triangles) = dec.coarse();
            assert_eq!(kept.len(), dec.n_coarse());
            assert!(
                kept.len() <= n / 10 + n / 100,
                "{} of {n} vertices left",
                kept.len()
            );
            let coarse = TriMesh {
                positions: kept.iter().map(|&v| mesh.positions[v as usize]).collect(),
                triangles,
            };
            let topo = Topology::build(&coarse).expect("the copy is an oriented manifold");
            assert_eq!(topo.boundary_loops().len(), 1 + holes);
            assert_eq!(
                euler(coarse.n_vertices(), &coarse.triangles),
                1 - holes as i64
            );
            // Planar and counter-clockwise: every triangle keeps its orientation (the normal
            // test) and a fair shape (the quality bound).
            for t in &coarse.triangles {
                let p = t.map(|v| coarse.positions[v as usize]);
                let (normal, quality) = normal_and_quality(p);
                assert!(
                    normal[2] > 0.0 && quality >= MIN_QUALITY,
                    "{t:?}: {normal:?} {quality}"
                );
            }
        }
    }

    /// `mesh` decimated to `target` vertices, its kept vertices, and a UV per vertex: the
    /// kept ones at their orthographic projection (x, y), the others NaN (for the splits).
    fn orthographic_copy(mesh: &TriMesh, target: usize) -> (Decimation, Vec<u32>, Vec<[f64; 2]>) {
        let dec = decimate(&mesh.positions, &mesh.triangles, target);
        let (kept, _) = dec.coarse();
        let mut uv = vec![[f64::NAN; 2]; mesh.n_vertices()];
        for &v in &kept {
            let p = mesh.positions[v as usize];
            uv[v as usize] = [p[0], p[1]];
        }
        (dec, kept, uv)
    }

    /// Every triangle of `mesh` positive under `uv`.
    fn assert_fold_free(mesh: &TriMesh, uv: &[[f64; 2]]) {
        for t in &mesh.triangles {
            assert!(
                twice_signed_area_uv(&t.map(|v| uv[v as usize])) > 0.0,
                "{t:?} folds"
            );
        }
    }

    #[test]
    fn the_splits_carry_an_exact_coarse_map_back_fold_free_and_near_the_identity() {
        // A flat mesh: its identity UV is the optimum on every level, so the carried map must
        // come back near it.
        let mesh = flat_irregular(90, 90, 2, 11);
        let (dec, _, mut uv) = orthographic_copy(&mesh, mesh.n_vertices() / 16);
        prolong(&dec, &mesh.positions, &mut uv, 2, Boundary::Free).unwrap();
        assert_fold_free(&mesh, &uv);
        let d = distortion(&mesh.positions, &mesh.triangles, &uv, &mesh.triangles);
        assert!(d.l2 < 1.01 && d.linf < 1.5, "L² {} L∞ {}", d.l2, d.linf);
        let far = uv
            .iter()
            .zip(&mesh.positions)
            .map(|(q, p)| distance(*q, [p[0], p[1]]))
            .fold(0.0, f64::max);
        // The lattice spacing is 1/90.
        assert!(far < 0.5 / 90.0, "a vertex lies {far} from its place");
    }

    #[test]
    fn splits_on_the_copys_boundary_keep_every_boundary_vertex_on_its_polygon() {
        // A curved chart (a cap), its copy mapped by the copy's own orthographic projection:
        // carried with the boundary on the copy's, every fine boundary vertex lies on a copy
        // boundary edge, and the map is fold-free and overlap-free.
        let mesh = crate::shapes::spherical_cap(1.0, 1.2, 40);
        let (dec, kept, mut uv) = orthographic_copy(&mesh, mesh.n_vertices() / 8);
        let (_, coarse_triangles) = dec.coarse();
        let polygon: Vec<[[f64; 2]; 2]> = super::super::scaffold::boundary_edges(&coarse_triangles)
            .iter()
            .map(|e| e.map(|c| uv[kept[c as usize] as usize]))
            .collect();
        prolong(
            &dec,
            &mesh.positions,
            &mut uv,
            2,
            Boundary::OnCopy { flat_ears: false },
        )
        .unwrap();
        assert_fold_free(&mesh, &uv);
        let on_polygon = |q: [f64; 2]| {
            polygon
                .iter()
                .map(|[a, b]| {
                    let d = [b[0] - a[0], b[1] - a[1]];
                    let s = (((q[0] - a[0]) * d[0] + (q[1] - a[1]) * d[1])
                        / (d[0] * d[0] + d[1] * d[1]))
                        .clamp(0.0, 1.0);
                    distance(q, [a[0] + s * d[0], a[1] + s * d[1]])
                })
                .fold(f64::INFINITY, f64::min)
        };
        let fine_boundary = super::super::scaffold::boundary_edges(&mesh.triangles);
        assert!(fine_boundary.len() > polygon.len());
        for e in &fine_boundary {
            let off = on_polygon(uv[e[0] as usize]);
            assert!(
                off < 1e-12,
                "boundary vertex {} is {off} off the copy's boundary",
                e[0]
            );
        }
        let o = crate::metrics::overlaps(&uv, &mesh.triangles);
        assert_eq!((o.overlapping_pairs, o.boundary_intersections), (0, 0));
        let d = distortion(&mesh.positions, &mesh.triangles, &uv, &mesh.triangles);
        assert!(d.l2 < 1.2, "L² {}", d.l2);
    }

    #[test]
    fn a_split_finds_a_fold_free_place_where_its_neighbours_centre_folds() {
        // v split from u at the origin: wings (u, v, a) and (v, u, b), degenerate at v = u,
        // and v's own triangles (v, b, c), (v, c, a), positive there.
        let positions = [
            [0.0, 0.0, 0.0],  // u
            [0.5, 0.0, 0.0],  // v
            [0.5, 1.0, 0.0],  // a
            [0.5, -1.0, 0.0], // b
            [1.5, 0.0, 0.0],  // c
        ];
        let corners = vec![[0, 1, 2], [1, 0, 3], [1, 3, 4], [1, 4, 2]];
        let frames: Vec<Frame> = corners.iter().map(|&c| frame_of(&positions, c)).collect();
        let mut uv: Vec<[f64; 2]> = positions.iter().map(|p| [p[0], p[1]]).collect();
        uv[1] = uv[0];
        let mut local = Vec::new();
        corners_of(
            1,
            &[0, 1, 2, 3],
            &corners,
            &frames,
            |w| uv[w as usize],
            &mut local,
        );
        assert_eq!(local.len(), 4);
        // A centre behind u folds the wings: the start comes from the cone at u.
        let folding_centre = [-1.0, 0.0];
        assert!(local.iter().any(|c| det(c.jacobian(folding_centre)) <= 0.0));
        let start = valid_start(&local, folding_centre, uv[0]).expect("a place in the cone");
        assert!(
            local.iter().all(|c| det(c.jacobian(start)) > 0.0),
            "{start:?}"
        );
        // Relaxed, v goes back near its isometric place (0.5, 0).
        let q = relax(&local, start, 1.0, 50);
        assert!(local.iter().all(|c| det(c.jacobian(q)) > 0.0));
        assert!(distance(q, [0.5, 0.0]) < 1e-3, "relaxed to {q:?}");
    }
}
