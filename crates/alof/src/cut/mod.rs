//! Seams: cutting a surface open where no fold-free planar map of it exists, or where the
//! map of the uncut surface is numerically out of reach (beyond the paper, which maps each
//! component as it is).
//!
//! Three cuts, each along mesh edges, each duplicating the vertices along it
//! ([`cut_along`]):
//! - **handles** ([`handles::handle_cut`]): a surface of genus g > 0 has no planar embedding at
//!   all, folded or not — every planar map of a torus folds. The greedy system of 2g shortest
//!   loops through one root (Erickson–Whittlesey 2005) is cut, which leaves a planar surface
//!   with the holes still open;
//! - **opening** ([`open_closed`]): a closed surface of genus 0 is cut along the shortest path
//!   between two mutually far vertices (a double sweep of Dijkstra), which makes it a disk;
//! - **seams to the outer loop** ([`outer_seam`]): a nearly closed surface (a body with one
//!   small hole) or a long tube has a fold-free Tutte map only in exact arithmetic — the
//!   uniform Tutte embedding shrinks the parts far from the outer loop exponentially, below
//!   double precision (the seam policy finds them on the Tutte map). As in Gu, Gortler and Hoppe, "Geometry
//!   images" (2002), where the map is worst a seam is cut: the shortest path from the
//!   collapsed vertex farthest from the outer loop to that loop, repeated while the Tutte map
//!   collapses. The policy that decides when lives in `crate::pipeline` (its `seams` module).

pub mod graph;
pub mod handles;

use graph::{EdgeGraph, NONE, dijkstra};

use crate::dsu::Dsu;
use crate::mesh::TriMesh;

/// When to cut a component open.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CutMode {
    /// Cut handles and closed components, and add seams where the fold-free map of a chart
    /// fails (default).
    #[default]
    Auto,
    /// Never cut: each component is mapped as it is (a closed component is an error or
    /// skipped, a handle folds).
    Off,
}

/// What was cut in one component, reported with each of its charts.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct CutReport {
    /// Genus of the component before cutting.
    pub genus: usize,
    /// The component had no boundary.
    pub closed: bool,
    /// Loops cut to remove the handles (2g).
    pub handle_loops: usize,
    /// Paths cut: the opening of a closed genus-0 component plus the seams to outer loops.
    pub seam_paths: usize,
    /// Mesh edges cut open in the whole component.
    pub cut_edges: usize,
    /// Their total 3D length (input units).
    pub cut_length: f64,
    /// Charts the component fell into (more than one when a cut separates it).
    pub pieces: usize,
    /// Charts split in two because no seam gave them a valid map (`cut::bisect`, the last
    /// resort of the seam policy).
    pub splits: usize,
}

/// A mesh cut open: every vertex on the cut becomes one vertex per wedge of triangles between
/// cut edges.
#[derive(Clone, Debug)]
pub struct CutMesh {
    /// The cut mesh: same triangles in the same order, new vertex numbers.
    pub mesh: TriMesh,
    /// `origin[v]` is the vertex of the uncut mesh that new vertex `v` comes from
    /// (non-decreasing).
    pub origin: Vec<u32>,
}

/// Cuts `mesh` open along the edges with `cut[e]` (numbered as in `graph`, the mesh's
/// [`EdgeGraph`]). Corners of two triangles that share an uncut edge stay one vertex; each
/// class of corners so joined becomes a vertex, so a vertex inside a cut path becomes two, a
/// boundary vertex where a cut ends becomes two, and the end of a cut inside the surface
/// stays one. New vertices are numbered by original vertex, then by their smallest corner.
pub fn cut_along(mesh: &TriMesh, graph: &EdgeGraph, cut: &[bool]) -> CutMesh {
    let tris = &mesh.triangles;
    let n_corners = u32::try_from(3 * tris.len()).expect("at most 2^32 corners");
    let mut corners = Dsu::new(n_corners as usize);
    let corner = |t: u32, v: u32| -> u32 {
        let k = tris[t as usize].iter().position(|&w| w == v).unwrap_or(0);
        3 * t + k as u32
    };
    for (e, &[t0, t1]) in graph.faces.iter().enumerate() {
        if t1 == NONE || cut[e] {
            continue;
        }
        for v in graph.ends[e] {
            corners.union(corner(t0, v), corner(t1, v));
        }
    }
    // Classes keyed by (original vertex, smallest corner = root).
    let mut classes: Vec<(u32, u32)> = (0..n_corners)
        .filter_map(|c| {
            let r = corners.find(c);
            (r == c).then(|| (tris[c as usize / 3][c as usize % 3], c))
        })
        .collect();
    classes.sort_unstable();
    let mut id_of_root = vec![NONE; n_corners as usize];
    for (id, &(_, root)) in classes.iter().enumerate() {
        id_of_root[root as usize] = id as u32;
    }
    let triangles = (0..tris.len() as u32)
        .map(|t| [0, 1, 2].map(|k| id_of_root[corners.find(3 * t + k) as usize]))
        .collect();
    let origin: Vec<u32> = classes.iter().map(|&(v, _)| v).collect();
    CutMesh {
        mesh: TriMesh {
            positions: origin.iter().map(|&v| mesh.positions[v as usize]).collect(),
            triangles,
        },
        origin,
    }
}

