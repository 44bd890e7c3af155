//! A guaranteed fold-free start: Tutte's embedding (Tutte 1963; Floater 1997 for meshes).
//!
//! The longest boundary loop (by 3D length) goes to a circle of the same circumference, its
//! vertices placed by arc length in loop order (with 10% of the circle shared out evenly where
//! a boundary edge is shorter than 1% of the mean) (counter-clockwise, since loops run with the
//! surface on their left). Every other loop (a hole) is filled with a virtual fan: one virtual
//! vertex joined to each of the hole's vertices, which makes the chart a topological disk. Every
//! vertex not on the outer loop — virtual ones included — is then the weighted average of its
//! neighbours, Σ_j w_ij (x_j − x_i) = 0, with symmetric positive weights: by Floater's
//! generalisation of Tutte's theorem (Floater 2003, "One-to-one piecewise linear mappings over
//! triangulations") this embedding of a 3-connected planar triangulation with a convex outer
//! face has no flipped or degenerate triangle, whatever the positive weights. The virtual
//! vertices and faces are dropped afterwards, leaving the holes open, and the boundary is freed
//! by the refinement that follows.
//!
//! The weights (dimensionless) are those of the harmonic map where they are positive, the
//! cotangent weights w_ij = ½ (cot α_ij + cot β_ij) (α, β the 3D angles opposite edge ij),
//! clamped from below to 1% of their mean |w| so that every weight is positive; the virtual
//! fans' edges get 1% of that mean, so that a hole keeps close to the natural (free) boundary of
//! the harmonic map instead of being pulled shut. Against uniform weights the refinement that
//! follows needs fewer iterations on most shared meshes (docs/method.md, "The fold-free
//! refinement", has the measurements).
//!
//! The linear system (the weighted graph Laplacian restricted to the free vertices) is
//! symmetric positive definite and solved by one sparse Cholesky factorization with two
//! right-hand sides.

use faer::Mat;
use faer::sparse::{SparseColMat, SymbolicSparseColMat};

use crate::Error;
use crate::align::factor::{Factor, Symbolic};
use crate::geom::{cross3, dot3, norm3, sub3};

fn length(positions: &[[f64; 3]], a: u32, b: u32) -> f64 {
    norm3(sub3(positions[a as usize], positions[b as usize]))
}

/// The loop the Tutte start pins to a circle: the longest by 3D length (the smallest index
/// among equal lengths). `None` without loops.
pub fn outer_loop(positions: &[[f64; 3]], loops: &[Vec<u32>]) -> Option<usize> {
    let loop_length = |lp: &Vec<u32>| -> f64 {
        (0..lp.len())
            .map(|i| length(positions, lp[i], lp[(i + 1) % lp.len()]))
            .sum()
    };
    (0..loops.len()).max_by(|&a, &b| {
        loop_length(&loops[a])
            .total_cmp(&loop_length(&loops[b]))
            .then(b.cmp(&a))
    })
}

/// Weight of each directed edge of `edges` (sorted, deduplicated, both directions present;
/// vertex a's edges at `adj_ptr[a]..adj_ptr[a + 1]`): the clamped cotangent weight for a mesh
/// edge, the hub weight for an edge to a virtual vertex (index ≥ `n`); see the module docs.
fn edge_weights(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    edges: &[(u32, u32)],
    adj_ptr: &[usize],
    n: usize,
) -> Vec<f64> {
    let mut weight = vec![0.0; edges.len()];
    let slot = |a: u32, b: u32| {
        let (start, end) = (adj_ptr[a as usize], adj_ptr[a as usize + 1]);
        start
            + edges[start..end]
                .binary_search(&(a, b))
                .expect("every mesh edge is listed")
    };
    for t in triangles {
        for k in 0..3 {
            // The corner c opposite edge ab.
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let pc = positions[c as usize];
            let (u, v) = (
                sub3(positions[a as usize], pc),
                sub3(positions[b as usize], pc),
            );
            let sine = norm3(cross3(u, v));
            let cot = if sine > 0.0 { dot3(u, v) / sine } else { 0.0 };
            if cot.is_finite() {
                weight[slot(a, b)] += 0.5 * cot;
                weight[slot(b, a)] += 0.5 * cot;
            }
        }
    }
    let mesh = |e: &(u32, u32)| (e.0 as usize) < n && (e.1 as usize) < n;
    let (sum, count) = edges
        .iter()
        .zip(&weight)
        .filter(|(e, _)| mesh(e))
        .fold((0.0, 0usize), |(s, c), (_, w)| (s + w.abs(), c + 1));
    let mean = if count > 0 && sum > 0.0 {
        sum / count as f64
    } else {
        1.0
    };
    for (e, w) in edges.iter().zip(weight.iter_mut()) {
        *w = if mesh(e) {
            w.max(CLAMP * mean)
        } else {
            HUB * mean
        };
    }
    weight
}

