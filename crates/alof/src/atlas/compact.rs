//! Packing cuts: a chart that fills its bounding rectangle poorly (a body with outstretched
//! limbs, a wing on a fuselage) is cut along a straight line of its UV map into pieces whose
//! rectangles take less room in all, so the atlas packs denser.
//!
//! The map is not solved again: each piece keeps its UVs, so every triangle keeps its
//! stretch, and a piece of a fold-free, overlap-free chart is fold-free and overlap-free. A cut
//! only adds seams, so it is kept only where it pays for them.
//!
//! **Cost of the atlas** (the room the charts need, surface units²):
//! C = max(Σ bᵢ / [`PACKING_EFFICIENCY`], S²). bᵢ is the area of chart i's minimum-area
//! rectangle (convex hull and rotating calipers, as the packer turns a chart) with each side
//! grown by g; S is the longest of the charts' least longer sides (the shorter of the
//! rectangle's longer side and the hull's smallest bounding square), grown by g. The S² term
//! is what a square atlas costs a few large charts: there only a cut that shortens the longest
//! one pays. g = (2·padding + 1) / s is the padding in surface units (on the safe side: the
//! packer keeps `padding` texels between charts, and rasterizing adds up to a texel), at the
//! fixed density s or else at the estimate s = resolution · √([`ESTIMATED_UTILIZATION`] / Σ
//! chart areas) (texels per unit).
//!
//! **Candidate cuts of a set of triangles** (a chart, or a piece of one). For each of
//! [`DIRECTIONS`] directions d and each of [`CUTS_PER_DIRECTION`] area quantiles t of the
//! triangle centroids' projections on d, the triangles split by centroid · d < t.
//! [`SEAM_SMOOTHING_ROUNDS`] in-place sweeps move a triangle across where its edges to the
//! other side are longer than those to its own (a shorter seam; on fans of slivers, no comb).
//! Each side falls into its edge-connected components, and a component under
//! [`MIN_PIECE_TRIANGLES`] triangles or 2% of the set's area joins the neighbour it shares the
//! longest border with. A piece's box is measured on its border vertices (the hull of a piece
//! of a fold-free map). The cut gains (C before − C after) / C before and scores
//! gain − w · L / √A, w the seam weight (`AtlasOptions::seam_weight`, [`SEAM_WEIGHT`] by
//! default), L the 3D length of the edges between its pieces (input units) and A the area of
//! all charts.
//!
//! **Kept**, in rounds (at most [`MAX_ROUNDS`]): each round measures the whole atlas, then
//! finds the best cut of every set still open, in parallel. The best-scoring cut with a gain
//! of at least [`MIN_GAIN`] and a positive score is made whose pieces are manifold (one fan
//! per vertex: no piece touches itself at a vertex), fit the chart's budget of
//! [`MAX_PIECES_PER_CHART`] pieces and, where the chart is within the stretch bounds, are
//! within them too (a piece's L² and L∞ are normalised by its own areas); its pieces stay
//! open. A set without such a cut closes. A set that fills at least [`GOOD_FILL`] of its
//! unpadded rectangle, has fewer than 2 × [`MIN_PIECE_TRIANGLES`] triangles, or could not gain
//! [`MIN_GAIN`] even if its pieces filled their boxes, is not tried.

use rayon::prelude::*;

use crate::cut::graph::{EdgeGraph, NONE};
use crate::geom::{signed_area_uv, triangle_area_3d};
use crate::layout::{convex_hull, min_area_rotation, min_square_rotation};
use crate::mesh::{Topology, TriMesh};
use crate::metrics::{distortion, overlaps_of_chart};
use crate::pipeline::{Piece, Timings};

use super::merge::part_of;

/// Directions of the cut lines (kπ / 16: 11.25° apart).
pub const DIRECTIONS: usize = 16;
/// Cut positions tried per direction: the area quantiles j / 16 (j = 1..15) of the centroids.
pub const CUTS_PER_DIRECTION: usize = 15;
/// Least relative gain in the atlas cost for a cut to be kept.
pub const MIN_GAIN: f64 = 0.001;
/// Weight of the seam (3D length over √(area of all charts)) against the gain: the default of
/// `AtlasOptions::seam_weight` (charts against utilization for other weights: docs/atlas.md,
/// "Figures").
pub const SEAM_WEIGHT: f64 = 0.02;
/// Most pieces one chart is cut into.
pub const MAX_PIECES_PER_CHART: usize = 16;
/// Fewest triangles of a piece (smaller components join a neighbour).
pub const MIN_PIECE_TRIANGLES: usize = 16;
/// A chart covering this fraction of its (unpadded) box is not cut.
pub const GOOD_FILL: f64 = 0.9;
/// The utilization assumed to estimate the density before packing.
pub const ESTIMATED_UTILIZATION: f64 = 0.6;
/// Sweeps of seam smoothing (a triangle whose edges to the other side are the longer moves).
pub const SEAM_SMOOTHING_ROUNDS: usize = 2;