/// The edges to cut to open a closed connected surface into a disk: the shortest path between
/// two mutually far vertices (the farthest vertex `a` from vertex 0, then the farthest `b`
/// from `a`), with one more edge where that path is a single edge (a tetrahedron). Marks them in `cut`; returns false when there is no such path (a single
/// vertex).
pub fn open_closed(graph: &EdgeGraph, cut: &mut [bool]) -> bool {
    let len = |e: u32| graph.length[e as usize];
    let Some(a) = dijkstra(graph, &[0], len).farthest() else {
        return false;
    };
    let from_a = dijkstra(graph, &[a], len);
    let Some(b) = from_a.farthest() else {
        return false;
    };
    let path = from_a.path_to_source(graph, b);
    for &e in &path {
        cut[e as usize] = true;
    }
    if path.len() == 1 {
        // Cutting one edge opens nothing (both ends stay whole): go on to a third vertex.
        match graph.neighbours(b).iter().find(|&&(w, _)| w != a) {
            Some(&(_, e)) => cut[e as usize] = true,
            None => return false,
        }
    }
    true
}

/// The boundary loop the Tutte start pins to a circle ([`crate::refine::tutte::outer_loop`]).
pub fn longest_loop<'a>(positions: &[[f64; 3]], loops: &'a [Vec<u32>]) -> Option<&'a [u32]> {
    crate::refine::tutte::outer_loop(positions, loops).map(|i| loops[i].as_slice())
}

/// Marks in `cut` the shortest path to the outer boundary loop ([`longest_loop`] of `loops`)
/// from the vertex geodesically farthest from it — among the vertices with `target[v]` when
/// `target` is given and selects any, else among all. Returns the path's length (input
/// units), or `None` when there is no loop or no vertex off it to start from. The path may
/// run through holes, which then join the outer boundary.
pub fn outer_seam(
    graph: &EdgeGraph,
    positions: &[[f64; 3]],
    loops: &[Vec<u32>],
    target: Option<&[bool]>,
    cut: &mut [bool],
) -> Option<f64> {
    let outer = longest_loop(positions, loops)?;
    let sp = dijkstra(graph, outer, |e| graph.length[e as usize]);
    let mut far: Option<(f64, u32)> = None;
    for (v, &d) in sp.dist.iter().enumerate() {
        let wanted = target.is_none_or(|t| t[v]);
        if wanted && d.is_finite() && d > 0.0 && far.is_none_or(|(fd, _)| d > fd) {
            far = Some((d, v as u32));
        }
    }
    let (length, far) = far?;
    for e in sp.path_to_source(graph, far) {
        cut[e as usize] = true;
    }
    Some(length)
}

