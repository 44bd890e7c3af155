//! The run report of `alof flatten` and `alof demo`: printed as a summary, written as JSON
//! with `--json`; with constraints, their section (residuals, how each chart was solved).

use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;

use serde::Serialize;

use alof::ChartReport;
use alof::CleanReport;
use alof::EigenMethod;
use alof::constraints::{ConstrainedMap, Constraints};
use alof::io::RawMesh;
use alof::metrics::Distortion;
use alof::{Options, Parameterization};
use alof::{RefinePath, RefineReport};

/// Schema version of the JSON report; bumped on incompatible changes.
pub const REPORT_VERSION: u32 = 1;

/// Distortion figures (see `alof::metrics::Distortion` for the definitions).
#[derive(Debug, Serialize)]
pub struct DistortionJson {
    l2: f64,
    linf: f64,
    flipped: usize,
    zero_area: usize,
    degenerate_3d: usize,
    triangles: usize,
    angle_distortion_deg: f64,
    conformal: f64,
    area_distortion: f64,
}

impl DistortionJson {
    /// The one-line human form shared by every summary.
    pub fn line(&self) -> String {
        format!(
            "L² {:.4}  L∞ {:.3}  flipped {}  zero-area {}  angle {:.2}°  conformal {:.4}  area {:.4}",
            self.l2,
            self.linf,
            self.flipped,
            self.zero_area,
            self.angle_distortion_deg,
            self.conformal,
            self.area_distortion
        )
    }
}

impl From<&Distortion> for DistortionJson {
    fn from(d: &Distortion) -> Self {
        DistortionJson {
            l2: d.l2,
            linf: d.linf,
            flipped: d.flipped,
            zero_area: d.zero_area,
            degenerate_3d: d.degenerate_3d,
            triangles: d.n_triangles,
            angle_distortion_deg: d.angle_distortion_deg,
            conformal: d.conformal,
            area_distortion: d.area_distortion,
        }
    }
}

/// The overlap check of a map (`alof::metrics::overlaps`, as `alof metrics` runs it).
#[derive(Debug, Serialize)]
pub struct OverlapsJson {
    overlapping_pairs: usize,
    boundary_intersections: usize,
}

impl From<&alof::OverlapReport> for OverlapsJson {
    fn from(o: &alof::OverlapReport) -> Self {
        OverlapsJson {
            overlapping_pairs: o.overlapping_pairs,
            boundary_intersections: o.boundary_intersections,
        }
    }
}

impl OverlapsJson {
    /// Whether the map overlaps itself.
    fn any(&self) -> bool {
        self.overlapping_pairs + self.boundary_intersections > 0
    }

    /// "N overlapping triangle pairs, M boundary intersections".
    fn line(&self) -> String {
        format!(
            "{} overlapping triangle pairs, {} boundary intersections",
            self.overlapping_pairs, self.boundary_intersections
        )
    }
}

/// What the refinement did to a chart.
#[derive(Debug, Serialize)]
pub struct RefineJson {
    path: &'static str,
    iterations: usize,
    energy_start: Option<f64>,
    energy_end: Option<f64>,
    failure: Option<String>,
    overlaps_prevented: bool,
    before: DistortionJson,
    /// The decimated copy of a chart refined coarse to fine.
    #[serde(skip_serializing_if = "Option::is_none")]
    coarse: Option<CoarseJson>,
}

/// The decimated copy's figures ([`alof::refine::CoarseReport`]).
#[derive(Debug, Serialize)]
pub struct CoarseJson {
    vertices: usize,
    iterations: usize,
    l2: f64,
    carried_l2: f64,
    boundary_on_copy: bool,
}

