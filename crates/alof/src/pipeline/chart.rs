//! One chart flattened: the paper's method (§3) on a single connected piece with boundary,
//! then the aspect correction and the fold-free refinement of our own.
//!
//! topology → local flattening and patch data (§3.2) → B (Eq. 8) → λ₂, λ₃ eigenvectors
//! (Eqs. 5–7) → aspect correction and orientation → refinement → distortion. The chart is
//! scaled to unit size first ([`unit_scale`]) so that every tolerance acts the same whatever
//! the input's units.

use std::sync::Mutex;
use std::time::Instant;

use faer::sparse::SparseColMat;

use super::{ChartReport, Options, Timings};
use crate::Error;
use crate::align::aspect::normalize;
use crate::align::assemble::{assemble, assemble_full};
use crate::align::eigen::smallest_nonconstant;
use crate::align::multilevel::{SkipFine, smallest_nonconstant_multilevel_unless};
use crate::align::patch::Patches;
use crate::align::spectrum::Solver;
use crate::geom::{norm3, signed_area_uv, sub3, triangle_area_3d};
use crate::mesh::{Topology, TriMesh};
use crate::metrics::distortion;
use crate::metrics::{Distortion, OverlapReport};
#[cfg(doc)]
use crate::refine::refine_chart;
use crate::refine::{Energy, RefineMode, RefinePath, RefineReport, injective, refine_chart_known};

/// A chart's map from [`flatten_chart`].
#[derive(Debug)]
pub(crate) struct FlatChart {
    /// One UV per chart vertex, in surface units (UV area = surface area), centred at the
    /// origin.
    pub uv: Vec<[f64; 2]>,
    /// The chart's report.
    pub report: ChartReport,
    /// Time per stage.
    pub timings: Timings,
    /// B (lower triangle, as [`crate::align::assemble::assemble`] builds it), when asked to
    /// keep it for the constrained solves of §4–5; otherwise it is freed right after the eigen
    /// solve, before the refinement.
    pub b: Option<SparseColMat<u32, f64>>,
    /// The chart's boundary loops (the Tutte start's), for refining the map later
    /// ([`refine_flat`]).
    pub loops: Vec<Vec<u32>>,
}

/// Coordinates of the vertices in their best-fit plane (the two principal axes of the
/// positions): the eigen solver's start block. On a nearly flat mesh they almost span the
/// answer, which saves Krylov steps; elsewhere they are as good a start as any.
fn best_fit_plane_coordinates(positions: &[[f64; 3]]) -> Vec<Vec<f64>> {
    let n = positions.len().max(1) as f64;
    let c = positions.iter().fold([0.0; 3], |a, p| {
        [a[0] + p[0] / n, a[1] + p[1] / n, a[2] + p[2] / n]
    });
    let mut cov = faer::Mat::<f64>::zeros(3, 3);
    for p in positions {
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        for i in 0..3 {
            for j in 0..3 {
                cov[(i, j)] += d[i] * d[j];
            }
        }
    }
    let Ok(evd) = cov.self_adjoint_eigen(faer::Side::Lower) else {
        return Vec::new();
    };
    let u = evd.U();
    [2, 1]
        .iter()
        .map(|&axis| {
            positions
                .iter()
                .map(|p| (0..3).map(|k| (p[k] - c[k]) * u[(k, axis)]).sum())
                .collect()
        })
        .collect()
}

/// True for a boundary loop that is only the trace of dropped zero-area triangles: at most 4
/// vertices spanning no area (≤ 1e-12 · perimeter², the cleaning tolerance). A closed mesh with
/// such "holes" is still closed: there is nothing to open it along.
pub(crate) fn is_slit_of_dropped_faces(positions: &[[f64; 3]], lp: &[u32]) -> bool {
    if lp.len() > 4 {
        return false;
    }
    let p = |i: usize| positions[lp[i] as usize];
    let perimeter: f64 = (0..lp.len())
        .map(|i| norm3(sub3(p((i + 1) % lp.len()), p(i))))
        .sum();
    let spanned: f64 = (1..lp.len() - 1)
        .map(|i| triangle_area_3d([p(0), p(i), p(i + 1)]))
        .sum();
    spanned <= 1e-12 * perimeter * perimeter
}

