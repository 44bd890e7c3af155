//! Global overlap check of a UV map, UV chart count and seam welding.
//!
//! # Definitions
//!
//! A UV map is a list of UV points `uv` and a list of UV triangles `uv_triangles` (indices
//! into `uv`, one triple per face). Two UV triangles are **adjacent** when they share a UV
//! vertex *index*.
//!
//! * **Overlapping pair**: two non-adjacent UV triangles whose interiors intersect, i.e. no
//!   line separates them with a margin: with ε the tolerance below, for each of the six
//!   edge directions of the two triangles (separating axis theorem, complete for convex
//!   polygons in 2D) the projections of the two triangles onto the edge's normal overlap by
//!   more than ε. Touching along an edge or at a vertex, or overlapping by at most ε, is not
//!   an overlap. Orientation plays no part (a flipped triangle overlaps like any other;
//!   flips themselves are counted by [`super::distortion`], not here). Adjacent triangles are
//!   never tested: how a triangle sits against its neighbours is what flips measure.
//! * **Boundary edge**: an edge (unordered pair of distinct UV indices) used by exactly one
//!   UV triangle. **Boundary intersection**: two boundary edges without a common UV index
//!   that cross transversally: each one's endpoints lie strictly (by more than ε) on
//!   opposite sides of the other one's line. An endpoint touching the other edge, and
//!   collinear edges (the two sides of a seam laid side by side touch, they do not cross;
//!   stacked charts show up as overlapping triangles), are not crossings.
//! * **ε** = [`OVERLAP_REL_TOL`] × the larger side of the bounding box of the tested
//!   triangles (UV units), so the test is scale-free.
//! * **Skipped triangles**: triangles with a non-finite UV coordinate, or with a zero UV area
//!   in the sense of [`super::distortion`] (|A_uv| ≤ [`super::ZERO_AREA_REL_TOL`] · Σ|A_uv|):
//!   their interior is empty, so they overlap nothing. Boundary edges with a non-finite
//!   endpoint, or of zero length, are skipped too; zero-area triangles still count for the topology (which edges
//!   are boundary edges).
//! * **Chart** ([`uv_charts`]): a connected component of the UV triangles, two triangles
//!   being connected when they share a UV vertex index.
//!
//! # Algorithm and cost
//!
//! Candidate pairs come from a uniform grid whose cell size is the mean UV edge length of
//! the tested items, doubled while the grid would have more cells, or the items more cell
//! entries, than 16 per item (so that a sparse layout or a few huge triangles cannot blow it
//! up). Each item is entered in every cell its bounding box touches (a dense array of cells
//! to item lists, filled by counting sort). A cell holding more than 32 items is split
//! recursively into four quadrants (at most 32 times) as long as its items land in at most
//! two quadrants on average: conformal maps crowd many tiny triangles into a small area,
//! where a uniform grid alone would test millions of pairs per cell. A pair is tested only
//! in the one cell (or quadrant) that contains the lower-left corner of the intersection of
//! the two bounding boxes, so it is counted once without any de-duplication. Cost: O(n) for
//! the grid plus the number of candidate pairs (pairs with intersecting bounding boxes in a
//! common cell); memory O(n). Boundary edges and seam welding also group by counting sort.
//!
//! Cells are processed in parallel (rayon); counts are sums and the examples are the
//! lexicographically smallest pairs, so the output does not depend on the number of threads
//! or their timing.

use rayon::prelude::*;

use super::ZERO_AREA_REL_TOL;
use crate::dsu::Dsu;
use crate::geom::{cross2, dot2, sub2, twice_signed_area_uv};
use crate::grid::{Aabb, BoxGrid, Grid, group_by_key};

/// Tolerance of the overlap and crossing tests, relative to the UV extent (see the module
/// documentation).
pub const OVERLAP_REL_TOL: f64 = 1e-9;

/// How many example pairs an [`OverlapReport`] keeps (the lexicographically smallest).
pub const MAX_EXAMPLES: usize = 8;

/// Items per grid cell above which the cell is split into quadrants.
const LEAF_ITEMS: usize = 32;

/// Deepest quadrant split below a grid cell.
const MAX_DEPTH: u32 = 32;

/// Result of [`overlaps`].
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct OverlapReport {
    /// Pairs of non-adjacent UV triangles whose interiors overlap (see the module
    /// documentation).
    pub overlapping_pairs: usize,
    /// Pairs of boundary edges without a common UV vertex that cross.
    pub boundary_intersections: usize,
    /// Boundary edges of the UV map (edges with exactly one triangle).
    pub boundary_edges: usize,
    /// Triangles tested (all but the skipped ones: non-finite or zero UV area).
    pub tested_triangles: usize,
    /// The tolerance ε used, in UV units.
    pub tolerance: f64,
    /// Up to [`MAX_EXAMPLES`] overlapping pairs, the lexicographically smallest, in
    /// increasing order.
    pub examples: Vec<TrianglePair>,
    /// Up to [`MAX_EXAMPLES`] pairs of crossing boundary edges, the lexicographically
    /// smallest, in increasing order.
    pub boundary_examples: Vec<EdgePair>,
}

/// Two UV triangles whose interiors overlap (an example of an [`OverlapReport`]); ordered
/// as the pair (`first`, `second`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct TrianglePair {
    /// The smaller triangle index (into `uv_triangles`).
    pub first: u32,
    /// The larger triangle index, `first < second`.
    pub second: u32,
}

/// Two boundary edges of a UV map that cross (an example of an [`OverlapReport`]), each as
/// its two UV indices, smaller first; ordered as the pair (`first`, `second`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct EdgePair {
    /// The lexicographically smaller edge.
    pub first: [u32; 2],
    /// The larger edge, `first < second`.
    pub second: [u32; 2],
}

/// Pairs found, with the smallest few kept as examples.
#[derive(Clone, Debug, Default)]
struct Hits {
    count: usize,
    examples: Vec<(u32, u32)>,
}

impl Hits {
    fn push(&mut self, pair: (u32, u32)) {
        self.count += 1;
        if self.examples.len() < MAX_EXAMPLES || pair < self.examples[MAX_EXAMPLES - 1] {
            let at = self.examples.partition_point(|p| *p < pair);
            self.examples.insert(at, pair);
            self.examples.truncate(MAX_EXAMPLES);
        }
    }

    fn merge(mut self, o: Hits) -> Hits {
        self.count += o.count;
        self.examples.extend(o.examples);
        self.examples.sort_unstable();
        self.examples.truncate(MAX_EXAMPLES);
        self
    }
}

/// A rectangle of a grid cell's quadrant tree, with the bounds a point must satisfy (besides
/// lying in the grid cell) to belong to it: `lo ≤ p < hi` per axis.
#[derive(Clone, Copy, Debug)]
struct Region {
    /// Geometric extent (where the splitting midpoints are taken).
    min: [f64; 2],
    max: [f64; 2],
    /// Membership bounds from the splits above (±∞ at the grid cell).
    lo: [f64; 2],
    hi: [f64; 2],
}

