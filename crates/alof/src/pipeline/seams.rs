//! When to cut ([`super::CutMode::Auto`]): the policy that turns one connected component into
//! fold-free charts.
//!
//! 1. Genus g > 0: cut the handles first ([`crate::cut::handles::handle_cut`]) — the uncut surface
//!    has no fold-free planar map, so there is nothing to try before.
//! 2. Closed and genus 0: open it along a long shortest path ([`crate::cut::open_closed`]).
//! 3. Each resulting piece is flattened as a chart ([`super::chart::flatten_chart`]). Where
//!    its fold-free refinement fails, seams are cut from the region its Tutte start collapses
//!    to the outer loop (`tutte_collapsed`, [`crate::cut::outer_seam`]) — only Tutte
//!    solves, no flattening, between seams — until the Tutte start no longer collapses (at
//!    most [`MAX_SEAMS`] seams), and the piece is flattened again. That is one round; where
//!    the map still fails, a later round cuts one seam from the vertex farthest from the outer
//!    loop; [`MAX_RETRIES`] rounds in all. Untangling ([`crate::refine::untangle`]) is left for
//!    the flattening after the last round (or after a round that found no seam to cut): where
//!    the Tutte start collapses a seam costs less than an untangling, which often fails there,
//!    and gives a far lower distortion than any seamless map of a nearly closed surface can.
//!
//! 4. Where the map of a piece still overlaps itself (an untangled start need not be globally
//!    injective, so the scaffold of the refinement could not run), a seam is cut from the
//!    overlap region to the outer loop and the piece flattened again, while that lowers the
//!    overlap count ([`MAX_OVERLAP_SEAMS`] at most).
//! 5. The last resort: a piece whose map still folds or overlaps, or that has no boundary to
//!    flatten from (only slits of coincident vertices), is split in two
//!    ([`crate::cut::bisect`]) and each half flattened by 3–5 again, without untangling
//!    (`flatten_or_split`, at most [`MAX_SPLIT_DEPTH`] splits deep). A single triangle always
//!    has a valid map, so no piece is left without one short of that bound.
//!
//! A component without handles and with a boundary whose first map is fold-free is flattened
//! exactly as with [`super::CutMode::Off`]; where that map fails, seams come before
//! untangling.

use super::chart::{FlatChart, flatten_chart, is_slit_of_dropped_faces, refine_flat};
use super::{ChartReport, Options, Timings};
use crate::Error;
use crate::cut::graph::EdgeGraph;
use crate::cut::handles::{genus, handle_cut};
use crate::cut::{CutReport, bisect, cut_along, open_closed, outer_seam};
use crate::geom::signed_area_uv;
use crate::mesh::{Component, Topology, TriMesh, split_components};
use crate::refine::RefinePath;

/// Seams cut per round while the Tutte start of a piece collapses (a body with one small hole
/// or a long tube needs a few; see docs/method.md, "Seams").
pub const MAX_SEAMS: usize = 24;

/// Seams cut per piece through the region where its map still overlaps itself (each followed by
/// a flattening; stops early where a seam does not lower the overlap count).
pub const MAX_OVERLAP_SEAMS: usize = 4;

/// How deep splits in two may nest (`flatten_or_split`) for a chart that no seam made valid.
pub const MAX_SPLIT_DEPTH: usize = 16;

/// Rounds of seams per piece, each followed by a flattening: the first round cuts while the
/// Tutte start collapses, a later one (where the map still fails) cuts one seam from the
/// vertex farthest from the outer loop. The flattening after the last round untangles where
/// the caller allows it.
pub const MAX_RETRIES: usize = 2;

