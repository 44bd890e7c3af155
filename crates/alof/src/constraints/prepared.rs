//! The whole-mesh constrained solve: charts prepared once ([`Parameterizer`]), constraints
//! prepared once per structure ([`Prepared`]), solved again for every new set of targets.

use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::Error;
use crate::geom::{signed_area_uv, triangle_area_3d};
use crate::io::RawMesh;
use crate::layout::{pack_and_fit, shelf_pack};
use crate::mesh::{CleanMesh, clean};
use crate::metrics::{Distortion, OverlapReport, distortion};
use crate::pipeline::{
    Charts, Options, Parameterization, SkippedComponent, Timings, UvScale, build_charts,
    map_figures,
};

use super::chart::ChartSystem;
use super::linear::{LinearRows, PreparedLinear, gauge};
use super::point::{PreparedPins, Similarity, fit_affine, spread};
use super::refine::{PinnedRefinement, PinnedStart, Reuse, refine_constrained};
use super::spec::{ConstraintKind, Constraints, UnitLine, describe, validate_values};
use super::{ConstraintError, ConstraintOptions, Warning};
use crate::refine::slim::{SoftRow, StepCache};
use crate::refine::{RefineMode, RefineOptions, RefinePath, RefineReport};

/// One chart of the pipeline ([`crate::pipeline`]), ready for constrained solves.
#[derive(Debug)]
struct Chart {
    system: ChartSystem,
    /// Vertex of the (cut) cleaned mesh of each local vertex.
    vertices: Vec<u32>,
    /// Triangle of the cleaned mesh of each local triangle.
    triangles: Vec<u32>,
    /// Chart number in output order.
    number: usize,
}

/// A mesh cleaned and split into charts by the same pipeline as [`crate::parameterize`]
/// (components, seams for handles, closed components and failing maps), each flattened
/// freely and its B kept: everything that does not depend on the constraints.
/// [`Parameterizer::prepare`] then factors the constrained systems for one set of
/// constrained vertices.
#[derive(Debug)]
pub struct Parameterizer {
    options: Options,
    /// The cleaned mesh cut along the charts' seams (a seam vertex is one vertex per side).
    clean: CleanMesh,
    n_input_vertices: usize,
    charts: Vec<Chart>,
    /// For each vertex of `clean`: (index into `charts`, local vertex); `u32::MAX` for the
    /// chart of a vertex in a skipped closed component.
    local: Vec<(u32, u32)>,
    skipped_closed: Vec<SkippedComponent>,
    timings: Timings,
    seam_vertices: usize,
}

impl Parameterizer {
    /// Cleans `raw`, splits it into charts as [`crate::parameterize`] does (the same cuts) and
    /// builds every chart's `ChartSystem` (its free solution and B). Closed components are
    /// cut open, or fail as in [`crate::parameterize`] with [`crate::cut::CutMode::Off`]
    /// unless `options.skip_closed`.
    pub fn new(raw: &RawMesh, options: &Options) -> Result<Parameterizer, Error> {
        let start = Instant::now();
        let cleaned = clean(raw, &options.clean)?;
        let mut timings = Timings {
            clean: start.elapsed(),
            ..Timings::default()
        };
        let Charts {
            mesh: cleaned,
            charts: pieces,
            skipped_closed,
            timings: chart_timings,
            seam_vertices,
            ..
        } = build_charts(cleaned, options, true)?;
        timings.add(&chart_timings);
        let mut local = vec![(u32::MAX, u32::MAX); cleaned.mesh.n_vertices()];
        let mut charts = Vec::with_capacity(pieces.len());
        for (number, piece) in pieces.into_iter().enumerate() {
            for (l, &v) in piece.vertices.iter().enumerate() {
                local[v as usize] = (number as u32, l as u32);
            }
            let flat = piece.flat;
            let b = flat
                .b
                .ok_or_else(|| Error::Invariant("the pipeline did not keep B".into()))?;
            let system = ChartSystem::new(piece.mesh, flat.uv, b, flat.report)?;
            charts.push(Chart {
                system,
                vertices: piece.vertices,
                triangles: piece.triangles,
                number,
            });
        }
        Ok(Parameterizer {
            options: options.clone(),
            n_input_vertices: raw.positions.len(),
            clean: cleaned,
            charts,
            local,
            skipped_closed,
            timings,
            seam_vertices,
        })
    }

    /// The cleaned mesh the UVs belong to.
    pub fn clean_mesh(&self) -> &CleanMesh {
        &self.clean
    }

    /// The number of charts (in output order; skipped closed components are not charts).
    pub fn n_charts(&self) -> usize {
        self.charts.len()
    }

    /// The parameterized charts' systems, in output order.
    #[cfg(feature = "stages")]
    pub fn charts(&self) -> impl Iterator<Item = &ChartSystem> {
        self.charts.iter().map(|c| &c.system)
    }

    /// Time spent cleaning and in the free solves.
    pub fn timings(&self) -> &Timings {
        &self.timings
    }

    /// The cleaned vertices an input vertex became (several for a split pinched vertex).
    fn copies(&self, vertex: u64) -> std::ops::Range<usize> {
        let origin = &self.clean.vertex_origin;
        let lo = origin.partition_point(|&o| u64::from(o) < vertex);
        let hi = origin.partition_point(|&o| u64::from(o) <= vertex);
        lo..hi
    }

    /// Checks that `vertex` can carry a constraint; returns its cleaned copies.
    fn resolve(&self, who: &str, vertex: u64) -> Result<std::ops::Range<usize>, ConstraintError> {
        let bad = |reason: String| {
            Err(ConstraintError::BadVertex {
                constraint: who.to_string(),
                vertex,
                reason,
            })
        };
        if vertex >= self.n_input_vertices as u64 {
            return bad(format!(
                "vertex {vertex} does not exist: the input has {} vertices (0 to {})",
                self.n_input_vertices,
                self.n_input_vertices.saturating_sub(1)
            ));
        }
        let copies = self.copies(vertex);
        if copies.is_empty() {
            return bad(format!(
                "vertex {vertex} is used by no triangle that cleaning kept, so it has no UV"
            ));
        }
        for v in copies.clone() {
            if self.local[v].0 == u32::MAX {
                return bad(format!(
                    "vertex {vertex} lies on a closed component that was skipped"
                ));
            }
        }
        Ok(copies)
    }