/// Where each vertex's edges start in `edges` (sorted by first vertex), and the end.
fn offsets(edges: &[(u32, u32)], n_total: usize) -> Vec<usize> {
    let mut ptr = vec![0usize; n_total + 1];
    for &(a, _) in edges {
        ptr[a as usize + 1] += 1;
    }
    for i in 0..n_total {
        ptr[i + 1] += ptr[i];
    }
    ptr
}

/// Both directions of every mesh edge and of every extra edge in `fans`, sorted, without
/// repeats.
fn directed_edges(triangles: &[[u32; 3]], fans: &[(u32, u32)]) -> Vec<(u32, u32)> {
    let mut edges: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| (0..3).flat_map(move |k| [(t[k], t[(k + 1) % 3]), (t[(k + 1) % 3], t[k])]))
        .chain(fans.iter().flat_map(|&(a, b)| [(a, b), (b, a)]))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// Floor of a cotangent weight, relative to the mean |w| (see the module docs).
const CLAMP: f64 = 0.01;
/// Weight of a virtual fan's edges, relative to the mean |w| (see the module docs).
const HUB: f64 = 0.01;

/// Tutte embedding of a chart with at least one boundary loop. Returns one UV per vertex.
pub fn tutte_embedding(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    loops: &[Vec<u32>],
) -> Result<Vec<[f64; 2]>, Error> {
    let n = positions.len();
    let loop_length = |lp: &Vec<u32>| -> f64 {
        (0..lp.len())
            .map(|i| length(positions, lp[i], lp[(i + 1) % lp.len()]))
            .sum()
    };
    let outer = outer_loop(positions, loops)
        .ok_or_else(|| Error::Invariant("Tutte embedding of a chart without boundary".into()))?;
    // Graph edges: mesh edges plus the virtual fans of the holes (one hub vertex each).
    let mut fans = Vec::new();
    let mut n_total = n;
    for (l, lp) in loops.iter().enumerate() {
        if l == outer {
            continue;
        }
        let hub = n_total as u32;
        n_total += 1;
        fans.extend(lp.iter().map(|&v| (hub, v)));
    }
    let edges = directed_edges(triangles, &fans);
    let adj_ptr = offsets(&edges, n_total);
    let weight = edge_weights(positions, triangles, &edges, &adj_ptr, n);
    // Fixed outer loop on the circle of the same circumference.
    let mut fixed: Vec<Option<[f64; 2]>> = vec![None; n_total];
    let lp = &loops[outer];
    let total = loop_length(lp);
    let radius = total / std::f64::consts::TAU;
    // Arc length, except where a boundary edge is shorter than 1% of the mean: then 10% of
    // the circle is shared out evenly, so that no edge gets less than 0.1/n of it. A boundary
    // triangle whose corners are all on the circle spans about (arc)³ of it, so on arc length
    // alone a tiny boundary edge (a seam run through the slit of a dropped zero-area face, as
    // on 42400-IDGH.stl) can leave it below the zero-area tolerance of the metrics (1e-14 of
    // the total).
    let m = lp.len();
    let edge = |i: usize| length(positions, lp[i], lp[(i + 1) % m]);
    let shortest = (0..m).map(edge).fold(f64::INFINITY, f64::min);
    let even = if shortest < 0.01 * total / m as f64 {
        0.1
    } else {
        0.0
    };
    let mut s = 0.0;
    for i in 0..m {
        let angle = std::f64::consts::TAU * ((1.0 - even) * s / total + even * i as f64 / m as f64);
        fixed[lp[i] as usize] = Some([radius * angle.cos(), radius * angle.sin()]);
        s += edge(i);
    }
    // Free vertices get consecutive indices.
    let mut index = vec![u32::MAX; n_total];
    let mut free = Vec::new();
    for v in 0..n_total {
        if fixed[v].is_none() {
            index[v] = free.len() as u32;
            free.push(v);
        }
    }
    let mut uv: Vec<[f64; 2]> = (0..n).map(|v| fixed[v].unwrap_or([0.0, 0.0])).collect();
    if free.is_empty() {
        return Ok(uv);
    }
    let m = free.len();
    let mut col_ptr = vec![0u32];
    let mut rows = Vec::new();
    let mut vals = Vec::new();
    let mut rhs = Mat::<f64>::zeros(m, 2);
    for (k, &v) in free.iter().enumerate() {
        let nbrs = &edges[adj_ptr[v]..adj_ptr[v + 1]];
        let ws = &weight[adj_ptr[v]..adj_ptr[v + 1]];
        let mut col: Vec<(u32, f64)> = vec![(k as u32, ws.iter().sum())];
        for (&(_, w), &wt) in nbrs.iter().zip(ws) {
            match fixed[w as usize] {
                Some(p) => {
                    rhs[(k, 0)] += wt * p[0];
                    rhs[(k, 1)] += wt * p[1];
                }
                None if index[w as usize] as usize > k => col.push((index[w as usize], -wt)),
                None => {}
            }
        }
        col.sort_unstable_by_key(|e| e.0);
        rows.extend(col.iter().map(|e| e.0));
        vals.extend(col.iter().map(|e| e.1));
        col_ptr.push(rows.len() as u32);
    }
    let symbolic = SymbolicSparseColMat::new_checked(m, m, col_ptr, None, rows);
    let laplacian = SparseColMat::new(symbolic, vals);
    let analysis = Symbolic::analyze(&laplacian)?;
    let factor = Factor::new(&analysis, &laplacian, faer::Par::Seq)?;
    factor.solve_in_place(rhs.as_mut());
    for (k, &v) in free.iter().enumerate() {
        if v < n {
            uv[v] = [rhs[(k, 0)], rhs[(k, 1)]];
        }
    }
    Ok(uv)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An equilateral lattice of `k`×`k` vertices (unit edges, rows offset by half an edge):
    /// every angle 60°, so every cotangent weight is positive.
    fn lattice(k: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let h = 3f64.sqrt() / 2.0;
        let positions: Vec<[f64; 3]> = (0..k * k)
            .map(|i| {
                let (r, c) = (i / k, i % k);
                [c as f64 + 0.5 * (r % 2) as f64, r as f64 * h, 0.0]
            })
            .collect();
        let id = |r: usize, c: usize| (r * k + c) as u32;
        let mut triangles = Vec::new();
        for r in 0..k - 1 {
            for c in 0..k - 1 {
                if r % 2 == 0 {
                    triangles.push([id(r, c), id(r, c + 1), id(r + 1, c)]);
                    triangles.push([id(r, c + 1), id(r + 1, c + 1), id(r + 1, c)]);
                } else {
                    triangles.push([id(r, c), id(r + 1, c + 1), id(r + 1, c)]);
                    triangles.push([id(r, c), id(r, c + 1), id(r + 1, c + 1)]);
                }
            }
        }
        (positions, triangles)
    }

    /// The directed edges (mesh and `fans`) and their weights, `n_total` graph vertices.
    fn weights(
        positions: &[[f64; 3]],
        triangles: &[[u32; 3]],
        fans: &[(u32, u32)],
        n_total: usize,
    ) -> (Vec<(u32, u32)>, Vec<f64>) {
        let edges = directed_edges(triangles, fans);
        let w = edge_weights(
            positions,
            triangles,
            &edges,
            &offsets(&edges, n_total),
            positions.len(),
        );
        (edges, w)
    }

    fn signed_area(uv: &[[f64; 2]], t: &[u32; 3]) -> f64 {
        crate::geom::signed_area_uv(t.map(|v| uv[v as usize]))
    }

    #[test]
    fn cotangent_weights_have_linear_precision_on_a_flat_delaunay_mesh() {
        let (positions, triangles) = lattice(9);
        let (edges, w) = weights(&positions, &triangles, &[], positions.len());
        let cot60 = 1.0 / 3f64.sqrt();
        let mut interior = 0;
        for v in 0..positions.len() as u32 {
            let around: Vec<usize> = (0..edges.len()).filter(|&e| edges[e].0 == v).collect();
            if around.len() != 6 {
                continue; // on the boundary
            }
            interior += 1;
            let mut sum = [0.0, 0.0];
            for &e in &around {
                // Two 60° angles face every interior edge: ½ (cot 60° + cot 60°).
                assert!((w[e] - cot60).abs() < 1e-12, "{}", w[e]);
                let (p, q) = (positions[v as usize], positions[edges[e].1 as usize]);
                sum = [sum[0] + w[e] * (q[0] - p[0]), sum[1] + w[e] * (q[1] - p[1])];
            }
            assert!(sum[0].abs() < 1e-12 && sum[1].abs() < 1e-12, "{sum:?}");
        }
        assert!(interior > 30, "{interior}");
    }

    #[test]
    fn negative_cotangents_are_floored_and_the_start_stays_fold_free() {
        let (mut positions, triangles) = lattice(9);
        // Squash the middle rows towards each other: angles of ~150° face some edges, whose
        // cotangent weights turn negative (an unclamped harmonic map could fold there).
        let h = 3f64.sqrt() / 2.0;
        for p in positions.iter_mut() {
            let r = (p[1] / h).round();
            if r >= 4.0 {
                p[1] -= 0.8 * h;
            }
        }
        let (_, w) = weights(&positions, &triangles, &[], positions.len());
        let mean = w.iter().sum::<f64>() / w.len() as f64;
        assert!(w.iter().all(|&x| x > 0.0));
        let floored = w
            .iter()
            .filter(|&&x| (x - CLAMP * w[0].max(mean)).abs() < 0.5 * x)
            .count();
        assert!(floored > 0, "no weight was floored: {w:?}");
        // The boundary loop of the lattice, counter-clockwise.
        let k = 9u32;
        let mut lp: Vec<u32> = (0..k).collect();
        lp.extend((1..k).map(|r| r * k + k - 1));
        lp.extend((0..k - 1).rev().map(|c| (k - 1) * k + c));
        lp.extend((1..k - 1).rev().map(|r| r * k));
        let uv = tutte_embedding(&positions, &triangles, &[lp]).unwrap();
        let areas: Vec<f64> = triangles.iter().map(|t| signed_area(&uv, t)).collect();
        assert!(
            areas.iter().all(|&a| a > 0.0),
            "{:?}",
            areas.iter().copied().fold(f64::INFINITY, f64::min)
        );
    }

    #[test]
    fn virtual_fan_edges_get_a_small_share_of_the_mean_weight() {
        let (positions, triangles) = lattice(5);
        let n = positions.len();
        // A virtual hub joined to the first row.
        let hubs: Vec<(u32, u32)> = (0..5).map(|c| (c, n as u32)).collect();
        let (edges, w) = weights(&positions, &triangles, &hubs, n + 1);
        let mesh: Vec<f64> = edges
            .iter()
            .zip(&w)
            .filter(|(e, _)| (e.0 as usize) < n && (e.1 as usize) < n)
            .map(|(_, &x)| x)
            .collect();
        let mean = mesh.iter().sum::<f64>() / mesh.len() as f64;
        for (e, &x) in edges.iter().zip(&w) {
            if e.0 as usize == n || e.1 as usize == n {
                assert!((x - HUB * mean).abs() < 1e-15 * mean, "{x} against {mean}");
            }
        }
    }
}
