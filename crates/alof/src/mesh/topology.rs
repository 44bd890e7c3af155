//! Ordered 1-rings and boundary loops of a cleaned triangle mesh.
//!
//! Conventions (the invariants [`Topology::validate`] checks):
//! - The 1-ring of vertex `v` lists its neighbours counter-clockwise, consistent with the
//!   triangles' orientation: consecutive neighbours `ring[t], ring[t + 1]` form the triangle
//!   `(v, ring[t], ring[t + 1])` as oriented in the mesh.
//! - Interior vertex with `k` incident triangles: `k` neighbours, cyclic (`ring[k − 1], ring[0]`
//!   closes the fan). Boundary vertex with `k` incident triangles: `k + 1` neighbours, starting
//!   at its outgoing boundary edge `v → ring[0]` and ending at its incoming one `ring[k] → v`.
//! - Boundary loops follow the boundary half-edges `v → ring(v)[0]`, so each loop runs with the
//!   surface on its left; every boundary vertex is in exactly one loop.

use crate::Error;
use crate::mesh::{TriMesh, VertexTriangles};

/// Ordered 1-rings and boundary loops of an oriented manifold triangle mesh.
///
/// Built by [`Topology::build`] from a mesh that satisfies the invariants established by
/// [`crate::mesh::clean`] (edge-manifold, consistently oriented, one fan per vertex).
#[derive(Clone, Debug, PartialEq)]
pub struct Topology {
    ring_offsets: Vec<u32>,
    ring: Vec<u32>,
    boundary: Vec<bool>,
    loops: Vec<Vec<u32>>,
}

impl Topology {
    /// Builds the rings and loops. O(Σ valence²) — valences are small.
    ///
    /// Fails with [`Error::Invariant`] where the mesh is not an oriented manifold with one fan
    /// per vertex (cleaning guarantees that it is).
    pub fn build(mesh: &TriMesh) -> Result<Topology, Error> {
        let n = mesh.n_vertices();
        let vert_tris = VertexTriangles::build(mesh);

        let mut ring_offsets = Vec::with_capacity(n + 1);
        ring_offsets.push(0u32);
        let mut ring = Vec::with_capacity(vert_tris.triangles.len() + n);
        let mut boundary = Vec::with_capacity(n);
        // Link edges (next -> prev) of the triangles around one vertex.
        let mut links: Vec<(u32, u32)> = Vec::new();
        for v in 0..n {
            links.clear();
            for &t in vert_tris.of(v) {
                let tri = mesh.triangles[t as usize];
                let k = tri
                    .iter()
                    .position(|&x| x as usize == v)
                    .expect("incident triangle");
                links.push((tri[(k + 1) % 3], tri[(k + 2) % 3]));
            }
            if links.is_empty() {
                return Err(Error::Invariant(format!("vertex {v} has no triangle")));
            }
            links.sort_unstable();
            for w in links.windows(2) {
                if w[0].0 == w[1].0 {
                    return Err(Error::Invariant(format!(
                        "edge ({v}, {}) is used twice in the same direction (non-manifold or \
                         inconsistent orientation)",
                        w[0].0
                    )));
                }
            }
            let successor = |a: u32| -> Option<u32> {
                links
                    .binary_search_by_key(&a, |l| l.0)
                    .ok()
                    .map(|i| links[i].1)
            };
            // A boundary vertex has exactly one neighbour that starts a link but ends none.
            let mut start = None;
            for &(a, _) in links.iter() {
                if !links.iter().any(|l| l.1 == a) {
                    if start.is_some() {
                        return Err(Error::Invariant(format!(
                            "vertex {v} has more than one fan (pinched vertex)"
                        )));
                    }
                    start = Some(a);
                }
            }
            let first = ring.len();
            let is_boundary = start.is_some();
            let mut cur = start.unwrap_or(links[0].0);
            ring.push(cur);
            for _ in 0..links.len() {
                match successor(cur) {
                    Some(next) => {
                        cur = next;
                        ring.push(cur);
                    }
                    None => break,
                }
            }
            let fan = ring.len() - first;
            let mut distinct = ring[first..first + fan - usize::from(!is_boundary)].to_vec();
            distinct.sort_unstable();
            distinct.dedup();
            if fan != links.len() + 1
                || distinct.len() != fan - usize::from(!is_boundary)
                || (!is_boundary && ring[ring.len() - 1] != ring[first])
            {
                return Err(Error::Invariant(format!(
                    "vertex {v} has more than one fan (pinched vertex) or a broken ring"
                )));
            }
            if !is_boundary {
                ring.pop(); // the closing repeat of ring[first]
            }
            boundary.push(is_boundary);
            ring_offsets.push(ring.len() as u32);
        }

        let mut topo = Topology {
            ring_offsets,
            ring,
            boundary,
            loops: Vec::new(),
        };
        topo.loops = topo.trace_loops()?;
        Ok(topo)
    }