    /// Validates `constraints` against the mesh and prepares every chart's solve (see the
    /// module docs of [`super`] for the rules per chart). Costs one numeric factorization and
    /// one multi-right-hand-side solve per constrained chart with 3+ pins or with lines.
    pub fn prepare(
        &self,
        constraints: &Constraints,
        options: &ConstraintOptions,
    ) -> Result<Prepared<'_>, ConstraintError> {
        validate_values(constraints)?;
        options.validate()?;
        let n_charts = self.charts.len();
        let mut pin_rows: Vec<Vec<PinRow>> = vec![Vec::new(); n_charts];
        let mut line_rows: Vec<Vec<(usize, Vec<u32>)>> = vec![Vec::new(); n_charts];
        for (k, p) in constraints.points.iter().enumerate() {
            let who = format!(
                "{} (vertex {})",
                describe(ConstraintKind::Point, k, p.name.as_deref()),
                p.vertex
            );
            for v in self.resolve(&who, p.vertex)? {
                let (c, l) = self.local[v];
                pin_rows[c as usize].push(PinRow {
                    local: l,
                    weight: p.weight,
                    source: PinSource::Point(k),
                    vertex: p.vertex,
                });
            }
        }
        for (k, s) in constraints.segments.iter().enumerate() {
            let name = describe(ConstraintKind::Segment, k, s.name.as_deref());
            let mut copies = Vec::with_capacity(s.vertices.len());
            for (j, &v) in s.vertices.iter().enumerate() {
                copies.push(self.resolve(&format!("{name}, entry {j}"), v)?);
            }
            // 3D arc length along the chain.
            let pos = |r: &std::ops::Range<usize>| self.clean.mesh.positions[r.start];
            let mut arc = vec![0.0; copies.len()];
            for j in 1..copies.len() {
                let (a, b) = (pos(&copies[j - 1]), pos(&copies[j]));
                let d =
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                arc[j] = arc[j - 1] + d;
            }
            let total = arc[arc.len() - 1];
            if !(total > 0.0 && total.is_finite()) {
                return Err(ConstraintError::Degenerate {
                    constraint: name,
                    reason: "the chain has zero length in 3D (all its vertices coincide)".into(),
                });
            }
            for (j, range) in copies.into_iter().enumerate() {
                for v in range {
                    let (c, l) = self.local[v];
                    pin_rows[c as usize].push(PinRow {
                        local: l,
                        weight: s.weight,
                        source: PinSource::Segment(k, arc[j] / total),
                        vertex: s.vertices[j],
                    });
                }
            }
        }
        for (k, line) in constraints.lines.iter().enumerate() {
            let name = describe(ConstraintKind::Line, k, line.name.as_deref());
            let mut per_chart: Vec<Vec<u32>> = vec![Vec::new(); n_charts];
            for (j, &v) in line.vertices.iter().enumerate() {
                for c in self.resolve(&format!("{name}, entry {j}"), v)? {
                    let (ch, l) = self.local[c];
                    per_chart[ch as usize].push(l);
                }
            }
            for (ch, locals) in per_chart.into_iter().enumerate() {
                if !locals.is_empty() {
                    line_rows[ch].push((k, locals));
                }
            }
        }

        let mut plans = Vec::with_capacity(n_charts);
        let mut warnings = Vec::new();
        for (ci, chart) in self.charts.iter().enumerate() {
            let system = &chart.system;
            let start = Instant::now();
            let rows = std::mem::take(&mut pin_rows[ci]);
            let lines = std::mem::take(&mut line_rows[ci]);
            let mu2 = options.mu * system.mean_diag();
            let mut plan = ChartPlan {
                solver: Solver::Free,
                method: Method::Free,
                mu2,
                free_spread: None,
                target_spread: None,
                prepare_time: Duration::ZERO,
                refine_cache: StepCache::default(),
                last: Mutex::new(None),
            };
            if !lines.is_empty() {
                collapsing_triangles(chart.number, system, &lines, constraints, &mut warnings);
                let (lin_rows, sources) =
                    coupled_rows(system.n_vertices(), &rows, &lines, constraints);
                let params = parameters(&sources, constraints);
                let g = gauge(&lin_rows, &params, system.free_uv());
                plan.free_spread = Some(g.free_spread);
                plan.target_spread = Some(g.target_spread);
                check_spread(
                    chart.number,
                    g.free_spread,
                    g.target_spread,
                    options,
                    true,
                    &mut warnings,
                )?;
                if g.mirrored {
                    warnings.push(mirrored_warning(chart.number));
                }
                let prepared = PreparedLinear::new(system.b(), &lin_rows, mu2)?;
                plan.method = Method::Coupled {
                    rows: lin_rows.n_rows(),
                    params: lin_rows.n_params(),
                };
                plan.solver = Solver::Coupled {
                    sources,
                    prepared: Box::new(prepared),
                };
            } else if !rows.is_empty() {
                let mut distinct: Vec<u64> = rows.iter().map(|r| r.vertex).collect();
                distinct.sort_unstable();
                distinct.dedup();
                let free: Vec<[f64; 2]> = rows
                    .iter()
                    .map(|r| system.free_uv()[r.local as usize])
                    .collect();
                let targets: Vec<[f64; 2]> = rows.iter().map(|r| r.target(constraints)).collect();
                let weights: Vec<f64> = rows.iter().map(|r| r.weight).collect();
                match distinct.len() {
                    1 => {
                        plan.method = Method::Translation;
                        plan.solver = Solver::Translation { rows };
                    }
                    2 => {
                        let Some(sim) = Similarity::fit(&free, &targets, &weights) else {
                            return Err(ConstraintError::IllPosed {
                                chart: chart.number,
                                reason: format!(
                                    "the 2 pinned vertices ({} and {}) lie at the same place \
                                     in the free layout, so no similarity is determined: pin \
                                     vertices further apart",
                                    distinct[0], distinct[1]
                                ),
                            });
                        };
                        if sim.scale() <= 0.0 || sim.scale().is_nan() {
                            return Err(ConstraintError::IllPosed {
                                chart: chart.number,
                                reason: format!(
                                    "the 2 pins (vertices {} and {}) have the same target: the \
                                     chart would collapse to a point",
                                    distinct[0], distinct[1]
                                ),
                            });
                        }
                        plan.method = Method::Similarity;
                        plan.solver = Solver::Similarity { rows };
                    }
                    _ => {
                        let fs = spread(&free, &weights);
                        let ts = spread(&targets, &weights);
                        plan.free_spread = Some(fs);
                        plan.target_spread = Some(ts);
                        check_spread(chart.number, fs, ts, options, false, &mut warnings)?;
                        if fit_affine(&free, &targets, &weights)
                            .is_some_and(|(l, _)| l[0][0] * l[1][1] - l[0][1] * l[1][0] < 0.0)
                        {
                            warnings.push(mirrored_warning(chart.number));
                        }
                        let locals: Vec<u32> = rows.iter().map(|r| r.local).collect();
                        let prepared = PreparedPins::new(
                            system.b(),
                            system.symbolic()?,
                            &locals,
                            &weights,
                            mu2,
                        )?;
                        plan.method = Method::Pins {
                            vertices: rows.len(),
                        };
                        plan.solver = Solver::Pins { rows, prepared };
                    }
                }
            }
            plan.prepare_time = start.elapsed();
            plans.push(plan);
        }
        Ok(Prepared {
            owner: self,
            constraints: constraints.clone(),
            options: options.clone(),
            plans,
            warnings,
        })
    }

    /// The result of a solve as a [`Parameterization`] (the cleaned mesh cloned, each chart's
    /// report carrying the distortion of its constrained map), for reports written against
    /// that type.
    pub fn to_parameterization(&self, map: &ConstrainedMap) -> Parameterization {
        let charts = self
            .charts
            .iter()
            .zip(&map.charts)
            .map(|(chart, outcome)| {
                let mut report = chart.system.report().clone();
                report.distortion = outcome.distortion.clone();
                report.overlaps = outcome.overlaps.clone();
                // The constrained solves (3+ pins, lines) are the paper's (Eq. 10): the free
                // map's refinement did not run on their output; a pinned one has its own.
                if matches!(outcome.method, Method::Pins { .. } | Method::Coupled { .. }) {
                    report.refine = outcome.refined.as_ref().map(|r| {
                        let before = report.refine.as_ref().map(|f| f.before.clone());
                        let mut rr = RefineReport::empty(
                            before.unwrap_or_else(|| outcome.distortion.clone()),
                        );
                        match r {
                            Ok(p) => {
                                rr.path = match p.start {
                                    PinnedStart::Constrained => RefinePath::RefinedFromPaper,
                                    PinnedStart::Previous => RefinePath::RefinedFromLast,
                                    PinnedStart::FreeMoved => RefinePath::RefinedFromFreeMap,
                                };
                                rr.iterations = p.iterations;
                                rr.overlaps_prevented = p.overlaps_prevented;
                            }
                            Err(e) => {
                                rr.path = RefinePath::Failed;
                                rr.failure = Some(e.clone());
                            }
                        }
                        rr
                    });
                }
                report
            })
            .collect();
        Parameterization {
            mesh: self.clean.clone(),
            uv: map.uv.clone(),
            triangle_has_uv: map.triangle_has_uv.clone(),
            charts,
            skipped_closed: self.skipped_closed.clone(),
            timings: self.timings,
            distortion: map.distortion.clone(),
            overlaps: map.overlaps.clone(),
            seam_vertices: self.seam_vertices,
        }
    }
}

