//! Splitting a piece of surface in two along its creases: variational shape approximation with
//! two normal proxies (Cohen-Steiner, Alliez, Desbrun 2004, "Variational shape approximation",
//! the L^{2,1} metric).
//!
//! Each triangle t (unit normal n_t, area a_t) goes to the proxy k ∈ {0, 1} of the two whose
//! error E(t, k) = a_t ‖n_t − N_k‖² is met first by a flood fill from the two seeds in order of
//! increasing error (Lloyd's partition step as VSA does it, so each side is edge-connected);
//! then each proxy normal is refitted, N_k = Σ_{t∈k} a_t n_t / ‖·‖, each seed moved to its
//! side's triangle of least error, and the partition repeated until it no longer changes (at
//! most [`LLOYD_ITERATIONS`] rounds). The sides' border then runs where the normal turns most
//! between two nearly flat regions: along sharp and concave creases where there are any, and
//! across the middle of a smoothly curved piece (a sphere falls into two hemispheres, a tube
//! into two half tubes), which is where a cut lowers the flattening's distortion most.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::cut::graph::{EdgeGraph, NONE};
use crate::mesh::TriMesh;

/// Partition rounds of the Lloyd iteration at most (it stops earlier where a round changes no
/// triangle's side; a handful suffices in practice, the bound keeps every call finite).
pub const LLOYD_ITERATIONS: usize = 8;

/// Rounds of border smoothing at most (see [`split_by_normals`]).
pub const SMOOTHING_ROUNDS: usize = 16;

/// Unit normal and area of each triangle (a zero-area triangle gets a zero normal and area).
fn normals_and_areas(mesh: &TriMesh) -> (Vec<[f64; 3]>, Vec<f64>) {
    mesh.triangles
        .iter()
        .map(|t| {
            let [p, q, r] = t.map(|v| mesh.positions[v as usize]);
            let (e1, e2) = (
                [q[0] - p[0], q[1] - p[1], q[2] - p[2]],
                [r[0] - p[0], r[1] - p[1], r[2] - p[2]],
            );
            let c = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let len = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            if len > 0.0 && len.is_finite() {
                ([c[0] / len, c[1] / len, c[2] / len], 0.5 * len)
            } else {
                ([0.0; 3], 0.0)
            }
        })
        .unzip()
}

/// |Σ a_t n_t| / Σ a_t over the triangles of `mesh`: 1 where all normals agree, 0 on a
/// closed surface (0 for a mesh without area).
pub fn normal_agreement(mesh: &TriMesh) -> f64 {
    let (normals, areas) = normals_and_areas(mesh);
    let total: f64 = areas.iter().sum();
    let mut s = [0.0; 3];
    for (n, a) in normals.iter().zip(&areas) {
        for i in 0..3 {
            s[i] += a * n[i];
        }
    }
    if total > 0.0 {
        dot(s, s).sqrt() / total
    } else {
        0.0
    }
}

/// The unit eigenvector of the largest eigenvalue of the symmetric 3×3 matrix `c` (positive
/// semi-definite), by power iteration from each coordinate axis (the best of the three after
/// 64 steps: deterministic, and never stuck orthogonal to the answer); `None` for c = 0.
fn principal_direction(c: [[f64; 3]; 3]) -> Option<[f64; 3]> {
    let apply = |v: [f64; 3]| [0, 1, 2].map(|i| c[i][0] * v[0] + c[i][1] * v[1] + c[i][2] * v[2]);
    let mut best: Option<([f64; 3], f64)> = None;
    for axis in 0..3 {
        let mut v = [0.0; 3];
        v[axis] = 1.0;
        for _ in 0..64 {
            let w = apply(v);
            let len = dot(w, w).sqrt();
            if !(len > 0.0 && len.is_finite()) {
                break;
            }
            v = w.map(|x| x / len);
        }
        let rayleigh = dot(v, apply(v));
        if rayleigh > 0.0 && best.is_none_or(|(_, r)| rayleigh > r) {
            best = Some((v, rayleigh));
        }
    }
    best.map(|(v, _)| v)
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The area-weighted mean of the normals of the triangles of `side == k`, normalised; `None`
/// where it vanishes (no triangle, or normals that cancel out).
fn proxy(normals: &[[f64; 3]], areas: &[f64], side: &[u8], k: u8) -> Option<[f64; 3]> {
    let mut s = [0.0; 3];
    for ((n, &a), _) in normals
        .iter()
        .zip(areas)
        .zip(side)
        .filter(|(_, s)| **s == k)
    {
        for i in 0..3 {
            s[i] += a * n[i];
        }
    }
    let len = dot(s, s).sqrt();
    (len > 0.0 && len.is_finite()).then(|| s.map(|x| x / len))
}

/// A flood-fill candidate: triangle `t` for proxy `k` at error `e`, popped smallest error
/// first (ties: smaller triangle, then proxy: deterministic).
#[derive(PartialEq)]
struct Candidate {
    e: f64,
    t: u32,
    k: u8,
}

impl Eq for Candidate {}

impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .e
            .total_cmp(&self.e)
            .then(other.t.cmp(&self.t))
            .then(other.k.cmp(&self.k))
    }
}

impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Splits the triangles of `mesh` (edge-connected, edge-manifold; `graph` its edge graph) into
/// two sides by the two-proxy variational shape approximation of the module documentation,
/// then smooths the border between them (a triangle with two or more neighbours on the other
/// side goes over, at most [`SMOOTHING_ROUNDS`] rounds).
/// Returns each triangle's side (`false`/`true`), or `None` where it finds no split into two
/// non-empty sides (fewer than two triangles, every normal the same or zero, a side emptied by
/// the Lloyd rounds or the smoothing, or a side's normals cancelling out).
pub fn split_by_normals(mesh: &TriMesh, graph: &EdgeGraph) -> Option<Vec<bool>> {
    let n_t = mesh.n_triangles();
    if n_t < 2 {
        return None;
    }
    let (normals, areas) = normals_and_areas(mesh);
    // Triangle adjacency across interior edges, as CSR.
    let mut start = vec![0u32; n_t + 1];
    for f in graph.faces.iter().filter(|f| f[1] != NONE) {
        start[f[0] as usize + 1] += 1;
        start[f[1] as usize + 1] += 1;
    }
    for t in 0..n_t {
        start[t + 1] += start[t];
    }
    let mut fill = start.clone();
    let mut adjacent = vec![0u32; start[n_t] as usize];
    for f in graph.faces.iter().filter(|f| f[1] != NONE) {
        for (a, b) in [(f[0], f[1]), (f[1], f[0])] {
            adjacent[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
        }
    }
    let neighbours = |t: u32| &adjacent[start[t as usize] as usize..start[t as usize + 1] as usize];

    // Start: the normals split across their area-weighted principal direction e (the
    // largest eigenvector of Σ a_t (n_t − m)(n_t − m)ᵀ, m the mean normal): each proxy the
    // mean normal of one side of it, each seed the triangle its proxy fits best. Weighting by
    // area keeps a few slivers with stray normals from drawing a proxy to themselves.
    let total: f64 = areas.iter().sum();
    if total.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let mut m = [0.0; 3];
    for (n, a) in normals.iter().zip(&areas) {
        for i in 0..3 {
            m[i] += a * n[i] / total;
        }
    }
    let mut c = [[0.0; 3]; 3];
    for (n, a) in normals.iter().zip(&areas) {
        let d = [n[0] - m[0], n[1] - m[1], n[2] - m[2]];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] += a * d[i] * d[j];
            }
        }
    }
    let e = principal_direction(c)?;
    let initial: Vec<u8> = normals
        .iter()
        .map(|n| u8::from(dot([n[0] - m[0], n[1] - m[1], n[2] - m[2]], e) > 0.0))
        .collect();
    let mut proxies = [
        proxy(&normals, &areas, &initial, 0)?,
        proxy(&normals, &areas, &initial, 1)?,
    ];
    if dot(proxies[0], proxies[1]) >= 1.0 - 1e-12 {
        return None;
    }
    let error = |t: u32, n: [f64; 3]| {
        let m = normals[t as usize];
        let d = [m[0] - n[0], m[1] - n[1], m[2] - n[2]];
        areas[t as usize] * dot(d, d)
    };

    let best_fit = |side: &[u8], k: u8, proxy: [f64; 3]| {
        (0..n_t as u32)
            .filter(|&t| side[t as usize] == k)
            .min_by(|&a, &b| error(a, proxy).total_cmp(&error(b, proxy)).then(a.cmp(&b)))
    };
    let mut seeds = [
        best_fit(&initial, 0, proxies[0])?,
        best_fit(&initial, 1, proxies[1])?,
    ];
    let mut side: Vec<u8> = vec![u8::MAX; n_t];
    for _ in 0..LLOYD_ITERATIONS {
        let mut next = vec![u8::MAX; n_t];
        let mut heap = BinaryHeap::new();
        for (k, &s) in seeds.iter().enumerate() {
            heap.push(Candidate {
                e: 0.0,
                t: s,
                k: k as u8,
            });
        }
        while let Some(Candidate { t, k, .. }) = heap.pop() {
            if next[t as usize] != u8::MAX {
                continue;
            }
            next[t as usize] = k;
            for &nb in neighbours(t) {
                if next[nb as usize] == u8::MAX {
                    heap.push(Candidate {
                        e: error(nb, proxies[k as usize]),
                        t: nb,
                        k,
                    });
                }
            }
        }
        // A piece is edge-connected, so every triangle is reached; keep any other on side 0.
        next.iter_mut()
            .filter(|s| **s == u8::MAX)
            .for_each(|s| *s = 0);
        let changed = next != side;
        side = next;
        if !changed {
            break;
        }
        for k in 0..2u8 {
            proxies[k as usize] = proxy(&normals, &areas, &side, k)?;
        }
        // Each seed: the triangle of its side that its proxy fits best (ties: smaller index).
        for k in 0..2u8 {
            seeds[k as usize] = best_fit(&side, k, proxies[k as usize])
                .expect("a proxy exists only for a non-empty side");
        }
    }
    // Smooth the border: a triangle with two or three of its neighbours on the other side
    // goes over (a zigzag along a noisy scan's creases becomes a straighter seam, shorter and
    // cheaper to pack), in rounds, until none moves (each move shortens the border by at
    // least one edge, so this ends; bounded by SMOOTHING_ROUNDS all the same).
    for _ in 0..SMOOTHING_ROUNDS {
        let mut moved = false;
        for t in 0..n_t {
            let other = neighbours(t as u32)
                .iter()
                .filter(|&&nb| side[nb as usize] != side[t])
                .count();
            if other >= 2 {
                side[t] ^= 1;
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
    let ones = side.iter().filter(|&&s| s == 1).count();
    (ones > 0 && ones < n_t).then(|| side.into_iter().map(|s| s == 1).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    #[test]
    fn a_sphere_falls_into_two_hemispheres_of_equal_area() {
        let mesh = shapes::uv_sphere(1.0, 48, 24);
        let graph = EdgeGraph::new(&mesh);
        let side = split_by_normals(&mesh, &graph).expect("a sphere splits");
        let (_, areas) = normals_and_areas(&mesh);
        let total: f64 = areas.iter().sum();
        let one: f64 = areas
            .iter()
            .zip(&side)
            .filter(|(_, s)| **s)
            .map(|(a, _)| a)
            .sum();
        assert!(
            (one / total - 0.5).abs() < 0.1,
            "side areas {one} of {total}"
        );
        // Each side is a cap: all its normals within a hemisphere of its proxy, i.e. the
        // border is a great circle up to the mesh's resolution.
        let (normals, _) = normals_and_areas(&mesh);
        for k in [false, true] {
            let sel: Vec<u8> = side.iter().map(|&s| u8::from(s == k)).collect();
            let p = proxy(&normals, &areas, &sel, 1).unwrap();
            let worst = normals
                .iter()
                .zip(&side)
                .filter(|(_, s)| **s == k)
                .map(|(n, _)| dot(*n, p))
                .fold(f64::INFINITY, f64::min);
            assert!(worst > -0.3, "side {k}: a normal at {worst} from its proxy");
        }
    }

    #[test]
    fn a_folded_sheet_is_cut_along_its_crease() {
        // Two flat rectangles meeting at a right angle along x = 0: every triangle of one face
        // on one side.
        let mut mesh = shapes::grid(10, 10, 1.0, 1.0);
        for p in &mut mesh.positions {
            if p[0] > 0.5 {
                *p = [0.5, p[1], p[0] - 0.5];
            }
        }
        let graph = EdgeGraph::new(&mesh);
        let side = split_by_normals(&mesh, &graph).expect("a folded sheet splits");
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let raised = tri.iter().any(|&v| mesh.positions[v as usize][2] > 1e-12);
            let first = mesh
                .triangles
                .iter()
                .position(|tri| tri.iter().any(|&v| mesh.positions[v as usize][2] > 1e-12));
            let raised_side = side[first.unwrap()];
            assert_eq!(side[t] == raised_side, raised, "triangle {t}");
        }
    }

    #[test]
    fn a_flat_sheet_or_one_triangle_has_no_split() {
        let mesh = shapes::grid(5, 5, 1.0, 1.0);
        assert!(split_by_normals(&mesh, &EdgeGraph::new(&mesh)).is_none());
        let one = TriMesh {
            positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2]],
        };
        assert!(split_by_normals(&one, &EdgeGraph::new(&one)).is_none());
    }
}