/// Rounds of cuts (each cuts every open chart or piece at most once).
pub const MAX_ROUNDS: usize = 6;
/// The share of the atlas that packed boxes fill, for the cost of the module doc.
pub const PACKING_EFFICIENCY: f64 = 0.9;

/// Smallest share of the area of the set being cut a piece may have (smaller components join
/// a neighbour).
const MIN_PIECE_AREA: f64 = 0.02;

/// A chart's triangles, their UV projections and edge neighbours, for the cut search.
struct Shape<'a> {
    mesh: &'a TriMesh,
    uv: &'a [[f64; 2]],
    /// `neighbour[t]`: the triangles sharing an edge with t, each with that edge's 3D length,
    /// in no particular order; NONE in the slots of t's border edges.
    neighbour: Vec<[(u32, f64); 3]>,
    /// UV area of each triangle (surface units²).
    area: Vec<f64>,
    /// Padding in surface units, g of the module doc.
    pad: f64,
    /// The stretch bounds (L², L∞) that every piece must keep, where the chart keeps them.
    keep_within: Option<[f64; 2]>,
}

/// The padded box of a set of triangles (surface units).
#[derive(Clone, Copy, Debug, Default)]
struct Measure {
    /// The least area of the padded boxes over the DIRECTIONS / 2 orientations.
    area: f64,
    /// The least longer side of those boxes.
    side: f64,
}

impl Measure {
    /// The box of `points` (UVs, surface units): their convex hull's minimum-area rectangle
    /// (rotating calipers, as the packer turns a chart) with each side grown by `pad`, and the
    /// shorter of its longer side and the side of the hull's smallest bounding square, grown
    /// by `pad`. Fewer than 3 distinct or only collinear points: a segment's box.
    fn of_points(points: &[[f64; 2]], pad: f64) -> Measure {
        Measure::of_points_above(points, pad, f64::NEG_INFINITY)
    }

    /// [`Measure::of_points`] where only a side above `matters` counts: a box whose padded
    /// rectangle's longer side is at most `matters` keeps that side (an upper bound of the
    /// square's, and as irrelevant), without the smallest square's search.
    fn of_points_above(points: &[[f64; 2]], pad: f64, matters: f64) -> Measure {
        let hull = convex_hull(points);
        if hull.len() < 3 {
            let len = match (hull.first(), hull.last()) {
                (Some(a), Some(b)) => (b[0] - a[0]).hypot(b[1] - a[1]),
                _ => 0.0,
            };
            return Measure {
                area: (len + pad) * pad,
                side: len + pad,
            };
        }
        let n = hull.len() as f64;
        let g = hull
            .iter()
            .fold([0.0; 2], |s, p| [s[0] + p[0] / n, s[1] + p[1] / n]);
        let centred: Vec<[f64; 2]> = hull.iter().map(|p| [p[0] - g[0], p[1] - g[1]]).collect();
        let sides = |(c, s): (f64, f64)| {
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for p in &centred {
                let q = [c * p[0] - s * p[1], s * p[0] + c * p[1]];
                for k in 0..2 {
                    lo[k] = lo[k].min(q[k]);
                    hi[k] = hi[k].max(q[k]);
                }
            }
            [hi[0] - lo[0], hi[1] - lo[1]]
        };
        let [w, h] = sides(min_area_rotation(&centred));
        let area = (w + pad) * (h + pad);
        if w.max(h) + pad <= matters {
            return Measure {
                area,
                side: w.max(h) + pad,
            };
        }
        let [ws, hs] = sides(min_square_rotation(&centred));
        Measure {
            area,
            side: w.max(h).min(ws.max(hs)) + pad,
        }
    }
}

/// The whole atlas's cost (surface units²): the room the boxes need at the packing's
/// efficiency, or the square the longest chart needs, whichever is larger.
fn atlas_cost(boxes: f64, side: f64) -> f64 {
    (boxes / PACKING_EFFICIENCY).max(side * side)
}

/// The rest of the atlas, while one set of triangles is cut.
#[derive(Clone, Copy, Debug)]
struct Context {
    /// Σ padded box areas of the other sets.
    boxes: f64,
    /// The longest least side of the other sets.
    side: f64,
    /// √(Σ chart areas): the seam's scale.
    scale: f64,
    /// The seam's weight against the gain ([`SEAM_WEIGHT`] by default).
    seam_weight: f64,
}

/// The unit direction kπ / DIRECTIONS.
fn direction(k: usize) -> [f64; 2] {
    let a = k as f64 * std::f64::consts::PI / DIRECTIONS as f64;
    [a.cos(), a.sin()]
}