/// Warns about triangles with all three vertices on one line constraint: they are forced to
/// zero area (a line should hold a chain of vertices, e.g. an edge path, not a region).
fn collapsing_triangles(
    chart: usize,
    system: &ChartSystem,
    lines: &[(usize, Vec<u32>)],
    constraints: &Constraints,
    warnings: &mut Vec<Warning>,
) {
    let mut on_line = vec![false; system.n_vertices()];
    for (k, locals) in lines {
        for &l in locals {
            on_line[l as usize] = true;
        }
        let collapsed = system
            .mesh()
            .triangles
            .iter()
            .filter(|t| t.iter().all(|&v| on_line[v as usize]))
            .count();
        if collapsed > 0 {
            let name = describe(
                ConstraintKind::Line,
                *k,
                constraints.lines[*k].name.as_deref(),
            );
            warnings.push(Warning::CollapsedTriangles {
                chart,
                constraint: name,
                triangles: collapsed,
            });
        }
        for &l in locals {
            on_line[l as usize] = false;
        }
    }
}

fn mirrored_warning(chart: usize) -> Warning {
    Warning::Mirrored { chart }
}

/// Refuses (or warns about) nearly collinear constrained vertices; see the module docs of
/// [`super`] for the thresholds (the measurements behind them: docs/constraints.md, "Rules per
/// chart").
fn check_spread(
    chart: usize,
    free: f64,
    target: f64,
    options: &ConstraintOptions,
    coupled: bool,
    warnings: &mut Vec<Warning>,
) -> Result<(), ConstraintError> {
    let what = if coupled {
        "the constraints' affine conditioning"
    } else {
        "the pins' spread"
    };
    if free < options.refuse_spread {
        let advice = if coupled {
            "a line fixes positions across it only, so together the constraints must fix an \
             affine map of the free layout: add pins (3 not on one line, or 2 and lines in two \
             directions)"
        } else {
            "add a pin away from the line they form, or use 2 pins (the free map moved by a \
             similarity)"
        };
        return Err(ConstraintError::IllPosed {
            chart,
            reason: format!(
                "the constrained vertices are (nearly) collinear in the free layout: {what} \
                 σ_min/σ_max = {free:.2e} < {:.2e}, and the map would collapse onto a line; \
                 {advice}",
                options.refuse_spread
            ),
        });
    }
    if target < options.refuse_spread {
        return Err(ConstraintError::IllPosed {
            chart,
            reason: format!(
                "the targets are (nearly) collinear: their spread σ_min/σ_max = {target:.2e} < \
                 {:.2e}, and the map would collapse onto a line; move a target off the line \
                 (or use 2 pins)",
                options.refuse_spread
            ),
        });
    }
    if free < options.warn_spread || target < options.warn_spread {
        warnings.push(Warning::NearlyCollinear {
            chart,
            free_spread: free,
            target_spread: target,
            threshold: options.warn_spread,
        });
    }
    Ok(())
}

/// A constrained vertex of the decoupled path.
#[derive(Clone, Debug)]
struct PinRow {
    local: u32,
    weight: f64,
    source: PinSource,
    /// Input vertex.
    vertex: u64,
}

#[derive(Clone, Copy, Debug)]
enum PinSource {
    Point(usize),
    /// Segment index and arc-length parameter s ∈ [0, 1].
    Segment(usize, f64),
}

impl PinRow {
    fn target(&self, c: &Constraints) -> [f64; 2] {
        match self.source {
            PinSource::Point(k) => c.points[k].uv,
            PinSource::Segment(k, s) => {
                let g = &c.segments[k];
                [
                    g.from[0] + s * (g.to[0] - g.from[0]),
                    g.from[1] + s * (g.to[1] - g.from[1]),
                ]
            }
        }
    }
}

/// Where a parameter of the coupled path comes from.
#[derive(Clone, Copy, Debug)]
enum ParamSource {
    /// Coordinate `.1` of point `.0`'s target.
    Point(usize, usize),
    /// Segment `.0`: P_u, P_v, Q_u, Q_v for `.1` = 0..4.
    Segment(usize, usize),
    /// Unit offset d/|a| of line `.0`.
    Line(usize),
}

