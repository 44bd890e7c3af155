//! The whole job: raw mesh in, UVs and a report out.
//!
//! clean ([`crate::mesh::clean`]) → split into components → per component: topology, local
//! flattening and patch data (§3.2, [`crate::align::patch`]), assembly of B (Eq. 8), spectral
//! solve (Eqs. 5–7), aspect correction and orientation ([`crate::align::aspect`]) → layout
//! of the charts (turned to their minimum-area rectangles, skyline-packed:
//! [`crate::layout::pack`]) → fit into [0, 1]² (or keep surface units) → distortion metrics.

mod chart;
mod charts;
mod obj;

pub use obj::ObjArrays;
mod seams;

pub(crate) use chart::{FlatChart, flatten_chart};
pub(crate) use charts::{Charts, assemble_charts, build_charts, check_valid};
pub(crate) use seams::{Part, Piece, flatten_component};

use std::time::{Duration, Instant};

use crate::Error;
use crate::align::aspect::Normalization;
use crate::align::spectrum::{EigenMethod, EigenOptions};
use crate::cut::{CutMode, CutReport};
use crate::io::RawMesh;
use crate::layout::pack_and_fit;
use crate::mesh::{CleanMesh, CleanOptions, TriMesh, clean};
use crate::metrics::{Distortion, OverlapReport, distortion};
use crate::refine::{RefineOptions, RefineReport};

/// Where the output UVs live.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UvScale {
    /// Uniformly scaled and translated into [0, 1]², aspect kept (default).
    #[default]
    UnitSquare,
    /// Surface units: each chart's UV area equals its surface area.
    Surface,
}

/// Options of [`parameterize`], every field with its default.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Options {
    /// The paper's exact output: no aspect correction and no refinement (default false).
    pub raw: bool,
    /// Fold-free refinement (default: auto, symmetric Dirichlet; ignored with `raw`).
    pub refine: RefineOptions,
    /// Output UV scale (default [`UvScale::UnitSquare`]).
    pub uv_scale: UvScale,
    /// Cleaning options.
    pub clean: CleanOptions,
    /// Eigen solver options.
    pub eigen: EigenOptions,
    /// Drop closed components (with a count in the report) instead of failing (default false).
    pub skip_closed: bool,
    /// Gap between packed charts, relative to sqrt(total surface area) (default 0.02).
    pub chart_gap: f64,
    /// When to cut components open: handles, closed components, and seams where a chart's
    /// fold-free map fails (default [`CutMode::Auto`]; nothing is cut with `raw`).
    pub cut: CutMode,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            raw: false,
            refine: RefineOptions::default(),
            uv_scale: UvScale::UnitSquare,
            clean: CleanOptions::default(),
            eigen: EigenOptions::default(),
            skip_closed: false,
            chart_gap: 0.02,
            cut: CutMode::Auto,
        }
    }
}

impl Options {
    /// Sets [`Options::raw`].
    pub fn with_raw(mut self, raw: bool) -> Self {
        self.raw = raw;
        self
    }

    /// Sets [`Options::refine`].
    pub fn with_refine(mut self, refine: RefineOptions) -> Self {
        self.refine = refine;
        self
    }

    /// Sets [`Options::uv_scale`].
    pub fn with_uv_scale(mut self, uv_scale: UvScale) -> Self {
        self.uv_scale = uv_scale;
        self
    }

    /// Sets [`Options::clean`].
    pub fn with_clean(mut self, clean: CleanOptions) -> Self {
        self.clean = clean;
        self
    }

    /// Sets [`Options::eigen`].
    pub fn with_eigen(mut self, eigen: EigenOptions) -> Self {
        self.eigen = eigen;
        self
    }

    /// Sets [`Options::cut`].
    pub fn with_cut(mut self, cut: CutMode) -> Self {
        self.cut = cut;
        self
    }

    /// Sets [`Options::skip_closed`].
    pub fn with_skip_closed(mut self, skip_closed: bool) -> Self {
        self.skip_closed = skip_closed;
        self
    }
}

