//! Fold-free refinement of the paper's map (beyond the paper: its §6 names overlapping
//! triangles as the method's drawback and an iterative method as the cure).
//!
//! Per chart, from the paper's map after aspect correction (surface units):
//! 1. if it has no flipped and no zero-area triangle, it is the start — it is close to the
//!    optimum, so few iterations are needed; otherwise the start is the Tutte embedding of
//!    [`tutte`] (guaranteed fold-free), scaled to the surface area;
//! 2. [`slim::minimize`] lowers the symmetric Dirichlet (or ARAP) energy with the boundary free
//!    and the holes open, never inverting a triangle; a large chart whose paper map folds is
//!    done coarse to fine instead (`progressive`): its Tutte start refined on a decimated copy,
//!    carried back by vertex splits that keep it fold-free, checked injective (declined where
//!    the chart's own Tutte start would be degenerate, which asks for a seam);
//! 3. where the Tutte path fails — mostly because the start is numerically degenerate (a long
//!    tube or a nearly closed surface shrinks exponentially under a uniform Tutte map, below
//!    double precision, and the result keeps zero-area triangles), or because the Tutte solve
//!    or the refinement from it fails — the paper's folded map is untangled in place instead
//!    ([`untangle`], Garanzha et al. 2021) and then refined as in 2;
//! 4. `Auto` skips all this where the paper's map is fold-free, overlap-free and already within
//!    0.1% of an isometry (L² ≤ [`RefineOptions::skip_below_l2`]). From the paper's map it keeps
//!    the refined map where it is fold-free and its symmetric Dirichlet energy (area-weighted,
//!    the energy minimised) is not higher than the paper map's; L∞ is no veto. `Always` takes
//!    the refined map whatever the figures say.
//!
//! The Tutte start comes first because it is cheap and, where it works, gave a lower L² than
//! the untangled paper map (docs/method.md, "The fold-free refinement").
//!
//! Overlaps: with [`RefineOptions::prevent_overlaps`] (default) a fold-free paper map that
//! overlaps itself is no start (the Tutte path is taken, as for a folded one), and a start
//! without overlaps stays without them: the free space around the chart is triangulated
//! ([`scaffold`]) and refined with it, so the boundary slides along a contact instead of
//! crossing it.

pub mod energy;
pub(crate) mod progressive;
pub mod scaffold;
pub mod slim;
pub mod tutte;
pub mod untangle;

pub use energy::Energy;

use crate::Error;
use crate::align::aspect::normalize;
use crate::metrics::{Distortion, distortion};

/// Vertex count from which the refinement from our own far starts (Tutte, untangled) opens with
/// isotropic steps ([`slim::SlimOptions::isotropic_until`]). Below it the coupled factor is
/// cheap and the gain was mixed (docs/method.md, "The refinement's parameters").
pub const ISOTROPIC_OPENING_FROM: usize = 50_000;

/// Vertex count from which the refinement from the paper's fold-free map keeps the weights
/// W_f of its first step throughout ([`slim::SlimOptions::refresh_every`] unbounded) and stops
/// on a lagged step's small gain ([`slim::SlimOptions::stop_lagged`]): near an isometry the
/// weights barely change, and there a refactorization costs 5–6 lagged steps
/// (docs/method.md, "The refinement's parameters").
pub const FROZEN_WEIGHTS_FROM: usize = 250_000;

/// From [`FROZEN_WEIGHTS_FROM`] vertices, the refinement from the paper's fold-free map stops
/// once a step lowers the energy by less than this fraction of its excess over an isometry
/// (below, 1%): there every lagged step costs two triangular solves with the whole factor
/// (about 0.5 s at 1M vertices), and on a 1M-vertex scan the steps after the second gained
/// 0.013% of L² and the steps after the third 0.02% more (docs/method.md, "The refinement's
/// parameters").
pub const FROZEN_EXCESS_TOLERANCE: f64 = 0.25;

/// The isotropic opening ends once a step gains less than this fraction of the energy.
pub const ISOTROPIC_OPENING_UNTIL: f64 = 0.03;

/// When to refine.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RefineMode {
    /// Refine, keep the result where it is valid and not worse (default).
    #[default]
    Auto,
    /// No refinement: the (aspect-corrected) paper's map.
    Off,
    /// Refine and keep the result.
    Always,
}