/// The power of two `f` that brings the largest extent of the bounding box of `positions` into
/// [1, 2) (1 for an empty or degenerate box). Multiplying by a power of two is exact, so
/// `positions · f` is the same mesh, and it is the same bit for bit for any input scaled by a
/// power of two.
fn unit_scale(positions: &[[f64; 3]]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    // Half extents cannot overflow for finite coordinates.
    let half = (0..3)
        .map(|k| 0.5 * hi[k] - 0.5 * lo[k])
        .fold(0.0, f64::max);
    if !(half.is_finite() && half > 0.0) {
        return 1.0;
    }
    // half = m · 2^e with m in [1, 2): the extent is m · 2^(e+1), so f = 2^-(e+1).
    let e = half.log2().floor() as i32;
    // 2^-(e+1) can be subnormal or overflow only for |e| near 1023; powi with two halves
    // keeps it exact where it is representable.
    let f = 2f64.powi(-(e + 1) / 2) * 2f64.powi(-(e + 1) - (-(e + 1) / 2));
    if f.is_finite() && f > 0.0 { f } else { 1.0 }
}

/// `mesh` with its positions multiplied by `f` (the unit scale of [`unit_scale`]).
fn scaled(mesh: &TriMesh, f: f64) -> TriMesh {
    TriMesh {
        positions: mesh.positions.iter().map(|p| p.map(|x| x * f)).collect(),
        triangles: mesh.triangles.clone(),
    }
}

/// Runs [`flatten_chart_core`] on the chart scaled to unit size, then scales the UVs and the
/// dimensioned report figures back to the input's units. The local flattening, the eigen
/// solve, the aspect correction and the refinement then see the same numbers whatever the
/// input's units (1e-30 or 1e30), so their tolerances act the same on every scale (the dense
/// eigen path adds an absolute 1.0 to its shift, which swamped a B of size 1e-60), no
/// intermediate overflows or underflows (coordinates up to 1e±300 work), and the UVs do not
/// depend on the scale of the mesh (up to rounding; bit for bit for powers of two). The map is
/// then turned by a half turn where needed ([`fix_half_turn`]) and checked to be finite.
/// Flattens one connected component with at least one boundary loop ([`Error::ClosedComponent`]
/// without one). Keeps B in the result when `keep_b`.
pub(crate) fn flatten_chart(
    mesh: &TriMesh,
    options: &Options,
    keep_b: bool,
) -> Result<FlatChart, Error> {
    let f = unit_scale(&mesh.positions);
    if f == 1.0 {
        let mut result = flatten_chart_core(mesh, options, keep_b)?;
        check_finite(&result.uv)?;
        fix_half_turn(&mut result.uv);
        return Ok(result);
    }
    let unit = scaled(mesh, f);
    let FlatChart {
        mut uv,
        mut report,
        timings,
        mut b,
        loops,
    } = flatten_chart_core(&unit, options, keep_b)?;
    drop(unit);
    check_finite(&uv)?;
    // Back to input units: lengths (UVs) scale with 1/f; areas, B and its eigenvalues and
    // residuals with 1/f². The raw eigenvectors are unit vectors whatever the scale; the
    // aspect correction M = H^{1/2} scales with 1/f² and the area scale after it with f
    // (both exact under a power-of-two scaling of the input); without M the area
    // scale is a length factor, 1/f.
    let (inv, inv2) = (1.0 / f, 1.0 / (f * f));
    uv.iter_mut().for_each(|p| *p = [p[0] * inv, p[1] * inv]);
    fix_half_turn(&mut uv);
    report.surface_area *= inv2;
    report.mean_diag_b *= inv2;
    report.eigenvalues = report.eigenvalues.map(|x| x * inv2);
    report.residuals = report.residuals.map(|x| x * inv2);
    report.next_eigenvalue = report.next_eigenvalue.map(|x| x * inv2);
    match &mut report.normalization.aspect {
        Some(m) => {
            *m = m.map(|row| row.map(|x| x * inv2));
            report.normalization.scale *= f;
        }
        None => report.normalization.scale *= inv,
    }
    if let Some(b) = &mut b {
        b.val_mut().iter_mut().for_each(|x| *x *= inv2);
    }
    Ok(FlatChart {
        uv,
        report,
        timings,
        b,
        loops,
    })
}