impl From<&RefineReport> for RefineJson {
    fn from(r: &RefineReport) -> Self {
        RefineJson {
            path: match r.path {
                RefinePath::Off => "off (paper map)",
                RefinePath::RefinedFromPaper => "refined from the paper map",
                RefinePath::RefinedFromTutte => "paper map folded: refined from a Tutte start",
                RefinePath::RefinedFromCoarse => {
                    "paper map folded: refined from a Tutte start on a decimated copy, carried to every vertex"
                }
                RefinePath::RefinedFromUntangled => {
                    "paper map folded, Tutte start degenerate: untangled, then refined"
                }
                RefinePath::RefinedFromFreeMap => {
                    "constrained map folded or overlapped: refined from the free map moved onto the pins"
                }
                RefinePath::RefinedFromLast => {
                    "refined from the last refined map, moved with the constrained map"
                }
                RefinePath::PaperKept => "paper map kept (refinement was not better)",
                RefinePath::Failed => "refinement failed: paper map kept",
                RefinePath::NearIsometric => "paper map kept: already near-isometric (L² ≤ 1.001)",
                _ => "refined",
            },
            iterations: r.iterations,
            energy_start: r.energy_history.first().copied(),
            energy_end: r.energy_history.last().copied(),
            failure: r.failure.clone(),
            overlaps_prevented: r.overlaps_prevented,
            before: (&r.before).into(),
            coarse: r.coarse.as_ref().map(|c| CoarseJson {
                vertices: c.vertices,
                iterations: c.iterations,
                l2: c.l2,
                carried_l2: c.carried_l2,
                boundary_on_copy: c.boundary_on_copy,
            }),
        }
    }
}

/// What was cut in a chart's component.
#[derive(Debug, Serialize)]
pub struct CutJson {
    genus: usize,
    closed: bool,
    handle_loops: usize,
    seam_paths: usize,
    cut_edges: usize,
    cut_length: f64,
    pieces: usize,
    splits: usize,
}

impl From<&alof::CutReport> for CutJson {
    fn from(c: &alof::CutReport) -> Self {
        CutJson {
            genus: c.genus,
            closed: c.closed,
            handle_loops: c.handle_loops,
            seam_paths: c.seam_paths,
            cut_edges: c.cut_edges,
            cut_length: c.cut_length,
            pieces: c.pieces,
            splits: c.splits,
        }
    }
}

/// One chart.
#[derive(Debug, Serialize)]
pub struct ChartJson {
    component: usize,
    cut: Option<CutJson>,
    vertices: usize,
    triangles: usize,
    boundary_loops: usize,
    degenerate_patches: usize,
    nnz_b: usize,
    mean_diag_b: f64,
    eigenvalues: [f64; 2],
    next_eigenvalue: Option<f64>,
    residuals: [f64; 2],
    eigen_method: &'static str,
    eigen_steps: usize,
    eigen_solves: usize,
    eigen_levels: Vec<usize>,
    eigen_level_iterations: Vec<usize>,
    eigen_fell_back: bool,
    eigen_fine_skipped: bool,
    eigen_subspace_estimate: Option<f64>,
    factor_nnz: usize,
    factor_ordering: Option<&'static str>,
    aspect_correction: Option<[[f64; 2]; 2]>,
    reflected: bool,
    distortion_raw: DistortionJson,
    refine: Option<RefineJson>,
    distortion: DistortionJson,
    overlaps: OverlapsJson,
}

impl From<&ChartReport> for ChartJson {
    fn from(c: &ChartReport) -> Self {
        ChartJson {
            component: c.component,
            cut: c.cut.as_ref().map(CutJson::from),
            vertices: c.n_vertices,
            triangles: c.n_triangles,
            boundary_loops: c.boundary_loops,
            degenerate_patches: c.degenerate_patches,
            nnz_b: c.nnz_b,
            mean_diag_b: c.mean_diag_b,
            eigenvalues: c.eigenvalues,
            next_eigenvalue: c.next_eigenvalue,
            residuals: c.residuals,
            eigen_method: match c.eigen_method {
                EigenMethod::Dense => "dense",
                EigenMethod::ShiftInvertLanczos => "shift-invert block Lanczos",
                EigenMethod::Multilevel => "multilevel LOBPCG",
            },
            eigen_steps: c.eigen_steps,
            eigen_solves: c.eigen_solves,
            eigen_levels: c.eigen_levels.clone(),
            eigen_level_iterations: c.eigen_level_iterations.clone(),
            eigen_fell_back: c.eigen_fell_back,
            eigen_fine_skipped: c.eigen_fine_skipped,
            eigen_subspace_estimate: c.eigen_subspace_estimate,
            factor_nnz: c.factor_nnz,
            factor_ordering: c.factor_ordering.map(|o| o.name()),
            aspect_correction: c.normalization.aspect,
            reflected: c.normalization.reflected,
            distortion_raw: (&c.distortion_raw).into(),
            refine: c.refine.as_ref().map(RefineJson::from),
            distortion: (&c.distortion).into(),
            overlaps: (&c.overlaps).into(),
        }
    }
}

