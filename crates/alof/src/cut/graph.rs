//! The edge graph of a triangle mesh and shortest paths on it.
//!
//! Edges are undirected, numbered in increasing `(min, max)` vertex order, and know the one or
//! two triangles beside them. Shortest paths are Dijkstra's with the edges' 3D lengths as
//! weights (input units), from one source or many.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::mesh::TriMesh;

/// Marks "no triangle" (the missing side of a boundary edge) and "no edge" (a source's parent).
pub const NONE: u32 = u32::MAX;

/// The undirected edges of an edge-manifold triangle mesh, with vertex adjacency.
#[derive(Clone, Debug)]
pub struct EdgeGraph {
    /// End vertices of each edge, `ends[e][0] < ends[e][1]`.
    pub ends: Vec<[u32; 2]>,
    /// The triangles on the two sides of each edge; `[t, NONE]` on a boundary edge.
    pub faces: Vec<[u32; 2]>,
    /// 3D length of each edge (input units).
    pub length: Vec<f64>,
    /// `adj[adj_start[v]..adj_start[v + 1]]` are `(neighbour, edge)` of vertex `v`.
    adj_start: Vec<u32>,
    adj: Vec<(u32, u32)>,
}

impl EdgeGraph {
    /// Builds the graph of `mesh`, which must be edge-manifold (at most two triangles per
    /// edge, as [`crate::mesh::clean`] guarantees). O(F log F).
    pub fn new(mesh: &TriMesh) -> EdgeGraph {
        let mut half: Vec<(u64, u32)> = Vec::with_capacity(3 * mesh.n_triangles());
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                half.push(((a.min(b) as u64) << 32 | a.max(b) as u64, t as u32));
            }
        }
        half.sort_unstable();
        let mut ends = Vec::with_capacity(half.len() / 2 + 1);
        let mut faces = Vec::with_capacity(half.len() / 2 + 1);
        for group in half.chunk_by(|x, y| x.0 == y.0) {
            let key = group[0].0;
            ends.push([(key >> 32) as u32, key as u32]);
            faces.push([group[0].1, group.get(1).map_or(NONE, |h| h.1)]);
        }
        let length = ends
            .iter()
            .map(|&[a, b]| {
                let (p, q) = (mesh.positions[a as usize], mesh.positions[b as usize]);
                ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
            })
            .collect();
        let n_v = mesh.n_vertices();
        let mut adj_start = vec![0u32; n_v + 1];
        for &[a, b] in &ends {
            adj_start[a as usize + 1] += 1;
            adj_start[b as usize + 1] += 1;
        }
        for v in 0..n_v {
            adj_start[v + 1] += adj_start[v];
        }
        let mut fill = adj_start.clone();
        let mut adj = vec![(0u32, 0u32); adj_start[n_v] as usize];
        for (e, &[a, b]) in ends.iter().enumerate() {
            adj[fill[a as usize] as usize] = (b, e as u32);
            fill[a as usize] += 1;
            adj[fill[b as usize] as usize] = (a, e as u32);
            fill[b as usize] += 1;
        }
        EdgeGraph {
            ends,
            faces,
            length,
            adj_start,
            adj,
        }
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.adj_start.len() - 1
    }

    /// Number of edges.
    pub fn n_edges(&self) -> usize {
        self.ends.len()
    }

    /// Whether edge `e` has a triangle on one side only.
    pub fn is_boundary(&self, e: u32) -> bool {
        self.faces[e as usize][1] == NONE
    }

    /// `(neighbour, edge)` pairs of vertex `v`.
    pub fn neighbours(&self, v: u32) -> &[(u32, u32)] {
        &self.adj[self.adj_start[v as usize] as usize..self.adj_start[v as usize + 1] as usize]
    }

    /// Whether vertex `v` is on a boundary edge.
    pub fn is_boundary_vertex(&self, v: u32) -> bool {
        self.neighbours(v).iter().any(|&(_, e)| self.is_boundary(e))
    }

    /// Boundary loops, counted as connected sets of boundary edges (on a manifold mesh each
    /// boundary vertex has exactly two boundary edges, so these are disjoint cycles).
    pub fn n_boundary_loops(&self) -> usize {
        self.boundary_loop_ids().1
    }

    /// The number of vertices of each boundary loop, numbered as in
    /// [`EdgeGraph::boundary_loop_ids`].
    pub fn boundary_loop_sizes(&self) -> Vec<usize> {
        let (ids, n) = self.boundary_loop_ids();
        let mut sizes = vec![0; n];
        for &l in ids.iter().filter(|&&l| l != NONE) {
            sizes[l as usize] += 1;
        }
        sizes
    }

    /// The boundary loop of each vertex ([`NONE`] off the boundary), loops numbered in order
    /// of their smallest edge, and the number of loops.
    pub fn boundary_loop_ids(&self) -> (Vec<u32>, usize) {
        let mut ids = vec![NONE; self.n_vertices()];
        let mut n = 0u32;
        for e in 0..self.n_edges() as u32 {
            let start = self.ends[e as usize][0];
            if !self.is_boundary(e) || ids[start as usize] != NONE {
                continue;
            }
            let mut stack = vec![start];
            ids[start as usize] = n;
            while let Some(v) = stack.pop() {
                for &(w, f) in self.neighbours(v) {
                    if self.is_boundary(f) && ids[w as usize] == NONE {
                        ids[w as usize] = n;
                        stack.push(w);
                    }
                }
            }
            n += 1;
        }
        (ids, n as usize)
    }

    /// The edge between `a` and `b`, if any.
    pub fn edge_between(&self, a: u32, b: u32) -> Option<u32> {
        self.neighbours(a)
            .iter()
            .find(|&&(w, _)| w == b)
            .map(|&(_, e)| e)
    }
}

