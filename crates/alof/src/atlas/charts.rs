//! An atlas's charts: each connected component split where its flattening would stretch more
//! than the bounds, then each part flattened as `alof flatten` flattens a component.
//!
//! A part (at first the whole component) is split in two along its creases
//! ([`super::segment::split_by_normals`]; [`crate::cut::bisect`] where its normals do not
//! split it) when
//! - it is closed or has handles (no planar map of it is one-to-one), or its normals agree less
//!   than [`MIN_NORMAL_AGREEMENT`] (no test is run then), or
//! - its paper map (§3, aspect-corrected, not refined: the cheap test) folds, overlaps itself or
//!   has an L² stretch above [`super::AtlasOptions::max_stretch`], and, for a part of at most
//!   [`MAX_REFINED_TEST_TRIANGLES`], its refined map still exceeds that L² or
//!   [`super::AtlasOptions::max_stretch_inf`] (a refined map that passes is the chart), or
//! - its paper map or its refined map cannot be made (an error, where a split is possible),
//!
//! - its final map (the paper's map refined; also a near-isometric one, whose refinement
//!   `RefineOptions::skip_below_linf` does not skip while its L∞ exceeds the bound) has an L∞
//!   above [`super::AtlasOptions::max_stretch_inf`], for a part of at least
//!   [`MIN_LINF_SPLIT_TRIANGLES`], where the split leaves no single-triangle piece (a part
//!   of at most [`MAX_PAIR_SPLIT_TRIANGLES`] also tries its worst-shaped triangle with a
//!   neighbour, and keeps the first split within the bound),
//!
//! and each resulting piece is treated the same way, at most [`MAX_SPLIT_DEPTH`] splits deep
//! and, for the L² bound, never below [`MIN_SPLIT_TRIANGLES`] triangles. A part whose paper map
//! passes is flattened by [`crate::parameterize`]'s seam policy with the refinement on, which
//! makes it fold-free and overlap-free (adding its own seams or splits only where the
//! refinement fails) and lowers the energy of the tested map.

use rayon::prelude::*;

use super::merge::{MAX_MERGED_TRIANGLES, PAPER_EXCESS_FACTOR, merge_pieces, part_of};
use super::segment::{normal_agreement, split_by_normals};
use crate::Error;
use crate::cut::graph::{EdgeGraph, NONE};
use crate::cut::handles::genus;
use crate::cut::{bisect, cut_along};
use crate::mesh::{TriMesh, split_components};
use crate::pipeline::{
    ChartReport, FlatChart, Options, Part, Piece, Timings, flatten_chart, flatten_component,
};
use crate::refine::RefineMode;

/// How deep splits may nest (each split makes pieces of fewer triangles; the fallback bisection
/// may give more than two). A split by normals often peels a small piece off a large part, so
/// a part can need many levels: at 12, a 1,019-triangle part of `human_neutral.obj` kept a map
/// of L² 1.078 and L∞ 3.0 for want of a 13th.
pub const MAX_SPLIT_DEPTH: usize = 24;

/// A part with fewer triangles is not split for its stretch (it still is where it is closed or
/// has handles): below that, seams cost more texture space and border texels than the stretch
/// they save.
pub const MIN_SPLIT_TRIANGLES: usize = 64;

/// ... but a part of at least this many triangles whose refined map exceeds the L∞ bound is
/// split (small charts around a sharp feature: one of 46 triangles of `42400-IDGH.stl` kept
/// L∞ 4.85 and one of 59 of `motorBike.obj.gz` 2.70 under the 64 above).
pub const MIN_LINF_SPLIT_TRIANGLES: usize = 4;

/// A part of at most this many triangles split for L∞ also tries the splits into its
/// worst-shaped triangle with one of its neighbours and the rest (`sliver_pairs`), each
/// charted, and keeps the first within the bound (else the lowest L∞): a 5-triangle chart of
/// `42400-IDGH.stl` (a cone of 3 triangles around a sliver, where the splits by normals and
/// by distance leave a single triangle) kept L∞ 4.75 for want of it.
pub const MAX_PAIR_SPLIT_TRIANGLES: usize = 32;

/// A part whose paper map fails the bound is refined to see whether the refined map passes
/// only up to this many triangles; a larger one is split right away (on the shared meshes the
/// larger parts that failed the paper's test were split after the refined test as well, and
/// the refinement of a part of 20k–70k triangles costs 1–9 s).
pub const MAX_REFINED_TEST_TRIANGLES: usize = 20_000;