/// The atlas of `alof atlas`: how it was split and packed, and the independent check of its
/// padding.
#[derive(Debug, Serialize)]
pub struct AtlasJson {
    /// Splits made for the stretch bounds, closed components and handles.
    splits: usize,
    /// Pairs of adjacent charts merged after the splits (their union within the bounds).
    merges: usize,
    /// Pieces added by cutting charts that filled their bounding box poorly (UVs kept).
    packing_cuts: usize,
    /// Total 3D length of the seams (input units).
    seam_length: f64,
    /// The L² and L∞ stretch bounds a part was split against.
    max_stretch: f64,
    max_stretch_inf: f64,
    /// The packing cuts' seam weight (`--seam-weight`); null with `--no-packing-cuts`.
    seam_weight: Option<f64>,
    /// Side of the square atlas, and padding between charts, in texels.
    resolution: u32,
    padding: u32,
    /// Texels per unit of input length.
    texels_per_unit: f64,
    /// Rows of the atlas the charts reach.
    rows_used: u32,
    /// Chart UV area over the atlas area.
    utilization: f64,
    /// Texels of one chart closer than the padding to another's, by an independent
    /// rasterization of the output (0 in a valid atlas).
    padding_conflicts: usize,
    /// UV points outside [0, 1]² (0 in a valid atlas).
    outside_unit_square: usize,
    /// Triangles the padding check could not rasterize (a non-finite UV, no chart; 0 in a
    /// valid atlas).
    unchecked_triangles: usize,
    /// Wall-clock milliseconds of the library call (the parts are charted in parallel: the
    /// stage times, summed over charts, add up to more).
    wall_ms: f64,
    /// Wall-clock milliseconds of the packing cuts' search (0 without packing cuts).
    packing_cuts_ms: f64,
    /// Wall-clock milliseconds of the packing (the density search).
    packing_ms: f64,
}

impl AtlasJson {
    /// The section of `atlas`, made with `options`.
    pub fn new(atlas: &alof::Atlas, options: &alof::AtlasOptions) -> AtlasJson {
        let p = &atlas.packing;
        AtlasJson {
            splits: atlas.splits,
            merges: atlas.merges,
            packing_cuts: atlas.packing_cuts,
            seam_length: atlas.seam_length,
            max_stretch: options.max_stretch,
            max_stretch_inf: options.max_stretch_inf,
            seam_weight: options.packing_cut_weight(),
            resolution: p.resolution,
            padding: p.padding,
            texels_per_unit: p.texels_per_unit,
            rows_used: p.rows_used,
            utilization: p.utilization,
            padding_conflicts: atlas.padding_check.conflicting_texels,
            outside_unit_square: atlas.padding_check.points_outside,
            unchecked_triangles: atlas.padding_check.invalid_triangles,
            wall_ms: ms(atlas.elapsed),
            packing_cuts_ms: ms(atlas.packing_cuts_time),
            packing_ms: ms(atlas.packing_time),
        }
    }

    /// The summary's line.
    fn line(&self) -> String {
        format!(
            "  atlas      {r}×{r} texels, padding {}, {:.4} texels per unit, {} rows used, utilization {:.3}; {}, {}, {} cut for packing, seams {:.4} long (3D); made in {:.0} ms (wall; packing cuts {:.0} ms, packing {:.0} ms; the stage times below are summed over the charts, charted in parallel)\n",
            self.padding,
            self.texels_per_unit,
            self.rows_used,
            self.utilization,
            plural(self.splits, "split"),
            plural(self.merges, "merge"),
            plural(self.packing_cuts, "piece"),
            self.seam_length,
            self.wall_ms,
            self.packing_cuts_ms,
            self.packing_ms,
            r = self.resolution,
        )
    }
}