/// One chart of a component: its vertices and triangles as indices into the component, and
/// its map ([`FlatChart`]: UVs in surface units, centred; report; the time of all attempts;
/// B where asked for).
#[derive(Debug)]
pub(crate) struct Piece {
    /// `vertices[v]`: the component's vertex that chart vertex `v` is a copy of.
    pub vertices: Vec<u32>,
    /// `triangles[t]`: the component's triangle that chart triangle `t` is.
    pub triangles: Vec<u32>,
    /// The chart's triangles in chart vertex numbers.
    pub mesh: TriMesh,
    /// The chart's map.
    pub flat: FlatChart,
}

impl Piece {
    /// A chart that is the whole `mesh` (nothing cut).
    pub fn whole(mesh: &TriMesh, flat: FlatChart) -> Piece {
        let identity = |n: usize| (0..n as u32).collect::<Vec<u32>>();
        Piece {
            vertices: identity(mesh.n_vertices()),
            triangles: identity(mesh.n_triangles()),
            mesh: mesh.clone(),
            flat,
        }
    }
}

/// Whether the chart's fold-free refinement failed (its map was left folded).
fn refinement_failed(report: &ChartReport) -> bool {
    report
        .refine
        .as_ref()
        .is_some_and(|r| r.path == RefinePath::Failed)
}

/// Flattens one connected component, cutting it where [`super::CutMode::Auto`] says so.
/// Returns its charts.
///
/// Keeps each chart's B when `keep_b`. `paper`: the component's paper map, made by
/// [`flatten_chart`] with the same options but the refinement off (and without B: `keep_b`
/// must be false with it); where the component is flattened whole (genus 0, open), it is
/// refined ([`refine_flat`]) instead of solved again.
///
/// # Errors
/// As [`flatten_chart`]; a closed component that cannot be opened (a single vertex) is
/// [`Error::ClosedComponent`].
pub(crate) fn flatten_component(
    mesh: &TriMesh,
    options: &Options,
    keep_b: bool,
    paper: Option<FlatChart>,
) -> Result<Vec<Piece>, Error> {
    debug_assert!(
        paper.is_none() || !keep_b,
        "a paper map given has no B to keep"
    );
    let graph = EdgeGraph::new(mesh);
    let loop_sizes = graph.boundary_loop_sizes();
    // Closed: no loop, or only slits of dropped zero-area faces (at most 4 vertices each).
    let closed = loop_sizes.iter().all(|&n| n <= 4)
        && Topology::build(mesh)?
            .boundary_loops()
            .iter()
            .all(|lp| is_slit_of_dropped_faces(&mesh.positions, lp));
    let mut report = CutReport {
        genus: genus(&graph, mesh.n_triangles()).unwrap_or(0),
        closed,
        ..CutReport::default()
    };
    let identity = |n: usize| (0..n as u32).collect::<Vec<u32>>();
    if report.genus == 0 && !closed {
        // The common case: nothing to cut unless the map fails. The edge graph is rebuilt
        // then; it is not kept through the factorization, where memory peaks.
        drop(graph);
        let mut opts = options.clone();
        opts.refine.untangle = false;
        let first = match paper {
            Some(paper) => refine_flat(mesh, paper, &opts)?,
            None => flatten_chart(mesh, &opts, keep_b)?,
        };
        if !refinement_failed(&first.report) {
            return Ok(vec![Piece::whole(mesh, first)]);
        }
        let graph = EdgeGraph::new(mesh);
        let mut cut = vec![false; graph.n_edges()];
        let whole = Part {
            mesh: mesh.clone(),
            vertices: identity(mesh.n_vertices()),
            triangles: identity(mesh.n_triangles()),
        };
        let pieces = Seamer {
            options,
            keep_b,
            graph: &graph,
            cut: &mut cut,
            report: &mut report,
        }
        .flatten_or_split(whole, Some(first), 0)?;
        return Ok(finish(pieces, &graph, &cut, report));
    }
    let mut cut = vec![false; graph.n_edges()];
    if report.genus > 0 {
        let (handles, loops) = handle_cut(&graph, &mesh.positions, mesh.n_triangles());
        cut = handles;
        report.handle_loops = loops;
    } else if !open_closed(&graph, &mut cut) {
        return Err(Error::ClosedComponent {
            component: 0,
            n_vertices: mesh.n_vertices(),
            n_triangles: mesh.n_triangles(),
        });
    } else {
        report.seam_paths = 1;
    }
    let opened = cut_along(mesh, &graph, &cut);
    let mut pieces = Vec::new();
    let mut seamer = Seamer {
        options,
        keep_b,
        graph: &graph,
        cut: &mut cut,
        report: &mut report,
    };
    for component in split_components(&opened.mesh) {
        let part = Part {
            vertices: component
                .vertices
                .iter()
                .map(|&v| opened.origin[v as usize])
                .collect(),
            mesh: component.mesh,
            triangles: component.triangles,
        };
        pieces.extend(seamer.flatten_or_split(part, None, 0)?);
    }
    Ok(finish(pieces, &graph, &cut, report))
}