/// Wall-clock time per stage, summed over charts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timings {
    /// Cleaning (and component splitting).
    pub clean: Duration,
    /// 1-rings and boundary loops.
    pub topology: Duration,
    /// Local flattening and patch data (§3.2).
    pub flatten: Duration,
    /// Assembly of B (Eq. 8).
    pub assemble: Duration,
    /// Symbolic Cholesky analysis.
    pub symbolic: Duration,
    /// Numeric Cholesky factorization.
    pub numeric: Duration,
    /// Krylov iteration / dense eigen solve.
    pub eigen: Duration,
    /// Aspect correction, orientation, layout.
    pub normalize: Duration,
    /// Fold-free refinement.
    pub refine: Duration,
    /// Distortion metrics.
    pub metrics: Duration,
}

impl Timings {
    /// Sum of all stages.
    pub fn total(&self) -> Duration {
        self.clean
            + self.topology
            + self.flatten
            + self.assemble
            + self.symbolic
            + self.numeric
            + self.eigen
            + self.normalize
            + self.refine
            + self.metrics
    }

    /// Adds `o`'s stages to these.
    pub fn add(&mut self, o: &Timings) {
        self.clean += o.clean;
        self.topology += o.topology;
        self.flatten += o.flatten;
        self.assemble += o.assemble;
        self.symbolic += o.symbolic;
        self.numeric += o.numeric;
        self.eigen += o.eigen;
        self.normalize += o.normalize;
        self.refine += o.refine;
        self.metrics += o.metrics;
    }
}

/// Per-chart (component) report.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct ChartReport {
    /// The connected component of the cleaned mesh the chart belongs to (a component cut
    /// into several pieces gives several charts).
    pub component: usize,
    /// What was cut in the chart's component (`None`: nothing).
    pub cut: Option<CutReport>,
    /// Vertices of the chart.
    pub n_vertices: usize,
    /// Triangles of the chart.
    pub n_triangles: usize,
    /// Boundary loops (1 = disk; more = holes).
    pub boundary_loops: usize,
    /// Rank-deficient patches handled by the pseudo-inverse fallback.
    pub degenerate_patches: usize,
    /// Stored entries of B.
    pub nnz_b: usize,
    /// λ₂, λ₃ of B (Rayleigh quotients).
    pub eigenvalues: [f64; 2],
    /// Estimate of λ₄, where known.
    pub next_eigenvalue: Option<f64>,
    /// Residuals ‖Bv − λv‖.
    pub residuals: [f64; 2],
    /// Krylov block steps.
    pub eigen_steps: usize,
    /// Linear solves.
    pub eigen_solves: usize,
    /// Dense, direct sparse or multilevel path.
    pub eigen_method: EigenMethod,
    /// Vertex counts of the multilevel hierarchy, finest first (empty for the direct paths).
    pub eigen_levels: Vec<usize>,
    /// LOBPCG iterations per multilevel level, finest first (empty for the direct paths).
    pub eigen_level_iterations: Vec<usize>,
    /// Whether the multilevel solve did not converge and the direct one ran instead.
    pub eigen_fell_back: bool,
    /// Whether the multilevel solve stopped before its finest level, where the refinement
    /// replaces the paper's map (only where it does not untangle it): the map of the coarse
    /// eigenvectors prolonged to the chart flipped more than a quarter of the triangles, so the
    /// refinement starts from a Tutte map, or it is a fold-free, globally injective start that
    /// the refinement does not keep as it is (`distortion_raw.flipped` is then 0), so the
    /// refinement starts from it. The paper's map (`distortion_raw`, the refinement's
    /// `before`), λ₂, λ₃ and the residuals are then the prolonged ones'; there is no next
    /// eigenvalue or subspace estimate.
    pub eigen_fine_skipped: bool,
    /// The multilevel solve's estimated subspace angle (`None` for the direct paths).
    pub eigen_subspace_estimate: Option<f64>,
    /// Stored values of the Cholesky factor.
    pub factor_nnz: usize,
    /// The factor's fill-reducing ordering (`None` for the dense path).
    pub factor_ordering: Option<crate::align::factor::OrderingKind>,
    /// Surface area of the chart (input length²).
    pub surface_area: f64,
    /// Mean diagonal of B, the scale the eigenvalues compare to.
    pub mean_diag_b: f64,
    /// Aspect correction, reflection and scale applied.
    pub normalization: Normalization,
    /// Distortion of the chart's raw spectral map (before aspect correction).
    pub distortion_raw: Distortion,
    /// What the fold-free refinement did (`None` with `raw`).
    pub refine: Option<RefineReport>,
    /// Distortion of the chart's final map.
    pub distortion: Distortion,
    /// Overlap check of the chart's final map (the report of [`crate::metrics::overlaps`], the
    /// check of `alof metrics`, by [`crate::metrics::overlaps_of_chart`]): overlapping
    /// triangle pairs and crossing boundary edges within the chart.
    pub overlaps: OverlapReport,
}