/// What cleaning changed.
#[derive(Debug, Serialize)]
pub struct CleaningJson {
    vertices: usize,
    triangles: usize,
    unreferenced_vertices: usize,
    repeated_index_triangles: usize,
    zero_area_triangles: usize,
    duplicate_triangles: usize,
    reoriented_triangles: usize,
    pinched_vertices_split: usize,
    nonmanifold_edges_cut: usize,
    /// (component index, vertices, triangles) of each skipped closed component.
    skipped_closed_components: Vec<[usize; 3]>,
}

impl CleaningJson {
    /// The section of a cleaning that left `vertices` and `triangles` (before any seam) and
    /// skipped the closed components `skipped`.
    pub fn new(
        r: &CleanReport,
        vertices: usize,
        triangles: usize,
        skipped: &[alof::SkippedComponent],
    ) -> CleaningJson {
        CleaningJson {
            vertices,
            triangles,
            unreferenced_vertices: r.unreferenced_vertices,
            repeated_index_triangles: r.repeated_index_triangles,
            zero_area_triangles: r.zero_area_triangles,
            duplicate_triangles: r.duplicate_triangles,
            reoriented_triangles: r.reoriented_triangles,
            pinched_vertices_split: r.pinched_vertices_split,
            nonmanifold_edges_cut: r.nonmanifold_edges_cut,
            skipped_closed_components: skipped
                .iter()
                .map(|s| [s.component, s.n_vertices, s.n_triangles])
                .collect(),
        }
    }
}

/// Time per stage in milliseconds.
#[derive(Debug, Serialize)]
pub struct TimingsJson {
    read: f64,
    clean: f64,
    topology: f64,
    flatten: f64,
    assemble: f64,
    symbolic: f64,
    numeric: f64,
    eigen: f64,
    normalize: f64,
    refine: f64,
    metrics: f64,
    write: f64,
    total: f64,
}