    fn trace_loops(&self) -> Result<Vec<Vec<u32>>, Error> {
        let n = self.n_vertices();
        let mut seen = vec![false; n];
        let mut loops = Vec::new();
        for start in 0..n {
            if !self.boundary[start] || seen[start] {
                continue;
            }
            let mut lp = Vec::new();
            let mut v = start;
            loop {
                if seen[v] {
                    return Err(Error::Invariant(format!(
                        "boundary vertex {v} lies on two boundary loops"
                    )));
                }
                seen[v] = true;
                lp.push(v as u32);
                v = self.ring(v)[0] as usize;
                if !self.boundary[v] {
                    return Err(Error::Invariant(format!(
                        "boundary edge leads to interior vertex {v}"
                    )));
                }
                if v == start {
                    break;
                }
            }
            loops.push(lp);
        }
        Ok(loops)
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.boundary.len()
    }

    /// The ordered 1-ring of `v` (see the module docs for the order).
    pub fn ring(&self, v: usize) -> &[u32] {
        &self.ring[self.ring_offsets[v] as usize..self.ring_offsets[v + 1] as usize]
    }

    /// Whether `v` lies on the boundary.
    pub fn is_boundary(&self, v: usize) -> bool {
        self.boundary[v]
    }

    /// Number of triangles incident to `v`.
    pub fn n_ring_triangles(&self, v: usize) -> usize {
        let k = self.ring(v).len();
        if self.boundary[v] { k - 1 } else { k }
    }

    /// Boundary loops, each a cycle of vertices with the surface on its left; the first vertex of
    /// each loop is its smallest index, loops ordered by that vertex.
    pub fn boundary_loops(&self) -> &[Vec<u32>] {
        &self.loops
    }

