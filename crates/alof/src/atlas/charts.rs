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
//! and each resulting piece is treated the same way, at most [`MAX_SPLIT_DEPTH`] splits deep
//! and, for the stretch, never below [`MIN_SPLIT_TRIANGLES`] triangles. A part whose paper map
//! passes is flattened by [`crate::parameterize`]'s seam policy with the refinement on, which
//! makes it fold-free and overlap-free (adding its own seams or splits only where the
//! refinement fails) and lowers the energy of the tested map; its L∞ is not tested (a few
//! sliver triangles give a near-isometric chart a high L∞ that no split would lower).

use rayon::prelude::*;

use super::segment::{normal_agreement, split_by_normals};
use crate::Error;
use crate::cut::graph::{EdgeGraph, NONE};
use crate::cut::handles::genus;
use crate::cut::{bisect, cut_along};
use crate::mesh::{TriMesh, split_components};
use crate::pipeline::{
    ChartReport, Options, Part, Piece, Timings, flatten_chart, flatten_component,
};
use crate::refine::RefineMode;

/// How deep splits may nest (each split makes pieces of fewer triangles; the fallback bisection
/// may give more than two).
pub const MAX_SPLIT_DEPTH: usize = 12;

/// A part with fewer triangles is not split for its stretch (it still is where it is closed or
/// has handles): below that, seams cost more texture space and border texels than the stretch
/// they save.
pub const MIN_SPLIT_TRIANGLES: usize = 64;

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

/// Splits and flattens one connected component (see the module documentation).
///
/// # Errors
/// Those of [`flatten_component`] on a part.
pub(crate) fn chart_component(
    mesh: &TriMesh,
    options: &Options,
    max_stretch: f64,
    max_stretch_inf: f64,
) -> Result<ComponentCharts, Error> {
    let identity = |n: usize| (0..n as u32).collect::<Vec<u32>>();
    let whole = Part {
        vertices: identity(mesh.n_vertices()),
        triangles: identity(mesh.n_triangles()),
        mesh: mesh.clone(),
    };
    let mut test = options.clone();
    test.refine.mode = RefineMode::Off;
    let charter = Charter {
        options,
        test: &test,
        max_stretch,
        max_stretch_inf,
    };
    charter.chart(whole, 0)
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
                if let Some(charts) = self.split(&part, &graph, depth, spent)? {
                    return Ok(charts);
                }
            }
            return self.flatten(&part, spent);
        }
        let splittable = splittable && n_t >= MIN_SPLIT_TRIANGLES;
        if splittable && normal_agreement(&part.mesh) < MIN_NORMAL_AGREEMENT {
            if let Some(charts) = self.split(&part, &graph, depth, spent)? {
                return Ok(charts);
            }
        }
        match flatten_chart(&part.mesh, self.test, false) {
            Ok(flat) => {
                spent.add(&flat.timings);
                if passes(&flat.report, self.max_stretch, f64::INFINITY) || !splittable {
                    return self.flatten(&part, spent);
                }
            }
            // Only slits of coincident vertices: open it by a split (or, too small for one,
            // as the seam policy opens such a piece).
            Err(Error::ClosedComponent { .. }) => {
                if splittable {
                    if let Some(charts) = self.split(&part, &graph, depth, spent)? {
                        return Ok(charts);
                    }
                }
                return self.flatten(&part, spent);
            }
            // No map of the whole (a numerical failure): its pieces may have one.
            Err(e) => {
                if splittable {
                    if let Some(charts) = self.split(&part, &graph, depth, spent)? {
                        return Ok(charts);
                    }
                }
                return Err(e);
            }
        }
        // The paper's map fails the bound: the refined one may pass, where it is small enough
        // for the test to cost less than the split it may save.
        if n_t > MAX_REFINED_TEST_TRIANGLES {
            if let Some(charts) = self.split(&part, &graph, depth, spent)? {
                return Ok(charts);
            }
        }
        let refined = match self.flatten(&part, Timings::default()) {
            Ok(refined) => refined,
            Err(e) => {
                return match self.split(&part, &graph, depth, spent)? {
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
        match self.split(&part, &graph, depth, with_refined)? {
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

    /// Flattens `part` by the seam policy ([`flatten_component`]), its pieces numbered as the
    /// component; `spent` (the time of the tests) goes with the first piece.
    fn flatten(&self, part: &Part, spent: Timings) -> Result<ComponentCharts, Error> {
        let mut pieces = flatten_component(&part.mesh, self.options, false)?;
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
    /// `None` where the split leaves no piece smaller than `part`.
    fn split(
        &self,
        part: &Part,
        graph: &EdgeGraph,
        depth: usize,
        spent: Timings,
    ) -> Result<Option<ComponentCharts>, Error> {
        let mut cut = vec![false; graph.n_edges()];
        match split_by_normals(&part.mesh, graph) {
            Some(side) => {
                for (e, f) in graph.faces.iter().enumerate() {
                    if f[1] != NONE && side[f[0] as usize] != side[f[1] as usize] {
                        cut[e] = true;
                    }
                }
            }
            None => {
                bisect(graph, &part.mesh.triangles, &mut cut);
            }
        }
        let opened = cut_along(&part.mesh, graph, &cut);
        let components = split_components(&opened.mesh);
        let n_t = part.mesh.n_triangles();
        if components.len() < 2 || components.iter().any(|c| c.mesh.n_triangles() >= n_t) {
            return Ok(None);
        }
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
        Ok(Some(all))
    }
}