impl<'a> Shape<'a> {
    fn new(
        mesh: &'a TriMesh,
        uv: &'a [[f64; 2]],
        pad: f64,
        keep_within: Option<[f64; 2]>,
    ) -> Shape<'a> {
        let graph = EdgeGraph::new(mesh);
        let mut neighbour = vec![[(NONE, 0.0); 3]; mesh.n_triangles()];
        let mut filled = vec![0u8; mesh.n_triangles()];
        for (e, f) in graph.faces.iter().enumerate() {
            if f[1] == NONE {
                continue;
            }
            for (a, b) in [(f[0], f[1]), (f[1], f[0])] {
                let slot = &mut filled[a as usize];
                if (*slot as usize) < 3 {
                    neighbour[a as usize][*slot as usize] = (b, graph.length[e]);
                    *slot += 1;
                }
            }
        }
        let area = mesh
            .triangles
            .iter()
            .map(|t| signed_area_uv(t.map(|v| uv[v as usize])).abs())
            .collect();
        Shape {
            mesh,
            uv,
            neighbour,
            area,
            pad,
            keep_within,
        }
    }

    /// The padded box of the triangles `set` ([`Measure::of_points`] of their vertices).
    fn measure(&self, set: &[u32]) -> Measure {
        self.measure_grown(set, self.pad)
    }

    /// [`Shape::measure`] with each side grown by `pad` instead of the padding.
    fn measure_grown(&self, set: &[u32], pad: f64) -> Measure {
        let points: Vec<[f64; 2]> = set
            .iter()
            .flat_map(|&t| self.mesh.triangles[t as usize].map(|v| self.uv[v as usize]))
            .collect();
        Measure::of_points(&points, pad)
    }

    /// The unpadded fill of `set`: its area over its minimum-area rectangle's.
    fn fill(&self, set: &[u32]) -> f64 {
        let area: f64 = set.iter().map(|&t| self.area[t as usize]).sum();
        area / self.measure_grown(set, 0.0).area.max(f64::MIN_POSITIVE)
    }
}

/// Per triangle of a set (by its index i in the set), its edge neighbours as indices into the
/// set (NONE outside it, or across a border edge) with the shared edge's 3D length, in the
/// order of [`Shape::neighbour`]. `local[t]` is t's index in `set` (u32::MAX outside). Built
/// once per set for the cuts tried on it, which then read no chart-wide array.
fn set_adjacency(shape: &Shape, set: &[u32], local: &[u32]) -> Vec<[(u32, f64); 3]> {
    set.iter()
        .map(|&t| {
            shape.neighbour[t as usize].map(|(u, len)| {
                let inside = u != NONE && local[u as usize] != u32::MAX;
                (if inside { local[u as usize] } else { NONE }, len)
            })
        })
        .collect()
}

/// A cut of a set of triangles: its pieces and score.
struct Cut {
    pieces: Vec<Vec<u32>>,
    score: f64,
}

/// Seam smoothing of the split `side` of a set (`adjacency`: its [`set_adjacency`]), in place
/// (a synchronous update would swap the two sides of an alternating fan back and forth):
/// [`SEAM_SMOOTHING_ROUNDS`] sweeps move a triangle across where its edges to the other side
/// are longer than those to its own, which shortens the seam.
fn smooth(adjacency: &[[(u32, f64); 3]], side: &mut [bool]) {
    for _ in 0..SEAM_SMOOTHING_ROUNDS {
        for i in 0..adjacency.len() {
            let (mut own, mut other) = (0.0, 0.0);
            for &(j, len) in &adjacency[i] {
                if j != NONE {
                    if side[j as usize] == side[i] {
                        own += len;
                    } else {
                        other += len;
                    }
                }
            }
            if other > own {
                side[i] = !side[i];
            }
        }
    }
}