/// "1 loop", "2 loops".
fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        format!("1 {word}")
    } else {
        format!("{n} {word}s")
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// The whole report.
#[derive(Debug, Serialize)]
pub struct Report {
    version: u32,
    input: String,
    output: String,
    input_vertices: usize,
    input_faces: usize,
    raw: bool,
    cleaning: CleaningJson,
    /// Vertices added by the seams (a vertex on a seam is one per side in the output).
    seam_vertices: usize,
    charts: Vec<ChartJson>,
    distortion: DistortionJson,
    /// The whole map's overlap check (within and between charts).
    overlaps: OverlapsJson,
    timings_ms: TimingsJson,
    /// Only with --pin / --constraints: how each chart was solved, each constraint's residual.
    #[serde(skip_serializing_if = "Option::is_none")]
    constraints: Option<ConstraintsReport>,
    /// Only from `alof atlas`: the splits, the seams and the packing.
    #[serde(skip_serializing_if = "Option::is_none")]
    atlas: Option<AtlasJson>,
    /// [`cleaning_notes`] of the run (printed as warnings, not serialized: `cleaning` has the
    /// counts).
    #[serde(skip)]
    cleaning_notes: Vec<String>,
    /// `--allow-overlaps` (the scaffold was off by request; for the warnings).
    #[serde(skip)]
    overlaps_allowed: bool,
}

/// One line for each thing cleaning dropped or changed (nothing for a clean mesh).
pub fn cleaning_notes(r: &CleanReport) -> Vec<String> {
    [
        (r.unreferenced_vertices, "unreferenced vertices dropped"),
        (
            r.repeated_index_triangles,
            "triangles with a repeated vertex dropped",
        ),
        (r.zero_area_triangles, "zero-area triangles dropped"),
        (r.duplicate_triangles, "duplicate triangles dropped"),
        (
            r.reoriented_triangles,
            "triangles re-oriented to agree with their neighbours",
        ),
        (
            r.pinched_vertices_split,
            "pinched vertices split into one vertex per fan",
        ),
        (r.nonmanifold_edges_cut, "non-manifold edges cut apart"),
    ]
    .into_iter()
    .filter(|&(n, _)| n > 0)
    .map(|(n, what)| format!("{n} {what}"))
    .collect()
}

impl Report {
    /// Builds the report of one run.
    pub fn new(
        input: &str,
        output: &Path,
        raw: &RawMesh,
        result: &Parameterization,
        options: &Options,
        read: Duration,
        write: Duration,
    ) -> Report {
        let r = &result.mesh.report;
        let t = &result.timings;
        Report {
            version: REPORT_VERSION,
            input: input.to_string(),
            output: output.display().to_string(),
            input_vertices: raw.positions.len(),
            input_faces: raw.n_faces(),
            raw: options.raw,
            seam_vertices: result.seam_vertices,
            cleaning: CleaningJson::new(
                r,
                result.mesh.mesh.n_vertices() - result.seam_vertices,
                result.mesh.mesh.n_triangles(),
                &result.skipped_closed,
            ),
            charts: result.charts.iter().map(ChartJson::from).collect(),
            distortion: (&result.distortion).into(),
            overlaps: (&result.overlaps).into(),
            timings_ms: TimingsJson {
                read: ms(read),
                clean: ms(t.clean),
                topology: ms(t.topology),
                flatten: ms(t.flatten),
                assemble: ms(t.assemble),
                symbolic: ms(t.symbolic),
                numeric: ms(t.numeric),
                eigen: ms(t.eigen),
                normalize: ms(t.normalize),
                refine: ms(t.refine),
                metrics: ms(t.metrics),
                write: ms(write),
                total: ms(read + t.total() + write),
            },
            constraints: None,
            atlas: None,
            cleaning_notes: cleaning_notes(r),
            overlaps_allowed: !options.refine.prevent_overlaps,
        }
    }

    /// Adds the constraints section (residuals, per-chart method, warnings).
    pub fn with_constraints(mut self, constraints: ConstraintsReport) -> Report {
        self.constraints = Some(constraints);
        self
    }

    /// Adds the atlas section (splits, seams, packing).
    pub fn with_atlas(mut self, atlas: AtlasJson) -> Report {
        self.atlas = Some(atlas);
        self
    }

    /// Warnings about what cleaning dropped or changed, and about the result.
    pub fn warnings(&self) -> Vec<String> {
        let c = &self.cleaning;
        let mut w = self.cleaning_notes.clone();
        for [i, v, t] in &c.skipped_closed_components {
            w.push(format!(
                "component {i} ({v} vertices, {t} triangles) skipped: it is closed (no boundary)"
            ));
        }
        for (i, ch) in self.charts.iter().enumerate() {
            if ch.distortion.flipped > 0 {
                let why = match ch.refine.as_ref().map(|r| r.failure.is_some()) {
                    Some(true) => "the refinement failed, see below",
                    Some(false) => "refinement is off",
                    None if self.raw => "--raw: the paper's exact output",
                    None => "the constrained map was not refined",
                };
                w.push(format!(
                    "chart {i}: {} of {} triangles are flipped (the paper's method folds on \
                     strongly curved surfaces; {why})",
                    ch.distortion.flipped, ch.distortion.triangles
                ));
            }
            if let Some(r) = &ch.refine
                && let Some(f) = &r.failure
            {
                w.push(format!("chart {i}: refinement failed, paper map kept: {f}"));
            }
            if ch.overlaps.any() {
                let why = match &ch.refine {
                    Some(r) if r.overlaps_prevented => "",
                    Some(_) if self.overlaps_allowed => " (--allow-overlaps)",
                    Some(r) if r.path.starts_with("off") => " (refinement is off)",
                    Some(_) => " (its start was not overlap-free, so the scaffold could not run)",
                    None if self.raw => " (--raw: the paper's exact output)",
                    None => " (the constrained map was not refined)",
                };
                w.push(format!(
                    "chart {i}: the map overlaps itself: {}{why}; a texture painted on it \
                     repeats there",
                    ch.overlaps.line()
                ));
            }
        }
        let within: usize = self
            .charts
            .iter()
            .map(|c| c.overlaps.overlapping_pairs)
            .sum();
        if self.overlaps.overlapping_pairs > within {
            w.push(format!(
                "{} overlapping triangle pairs between charts (the layout overlaps)",
                self.overlaps.overlapping_pairs - within
            ));
        }
        if let Some(c) = &self.constraints {
            w.extend(c.warnings().iter().cloned());
        }
        if let Some(a) = &self.atlas {
            if a.padding_conflicts > 0 {
                w.push(format!(
                    "{} texels of a chart lie closer than the padding ({} texels) to another chart",
                    a.padding_conflicts, a.padding
                ));
            }
            if a.unchecked_triangles > 0 {
                w.push(format!(
                    "{} triangles could not be checked for the padding (a non-finite UV)",
                    a.unchecked_triangles
                ));
            }
            if a.outside_unit_square > 0 {
                w.push(format!(
                    "{} UV points lie outside [0, 1]²",
                    a.outside_unit_square
                ));
            }
            let over = self
                .charts
                .iter()
                .filter(|c| {
                    c.distortion.l2 > a.max_stretch || c.distortion.linf > a.max_stretch_inf
                })
                .count();
            if over > 0 {
                w.push(format!(
                    "{over} of {} charts stretch more than the bounds (L² {}, L∞ {}): too small to split further, or their seams failed",
                    self.charts.len(),
                    a.max_stretch,
                    a.max_stretch_inf
                ));
            }
        }
        w
    }

    /// "  seams      …" over the components that were cut (`None`: nothing was cut).
    fn seams_line(&self) -> Option<String> {
        let mut seen = std::collections::BTreeMap::new();
        for ch in &self.charts {
            if let Some(c) = &ch.cut {
                seen.entry(ch.component).or_insert(c);
            }
        }
        if seen.is_empty() {
            return None;
        }
        let sum = |f: fn(&CutJson) -> usize| seen.values().map(|c| f(c)).sum::<usize>();
        let length: f64 = seen.values().map(|c| c.cut_length).sum();
        let closed = seen.values().filter(|c| c.closed).count();
        Some(format!(
            "  seams      {} cut open ({} closed, genus {} in all): {}, {}{}, {} (length {length:.4}), {} more\n",
            plural(seen.len(), "component"),
            closed,
            sum(|c| c.genus),
            plural(sum(|c| c.handle_loops), "handle loop"),
            plural(sum(|c| c.seam_paths), "seam path"),
            match sum(|c| c.splits) {
                0 => String::new(),
                n => format!(", {} (no seam gave a valid map)", plural(n, "split")),
            },
            plural(sum(|c| c.cut_edges), "edge"),
            if self.seam_vertices == 1 {
                "1 vertex".to_string()
            } else {
                format!("{} vertices", self.seam_vertices)
            },
        ))
    }

    /// The human summary printed after a run.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let c = &self.cleaning;
        let _ = writeln!(s, "{} -> {}", self.input, self.output);
        let _ = writeln!(
            s,
            "  input      {} vertices, {} faces; cleaned: {} vertices, {} triangles",
            self.input_vertices, self.input_faces, c.vertices, c.triangles
        );
        let loops: usize = self.charts.iter().map(|ch| ch.boundary_loops).sum();
        let _ = writeln!(
            s,
            "  charts     {} ({} in all)",
            self.charts.len(),
            plural(loops, "boundary loop")
        );
        // An atlas's line gives its seams (the seam policy's per-part reports of one component
        // would be summed wrongly by the flatten line).
        match &self.atlas {
            Some(a) => s.push_str(&a.line()),
            None => {
                if let Some(line) = self.seams_line() {
                    s.push_str(&line);
                }
            }
        }
        for (i, ch) in self.charts.iter().enumerate().take(8) {
            let _ = writeln!(
                s,
                "  chart {i:<4} {} v, {} t, {} | λ2 {:.3e}, λ3 {:.3e} (mean diag {:.3e}) | {}, {}, {}, residuals {:.1e} {:.1e}{}",
                ch.vertices,
                ch.triangles,
                plural(ch.boundary_loops, "loop"),
                ch.eigenvalues[0],
                ch.eigenvalues[1],
                ch.mean_diag_b,
                ch.eigen_method,
                plural(ch.eigen_steps, "step"),
                plural(ch.eigen_solves, "solve"),
                ch.residuals[0],
                ch.residuals[1],
                match (ch.eigen_fine_skipped, ch.distortion_raw.flipped) {
                    (false, _) => "",
                    (true, 0) =>
                        " (finest level skipped: the refinement starts from the coarse map)",
                    (true, _) => " (finest level skipped: the coarse map folds)",
                }
            );
        }
        if self.charts.len() > 8 {
            let _ = writeln!(
                s,
                "  …          {} more charts (see --json)",
                self.charts.len() - 8
            );
        }
        let line = DistortionJson::line;
        let label = if self.raw {
            "raw (paper)"
        } else {
            "distortion"
        };
        let _ = writeln!(s, "  {label:<10} {}", line(&self.distortion));
        let _ = writeln!(s, "  overlaps   {}", self.overlaps.line());
        if !self.raw && self.charts.iter().all(|c| c.refine.is_none()) {
            let _ = writeln!(
                s,
                "  refine     not run: the constrained maps are the paper's constrained solve (Eq. 10)"
            );
        } else if !self.raw && self.charts.len() == 1 {
            let chart = &self.charts[0];
            if let Some(r) = &chart.refine {
                // Where the finest eigen level was skipped, the refinement started from the
                // prolonged coarse map.
                let start = if chart.eigen_fine_skipped {
                    "coarse map"
                } else {
                    "paper map "
                };
                let _ = writeln!(s, "  {start} {}", line(&r.before));
                let energy = match (r.energy_start, r.energy_end) {
                    (Some(a), Some(b)) => format!(", energy per area {a:.6e} -> {b:.6e}"),
                    _ => String::new(),
                };
                let overlaps = match (r.overlaps_prevented, &r.coarse) {
                    // A carried map kept as it is: checked, not refined with the scaffold.
                    (true, Some(_)) if r.iterations == 0 => ", checked overlap-free",
                    (true, _) => ", with the scaffold against overlaps",
                    (false, _) => "",
                };
                let coarse = r.coarse.as_ref().map_or(String::new(), |c| {
                    format!(
                        " (copy: {} vertices, {}, L² {:.4}; carried L² {:.4}{})",
                        c.vertices,
                        plural(c.iterations, "iteration"),
                        c.l2,
                        c.carried_l2,
                        if c.boundary_on_copy {
                            ", its boundary on the copy's"
                        } else {
                            ""
                        }
                    )
                });
                let _ = writeln!(
                    s,
                    "  refine     {}{coarse}, {}{energy}{overlaps}",
                    r.path,
                    plural(r.iterations, "iteration"),
                );
            }
            let _ = writeln!(s, "  uncorrected {}", line(&chart.distortion_raw));
        } else if !self.raw {
            let refined = self
                .charts
                .iter()
                .filter(|c| {
                    c.refine.as_ref().is_some_and(|r| {
                        r.path.starts_with("refined")
                            || r.path.starts_with("paper map folded")
                            || r.path.starts_with("constrained map folded")
                    })
                })
                .count();
            let prevented = self
                .charts
                .iter()
                .filter(|c| c.refine.as_ref().is_some_and(|r| r.overlaps_prevented))
                .count();
            let _ = writeln!(
                s,
                "  refine     {refined} of {} refined, {prevented} with the scaffold against overlaps (see --json)",
                plural(self.charts.len(), "chart")
            );
        }
        if let Some(c) = &self.constraints {
            s.push_str(&c.summary());
        }
        let t = &self.timings_ms;
        let _ = writeln!(
            s,
            "  time (ms)  read {:.1} | clean {:.1} | topology {:.1} | flatten {:.1} | assemble {:.1} | symbolic {:.1} | numeric {:.1} | eigen {:.1} | normalize {:.1} | refine {:.1} | metrics {:.1} | write {:.1} | total {:.1}",
            t.read,
            t.clean,
            t.topology,
            t.flatten,
            t.assemble,
            t.symbolic,
            t.numeric,
            t.eigen,
            t.normalize,
            t.refine,
            t.metrics,
            t.write,
            t.total
        );
        s
    }
}