/// Completes the report with the cut's size and attaches it to every piece (where anything
/// was cut).
fn finish(
    mut pieces: Vec<Piece>,
    graph: &EdgeGraph,
    cut: &[bool],
    mut report: CutReport,
) -> Vec<Piece> {
    // Boundary edges on a cut path (through a hole) were not cut: they are not counted.
    let really = |e: usize| cut[e] && !graph.is_boundary(e as u32);
    report.cut_edges = (0..cut.len()).filter(|&e| really(e)).count();
    report.cut_length = (0..cut.len())
        .filter(|&e| really(e))
        .map(|e| graph.length[e])
        .sum();
    report.pieces = pieces.len();
    if report.cut_edges > 0 {
        for p in &mut pieces {
            p.flat.report.cut = Some(report.clone());
        }
    }
    pieces
}

/// Whether a piece's map may be shipped: no flipped or zero-area triangle and, where the
/// refinement is asked for a globally injective map, no overlap. With the refinement off
/// (the paper's map asked for as it is) every map may.
fn shippable(piece: &Piece, options: &Options) -> bool {
    let report = &piece.flat.report;
    if report
        .refine
        .as_ref()
        .is_none_or(|r| r.path == RefinePath::Off)
    {
        return true;
    }
    let d = &report.distortion;
    d.flipped == 0
        && d.zero_area == 0
        && (!options.refine.prevent_overlaps || overlap_count(report) == 0)
}

/// A component's charts in the making: the options, the component's edge graph, the edges cut
/// so far (numbered as `graph`) and the report of what was cut.
struct Seamer<'a> {
    options: &'a Options,
    keep_b: bool,
    graph: &'a EdgeGraph,
    cut: &'a mut [bool],
    report: &'a mut CutReport,
}

/// A piece of a component before it is flattened: its mesh, and its vertices and triangles as
/// the component's (as in [`Piece`]).
pub(crate) struct Part {
    pub mesh: TriMesh,
    pub vertices: Vec<u32>,
    pub triangles: Vec<u32>,
}

impl Part {
    /// Piece `c` of this part cut apart, numbered as the component: `c`'s vertices are those
    /// of the cut mesh, `origin` maps them to this part's (`None`: the cut mesh is this part's
    /// own numbering), and `c`'s triangles are this part's.
    pub fn piece(&self, c: Component, origin: Option<&[u32]>) -> Part {
        Part::piece_of(&self.vertices, &self.triangles, c, origin)
    }

    /// [`Part::piece`] of a part given by its numbering (`vertices`, `triangles`).
    pub fn piece_of(
        vertices: &[u32],
        triangles: &[u32],
        c: Component,
        origin: Option<&[u32]>,
    ) -> Part {
        let own = |v: u32| origin.map_or(v, |o| o[v as usize]);
        Part {
            vertices: c
                .vertices
                .iter()
                .map(|&v| vertices[own(v) as usize])
                .collect(),
            triangles: c.triangles.iter().map(|&t| triangles[t as usize]).collect(),
            mesh: c.mesh,
        }
    }
}