/// A part whose normals agree less than this, |Σ a_t n_t| / Σ a_t (1 for a plane, 2/π for a
/// half cylinder, 1/2 for a hemisphere, 0 for a closed surface), is split without a test:
/// its flattening cannot come near the stretch bounds.
pub const MIN_NORMAL_AGREEMENT: f64 = 0.5;

/// The charts of one component, with their vertices and triangles as the component's, and the
/// number of splits made.
pub(crate) struct ComponentCharts {
    pub pieces: Vec<Piece>,
    pub splits: usize,
}

/// [`ComponentCharts`] after the merges ([`super::merge`]), and how many were made.
pub(crate) struct MergedCharts {
    pub charts: ComponentCharts,
    pub merges: usize,
}

/// Whether the (unrefined) paper map of a part is good enough to be refined as one chart.
fn passes(report: &ChartReport, max_stretch: f64, max_stretch_inf: f64) -> bool {
    let d = &report.distortion;
    d.flipped == 0
        && d.zero_area == 0
        && d.l2 <= max_stretch
        && d.linf <= max_stretch_inf
        && report.overlaps.overlapping_pairs == 0
        && report.overlaps.boundary_intersections == 0
}

/// Splits and flattens one connected component (see the module documentation), then, with
/// `merge`, merges adjacent charts where their union passes the bounds ([`super::merge`]).
///
/// # Errors
/// Those of [`flatten_component`] on a part.
pub(crate) fn chart_component(
    mesh: &TriMesh,
    options: &Options,
    max_stretch: f64,
    max_stretch_inf: f64,
    merge: bool,
) -> Result<MergedCharts, Error> {
    let identity = |n: usize| (0..n as u32).collect::<Vec<u32>>();
    let whole = Part {
        vertices: identity(mesh.n_vertices()),
        triangles: identity(mesh.n_triangles()),
        mesh: mesh.clone(),
    };
    let mut test = options.clone();
    test.refine.mode = RefineMode::Off;
    let mut options = options.clone();
    options.refine.skip_below_linf = options.refine.skip_below_linf.min(max_stretch_inf);
    let charter = Charter {
        options: &options,
        test: &test,
        max_stretch,
        max_stretch_inf,
    };
    let ComponentCharts { pieces, splits } = charter.chart(whole, 0)?;
    let (pieces, merges) = if merge {
        merge_pieces(mesh, pieces, |triangles| charter.merged(mesh, triangles))
    } else {
        (pieces, 0)
    };
    Ok(MergedCharts {
        charts: ComponentCharts { pieces, splits },
        merges,
    })
}

/// The options of the final flattening and of the paper-map test, and the stretch bound.
struct Charter<'a> {
    options: &'a Options,
    test: &'a Options,
    max_stretch: f64,
    max_stretch_inf: f64,
}