/// Refinement options, every field with its default.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct RefineOptions {
    /// When to refine (default [`RefineMode::Auto`]).
    pub mode: RefineMode,
    /// Energy (default symmetric Dirichlet). Used from a fold-free paper map; from a Tutte start
    /// the symmetric Dirichlet energy is always used (ARAP stalls there).
    pub energy: Energy,
    /// Maximum local/global iterations (default 100).
    pub max_iterations: usize,
    /// `Auto` leaves a fold-free paper map alone when its L² is at most this (default 1.001):
    /// there is less than 0.1% of stretch to gain, and on a large chart the refinement costs
    /// about as much as the paper's method itself.
    pub skip_below_l2: f64,
    /// ... and when its L∞ is at most this (default ∞: L² alone decides). `alof atlas` sets
    /// its L∞ bound here, so that a chart whose L² is near 1 but has a few badly stretched
    /// triangles is refined rather than kept.
    pub skip_below_linf: f64,
    /// Relative energy decrease below which the iteration stops (default 1e-5; measurements
    /// in docs/method.md, "The fold-free refinement").
    pub tolerance: f64,
    /// Untangle the paper's map where the Tutte path fails (default true). The seam policy
    /// (`pipeline`, its `seams` module) turns it off between seams: there a failing Tutte start
    /// asks for one more seam, which costs less than an untangling that fails.
    pub untangle: bool,
    /// Globally injective refinement (default true): a paper map that overlaps itself is not
    /// used as the start, and a start without overlap and boundary intersection
    /// ([`crate::metrics::overlaps`]) — a Tutte start never has one — is refined with the
    /// scaffold of `scaffold`, so that it keeps none.
    pub prevent_overlaps: bool,
    /// Charts with at least this many vertices whose paper map folds are refined coarse to fine
    /// (default 10,000; `usize::MAX`: never): the Tutte start is refined on a decimated copy
    /// and carried back to every vertex ([`RefinePath::RefinedFromCoarse`]); where that fails,
    /// or where the chart's own Tutte start would be degenerate, the chart takes the Tutte path.
    pub coarse_to_fine_from: usize,
}

impl Default for RefineOptions {
    fn default() -> Self {
        RefineOptions {
            mode: RefineMode::Auto,
            energy: Energy::SymmetricDirichlet,
            max_iterations: 100,
            skip_below_l2: 1.001,
            skip_below_linf: f64::INFINITY,
            tolerance: 1e-5,
            untangle: true,
            prevent_overlaps: true,
            coarse_to_fine_from: PROGRESSIVE_FROM,
        }
    }
}

/// Which path a chart took.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum RefinePath {
    /// Refinement off: the paper's map.
    Off,
    /// Refined from the paper's map, which was fold-free.
    RefinedFromPaper,
    /// The paper's map folded: refined from the Tutte embedding.
    RefinedFromTutte,
    /// The paper's map folded on a large chart: refined from the Tutte embedding of a decimated
    /// copy, carried to every vertex (`progressive`), then refined there below 250,000
    /// vertices, or at any size where its boundary was kept on the copy's
    /// ([`RefineReport::coarse`] has the copy's figures).
    RefinedFromCoarse,
    /// The paper's map folded and the Tutte start was numerically degenerate: the paper's map
    /// was untangled in place (`untangle`), then refined.
    RefinedFromUntangled,
    /// A pinned chart whose paper constrained map folded or overlapped: refined from the free
    /// map moved onto the pins (`constraints`).
    RefinedFromFreeMap,
    /// A pinned chart refined from its last refined map, moved by the change of the paper's
    /// constrained map since then (`Prepared::solve_following`, the editor after a drag).
    RefinedFromLast,
    /// Refined, but the result was worse than the paper's fold-free map, which was kept.
    PaperKept,
    /// The refinement failed (see [`RefineReport::failure`]); the paper's map was kept.
    Failed,
    /// `Auto` skipped the refinement: the paper's map is fold-free and its L² is already at or
    /// below [`RefineOptions::skip_below_l2`].
    NearIsometric,
}

/// What the refinement did to one chart.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct RefineReport {
    /// The path taken.
    pub path: RefinePath,
    /// Accepted local/global iterations.
    pub iterations: usize,
    /// Energy per unit area at the start and after each iteration.
    pub energy_history: Vec<f64>,
    /// Distortion of the paper's map (the input to the refinement; the prolonged coarse
    /// map's where the multilevel solve skipped its finest level).
    pub before: Distortion,
    /// Why the refinement failed, for [`RefinePath::Failed`].
    pub failure: Option<String>,
    /// The kept map has no overlap: it was refined with the scaffold from an overlap-free
    /// start, or it is that start ([`RefineOptions::prevent_overlaps`]); a carried map kept as
    /// it is ([`RefinePath::RefinedFromCoarse`] with 0 iterations) was checked overlap-free.
    pub overlaps_prevented: bool,
    /// Scaffolds built (`scaffold`): 0 where no step came near a contact.
    pub scaffolds: usize,
    /// The decimated copy, for [`RefinePath::RefinedFromCoarse`].
    pub coarse: Option<CoarseReport>,
    /// The kept map's distortion where the refinement measured it on exactly that map, with
    /// its overlaps where those were measured too (a carried map kept as it is), so that the
    /// caller need not measure again.
    pub(crate) scored: Option<(Distortion, Option<crate::metrics::OverlapReport>)>,
    /// The chart's own Tutte start (normalised) where the refinement failed without
    /// untangling because that start collapses (zero-area triangles), so that the seam
    /// policy, which looks at where it collapses, need not solve it again. The seam policy
    /// takes it; a chart that stays failed keeps it.
    pub(crate) tutte_start: Option<Vec<[f64; 2]>>,
}