/// What flattening a part gave: a chart, or (seams having cut it apart) the cut part, to be
/// charted part by part, with the time spent.
// One value per flattening, moved once: the size difference of the variants costs nothing.
#[allow(clippy::large_enum_variant)]
enum Flattened {
    Chart(Piece),
    Apart(Part, Timings),
}

/// A [`Part`] or a [`Piece`]'s mesh and numbering, borrowed (what a split reads).
#[derive(Clone, Copy)]
struct PartRef<'a> {
    mesh: &'a TriMesh,
    vertices: &'a [u32],
    triangles: &'a [u32],
}

impl Seamer<'_> {
    /// Flattens one piece as [`Seamer::flatten_piece`] does and, where its map still cannot be shipped
    /// ([`shippable`]) or the piece has no boundary to flatten from (only slits of coincident
    /// vertices), splits it in two ([`crate::cut::bisect`]) and flattens each half the same way, down to
    /// [`MAX_SPLIT_DEPTH`] splits. The halves are flattened without untangling (a Tutte start, or
    /// one more split, instead): an untangled start need not be injective. Every split adds
    /// fewer-triangle pieces, and a single triangle always has a valid map, so this ends; at the
    /// depth bound the piece is returned as it is (and [`super::charts`] refuses a folded one).
    fn flatten_or_split(
        &mut self,
        part: Part,
        first: Option<FlatChart>,
        depth: usize,
    ) -> Result<Vec<Piece>, Error> {
        let options = self.options;
        let whole = Part {
            mesh: part.mesh.clone(),
            vertices: part.vertices.clone(),
            triangles: part.triangles.clone(),
        };
        let mut opts = options.clone();
        opts.refine.untangle = options.refine.untangle && depth == 0;
        let splittable = |n_triangles: usize| depth < MAX_SPLIT_DEPTH && n_triangles >= 2;
        let flattened = match self.flatten_piece(part, &opts, first) {
            // Seams cut the piece apart (see `falls_apart`): each part is charted on its own.
            Ok(Flattened::Apart(apart, spent)) => {
                let mut all = Vec::new();
                for c in split_components(&apart.mesh) {
                    let part = apart.piece(c, None);
                    all.append(&mut self.flatten_or_split(part, None, depth + 1)?);
                }
                if let Some(first) = all.first_mut() {
                    first.flat.timings.add(&spent);
                }
                return Ok(all);
            }
            Ok(Flattened::Chart(piece)) => Ok(piece),
            Err(e) => Err(e),
        };
        let parent = match flattened {
            Ok(piece) if shippable(&piece, options) || !splittable(piece.mesh.n_triangles()) => {
                return Ok(vec![piece]);
            }
            Ok(piece) => Some(piece),
            Err(Error::ClosedComponent { .. }) if splittable(whole.mesh.n_triangles()) => None,
            Err(e) => return Err(e),
        };
        let part = match &parent {
            Some(piece) => PartRef {
                mesh: &piece.mesh,
                vertices: &piece.vertices,
                triangles: &piece.triangles,
            },
            None => PartRef {
                mesh: &whole.mesh,
                vertices: &whole.vertices,
                triangles: &whole.triangles,
            },
        };
        // Where the split goes nowhere (no part smaller: a non-manifold edge joins the sides) or
        // a part fails, the piece is kept as it was: its cut edges and count are restored.
        let (cut_before, report_before) = (self.cut.to_vec(), self.report.clone());
        let split = self.split_and_flatten(part, depth);
        match (split, parent) {
            (Ok(Some(mut pieces)), parent) => {
                // The time of the attempt that was split goes with the first part.
                if let (Some(first), Some(parent)) = (pieces.first_mut(), parent) {
                    first.flat.timings.add(&parent.flat.timings);
                }
                Ok(pieces)
            }
            (_, Some(parent)) => {
                self.cut.copy_from_slice(&cut_before);
                *self.report = report_before;
                Ok(vec![parent])
            }
            (Ok(None), None) => Err(Error::ClosedComponent {
                component: 0,
                n_vertices: whole.mesh.n_vertices(),
                n_triangles: whole.mesh.n_triangles(),
            }),
            (Err(e), None) => Err(e),
        }
    }

    /// Splits `part` in two ([`crate::cut::bisect`]) and flattens each resulting piece by
    /// [`Seamer::flatten_or_split`] one level deeper; `None` where no piece is smaller than
    /// `part`.
    fn split_and_flatten(
        &mut self,
        part: PartRef<'_>,
        depth: usize,
    ) -> Result<Option<Vec<Piece>>, Error> {
        let piece_graph = EdgeGraph::new(part.mesh);
        let mut split = vec![false; piece_graph.n_edges()];
        bisect(&piece_graph, &part.mesh.triangles, &mut split);
        let opened = cut_along(part.mesh, &piece_graph, &split);
        let components = split_components(&opened.mesh);
        if components
            .iter()
            .any(|c| c.mesh.n_triangles() >= part.mesh.n_triangles())
        {
            return Ok(None);
        }
        mark_seam(&piece_graph, &split, part.vertices, self.graph, self.cut);
        self.report.splits += 1;
        let mut pieces = Vec::new();
        for component in components {
            let half = Part::piece_of(
                part.vertices,
                part.triangles,
                component,
                Some(&opened.origin),
            );
            pieces.append(&mut self.flatten_or_split(half, None, depth + 1)?);
        }
        Ok(Some(pieces))
    }
}