/// Every pair `(i, j)`, `i < j`, of `active` items with intersecting boxes and no common
/// vertex (`vertices` of an item: its UV indices, repeated to fill three) for which `test`
/// holds, each pair tested once (see the module documentation for the grid).
fn candidate_pairs<F, V>(
    boxes: &[Aabb],
    active: &[u32],
    vertices: V,
    cell_hint: f64,
    test: F,
) -> Hits
where
    F: Fn(u32, u32) -> bool + Sync,
    V: Fn(u32) -> [u32; 3] + Sync,
{
    let items = Items {
        boxes,
        vertices: &vertices,
    };
    if active.len() < 2 {
        return Hits::default();
    }
    let extent = active
        .par_iter()
        .map(|&i| boxes[i as usize])
        .reduce(|| Aabb::EMPTY, Aabb::union);
    let size = [extent.max[0] - extent.min[0], extent.max[1] - extent.min[1]];
    let largest = size[0].max(size[1]);
    if !(largest > 0.0 && largest.is_finite()) {
        // Everything in one point: no interior can overlap another one there, but test all
        // pairs anyway in one cell (the tests decide).
        return leaf_pairs(&items, active, &test, None);
    }
    let mut h = if cell_hint.is_finite() && cell_hint > 0.0 {
        cell_hint
    } else {
        largest / (active.len() as f64).sqrt()
    };
    // At most as many cells as the budget of entries (dense cell array), and at most
    // `budget` entries (each item in ~16 cells at most on average).
    let budget = 16 * active.len() as u64 + 4096;
    h = h.max(largest / budget as f64);
    let grid = loop {
        let grid = Grid::covering(&extent, h);
        if grid.n_cells() <= budget {
            let entries: u64 = active
                .par_iter()
                .map(|&i| grid.cells_touched(&boxes[i as usize]))
                .sum();
            if entries <= budget {
                break grid;
            }
        }
        h *= 2.0;
    };

    // Cell → items (in increasing order within a cell).
    let cells = BoxGrid::new(grid, boxes, active.iter().copied());
    (0..cells.n_cells())
        .into_par_iter()
        .filter(|&c| cells.cell(c).len() >= 2)
        .map(|c| {
            let (cx, cy) = (c as u64 % grid.n[0], c as u64 / grid.n[0]);
            let region = Region {
                min: [
                    grid.origin[0] + cx as f64 * grid.h,
                    grid.origin[1] + cy as f64 * grid.h,
                ],
                max: [
                    grid.origin[0] + (cx + 1) as f64 * grid.h,
                    grid.origin[1] + (cy + 1) as f64 * grid.h,
                ],
                lo: [f64::NEG_INFINITY; 2],
                hi: [f64::INFINITY; 2],
            };
            cell_pairs(&items, cells.cell(c), &test, &grid, (cx, cy), region, 0)
        })
        .reduce(Hits::default, Hits::merge)
}

/// The items of [`candidate_pairs`]: their boxes and UV indices.
struct Items<'a, V> {
    boxes: &'a [Aabb],
    vertices: &'a V,
}

/// Pairs of one grid cell (or quadrant of it), splitting it while that pays.
fn cell_pairs<F, V>(
    all: &Items<'_, V>,
    items: &[u32],
    test: &F,
    grid: &Grid,
    cell: (u64, u64),
    region: Region,
    depth: u32,
) -> Hits
where
    F: Fn(u32, u32) -> bool + Sync,
    V: Fn(u32) -> [u32; 3] + Sync,
{
    let boxes = all.boxes;
    if items.len() > LEAF_ITEMS && depth < MAX_DEPTH {
        let mid = [
            0.5 * (region.min[0] + region.max[0]),
            0.5 * (region.min[1] + region.max[1]),
        ];
        // Quadrant q: bit 0 = right half (x ≥ mid), bit 1 = upper half (y ≥ mid).
        let mut quads: [Vec<u32>; 4] = Default::default();
        for &i in items {
            let b = &boxes[i as usize];
            let xs = [b.min[0] < mid[0], b.max[0] >= mid[0]];
            let ys = [b.min[1] < mid[1], b.max[1] >= mid[1]];
            for (q, quad) in quads.iter_mut().enumerate() {
                if xs[q & 1] && ys[q >> 1] {
                    quad.push(i);
                }
            }
        }
        // Split while items land in at most two quadrants on average: items much smaller
        // than the region get separated further down, items spanning it would only be
        // copied into every quadrant.
        let entries: usize = quads.iter().map(Vec::len).sum();
        if entries <= 2 * items.len() {
            let parts: Vec<(usize, Vec<u32>)> = quads.into_iter().enumerate().collect();
            return parts
                .into_par_iter()
                .map(|(q, sub)| {
                    let (right, up) = (q & 1 == 1, q >> 1 == 1);
                    let r = Region {
                        min: [
                            if right { mid[0] } else { region.min[0] },
                            if up { mid[1] } else { region.min[1] },
                        ],
                        max: [
                            if right { region.max[0] } else { mid[0] },
                            if up { region.max[1] } else { mid[1] },
                        ],
                        lo: [
                            if right { mid[0] } else { region.lo[0] },
                            if up { mid[1] } else { region.lo[1] },
                        ],
                        hi: [
                            if right { region.hi[0] } else { mid[0] },
                            if up { region.hi[1] } else { mid[1] },
                        ],
                    };
                    cell_pairs(all, &sub, test, grid, cell, r, depth + 1)
                })
                .reduce(Hits::default, Hits::merge);
        }
    }
    leaf_pairs(all, items, test, Some((grid, cell, region)))
}

/// All-pairs test within one leaf; `owner` decides which leaf a pair belongs to (the one
/// holding the lower-left corner of the intersection of the two boxes). `None`: one leaf
/// holds everything. The leaf's boxes, UV indices and lower-left cells are gathered first,
/// so that the pair loop reads them from one place: most pairs of neighbouring triangles
/// share a vertex, and only the others reach `test`.
fn leaf_pairs<F, V>(
    all: &Items<'_, V>,
    items: &[u32],
    test: &F,
    owner: Option<(&Grid, (u64, u64), Region)>,
) -> Hits
where
    F: Fn(u32, u32) -> bool + Sync,
    V: Fn(u32) -> [u32; 3] + Sync,
{
    struct Local {
        b: Aabb,
        v: [u32; 3],
        /// The grid cell of the box's lower-left corner. A cell coordinate is a
        /// non-decreasing function of the position, so the cell of the intersection's
        /// lower-left corner (the larger of the two minima per axis) is the larger of the two
        /// boxes' cells per axis.
        cell: [u64; 2],
    }
    let local: Vec<Local> = items
        .iter()
        .map(|&i| {
            let b = all.boxes[i as usize];
            let cell = owner.map_or([0; 2], |(grid, _, _)| {
                [grid.coord(b.min[0], 0), grid.coord(b.min[1], 1)]
            });
            Local {
                b,
                v: (all.vertices)(i),
                cell,
            }
        })
        .collect();
    let mut hits = Hits::default();
    for (a, li) in local.iter().enumerate() {
        for (lj, &j) in local[a + 1..].iter().zip(&items[a + 1..]) {
            if !li.b.intersects(&lj.b) {
                continue;
            }
            if let Some((_, (cx, cy), r)) = owner {
                let p = [li.b.min[0].max(lj.b.min[0]), li.b.min[1].max(lj.b.min[1])];
                if li.cell[0].max(lj.cell[0]) != cx
                    || li.cell[1].max(lj.cell[1]) != cy
                    || !(r.lo[0] <= p[0] && p[0] < r.hi[0] && r.lo[1] <= p[1] && p[1] < r.hi[1])
                {
                    continue;
                }
            }
            if li.v.iter().any(|v| lj.v.contains(v)) {
                continue;
            }
            let i = items[a];
            let (i, j) = if i < j { (i, j) } else { (j, i) };
            if test(i, j) {
                hits.push((i, j));
            }
        }
    }
    hits
}

/// Whether an edge of `a` separates `a` from `b` with a margin: the projections onto the
/// edge's normal overlap by at most `eps` (UV units).
#[inline]
fn separated_by_an_edge_of(a: &[[f64; 2]; 3], b: &[[f64; 2]; 3], eps: f64) -> bool {
    for k in 0..3 {
        let p = a[k];
        let e = sub2(a[(k + 1) % 3], p);
        let n = [-e[1], e[0]];
        let len = (n[0] * n[0] + n[1] * n[1]).sqrt();
        // a[k] and a[k+1] project to 0; the interval of `a` is spanned by 0 and its third
        // corner.
        let s = dot2(sub2(a[(k + 2) % 3], p), n);
        let (amin, amax) = (s.min(0.0), s.max(0.0));
        let q = [
            dot2(sub2(b[0], p), n),
            dot2(sub2(b[1], p), n),
            dot2(sub2(b[2], p), n),
        ];
        let bmin = q[0].min(q[1]).min(q[2]);
        let bmax = q[0].max(q[1]).max(q[2]);
        if amax.min(bmax) - amin.max(bmin) <= eps * len {
            return true;
        }
    }
    false
}