impl RefineReport {
    /// A report of nothing done yet (path [`RefinePath::Off`]) on a map of distortion `before`.
    pub(crate) fn empty(before: Distortion) -> RefineReport {
        RefineReport {
            path: RefinePath::Off,
            iterations: 0,
            energy_history: Vec::new(),
            before,
            failure: None,
            overlaps_prevented: false,
            scaffolds: 0,
            coarse: None,
            scored: None,
            tutte_start: None,
        }
    }
}

/// Refines one chart's map in place (UVs in surface units, one per vertex); `loops` are the
/// chart's boundary loops (for the Tutte start). A failure of the refinement is not an error:
/// the paper's map is kept and the report says why ([`RefinePath::Failed`]).
pub fn refine_chart(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    loops: &[Vec<u32>],
    uv: &mut Vec<[f64; 2]>,
    options: &RefineOptions,
) -> Result<RefineReport, Error> {
    refine_chart_known(positions, triangles, loops, uv, options, None)
}

/// [`refine_chart`], where `checked_start` is `uv`'s distortion as the caller measured it,
/// having found `uv` globally injective too where overlaps are prevented ([`injective`]):
/// neither is computed again.
pub(crate) fn refine_chart_known(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    loops: &[Vec<u32>],
    uv: &mut Vec<[f64; 2]>,
    options: &RefineOptions,
    checked_start: Option<Distortion>,
) -> Result<RefineReport, Error> {
    let known_injective = checked_start.is_some();
    let before = checked_start.unwrap_or_else(|| distortion(positions, triangles, uv, triangles));
    let mut report = RefineReport::empty(before);
    if options.mode == RefineMode::Off {
        return Ok(report);
    }
    if let Err(e) = refine_into(
        positions,
        triangles,
        loops,
        uv,
        options,
        known_injective,
        &mut report,
    ) {
        report.path = RefinePath::Failed;
        report.failure = Some(e.to_string());
        report.overlaps_prevented = false;
    }
    Ok(report)
}