impl Charter<'_> {
    fn chart(&self, part: Part, depth: usize) -> Result<ComponentCharts, Error> {
        let n_t = part.mesh.n_triangles();
        let graph = EdgeGraph::new(&part.mesh);
        let closed = graph.n_boundary_loops() == 0;
        let handles = genus(&graph, n_t).unwrap_or(0) > 0;
        let mut spent = Timings::default();
        let splittable = depth < MAX_SPLIT_DEPTH && n_t >= 2;
        if closed || handles {
            if splittable {
                if let Some(charts) = self.split(&part, &graph, depth, spent, None)? {
                    return Ok(charts);
                }
            }
            return self.flatten(&part, spent, None);
        }
        let splittable = splittable && n_t >= MIN_SPLIT_TRIANGLES;
        if splittable && normal_agreement(&part.mesh) < MIN_NORMAL_AGREEMENT {
            if let Some(charts) = self.split(&part, &graph, depth, spent, None)? {
                return Ok(charts);
            }
        }
        // The paper map of the test, refined where the part is kept whole (its time is in
        // `spent` then).
        let paper = match flatten_chart(&part.mesh, self.test, false) {
            Ok(mut flat) => {
                spent.add(&std::mem::take(&mut flat.timings));
                if passes(&flat.report, self.max_stretch, f64::INFINITY) || !splittable {
                    let linf_splittable =
                        depth < MAX_SPLIT_DEPTH && n_t >= MIN_LINF_SPLIT_TRIANGLES;
                    return self.flatten_within_linf(
                        &part,
                        &graph,
                        depth,
                        spent,
                        linf_splittable,
                        flat,
                    );
                }
                flat
            }
            // Only slits of coincident vertices: open it by a split (or, too small for one,
            // as the seam policy opens such a piece).
            Err(Error::ClosedComponent { .. }) => {
                if splittable {
                    if let Some(charts) = self.split(&part, &graph, depth, spent, None)? {
                        return Ok(charts);
                    }
                }
                return self.flatten(&part, spent, None);
            }
            // No map of the whole (a numerical failure): its pieces may have one.
            Err(e) => {
                if splittable {
                    if let Some(charts) = self.split(&part, &graph, depth, spent, None)? {
                        return Ok(charts);
                    }
                }
                return Err(e);
            }
        };
        // The paper's map fails the bound: the refined one may pass, where it is small enough
        // for the test to cost less than the split it may save.
        if n_t > MAX_REFINED_TEST_TRIANGLES {
            if let Some(charts) = self.split(&part, &graph, depth, spent, None)? {
                return Ok(charts);
            }
        }
        let refined = match self.flatten(&part, Timings::default(), Some(paper)) {
            Ok(refined) => refined,
            Err(e) => {
                return match self.split(&part, &graph, depth, spent, None)? {
                    Some(charts) => Ok(charts),
                    None => Err(e),
                };
            }
        };
        if refined
            .pieces
            .iter()
            .all(|p| passes(&p.flat.report, self.max_stretch, self.max_stretch_inf))
        {
            let mut refined = refined;
            if let Some(first) = refined.pieces.first_mut() {
                first.flat.timings.add(&spent);
            }
            return Ok(refined);
        }
        let mut with_refined = spent;
        for p in &refined.pieces {
            with_refined.add(&p.flat.timings);
        }
        match self.split(&part, &graph, depth, with_refined, None)? {
            Some(charts) => Ok(charts),
            None => {
                // Kept after all: the tests' time goes with its first piece (each piece keeps
                // its own refinement's).
                let mut refined = refined;
                if let Some(first) = refined.pieces.first_mut() {
                    first.flat.timings.add(&spent);
                }
                Ok(refined)
            }
        }
    }

    /// The union of `triangles` (the component's numbers) as one chart, where it passes the
    /// tests of `atlas/merge.rs`, and the time of the tests where it does not.
    fn merged(&self, mesh: &TriMesh, triangles: &[u32]) -> (Option<Piece>, Timings) {
        let mut spent = Timings::default();
        if triangles.len() > MAX_MERGED_TRIANGLES {
            return (None, spent);
        }
        let part = part_of(mesh, triangles);
        let graph = EdgeGraph::new(&part.mesh);
        let n_t = part.mesh.n_triangles();
        if graph.n_boundary_loops() == 0
            || genus(&graph, n_t) != Some(0)
            || normal_agreement(&part.mesh) < MIN_NORMAL_AGREEMENT
        {
            return (None, spent);
        }
        let Ok(mut paper) = flatten_chart(&part.mesh, self.test, false) else {
            return (None, spent);
        };
        spent.add(&std::mem::take(&mut paper.timings));
        // Within reach of the refinement: L² excess at most PAPER_EXCESS_FACTOR times the
        // bound's, flips and overlaps included (the refinement starts over from a Tutte map).
        let excess = paper.report.distortion.l2 - 1.0;
        let within = excess <= PAPER_EXCESS_FACTOR * (self.max_stretch - 1.0);
        if !within {
            return (None, spent);
        }
        let Ok(mut flat) = self.flatten(&part, Timings::default(), Some(paper)) else {
            return (None, spent);
        };
        let one = flat.pieces.len() == 1
            && passes(
                &flat.pieces[0].flat.report,
                self.max_stretch,
                self.max_stretch_inf,
            );
        if !one {
            for p in &flat.pieces {
                spent.add(&p.flat.timings);
            }
            return (None, spent);
        }
        // The paper-map test's time goes with the chart.
        let mut piece = flat.pieces.pop();
        if let Some(p) = piece.as_mut() {
            p.flat.timings.add(&spent);
        }
        (piece, Timings::default())
    }

    /// [`Charter::flatten`] from the part's paper map `paper`, then, where `splittable` and a
    /// piece's refined map exceeds the L∞ bound, a split instead (the refined map is dropped);
    /// kept where the split is refused.
    fn flatten_within_linf(
        &self,
        part: &Part,
        graph: &EdgeGraph,
        depth: usize,
        spent: Timings,
        splittable: bool,
        paper: FlatChart,
    ) -> Result<ComponentCharts, Error> {
        let mut charts = self.flatten(part, Timings::default(), Some(paper))?;
        let over = charts
            .pieces
            .iter()
            .any(|p| p.flat.report.distortion.linf > self.max_stretch_inf);
        if splittable && over {
            let mut with_refined = spent;
            for p in &charts.pieces {
                with_refined.add(&p.flat.timings);
            }
            let linf = max_linf(&charts);
            if let Some(split) = self.split(part, graph, depth, with_refined, Some(linf))? {
                return Ok(split);
            }
        }
        if let Some(first) = charts.pieces.first_mut() {
            first.flat.timings.add(&spent);
        }
        Ok(charts)
    }

    /// Flattens `part` by the seam policy ([`flatten_component`]; from `paper`, the part's
    /// paper map of the test, where given), its pieces numbered as the component; `spent` (the
    /// time of the tests) goes with the first piece.
    fn flatten(
        &self,
        part: &Part,
        spent: Timings,
        paper: Option<FlatChart>,
    ) -> Result<ComponentCharts, Error> {
        let mut pieces = flatten_component(&part.mesh, self.options, false, paper)?;
        for piece in &mut pieces {
            piece
                .vertices
                .iter_mut()
                .for_each(|v| *v = part.vertices[*v as usize]);
            piece
                .triangles
                .iter_mut()
                .for_each(|t| *t = part.triangles[*t as usize]);
        }
        if let Some(first) = pieces.first_mut() {
            first.flat.timings.add(&spent);
        }
        Ok(ComponentCharts { pieces, splits: 0 })
    }

    /// Splits `part` in two and charts each piece one level deeper (both halves at once);
    /// `None` where the split leaves no piece smaller than `part`, or, for a split that is
    /// only for L∞ (`linf_of_whole`: the L∞ of the part's own charts), a single-triangle
    /// piece. A part of at most [`MAX_PAIR_SPLIT_TRIANGLES`] split for L∞ also tries the
    /// splits of [`sliver_pairs`], each charted: the first within the bound is kept, else the
    /// one of the lowest L∞, and none (`None`) unless it is below the whole part's.
    fn split(
        &self,
        part: &Part,
        graph: &EdgeGraph,
        depth: usize,
        spent: Timings,
        linf_of_whole: Option<f64>,
    ) -> Result<Option<ComponentCharts>, Error> {
        let n_t = part.mesh.n_triangles();
        let min_piece = if linf_of_whole.is_some() { 2 } else { 1 };
        let by_normals = split_by_normals(&part.mesh, graph).map(|side| cut_between(graph, &side));
        let by_distance = || {
            let mut cut = vec![false; graph.n_edges()];
            bisect(graph, &part.mesh.triangles, &mut cut);
            cut
        };
        // The pieces of a cut, where it makes at least two, each smaller than the part and of
        // at least `min_piece` triangles.
        let pieces = |cut: &[bool]| {
            let opened = cut_along(&part.mesh, graph, cut);
            let components = split_components(&opened.mesh);
            let ok = components.len() >= 2
                && components.iter().all(|c| {
                    let t = c.mesh.n_triangles();
                    t < n_t && t >= min_piece
                });
            ok.then_some((opened, components))
        };
        // By normals first; by geodesic distance where normals give none, or (for an L∞
        // split) only a sliver of a piece, since the halves by distance are balanced.
        let first = match by_normals.as_deref().and_then(pieces) {
            None if by_normals.is_none() || min_piece > 1 => pieces(&by_distance()),
            split => split,
        };
        let whole = match linf_of_whole {
            Some(linf) if n_t <= MAX_PAIR_SPLIT_TRIANGLES => linf,
            _ => {
                return first
                    .map(|split| self.chart_split(part, split, depth, spent))
                    .transpose();
            }
        };
        // A small part split for L∞: that split, then its worst-shaped triangle with each
        // neighbour; each is charted (the part has at most 32 triangles), and the time of
        // those not kept goes with the one kept.
        let pairs = sliver_pairs(&part.mesh, graph);
        let candidates = first
            .into_iter()
            .chain(pairs.iter().filter_map(|cut| pieces(cut)));
        let mut best: Option<(f64, ComponentCharts)> = None;
        let mut failure = None;
        let mut discarded = spent;
        for split in candidates {
            let charts = match self.chart_split(part, split, depth, Timings::default()) {
                Ok(charts) => charts,
                Err(e) => {
                    failure.get_or_insert(e);
                    continue;
                }
            };
            let linf = max_linf(&charts);
            let dropped = match &best {
                Some(b) if b.0 <= linf => Some(charts),
                _ => best.replace((linf, charts)).map(|b| b.1),
            };
            for p in dropped.iter().flat_map(|d| &d.pieces) {
                discarded.add(&p.flat.timings);
            }
            if linf <= self.max_stretch_inf {
                break;
            }
        }
        match best {
            Some((linf, mut charts)) if linf < whole => {
                if let Some(first) = charts.pieces.first_mut() {
                    first.flat.timings.add(&discarded);
                }
                Ok(Some(charts))
            }
            Some(_) => Ok(None),
            None => failure.map_or(Ok(None), Err),
        }
    }

    /// Charts the pieces of a split of `part` (the opened part and its components) one
    /// level deeper, in parallel; `spent` goes with the first piece.
    fn chart_split(
        &self,
        part: &Part,
        (opened, components): (crate::cut::CutMesh, Vec<crate::mesh::Component>),
        depth: usize,
        spent: Timings,
    ) -> Result<ComponentCharts, Error> {
        let parts: Vec<Part> = components
            .into_iter()
            .map(|c| part.piece(c, Some(&opened.origin)))
            .collect();
        let charted: Vec<Result<ComponentCharts, Error>> = parts
            .into_par_iter()
            .map(|p| self.chart(p, depth + 1))
            .collect();
        let mut all = ComponentCharts {
            pieces: Vec::new(),
            splits: 1,
        };
        for c in charted {
            let mut c = c?;
            all.pieces.append(&mut c.pieces);
            all.splits += c.splits;
        }
        if let Some(first) = all.pieces.first_mut() {
            first.flat.timings.add(&spent);
        }
        Ok(all)
    }
}