/// The pieces of `set` cut by the line centroid · d = `threshold` (`centroid[i]`: that of
/// `set[i]`; module doc), with the seam's 3D length and the pieces' Σ box areas and longest
/// side; `None` where one piece is left. `adjacency`: the set's [`set_adjacency`]. A piece's
/// side is exact only above `side_matters` (the longest side of the rest of the atlas: below
/// it no piece's side changes the atlas cost; [`Measure::of_points_above`]).
fn cut_at(
    shape: &Shape,
    set: &[u32],
    adjacency: &[[(u32, f64); 3]],
    centroid: &[f64],
    threshold: f64,
    side_matters: f64,
) -> Option<(Vec<Vec<u32>>, f64, Measure)> {
    let n = set.len();
    let mut side: Vec<bool> = centroid.iter().map(|&c| c >= threshold).collect();
    smooth(adjacency, &mut side);
    // Edge-connected components of each side.
    let mut comp = vec![u32::MAX; n];
    let mut sizes: Vec<(usize, f64)> = Vec::new();
    let mut members: Vec<Vec<u32>> = Vec::new();
    let mut stack = Vec::new();
    for start in 0..n {
        if comp[start] != u32::MAX {
            continue;
        }
        let c = sizes.len() as u32;
        let (mut count, mut area) = (0usize, 0.0);
        comp[start] = c;
        stack.push(start);
        let mut list = Vec::new();
        while let Some(i) = stack.pop() {
            count += 1;
            list.push(i as u32);
            area += shape.area[set[i] as usize];
            for &(j, _) in &adjacency[i] {
                if j != NONE {
                    let j = j as usize;
                    if comp[j] == u32::MAX && side[j] == side[i] {
                        comp[j] = c;
                        stack.push(j);
                    }
                }
            }
        }
        sizes.push((count, area));
        members.push(list);
    }
    if sizes.len() < 2 {
        return None;
    }
    // Small components join the neighbour with the longest shared border, smallest first.
    let total: f64 = sizes.iter().map(|s| s.1).sum();
    let mut root: Vec<u32> = (0..sizes.len() as u32).collect();
    fn find(root: &mut [u32], mut c: u32) -> u32 {
        while root[c as usize] != c {
            root[c as usize] = root[root[c as usize] as usize];
            c = root[c as usize];
        }
        c
    }
    let mut order: Vec<u32> = (0..sizes.len() as u32).collect();
    order.sort_by(|&a, &b| {
        sizes[a as usize]
            .1
            .total_cmp(&sizes[b as usize].1)
            .then(a.cmp(&b))
    });
    let mut merged = sizes.clone();
    for &c in &order {
        let c = find(&mut root, c);
        let (count, area) = merged[c as usize];
        if count >= MIN_PIECE_TRIANGLES && area >= MIN_PIECE_AREA * total {
            continue;
        }
        let mut border: Vec<(u32, f64)> = Vec::new();
        for &i in &members[c as usize] {
            for &(j, len) in &adjacency[i as usize] {
                if j != NONE {
                    let o = find(&mut root, comp[j as usize]);
                    if o != c {
                        border.push((o, len));
                    }
                }
            }
        }
        border.sort_by_key(|b| b.0);
        let mut best: Option<(u32, f64)> = None;
        for group in border.chunk_by(|a, b| a.0 == b.0) {
            let len: f64 = group.iter().map(|b| b.1).sum();
            if best.is_none_or(|b| len > b.1) {
                best = Some((group[0].0, len));
            }
        }
        if let Some((o, _)) = best {
            root[c as usize] = o;
            let moved = std::mem::take(&mut members[c as usize]);
            members[o as usize].extend(moved);
            merged[o as usize].0 += count;
            merged[o as usize].1 += area;
        }
    }
    let mut label = vec![u32::MAX; sizes.len()];
    let mut pieces: Vec<Vec<u32>> = Vec::new();
    let mut piece_of = vec![0u32; n];
    for i in 0..n {
        let r = find(&mut root, comp[i]) as usize;
        if label[r] == u32::MAX {
            label[r] = pieces.len() as u32;
            pieces.push(Vec::new());
        }
        piece_of[i] = label[r];
        pieces[label[r] as usize].push(set[i]);
    }
    if pieces.len() < 2 {
        return None;
    }
    // The seam, and each piece's box from its border triangles: the hull of a piece of a
    // fold-free map is the hull of its border vertices.
    let mut border_points: Vec<Vec<[f64; 2]>> = vec![Vec::new(); pieces.len()];
    let mut seam = 0.0;
    for (i, &t) in set.iter().enumerate() {
        let mut border = false;
        for &(j, len) in &adjacency[i] {
            if j == NONE {
                border = true;
            } else if piece_of[j as usize] != piece_of[i] {
                border = true;
                if set[j as usize] > t {
                    seam += len;
                }
            }
        }
        if border {
            let tri = shape.mesh.triangles[t as usize];
            border_points[piece_of[i] as usize].extend(tri.map(|v| shape.uv[v as usize]));
        }
    }
    let mut after = Measure::default();
    for points in &border_points {
        let m = Measure::of_points_above(points, shape.pad, side_matters);
        after.area += m.area;
        after.side = after.side.max(m.side);
    }
    Some((pieces, seam, after))
}

