//! Triangle meshes: cleaning of raw input, connected components, and 1-ring topology.
//!
//! Pipeline: [`clean`] turns a [`crate::io::RawMesh`] into an oriented, edge-manifold,
//! vertex-manifold [`TriMesh`] (with maps back to the input), [`split_components`] cuts it into
//! connected pieces, and [`Topology`] gives each piece its ordered 1-rings and boundary loops.

mod clean;
mod components;
mod topology;

pub use clean::{CleanMesh, CleanOptions, CleanReport, check_invariants, clean};
pub use components::{Component, split_components};
pub use topology::Topology;

/// An indexed triangle mesh. Triangles are counter-clockwise when seen from the side their
/// normal `(p1 − p0) × (p2 − p0)` points to; indices are `< positions.len()`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions (the input's units).
    pub positions: Vec<[f64; 3]>,
    /// Triangles as vertex index triples.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.triangles.len()
    }

    /// The three corner positions of triangle `t`.
    pub fn corners(&self, t: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }
}

/// The triangles around every vertex (a CSR): the triangles of vertex `v` are
/// `triangles[offsets[v]..offsets[v + 1]]`, in increasing order.
pub(crate) struct VertexTriangles {
    /// `n_vertices + 1` offsets into `triangles`.
    pub offsets: Vec<usize>,
    /// Triangle indices, grouped by vertex (a triangle once per corner).
    pub triangles: Vec<u32>,
}

impl VertexTriangles {
    /// The triangles around each vertex of `mesh` (counting sort over the corners).
    pub fn build(mesh: &TriMesh) -> VertexTriangles {
        VertexTriangles::of_triangles(mesh.n_vertices(), &mesh.triangles)
    }

    /// The triangles around each of `n` vertices in `triangles` (indices below `n`).
    pub fn of_triangles(n: usize, triangles: &[[u32; 3]]) -> VertexTriangles {
        let mut offsets = vec![0usize; n + 1];
        for tri in triangles {
            for &v in tri {
                offsets[v as usize + 1] += 1;
            }
        }
        for v in 0..n {
            offsets[v + 1] += offsets[v];
        }
        let mut fill = offsets.clone();
        let mut of = vec![0u32; offsets[n]];
        for (t, tri) in triangles.iter().enumerate() {
            for &v in tri {
                of[fill[v as usize]] = t as u32;
                fill[v as usize] += 1;
            }
        }
        VertexTriangles {
            offsets,
            triangles: of,
        }
    }

    /// The triangles of vertex `v`, increasing.
    pub fn of(&self, v: usize) -> &[u32] {
        &self.triangles[self.offsets[v]..self.offsets[v + 1]]
    }
}