/// A closed component dropped with [`Options::skip_closed`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SkippedComponent {
    /// Its index among all components of the cleaned mesh, in order, as in
    /// [`Error::ClosedComponent`].
    pub component: usize,
    /// Its vertices.
    pub n_vertices: usize,
    /// Its triangles.
    pub n_triangles: usize,
}

/// The result of [`parameterize`].
#[derive(Clone, Debug)]
pub struct Parameterization {
    /// The cleaned mesh the UVs belong to, cut along the seams of `crate::cut` (a vertex on
    /// a seam is one vertex per side), with maps back to the input.
    pub mesh: CleanMesh,
    /// One UV per vertex of `mesh.mesh` (`uv.len() == mesh.mesh.n_vertices()`). Vertices of
    /// skipped closed components get NaN.
    pub uv: Vec<[f64; 2]>,
    /// `true` for each triangle of `mesh.mesh` that has UVs (false: skipped closed component).
    pub triangle_has_uv: Vec<bool>,
    /// One report per parameterized chart, in component order.
    pub charts: Vec<ChartReport>,
    /// Closed components dropped (only with `skip_closed`).
    pub skipped_closed: Vec<SkippedComponent>,
    /// Time per stage.
    pub timings: Timings,
    /// Distortion of the whole output map (all charts).
    pub distortion: Distortion,
    /// Overlap check of the whole output map (all charts, as laid out): pairs within a chart
    /// and between charts.
    pub overlaps: OverlapReport,
    /// Vertices added by cutting seams: `mesh.mesh.n_vertices()` minus the cleaned mesh's.
    pub seam_vertices: usize,
}

/// One UV per vertex of the charted mesh (`n_vertices` of them) from each chart's laid-out
/// points (`chart_uvs[i][k]`: the UV of `pieces[i].vertices[k]`); NaN for vertices in no chart.
pub(crate) fn place_chart_uvs(
    n_vertices: usize,
    pieces: &[Piece],
    chart_uvs: Vec<Vec<[f64; 2]>>,
) -> Vec<[f64; 2]> {
    let mut uv = vec![[f64::NAN; 2]; n_vertices];
    for (piece, packed) in pieces.iter().zip(&chart_uvs) {
        for (&v, p) in piece.vertices.iter().zip(packed) {
            uv[v as usize] = *p;
        }
    }
    uv
}

/// Distortion and overlap check of a whole output map: `uv` over the triangles of `mesh` that
/// have UVs (`has_uv`). Where one chart covers the whole mesh (`single`: its figures), they are
/// the whole map's (every figure is invariant under the uniform scale and translation of the
/// layout), so the passes are not repeated.
pub(crate) fn map_figures(
    mesh: &TriMesh,
    uv: &[[f64; 2]],
    has_uv: &[bool],
    single: Option<(&Distortion, &OverlapReport)>,
) -> (Distortion, OverlapReport) {
    let kept: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .zip(has_uv)
        .filter(|(_, has)| **has)
        .map(|(t, _)| *t)
        .collect();
    match single {
        Some((d, o)) if kept.len() == mesh.n_triangles() => (d.clone(), o.clone()),
        _ => (
            distortion(&mesh.positions, &kept, uv, &kept),
            crate::metrics::overlaps(uv, &kept),
        ),
    }
}