fn parameters(sources: &[ParamSource], c: &Constraints) -> Vec<f64> {
    sources
        .iter()
        .map(|s| match *s {
            ParamSource::Point(k, i) => c.points[k].uv[i],
            ParamSource::Segment(k, i) => {
                let g = &c.segments[k];
                [g.from[0], g.from[1], g.to[0], g.to[1]][i]
            }
            ParamSource::Line(k) => c.lines[k].unit().map_or(f64::NAN, |l| l.offset),
        })
        .collect()
}

/// The refinement's soft rows of a coupled chart's constraint rows at parameters `params`:
/// each row C x = d on one vertex (a pin coordinate, a segment vertex coordinate or a point on
/// a line). `None` if a row couples two vertices (none does today).
fn coupled_soft_rows(rows: &LinearRows, params: &[f64]) -> Option<Vec<SoftRow>> {
    let n = rows.n_vertices();
    let d = rows.rhs(params);
    (0..rows.n_rows())
        .map(|r| {
            let mut vertex = None;
            let mut a = [0.0; 2];
            for (col, coef) in rows.row(r) {
                let v = (col % n) as u32;
                if vertex.is_some_and(|w| w != v) {
                    return None;
                }
                vertex = Some(v);
                a[col / n] += coef;
            }
            Some(SoftRow {
                vertex: vertex?,
                a,
                d: d[r],
                w: rows.weight(r),
            })
        })
        .collect()
}

/// The coupled rows of one chart: its pins (points and segment vertices) and its lines.
fn coupled_rows(
    n: usize,
    pins: &[PinRow],
    lines: &[(usize, Vec<u32>)],
    c: &Constraints,
) -> (LinearRows, Vec<ParamSource>) {
    let mut rows = LinearRows::new(n);
    let mut sources = Vec::new();
    let mut point_param: std::collections::HashMap<usize, usize> = Default::default();
    let mut segment_param: std::collections::HashMap<usize, usize> = Default::default();
    for pin in pins {
        match pin.source {
            PinSource::Point(k) => {
                let q = *point_param.entry(k).or_insert_with(|| {
                    let q = rows.add_params(2);
                    sources.extend([ParamSource::Point(k, 0), ParamSource::Point(k, 1)]);
                    q
                });
                let v = pin.local as usize;
                rows.push_row(&[(v, 1.0)], pin.weight, &[(q, 1.0)]);
                rows.push_row(&[(n + v, 1.0)], pin.weight, &[(q + 1, 1.0)]);
            }
            PinSource::Segment(k, s) => {
                let q = *segment_param.entry(k).or_insert_with(|| {
                    let q = rows.add_params(4);
                    sources.extend((0..4).map(|i| ParamSource::Segment(k, i)));
                    q
                });
                rows.push_segment_point(pin.local as usize, s, pin.weight, q);
            }
        }
    }
    for (k, locals) in lines {
        let normal = c.lines[*k].unit().expect("validated").normal;
        let locals: Vec<usize> = locals.iter().map(|&l| l as usize).collect();
        rows.push_line(&locals, normal, c.lines[*k].weight);
        sources.push(ParamSource::Line(*k));
    }
    (rows, sources)
}

/// How a chart is solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// No constraint: the free (eigen) solution, placed beside the constrained charts.
    Free,
    /// One pinned vertex: the free solution translated onto it.
    Translation,
    /// Two pinned vertices: the free solution moved by the similarity (rotation, uniform
    /// scale, translation) that puts both where asked.
    Similarity,
    /// 3+ pinned vertices: the decoupled N×N system (Eq. 10) with basis solutions.
    Pins {
        /// Constrained (cleaned) vertices.
        vertices: usize,
    },
    /// Lines (with or without pins): the coupled 2N system with basis solutions.
    Coupled {
        /// Constraint rows.
        rows: usize,
        /// Parameters (targets, offsets, end points).
        params: usize,
    },
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Method::Free => f.write_str("free (no constraint)"),
            Method::Translation => f.write_str("free map translated (1 pin)"),
            Method::Similarity => f.write_str("free map moved by a similarity (2 pins)"),
            Method::Pins { vertices } => {
                write!(f, "point constraints, N×N system ({vertices} rows)")
            }
            Method::Coupled { rows, params } => write!(
                f,
                "linear constraints, 2N system ({rows} rows, {params} parameters)"
            ),
        }
    }
}

#[derive(Debug)]
enum Solver {
    Free,
    Translation {
        rows: Vec<PinRow>,
    },
    Similarity {
        rows: Vec<PinRow>,
    },
    Pins {
        rows: Vec<PinRow>,
        prepared: PreparedPins,
    },
    Coupled {
        sources: Vec<ParamSource>,
        prepared: Box<PreparedLinear>,
    },
}

#[derive(Debug)]
struct ChartPlan {
    solver: Solver,
    method: Method,
    mu2: f64,
    free_spread: Option<f64>,
    target_spread: Option<f64>,
    prepare_time: Duration,
    /// The refinement's global-step system, kept from one solve to the next.
    refine_cache: StepCache,
    /// The last refined solve of this chart ([`Prepared::solve_following`]).
    last: Mutex<Option<LastSolve>>,
}

/// A pinned chart's last refined solve: the paper's constrained map and its refinement (chart
/// vertices, UV units).
#[derive(Debug)]
struct LastSolve {
    constrained: Vec<[f64; 2]>,
    refined: Vec<[f64; 2]>,
    /// What the refinement of these targets did, over all the calls that continued it.
    outcome: PinnedRefinement,
}

/// Constraints prepared on a [`Parameterizer`]: every constrained chart factored and its basis
/// solved. [`Prepared::solve`] and [`Prepared::update_uv`] then cost O(sN) per chart for new
/// targets with the same structure.
#[derive(Debug)]
pub struct Prepared<'a> {
    owner: &'a Parameterizer,
    constraints: Constraints,
    options: ConstraintOptions,
    plans: Vec<ChartPlan>,
    warnings: Vec<Warning>,
}

/// Residual of one constraint in UV units: |t − c| for points and segment vertices,
/// |a·t − d| (unit a) for lines, over all the cleaned vertices it constrains.
#[derive(Clone, Debug, PartialEq)]
pub struct Residual {
    /// What kind of constraint.
    pub kind: ConstraintKind,
    /// Its position in its list of [`Constraints`].
    pub index: usize,
    /// Its name, if any.
    pub name: Option<String>,
    /// Cleaned vertices measured.
    pub vertices: usize,
    /// Largest residual.
    pub max: f64,
    /// Root mean square residual.
    pub rms: f64,
}