/// The largest L∞ stretch of `charts`' pieces (∞ where one is not a number).
fn max_linf(charts: &ComponentCharts) -> f64 {
    charts
        .pieces
        .iter()
        .map(|p| p.flat.report.distortion.linf)
        .map(|l| if l.is_nan() { f64::INFINITY } else { l })
        .fold(0.0, f64::max)
}

/// Cuts (as edge masks of `graph`) that part `mesh` into its worst-shaped triangle t (the
/// smallest quality 4√3·area / Σ edge², 1 for an equilateral triangle, 0 for a degenerate
/// one) with one of its neighbours u, and the rest: one per neighbour, across t's longest
/// edge first. A triangle of the rest left on its own joins the pair where it touches it,
/// and a pair's side with an interior vertex is not offered. Two triangles sharing an edge,
/// and any fan without an interior vertex, unfold into the plane without stretch, so the
/// pair's chart is an isometry whatever t's shape.
fn sliver_pairs(mesh: &TriMesh, graph: &EdgeGraph) -> Vec<Vec<bool>> {
    use crate::geom::{dot3, sub3, triangle_area_3d};
    let n_t = mesh.n_triangles();
    let quality = |t: usize| {
        let p = mesh.corners(t);
        let sq = |a: [f64; 3], b: [f64; 3]| dot3(sub3(a, b), sub3(a, b));
        let edges = sq(p[0], p[1]) + sq(p[1], p[2]) + sq(p[2], p[0]);
        if edges > 0.0 {
            4.0 * 3f64.sqrt() * triangle_area_3d(p) / edges
        } else {
            0.0
        }
    };
    let Some(worst) = (0..n_t).min_by(|&a, &b| quality(a).total_cmp(&quality(b))) else {
        return Vec::new();
    };
    // The triangles across each triangle's interior edges, and the edges' lengths.
    let mut neighbours: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n_t];
    for (e, f) in graph.faces.iter().enumerate() {
        if f[1] != NONE {
            neighbours[f[0] as usize].push((f[1], graph.length[e]));
            neighbours[f[1] as usize].push((f[0], graph.length[e]));
        }
    }
    let mut across = neighbours[worst].clone();
    across.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    across
        .into_iter()
        .map(|(u, _)| {
            let mut pair = vec![false; n_t];
            pair[worst] = true;
            pair[u as usize] = true;
            // Lone triangles of the rest (no neighbour outside the pair) join it.
            let lone: Vec<usize> = (0..n_t)
                .filter(|&t| !pair[t] && neighbours[t].iter().all(|&(v, _)| pair[v as usize]))
                .collect();
            for t in lone {
                pair[t] = true;
            }
            pair
        })
        // No vertex all of whose edges lie inside the pair's side: such a fan is a cone,
        // which no isometry flattens.
        .filter(|pair| {
            let mut boundary = vec![false; mesh.n_vertices()];
            for (e, f) in graph.faces.iter().enumerate() {
                let inside = |t: u32| t != NONE && pair[t as usize];
                if inside(f[0]) != inside(f[1]) {
                    for v in graph.ends[e] {
                        boundary[v as usize] = true;
                    }
                }
            }
            (0..n_t)
                .filter(|&t| pair[t])
                .all(|t| mesh.triangles[t].iter().all(|&v| boundary[v as usize]))
        })
        .map(|pair| cut_between(graph, &pair))
        .collect()
}

