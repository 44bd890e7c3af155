//! Fold-free, overlap-free refinement of a constrained chart (beyond the paper: its constrained
//! solve, Eq. 10, is linear and folds where pins pull hard).
//!
//! The constraints enter the refinement's energy as soft targets
//! ([`crate::refine::slim::SoftRow`]): E(x) = Σ_f A_f e(J_f) + Σ_r μ_r w_r (a_r·x_{v_r} − d_r)²,
//! e the symmetric Dirichlet density, one row r per pin coordinate (a = (1, 0) or (0, 1), d the
//! target's coordinate), per segment vertex coordinate, and per vertex on a line (a its unit
//! normal, d its offset), w_r its weight, minimised by the refinement of the free map
//! (the injective line search, the scaffold against overlaps). With pins and segments only,
//! SLIM's isotropic global step (one N×N matrix for u and v), the soft rows in it exactly;
//! with a line, SLIM then projected Newton on the coupled 2N×2N system (measurements:
//! docs/constraints.md).
//!
//! Scale: the symmetric Dirichlet energy is smallest at an isometry, but the targets are in the
//! user's UV units. The chart's 3D positions are therefore scaled by σ, the scale of the
//! similarity that best fits the free map's pinned vertices to their targets, so that the map
//! the pins ask for is near-isometric in those units.
//!
//! Weight: μ_r = [`PIN_STIFFNESS`] · A / (N ℓ²) (A the scaled surface area, N the vertex count,
//! ℓ the mean scaled edge length), a multiple of the energy's stiffness at one vertex, so the
//! pins hold to a small fraction of an edge where the surface lets them.
//!
//! Start: the paper's constrained map where it is fold-free and overlap-free (it is close to
//! the optimum), else the free map moved onto the pins by that similarity (fold-free and, when
//! the free refinement made it so, overlap-free).

use crate::Error;
use crate::geom::{norm3, signed_area_uv, sub3, triangle_area_3d};
use crate::metrics::distortion;
use crate::refine::slim::{
    SlimOptions, SoftRow, StepCache, minimize_with_targets_cached, soft_rows_isotropic,
};
use crate::refine::{Energy, RefineOptions, injective};

use super::point::Similarity;

/// μ_r in units of the energy's stiffness at one vertex (A / (N ℓ²)).
pub const PIN_STIFFNESS: f64 = 1e4;

/// The relative stop of a start from the last solve ([`PinnedStart::Previous`]), in units of
/// [`RefineOptions::tolerance`].
pub const WARM_TOLERANCE_FACTOR: f64 = 10.0;

/// What a pinned chart's refinement may reuse from the last one (the same chart, other targets).
#[derive(Clone, Copy, Default)]
pub(crate) struct Reuse<'a> {
    /// Keeps the chart's global-step system for the next call.
    pub cache: Option<&'a StepCache>,
    /// Where given and fold-free (and overlap-free where overlaps are prevented), the start
    /// instead, refined with the kept factor first ([`SlimOptions::warm`]).
    pub previous: Option<&'a [[f64; 2]]>,
    /// `previous` is the last refinement's own output for the same targets, cut short by its
    /// deadline, and this call continues it ([`SlimOptions::resume`]).
    pub resume: bool,
    /// `previous` is known to be fold-free and overlap-free (a continued refinement that ran
    /// with the scaffold): not checked again.
    pub previous_checked: bool,
    /// Return unconverged before the first iteration that would end past this instant
    /// ([`SlimOptions::deadline`]).
    pub deadline: Option<std::time::Instant>,
}

/// Where the refinement of a pinned chart started.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PinnedStart {
    /// The paper's constrained map (fold-free and overlap-free).
    Constrained,
    /// The free map moved onto the pins by a similarity (the constrained map folded or
    /// overlapped).
    FreeMoved,
    /// The last solve's refined map moved by the change of the constrained map since then
    /// (`Prepared::solve_following`): fold-free and overlap-free, and close to the new
    /// optimum for a small change of the targets.
    Previous,
}

/// What the refinement of a pinned chart did.
#[derive(Clone, Debug, PartialEq)]
pub struct PinnedRefinement {
    /// Where it started.
    pub start: PinnedStart,
    /// Accepted iterations.
    pub iterations: usize,
    /// Whether it ran with the scaffold (its start was overlap-free).
    pub overlaps_prevented: bool,
    /// Whether the refinement stopped by its own test; false where its iteration limit or the
    /// deadline cut it short.
    pub converged: bool,
    /// The deadline of [`super::Prepared::solve_following_until`] cut it short: a
    /// [`super::Prepared::solve_following`] (or `_until`) of the same targets continues it
    /// from this map.
    pub cut_short: bool,
}