/// The edges to cut to split a connected surface into two halves of equal triangle count: the
/// last resort of the seam policy for a chart that no seam made valid. With `a` and `b` two
/// mutually far vertices (a double sweep of Dijkstra, as in [`open_closed`]) and `d_a`, `d_b`
/// the geodesic distances from them (input units), each triangle is scored by
/// Σ_corners (d_a − d_b) — a coordinate along the surface's longest path — and the lower half
/// of the scores (ties by triangle number) goes to `a`'s side. Marks in `cut` every interior
/// edge between the two sides. The sides need not be connected: cut along these edges the
/// surface falls into pieces of fewer triangles each. Returns false (nothing marked) below
/// two triangles.
pub fn bisect(graph: &EdgeGraph, triangles: &[[u32; 3]], cut: &mut [bool]) -> bool {
    let n_triangles = triangles.len();
    if n_triangles < 2 {
        return false;
    }
    let len = |e: u32| graph.length[e as usize];
    let a = dijkstra(graph, &[triangles[0][0]], len)
        .farthest()
        .unwrap_or(triangles[0][0]);
    let from_a = dijkstra(graph, &[a], len);
    let b = from_a.farthest().unwrap_or(triangles[0][1]);
    let from_b = dijkstra(graph, &[b], len);
    // Unreachable vertices cannot occur on a connected surface; score them 0 all the same.
    let coordinate = |v: u32| {
        let d = from_a.dist[v as usize] - from_b.dist[v as usize];
        if d.is_finite() { d } else { 0.0 }
    };
    let score: Vec<f64> = triangles
        .iter()
        .map(|t| t.iter().map(|&v| coordinate(v)).sum())
        .collect();
    let mut order: Vec<u32> = (0..n_triangles as u32).collect();
    order.sort_by(|&s, &t| {
        score[s as usize]
            .total_cmp(&score[t as usize])
            .then(s.cmp(&t))
    });
    let mut side_b = vec![false; n_triangles];
    for &t in &order[n_triangles / 2..] {
        side_b[t as usize] = true;
    }
    for (e, faces) in graph.faces.iter().enumerate() {
        if faces[1] != NONE && side_b[faces[0] as usize] != side_b[faces[1] as usize] {
            cut[e] = true;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::handles::{genus, handle_cut};
    use super::*;
    use crate::mesh::{Topology, split_components};
    use crate::shapes;

    fn genus_of(mesh: &TriMesh) -> usize {
        genus(&EdgeGraph::new(mesh), mesh.n_triangles()).expect("consistent counts")
    }

    #[test]
    fn bisect_halves_a_strip_across_its_length_and_a_sphere_into_smaller_pieces() {
        // A 20 × 2 strip: the cut runs across it, near the middle, and the halves are equal.
        let strip = shapes::grid(20, 2, 20.0, 2.0);
        let g = EdgeGraph::new(&strip);
        let mut cut = vec![false; g.n_edges()];
        assert!(bisect(&g, &strip.triangles, &mut cut));
        let opened = cut_along(&strip, &g, &cut);
        let parts = split_components(&opened.mesh);
        assert_eq!(parts.len(), 2);
        assert!(
            parts
                .iter()
                .all(|p| p.mesh.n_triangles() == strip.n_triangles() / 2)
        );
        for e in (0..g.n_edges()).filter(|&e| cut[e]) {
            let [a, b] = g.ends[e];
            let x = [a, b].map(|v| strip.positions[v as usize][0]);
            assert!(
                x.iter().all(|x| (x - 10.0).abs() <= 1.0 + 1e-12),
                "cut at x = {x:?}"
            );
        }
        // A closed sphere: every piece has fewer triangles than the sphere.
        let sphere = shapes::uv_sphere(1.0, 12, 8);
        let g = EdgeGraph::new(&sphere);
        let mut cut = vec![false; g.n_edges()];
        assert!(bisect(&g, &sphere.triangles, &mut cut));
        let opened = cut_along(&sphere, &g, &cut);
        let parts = split_components(&opened.mesh);
        assert!(parts.len() >= 2);
        let total: usize = parts.iter().map(|p| p.mesh.n_triangles()).sum();
        assert_eq!(total, sphere.n_triangles());
        assert!(
            parts
                .iter()
                .all(|p| p.mesh.n_triangles() < sphere.n_triangles())
        );
        // One triangle cannot be split.
        let one = TriMesh {
            positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2]],
        };
        let g = EdgeGraph::new(&one);
        let mut cut = vec![false; g.n_edges()];
        assert!(!bisect(&g, &one.triangles, &mut cut));
        assert!(cut.iter().all(|&c| !c));
    }

    #[test]
    fn torus_handles_cut_into_one_disk() {
        let torus = shapes::torus(2.0, 0.7, 40, 16);
        let g = EdgeGraph::new(&torus);
        assert_eq!(g.n_boundary_loops(), 0);
        assert_eq!(genus_of(&torus), 1);
        let (cut, loops) = handle_cut(&g, &torus.positions, torus.n_triangles());
        assert_eq!(loops, 2);
        let opened = cut_along(&torus, &g, &cut);
        // A torus cut along a meridian and a longitude through one point is one disk.
        assert_eq!(genus_of(&opened.mesh), 0);
        assert_eq!(split_components(&opened.mesh).len(), 1);
        let topo = Topology::build(&opened.mesh).expect("the cut mesh is manifold");
        assert_eq!(topo.boundary_loops().len(), 1);
        // The shortest loops: the meridian (2π·0.7 ≈ 4.4, on 16 edges) and the inner equator
        // (2π·1.3 ≈ 8.2); the cut has at most their edges (plus nothing dangling).
        let cut_edges = cut.iter().filter(|&&c| c).count();
        assert!(
            (16 + 40..=16 + 40 + 12).contains(&cut_edges),
            "{cut_edges} cut edges"
        );
        // Vertices on the cut are duplicated; the rest are not.
        assert!(opened.mesh.n_vertices() > torus.n_vertices());
        assert!(opened.origin.windows(2).all(|w| w[0] <= w[1]));
    }

    #[test]
    fn holed_torus_stays_holed_and_becomes_planar() {
        let torus = shapes::torus(2.0, 0.7, 40, 16);
        // Open a hole: drop the triangles of one quad far from the cut's root.
        let mut holed = torus.clone();
        holed.triangles.drain(0..2);
        let g = EdgeGraph::new(&holed);
        assert_eq!(g.n_boundary_loops(), 1);
        assert_eq!(genus_of(&holed), 1);
        let (cut, loops) = handle_cut(&g, &holed.positions, holed.n_triangles());
        assert_eq!(loops, 2);
        let opened = cut_along(&holed, &g, &cut);
        assert_eq!(genus_of(&opened.mesh), 0);
        // The hole (far from the loops' root on the inner equator) is still there, beside
        // the boundary of the cut.
        assert_eq!(EdgeGraph::new(&opened.mesh).n_boundary_loops(), 2);
        assert_eq!(split_components(&opened.mesh).len(), 1);
    }

    #[test]
    fn sphere_opens_into_a_disk_and_seams_end_inside() {
        let sphere = shapes::uv_sphere(1.0, 24, 12);
        let g = EdgeGraph::new(&sphere);
        assert_eq!(genus_of(&sphere), 0);
        let mut cut = vec![false; g.n_edges()];
        assert!(open_closed(&g, &mut cut));
        let opened = cut_along(&sphere, &g, &cut);
        let g2 = EdgeGraph::new(&opened.mesh);
        assert_eq!(g2.n_boundary_loops(), 1);
        assert_eq!(genus_of(&opened.mesh), 0);
        // The path's interior vertices are doubled, its two ends are not.
        let path_edges = cut.iter().filter(|&&c| c).count();
        assert_eq!(
            opened.mesh.n_vertices(),
            sphere.n_vertices() + path_edges - 1
        );
        // A seam to the outer loop adds its interior vertices once more plus its end on the
        // loop.
        let mut seam = vec![false; g2.n_edges()];
        let loops = Topology::build(&opened.mesh)
            .unwrap()
            .boundary_loops()
            .to_vec();
        let length =
            outer_seam(&g2, &opened.mesh.positions, &loops, None, &mut seam).expect("a boundary");
        assert!(length > 0.5, "far from a cut pole to pole: {length}");
        let seam_edges = seam.iter().filter(|&&c| c).count();
        let more = cut_along(&opened.mesh, &g2, &seam);
        assert_eq!(
            more.mesh.n_vertices(),
            opened.mesh.n_vertices() + seam_edges
        );
        assert_eq!(EdgeGraph::new(&more.mesh).n_boundary_loops(), 1);
    }

    #[test]
    fn no_cut_changes_nothing() {
        let disk = shapes::hemisphere(6);
        let g = EdgeGraph::new(&disk);
        let (cut, loops) = handle_cut(&g, &disk.positions, disk.n_triangles());
        assert_eq!(loops, 0);
        let same = cut_along(&disk, &g, &cut);
        assert_eq!(same.mesh, disk);
        assert_eq!(
            same.origin,
            (0..disk.n_vertices() as u32).collect::<Vec<_>>()
        );
    }
}