impl Seamer<'_> {
    /// Flattens one piece, adding seams while its refinement fails and then while its map overlaps
    /// itself (see the module doc), with `options` (the seamer's, or a variant of them). Seams are
    /// recorded in the seamer's `cut` and counted in its report.
    fn flatten_piece(
        &mut self,
        part: Part,
        options: &Options,
        first: Option<FlatChart>,
    ) -> Result<Flattened, Error> {
        let keep_b = self.keep_b;
        let mut piece = match self.flatten_piece_fold_free(part, options, first)? {
            Flattened::Chart(piece) => piece,
            apart => return Ok(apart),
        };
        for _ in 0..MAX_OVERLAP_SEAMS {
            let Some(target) = overlap_region(&piece, options) else {
                break;
            };
            let mesh = &piece.mesh;
            let loops = Topology::build(mesh)?.boundary_loops().to_vec();
            let piece_graph = EdgeGraph::new(mesh);
            let mut seam = vec![false; piece_graph.n_edges()];
            if outer_seam(
                &piece_graph,
                &mesh.positions,
                &loops,
                Some(&target),
                &mut seam,
            )
            .is_none()
            {
                break;
            }
            let (seamed, vertices) = cut_piece(mesh, &piece.vertices, &piece_graph, &seam);
            if falls_apart(&seamed) {
                break;
            }
            let mut flat = flatten_chart(&seamed, options, keep_b)?;
            let before = overlap_count(&piece.flat.report);
            flat.timings.add(&piece.flat.timings);
            if overlap_count(&flat.report) >= before {
                // The seam did not help: keep the map (and mesh) with fewer overlaps.
                piece.flat.timings = flat.timings;
                break;
            }
            mark_seam(&piece_graph, &seam, &piece.vertices, self.graph, self.cut);
            self.report.seam_paths += 1;
            piece = Piece {
                vertices,
                triangles: piece.triangles,
                mesh: seamed,
                flat,
            };
        }
        Ok(Flattened::Chart(piece))
    }
}