/// The best cut of `set` (module doc) with the rest of the atlas `context` into at most
/// `budget` + 1 pieces, or `None` where none pays.
fn best_cut(
    shape: &Shape,
    set: &[u32],
    local: &[u32],
    context: Context,
    budget: usize,
) -> Option<Cut> {
    let whole = shape.measure(set);
    let before = atlas_cost(context.boxes + whole.area, context.side.max(whole.side));
    if !(before > 0.0 && before.is_finite() && context.scale > 0.0) {
        return None;
    }
    // The pieces' boxes hold at least the set's area, so no cut gains more than this.
    let area: f64 = set.iter().map(|&t| shape.area[t as usize]).sum();
    let floor = atlas_cost(context.boxes + area, context.side);
    if (before - floor) / before < MIN_GAIN {
        return None;
    }
    let adjacency = set_adjacency(shape, set, local);
    let mut cuts: Vec<Cut> = (0..DIRECTIONS)
        .into_par_iter()
        .flat_map_iter(|k| {
            let d = direction(k);
            let centroid: Vec<f64> = set
                .iter()
                .map(|&t| {
                    let p = shape.mesh.triangles[t as usize].map(|v| shape.uv[v as usize]);
                    ((p[0][0] + p[1][0] + p[2][0]) * d[0] + (p[0][1] + p[1][1] + p[2][1]) * d[1])
                        / 3.0
                })
                .collect();
            let mut sorted: Vec<(f64, f64)> = set
                .iter()
                .zip(&centroid)
                .map(|(&t, &c)| (c, shape.area[t as usize]))
                .collect();
            sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
            let area: f64 = sorted.iter().map(|s| s.1).sum();
            let mut thresholds = Vec::with_capacity(CUTS_PER_DIRECTION);
            let (mut acc, mut j) = (0.0, 1);
            for &(c, a) in &sorted {
                acc += a;
                while j <= CUTS_PER_DIRECTION
                    && acc >= area * j as f64 / (CUTS_PER_DIRECTION + 1) as f64
                {
                    thresholds.push(c);
                    j += 1;
                }
            }
            thresholds.dedup();
            thresholds
                .into_iter()
                .filter_map(|th| {
                    let (pieces, seam, after) =
                        cut_at(shape, set, &adjacency, &centroid, th, context.side)?;
                    let cost = atlas_cost(context.boxes + after.area, context.side.max(after.side));
                    let gain = (before - cost) / before;
                    let score = gain - context.seam_weight * seam / context.scale;
                    (gain >= MIN_GAIN && score > 0.0).then_some(Cut { pieces, score })
                })
                .collect::<Vec<_>>()
        })
        .collect();
    // Best score first; ties keep the order of the search (direction, then position).
    cuts.sort_by(|a, b| b.score.total_cmp(&a.score));
    cuts.into_iter().find(|c| {
        c.pieces.len() <= budget + 1
            && c.pieces.iter().all(|p| {
                let part = part_of(shape.mesh, p);
                Topology::build(&part.mesh).is_ok()
                    && shape.keep_within.is_none_or(|[l2, linf]| {
                        let uv: Vec<[f64; 2]> = part
                            .vertices
                            .iter()
                            .map(|&v| shape.uv[v as usize])
                            .collect();
                        let tris = &part.mesh.triangles;
                        let d = distortion(&part.mesh.positions, tris, &uv, tris);
                        d.l2 <= l2 && d.linf <= linf
                    })
            })
    })
}

/// A chart or a piece of one, in the rounds of [`cut_charts`].
struct Region {
    /// Index of its chart.
    chart: usize,
    /// Its triangles (the chart's numbers).
    triangles: Vec<u32>,
    /// Its padded box.
    measure: Measure,
    /// Whether a cut is still to be tried.
    open: bool,
}

impl Region {
    fn new(chart: usize, shape: &Shape, triangles: Vec<u32>) -> Region {
        let open = triangles.len() >= 2 * MIN_PIECE_TRIANGLES && shape.fill(&triangles) < GOOD_FILL;
        Region {
            chart,
            measure: shape.measure(&triangles),
            triangles,
            open,
        }
    }
}

/// The triangle sets (chart triangle numbers) that each chart of `pieces` is cut into (one set
/// where no cut pays), in the rounds of the module doc.
fn cut_charts(
    pieces: &[Piece],
    pad: f64,
    bounds: [f64; 2],
    seam_weight: f64,
) -> Vec<Vec<Vec<u32>>> {
    let shapes: Vec<Shape> = pieces
        .par_iter()
        .map(|p| {
            let d = &p.flat.report.distortion;
            let within = d.l2 <= bounds[0] && d.linf <= bounds[1];
            Shape::new(&p.mesh, &p.flat.uv, pad, within.then_some(bounds))
        })
        .collect();
    let scale = shapes
        .iter()
        .map(|s| s.area.iter().sum::<f64>())
        .sum::<f64>()
        .sqrt();
    let mut regions: Vec<Region> = shapes
        .par_iter()
        .enumerate()
        .map(|(c, shape)| Region::new(c, shape, (0..shape.mesh.triangles.len() as u32).collect()))
        .collect();
    for _ in 0..MAX_ROUNDS {
        if !regions.iter().any(|r| r.open) {
            break;
        }
        let boxes: f64 = regions.iter().map(|r| r.measure.area).sum();
        // The two longest sides, for "the longest side of the others".
        let (mut first, mut second) = ((0.0, usize::MAX), 0.0);
        for (i, r) in regions.iter().enumerate() {
            if r.measure.side > first.0 {
                second = first.0;
                first = (r.measure.side, i);
            } else if r.measure.side > second {
                second = r.measure.side;
            }
        }
        let mut count = vec![0usize; pieces.len()];
        for r in &regions {
            count[r.chart] += 1;
        }
        let cuts: Vec<Option<Cut>> = regions
            .par_iter()
            .enumerate()
            .map(|(i, r)| {
                if !r.open || count[r.chart] + 1 > MAX_PIECES_PER_CHART {
                    return None;
                }
                let shape = &shapes[r.chart];
                let mut local = vec![u32::MAX; shape.mesh.triangles.len()];
                for (k, &t) in r.triangles.iter().enumerate() {
                    local[t as usize] = k as u32;
                }
                let context = Context {
                    boxes: boxes - r.measure.area,
                    side: if i == first.1 { second } else { first.0 },
                    scale,
                    seam_weight,
                };
                best_cut(
                    shape,
                    &r.triangles,
                    &local,
                    context,
                    MAX_PIECES_PER_CHART - count[r.chart],
                )
            })
            .collect();
        let mut next = Vec::with_capacity(regions.len());
        for (r, cut) in regions.into_iter().zip(cuts) {
            match cut {
                Some(cut) if count[r.chart] + cut.pieces.len() - 1 <= MAX_PIECES_PER_CHART => {
                    count[r.chart] += cut.pieces.len() - 1;
                    let shape = &shapes[r.chart];
                    next.extend(
                        cut.pieces
                            .into_iter()
                            .map(|p| Region::new(r.chart, shape, p)),
                    );
                }
                _ => next.push(Region { open: false, ..r }),
            }
        }
        regions = next;
    }
    let mut out: Vec<Vec<Vec<u32>>> = vec![Vec::new(); pieces.len()];
    for mut r in regions {
        r.triangles.sort_unstable();
        out[r.chart].push(r.triangles);
    }
    for sets in &mut out {
        sets.sort_by_key(|s| s.first().copied());
    }
    out
}