/// Refines a chart's map that [`flatten_chart`] made with the refinement off (the paper's map,
/// aspect-corrected), without solving the paper's method again: the map is scaled to the
/// chart's unit size ([`unit_scale`], exact: a power of two), refined and scored
/// ([`refine_and_score`]) with `options`, scaled back, turned by [`fix_half_turn`] and checked
/// to be finite. The paper map's figures (spectrum, `distortion_raw`) are kept; the
/// refinement's time is added to the chart's. `options.raw` keeps the map as it is. For the
/// atlas, whose stretch test is that paper map.
///
/// Two differences from [`flatten_chart`] with the refinement on: the multilevel eigen solve
/// of the map given always solved its finest level (with the refinement off it skips it
/// neither where the coarse map folds, so a chart the coarse level would have sent to the
/// Tutte start is refined from its fine paper map when that map is fold-free, nor where the
/// coarse map is itself a fold-free start, which is refined from the fine map instead; its
/// report says the fine level was solved); and the refinement starts from the map after its
/// half turn, equal to the unturned start's result only up to rounding.
pub(crate) fn refine_flat(
    mesh: &TriMesh,
    mut flat: FlatChart,
    options: &Options,
) -> Result<FlatChart, Error> {
    if options.raw {
        return Ok(flat);
    }
    let f = unit_scale(&mesh.positions);
    let unit_mesh;
    let unit = if f == 1.0 {
        mesh
    } else {
        unit_mesh = scaled(mesh, f);
        flat.uv.iter_mut().for_each(|p| *p = [p[0] * f, p[1] * f]);
        &unit_mesh
    };
    let (refine, distortion, overlaps) = refine_and_score(
        unit,
        &flat.loops,
        &mut flat.uv,
        options,
        None,
        &mut flat.timings,
    )?;
    if f != 1.0 {
        let inv = 1.0 / f;
        flat.uv
            .iter_mut()
            .for_each(|p| *p = [p[0] * inv, p[1] * inv]);
    }
    check_finite(&flat.uv)?;
    fix_half_turn(&mut flat.uv);
    flat.report.refine = refine;
    flat.report.distortion = distortion;
    flat.report.overlaps = overlaps;
    Ok(flat)
}

/// The last guard against garbage output: a chart map with a NaN or infinite UV is a
/// numerical failure ([`Error::Numerical`], exit code 2), never written.
fn check_finite(uv: &[[f64; 2]]) -> Result<(), Error> {
    match uv
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        None => Ok(()),
        Some(v) => Err(Error::Numerical(format!(
            "the map of a chart has a non-finite UV {:?} at its vertex {v} (of {})",
            uv[v],
            uv.len()
        ))),
    }
}

/// Picks one of the two maps that differ by a half turn, (u, v) and (−u, −v), in a way that
/// depends on the mesh only: the one whose coordinates grow with the vertex numbers,
/// Σ (i − ī)(u_i + v_i) ≥ 0. The principal-axis rotation of `align::aspect::normalize` fixes
/// the axes but not their direction, which then follows the arbitrary sign of the eigenvectors
/// (the dense solver's flips with the last bit of the input: a mesh and the same mesh scaled by
/// 1e-30 came out turned by 180°).
fn fix_half_turn(uv: &mut [[f64; 2]]) {
    let n = uv.len();
    if n == 0 {
        return;
    }
    let mid = (n - 1) as f64 / 2.0;
    let centre = uv.iter().fold([0.0; 2], |a, p| [a[0] + p[0], a[1] + p[1]]);
    let centre = [centre[0] / n as f64, centre[1] / n as f64];
    let trend: f64 = uv
        .iter()
        .enumerate()
        .map(|(i, p)| (i as f64 - mid) * (p[0] - centre[0] + p[1] - centre[1]))
        .sum();
    if trend < 0.0 {
        for p in uv.iter_mut() {
            *p = [2.0 * centre[0] - p[0], 2.0 * centre[1] - p[1]];
        }
    }
}

/// The fraction of flipped triangles above which the map of the prolonged coarse eigenvectors
/// counts as folding, so that the multilevel solve skips its finest level (the map is replaced
/// by a refined Tutte map wherever the paper's map folds at all; a quarter leaves a wide
/// margin against a coarse map that folds where the fine one would not).
pub(crate) const FOLDED_SKIP_FRACTION: f64 = 0.25;