/// Whether the interiors of two UV triangles (either orientation) overlap by more than `eps`
/// (see the module documentation).
pub fn triangles_overlap(a: &[[f64; 2]; 3], b: &[[f64; 2]; 3], eps: f64) -> bool {
    !separated_by_an_edge_of(a, b, eps) && !separated_by_an_edge_of(b, a, eps)
}

/// Whether two segments cross transversally, each one's endpoints lying by more than `eps`
/// on opposite sides of the other one's line (see "boundary intersection" in the module
/// documentation).
pub fn segments_cross(p: [[f64; 2]; 2], q: [[f64; 2]; 2], eps: f64) -> bool {
    let dp = sub2(p[1], p[0]);
    let dq = sub2(q[1], q[0]);
    let (lp, lq) = (dp[0].hypot(dp[1]), dq[0].hypot(dq[1]));
    if lp == 0.0 || lq == 0.0 {
        return false;
    }
    // Signed distances of each segment's endpoints from the other one's line.
    let d1 = cross2(dp, sub2(q[0], p[0])) / lp;
    let d2 = cross2(dp, sub2(q[1], p[0])) / lp;
    let d3 = cross2(dq, sub2(p[0], q[0])) / lq;
    let d4 = cross2(dq, sub2(p[1], q[0])) / lq;
    let opposite = |a: f64, b: f64| (a > eps && b < -eps) || (a < -eps && b > eps);
    opposite(d1, d2) && opposite(d3, d4)
}

/// Whether two segments cross, touch, or come within `eps` of each other (closed segments:
/// an endpoint on the other one, collinear overlaps and near misses all count).
fn segments_meet(p: [[f64; 2]; 2], q: [[f64; 2]; 2], eps: f64) -> bool {
    let (dp, dq) = (sub2(p[1], p[0]), sub2(q[1], q[0]));
    let o = [
        cross2(dp, sub2(q[0], p[0])),
        cross2(dp, sub2(q[1], p[0])),
        cross2(dq, sub2(p[0], q[0])),
        cross2(dq, sub2(p[1], q[0])),
    ];
    // Signs compared, not multiplied: a product of two cross products underflows on tiny
    // coordinates.
    let opposite = |a: f64, b: f64| (a < 0.0 && b > 0.0) || (a > 0.0 && b < 0.0);
    if opposite(o[0], o[1]) && opposite(o[2], o[3]) {
        return true;
    }
    let distance = |x: [f64; 2], s: [[f64; 2]; 2]| {
        let d = sub2(s[1], s[0]);
        let len2 = dot2(d, d);
        let t = if len2 > 0.0 {
            (dot2(sub2(x, s[0]), d) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let r = sub2(x, [s[0][0] + t * d[0], s[0][1] + t * d[1]]);
        r[0].hypot(r[1])
    };
    distance(p[0], q)
        .min(distance(p[1], q))
        .min(distance(q[0], p))
        .min(distance(q[1], p))
        <= eps
}

/// Boundary edges of a UV map: unordered pairs `[a, b]`, `a < b`, of distinct UV indices used
/// by exactly one triangle, sorted.
pub fn boundary_edges(uv_triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let n = uv_triangles
        .par_iter()
        .map(|t| t[0].max(t[1]).max(t[2]) as usize + 1)
        .max()
        .unwrap_or(0);
    // Edges grouped by their smaller end, each listing its larger end.
    let (start, mut ends) = group_by_key(n, |emit| {
        for t in uv_triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a != b {
                    emit(a.min(b) as usize, a.max(b));
                }
            }
        }
    });
    let mut out = Vec::new();
    for a in 0..n {
        let bucket = &mut ends[start[a]..start[a + 1]];
        bucket.sort_unstable();
        let mut k = 0;
        while k < bucket.len() {
            let mut e = k + 1;
            while e < bucket.len() && bucket[e] == bucket[k] {
                e += 1;
            }
            if e - k == 1 {
                out.push([a as u32, bucket[k]]);
            }
            k = e;
        }
    }
    out
}

/// Pairs of `edges` (segments between `uv` points) without a common end that cross by more
/// than `eps` ([`segments_cross`]).
fn crossing_pairs(uv: &[[f64; 2]], edges: &[[u32; 2]], eps: f64) -> Hits {
    edge_pairs(uv, edges, 0.0, |p, q| segments_cross(p, q, eps))
}

/// Pairs of `edges` without a common UV index for which `test` holds, their boxes grown by
/// `margin` to find the candidates.
fn edge_pairs(
    uv: &[[f64; 2]],
    edges: &[[u32; 2]],
    margin: f64,
    test: impl Fn([[f64; 2]; 2], [[f64; 2]; 2]) -> bool + Sync,
) -> Hits {
    let seg = |e: &[u32; 2]| [uv[e[0] as usize], uv[e[1] as usize]];
    let seg_boxes: Vec<Aabb> = edges
        .par_iter()
        .map(|e| {
            let b = Aabb::of(&seg(e));
            Aabb {
                min: [b.min[0] - margin, b.min[1] - margin],
                max: [b.max[0] + margin, b.max[1] + margin],
            }
        })
        .collect();
    let seg_active: Vec<u32> = (0..edges.len() as u32)
        .into_par_iter()
        .filter(|&e| {
            // A segment of zero length crosses nothing.
            let [p, q] = seg(&edges[e as usize]);
            p != q && p.iter().chain(&q).all(|x| x.is_finite())
        })
        .collect();
    let mean_len = if seg_active.is_empty() {
        0.0
    } else {
        seg_active
            .par_iter()
            .map(|&e| {
                let s = seg(&edges[e as usize]);
                let d = sub2(s[1], s[0]);
                d[0].hypot(d[1])
            })
            .sum::<f64>()
            / seg_active.len() as f64
    };
    let ends = |e: u32| {
        let [a, b] = edges[e as usize];
        [a, b, b]
    };
    candidate_pairs(&seg_boxes, &seg_active, ends, mean_len, |i, j| {
        test(seg(&edges[i as usize]), seg(&edges[j as usize]))
    })
}

/// Boundary intersections of a fold-free chart map: pairs of its boundary `edges` that cross,
/// with the tolerance of [`overlaps`] (ε relative to the extent of the edges' end points).
/// For a locally injective map of one connected chart (the conditions of
/// [`injective_by_boundary`]) a crossing means an overlap (the number of preimages of a point
/// is the sum of the boundary loops' winding numbers around it); the converse needs the loops
/// simple, which a loop touching itself at a vertex, or within ε, is not, and which this count
/// does not see ([`injective_by_boundary`] tests it strictly).
pub fn boundary_crossings(uv: &[[f64; 2]], edges: &[[u32; 2]]) -> usize {
    crossing_pairs(uv, edges, edge_tolerance(uv, edges).max(0.0)).count
}

/// ε of [`overlaps`] over the extent of the end points of `edges` (−∞ without edges).
fn edge_tolerance(uv: &[[f64; 2]], edges: &[[u32; 2]]) -> f64 {
    let mut extent = Aabb::EMPTY;
    for e in edges {
        extent = extent.union(Aabb::of(&[uv[e[0] as usize], uv[e[1] as usize]]));
    }
    tolerance_of(&extent)
}

/// ε of [`overlaps`] for a map of this extent: [`OVERLAP_REL_TOL`] × its larger side.
fn tolerance_of(extent: &Aabb) -> f64 {
    OVERLAP_REL_TOL * (extent.max[0] - extent.min[0]).max(extent.max[1] - extent.min[1])
}

/// How far (radians) below 2π the UV angles around a boundary vertex must sum for
/// [`injective_by_boundary`] (its open fan does not wrap around it). An interior vertex's
/// closed fan is counted exactly instead (see there).
pub const FAN_ANGLE_TOL: f64 = 1e-6;

