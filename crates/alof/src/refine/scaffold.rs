//! The scaffold that keeps a globally injective map globally injective (Jiang, Schaefer,
//! Panozzo 2017, "Simplicial complex augmentation framework for bijective maps").
//!
//! The free space around a chart's UV image — outside its outer boundary, inside its holes, up
//! to a square frame three times the chart's extent — is triangulated: a constrained Delaunay
//! triangulation ([`spade`]) of the chart's boundary vertices and the frame's 20 points, with
//! every boundary edge of the chart as a constraint, the triangles inside the chart dropped.
//! Chart and scaffold together then tile the frame. A step that inverts no triangle of either
//! keeps every scaffold triangle positively oriented, so no boundary vertex can cross a
//! boundary edge and the chart cannot overlap itself: the line search's injective step bound
//! (`slim::max_injective_step`) over both meshes bounds the step before any contact.
//!
//! The scaffold enters the energy with its rest shape its shape at the start of each step
//! (Jacobian I, energy density 4 then: at its minimum), weighted by w = E_chart / (100 n_s) per
//! scaffold triangle, n_s their number and E_chart = Σ_f A_f e(J_f) the chart's energy (SCAF's
//! rule): about 1% of the total, a barrier only where a scaffold triangle nearly collapses,
//! i.e. where two boundary parts come close, and no pull back towards an earlier boundary.
//! Its triangulation is kept, with the symbolic analysis of its pattern, and re-rested
//! ([`Scaffold::rest_frames_at`]) at every step; it is rebuilt from the current map after a
//! step it held back (its own step bound below the chart's), so it never stops the boundary
//! from sliding along a contact: a squeezed scaffold triangle is replaced by a well-shaped one.
//!
//! A scaffold triangle thinner than a quarter of the shortest boundary edge squared (in twice
//! its area) gets the rest shape of an equilateral triangle of that area instead (as SCAF does),
//! so its gradients stay bounded.

use spade::handles::{FixedFaceHandle, FixedVertexHandle, InnerTag};
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};

use super::energy::Frames;
use crate::geom::twice_signed_area_uv;

/// Frame points per side of the square frame.
const FRAME_POINTS_PER_SIDE: usize = 5;

/// Smallest scaffold angle the Delaunay refinement aims at (degrees; Triangle's default
/// quality bound, which SCAF uses).
const MIN_ANGLE_DEG: f64 = 20.0;

/// Half the frame's side, as a multiple of half the chart's larger UV extent.
const FRAME_SCALE: f64 = 3.0;