/// What happened to one chart.
#[derive(Clone, Debug, PartialEq)]
pub struct ChartOutcome {
    /// How it was solved.
    pub method: Method,
    /// The refinement of a pinned chart's map (3+ pins; `None`: not refined, e.g. the free
    /// map moved by a similarity, which is refined already, or lines): what it did, or why it
    /// failed (the paper's constrained map is kept then).
    pub refined: Option<Result<PinnedRefinement, String>>,
    /// The absolute μ² used (area units; μ-factor × mean diag B).
    pub mu2: f64,
    /// Spread of the constrained vertices in the free layout (3+ pins, or the affine
    /// conditioning with lines).
    pub free_spread: Option<f64>,
    /// Spread of the targets (3+ pins, or of the asked-for affine images with lines).
    pub target_spread: Option<f64>,
    /// Distortion of the output map of this chart.
    pub distortion: Distortion,
    /// Overlap check of the output map of this chart ([`crate::metrics::overlaps`]).
    pub overlaps: OverlapReport,
    /// Distortion of the chart's free map, for comparison.
    pub free_distortion: Distortion,
    /// Time of [`Parameterizer::prepare`] for this chart (factor + basis).
    pub prepare_time: Duration,
}

/// The output of a constrained solve.
#[derive(Clone, Debug)]
pub struct ConstrainedMap {
    /// One UV per cleaned vertex, in the user's UV units; NaN for skipped closed components.
    pub uv: Vec<[f64; 2]>,
    /// Per cleaned triangle: whether it has UVs.
    pub triangle_has_uv: Vec<bool>,
    /// One residual per constraint: points first, then lines, then segments.
    pub residuals: Vec<Residual>,
    /// One outcome per parameterized chart, in output order.
    pub charts: Vec<ChartOutcome>,
    /// Distortion of the whole output map.
    pub distortion: Distortion,
    /// Overlap check of the whole output map (within and between charts).
    pub overlaps: OverlapReport,
    /// Warnings (nearly collinear pins, mirrored targets).
    pub warnings: Vec<Warning>,
}

impl ConstrainedMap {
    /// Whether the deadline of [`Prepared::solve_following_until`] cut some chart's refinement
    /// short ([`PinnedRefinement::cut_short`]): a further call with the same targets continues
    /// it.
    pub fn refinement_cut_short(&self) -> bool {
        self.charts
            .iter()
            .any(|c| matches!(&c.refined, Some(Ok(r)) if r.cut_short))
    }
}