/// Whether the map is proved globally injective from its boundary alone: it is a local
/// homeomorphism of one connected chart whose boundary loops are simple and apart. `false`
/// proves nothing: the full test ([`overlaps`]) must decide.
///
/// A local homeomorphism of a connected chart: every triangle counter-clockwise with an area
/// above the zero-area tolerance ([`super::ZERO_AREA_REL_TOL`] of the total), every directed
/// edge used once and every edge by at most two triangles (a consistently oriented manifold),
/// every vertex on none or two boundary edges (no pinch), one connected piece, and every
/// vertex's fan winding around it once at most. At an interior vertex the closed fan's UV
/// angles sum to 2π·k, k the number of its corner sectors (each counter-clockwise and below π)
/// that the ray from the vertex in +u meets: the corners whose edge to the next corner points
/// down or level and whose edge to the previous one points up, decided by comparing v
/// coordinates, exactly; k must be 1. At a boundary vertex the open fan's UV angles must sum
/// below 2π by [`FAN_ANGLE_TOL`]. For such a map the number of triangles over a point off the
/// boundary's image is the sum of the boundary loops' winding numbers around it (the degree of
/// the map there), so it is at most one everywhere when the loops are simple and disjoint.
/// Those are tested strictly: no two boundary edges without a common vertex cross, touch, or
/// come within the tolerance ε of [`overlaps`] (a loop touching itself at a vertex is not
/// simple; [`boundary_crossings`] does not count it). Cost O(n): a few passes over the
/// triangles, a counting sort of their edges with a small sort per vertex, and the boundary's
/// candidate pairs; against the full test's candidate pairs of all triangles (0.19–0.26 s
/// against 0.77 s at 2.1M triangles).
pub fn injective_by_boundary(uv: &[[f64; 2]], uv_triangles: &[[u32; 3]]) -> bool {
    proved_boundary(uv, uv_triangles).is_some()
}

/// [`overlaps`] of the map of one chart: where [`injective_by_boundary`] proves the map
/// injective, the report the full test gives such a map (no overlapping pair and no crossing,
/// every triangle tested, the same boundary edges and ε), without that test; else the full
/// test's. The proof costs about a third of the full test, on top of it where it fails: for
/// a chart's final map, which is fold-free.
pub fn overlaps_of_chart(uv: &[[f64; 2]], uv_triangles: &[[u32; 3]]) -> OverlapReport {
    let Some(edges) = proved_boundary(uv, uv_triangles) else {
        return overlaps(uv, uv_triangles);
    };
    // Every triangle is above the zero-area tolerance, so all are tested, and ε is over the
    // extent of all of them, as in `overlaps`.
    let extent = uv_triangles
        .par_iter()
        .map(|t| Aabb::of(&t.map(|i| uv[i as usize])))
        .reduce(|| Aabb::EMPTY, Aabb::union);
    OverlapReport {
        overlapping_pairs: 0,
        boundary_intersections: 0,
        boundary_edges: edges.len(),
        tested_triangles: uv_triangles.len(),
        tolerance: tolerance_of(&extent),
        examples: Vec::new(),
        boundary_examples: Vec::new(),
    }
}

/// The boundary edges of a map that [`injective_by_boundary`] proves injective, `None` where
/// it proves nothing.
fn proved_boundary(uv: &[[f64; 2]], uv_triangles: &[[u32; 3]]) -> Option<Vec<[u32; 2]>> {
    // Corners are numbered 3t + k in a u32.
    if uv_triangles.is_empty() || uv_triangles.len() > (u32::MAX / 3) as usize {
        return None;
    }
    let corners = |t: &[u32; 3]| -> [[f64; 2]; 3] { t.map(|i| uv[i as usize]) };
    let total: f64 = uv_triangles
        .par_iter()
        .map(|t| twice_signed_area_uv(&corners(t)).abs())
        .sum();
    let tol = ZERO_AREA_REL_TOL * total;
    let counter_clockwise = uv_triangles
        .par_iter()
        .all(|t| twice_signed_area_uv(&corners(t)) > tol);
    if !(total.is_finite() && total > 0.0 && counter_clockwise) {
        return None;
    }
    let n = uv.len();
    // Corners 3t + k (edge t[k] → t[k + 1]) grouped by the edge's smaller end.
    let (start, by_end) = group_by_key(n, |emit| {
        for (t, tri) in uv_triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                emit(a.min(b) as usize, (3 * t + k) as u32);
            }
        }
    });
    // Per smaller end (in chunks of vertices, one buffer each): its boundary edges, or `None`
    // where an edge is used twice in one direction or by three triangles or more.
    const CHUNK: usize = 4096;
    let boundary: Option<Vec<Vec<[u32; 2]>>> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let (mut ends, mut out) = (Vec::new(), Vec::new());
            for a in c * CHUNK..((c + 1) * CHUNK).min(n) {
                ends.clear();
                ends.extend(by_end[start[a]..start[a + 1]].iter().map(|&c| {
                    let (t, k) = (c as usize / 3, c as usize % 3);
                    let (p, q) = (uv_triangles[t][k], uv_triangles[t][(k + 1) % 3]);
                    (p.max(q), p == a as u32)
                }));
                ends.sort_unstable();
                for group in ends.chunk_by(|x, y| x.0 == y.0) {
                    match group {
                        [(b, _)] => out.push([a as u32, *b]),
                        [(_, f), (_, g)] if f != g => {}
                        _ => return None,
                    }
                }
            }
            Some(out)
        })
        .collect();
    drop((start, by_end));
    let edges: Vec<[u32; 2]> = boundary?.into_iter().flatten().collect();
    if edges.is_empty() {
        // A closed surface has no planar map without overlaps.
        return None;
    }
    let mut boundary_degree = vec![0u8; n];
    for e in &edges {
        for &v in e {
            boundary_degree[v as usize] = boundary_degree[v as usize].saturating_add(1);
        }
    }
    if boundary_degree.iter().any(|&d| d != 0 && d != 2) {
        return None;
    }
    // How often each vertex's fan winds around it. Inside: the fan is closed and its sectors
    // are counter-clockwise and below π, so the angles sum to 2π times the number of sectors
    // that the ray from the vertex in +u meets, the corners (t, v) whose edge to the next
    // corner points down or level and whose edge to the previous one points up (next.v ≤ v.v
    // < prev.v, comparisons of coordinates, exact). On the boundary: the UV angles, which must
    // sum below 2π.
    let mut crossings = vec![0u32; n];
    let mut fan = vec![0.0f64; n];
    let mut pieces = Dsu::new(n);
    for tri in uv_triangles {
        let q = corners(tri);
        for k in 0..3 {
            let v = tri[k] as usize;
            let (next, prev) = (q[(k + 1) % 3], q[(k + 2) % 3]);
            if boundary_degree[v] == 2 {
                let (e1, e2) = (sub2(next, q[k]), sub2(prev, q[k]));
                fan[v] += cross2(e1, e2).atan2(dot2(e1, e2));
            } else if next[1] <= q[k][1] && prev[1] > q[k][1] {
                crossings[v] += 1;
            }
        }
        pieces.union(tri[0], tri[1]);
        pieces.union(tri[0], tri[2]);
    }
    let full = std::f64::consts::TAU;
    let closes_once = uv_triangles.iter().flatten().all(|&v| {
        let v = v as usize;
        if boundary_degree[v] == 2 {
            fan[v] < full - FAN_ANGLE_TOL
        } else {
            crossings[v] == 1
        }
    });
    let root = pieces.find(uv_triangles[0][0]);
    let connected = uv_triangles.iter().all(|t| pieces.find(t[0]) == root);
    if !(closes_once && connected) {
        return None;
    }
    let eps = edge_tolerance(uv, &edges);
    let apart = edge_pairs(uv, &edges, eps, |p, q| segments_meet(p, q, eps)).count == 0;
    apart.then_some(edges)
}