/// The sub-chart of `piece` made of its triangles `set`: the same UVs (no longer centred at
/// the origin; the packer places charts by their boxes), its report the chart's with the
/// sizes, loops, 3D area, distortion and overlap check of the sub-chart (the solve figures
/// and the component's cut report stay the chart's), and the chart's timings (`first`) or
/// none, so that a sum over pieces counts them once.
fn sub_piece(piece: &Piece, set: &[u32], first: bool) -> Piece {
    let part = part_of(&piece.mesh, set);
    let uv: Vec<[f64; 2]> = part
        .vertices
        .iter()
        .map(|&v| piece.flat.uv[v as usize])
        .collect();
    let loops = Topology::build(&part.mesh)
        .map(|t| t.boundary_loops().to_vec())
        .unwrap_or_default();
    let mut report = piece.flat.report.clone();
    report.n_vertices = part.mesh.n_vertices();
    report.n_triangles = part.mesh.n_triangles();
    report.boundary_loops = loops.len();
    report.surface_area = (0..part.mesh.n_triangles())
        .map(|t| triangle_area_3d(part.mesh.corners(t)))
        .sum();
    report.distortion = distortion(
        &part.mesh.positions,
        &part.mesh.triangles,
        &uv,
        &part.mesh.triangles,
    );
    report.overlaps = overlaps_of_chart(&uv, &part.mesh.triangles);
    Piece {
        vertices: part
            .vertices
            .iter()
            .map(|&v| piece.vertices[v as usize])
            .collect(),
        triangles: part
            .triangles
            .iter()
            .map(|&t| piece.triangles[t as usize])
            .collect(),
        mesh: part.mesh,
        flat: crate::pipeline::FlatChart {
            uv,
            report,
            timings: if first {
                piece.flat.timings
            } else {
                Timings::default()
            },
            b: None,
            loops,
        },
    }
}