/// One constraint's residual (UV units): |t − c| for points and segment vertices, |a·t − d|
/// with a unit normal for lines, max and RMS over the cleaned vertices it constrains.
#[derive(Debug, Serialize)]
pub struct ResidualJson {
    kind: &'static str,
    index: usize,
    name: Option<String>,
    vertices: usize,
    max: f64,
    rms: f64,
}

/// How one chart was solved.
#[derive(Debug, Serialize)]
pub struct ChartConstraintJson {
    chart: usize,
    method: String,
    mu2: f64,
    free_spread: Option<f64>,
    target_spread: Option<f64>,
    l2: f64,
    free_l2: f64,
    flipped: usize,
    prepare_ms: f64,
}

/// The constraints section of the report.
#[derive(Debug, Serialize)]
pub struct ConstraintsReport {
    mu_factor: f64,
    points: usize,
    lines: usize,
    segments: usize,
    prepare_ms: f64,
    solve_ms: f64,
    charts: Vec<ChartConstraintJson>,
    residuals: Vec<ResidualJson>,
    warnings: Vec<String>,
}

impl ConstraintsReport {
    /// Builds the section from a solve.
    pub fn new(
        c: &Constraints,
        map: &ConstrainedMap,
        mu: f64,
        prepare: Duration,
        solve: Duration,
    ) -> ConstraintsReport {
        ConstraintsReport {
            mu_factor: mu,
            points: c.points.len(),
            lines: c.lines.len(),
            segments: c.segments.len(),
            prepare_ms: ms(prepare),
            solve_ms: ms(solve),
            charts: map
                .charts
                .iter()
                .enumerate()
                .map(|(i, ch)| ChartConstraintJson {
                    chart: i,
                    method: ch.method.to_string(),
                    mu2: ch.mu2,
                    free_spread: ch.free_spread,
                    target_spread: ch.target_spread,
                    l2: ch.distortion.l2,
                    free_l2: ch.free_distortion.l2,
                    flipped: ch.distortion.flipped,
                    prepare_ms: ms(ch.prepare_time),
                })
                .collect(),
            residuals: map
                .residuals
                .iter()
                .map(|r| ResidualJson {
                    kind: r.kind.as_str(),
                    index: r.index,
                    name: r.name.clone(),
                    vertices: r.vertices,
                    max: r.max,
                    rms: r.rms,
                })
                .collect(),
            warnings: map.warnings.iter().map(ToString::to_string).collect(),
        }
    }