/// Distances from a set of sources and the tree of shortest paths ([`dijkstra`]).
#[derive(Clone, Debug)]
pub struct ShortestPaths {
    /// Distance of each vertex from the nearest source (input units; infinite where
    /// unreachable).
    pub dist: Vec<f64>,
    /// The last edge of a shortest path to each vertex ([`NONE`] at sources and unreachable
    /// vertices).
    pub parent: Vec<u32>,
}

impl ShortestPaths {
    /// The edges of the shortest path from `v` back to its source, starting at `v`.
    pub fn path_to_source(&self, graph: &EdgeGraph, mut v: u32) -> Vec<u32> {
        let mut path = Vec::new();
        while self.parent[v as usize] != NONE {
            let e = self.parent[v as usize];
            path.push(e);
            let [a, b] = graph.ends[e as usize];
            v = if a == v { b } else { a };
        }
        path
    }

    /// The reachable vertex farthest from the sources (the smallest index among ties), or
    /// `None` when only sources are reachable.
    pub fn farthest(&self) -> Option<u32> {
        let mut best: Option<(f64, u32)> = None;
        for (v, &d) in self.dist.iter().enumerate() {
            if d.is_finite() && d > 0.0 && best.is_none_or(|(bd, _)| d > bd) {
                best = Some((d, v as u32));
            }
        }
        best.map(|(_, v)| v)
    }
}

/// A heap entry ordered by smallest distance first (ties: smaller vertex).
#[derive(PartialEq)]
struct Entry(f64, u32);

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Dijkstra's shortest paths from `sources` (distance 0) over edges weighted by
/// `weight(e) ≥ 0`. O(E log V).
pub fn dijkstra(graph: &EdgeGraph, sources: &[u32], weight: impl Fn(u32) -> f64) -> ShortestPaths {
    let n = graph.n_vertices();
    let mut dist = vec![f64::INFINITY; n];
    let mut parent = vec![NONE; n];
    let mut heap = BinaryHeap::new();
    for &s in sources {
        dist[s as usize] = 0.0;
        heap.push(Entry(0.0, s));
    }
    while let Some(Entry(d, v)) = heap.pop() {
        if d > dist[v as usize] {
            continue;
        }
        for &(w, e) in graph.neighbours(v) {
            let nd = d + weight(e);
            if nd < dist[w as usize] {
                dist[w as usize] = nd;
                parent[w as usize] = e;
                heap.push(Entry(nd, w));
            }
        }
    }
    ShortestPaths { dist, parent }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    #[test]
    fn grid_edges_euler_and_paths() {
        // A 4×3-vertex grid: 12 vertices, 12 triangles, E = V + F − 1 = 23 (a disk).
        let mesh = shapes::grid(3, 2, 3.0, 2.0);
        let g = EdgeGraph::new(&mesh);
        assert_eq!(g.n_edges(), mesh.n_vertices() + mesh.n_triangles() - 1);
        assert_eq!(g.n_boundary_loops(), 1);
        let boundary = (0..g.n_edges() as u32)
            .filter(|&e| g.is_boundary(e))
            .count();
        assert_eq!(boundary, 2 * (3 + 2));
        // Shortest path lengths from a corner are at least the Euclidean distance and the
        // path's edges sum to the distance.
        let sp = dijkstra(&g, &[0], |e| g.length[e as usize]);
        for v in 0..mesh.n_vertices() as u32 {
            let p = mesh.positions[v as usize];
            let euclid = (p[0].powi(2) + p[1].powi(2) + p[2].powi(2)).sqrt();
            assert!(sp.dist[v as usize] >= euclid - 1e-12);
            let along: f64 = sp
                .path_to_source(&g, v)
                .iter()
                .map(|&e| g.length[e as usize])
                .sum();
            assert!((along - sp.dist[v as usize]).abs() < 1e-12);
        }
        assert_eq!(sp.farthest(), Some(11));
    }
}
