//! Connected components of a triangle mesh (triangles connected through shared edges).
//!
//! On a mesh from [`crate::mesh::clean`] (no pinched vertex) edge-connected components are
//! also vertex-connected components, and every vertex belongs to exactly one component.

use crate::dsu::Dsu;
use crate::mesh::clean::{Edges, he_id};
use crate::mesh::{TriMesh, VertexTriangles};

/// One connected piece of a mesh, re-indexed locally.
#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    /// The piece, with its own vertex numbering.
    pub mesh: TriMesh,
    /// `vertices[i]` is the parent-mesh index of local vertex `i` (increasing).
    pub vertices: Vec<u32>,
    /// `triangles[t]` is the parent-mesh index of local triangle `t` (increasing).
    pub triangles: Vec<u32>,
}

/// Splits `mesh` into edge-connected components, ordered by their smallest triangle index.
///
/// Two triangles are connected when they share an edge (any number of triangles on it). Each
/// component keeps its triangles in parent order and with their orientation, and numbers its
/// vertices in increasing parent index. A vertex shared by several edge-components (only
/// possible on an uncleaned mesh) appears in each of them; vertices used by no triangle appear
/// in none.
///
/// # Panics
/// If a triangle index is `>= mesh.n_vertices()` (breaks the [`TriMesh`] contract).
pub fn split_components(mesh: &TriMesh) -> Vec<Component> {
    let n_t = mesh.n_triangles();
    let n_v = mesh.n_vertices();
    let edges = Edges::new(&mesh.triangles, n_v);
    let mut dsu = Dsu::new(n_t);
    for (_, _, hs) in edges.groups() {
        let t0 = he_id(hs[0]) / 3;
        for &h in &hs[1..] {
            dsu.union(t0, he_id(h) / 3);
        }
    }
    drop(edges);

    // Component ids in order of their smallest triangle.
    let mut id_of_root = vec![u32::MAX; n_t];
    let mut n_c = 0u32;
    let comp: Vec<u32> = (0..n_t as u32)
        .map(|t| {
            let r = dsu.find(t) as usize;
            if id_of_root[r] == u32::MAX {
                id_of_root[r] = n_c;
                n_c += 1;
            }
            id_of_root[r]
        })
        .collect();
    drop((id_of_root, dsu));
    let n_c = n_c as usize;

    // Triangles grouped by component (counting sort, stable: increasing within a component).
    let mut tri_start = vec![0usize; n_c + 1];
    for &c in &comp {
        tri_start[c as usize + 1] += 1;
    }
    for c in 0..n_c {
        tri_start[c + 1] += tri_start[c];
    }
    let mut fill = tri_start.clone();
    let mut order = vec![0u32; n_t];
    for (t, &c) in comp.iter().enumerate() {
        order[fill[c as usize]] = t as u32;
        fill[c as usize] += 1;
    }

    // Each component's vertices, increasing: walk the vertices in order through a CSR of
    // their triangles' components, counting each (component, vertex) pair once.
    let VertexTriangles {
        offsets: v_start,
        triangles: mut v_comps,
    } = VertexTriangles::build(mesh);
    for t in &mut v_comps {
        *t = comp[*t as usize];
    }
    let mut last_vertex = vec![usize::MAX; n_c];
    let mut vert_start = vec![0usize; n_c + 1];
    for v in 0..n_v {
        for &c in &v_comps[v_start[v]..v_start[v + 1]] {
            if last_vertex[c as usize] != v {
                last_vertex[c as usize] = v;
                vert_start[c as usize + 1] += 1;
            }
        }
    }
    for c in 0..n_c {
        vert_start[c + 1] += vert_start[c];
    }
    last_vertex.fill(usize::MAX);
    let mut fill = vert_start.clone();
    let mut comp_vertices = vec![0u32; vert_start[n_c]];
    for v in 0..n_v {
        for &c in &v_comps[v_start[v]..v_start[v + 1]] {
            if last_vertex[c as usize] != v {
                last_vertex[c as usize] = v;
                comp_vertices[fill[c as usize]] = v as u32;
                fill[c as usize] += 1;
            }
        }
    }
    drop((fill, v_comps, v_start, last_vertex));

    let mut local = vec![u32::MAX; n_v];
    let mut out = Vec::with_capacity(n_c);
    for c in 0..n_c {
        let vertices = comp_vertices[vert_start[c]..vert_start[c + 1]].to_vec();
        for (i, &v) in vertices.iter().enumerate() {
            local[v as usize] = i as u32;
        }
        let triangles = order[tri_start[c]..tri_start[c + 1]].to_vec();
        let local_tris = triangles
            .iter()
            .map(|&t| mesh.triangles[t as usize].map(|v| local[v as usize]))
            .collect();
        let positions = vertices
            .iter()
            .map(|&v| mesh.positions[v as usize])
            .collect();
        out.push(Component {
            mesh: TriMesh {
                positions,
                triangles: local_tris,
            },
            vertices,
            triangles,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x: f64, first: u32) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let p = vec![
            [x, 0.0, 0.0],
            [x + 1.0, 0.0, 0.0],
            [x + 1.0, 1.0, 0.0],
            [x, 1.0, 0.0],
        ];
        let v = |i: u32| first + i;
        (p, vec![[v(0), v(1), v(2)], [v(0), v(2), v(3)]])
    }

    #[test]
    fn two_disjoint_squares_give_two_components_with_local_maps() {
        // Square A uses vertices 0..4, square B uses 4..8; interleave their triangles.
        let (mut positions, ta) = square(0.0, 0);
        let (pb, tb) = square(5.0, 4);
        positions.extend(pb);
        let mesh = TriMesh {
            positions,
            triangles: vec![tb[0], ta[0], tb[1], ta[1]],
        };
        let comps = split_components(&mesh);
        assert_eq!(comps.len(), 2);
        // Ordered by smallest triangle: square B holds triangle 0.
        assert_eq!(comps[0].triangles, vec![0, 2]);
        assert_eq!(comps[0].vertices, vec![4, 5, 6, 7]);
        assert_eq!(comps[0].mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(comps[1].triangles, vec![1, 3]);
        assert_eq!(comps[1].vertices, vec![0, 1, 2, 3]);
        assert_eq!(comps[1].mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        for c in &comps {
            for (i, &v) in c.vertices.iter().enumerate() {
                assert_eq!(c.mesh.positions[i], mesh.positions[v as usize]);
            }
            for (lt, &t) in c.triangles.iter().enumerate() {
                let mapped = c.mesh.triangles[lt].map(|v| c.vertices[v as usize]);
                assert_eq!(mapped, mesh.triangles[t as usize], "orientation kept");
            }
        }
    }

    #[test]
    fn local_vertex_order_is_increasing_parent_index() {
        let positions = vec![
            [0.0; 3],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [9.0; 3],
        ];
        // Vertex 4 unused; triangles share edge (1, 2).
        let mesh = TriMesh {
            positions,
            triangles: vec![[3, 2, 1], [2, 0, 1]],
        };
        let comps = split_components(&mesh);
        assert_eq!(comps.len(), 1);
        assert_eq!(comps[0].vertices, vec![0, 1, 2, 3]);
        assert_eq!(comps[0].mesh.triangles, vec![[3, 2, 1], [2, 0, 1]]);
        assert_eq!(comps[0].triangles, vec![0, 1]);
    }

    #[test]
    fn vertex_connected_only_is_two_components() {
        // A bow-tie (not cleaned): vertex 0 is in both components.
        let positions = vec![
            [0.0; 3],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
        ];
        let mesh = TriMesh {
            positions,
            triangles: vec![[0, 1, 2], [0, 3, 4]],
        };
        let comps = split_components(&mesh);
        assert_eq!(comps.len(), 2);
        assert_eq!(comps[0].vertices, vec![0, 1, 2]);
        assert_eq!(comps[1].vertices, vec![0, 3, 4]);
        assert_eq!(comps[1].mesh.triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn empty_mesh_has_no_component() {
        assert!(split_components(&TriMesh::default()).is_empty());
    }
}