impl Prepared<'_> {
    /// The constraints this was prepared with.
    pub fn constraints(&self) -> &Constraints {
        &self.constraints
    }

    /// Warnings found while preparing.
    pub fn warnings(&self) -> &[Warning] {
        &self.warnings
    }

    /// Checks new targets for the prepared structure as [`Parameterizer::prepare`] checks the
    /// targets it is given, without factoring: the structure is the same
    /// ([`Constraints::same_structure`]), the values are valid (`validate_values`), 2 pins
    /// of a chart have distinct targets, the targets of 3+ pins (or, with lines, the images
    /// the rows ask for) are not nearly collinear (refused below the refuse spread). Returns
    /// the warnings these targets give (nearly collinear, mirrored). O(s) per chart, plus the
    /// gauge of the rows on the 2N path.
    ///
    /// [`Prepared::update_uv`] does not check the targets (it is the inner loop of a drag);
    /// an interactive caller that takes targets from a user calls this first, so that a drag
    /// cannot reach a map that preparing would have refused (e.g. all pins dragged onto one
    /// point, collapsing the chart).
    pub fn check_targets(
        &self,
        constraints: &Constraints,
    ) -> Result<Vec<Warning>, ConstraintError> {
        self.constraints.same_structure(constraints)?;
        validate_values(constraints)?;
        let mut warnings = Vec::new();
        for (chart, plan) in self.owner.charts.iter().zip(&self.plans) {
            let free = chart.system.free_uv();
            match &plan.solver {
                Solver::Free | Solver::Translation { .. } => {}
                Solver::Similarity { rows } => {
                    let f: Vec<[f64; 2]> = rows.iter().map(|r| free[r.local as usize]).collect();
                    let t: Vec<[f64; 2]> = rows.iter().map(|r| r.target(constraints)).collect();
                    let w: Vec<f64> = rows.iter().map(|r| r.weight).collect();
                    let ok = Similarity::fit(&f, &t, &w).is_some_and(|s| s.scale() > 0.0);
                    if !ok {
                        let mut distinct: Vec<u64> = rows.iter().map(|r| r.vertex).collect();
                        distinct.dedup();
                        return Err(ConstraintError::IllPosed {
                            chart: chart.number,
                            reason: format!(
                                "the 2 pins (vertices {} and {}) have the same target: the \
                                 chart would collapse to a point",
                                distinct[0],
                                distinct.get(1).copied().unwrap_or(distinct[0])
                            ),
                        });
                    }
                }
                Solver::Pins { rows, .. } => {
                    let f: Vec<[f64; 2]> = rows.iter().map(|r| free[r.local as usize]).collect();
                    let t: Vec<[f64; 2]> = rows.iter().map(|r| r.target(constraints)).collect();
                    let w: Vec<f64> = rows.iter().map(|r| r.weight).collect();
                    let fs = plan.free_spread.unwrap_or_else(|| spread(&f, &w));
                    check_spread(
                        chart.number,
                        fs,
                        spread(&t, &w),
                        &self.options,
                        false,
                        &mut warnings,
                    )?;
                    if fit_affine(&f, &t, &w)
                        .is_some_and(|(l, _)| l[0][0] * l[1][1] - l[0][1] * l[1][0] < 0.0)
                    {
                        warnings.push(mirrored_warning(chart.number));
                    }
                }
                Solver::Coupled { sources, prepared } => {
                    let g = gauge(prepared.rows(), &parameters(sources, constraints), free);
                    check_spread(
                        chart.number,
                        g.free_spread,
                        g.target_spread,
                        &self.options,
                        true,
                        &mut warnings,
                    )?;
                    if g.mirrored {
                        warnings.push(mirrored_warning(chart.number));
                    }
                }
            }
        }
        Ok(warnings)
    }

    /// Solves for `constraints` (the prepared structure, any targets, offsets and segment end
    /// points) into `uv` (one entry per cleaned vertex): no factorization, O(sN) per
    /// constrained chart plus O(N) to place the free charts. This is the interactive update.
    pub fn update_uv(
        &self,
        constraints: &Constraints,
        uv: &mut [[f64; 2]],
    ) -> Result<(), ConstraintError> {
        self.constraints.same_structure(constraints)?;
        validate_values(constraints)?;
        let owner = self.owner;
        assert_eq!(
            uv.len(),
            owner.clean.mesh.n_vertices(),
            "one UV per cleaned vertex"
        );
        let mut local_uv = Vec::new();
        let mut any_constrained = false;
        for (p, &(chart, _)) in uv.iter_mut().zip(&owner.local) {
            if chart == u32::MAX {
                *p = [f64::NAN; 2];
            }
        }
        for (chart, plan) in owner.charts.iter().zip(&self.plans) {
            let system = &chart.system;
            local_uv.resize(system.n_vertices(), [0.0; 2]);
            let free = system.free_uv();
            let transformed = |rows: &[PinRow], sim: Option<Similarity>, out: &mut [[f64; 2]]| {
                let sim = sim.unwrap_or_else(|| {
                    let f: Vec<[f64; 2]> = rows.iter().map(|r| free[r.local as usize]).collect();
                    let t: Vec<[f64; 2]> = rows.iter().map(|r| r.target(constraints)).collect();
                    let w: Vec<f64> = rows.iter().map(|r| r.weight).collect();
                    Similarity::fit_translation(&f, &t, &w)
                });
                for (o, f) in out.iter_mut().zip(free) {
                    *o = sim.apply(*f);
                }
            };
            match &plan.solver {
                Solver::Free => continue,
                Solver::Translation { rows } => transformed(rows, None, &mut local_uv),
                Solver::Similarity { rows } => {
                    let f: Vec<[f64; 2]> = rows.iter().map(|r| free[r.local as usize]).collect();
                    let t: Vec<[f64; 2]> = rows.iter().map(|r| r.target(constraints)).collect();
                    let w: Vec<f64> = rows.iter().map(|r| r.weight).collect();
                    let sim = Similarity::fit(&f, &t, &w).expect("checked when prepared");
                    transformed(rows, Some(sim), &mut local_uv);
                }
                Solver::Pins { rows, prepared } => {
                    let t: Vec<[f64; 2]> = rows.iter().map(|r| r.target(constraints)).collect();
                    prepared.update(&t, &mut local_uv);
                }
                Solver::Coupled { sources, prepared } => {
                    prepared.update(&parameters(sources, constraints), &mut local_uv);
                }
            }
            any_constrained = true;
            for (&v, p) in chart.vertices.iter().zip(&local_uv) {
                uv[v as usize] = *p;
            }
        }
        self.place_free_charts(uv, any_constrained);
        Ok(())
    }

    /// Places the unconstrained charts: with constrained charts present, each free chart is
    /// scaled by s = sqrt(UV area / surface area) of the constrained charts (same texel
    /// density), the free charts are shelf-packed among themselves and the pack is put to the
    /// right of the constrained charts' bounding box, bottoms aligned, `chart_gap` apart.
    /// Without any constrained chart, the charts are laid out as [`crate::parameterize`]
    /// does (shelf packing, then [0, 1]² unless surface units were asked for).
    fn place_free_charts(&self, uv: &mut [[f64; 2]], any_constrained: bool) {
        let owner = self.owner;
        let free_charts: Vec<(&Chart, &ChartSystem)> = owner
            .charts
            .iter()
            .zip(&self.plans)
            .filter(|(_, plan)| matches!(plan.solver, Solver::Free))
            .map(|(c, _)| (c, &c.system))
            .collect();
        if free_charts.is_empty() {
            return;
        }
        let total_area: f64 = owner
            .charts
            .iter()
            .map(|c| c.system.report().surface_area)
            .sum();
        let mut packs: Vec<Vec<[f64; 2]>> = free_charts
            .iter()
            .map(|(_, s)| s.free_uv().to_vec())
            .collect();
        if !any_constrained {
            pack_and_fit(
                &mut packs,
                owner.options.chart_gap * total_area.sqrt(),
                owner.options.uv_scale == UvScale::UnitSquare,
            );
            for ((chart, _), pack) in free_charts.iter().zip(&packs) {
                for (&v, p) in chart.vertices.iter().zip(pack) {
                    uv[v as usize] = *p;
                }
            }
            return;
        }
        // Scale and bounding box of the constrained charts.
        let (mut a_uv, mut a_3d) = (0.0, 0.0);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (chart, plan) in owner.charts.iter().zip(&self.plans) {
            let system = &chart.system;
            if matches!(plan.solver, Solver::Free) {
                continue;
            }
            for tri in &system.mesh().triangles {
                let q = tri.map(|l| uv[chart.vertices[l as usize] as usize]);
                a_uv += signed_area_uv(q).abs();
                a_3d += triangle_area_3d(tri.map(|l| system.mesh().positions[l as usize]));
            }
            for &v in &chart.vertices {
                let p = uv[v as usize];
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        let s = if a_uv > 0.0 && a_3d > 0.0 && (a_uv / a_3d).is_finite() {
            (a_uv / a_3d).sqrt()
        } else {
            1.0
        };
        for pack in packs.iter_mut() {
            pack.iter_mut().for_each(|p| *p = [p[0] * s, p[1] * s]);
        }
        let gap = owner.options.chart_gap * total_area.sqrt() * s;
        shelf_pack(&mut packs, gap);
        let pack_lo = packs
            .iter()
            .flatten()
            .fold([f64::INFINITY; 2], |m, p| [m[0].min(p[0]), m[1].min(p[1])]);
        let (dx, dy) = if lo[0].is_finite() {
            (hi[0] + gap - pack_lo[0], lo[1] - pack_lo[1])
        } else {
            (0.0, 0.0)
        };
        for ((chart, _), pack) in free_charts.iter().zip(&packs) {
            for (&v, p) in chart.vertices.iter().zip(pack) {
                uv[v as usize] = [p[0] + dx, p[1] + dy];
            }
        }
    }

    /// [`Prepared::update_uv`] plus the refinement of every constrained chart, the residual of
    /// every constraint and the distortion of every chart and of the whole map. Each chart's
    /// refinement starts afresh (from the paper's constrained map, or the free map moved onto
    /// the pins), so the map depends on `constraints` only.
    pub fn solve(&self, constraints: &Constraints) -> Result<ConstrainedMap, ConstraintError> {
        self.solve_with(constraints, false, None)
    }

    /// [`Prepared::solve`] for targets that changed a little since the last solve (a drag in
    /// the editor): each chart's refinement starts from the last solve's refined map moved by
    /// the change of the paper's constrained map, x₀ = R_last + (C_new − C_last), where that
    /// is fold-free (and overlap-free where overlaps are prevented), and its first steps reuse
    /// the last solve's factor ([`PinnedStart::Previous`]). The result is the same minimum up
    /// to the refinement's tolerance, at a fraction of the cost; it depends on the order of
    /// the solves, so maps meant to be reproduced come from [`Prepared::solve`]. Without a last
    /// solve, or where x₀ is not valid, as [`Prepared::solve`].
    ///
    /// Where the last call was cut short by its deadline ([`Prepared::solve_following_until`])
    /// and the targets did not move, it continues that refinement from its map (the iteration
    /// limit counts over both); where that refinement had finished, its map is returned as it
    /// is.
    pub fn solve_following(
        &self,
        constraints: &Constraints,
    ) -> Result<ConstrainedMap, ConstraintError> {
        self.solve_with(constraints, true, None)
    }

    /// [`Prepared::solve_following`] that returns before the first refinement iteration that
    /// would end past `deadline` (at least one iteration per pinned chart): a fold-free, overlap-free map
    /// that holds the pins, not yet converged where [`ConstrainedMap::refinement_cut_short`]
    /// says so. Calling it again with the same targets continues the refinement from there,
    /// so an interactive caller shows a refined map within its budget and the converged one
    /// a few calls later (the editor after a drag: docs/editor.md, "Latency").
    pub fn solve_following_until(
        &self,
        constraints: &Constraints,
        deadline: Instant,
    ) -> Result<ConstrainedMap, ConstraintError> {
        self.solve_with(constraints, true, Some(deadline))
    }

    fn solve_with(
        &self,
        constraints: &Constraints,
        following: bool,
        deadline: Option<Instant>,
    ) -> Result<ConstrainedMap, ConstraintError> {
        let owner = self.owner;
        let mesh = &owner.clean.mesh;
        let mut uv = vec![[f64::NAN; 2]; mesh.n_vertices()];
        self.update_uv(constraints, &mut uv)?;
        let refine = &owner.options.refine;
        let refine_on = !owner.options.raw && refine.mode != RefineMode::Off;
        let mut triangle_has_uv = vec![false; mesh.n_triangles()];
        let mut charts = Vec::new();
        for (chart, plan) in owner.charts.iter().zip(&self.plans) {
            let system = &chart.system;
            for &t in &chart.triangles {
                triangle_has_uv[t as usize] = true;
            }
            let mut local: Vec<[f64; 2]> = chart.vertices.iter().map(|&v| uv[v as usize]).collect();
            let m = system.mesh();
            let mut refined = None;
            let soft = match &plan.solver {
                _ if !refine_on => None,
                Solver::Pins { rows, .. } => Some(
                    rows.iter()
                        .flat_map(|r| {
                            let t = r.target(constraints);
                            [0, 1].map(|c| SoftRow {
                                vertex: r.local,
                                a: if c == 0 { [1.0, 0.0] } else { [0.0, 1.0] },
                                d: t[c],
                                w: r.weight,
                            })
                        })
                        .collect::<Vec<_>>(),
                ),
                Solver::Coupled { sources, prepared } => {
                    coupled_soft_rows(prepared.rows(), &parameters(sources, constraints))
                }
                _ => None,
            };
            if let Some(soft) = soft {
                let constrained = local.clone();
                let mut last = plan.last.lock().unwrap_or_else(|e| e.into_inner());
                // The same targets as the last call: its refinement goes on where it was cut
                // short, and is returned as it is where it had finished.
                let continued = last
                    .as_ref()
                    .filter(|l| following && l.constrained == constrained);
                let outcome = if let Some(l) = continued.filter(|l| !l.outcome.cut_short) {
                    local.copy_from_slice(&l.refined);
                    Ok(l.outcome.clone())
                } else {
                    let done = continued.map_or(0, |l| l.outcome.iterations);
                    let previous = last.as_ref().filter(|_| following).map(|l| {
                        (0..local.len())
                            .map(|i| {
                                let (r, c, n) = (l.refined[i], l.constrained[i], constrained[i]);
                                [r[0] + (n[0] - c[0]), r[1] + (n[1] - c[1])]
                            })
                            .collect::<Vec<_>>()
                    });
                    let options = RefineOptions {
                        max_iterations: refine.max_iterations.saturating_sub(done).max(1),
                        ..refine.clone()
                    };
                    refine_constrained(
                        &m.positions,
                        &m.triangles,
                        system.free_uv(),
                        &soft,
                        &mut local,
                        &options,
                        Reuse {
                            cache: following.then_some(&plan.refine_cache),
                            previous: previous.as_deref(),
                            resume: continued.is_some(),
                            previous_checked: continued.is_some_and(|l| {
                                l.outcome.overlaps_prevented || !refine.prevent_overlaps
                            }),
                            deadline,
                        },
                    )
                    .map(|r| match continued {
                        // One refinement of these targets, over the calls that continued it.
                        Some(l) => PinnedRefinement {
                            start: l.outcome.start,
                            iterations: done + r.iterations,
                            ..r
                        },
                        None => r,
                    })
                };
                *last = outcome.as_ref().ok().map(|r| LastSolve {
                    constrained,
                    refined: local.clone(),
                    outcome: r.clone(),
                });
                refined = Some(outcome.map_err(|e| e.to_string()));
                for (&v, p) in chart.vertices.iter().zip(&local) {
                    uv[v as usize] = *p;
                }
            }
            charts.push(ChartOutcome {
                refined,
                method: plan.method,
                mu2: plan.mu2,
                free_spread: plan.free_spread,
                target_spread: plan.target_spread,
                distortion: distortion(&m.positions, &m.triangles, &local, &m.triangles),
                overlaps: crate::metrics::overlaps(&local, &m.triangles),
                free_distortion: system.report().distortion.clone(),
                prepare_time: plan.prepare_time,
            });
        }
        // One chart covering the mesh: `place_free_charts` moves nothing, its figures are the
        // whole map's.
        let single = (charts.len() == 1).then(|| (&charts[0].distortion, &charts[0].overlaps));
        let (dist, overlaps) = map_figures(mesh, &uv, &triangle_has_uv, single);
        let residuals = self.residuals(constraints, &uv);
        Ok(ConstrainedMap {
            uv,
            triangle_has_uv,
            residuals,
            charts,
            distortion: dist,
            overlaps,
            warnings: self.warnings.clone(),
        })
    }

    /// Residuals of `constraints` on the map `uv` (cleaned vertices).
    fn residuals(&self, c: &Constraints, uv: &[[f64; 2]]) -> Vec<Residual> {
        let owner = self.owner;
        let mut out = Vec::new();
        let stats = |vals: &[f64]| {
            let max = vals.iter().copied().fold(0.0, f64::max);
            let rms = (vals.iter().map(|x| x * x).sum::<f64>() / vals.len().max(1) as f64).sqrt();
            (max, rms)
        };
        let dist = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]);
        for (k, p) in c.points.iter().enumerate() {
            let vals: Vec<f64> = owner.copies(p.vertex).map(|v| dist(uv[v], p.uv)).collect();
            let (max, rms) = stats(&vals);
            out.push(Residual {
                kind: ConstraintKind::Point,
                index: k,
                name: p.name.clone(),
                vertices: vals.len(),
                max,
                rms,
            });
        }
        for (k, l) in c.lines.iter().enumerate() {
            let UnitLine {
                normal: a,
                offset: d,
            } = l.unit().expect("validated");
            let vals: Vec<f64> = l
                .vertices
                .iter()
                .flat_map(|&v| owner.copies(v))
                .map(|v| (a[0] * uv[v][0] + a[1] * uv[v][1] - d).abs())
                .collect();
            let (max, rms) = stats(&vals);
            out.push(Residual {
                kind: ConstraintKind::Line,
                index: k,
                name: l.name.clone(),
                vertices: vals.len(),
                max,
                rms,
            });
        }
        for (k, s) in c.segments.iter().enumerate() {
            // Targets by arc length, as prepared.
            let mut arc = vec![0.0; s.vertices.len()];
            let pos = |v: u64| owner.clean.mesh.positions[owner.copies(v).start];
            for j in 1..s.vertices.len() {
                let (a, b) = (pos(s.vertices[j - 1]), pos(s.vertices[j]));
                arc[j] = arc[j - 1]
                    + ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2))
                        .sqrt();
            }
            let total = arc[arc.len() - 1];
            let mut vals = Vec::new();
            for (j, &v) in s.vertices.iter().enumerate() {
                let t = arc[j] / total;
                let target = [
                    s.from[0] + t * (s.to[0] - s.from[0]),
                    s.from[1] + t * (s.to[1] - s.from[1]),
                ];
                vals.extend(owner.copies(v).map(|cv| dist(uv[cv], target)));
            }
            let (max, rms) = stats(&vals);
            out.push(Residual {
                kind: ConstraintKind::Segment,
                index: k,
                name: s.name.clone(),
                vertices: vals.len(),
                max,
                rms,
            });
        }
        out
    }
}