/// Marks the edges of a piece's `seam` (numbered as `piece_graph`) in the component's `cut`
/// (numbered as `graph`; `vertices`: the piece's vertex → component vertex). Boundary edges on
/// the seam's path are not cut.
fn mark_seam(
    piece_graph: &EdgeGraph,
    seam: &[bool],
    vertices: &[u32],
    graph: &EdgeGraph,
    cut: &mut [bool],
) {
    for (e, _) in seam.iter().enumerate().filter(|(_, s)| **s) {
        if piece_graph.is_boundary(e as u32) {
            continue;
        }
        let [a, b] = piece_graph.ends[e];
        if let Some(ce) = graph.edge_between(vertices[a as usize], vertices[b as usize]) {
            cut[ce as usize] = true;
        }
    }
}

/// The piece `mesh` cut along `seam`, and its vertex → component vertex map (`vertices` is
/// the uncut piece's).
fn cut_piece(
    mesh: &TriMesh,
    vertices: &[u32],
    piece_graph: &EdgeGraph,
    seam: &[bool],
) -> (TriMesh, Vec<u32>) {
    let seamed = cut_along(mesh, piece_graph, seam);
    let origin = seamed
        .origin
        .iter()
        .map(|&v| vertices[v as usize])
        .collect();
    (seamed.mesh, origin)
}

/// Whether a piece cut along a seam falls into two or more pieces (the seam joins two loops
/// that another seam joins already). Its parts are never flattened together: one map of
/// disjoint pieces places them anywhere relative to one another (1e7 units apart on
/// `motorBike.obj.gz`, whose overlap check then took 38 s); a seam for overlaps that would do
/// it is not cut, and the fold-free seams' parts are charted one by one.
fn falls_apart(mesh: &TriMesh) -> bool {
    split_components(mesh).len() > 1
}

/// Overlapping triangle pairs plus boundary intersections of a chart's final map.
fn overlap_count(report: &ChartReport) -> usize {
    report.overlaps.overlapping_pairs + report.overlaps.boundary_intersections
}

/// Where the refinement was asked for a globally injective map and the chart's map still
/// overlaps itself (an untangled start, which need not be injective): the vertices of the
/// overlapping triangles and crossing boundary edges found (up to the report's examples), as
/// the target of a seam. `None` where there is nothing to cut for.
fn overlap_region(piece: &Piece, options: &Options) -> Option<Vec<bool>> {
    let report = &piece.flat.report;
    let refined = report
        .refine
        .as_ref()
        .is_some_and(|r| r.path != RefinePath::Off);
    if !(options.refine.prevent_overlaps && refined && overlap_count(report) > 0) {
        return None;
    }
    let mut target = vec![false; piece.mesh.n_vertices()];
    for pair in &report.overlaps.examples {
        for t in [pair.first, pair.second] {
            for v in piece.mesh.triangles[t as usize] {
                target[v as usize] = true;
            }
        }
    }
    for pair in &report.overlaps.boundary_examples {
        for &v in pair.first.iter().chain(&pair.second) {
            target[v as usize] = true;
        }
    }
    target.iter().any(|&t| t).then_some(target)
}