fn refine_into(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    loops: &[Vec<u32>],
    uv: &mut Vec<[f64; 2]>,
    options: &RefineOptions,
    known_injective: bool,
    report: &mut RefineReport,
) -> Result<(), Error> {
    let paper_valid = report.before.flipped == 0 && report.before.zero_area == 0;
    // A fold-free paper map that overlaps itself cannot be the start of an overlap-free
    // refinement: it takes the Tutte path like a folded one.
    let paper_start =
        paper_valid && (!options.prevent_overlaps || known_injective || injective(uv, triangles));
    if paper_start
        && options.mode == RefineMode::Auto
        && report.before.l2 <= options.skip_below_l2
        && report.before.linf <= options.skip_below_linf
    {
        report.path = RefinePath::NearIsometric;
        return Ok(());
    }
    if paper_start {
        let mut candidate = uv.clone();
        let after =
            // The start's injectivity was checked just above (where overlaps are prevented).
            minimize_and_score(positions, triangles, &mut candidate, options, Start::Paper, Some(true), report)?;
        if !valid(&after) {
            // The line search never inverts a triangle; only rounding can get here.
            return Err(Error::Numerical(format!(
                "the map refined from the fold-free paper map has {} flipped and {} zero-area \
                 triangles",
                after.flipped, after.zero_area
            )));
        }
        // Auto keeps what lowers the energy minimised (symmetric Dirichlet, area-weighted);
        // L∞ is no veto: the refined map may raise the worst triangle's stretch while the
        // whole map gets closer to an isometry.
        let frames = energy::Frames::new(positions, triangles);
        let sd =
            |uv: &[[f64; 2]]| energy::total(Energy::SymmetricDirichlet, &frames, triangles, uv);
        let lower = sd(&candidate) <= sd(uv) * (1.0 + 1e-12);
        report.path = match options.mode {
            RefineMode::Always => RefinePath::RefinedFromPaper,
            _ if lower => RefinePath::RefinedFromPaper,
            _ => RefinePath::PaperKept,
        };
        if report.path != RefinePath::PaperKept {
            *uv = candidate;
            report.scored = Some((after, None));
        }
        return Ok(());
    }
    // The paper's map folds. On a large chart, the Tutte start's refinement on a decimated copy
    // first, carried to every vertex; where that fails, the fine Tutte path below.
    // The chart's own Tutte start where coarse to fine computed it (its guard).
    let mut fine_tutte = None;
    if positions.len() >= options.coarse_to_fine_from {
        if let Ok((mut candidate, coarse, (carried, overlaps))) =
            coarse_to_fine(positions, triangles, loops, options, &mut fine_tutte)
        {
            report.coarse = Some(coarse);
            if let Some(overlaps) = overlaps {
                // Fold-free by construction and checked injective: kept as it is (a global
                // step costs more here than the whole carrying over; measurements in
                // docs/method.md, "Coarse to fine").
                report.path = RefinePath::RefinedFromCoarse;
                report.overlaps_prevented = options.prevent_overlaps;
                report.scored = Some((carried, Some(overlaps)));
                *uv = candidate;
                return Ok(());
            }
            if let Ok(after) = minimize_and_score(
                positions,
                triangles,
                &mut candidate,
                options,
                Start::Carried,
                Some(true),
                report,
            ) && valid(&after)
            {
                report.path = RefinePath::RefinedFromCoarse;
                *uv = candidate;
                report.scored = Some((after, None));
                return Ok(());
            }
        }
        // Nothing of the attempt stays in the report.
        *report = RefineReport::empty(report.before.clone());
    }
    // First the Tutte start: guaranteed injective in exact arithmetic, and cheap.
    let tutte_start = match fine_tutte {
        Some(uv) => Ok(uv),
        None => tutte::tutte_embedding(positions, triangles, loops).map(|mut uv| {
            normalize(positions, triangles, &mut uv, false);
            uv
        }),
    };
    let tutte_failure = match tutte_start {
        Err(e) => format!("the Tutte embedding failed: {e}"),
        Ok(mut candidate) => {
            let start = distortion(positions, triangles, &candidate, triangles);
            if !options.untangle && start.zero_area > 0 {
                // Collapsed below double precision: the refinement would not recover it, and
                // the caller has a better cure (a seam), which looks at where it collapses.
                let zero_area = start.zero_area;
                report.tutte_start = Some(candidate);
                return Err(Error::Numerical(format!(
                    "the Tutte start has {zero_area} zero-area triangles (it is numerically \
                     degenerate on this mesh)"
                )));
            }
            match minimize_and_score(
                positions,
                triangles,
                &mut candidate,
                options,
                Start::Far,
                None,
                report,
            ) {
                Ok(after) if valid(&after) => {
                    report.path = RefinePath::RefinedFromTutte;
                    *uv = candidate;
                    report.scored = Some((after, None));
                    return Ok(());
                }
                // A uniform Tutte embedding of a long tube (a limb) or of a nearly closed
                // surface shrinks it exponentially, below double precision.
                Ok(after) => format!(
                    "the map refined from the Tutte start has {} flipped and {} zero-area \
                     triangles (the Tutte start is numerically degenerate on this mesh)",
                    after.flipped, after.zero_area
                ),
                Err(e) => format!("the refinement from the Tutte start failed: {e}"),
            }
        }
    };
    if !options.untangle {
        return Err(Error::Numerical(tutte_failure));
    }
    // Untangle the paper's map instead.
    let mut candidate = uv.clone();
    let frames = energy::Frames::new(positions, triangles);
    let outcome = untangle::untangle(
        &frames,
        triangles,
        &mut candidate,
        &untangle::UntangleOptions::default(),
    );
    if outcome.inverted > 0 {
        return Err(Error::Numerical(format!(
            "{tutte_failure}; untangling the paper's map left {} of {} triangles inverted after \
             {} ε steps and {} L-BFGS iterations",
            outcome.inverted,
            triangles.len(),
            outcome.outer,
            outcome.inner
        )));
    }
    normalize(positions, triangles, &mut candidate, false);
    let after = minimize_and_score(
        positions,
        triangles,
        &mut candidate,
        options,
        Start::Far,
        None,
        report,
    )?;
    if !valid(&after) {
        return Err(Error::Numerical(format!(
            "{tutte_failure}; the untangled map ({} ε steps, {} L-BFGS iterations) refined to \
             {} flipped and {} zero-area triangles",
            outcome.outer, outcome.inner, after.flipped, after.zero_area
        )));
    }
    report.path = RefinePath::RefinedFromUntangled;
    *uv = candidate;
    report.scored = Some((after, None));
    Ok(())
}

/// Charts from this many vertices whose paper map folds get their start from a decimated copy
/// (`progressive`; docs/method.md, "Coarse to fine").
pub const PROGRESSIVE_FROM: usize = 10_000;