/// The cut (an edge mask of `graph`) between the triangles on `side` and the others: the
/// interior edges whose two triangles lie on different sides.
fn cut_between(graph: &EdgeGraph, side: &[bool]) -> Vec<bool> {
    graph
        .faces
        .iter()
        .map(|f| f[1] != NONE && side[f[0] as usize] != side[f[1] as usize])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mildly curved patch (a paraboloid over a square, not developable) cut into 4 strips,
    /// each flattened as a chart: all four merge back into one chart over every
    /// triangle, within the bounds; with a bound that only an isometry meets, none merges.
    #[test]
    fn strips_of_a_curved_patch_merge_into_one_chart_within_the_bounds() {
        let mut mesh = crate::shapes::grid(24, 24, 2.0, 2.0);
        for p in &mut mesh.positions {
            p[2] = 0.15 * ((p[0] - 1.0).powi(2) + (p[1] - 1.0).powi(2));
        }
        let options = super::super::AtlasOptions::default().flatten;
        let mut test = options.clone();
        test.refine.mode = crate::refine::RefineMode::Off;
        let strips = |charter: &Charter<'_>| {
            let mut pieces = Vec::new();
            for k in 0..4 {
                let tris: Vec<u32> = (0..mesh.n_triangles() as u32)
                    .filter(|&t| {
                        let c = mesh.triangles[t as usize].map(|v| mesh.positions[v as usize]);
                        let x = (c[0][0] + c[1][0] + c[2][0]) / 3.0;
                        ((x / 0.5) as usize).min(3) == k
                    })
                    .collect();
                pieces.extend(
                    charter
                        .flatten(&part_of(&mesh, &tris), Timings::default(), None)
                        .unwrap()
                        .pieces,
                );
            }
            assert_eq!(pieces.len(), 4);
            pieces
        };
        for (max_stretch, want) in [(1.03, 1), (1.0 + 1e-9, 4)] {
            let charter = Charter {
                options: &options,
                test: &test,
                max_stretch,
                max_stretch_inf: 2.5,
            };
            let (merged, merges) =
                merge_pieces(&mesh, strips(&charter), |t| charter.merged(&mesh, t));
            assert_eq!(
                (merged.len(), merges),
                (want, 4 - want),
                "bound {max_stretch}"
            );
            let mut covered: Vec<u32> = merged.iter().flat_map(|p| p.triangles.clone()).collect();
            covered.sort_unstable();
            assert_eq!(covered, (0..mesh.n_triangles() as u32).collect::<Vec<_>>());
            for p in &merged {
                let d = &p.flat.report.distortion;
                assert_eq!((d.flipped, d.zero_area), (0, 0));
                if want == 1 {
                    assert!(
                        d.l2 <= max_stretch && d.linf <= 2.5,
                        "L2 {} Linf {}",
                        d.l2,
                        d.linf
                    );
                }
            }
        }
    }
}