/// The chart's boundary as directed edges (a, b) with the chart on their left: the edges of
/// `triangles` (counter-clockwise in UV) whose reverse edge is in no triangle.
pub fn boundary_edges(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    // The directed edges grouped by their first vertex (a counting sort), each group sorted, so
    // that the reverse of (a, b) is a binary search among b's outgoing edges: O(T log d) for
    // vertex degrees d, in (a, b) order.
    let n = triangles
        .iter()
        .flatten()
        .max()
        .map_or(0, |&v| v as usize + 1);
    let mut start = vec![0u32; n + 1];
    for t in triangles {
        for &a in t {
            start[a as usize + 1] += 1;
        }
    }
    for v in 0..n {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut heads = vec![0u32; 3 * triangles.len()];
    for t in triangles {
        for k in 0..3 {
            let a = t[k] as usize;
            heads[fill[a] as usize] = t[(k + 1) % 3];
            fill[a] += 1;
        }
    }
    for v in 0..n {
        heads[start[v] as usize..start[v + 1] as usize].sort_unstable();
    }
    let out = |a: u32| &heads[start[a as usize] as usize..start[a as usize + 1] as usize];
    let mut edges = Vec::new();
    for a in 0..n as u32 {
        edges.extend(
            out(a)
                .iter()
                .filter(|&&b| out(b).binary_search(&a).is_err())
                .map(|&b| [a, b]),
        );
    }
    edges
}

/// A scaffold built around a chart's current map.
#[derive(Clone, Debug)]
pub struct Scaffold {
    /// Positions of the scaffold's own vertices (the frame), numbered from the chart's vertex
    /// count n on: vertex n + k is `extra[k]`.
    pub extra: Vec<[f64; 2]>,
    /// Scaffold triangles, counter-clockwise, over chart boundary vertices (< n) and frame
    /// vertices (≥ n).
    pub triangles: Vec<[u32; 3]>,
    /// Their rest frames (the shape at build time) and weights w (in the `area` field).
    pub frames: Frames,
}

/// Why no scaffold could be built: the map is not globally injective where it was asked to be.
#[derive(Clone, Debug, PartialEq)]
pub enum ScaffoldError {
    /// Two boundary vertices sit at the same UV point.
    CoincidentVertices,
    /// Two boundary edges cross.
    CrossingBoundary,
    /// A coordinate is not finite or beyond what the triangulation takes.
    BadCoordinates,
}

impl Scaffold {
    /// Builds the scaffold around the chart map `uv` (n vertices) with boundary `edges` (from
    /// [`boundary_edges`]); `chart_energy` is E_chart for the weights.
    ///
    /// The triangulation is built on coordinates rounded to a grid of 2⁻³⁶ of the frame, so
    /// that the rounding differences between the same map at two scales (or two runs of a
    /// computation that differs in its last bits) do not change it: the cocircular points of
    /// the frame and of regular boundaries would otherwise make its choices depend on them.
    /// Where rounding makes two boundary vertices coincide, two boundary edges cross or a
    /// scaffold triangle inverted in the true coordinates, it is built on those instead.
    pub fn build(
        uv: &[[f64; 2]],
        edges: &[[u32; 2]],
        chart_energy: f64,
    ) -> Result<Scaffold, ScaffoldError> {
        match Scaffold::build_on(uv, edges, chart_energy, true) {
            Ok(s) if s.is_valid(uv) => Ok(s),
            _ => Scaffold::build_on(uv, edges, chart_energy, false),
        }
    }

    /// Whether every scaffold triangle is counter-clockwise in the true coordinates.
    fn is_valid(&self, uv: &[[f64; 2]]) -> bool {
        let n = uv.len();
        let pos = |v: u32| {
            if (v as usize) < n {
                uv[v as usize]
            } else {
                self.extra[v as usize - n]
            }
        };
        self.triangles
            .iter()
            .all(|t| twice_signed_area_uv(&t.map(pos)) > 0.0)
    }

    /// [`Scaffold::build`] with or without the rounding of the coordinates.
    fn build_on(
        uv: &[[f64; 2]],
        edges: &[[u32; 2]],
        chart_energy: f64,
        rounded: bool,
    ) -> Result<Scaffold, ScaffoldError> {
        let n = uv.len();
        // Boundary vertices in first-seen order, and their local numbers.
        let mut local = vec![u32::MAX; n];
        let mut vertices: Vec<u32> = Vec::new();
        for e in edges {
            for &v in e {
                if local[v as usize] == u32::MAX {
                    local[v as usize] = vertices.len() as u32;
                    vertices.push(v);
                }
            }
        }
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for p in uv {
            for c in 0..2 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        let half = FRAME_SCALE * 0.5 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
        if !(half > 0.0 && half.is_finite()) {
            return Err(ScaffoldError::BadCoordinates);
        }
        // The triangulation runs in coordinates centred on the chart and scaled by a power of
        // two to a frame of half side in [1, 2): exact, and the same at any scale of the mesh
        // (the triangulation's limits are absolute: coordinates of 1e-30 would underflow).
        let inv = 2f64.powi(-(half.log2().floor() as i32));
        let grid = if rounded { 2f64.powi(36) } else { 1.0 };
        let round = |x: f64| {
            if rounded {
                (x * grid).round() / grid
            } else {
                x
            }
        };
        let to_local = |p: [f64; 2]| {
            Point2::new(
                round((p[0] - centre[0]) * inv),
                round((p[1] - centre[1]) * inv),
            )
        };
        let from_local = |p: Point2<f64>| [centre[0] + p.x / inv, centre[1] + p.y / inv];
        let frame_points = frame(centre, half);
        let mut points: Vec<Point2<f64>> =
            vertices.iter().map(|&v| to_local(uv[v as usize])).collect();
        points.extend(frame_points.iter().map(|&p| to_local(p)));
        let n_points = points.len();
        let mut constraints: Vec<[usize; 2]> = edges
            .iter()
            .map(|e| [local[e[0] as usize] as usize, local[e[1] as usize] as usize])
            .collect();
        let n_boundary = vertices.len();
        let n_frame = frame_points.len();
        constraints.extend((0..n_frame).map(|k| [n_boundary + k, n_boundary + (k + 1) % n_frame]));
        let mut crossing = false;
        let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::try_bulk_load_cdt(
            points,
            constraints,
            |_| crossing = true,
        )
        .map_err(|_| ScaffoldError::BadCoordinates)?;
        if cdt.num_vertices() != n_points {
            return Err(ScaffoldError::CoincidentVertices);
        }
        if crossing {
            return Err(ScaffoldError::CrossingBoundary);
        }
        // Quality: no scaffold angle below MIN_ANGLE_DEG where Steiner points can help (the
        // boundary and frame edges are kept whole), at most a few points per boundary vertex.
        // The chart's own faces (an even number of constraint crossings from outside the
        // frame) are excluded from the refinement.
        cdt.refine(
            RefinementParameters::<f64>::new()
                .with_angle_limit(AngleLimit::from_deg(MIN_ANGLE_DEG))
                .keep_constraint_edges()
                .exclude_outer_faces(true)
                .with_max_additional_vertices(4 * n_boundary + 200),
        );
        // Flood the free space from the right side of every boundary edge, never crossing a
        // constraint (a boundary edge): what is reached is scaffold, the rest is the chart.
        let mut scaffold_face = vec![false; cdt.num_all_faces()];
        let mut stack: Vec<FixedFaceHandle<InnerTag>> = Vec::new();
        for e in edges {
            let (a, b) = (local[e[0] as usize], local[e[1] as usize]);
            let edge = cdt
                .get_edge_from_neighbors(
                    FixedVertexHandle::from_index(b as usize),
                    FixedVertexHandle::from_index(a as usize),
                )
                .ok_or(ScaffoldError::CrossingBoundary)?;
            if let Some(face) = edge.face().as_inner() {
                let f = face.fix();
                if !scaffold_face[f.index()] {
                    scaffold_face[f.index()] = true;
                    stack.push(f);
                }
            }
        }
        while let Some(f) = stack.pop() {
            for edge in cdt.face(f).adjacent_edges() {
                if edge.is_constraint_edge() {
                    continue;
                }
                if let Some(next) = edge.rev().face().as_inner() {
                    let g = next.fix();
                    if !scaffold_face[g.index()] {
                        scaffold_face[g.index()] = true;
                        stack.push(g);
                    }
                }
            }
        }
        // Numbers: boundary vertices keep the chart's, frame and Steiner points (those in a
        // scaffold triangle) follow from n on.
        let mut number = vec![u32::MAX; cdt.num_vertices()];
        for (k, &v) in vertices.iter().enumerate() {
            number[k] = v;
        }
        let mut extra: Vec<[f64; 2]> = Vec::new();
        let mut triangles: Vec<[u32; 3]> = Vec::new();
        for f in cdt.inner_faces().filter(|f| scaffold_face[f.fix().index()]) {
            triangles.push(f.vertices().map(|v| {
                let k = v.fix().index();
                if number[k] == u32::MAX {
                    number[k] = (n + extra.len()) as u32;
                    extra.push(if k < n_boundary + n_frame {
                        frame_points[k - n_boundary]
                    } else {
                        from_local(v.position())
                    });
                }
                number[k]
            }));
        }
        let position = |v: u32| -> [f64; 2] {
            if (v as usize) < n {
                uv[v as usize]
            } else {
                extra[v as usize - n]
            }
        };
        let frames = rest_frames(&triangles, position, uv, edges, chart_energy);
        Ok(Scaffold {
            extra,
            triangles,
            frames,
        })
    }

    /// Frames of the scaffold triangles `triangles` (numbered over chart + scaffold, as
    /// [`Scaffold::triangles`]) at rest in the layout `all` (the chart's n vertices, then the
    /// scaffold's), with the weights of a chart energy `chart_energy`: the scaffold's energy is
    /// then at its minimum in `all` and acts as a barrier only (SCAF's rule, which sets the rest
    /// shape to the current shape at every iteration). For keeping a scaffold over several
    /// steps without building it again.
    pub fn rest_frames_at(
        triangles: &[[u32; 3]],
        all: &[[f64; 2]],
        edges: &[[u32; 2]],
        chart_energy: f64,
    ) -> Frames {
        rest_frames(triangles, |v| all[v as usize], all, edges, chart_energy)
    }
}

/// The scaffold's frames with their rest shape the triangles' shape under `position`, each
/// weighted by w = E_chart / (100 n_s); a triangle thinner (in twice its area) than a quarter of
/// the shortest boundary edge of `uv` squared rests as an equilateral triangle of that area.
fn rest_frames(
    triangles: &[[u32; 3]],
    position: impl Fn(u32) -> [f64; 2],
    uv: &[[f64; 2]],
    edges: &[[u32; 2]],
    chart_energy: f64,
) -> Frames {
    let min_edge2 = edges
        .iter()
        .map(|e| {
            let (p, q) = (uv[e[0] as usize], uv[e[1] as usize]);
            (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)
        })
        .fold(f64::INFINITY, f64::min);
    let weight = chart_energy / (100.0 * triangles.len().max(1) as f64);
    Frames::planar(
        &triangles
            .iter()
            .map(|t| t.map(&position))
            .collect::<Vec<_>>(),
        weight,
        0.25 * min_edge2,
    )
}

/// The frame's points: a square of half side `half` around `centre`, counter-clockwise.
fn frame(centre: [f64; 2], half: f64) -> Vec<[f64; 2]> {
    let k = FRAME_POINTS_PER_SIDE;
    let corners = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    let mut out = Vec::with_capacity(4 * k);
    for side in 0..4 {
        let (a, b) = (corners[side], corners[(side + 1) % 4]);
        for i in 0..k {
            let s = i as f64 / k as f64;
            out.push([
                centre[0] + half * (a[0] + s * (b[0] - a[0])),
                centre[1] + half * (a[1] + s * (b[1] - a[1])),
            ]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An annulus of 8 triangles between the squares [-2, 2]² and [-1, 1]².
    fn annulus() -> (Vec<[f64; 2]>, Vec<[u32; 3]>) {
        let uv = vec![
            [-2.0, -2.0],
            [2.0, -2.0],
            [2.0, 2.0],
            [-2.0, 2.0],
            [-1.0, -1.0],
            [1.0, -1.0],
            [1.0, 1.0],
            [-1.0, 1.0],
        ];
        let mut t = Vec::new();
        for i in 0..4u32 {
            let j = (i + 1) % 4;
            t.push([i, j, 4 + j]);
            t.push([i, 4 + j, 4 + i]);
        }
        (uv, t)
    }

    fn signed_area(p: [[f64; 2]; 3]) -> f64 {
        0.5 * ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1])
            - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]))
    }

    /// The grouped search gives the sort-and-search definition's edges, in its order, on
    /// triangle soups with repeated, reversed and non-manifold edges, and unused vertices.
    #[test]
    fn boundary_edges_equal_the_sorted_definition() {
        let reference = |triangles: &[[u32; 3]]| {
            let mut edges: Vec<(u32, u32)> = triangles
                .iter()
                .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
                .collect();
            edges.sort_unstable();
            edges
                .iter()
                .filter(|&&(a, b)| edges.binary_search(&(b, a)).is_err())
                .map(|&(a, b)| [a, b])
                .collect::<Vec<_>>()
        };
        let mut rng = crate::rng::SplitMix64::new(3);
        for size in [0, 1, 5, 40, 300] {
            let n = 2 + size / 3;
            let triangles: Vec<[u32; 3]> = (0..size)
                .map(|_| std::array::from_fn(|_| (rng.next_u64() % n as u64) as u32 * 2))
                .collect();
            assert_eq!(boundary_edges(&triangles), reference(&triangles), "{size}");
        }
        let (_, annulus) = annulus();
        assert_eq!(boundary_edges(&annulus), reference(&annulus));
    }

    #[test]
    fn chart_and_scaffold_tile_the_frame() {
        let (uv, tris) = annulus();
        let edges = boundary_edges(&tris);
        assert_eq!(edges.len(), 8);
        let s = Scaffold::build(&uv, &edges, 1.0).unwrap();
        let pos = |v: u32| {
            if (v as usize) < uv.len() {
                uv[v as usize]
            } else {
                s.extra[v as usize - uv.len()]
            }
        };
        let chart_area: f64 = tris
            .iter()
            .map(|t| signed_area(t.map(|v| uv[v as usize])))
            .sum();
        let scaffold_area: f64 = s.triangles.iter().map(|t| signed_area(t.map(pos))).sum();
        assert!(s.triangles.iter().all(|t| signed_area(t.map(pos)) > 0.0));
        // Frame: half side 3 · 2 = 6, area 144; the chart covers 12 of it, the hole (4) and
        // the outside are scaffold.
        assert!((chart_area - 12.0).abs() < 1e-12);
        assert!(
            (chart_area + scaffold_area - 144.0).abs() < 1e-9,
            "{scaffold_area}"
        );
        // Weights: 1% of the chart's energy shared out.
        let w: f64 = s.frames.area.iter().sum();
        assert!((w - 0.01).abs() < 1e-12);
    }

    #[test]
    fn crossing_boundaries_are_refused() {
        let (mut uv, tris) = annulus();
        // Push an inner corner through the outer boundary.
        uv[6] = [3.0, 0.5];
        let edges = boundary_edges(&tris);
        assert!(Scaffold::build(&uv, &edges, 1.0).is_err());
    }
}