/// The decimated copy has 1/16 of the chart's vertices, and at least this many (or a quarter
/// of them, where that is fewer): the coarse map's own L² bounds what the carried map
/// reaches.
pub const PROGRESSIVE_COARSE_MIN: usize = 25_000;

/// Gauss–Seidel sweeps over every vertex after the last split ([`progressive::prolong`]).
const PROGRESSIVE_SWEEPS: usize = 2;

/// The decimated copy's refinement: how large it was and what it reached.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct CoarseReport {
    /// Vertices of the decimated copy.
    pub vertices: usize,
    /// Iterations of its refinement from its Tutte start.
    pub iterations: usize,
    /// L² of its refined map, on the copy.
    pub l2: f64,
    /// L² of the map carried to every vertex, before any fine step.
    pub carried_l2: f64,
    /// Whether the carried boundary is the copy's (its vertices on the copy's boundary edges):
    /// where the map carried freely failed (crossed itself, mostly). Such a map is always refined
    /// further.
    pub boundary_on_copy: bool,
}

/// A carried map, the copy's figures, and the map's distortion and (where it is kept as it
/// is) overlaps.
type Carried = (
    Vec<[f64; 2]>,
    CoarseReport,
    (Distortion, Option<crate::metrics::OverlapReport>),
);

/// The start of `progressive`: the chart decimated, its Tutte start refined there, the map
/// carried back to every vertex; checked fold-free and (where overlaps are prevented)
/// injective. Where its guard computes the chart's own Tutte start, that is left in
/// `fine_tutte` (normalised), for the fine path if this one fails.
fn coarse_to_fine(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    loops: &[Vec<u32>],
    options: &RefineOptions,
    fine_tutte: &mut Option<Vec<[f64; 2]>>,
) -> Result<Carried, Error> {
    // The splits keep positive only the triangles with a 3D frame; a degenerate one (which
    // cleaning drops, but `refine_chart` may be given) takes the fine Tutte path instead.
    if triangles
        .iter()
        .any(|t| energy::triangle_frame(t.map(|v| positions[v as usize])).is_none())
    {
        return Err(Error::Numerical(
            "a degenerate 3D triangle: no coarse to fine".into(),
        ));
    }
    let CoarseStart {
        dec,
        kept,
        coarse,
        mut coarse_uv,
        start,
    } = coarse_start(positions, triangles, loops)?;
    // Without untangling, where the chart's own Tutte start is degenerate the fine path fails
    // and its caller cuts a seam, which a carried map would never get: coarse to fine goes
    // ahead only where that start holds, predicted from the copy's or, close to the limit,
    // computed. (With untangling the fine path would refine an untangled map instead.)
    let predicted = (!options.untangle)
        .then(|| predicted_tutte_smallest(&coarse, &coarse_uv, triangles.len()))
        .filter(|&p| p <= TUTTE_MARGIN * crate::metrics::ZERO_AREA_REL_TOL);
    if let Some(predicted) = predicted {
        let mut fine = tutte::tutte_embedding(positions, triangles, loops)?;
        normalize(positions, triangles, &mut fine, false);
        let degenerate = !valid(&distortion(positions, triangles, &fine, triangles));
        *fine_tutte = Some(fine);
        if degenerate {
            return Err(Error::Numerical(format!(
                "the chart's own Tutte start is numerically degenerate (its smallest triangle \
                 predicted from the copy at {predicted:.1e} of the map's area)"
            )));
        }
    }
    let mut coarse_report = RefineReport::empty(start);
    let refined = minimize_and_score(
        &coarse.positions,
        &coarse.triangles,
        &mut coarse_uv,
        options,
        Start::Far,
        None,
        &mut coarse_report,
    )?;
    if !valid(&refined) {
        return Err(Error::Numerical(
            "the decimated copy's refined map folds".into(),
        ));
    }
    let carry = |boundary: progressive::Boundary| -> Result<Carried, Error> {
        let mut uv = vec![[0.0; 2]; positions.len()];
        for (&v, &q) in kept.iter().zip(&coarse_uv) {
            uv[v as usize] = q;
        }
        progressive::prolong(&dec, positions, &mut uv, PROGRESSIVE_SWEEPS, boundary)
            .map_err(Error::Numerical)?;
        normalize(positions, triangles, &mut uv, false);
        let carried = distortion(positions, triangles, &uv, triangles);
        if !valid(&carried) {
            return Err(Error::Numerical(format!(
                "the carried map has {} flipped and {} zero-area triangles",
                carried.flipped, carried.zero_area
            )));
        }
        // Checked where overlaps are prevented; measured too where the map is kept as it is,
        // so that its report reuses it.
        let as_is =
            positions.len() >= FROZEN_WEIGHTS_FROM && boundary == progressive::Boundary::Free;
        let overlaps = (as_is || options.prevent_overlaps)
            .then(|| crate::metrics::overlaps_of_chart(&uv, triangles));
        if options.prevent_overlaps && overlaps.as_ref().is_some_and(|o| !overlap_free(o)) {
            return Err(Error::Numerical("the carried map overlaps itself".into()));
        }
        let overlaps = overlaps.filter(|_| as_is);
        let report = CoarseReport {
            vertices: kept.len(),
            iterations: coarse_report.iterations,
            l2: refined.l2,
            carried_l2: carried.l2,
            boundary_on_copy: boundary != progressive::Boundary::Free,
        };
        Ok((uv, report, (carried, overlaps)))
    };
    // Where the copy's boundary touched itself, the fine boundary's detail may cross it
    // (`bifurcation.off`: 525 overlapping pairs). Where the free carry fails (so, mostly), the
    // map is carried again with the boundary on the copy's, off it only at ears (in their 3D
    // shape, or where that crosses too, flat) and where a fan needs it (on the inner side);
    // the overlap check above has the last word.
    carry(progressive::Boundary::Free).or_else(|e| {
        if options.prevent_overlaps {
            carry(progressive::Boundary::OnCopy { flat_ears: false })
                .or_else(|_| carry(progressive::Boundary::OnCopy { flat_ears: true }))
        } else {
            Err(e)
        }
    })
}