/// Cuts every chart of `pieces` that packs poorly (module doc) at `resolution` texels with
/// `padding`; `component[i]` is piece i's component and follows the cuts. A chart within the
/// stretch `bounds` (L², L∞) is only cut into pieces within them too (each piece's figures are
/// normalised by its own areas, so a piece can stretch more than its chart). `density`: the
/// packing's texels per unit where it is fixed (else estimated, module doc). `seam_weight`
/// prices a cut's seam against its gain ([`SEAM_WEIGHT`] by default). Returns the pieces
/// added (one cut can add more than one).
pub(super) fn compact_pieces(
    pieces: &mut Vec<Piece>,
    component: &mut Vec<usize>,
    resolution: u32,
    padding: u32,
    density: Option<f64>,
    bounds: [f64; 2],
    seam_weight: f64,
) -> usize {
    let total: f64 = pieces.iter().map(|p| p.flat.report.surface_area).sum();
    if total.is_nan() || total <= 0.0 {
        return 0;
    }
    let density =
        density.unwrap_or_else(|| resolution as f64 * (ESTIMATED_UTILIZATION / total).sqrt());
    let pad = (2.0 * padding as f64 + 1.0) / density;
    let sets = cut_charts(pieces, pad, bounds, seam_weight);
    let before = pieces.len();
    let old = std::mem::take(pieces);
    let old_component = std::mem::take(component);
    for ((piece, c), sets) in old.into_iter().zip(old_component).zip(sets) {
        if sets.len() == 1 {
            pieces.push(piece);
            component.push(c);
            continue;
        }
        for (i, set) in sets.iter().enumerate() {
            pieces.push(sub_piece(&piece, set, i == 0));
            component.push(c);
        }
    }
    pieces.len() - before
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::{TexelOptions, pack_texels};
    use crate::pipeline::{FlatChart, Options, flatten_chart};
    use crate::shapes::grid;

    /// [`compact_pieces`] at 1024 texels, padding 2, the estimated density and the default
    /// seam weight.
    fn compact(pieces: &mut Vec<Piece>, component: &mut Vec<usize>, bounds: [f64; 2]) -> usize {
        compact_pieces(pieces, component, 1024, 2, None, bounds, SEAM_WEIGHT)
    }

    /// The cells (i, j) of a 30 × 30 grid of unit cells that `keep` keeps, lifted to the
    /// height `lift(x, y)`, flattened as the atlas flattens a chart: the grid (the chart's
    /// "component") and the chart as a piece of it, numbered as the grid (not the identity).
    fn piece_of_grid(
        keep: impl Fn(usize, usize) -> bool,
        lift: impl Fn(f64, f64) -> f64,
    ) -> (TriMesh, Piece) {
        let n = 30;
        let mut sheet = grid(n, n, n as f64, n as f64);
        for p in &mut sheet.positions {
            p[2] = lift(p[0], p[1]);
        }
        let kept: Vec<u32> = (0..sheet.n_triangles() as u32)
            .filter(|&t| {
                let c = sheet.triangles[t as usize].map(|v| sheet.positions[v as usize]);
                let (x, y) = (
                    (c[0][0] + c[1][0] + c[2][0]) / 3.0,
                    (c[0][1] + c[1][1] + c[2][1]) / 3.0,
                );
                keep(x as usize, y as usize)
            })
            .collect();
        let part = part_of(&sheet, &kept);
        let flat = flatten_chart(&part.mesh, &Options::default(), false).unwrap();
        let piece = Piece {
            vertices: part.vertices,
            triangles: part.triangles,
            mesh: part.mesh,
            flat,
        };
        (sheet, piece)
    }

    /// A flat sheet of the grid cells that `keep` keeps, as one piece.
    fn flat_piece(keep: impl Fn(usize, usize) -> bool) -> (TriMesh, Piece) {
        piece_of_grid(keep, |_, _| 0.0)
    }

    /// The utilization `pack_texels` reaches with the pieces at 1024 texels, padding 2.
    fn utilization(pieces: &[Piece]) -> f64 {
        let mut uv: Vec<Vec<[f64; 2]>> = pieces.iter().map(|p| p.flat.uv.clone()).collect();
        let tris: Vec<Vec<[u32; 3]>> = pieces.iter().map(|p| p.mesh.triangles.clone()).collect();
        pack_texels(&mut uv, &tris, &TexelOptions::default())
            .unwrap()
            .utilization
    }

    /// A plus sign of arms 6 cells wide: it fills 36% of its bounding square.
    fn cross(i: usize, j: usize) -> bool {
        let arm = |k: usize| (12..18).contains(&k);
        arm(i) || arm(j)
    }

    #[test]
    fn a_cross_is_cut_into_pieces_that_keep_their_uvs_and_pack_denser() {
        let (sheet, piece) = flat_piece(cross);
        let before = utilization(std::slice::from_ref(&piece));
        let (chart_uv, chart_vertices) = (piece.flat.uv.clone(), piece.vertices.clone());
        let chart_area = piece.flat.report.surface_area;
        let chart_triangles: Vec<u32> = piece.triangles.clone();
        let mut pieces = vec![piece];
        let mut component = vec![0];
        let added = compact(&mut pieces, &mut component, [1.03, 2.5]);
        let after = utilization(&pieces);
        eprintln!(
            "{} pieces, utilization {before:.3} -> {after:.3}",
            pieces.len()
        );
        assert_eq!(added + 1, pieces.len());
        assert!(pieces.len() >= 3, "{} pieces", pieces.len());
        assert_eq!(component, vec![0; pieces.len()]);
        assert!(after > before + 0.1, "utilization {before} -> {after}");
        // Every triangle of the chart in exactly one piece, numbered as the component; each
        // piece manifold; each vertex the component's, with the chart's UV.
        let mut seen = vec![0u32; sheet.n_triangles()];
        let mut area = 0.0;
        for p in &pieces {
            assert!(p.mesh.n_triangles() >= MIN_PIECE_TRIANGLES);
            assert!(Topology::build(&p.mesh).is_ok());
            assert_eq!(p.flat.report.n_triangles, p.mesh.n_triangles());
            assert_eq!(p.flat.report.distortion.flipped, 0);
            assert_eq!(p.flat.report.overlaps.overlapping_pairs, 0);
            area += p.flat.report.surface_area;
            for (t, &ct) in p.triangles.iter().enumerate() {
                seen[ct as usize] += 1;
                let corners = p.mesh.triangles[t].map(|v| p.vertices[v as usize]);
                assert_eq!(sheet.triangles[ct as usize], corners);
            }
            for (k, &v) in p.vertices.iter().enumerate() {
                assert_eq!(p.mesh.positions[k], sheet.positions[v as usize]);
                let w = chart_vertices.iter().position(|&x| x == v).unwrap();
                assert_eq!(p.flat.uv[k], chart_uv[w]);
            }
        }
        for (t, &s) in seen.iter().enumerate() {
            let expected = u32::from(chart_triangles.contains(&(t as u32)));
            assert_eq!(s, expected, "triangle {t}");
        }
        assert!((area - chart_area).abs() <= 1e-9 * chart_area);
    }

    #[test]
    fn the_cuts_do_not_depend_on_the_threads() {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let (_, piece) = flat_piece(cross);
                let mut pieces = vec![piece];
                let mut component = vec![0];
                compact(&mut pieces, &mut component, [1.03, 2.5]);
                pieces.into_iter().map(|p| p.triangles).collect::<Vec<_>>()
            })
        };
        let one = run(1);
        assert!(one.len() >= 3);
        assert_eq!(one, run(3));
    }

    #[test]
    fn pieces_of_a_chart_within_the_bounds_stay_within_them() {
        // A cross on a paraboloid (not developable): its map stretches; with the bounds at the chart's own L² and L∞,
        // every piece (its figures normalised by its own areas) must keep them.
        let (_, piece) = piece_of_grid(cross, |x, y| {
            0.1 * ((x - 15.0).powi(2) + (y - 15.0).powi(2))
        });
        let d = piece.flat.report.distortion.clone();
        assert!(d.linf > 1.05, "the lifted cross stretches: {d:?}");
        let bounds = [d.l2, d.linf];
        let cut = |bounds: [f64; 2]| {
            let mut pieces = vec![Piece {
                vertices: piece.vertices.clone(),
                triangles: piece.triangles.clone(),
                mesh: piece.mesh.clone(),
                flat: FlatChart {
                    uv: piece.flat.uv.clone(),
                    report: piece.flat.report.clone(),
                    timings: piece.flat.timings,
                    b: None,
                    loops: piece.flat.loops.clone(),
                },
            }];
            let mut component = vec![0];
            compact(&mut pieces, &mut component, bounds);
            pieces
        };
        // Without bounds the cross is cut, and some piece stretches more than the chart.
        let free = cut([f64::INFINITY; 2]);
        let worst = free
            .iter()
            .map(|p| p.flat.report.distortion.linf)
            .fold(0.0, f64::max);
        eprintln!(
            "{} pieces free, worst L∞ {worst} against {}",
            free.len(),
            d.linf
        );
        assert!(free.len() >= 2);
        for p in &cut(bounds) {
            let e = &p.flat.report.distortion;
            assert!(
                e.l2 <= bounds[0] && e.linf <= bounds[1],
                "{e:?} against {bounds:?}"
            );
        }
    }

    #[test]
    fn a_chart_that_fills_its_box_is_not_cut() {
        let (_, piece) = flat_piece(|i, j| i < 20 && j < 30);
        let mut pieces = vec![piece];
        let mut component = vec![0];
        assert_eq!(compact(&mut pieces, &mut component, [1.03, 2.5]), 0);
        assert_eq!(pieces.len(), 1);
    }

    #[test]
    fn smoothing_leaves_no_comb_in_a_fan_of_slivers() {
        // A fan of 40 slivers around the origin, cut by a line through the apex: the
        // centroids alternate sides near the line, which must not leave a comb of slivers.
        let n = 40;
        let mut positions = vec![[0.0, 0.0, 0.0]];
        for k in 0..=n {
            let a = std::f64::consts::PI * k as f64 / n as f64;
            positions.push([10.0 * a.cos(), 10.0 * a.sin(), 0.0]);
        }
        let triangles: Vec<[u32; 3]> = (0..n as u32).map(|k| [0, k + 1, k + 2]).collect();
        let mesh = TriMesh {
            positions,
            triangles,
        };
        let uv: Vec<[f64; 2]> = mesh.positions.iter().map(|p| [p[0], p[1]]).collect();
        let shape = Shape::new(&mesh, &uv, 0.0, None);
        let set: Vec<u32> = (0..n as u32).collect();
        let adjacency = set_adjacency(&shape, &set, &set);
        // Sides by a made-up projection: the first 20 slivers on one side and the last 20 on
        // the other, but for a comb of alternating teeth over slivers 15..25. Each tooth has
        // both long edges on the other side, so the smoothing moves it: one seam edge is left.
        let centroid: Vec<f64> = (0..n)
            .map(|i| {
                let first = i < 20;
                let tooth = (15..25).contains(&i) && i % 2 == 1;
                if first != tooth { -1.0 } else { 1.0 }
            })
            .collect();
        let mut side: Vec<bool> = centroid.iter().map(|&c| c >= 0.0).collect();
        smooth(&adjacency, &mut side);
        let changes = side.windows(2).filter(|w| w[0] != w[1]).count();
        assert_eq!(changes, 1, "sides {side:?}");
        let at = side.iter().position(|&s| s).unwrap();
        assert!(
            (15..=25).contains(&at),
            "the seam moved out of the comb: {side:?}"
        );
        let (pieces, seam, _) =
            cut_at(&shape, &set, &adjacency, &centroid, 0.0, f64::NEG_INFINITY).unwrap();
        assert_eq!(pieces.len(), 2);
        assert!((seam - 10.0).abs() < 1e-9, "seam {seam}");
    }
}