fn flatten_chart_core(mesh: &TriMesh, options: &Options, keep_b: bool) -> Result<FlatChart, Error> {
    let mut t = Timings::default();
    let s = Instant::now();
    let topo = Topology::build(mesh)?;
    t.topology = s.elapsed();
    if topo
        .boundary_loops()
        .iter()
        .all(|lp| is_slit_of_dropped_faces(&mesh.positions, lp))
    {
        return Err(Error::ClosedComponent {
            component: 0,
            n_vertices: mesh.n_vertices(),
            n_triangles: mesh.n_triangles(),
        });
    }
    let s = Instant::now();
    let patches = Patches::build(mesh, &topo);
    t.flatten = s.elapsed();
    let degenerate_patches = patches.degenerate();
    let loops = topo.boundary_loops().to_vec();
    let boundary_loops = loops.len();
    let start = best_fit_plane_coordinates(&mesh.positions);
    let multilevel = options
        .eigen
        .solver
        .multilevel_for(mesh.n_vertices(), &options.eigen);
    // Where `skip_fine` below skipped the finest level for the start it checked: that start's
    // distortion, handed to the refinement with its checks done.
    let (spectrum, b, nnz_b, mean_diag_b, checked_start) = if multilevel {
        let s = Instant::now();
        let full = assemble_full(&patches, &topo);
        t.assemble = s.elapsed();
        drop(patches);
        let n = full.n();
        let nnz_b = (full.nnz() + n) / 2;
        let mean_diag_b = full.mean_diagonal();
        let attempt = Instant::now();
        // Where the refinement runs, the paper's map is only its start, so the finest level is
        // not solved where the prolonged coarse map already settles what the refinement does:
        // it folds (a refined Tutte map replaces it), or it is a fold-free and globally
        // injective start that the refinement will not leave as it is (the refinement polishes
        // it; on the subdivided meshes of the benchmark its stretch was even lower than the
        // fine eigenvectors').
        let checked_start: Mutex<Option<Distortion>> = Mutex::new(None);
        let skip_fine = |vectors: &[Vec<f64>; 2]| {
            let mut uv: Vec<[f64; 2]> = vectors[0]
                .iter()
                .zip(&vectors[1])
                .map(|(&u, &v)| [u, v])
                .collect();
            normalize(&mesh.positions, &mesh.triangles, &mut uv, true);
            let flipped = mesh
                .triangles
                .iter()
                .filter(|t| signed_area_uv(t.map(|v| uv[v as usize])) < 0.0)
                .count();
            if flipped as f64 > FOLDED_SKIP_FRACTION * mesh.n_triangles() as f64 {
                return true;
            }
            if flipped > 0 {
                return false;
            }
            // Not where the refinement would leave the map as it is, so that the fine
            // eigenvectors would be the output: a map within its skip bounds
            // (`RefinePath::NearIsometric`), or one refined with ARAP, which `Auto` keeps
            // where the refined map's symmetric Dirichlet energy is higher
            // (`RefinePath::PaperKept`). A refinement that fails keeps the prolonged map.
            let d = distortion(&mesh.positions, &mesh.triangles, &uv, &mesh.triangles);
            let refined = match options.refine.mode {
                RefineMode::Always => true,
                _ => {
                    options.refine.energy == Energy::SymmetricDirichlet
                        && (d.l2 > options.refine.skip_below_l2
                            || d.linf > options.refine.skip_below_linf)
                }
            };
            let start = d.zero_area == 0
                && refined
                && (!options.refine.prevent_overlaps || injective(&uv, &mesh.triangles));
            if start {
                *checked_start.lock().unwrap_or_else(|e| e.into_inner()) = Some(d);
            }
            start
        };
        // Not where the refinement may untangle the paper's map (the seam policy's last
        // attempt, `CutMode::Off`): that needs the fine map itself.
        let refining =
            !options.raw && options.refine.mode != RefineMode::Off && !options.refine.untangle;
        let solved = smallest_nonconstant_multilevel_unless(
            &full,
            &mesh.positions,
            &topo,
            &start,
            &options.eigen,
            &options.eigen.multilevel,
            refining.then_some(&skip_fine as SkipFine<'_>),
        );
        drop(topo);
        match solved {
            Ok(spectrum) => {
                let checked = checked_start
                    .into_inner()
                    .unwrap_or_else(|e| e.into_inner())
                    .filter(|_| spectrum.fine_skipped);
                (
                    spectrum,
                    keep_b.then(|| full.to_lower()),
                    nnz_b,
                    mean_diag_b,
                    checked,
                )
            }
            // Auto falls back to the direct solve where the multilevel iteration does not
            // reach its tolerance (strongly curved charts) or fails numerically; the failed
            // attempt's time is counted in the eigen stage.
            Err(_) if options.eigen.solver == Solver::Auto => {
                let spent = attempt.elapsed();
                let mut b = full.to_lower();
                drop(full);
                let mut spectrum =
                    smallest_nonconstant(&mut b, &start, Some(&mesh.positions), &options.eigen)?;
                spectrum.multilevel_fell_back = true;
                spectrum.time_iterate += spent;
                (spectrum, keep_b.then_some(b), nnz_b, mean_diag_b, None)
            }
            Err(e) => return Err(e),
        }
    } else {
        let s = Instant::now();
        let mut b = assemble(&patches, &topo);
        t.assemble = s.elapsed();
        // The factorization is the memory peak: free what is no longer needed.
        drop(patches);
        drop(topo);
        let nnz_b = b.val().len();
        let mean_diag_b = crate::align::sparse::mean_diagonal(&b);
        let spectrum = smallest_nonconstant(&mut b, &start, Some(&mesh.positions), &options.eigen)?;
        (spectrum, keep_b.then_some(b), nnz_b, mean_diag_b, None)
    };
    t.symbolic = spectrum.time_symbolic;
    t.numeric = spectrum.time_numeric;
    t.eigen = spectrum.time_iterate;

    let s = Instant::now();
    let mut uv: Vec<[f64; 2]> = spectrum.vectors[0]
        .iter()
        .zip(&spectrum.vectors[1])
        .map(|(&u, &v)| [u, v])
        .collect();
    let mut raw_uv = uv.clone();
    normalize(&mesh.positions, &mesh.triangles, &mut raw_uv, false);
    let normalization = normalize(&mesh.positions, &mesh.triangles, &mut uv, !options.raw);
    t.normalize = s.elapsed();
    let s = Instant::now();
    let distortion_raw = distortion(&mesh.positions, &mesh.triangles, &raw_uv, &mesh.triangles);
    t.metrics += s.elapsed();
    let (refine, dist, overlaps) =
        refine_and_score(mesh, &loops, &mut uv, options, checked_start, &mut t)?;
    let report = ChartReport {
        component: 0,
        cut: None,
        n_vertices: mesh.n_vertices(),
        n_triangles: mesh.n_triangles(),
        boundary_loops,
        degenerate_patches,
        nnz_b,
        eigenvalues: spectrum.eigenvalues,
        next_eigenvalue: spectrum.next_eigenvalue,
        residuals: spectrum.residuals,
        eigen_steps: spectrum.steps,
        eigen_solves: spectrum.solves,
        eigen_method: spectrum.method,
        eigen_levels: spectrum.levels.clone(),
        eigen_level_iterations: spectrum.level_iterations.clone(),
        eigen_fell_back: spectrum.multilevel_fell_back,
        eigen_fine_skipped: spectrum.fine_skipped,
        eigen_subspace_estimate: spectrum.subspace_estimate,
        factor_nnz: spectrum.factor_nnz,
        factor_ordering: spectrum.ordering,
        surface_area: (0..mesh.n_triangles())
            .map(|t| triangle_area_3d(mesh.corners(t)))
            .sum(),
        mean_diag_b,
        normalization,
        distortion_raw,
        refine,
        distortion: dist,
        overlaps,
    };
    Ok(FlatChart {
        uv,
        report,
        timings: t,
        b,
        loops,
    })
}

/// The refinement of a chart's map `uv` (in place; [`refine_chart`] with `options.refine`;
/// none with `options.raw`), then its distortion and overlaps; their times are added to `t`
/// (refine, metrics). `checked_start`: `uv`'s distortion, where the caller checked it as a
/// start ([`refine_chart_known`]).
fn refine_and_score(
    mesh: &TriMesh,
    loops: &[Vec<u32>],
    uv: &mut Vec<[f64; 2]>,
    options: &Options,
    checked_start: Option<Distortion>,
    t: &mut Timings,
) -> Result<(Option<RefineReport>, Distortion, OverlapReport), Error> {
    let s = Instant::now();
    let mut refine = if options.raw {
        None
    } else {
        Some(refine_chart_known(
            &mesh.positions,
            &mesh.triangles,
            loops,
            uv,
            &options.refine,
            checked_start,
        )?)
    };
    t.refine += s.elapsed();
    let s = Instant::now();
    // What the refinement measured on the kept map itself is not measured again.
    let scored = refine.as_mut().and_then(|r| r.scored.take());
    // Where the refinement left the map as it was, its "before" figures are the final ones.
    let unchanged = refine.as_ref().filter(|r| {
        matches!(
            r.path,
            RefinePath::Off
                | RefinePath::PaperKept
                | RefinePath::Failed
                | RefinePath::NearIsometric
        )
    });
    let (dist, overlaps) = match (unchanged, scored) {
        (Some(r), _) => (r.before.clone(), None),
        (None, Some(scored)) => scored,
        (None, None) => (
            distortion(&mesh.positions, &mesh.triangles, uv, &mesh.triangles),
            None,
        ),
    };
    let overlaps =
        overlaps.unwrap_or_else(|| crate::metrics::overlaps_of_chart(uv, &mesh.triangles));
    t.metrics += s.elapsed();
    Ok((refine, dist, overlaps))
}