/// The decimated copy of a chart and its Tutte start.
struct CoarseStart {
    dec: progressive::Decimation,
    /// The chart's vertices kept in the copy, in the copy's order.
    kept: Vec<u32>,
    coarse: crate::mesh::TriMesh,
    /// The copy's Tutte start, normalised (surface units).
    coarse_uv: Vec<[f64; 2]>,
    /// Its distortion: fold-free.
    start: Distortion,
}

/// The chart decimated to 1/16 of its vertices (at least [`PROGRESSIVE_COARSE_MIN`], or a
/// quarter) and the copy's Tutte start; an error where the copy has other loops than the chart
/// or its Tutte start is degenerate (as on the fine chart, a degenerate Tutte start asks for a
/// seam, not for this).
fn coarse_start(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    loops: &[Vec<u32>],
) -> Result<CoarseStart, Error> {
    let n = positions.len();
    let target = (n / 16).max(PROGRESSIVE_COARSE_MIN.min(n / 4));
    let dec = progressive::decimate(positions, triangles, target);
    let (kept, coarse_triangles) = dec.coarse();
    let coarse = crate::mesh::TriMesh {
        positions: kept.iter().map(|&v| positions[v as usize]).collect(),
        triangles: coarse_triangles,
    };
    let topo = crate::mesh::Topology::build(&coarse)?;
    if topo.boundary_loops().len() != loops.len() {
        return Err(Error::Numerical(
            "the decimated copy has other boundary loops".into(),
        ));
    }
    let mut coarse_uv =
        tutte::tutte_embedding(&coarse.positions, &coarse.triangles, topo.boundary_loops())?;
    normalize(&coarse.positions, &coarse.triangles, &mut coarse_uv, false);
    let start = distortion(
        &coarse.positions,
        &coarse.triangles,
        &coarse_uv,
        &coarse.triangles,
    );
    if !valid(&start) {
        return Err(Error::Numerical(
            "the decimated copy's Tutte start is degenerate".into(),
        ));
    }
    Ok(CoarseStart {
        dec,
        kept,
        coarse,
        coarse_uv,
        start,
    })
}

/// How far above the zero-area tolerance ([`crate::metrics::ZERO_AREA_REL_TOL`]) the chart's
/// own Tutte start must be predicted ([`predicted_tutte_smallest`]) for coarse to fine to go
/// ahead without computing it. On the shared meshes the prediction was 0.036–3.6 times the
/// fine Tutte start's smallest triangle: optimistic by at most 3.6× (`bifurcation.off`:
/// 1.1e-12 predicted, 3.2e-13 found), pessimistic by up to 28× (`camelhead.off`).
const TUTTE_MARGIN: f64 = 100.0;

/// The smallest triangle of the chart's own Tutte start, as a fraction of the map's area,
/// predicted from the copy's (`coarse_uv` on `coarse`) for a chart of `fine_triangles`: the
/// copy's smallest fraction times its share of the triangles. The Tutte map's shrinking (of a
/// hole, of a long part) is a property of the surface, close to the same on both meshes; what
/// the finer mesh changes is how many triangles share the shrunk region.
fn predicted_tutte_smallest(
    coarse: &crate::mesh::TriMesh,
    coarse_uv: &[[f64; 2]],
    fine_triangles: usize,
) -> f64 {
    smallest_relative_area(coarse_uv, &coarse.triangles) * coarse.triangles.len() as f64
        / fine_triangles.max(1) as f64
}