impl Seamer<'_> {
    /// Flattens one piece, adding seams while its refinement fails (see the module doc).
    fn flatten_piece_fold_free(
        &mut self,
        part: Part,
        options: &Options,
        mut first: Option<FlatChart>,
    ) -> Result<Flattened, Error> {
        let keep_b = self.keep_b;
        let Part {
            mut mesh,
            mut vertices,
            triangles,
        } = part;
        let mut timings = Timings::default();
        let mut retries = 0;
        loop {
            let mut opts = options.clone();
            opts.refine.untangle = options.refine.untangle && retries == MAX_RETRIES;
            let mut flat = match first.take() {
                Some(done) => done,
                None => flatten_chart(&mesh, &opts, keep_b)?,
            };
            timings.add(&flat.timings);
            if retries == MAX_RETRIES || !refinement_failed(&flat.report) {
                flat.timings = timings;
                return Ok(Flattened::Chart(Piece {
                    vertices,
                    triangles,
                    mesh,
                    flat,
                }));
            }
            // Seams from where the Tutte start collapses, while it does; one from the farthest
            // vertex where it does not (but the map failed all the same).
            let mut added = 0;
            // The failed refinement's Tutte start, of this very mesh (where it got that far).
            let mut solved = flat
                .report
                .refine
                .as_mut()
                .and_then(|r| r.tutte_start.take());
            for _ in 0..MAX_SEAMS {
                let loops = Topology::build(&mesh)?.boundary_loops().to_vec();
                let target = match solved.take() {
                    Some(uv) => Some(collapsed(&mesh, &uv)),
                    None => tutte_collapsed(&mesh, &loops),
                };
                let collapsing = target.as_ref().is_some_and(|t| t.iter().any(|&c| c));
                if !collapsing && added > 0 {
                    break;
                }
                let piece_graph = EdgeGraph::new(&mesh);
                let mut seam = vec![false; piece_graph.n_edges()];
                let target = target.as_deref().filter(|_| collapsing);
                // Collapsed vertices all on the outer loop (a sliver there) give no seam: then
                // one from the farthest vertex.
                let placed = outer_seam(&piece_graph, &mesh.positions, &loops, target, &mut seam)
                    .or_else(|| outer_seam(&piece_graph, &mesh.positions, &loops, None, &mut seam));
                if placed.is_none() {
                    break;
                }
                let (seamed, seamed_vertices) = cut_piece(&mesh, &vertices, &piece_graph, &seam);
                mark_seam(&piece_graph, &seam, &vertices, self.graph, self.cut);
                self.report.seam_paths += 1;
                if falls_apart(&seamed) {
                    // A second seam between the same two loops: the parts are charted one by
                    // one, never flattened together.
                    let part = Part {
                        mesh: seamed,
                        vertices: seamed_vertices,
                        triangles,
                    };
                    return Ok(Flattened::Apart(part, timings));
                }
                (mesh, vertices) = (seamed, seamed_vertices);
                added += 1;
                if !collapsing {
                    break;
                }
            }
            if added == 0 {
                // No seam to add: the last attempt, untangling as the caller asked.
                if !opts.refine.untangle && options.refine.untangle {
                    flat = flatten_chart(&mesh, options, keep_b)?;
                    timings.add(&flat.timings);
                }
                flat.timings = timings;
                return Ok(Flattened::Chart(Piece {
                    vertices,
                    triangles,
                    mesh,
                    flat,
                }));
            }
            retries += 1;
        }
    }
}

/// The vertices of the triangles that the Tutte start ([`crate::refine::tutte`]) of a chart
/// collapses: UV area at most [`crate::metrics::ZERO_AREA_REL_TOL`] times the total, or
/// negative (rounding). On a nearly closed surface or a long tube the uniform Tutte map
/// shrinks the parts far from the outer loop exponentially; these are where a seam to the
/// outer loop helps. `None` when the Tutte solve itself fails.
fn tutte_collapsed(mesh: &TriMesh, loops: &[Vec<u32>]) -> Option<Vec<bool>> {
    let uv = crate::refine::tutte::tutte_embedding(&mesh.positions, &mesh.triangles, loops).ok()?;
    Some(collapsed(mesh, &uv))
}

/// The vertices of the triangles that `uv` (a Tutte start of `mesh`, up to a similarity)
/// collapses, as [`tutte_collapsed`] says.
fn collapsed(mesh: &TriMesh, uv: &[[f64; 2]]) -> Vec<bool> {
    let area = |t: &[u32; 3]| signed_area_uv(t.map(|v| uv[v as usize]));
    let total: f64 = mesh.triangles.iter().map(|t| area(t).abs()).sum();
    let tol = crate::metrics::ZERO_AREA_REL_TOL * total;
    let mut collapsed = vec![false; mesh.n_vertices()];
    for t in &mesh.triangles {
        let a = area(t);
        if a.is_nan() || a <= tol {
            for &v in t {
                collapsed[v as usize] = true;
            }
        }
    }
    collapsed
}