    /// Warnings to print (nearly collinear pins, mirrored targets, collapsing triangles).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The summary lines.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "  constraints {} points, {} lines, {} segments; μ² = {:e} × mean diag B; prepare {:.1} ms, solve {:.1} ms",
            self.points, self.lines, self.segments, self.mu_factor, self.prepare_ms, self.solve_ms
        );
        for ch in &self.charts {
            let spread = match (ch.free_spread, ch.target_spread) {
                (Some(f), Some(t)) => format!(" | spread free {f:.3}, targets {t:.3}"),
                _ => String::new(),
            };
            let _ = writeln!(
                s,
                "  chart {:<4} {}{spread} | L² {:.4} (free {:.4}), flipped {}",
                ch.chart, ch.method, ch.l2, ch.free_l2, ch.flipped
            );
        }
        for r in self.residuals.iter().take(20) {
            let name = r.name.as_deref().map_or(String::new(), |n| format!(" {n}"));
            let what = if r.kind == "line" {
                "|a·t − d|"
            } else {
                "|t − c|"
            };
            let _ = writeln!(
                s,
                "  residual   {} #{}{name}: {what} max {:.3e}, rms {:.3e} over {} vertices",
                r.kind, r.index, r.max, r.rms, r.vertices
            );
        }
        if self.residuals.len() > 20 {
            let _ = writeln!(
                s,
                "  …          {} more residuals (see --json)",
                self.residuals.len() - 20
            );
        }
        s
    }
}