/// What [`parameterize_constrained`] returns: one constrained solve in two forms.
#[derive(Clone, Debug)]
pub struct ConstrainedParameterization {
    /// The result in the pipeline's form, as [`crate::parameterize`] gives it: UVs in the
    /// user's units, chart reports carrying the constrained distortion.
    pub parameterization: Parameterization,
    /// The constrained map, with its residuals, per-chart outcomes and warnings.
    pub map: ConstrainedMap,
}

/// Cleans, flattens, prepares and solves in one call: the constrained counterpart of
/// [`crate::parameterize`]. Returns the result in the pipeline's form and the constrained
/// map with its residuals and warnings.
pub fn parameterize_constrained(
    raw: &RawMesh,
    constraints: &Constraints,
    options: &Options,
    constraint_options: &ConstraintOptions,
) -> Result<ConstrainedParameterization, ConstraintError> {
    let p = Parameterizer::new(raw, options)?;
    let prepared = p.prepare(constraints, constraint_options)?;
    let map = prepared.solve(constraints)?;
    Ok(ConstrainedParameterization {
        parameterization: p.to_parameterization(&map),
        map,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constraints::{LineConstraint, PointConstraint};
    use crate::shapes::flat_irregular;

    fn parameterizer(nx: usize) -> Parameterizer {
        let m = flat_irregular(nx, nx, 0, 3);
        Parameterizer::new(
            &RawMesh::from_triangles(m.positions, &m.triangles),
            &Options::default(),
        )
        .unwrap()
    }

    /// Targets that `prepare` would refuse are refused by `check_targets` on a prepared
    /// structure too, and good ones pass with the same warnings as `prepare` gives.
    #[test]
    fn check_targets_refuses_what_prepare_refuses() {
        let p = parameterizer(20);
        let opts = ConstraintOptions::default();
        let good = |a: [f64; 2]| {
            Constraints::from_points(vec![
                PointConstraint::new(0, a),
                PointConstraint::new(20, [1.0, 0.0]),
                PointConstraint::new(21 * 20 + 10, [0.5, 1.0]),
            ])
        };
        let prepared = p.prepare(&good([0.0, 0.0]), &opts).unwrap();
        assert!(
            prepared
                .check_targets(&good([0.1, -0.1]))
                .unwrap()
                .is_empty()
        );
        // All three targets on one line (a drag onto the line of the other two).
        let onto = good([1.5, -1.0]);
        let from_check = prepared.check_targets(&onto).unwrap_err().to_string();
        let from_prepare = p.prepare(&onto, &opts).unwrap_err().to_string();
        assert_eq!(from_check, from_prepare);
        assert!(
            from_check.contains("the targets are (nearly) collinear"),
            "{from_check}"
        );
        // Close to collinear: the same warning as prepare.
        let thin = good([0.8, 0.6]);
        let warned = prepared.check_targets(&thin).unwrap();
        assert_eq!(warned, p.prepare(&thin, &opts).unwrap().warnings());
        assert!(
            warned
                .iter()
                .any(|w| matches!(w, Warning::NearlyCollinear { .. })),
            "{warned:?}"
        );
        // Another structure is not checked against this one.
        let mut other = good([0.0, 0.0]);
        other.points.pop();
        assert!(matches!(
            prepared.check_targets(&other),
            Err(ConstraintError::StructureChanged(_))
        ));
    }

    #[test]
    fn check_targets_refuses_two_pins_on_one_target_and_lines_without_support() {
        let p = parameterizer(12);
        let opts = ConstraintOptions::default();
        let two = |b: [f64; 2]| {
            Constraints::from_points(vec![
                PointConstraint::new(0, [0.5, 0.5]),
                PointConstraint::new(12, b),
            ])
        };
        let prepared = p.prepare(&two([1.5, 0.5]), &opts).unwrap();
        assert!(prepared.check_targets(&two([1.0, 1.0])).is_ok());
        let msg = prepared
            .check_targets(&two([0.5, 0.5]))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("same target") && msg.contains("collapse"),
            "{msg}"
        );
        // 3 pins and a line: the line's offset moved so far that the asked-for affine map
        // collapses the vertices onto a line is refused like prepare refuses it.
        let with_line = |d: f64| Constraints {
            lines: vec![LineConstraint::through(vec![1, 2, 3], [0.0, d], [1.0, d])],
            ..Constraints::from_points(vec![
                PointConstraint::new(0, [0.0, 0.0]),
                PointConstraint::new(12, [1.0, 0.0]),
                PointConstraint::new(13 * 12 + 6, [0.5, 1.0]),
            ])
        };
        let prepared = p.prepare(&with_line(0.0), &opts).unwrap();
        for d in [0.02, 5.0, -3.0] {
            let got = prepared
                .check_targets(&with_line(d))
                .map_err(|e| e.to_string());
            let want = p
                .prepare(&with_line(d), &opts)
                .map(|q| q.warnings().to_vec())
                .map_err(|e| e.to_string());
            assert_eq!(got, want, "offset {d}");
        }
    }
}