    /// Checks every invariant in the module docs against `mesh` (used by the tests).
    pub fn validate(&self, mesh: &TriMesh) -> Result<(), String> {
        let n = mesh.n_vertices();
        if self.n_vertices() != n {
            return Err(format!("{} rings for {n} vertices", self.n_vertices()));
        }
        let mut tri_set: Vec<[u32; 3]> = mesh
            .triangles
            .iter()
            .map(|&[a, b, c]| {
                // Canonical rotation (smallest first) keeps orientation.
                if a < b && a < c {
                    [a, b, c]
                } else if b < c {
                    [b, c, a]
                } else {
                    [c, a, b]
                }
            })
            .collect();
        tri_set.sort_unstable();
        let has_tri = |a: u32, b: u32, c: u32| {
            let key = if a < b && a < c {
                [a, b, c]
            } else if b < c {
                [b, c, a]
            } else {
                [c, a, b]
            };
            tri_set.binary_search(&key).is_ok()
        };
        let mut valence_tris = vec![0usize; n];
        for tri in &mesh.triangles {
            for &v in tri {
                valence_tris[v as usize] += 1;
            }
        }
        for (v, &valence) in valence_tris.iter().enumerate() {
            let r = self.ring(v);
            let k = self.n_ring_triangles(v);
            if k != valence {
                return Err(format!(
                    "vertex {v}: ring has {k} triangles, mesh {valence}"
                ));
            }
            for t in 0..k {
                let (a, b) = (r[t], r[(t + 1) % r.len()]);
                if !has_tri(v as u32, a, b) {
                    return Err(format!(
                        "vertex {v}: ({v}, {a}, {b}) is not a mesh triangle"
                    ));
                }
            }
            for &w in r {
                if !self.ring(w as usize).contains(&(v as u32)) {
                    return Err(format!("{w} is in the ring of {v} but not vice versa"));
                }
            }
            let mut sorted = r.to_vec();
            sorted.sort_unstable();
            sorted.dedup();
            if sorted.len() != r.len() {
                return Err(format!("vertex {v}: repeated neighbour in ring {r:?}"));
            }
        }
        let mut on_loop = vec![0usize; n];
        for lp in &self.loops {
            for (i, &v) in lp.iter().enumerate() {
                on_loop[v as usize] += 1;
                let next = lp[(i + 1) % lp.len()];
                if self.ring(v as usize)[0] != next {
                    return Err(format!("loop edge {v} -> {next} is not a boundary edge"));
                }
            }
        }
        for (v, &count) in on_loop.iter().enumerate() {
            if count != usize::from(self.boundary[v]) {
                return Err(format!("vertex {v} is on {count} loops"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3×3 vertex grid (4 quads, 8 triangles), CCW seen from +z.
    fn grid3() -> TriMesh {
        let mut positions = Vec::new();
        for y in 0..3 {
            for x in 0..3 {
                positions.push([x as f64, y as f64, 0.0]);
            }
        }
        let mut triangles = Vec::new();
        for y in 0..2u32 {
            for x in 0..2u32 {
                let v = y * 3 + x;
                triangles.push([v, v + 1, v + 4]);
                triangles.push([v, v + 4, v + 3]);
            }
        }
        TriMesh {
            positions,
            triangles,
        }
    }

    #[test]
    fn grid_rings_are_ccw_and_boundary_rings_start_at_boundary_edge() {
        let mesh = grid3();
        let topo = Topology::build(&mesh).unwrap();
        topo.validate(&mesh).unwrap();
        // Centre vertex 4 is interior with 6 neighbours.
        assert!(!topo.is_boundary(4));
        assert_eq!(topo.ring(4).len(), 6);
        // Ring CCW: signed angle increments all positive.
        let r = topo.ring(4);
        let mut total = 0.0;
        for t in 0..r.len() {
            let a = mesh.positions[r[t] as usize];
            let b = mesh.positions[r[(t + 1) % r.len()] as usize];
            let (ax, ay, bx, by) = (a[0] - 1.0, a[1] - 1.0, b[0] - 1.0, b[1] - 1.0);
            let ang = (ax * by - ay * bx).atan2(ax * bx + ay * by);
            assert!(ang > 0.0);
            total += ang;
        }
        assert!((total - std::f64::consts::TAU).abs() < 1e-12);
        // Corner 0: boundary, 1 triangle (0,1,4)... plus (0,4,3): 2 triangles, 3 neighbours.
        assert!(topo.is_boundary(0));
        assert_eq!(topo.ring(0), &[1, 4, 3]);
        // One loop of 8 vertices, surface on its left (CCW around the square).
        assert_eq!(topo.boundary_loops().len(), 1);
        assert_eq!(topo.boundary_loops()[0], vec![0, 1, 2, 5, 8, 7, 6, 3]);
    }

    #[test]
    fn inconsistent_orientation_is_an_invariant_error() {
        let mut mesh = grid3();
        mesh.triangles[0] = [0, 4, 1];
        assert!(matches!(Topology::build(&mesh), Err(Error::Invariant(_))));
    }

    #[test]
    fn pinched_vertex_is_an_invariant_error() {
        let mesh = TriMesh {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [-1.0, 0.0, 0.0],
                [0.0, -1.0, 0.0],
            ],
            triangles: vec![[0, 1, 2], [0, 3, 4]],
        };
        assert!(matches!(Topology::build(&mesh), Err(Error::Invariant(_))));
    }

    #[test]
    fn validate_catches_a_corrupted_ring() {
        let mesh = grid3();
        let mut topo = Topology::build(&mesh).unwrap();
        let r0 = topo.ring_offsets[4] as usize;
        topo.ring.swap(r0, r0 + 1);
        assert!(topo.validate(&mesh).is_err());
    }
}