/// The smallest |UV area| of `triangles` over their total |UV area| (1 for no triangle).
fn smallest_relative_area(uv: &[[f64; 2]], triangles: &[[u32; 3]]) -> f64 {
    if triangles.is_empty() {
        return 1.0;
    }
    let (smallest, sum) = triangles
        .iter()
        .map(|t| crate::geom::twice_signed_area_uv(&t.map(|v| uv[v as usize])).abs())
        .fold((f64::INFINITY, 0.0), |(m, s), a| (m.min(a), s + a));
    smallest / sum
}

/// No overlapping triangle pair and no boundary self-intersection ([`crate::metrics::overlaps`]):
/// proved from the boundary alone where the map is a local homeomorphism of one connected
/// chart ([`crate::metrics::injective_by_boundary`]), else by the full test.
pub(crate) fn injective(uv: &[[f64; 2]], triangles: &[[u32; 3]]) -> bool {
    overlap_free(&crate::metrics::overlaps_of_chart(uv, triangles))
}

/// An overlap report with no overlapping pair and no boundary intersection.
fn overlap_free(o: &crate::metrics::OverlapReport) -> bool {
    o.overlapping_pairs == 0 && o.boundary_intersections == 0
}

/// No flipped and no zero-area triangle.
fn valid(d: &Distortion) -> bool {
    d.flipped == 0 && d.zero_area == 0
}

/// Where a refinement starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Start {
    /// The paper's fold-free map.
    Paper,
    /// A far start of ours (Tutte, untangled).
    Far,
    /// The map carried from a decimated copy (`progressive`): fold-free, injective, and
    /// near the optimum like the paper's.
    Carried,
}