/// Global overlap check of a UV map (see the module documentation for every definition).
///
/// `uv_triangles[t]` indexes `uv` for the corners of triangle `t`; seams (a 3D vertex with
/// several UV indices) are allowed, and corners that should count as one UV vertex must share
/// one index (see [`weld_uv_seams`]). Panics if an index is out of range.
pub fn overlaps(uv: &[[f64; 2]], uv_triangles: &[[u32; 3]]) -> OverlapReport {
    let corners = |t: &[u32; 3]| -> [[f64; 2]; 3] { t.map(|i| uv[i as usize]) };
    let total_area: f64 = uv_triangles
        .par_iter()
        .map(|t| {
            let q = corners(t);
            let a = 0.5 * twice_signed_area_uv(&q).abs();
            if a.is_finite() { a } else { 0.0 }
        })
        .sum();
    let area_tol = ZERO_AREA_REL_TOL * total_area;
    let boxes: Vec<Aabb> = uv_triangles
        .par_iter()
        .map(|t| Aabb::of(&corners(t)))
        .collect();
    let active: Vec<u32> = (0..uv_triangles.len() as u32)
        .into_par_iter()
        .filter(|&t| {
            let q = corners(&uv_triangles[t as usize]);
            let a = 0.5 * twice_signed_area_uv(&q).abs();
            q.iter().flatten().all(|x| x.is_finite()) && a.is_finite() && a > area_tol
        })
        .collect();
    let extent = active
        .par_iter()
        .map(|&t| boxes[t as usize])
        .reduce(|| Aabb::EMPTY, Aabb::union);
    let eps = if active.is_empty() {
        0.0
    } else {
        tolerance_of(&extent)
    };

    // Triangle pairs.
    let mean_edge = if active.is_empty() {
        0.0
    } else {
        active
            .par_iter()
            .map(|&t| {
                let q = corners(&uv_triangles[t as usize]);
                let l = |a: [f64; 2], b: [f64; 2]| {
                    let d = sub2(b, a);
                    d[0].hypot(d[1])
                };
                (l(q[0], q[1]) + l(q[1], q[2]) + l(q[2], q[0])) / 3.0
            })
            .sum::<f64>()
            / active.len() as f64
    };
    let corners_of = |t: u32| uv_triangles[t as usize];
    let tri_hits = candidate_pairs(&boxes, &active, corners_of, mean_edge, |i, j| {
        triangles_overlap(
            &corners(&uv_triangles[i as usize]),
            &corners(&uv_triangles[j as usize]),
            eps,
        )
    });
    drop(boxes);

    // Boundary edges.
    let edges = boundary_edges(uv_triangles);
    let seg_hits = crossing_pairs(uv, &edges, eps);

    OverlapReport {
        overlapping_pairs: tri_hits.count,
        boundary_intersections: seg_hits.count,
        boundary_edges: edges.len(),
        tested_triangles: active.len(),
        tolerance: eps,
        examples: tri_hits
            .examples
            .iter()
            .map(|&(first, second)| TrianglePair { first, second })
            .collect(),
        boundary_examples: seg_hits
            .examples
            .iter()
            .map(|&(i, j)| EdgePair {
                first: edges[i as usize],
                second: edges[j as usize],
            })
            .collect(),
    }
}

/// Number of UV charts: connected components of the UV triangles, two triangles being
/// connected when they share a UV vertex index (so also when they share a UV edge).
/// UV points that no triangle uses are not counted.
pub fn uv_charts(uv_triangles: &[[u32; 3]]) -> usize {
    uv_chart_labels(uv_triangles).count
}

/// The UV charts of a map ([`uv_chart_labels`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct UvChartLabels {
    /// Number of charts (see [`uv_charts`]).
    pub count: usize,
    /// Per UV triangle, its chart `0..count`; charts are numbered in the order of their first
    /// triangle.
    pub labels: Vec<u32>,
}

/// The UV charts (see [`uv_charts`]): their number and, per triangle, its chart.
pub fn uv_chart_labels(uv_triangles: &[[u32; 3]]) -> UvChartLabels {
    let n = uv_triangles
        .iter()
        .flatten()
        .map(|&i| i as usize + 1)
        .max()
        .unwrap_or(0);
    let mut sets = Dsu::new(n);
    for t in uv_triangles {
        for &v in &t[1..] {
            sets.union(t[0], v);
        }
    }
    let mut label_of_root = vec![u32::MAX; n];
    let mut count = 0u32;
    let labels = uv_triangles
        .iter()
        .map(|t| {
            let r = sets.find(t[0]) as usize;
            if label_of_root[r] == u32::MAX {
                label_of_root[r] = count;
                count += 1;
            }
            label_of_root[r]
        })
        .collect();
    UvChartLabels {
        count: count as usize,
        labels,
    }
}

/// Charts that are mirror images: a chart is **mirrored** when its total signed UV area
/// (positive = counter-clockwise in the order of the triangles' corners) is negative. Its
/// triangles are then all flipped in the sense of [`super::distortion`] except where it
/// folds; a map made of mirrored charts is still one-to-one. `labels` as from
/// [`uv_chart_labels`].
pub fn mirrored_charts(
    uv: &[[f64; 2]],
    uv_triangles: &[[u32; 3]],
    n_charts: usize,
    labels: &[u32],
) -> MirroredCharts {
    let mut area = vec![0.0f64; n_charts];
    let mut size = vec![0usize; n_charts];
    for (t, &c) in uv_triangles.iter().zip(labels) {
        let q = t.map(|i| uv[i as usize]);
        let a = twice_signed_area_uv(&q);
        if a.is_finite() {
            area[c as usize] += a;
        }
        size[c as usize] += 1;
    }
    let mirrored: Vec<usize> = (0..n_charts).filter(|&c| area[c] < 0.0).collect();
    MirroredCharts {
        charts: mirrored.len(),
        triangles: mirrored.iter().map(|&c| size[c]).sum(),
    }
}

/// The mirrored charts of a map ([`mirrored_charts`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MirroredCharts {
    /// Charts whose total signed UV area is negative.
    pub charts: usize,
    /// Triangles in those charts.
    pub triangles: usize,
}