/// Refines the constrained chart map `uv` (chart vertices, the user's UV units) in place; the
/// constraints are `rows` (w the user's relative weight: μ_r is applied here). Pins (a vertex
/// with a row along u and one along v of the same weight) give the similarity of the scale
/// and of the moved-free-map start; with fewer than 2 pins the scale is the constrained map's
/// (its UV area over the surface area), and it must be the start. Leaves `uv` as it was and
/// returns an error where no fold-free start exists or the refinement fails. `reuse` carries
/// what the chart's last refinement left ([`Reuse`]).
pub(crate) fn refine_constrained(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    free: &[[f64; 2]],
    rows: &[SoftRow],
    uv: &mut [[f64; 2]],
    options: &RefineOptions,
    reuse: Reuse<'_>,
) -> Result<PinnedRefinement, Error> {
    let Reuse {
        cache,
        previous,
        resume,
        previous_checked,
        deadline,
    } = reuse;
    let pins = pins_of(rows);
    let f: Vec<[f64; 2]> = pins.iter().map(|p| free[p.0 as usize]).collect();
    let t: Vec<[f64; 2]> = pins.iter().map(|p| p.1).collect();
    let w: Vec<f64> = pins.iter().map(|p| p.2).collect();
    let sim = if pins.len() >= 2 {
        Similarity::fit(&f, &t, &w)
    } else {
        None
    };
    let area: f64 = triangles
        .iter()
        .map(|t| triangle_area_3d(t.map(|v| positions[v as usize])))
        .sum();
    let sigma = match &sim {
        Some(sim) => sim.a[0].hypot(sim.a[1]),
        None => {
            let uv_area: f64 = triangles
                .iter()
                .map(|t| signed_area_uv(t.map(|v| uv[v as usize])).abs())
                .sum();
            (uv_area / area).sqrt()
        }
    };
    if !(sigma > 0.0 && sigma.is_finite()) {
        return Err(Error::Numerical(format!(
            "the pins ask for a map of scale {sigma} of the free one"
        )));
    }
    let valid = |m: &[[f64; 2]]| {
        let d = distortion(positions, triangles, m, triangles);
        d.flipped == 0 && d.zero_area == 0
    };
    let near = |m: &[[f64; 2]]| valid(m) && (!options.prevent_overlaps || injective(m, triangles));
    let (mut candidate, start) = if let Some(previous) =
        previous.filter(|p| previous_checked || near(p))
    {
        (previous.to_vec(), PinnedStart::Previous)
    } else if near(uv) {
        (uv.to_vec(), PinnedStart::Constrained)
    } else {
        let Some(sim) = sim else {
            return Err(Error::Numerical(
                "the constrained map folds and fewer than 2 pins fit the free map onto it".into(),
            ));
        };
        let moved: Vec<[f64; 2]> = free.iter().map(|&p| sim.apply(p)).collect();
        if !valid(&moved) {
            return Err(Error::Numerical(
                "neither the constrained nor the free map is fold-free".into(),
            ));
        }
        (moved, PinnedStart::FreeMoved)
    };
    // μ_r = PIN_STIFFNESS · A / (N ℓ²) does not depend on the scale σ: measured unscaled.
    let edges: Vec<f64> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .map(|(a, b)| norm3(sub3(positions[a as usize], positions[b as usize])))
        .collect();
    let mean_edge = edges.iter().sum::<f64>() / edges.len().max(1) as f64;
    let mu = PIN_STIFFNESS * area / (positions.len() as f64 * mean_edge * mean_edge);
    let rows: Vec<SoftRow> = rows.iter().map(|r| SoftRow { w: mu * r.w, ..*r }).collect();
    // The constrained start was checked above; the moved free map is injective where the
    // free map is.
    let prevent = options.prevent_overlaps
        && (start != PinnedStart::FreeMoved || injective(&candidate, triangles));
    let scaled: Vec<[f64; 3]> = positions
        .iter()
        .map(|p| [p[0] * sigma, p[1] * sigma, p[2] * sigma])
        .collect();
    let slim = SlimOptions {
        energy: Energy::SymmetricDirichlet,
        max_iterations: options.max_iterations,
        // From the last solve's minimum, moved: the steps that remain gain little, and a drag
        // wants the map back soon (docs/editor.md, "Latency").
        tolerance: if start == PinnedStart::Previous {
            WARM_TOLERANCE_FACTOR * options.tolerance
        } else {
            options.tolerance
        },
        refresh_every: 1,
        stop_lagged: false,
        newton_below: 1e-2,
        excess_tolerance: 0.0,
        // Pins and segments only: the isotropic step. A line's one-row penalty in it is only
        // bounded, and slowed it down (docs/constraints.md).
        isotropic: soft_rows_isotropic(&rows),
        isotropic_until: 0.0,
        prevent_overlaps: prevent,
        warm: start == PinnedStart::Previous,
        resume: resume && start == PinnedStart::Previous,
        deadline,
    };
    let outcome =
        minimize_with_targets_cached(&scaled, triangles, &mut candidate, &slim, &rows, cache)?;
    if !valid(&candidate) {
        return Err(Error::Numerical(
            "the refined constrained map has flipped or zero-area triangles".into(),
        ));
    }
    uv.copy_from_slice(&candidate);
    Ok(PinnedRefinement {
        start,
        iterations: outcome.iterations,
        overlaps_prevented: prevent,
        converged: outcome.converged,
        cut_short: outcome.deadline_reached,
    })
}

/// The pins among `rows`: (vertex, target, weight) where a vertex has one row along u and one
/// along v of the same weight.
fn pins_of(rows: &[SoftRow]) -> Vec<(u32, [f64; 2], f64)> {
    let mut u: std::collections::HashMap<u32, (f64, f64)> = Default::default();
    for r in rows.iter().filter(|r| r.a == [1.0, 0.0]) {
        u.insert(r.vertex, (r.d, r.w));
    }
    rows.iter()
        .filter(|r| r.a == [0.0, 1.0])
        .filter_map(|r| {
            let &(du, wu) = u.get(&r.vertex)?;
            (wu == r.w).then_some((r.vertex, [du, r.d], r.w))
        })
        .collect()
}