/// Runs the refinement on `candidate` (in place, then normalised), records iterations and
/// energies in `report`, and returns the distortion of the result. From the paper's fold-free
/// map: the chosen energy, lagged refresh, isotropic steps, the excess stop; from a carried
/// map on a chart of 50k vertices or more the same with the symmetric Dirichlet energy; from
/// a far start of ours, or a carried map on a smaller chart: symmetric Dirichlet, refreshed
/// every iteration, SLIM then Newton. `known_injective`: whether the
/// start is globally injective where the caller checked it already (else it is checked here,
/// where overlaps are prevented).
fn minimize_and_score(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    candidate: &mut [[f64; 2]],
    options: &RefineOptions,
    start: Start,
    known_injective: Option<bool>,
    report: &mut RefineReport,
) -> Result<Distortion, Error> {
    let from_paper = start == Start::Paper;
    // Near the optimum: the paper's map, or a carried one on a chart large enough that the
    // coupled steps cost much more than the isotropic ones (below that, a carried map is
    // refined to convergence like a far start, and reaches its L²: docs/method.md, "Coarse to
    // fine").
    let near = start == Start::Paper
        || (start == Start::Carried && positions.len() >= ISOTROPIC_OPENING_FROM);
    let frozen = from_paper && positions.len() >= FROZEN_WEIGHTS_FROM;
    let slim_options = slim::SlimOptions {
        // ARAP is no barrier: from a Tutte start only the line search holds it off inversion,
        // and it stalls near-collapsed. The folded case therefore always uses the symmetric
        // Dirichlet energy.
        energy: if from_paper {
            options.energy
        } else {
            Energy::SymmetricDirichlet
        },
        max_iterations: options.max_iterations,
        // From the paper's fold-free map every step gains little from the start, so the
        // relative stop is 10× stricter there (the excess stop below ends it sooner).
        tolerance: if from_paper {
            0.1 * options.tolerance
        } else {
            options.tolerance
        },
        // Lagged steps from the paper's map: refactored every 3rd step, or never on a large
        // chart (`FROZEN_WEIGHTS_FROM`), whose lagged steps are trusted to stop it too.
        refresh_every: match (near, frozen) {
            (false, _) => 1,
            (true, false) => 3,
            (true, true) => usize::MAX,
        },
        stop_lagged: frozen,
        // SLIM then projected Newton from our own far starts; see `SlimOptions::newton_below`.
        newton_below: if near { 0.0 } else { 1e-2 },
        // Near an isometry the relative test above asks for steps that gain a tiny part of
        // what is left to gain; stop once a step gains less than 1% of it. From our own far
        // starts this stop comes too early, so it is not used there. Measurements in
        // docs/method.md, "The fold-free refinement".
        // A chart of frozen weights stops at 25% of the excess (`FROZEN_EXCESS_TOLERANCE`).
        excess_tolerance: match (near, frozen) {
            (false, _) => 0.0,
            (true, false) => 1e-2,
            (true, true) => FROZEN_EXCESS_TOLERANCE,
        },
        // From the paper's map the weights are nearly isotropic (σ ≈ 1): the isotropic step
        // (one N×N system for both coordinates instead of a coupled 2N×2N one) takes as many
        // iterations to the same L². From our far starts it needs more and can stall (see
        // `slim`).
        isotropic: near,
        // From our far starts on large charts: isotropic steps while they gain 3% or more
        // (docs/method.md, "The refinement's parameters").
        isotropic_until: if !near && positions.len() >= ISOTROPIC_OPENING_FROM {
            ISOTROPIC_OPENING_UNTIL
        } else {
            0.0
        },
        prevent_overlaps: options.prevent_overlaps
            && known_injective.unwrap_or_else(|| injective(candidate, triangles)),
        warm: false,
        deadline: None,
        resume: false,
    };
    let outcome = slim::minimize(positions, triangles, candidate, &slim_options)?;
    normalize(positions, triangles, candidate, false);
    report.overlaps_prevented = slim_options.prevent_overlaps;
    report.iterations = outcome.iterations;
    report.scaffolds = outcome.scaffold_rebuilds;
    report.energy_history = outcome.energy_history;
    Ok(distortion(positions, triangles, candidate, triangles))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Topology;
    use crate::shapes::{flat_irregular, open_tube, spherical_cap};

    /// Where the Tutte path fails without untangling (a tube 6.4 circumferences long, whose
    /// uniform Tutte start collapses its far end below double precision), the report keeps
    /// the Tutte start it solved, for the seam policy to read instead of solving it again;
    /// where the path holds (a short tube), nothing is kept.
    #[test]
    fn a_failed_tutte_path_keeps_its_start_for_the_seams() {
        let options = RefineOptions {
            untangle: false,
            ..RefineOptions::default()
        };
        for (n_along, length, fails) in [(120, 40.0, true), (12, 4.0, false)] {
            let mesh = open_tube(24, n_along, length);
            let loops = Topology::build(&mesh).unwrap().boundary_loops().to_vec();
            // Concentric rings, the far half mirrored: a start folded along the middle ring.
            let mut uv: Vec<[f64; 2]> = mesh
                .positions
                .iter()
                .map(|p| {
                    let (s, m) = (
                        1.0 + 0.1 * p[2],
                        if p[2] > 0.5 * length { -1.0 } else { 1.0 },
                    );
                    [m * p[0] * s, p[1] * s]
                })
                .collect();
            let report =
                refine_chart(&mesh.positions, &mesh.triangles, &loops, &mut uv, &options).unwrap();
            assert!(report.before.flipped > 0);
            if fails {
                assert_eq!(report.path, RefinePath::Failed, "{:?}", report.failure);
                let mut tutte =
                    tutte::tutte_embedding(&mesh.positions, &mesh.triangles, &loops).unwrap();
                normalize(&mesh.positions, &mesh.triangles, &mut tutte, false);
                assert_eq!(report.tutte_start, Some(tutte));
            } else {
                assert_eq!(
                    report.path,
                    RefinePath::RefinedFromTutte,
                    "{:?}",
                    report.failure
                );
                assert_eq!(report.tutte_start, None);
            }
        }
    }

    /// The copy's Tutte start predicts the chart's own smallest Tutte triangle within the range
    /// the guard of coarse to fine ([`TUTTE_MARGIN`]) allows for: on a flat disk with holes
    /// (whose virtual fans shrink them) and on a strongly curved cap.
    #[test]
    fn the_copy_predicts_the_fine_tutte_starts_smallest_triangle() {
        for (name, mesh) in [
            ("flat, 3 holes", flat_irregular(120, 120, 3, 5)),
            ("cap 2.2 rad", spherical_cap(1.0, 2.2, 80)),
        ] {
            let loops = Topology::build(&mesh).unwrap().boundary_loops().to_vec();
            let copy = coarse_start(&mesh.positions, &mesh.triangles, &loops).unwrap();
            let predicted =
                predicted_tutte_smallest(&copy.coarse, &copy.coarse_uv, mesh.triangles.len());
            let mut fine =
                tutte::tutte_embedding(&mesh.positions, &mesh.triangles, &loops).unwrap();
            normalize(&mesh.positions, &mesh.triangles, &mut fine, false);
            let actual = smallest_relative_area(&fine, &mesh.triangles);
            // Not optimistic here (0.46 and 0.084 measured; without the copy's share of the
            // triangles, a quarter here, the first would be 1.8), and pessimistic by less than
            // 30× (the guard computes the fine start only close to the limit).
            let ratio = predicted / actual;
            assert!(
                (0.03..1.0).contains(&ratio),
                "{name}: predicted {predicted:e}, found {actual:e} ({} of {} vertices in the copy)",
                copy.kept.len(),
                mesh.positions.len()
            );
        }
    }
}