/// Welds UV indices that are one UV vertex in disguise: corners of the same 3D vertex
/// (`triangles`) whose UV coordinates are bit-identical (with −0 = +0) get one UV index, the
/// smallest among them. A seam — one 3D vertex with *different* UV coordinates — is kept.
///
/// Exporters differ in how many `vt` they write (one per corner, per UV vertex, …): after
/// welding, the overlap check and the chart count see the same UV topology whatever the
/// exporter chose. Returns new UV triangles indexing the same `uv`. Panics if the two lists
/// differ in length or an index is out of range.
pub fn weld_uv_seams(
    triangles: &[[u32; 3]],
    uv: &[[f64; 2]],
    uv_triangles: &[[u32; 3]],
) -> Vec<[u32; 3]> {
    assert_eq!(
        triangles.len(),
        uv_triangles.len(),
        "weld_uv_seams: triangles and uv_triangles must have the same length"
    );
    let n = triangles
        .par_iter()
        .map(|t| t[0].max(t[1]).max(t[2]) as usize + 1)
        .max()
        .unwrap_or(0);
    // The UV indices of each 3D vertex, then made distinct (sorted) at the start of each
    // vertex's bucket.
    let (start, mut ids) = group_by_key(n, |emit| {
        for (tri, uvt) in triangles.iter().zip(uv_triangles) {
            for k in 0..3 {
                emit(tri[k] as usize, uvt[k]);
            }
        }
    });
    let bits = |i: u32| {
        let p = uv[i as usize];
        [(p[0] + 0.0).to_bits(), (p[1] + 0.0).to_bits()]
    };
    let mut distinct = vec![0u32; n];
    let mut rep = vec![0u32; ids.len()];
    for v in 0..n {
        let s = start[v];
        let bucket = &mut ids[s..start[v + 1]];
        bucket.sort_unstable();
        let mut m = 0;
        for k in 0..bucket.len() {
            if k == 0 || bucket[k] != bucket[m - 1] {
                bucket[m] = bucket[k];
                m += 1;
            }
        }
        distinct[v] = m as u32;
        // Representative: the smallest UV index of this vertex with the same coordinates.
        for a in 0..m {
            let ba = bits(bucket[a]);
            rep[s + a] = (0..a)
                .find(|&b| rep[s + b] == bucket[b] && bits(bucket[b]) == ba)
                .map_or(bucket[a], |b| bucket[b]);
        }
    }
    triangles
        .par_iter()
        .zip(uv_triangles.par_iter())
        .map(|(tri, uvt)| {
            [0, 1, 2].map(|c| {
                let (v, s) = (tri[c] as usize, start[tri[c] as usize]);
                let bucket = &ids[s..s + distinct[v] as usize];
                // Present by construction.
                rep[s + bucket.binary_search(&uvt[c]).unwrap_or(0)]
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn pair(first: u32, second: u32) -> TrianglePair {
        TrianglePair { first, second }
    }

    /// A regular grid of `nx × ny` quads on [0, nx] × [0, ny], two triangles each.
    fn grid(nx: u32, ny: u32) -> (Vec<[f64; 2]>, Vec<[u32; 3]>) {
        let mut uv = Vec::new();
        for j in 0..=ny {
            for i in 0..=nx {
                uv.push([f64::from(i), f64::from(j)]);
            }
        }
        let id = |i: u32, j: u32| j * (nx + 1) + i;
        let mut t = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        (uv, t)
    }

    /// Area of the intersection of two triangles by polygon clipping (an independent
    /// reference for the overlap predicate).
    fn intersection_area(a: &[[f64; 2]; 3], b: &[[f64; 2]; 3]) -> f64 {
        let ccw = |t: &[[f64; 2]; 3]| {
            if cross2(sub2(t[1], t[0]), sub2(t[2], t[0])) < 0.0 {
                [t[0], t[2], t[1]]
            } else {
                *t
            }
        };
        let (a, b) = (ccw(a), ccw(b));
        let mut poly: Vec<[f64; 2]> = a.to_vec();
        for k in 0..3 {
            let (p, q) = (b[k], b[(k + 1) % 3]);
            let side = |x: [f64; 2]| cross2(sub2(q, p), sub2(x, p));
            let mut next = Vec::new();
            for m in 0..poly.len() {
                let (s, e) = (poly[m], poly[(m + 1) % poly.len()]);
                let (ds, de) = (side(s), side(e));
                if ds >= 0.0 {
                    next.push(s);
                }
                if (ds >= 0.0) != (de >= 0.0) {
                    let t = ds / (ds - de);
                    next.push([s[0] + t * (e[0] - s[0]), s[1] + t * (e[1] - s[1])]);
                }
            }
            poly = next;
            if poly.is_empty() {
                return 0.0;
            }
        }
        let mut area = 0.0;
        for m in 0..poly.len() {
            area += cross2(poly[m], poly[(m + 1) % poly.len()]);
        }
        0.5 * area.abs()
    }

    /// O(n²) reference of [`overlaps`]'s counts.
    fn brute_force(uv: &[[f64; 2]], tris: &[[u32; 3]]) -> (usize, usize) {
        let report = overlaps(uv, tris);
        let eps = report.tolerance;
        let corners = |t: &[u32; 3]| t.map(|i| uv[i as usize]);
        let total: f64 = tris
            .iter()
            .map(|t| {
                let q = corners(t);
                0.5 * twice_signed_area_uv(&q).abs()
            })
            .sum();
        let ok = |t: &[u32; 3]| {
            let q = corners(t);
            0.5 * twice_signed_area_uv(&q).abs() > ZERO_AREA_REL_TOL * total
        };
        let mut pairs = 0;
        for i in 0..tris.len() {
            for j in i + 1..tris.len() {
                if ok(&tris[i])
                    && ok(&tris[j])
                    && !tris[i].iter().any(|v| tris[j].contains(v))
                    && triangles_overlap(&corners(&tris[i]), &corners(&tris[j]), eps)
                {
                    pairs += 1;
                }
            }
        }
        let edges = boundary_edges(tris);
        let seg = |e: &[u32; 2]| [uv[e[0] as usize], uv[e[1] as usize]];
        let mut crossings = 0;
        for i in 0..edges.len() {
            for j in i + 1..edges.len() {
                if !edges[i].iter().any(|v| edges[j].contains(v))
                    && segments_cross(seg(&edges[i]), seg(&edges[j]), eps)
                {
                    crossings += 1;
                }
            }
        }
        (pairs, crossings)
    }

    #[test]
    fn two_crossing_triangles_overlap_once() {
        let uv = vec![
            [0.0, 0.0],
            [2.0, 0.0],
            [1.0, 2.0],
            [0.0, 1.0],
            [2.0, 1.0],
            [1.0, -1.0],
        ];
        let tris = vec![[0, 1, 2], [3, 5, 4]];
        let r = overlaps(&uv, &tris);
        assert_eq!(r.overlapping_pairs, 1);
        assert_eq!(r.examples, vec![pair(0, 1)]);
        // Their boundaries cross at 6 points, but pairs of edges that cross are counted:
        // each edge of the star of David crosses two edges of the other triangle.
        assert_eq!(r.boundary_edges, 6);
        assert_eq!(r.boundary_intersections, 6);
        assert_eq!(uv_charts(&tris), 2);
    }

    #[test]
    fn shared_edge_and_touching_triangles_do_not_overlap() {
        // A shared edge (adjacent: not even tested).
        let uv = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]];
        let r = overlaps(&uv, &[[0, 1, 2], [1, 3, 2]]);
        assert_eq!((r.overlapping_pairs, r.boundary_intersections), (0, 0));
        // The same edge with duplicated UV indices: touching along an edge is no overlap.
        let uv = vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [0.0, 1.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
        ];
        let r = overlaps(&uv, &[[0, 1, 2], [3, 4, 5]]);
        assert_eq!((r.overlapping_pairs, r.boundary_intersections), (0, 0));
        assert_eq!(r.boundary_edges, 6);
        // Touching at one vertex, and a vertex on the other's edge (T-junction).
        let uv = vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [0.0, 1.0],
            [1.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [0.5, 0.5],
            [1.5, 1.5],
            [0.5, 1.5],
        ];
        let r = overlaps(&uv, &[[0, 1, 2], [3, 4, 5], [6, 7, 8]]);
        assert_eq!((r.overlapping_pairs, r.boundary_intersections), (0, 0));
    }

    #[test]
    fn identical_and_nested_triangles_overlap() {
        let uv = vec![
            [0.0, 0.0],
            [4.0, 0.0],
            [0.0, 4.0],
            [0.0, 0.0],
            [4.0, 0.0],
            [0.0, 4.0],
            [1.0, 1.0],
            [2.0, 1.0],
            [1.0, 2.0],
        ];
        // 0 and 1 are congruent (other indices), 2 lies inside both; 1 is flipped.
        let r = overlaps(&uv, &[[0, 1, 2], [3, 5, 4], [6, 7, 8]]);
        assert_eq!(r.overlapping_pairs, 3);
        assert_eq!(r.examples, vec![pair(0, 1), pair(0, 2), pair(1, 2)]);
        // The congruent triangles' boundaries coincide: collinear, not crossing.
        assert_eq!(r.boundary_intersections, 0);
    }

    #[test]
    fn fold_free_grid_has_no_overlap() {
        let (mut uv, tris) = grid(40, 30);
        // Jitter the interior vertices a little (stays fold-free).
        for (k, p) in uv.iter_mut().enumerate() {
            let (x, y) = (p[0], p[1]);
            if x > 0.0 && x < 40.0 && y > 0.0 && y < 30.0 {
                p[0] += 0.3 * ((k as f64) * 1.7).sin();
                p[1] += 0.3 * ((k as f64) * 2.3).cos();
            }
        }
        let r = overlaps(&uv, &tris);
        assert_eq!(r.overlapping_pairs, 0);
        assert_eq!(r.boundary_intersections, 0);
        assert_eq!(r.boundary_edges, 2 * (40 + 30));
        assert_eq!(r.tested_triangles, tris.len());
        assert_eq!(uv_charts(&tris), 1);
    }

    #[test]
    fn folded_strip_overlaps() {
        // A strip of 20 × 2 quads along x, folded back onto itself at x = 10 and shifted up by
        // three quarters of its width (and a little along x): the far half lies over the near
        // half, its end crossing the near half's boundary.
        let (mut uv, tris) = grid(20, 2);
        for p in &mut uv {
            if p[0] > 10.0 {
                p[0] = 20.5 - p[0];
                p[1] += 1.5;
            }
        }
        let r = overlaps(&uv, &tris);
        assert!(r.overlapping_pairs > 0, "{r:?}");
        assert!(r.boundary_intersections > 0, "{r:?}");
        let (pairs, crossings) = brute_force(&uv, &tris);
        assert_eq!(
            (r.overlapping_pairs, r.boundary_intersections),
            (pairs, crossings)
        );
        assert_eq!(uv_charts(&tris), 1);
    }

    /// A strip of `nx × 2` quads wound into a spiral: x ↦ angle `turn` · x / nx (radians),
    /// y ↦ radius 3 + `growth` · x + 0.3 y. Fold-free; it overlaps itself where a turn's
    /// growth is below the strip's width 0.6.
    fn spiral(nx: u32, turn: f64, growth: f64) -> (Vec<[f64; 2]>, Vec<[u32; 3]>) {
        let (mut uv, tris) = grid(nx, 2);
        for p in &mut uv {
            // Clockwise in x, outwards in y: counter-clockwise triangles.
            let (a, r) = (
                -turn * p[0] / f64::from(nx),
                3.0 + growth * p[0] + 0.3 * p[1],
            );
            *p = [r * a.cos(), r * a.sin()];
        }
        (uv, tris)
    }

    fn full_test(uv: &[[f64; 2]], tris: &[[u32; 3]]) -> bool {
        let r = overlaps(uv, tris);
        r.overlapping_pairs == 0 && r.boundary_intersections == 0
    }

    #[test]
    fn the_boundary_proves_a_fold_free_chart_injective() {
        let (mut uv, tris) = grid(40, 30);
        for (k, p) in uv.iter_mut().enumerate() {
            if p[0] > 0.0 && p[0] < 40.0 && p[1] > 0.0 && p[1] < 30.0 {
                p[0] += 0.3 * ((k as f64) * 1.7).sin();
                p[1] += 0.3 * ((k as f64) * 2.3).cos();
            }
        }
        assert!(injective_by_boundary(&uv, &tris));
        // Wound 2.5 times around: clear of itself where each turn grows by more than the
        // strip's width (1.2 here), over itself where it grows by less (0.276; 0.3 would put
        // the next turn's inner edge exactly through a vertex of the first end, a loop
        // touching itself, which the strict test refuses too).
        let (uv, tris) = spiral(300, 5.0 * std::f64::consts::PI, 0.01);
        assert!(injective_by_boundary(&uv, &tris));
        assert!(full_test(&uv, &tris));
        for growth in [0.0023, 0.0025] {
            let (uv, tris) = spiral(300, 5.0 * std::f64::consts::PI, growth);
            assert!(!injective_by_boundary(&uv, &tris), "growth {growth}");
            assert!(!full_test(&uv, &tris));
        }
    }

    /// What the boundary proves injective, the full test finds injective: 400 random jitters of
    /// a strip (some folded) wound into spirals of random turn and growth, many of them
    /// proved and many overlapping.
    #[test]
    fn what_the_boundary_proves_the_full_test_confirms() {
        let mut rng = crate::rng::SplitMix64::new(7);
        let (mut proved, mut overlapping) = (0, 0);
        for _ in 0..400 {
            let (turn, growth) = (rng.range(0.5, 12.0), rng.range(0.0, 0.05));
            let (mut uv, tris) = grid(10, 2);
            // Up to 0.3 of a quad: some fold, most do not.
            let jitter = rng.range(0.0, 0.3);
            for p in &mut uv {
                p[0] += jitter * rng.symmetric();
                p[1] += jitter * rng.symmetric();
            }
            for p in &mut uv {
                let (a, r) = (-turn * p[0] / 10.0, 3.0 + 10.0 * growth * p[0] + 0.3 * p[1]);
                *p = [r * a.cos(), r * a.sin()];
            }
            let full = full_test(&uv, &tris);
            if injective_by_boundary(&uv, &tris) {
                assert!(full, "turn {turn}, growth {growth}");
                proved += 1;
            }
            overlapping += usize::from(!full);
            // The chart's report is the full test's, proved or not: counts, boundary edges,
            // triangles tested, ε and examples.
            assert_eq!(
                overlaps_of_chart(&uv, &tris),
                overlaps(&uv, &tris),
                "turn {turn}, growth {growth}"
            );
        }
        assert!(
            proved >= 50 && overlapping >= 50,
            "{proved} proved, {overlapping} overlapping"
        );
    }

    #[test]
    fn the_boundary_proves_nothing_where_the_chart_is_not_locally_injective() {
        // A fan of 12 triangles of 60° each around one vertex: it wraps twice (the full test
        // cannot see it either: all its triangles share that vertex).
        let mut uv = vec![[0.0, 0.0]];
        for k in 0..12 {
            let a = f64::from(k) * std::f64::consts::FRAC_PI_3;
            uv.push([a.cos(), a.sin()]);
        }
        let fan: Vec<[u32; 3]> = (0..12).map(|k| [0, 1 + k, 1 + (k + 1) % 12]).collect();
        assert!(!injective_by_boundary(&uv, &fan));
        // Open, its centre on the boundary: 7 of them (420°) wrap past a full turn, 5 do not.
        let open =
            |sectors: u32| -> Vec<[u32; 3]> { (0..sectors).map(|k| [0, 1 + k, 2 + k]).collect() };
        let mut open_uv = vec![[0.0, 0.0]];
        for k in 0..8 {
            let a = f64::from(k) * std::f64::consts::FRAC_PI_3 + 0.1;
            open_uv.push([a.cos(), a.sin()]);
        }
        assert!(!injective_by_boundary(&open_uv, &open(7)));
        assert!(injective_by_boundary(&open_uv[..7], &open(5)));
        // A flipped triangle; two pieces (one inside the other); a directed edge used twice.
        let (mut uv, tris) = grid(4, 4);
        uv[6] = [3.5, 3.5];
        assert!(!injective_by_boundary(&uv, &tris));
        let (uv, mut tris) = grid(4, 4);
        let (mut inner_uv, inner) = grid(1, 1);
        inner_uv
            .iter_mut()
            .for_each(|p| *p = [1.2 + 0.5 * p[0], 1.2 + 0.5 * p[1]]);
        let mut all_uv = uv.clone();
        all_uv.extend(inner_uv);
        tris.extend(inner.iter().map(|t| t.map(|v| v + uv.len() as u32)));
        assert!(!injective_by_boundary(&all_uv, &tris));
        assert!(!full_test(&all_uv, &tris));
        let (uv, mut tris) = grid(2, 2);
        tris.push(tris[0]);
        assert!(!injective_by_boundary(&uv, &tris));
    }

    #[test]
    fn degenerate_and_non_finite_triangles_are_skipped() {
        let uv = vec![
            [0.0, 0.0],
            [2.0, 0.0],
            [0.0, 2.0],
            [0.5, 0.5],
            [1.0, 1.0],
            [1.5, 1.5],
            [f64::NAN, 0.0],
        ];
        // Triangle 1 is collinear inside triangle 0, triangle 2 has a NaN corner.
        let r = overlaps(&uv, &[[0, 1, 2], [3, 4, 5], [3, 6, 5]]);
        assert_eq!(r.overlapping_pairs, 0);
        assert_eq!(r.tested_triangles, 1);
        assert!(overlaps(&[], &[]) == OverlapReport::default());
    }

    #[test]
    fn two_stacked_copies_of_a_large_grid() {
        // 2 × 100,800 triangles: copy B has the same UV coordinates as copy A under other
        // indices. Each triangle overlaps exactly its twin (its twin's neighbours only touch
        // it); the boundaries coincide (collinear: no crossing).
        let (nx, ny) = (360, 140);
        let (uv_a, tris_a) = grid(nx, ny);
        let n = uv_a.len() as u32;
        let mut uv = uv_a.clone();
        uv.extend_from_slice(&uv_a);
        let mut tris = tris_a.clone();
        tris.extend(tris_a.iter().map(|t| t.map(|i| i + n)));
        assert!(tris.len() > 200_000);
        let r = overlaps(&uv, &tris);
        assert_eq!(r.overlapping_pairs, tris_a.len());
        assert_eq!(r.examples[0], pair(0, tris_a.len() as u32));
        assert_eq!(r.boundary_intersections, 0);
        assert_eq!(r.boundary_edges, 4 * (nx + ny) as usize);
        assert_eq!(uv_charts(&tris), 2);
        // One copy alone is clean.
        let r = overlaps(&uv_a, &tris_a);
        assert_eq!((r.overlapping_pairs, r.boundary_intersections), (0, 0));
    }

    #[test]
    fn crowded_tiny_triangles_are_split_into_quadrants() {
        // One big triangle and 3000 disjoint tiny ones in a corner of one grid cell: the
        // quadrant split must still find exactly the tiny ones under the big one.
        let mut uv = vec![[0.0, 0.0], [1000.0, 0.0], [0.0, 1000.0]];
        let mut tris = vec![[0, 1, 2]];
        for k in 0..3000u32 {
            let (i, j) = (f64::from(k % 60), f64::from(k / 60));
            let o = [1001.0 + i * 1e-3, j * 1e-3];
            let b = uv.len() as u32;
            uv.extend([o, [o[0] + 5e-4, o[1]], [o[0], o[1] + 5e-4]]);
            tris.push([b, b + 1, b + 2]);
        }
        // Move the first 100 tiny ones under the big triangle.
        for t in &tris[1..=100] {
            for &v in t {
                uv[v as usize][0] -= 1000.0;
                uv[v as usize][1] += 10.0;
            }
        }
        let r = overlaps(&uv, &tris);
        assert_eq!(r.overlapping_pairs, 100);
        assert_eq!(r.boundary_intersections, 0);
    }

    #[test]
    fn weld_merges_duplicated_uvs_of_one_vertex_only() {
        // Two triangles sharing 3D edge (1, 2); the second one's vt are duplicated: corner 1 at
        // the same UV (welded), corner 2 at another UV (a seam, kept). Vertex 3 shares vertex
        // 0's UV but is another 3D vertex (not welded).
        let tris = [[0, 1, 2], [1, 3, 2]];
        let uv = vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [0.0, 1.0],
            [1.0, 0.0],
            [0.0, 0.0],
            [0.0, -1.0],
        ];
        let uvt = [[0, 1, 2], [3, 4, 5]];
        assert_eq!(weld_uv_seams(&tris, &uv, &uvt), vec![[0, 1, 2], [1, 4, 5]]);
        assert_eq!(uv_charts(&uvt), 2);
        assert_eq!(uv_charts(&weld_uv_seams(&tris, &uv, &uvt)), 1);
    }

    #[test]
    fn chart_labels_and_mirrored_charts() {
        // Two separate triangles: the second one mirrored.
        let uv = vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [0.0, 1.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [3.0, 0.0],
        ];
        let tris = [[0, 1, 2], [3, 4, 5], [1, 2, 0]];
        let charts = uv_chart_labels(&tris);
        assert_eq!((charts.count, charts.labels.clone()), (2, vec![0, 1, 0]));
        assert_eq!(
            mirrored_charts(&uv, &tris, charts.count, &charts.labels),
            MirroredCharts {
                charts: 1,
                triangles: 1
            }
        );
    }

    #[test]
    fn segment_predicate() {
        let s = |a: [f64; 2], b: [f64; 2]| [a, b];
        let eps = 1e-9;
        assert!(segments_cross(
            s([0.0, 0.0], [2.0, 2.0]),
            s([0.0, 2.0], [2.0, 0.0]),
            eps
        ));
        // T-junction, touching endpoints, parallel: no.
        assert!(!segments_cross(
            s([0.0, 0.0], [2.0, 0.0]),
            s([1.0, 0.0], [1.0, 1.0]),
            eps
        ));
        assert!(!segments_cross(
            s([0.0, 0.0], [1.0, 0.0]),
            s([1.0, 0.0], [2.0, 1.0]),
            eps
        ));
        assert!(!segments_cross(
            s([0.0, 0.0], [1.0, 0.0]),
            s([0.0, 1.0], [1.0, 1.0]),
            eps
        ));
        // Collinear, overlapping or end to end: no.
        assert!(!segments_cross(
            s([0.0, 0.0], [2.0, 0.0]),
            s([1.0, 0.0], [3.0, 0.0]),
            eps
        ));
        assert!(!segments_cross(
            s([0.0, 0.0], [1.0, 0.0]),
            s([1.0, 0.0], [3.0, 0.0]),
            eps
        ));
    }

    /// Random triangles: on a coarse integer lattice (many touching and collinear cases) or
    /// anywhere in a square.
    fn random_soup() -> impl Strategy<Value = (bool, Vec<[f64; 2]>, Vec<[u32; 3]>)> {
        (any::<bool>(), 2usize..40).prop_flat_map(|(lattice, n)| {
            let coord = if lattice {
                (0u8..7).prop_map(f64::from).boxed()
            } else {
                (0.0f64..10.0).boxed()
            };
            (
                proptest::collection::vec([coord.clone(), coord], 3 * n),
                proptest::collection::vec([0usize..3 * n, 0usize..3 * n, 0usize..3 * n], n),
                any::<bool>(),
            )
                .prop_map(move |(pts, shared, share)| {
                    let uv: Vec<[f64; 2]> = pts.iter().map(|p| [p[0], p[1]]).collect();
                    let tris = (0..n as u32)
                        .map(|t| {
                            if share {
                                // Some shared indices: adjacency and boundary edges.
                                let s = shared[t as usize];
                                [s[0] as u32, s[1] as u32, s[2] as u32]
                            } else {
                                [3 * t, 3 * t + 1, 3 * t + 2]
                            }
                        })
                        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
                        .collect();
                    (lattice, uv, tris)
                })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn grid_counts_match_brute_force((_lattice, uv, tris) in random_soup()) {
            let r = overlaps(&uv, &tris);
            let (pairs, crossings) = brute_force(&uv, &tris);
            prop_assert_eq!(r.overlapping_pairs, pairs);
            prop_assert_eq!(r.boundary_intersections, crossings);
            prop_assert!(r.examples.windows(2).all(|w| w[0] < w[1]));
            prop_assert_eq!(r.examples.len(), pairs.min(MAX_EXAMPLES));
        }

        #[test]
        fn overlap_predicate_matches_clipped_area((lattice, uv, tris) in random_soup()) {
            // A sizeable clipped area is an overlap. On the lattice (small integers: clipping
            // is exact enough) a true overlap has a sizeable area (rational vertices of
            // bounded denominators) and touching leaves none, so there the converse holds
            // too; off it, the clipped area of a deep but thin sliver overlap can round to 0.
            for i in 0..tris.len() {
                for j in i + 1..tris.len() {
                    let a = tris[i].map(|v| uv[v as usize]);
                    let b = tris[j].map(|v| uv[v as usize]);
                    let area_a = 0.5 * cross2(sub2(a[1], a[0]), sub2(a[2], a[0])).abs();
                    let area_b = 0.5 * cross2(sub2(b[1], b[0]), sub2(b[2], b[0])).abs();
                    if area_a < 1e-6 || area_b < 1e-6 {
                        continue;
                    }
                    let clipped = intersection_area(&a, &b);
                    let sat = triangles_overlap(&a, &b, 1e-9 * 10.0);
                    if clipped > 1e-7 {
                        prop_assert!(sat, "{:?} {:?} area {}", a, b, clipped);
                    } else if lattice && clipped < 1e-14 {
                        prop_assert!(!sat, "{:?} {:?} area {}", a, b, clipped);
                    }
                }
            }
        }
    }
}