/// Runs the whole pipeline on a raw mesh.
///
/// A mesh of fewer than 5,000 faces is parameterized on a one-thread rayon pool of this
/// calling thread's own (built at its first such call and kept while the thread lives: one
/// more OS thread per calling thread), unless the caller is already on a rayon worker, which
/// keeps its pool. The result does not depend on it.
pub fn parameterize(raw: &RawMesh, options: &Options) -> Result<Parameterization, Error> {
    // A small mesh runs on a one-thread pool (see `SINGLE_THREAD_BELOW`), one per calling
    // thread and kept for its next calls (building one per call costs a good part of what it
    // saves: docs/method.md, "Determinism"), so that callers on different threads never wait
    // for each other. A caller already on a rayon worker keeps its pool; a pool that cannot be
    // built is no error.
    thread_local! {
        static ONE_THREAD: Option<rayon::ThreadPool> =
            rayon::ThreadPoolBuilder::new().num_threads(1).build().ok();
    }
    if raw.n_faces() < SINGLE_THREAD_BELOW && rayon::current_thread_index().is_none() {
        let on_one = ONE_THREAD.with(|pool| {
            pool.as_ref()
                .map(|p| p.install(|| parameterize_on_this_pool(raw, options)))
        });
        if let Some(result) = on_one {
            return result;
        }
    }
    parameterize_on_this_pool(raw, options)
}

/// Meshes with fewer faces than this are parameterized on one thread: waking the other
/// workers for every parallel loop costs more than it gains (measurements: docs/method.md,
/// "Determinism"). The results are the same either way: every parallel sum is added in a fixed
/// order.
const SINGLE_THREAD_BELOW: usize = 5_000;

fn parameterize_on_this_pool(raw: &RawMesh, options: &Options) -> Result<Parameterization, Error> {
    let s = Instant::now();
    let cleaned = clean(raw, &options.clean)?;
    let mut timings = Timings {
        clean: s.elapsed(),
        ..Timings::default()
    };
    let mut result = parameterize_clean(cleaned, options)?;
    timings.add(&result.timings);
    result.timings = timings;
    Ok(result)
}

/// Runs the pipeline on an already cleaned mesh (see [`crate::mesh::clean`]).
pub fn parameterize_clean(
    cleaned: CleanMesh,
    options: &Options,
) -> Result<Parameterization, Error> {
    let Charts {
        mesh: cleaned,
        charts: mut pieces,
        triangle_has_uv,
        skipped_closed,
        mut timings,
        seam_vertices,
    } = build_charts(cleaned, options, false)?;
    let s = Instant::now();
    let total_area: f64 = pieces.iter().map(|p| p.flat.report.surface_area).sum();
    let mut chart_uvs: Vec<Vec<[f64; 2]>> = pieces
        .iter_mut()
        .map(|p| std::mem::take(&mut p.flat.uv))
        .collect();
    pack_and_fit(
        &mut chart_uvs,
        options.chart_gap * total_area.sqrt(),
        options.uv_scale == UvScale::UnitSquare,
    );
    let mesh = &cleaned.mesh;
    let uv = place_chart_uvs(mesh.n_vertices(), &pieces, chart_uvs);
    let charts: Vec<ChartReport> = pieces.into_iter().map(|p| p.flat.report).collect();
    timings.normalize += s.elapsed();
    let s = Instant::now();
    let single = (charts.len() == 1).then(|| (&charts[0].distortion, &charts[0].overlaps));
    let (dist, overlaps) = map_figures(mesh, &uv, &triangle_has_uv, single);
    timings.metrics += s.elapsed();
    Ok(Parameterization {
        mesh: cleaned,
        uv,
        triangle_has_uv,
        charts,
        skipped_closed,
        timings,
        distortion: dist,
        overlaps,
        seam_vertices,
    })
}
