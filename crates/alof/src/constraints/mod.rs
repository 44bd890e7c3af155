//! Point and line constraints with real-time updates (§4–5 of the paper).
//!
//! # The systems
//!
//! T = [u v]ᵀ (2×N) are a chart's UVs, B (N×N, Eq. 8) its alignment matrix: tr(T B Tᵀ) is the
//! paper's alignment energy ‖T S W‖²_F. Its diagonal is in area units (ω_i, the area of the
//! flattened 1-ring, summed over the patches holding vertex i), so μ² is given relative to
//! mean diag(B): **μ² = `mu` × mean diag(B)**, `mu` = [`DEFAULT_MU`] = 10⁴ unless set.
//!
//! * **Points** (§4, Eq. 9): min tr(T B Tᵀ) + μ² Σ_k w_k ‖c_k − t_{i_k}‖². Normal equations
//!   (Eq. 10): (B + μ² Σ_k w_k e_{i_k} e_{i_k}ᵀ) Tᵀ = μ² Σ_k w_k e_{i_k} c_kᵀ, one N×N SPD
//!   matrix, two right-hand sides (u and v). Solved through the basis G = K⁻¹ μ² E W
//!   (`PreparedPins`): T = Σ_k c_k g_kᵀ.
//! * **General linear constraints** (§5): rows C (m×2N) over x = [u; v] with weights W and
//!   right-hand sides d = D p linear in parameters p: min xᵀ(I₂ ⊗ B)x + μ²‖W^{1/2}(Cx − d)‖²,
//!   i.e. (blockdiag(B, B) + μ² CᵀWC) x = μ² CᵀW d, through G₂ = K₂⁻¹ μ² CᵀWD
//!   (`PreparedLinear`, `LinearRows`). Points, lines and segments are builders of rows:
//!   * a **line** a·t = d (a unit normal, the position along the line free): one row
//!     a_u u_i + a_v v_i = d per vertex; its parameter is d;
//!   * a **segment** P → Q: vertex k of the chain goes to P + s_k (Q − P), s_k its 3D arc
//!     length along the chain over the chain's length; pin rows, parameters P and Q.
//!
//!   When no row couples u and v and the u-rows and v-rows hit the same vertices with the same
//!   weights (points and segments only), K₂ = I₂ ⊗ K: the decoupled N×N path is used (one
//!   factor of half the size, a quarter of the basis memory). Any line puts its chart on the
//!   2N path.
//!
//! # Real-time updates
//!
//! A [`Prepared`] (or, per chart, a `PreparedPins` / `PreparedLinear`) factors K once for
//! a set of constrained vertices, weights and line directions, reusing the symbolic analysis
//! of B's pattern (K only adds to B's diagonal, which B always stores) and solves for the
//! basis with all right-hand sides at once. Moving pins, translating lines (new offsets) and
//! moving segment end points then cost O(sN) and no solve (`PreparedPins::update`); one
//! dragged pin costs O(N) (`PreparedPins::update_changed`). Adding or removing a pin means a
//! new [`Prepared`]: a numeric refactorization with the same symbolic analysis plus a basis
//! solve. Turning a line (a new direction) changes C, hence K₂: `PreparedLinear::refactor`,
//! a numeric factorization of the 2N system (same symbolic analysis) and a basis solve. The
//! times of each are in `BENCHMARKS-constraints.md` (`alof-bench bench-pins`).
//!
//! # What each chart gets
//!
//! Constraints belong to the chart (connected component) of their vertex; a pin on a vertex
//! that cleaning split (a pinched vertex) constrains all its copies. Per chart, with "pins"
//! counted as distinct input vertices carrying a point or segment constraint:
//!
//! * **no constraint**: the free solution (`crate::pipeline::flatten_chart` with the given
//!   options: the paper's eigen map, aspect-corrected, refined where the refinement options
//!   say so). With constrained charts present it is scaled to their texel density
//!   (s = sqrt(UV area / surface area) of the constrained charts) and placed, shelf-packed
//!   with the other free charts, to the right of the constrained charts' bounding box,
//!   bottoms aligned, `chart_gap` apart. Without any constraint the layout is
//!   [`crate::parameterize`]'s (shelf packing, then [0, 1]² unless surface units).
//! * **1 pin**: B + μ² e eᵀ leaves the map free to collapse to the pin (B𝟏 = 0, and on
//!   developable parts the affine functions are null too), so the system is not solved: the
//!   free solution is **translated** so that the pin lands exactly (weighted least squares
//!   over the copies of a split vertex).
//! * **2 pins**: for the same reason the free solution is moved by the **similarity**
//!   (rotation, uniform scale, translation; never a reflection) that puts both pins exactly
//!   where asked. Refused when the two pins lie at one place in the free layout or have one
//!   target (the chart would collapse to a point).
//! * **3+ pins**: the N×N system, after a collinearity check.
//! * **any line**: the 2N system, after the same check on the affine gauge (below).
//!
//! Output UVs are in the user's units: no refit into [0, 1]² once a chart is constrained.
//!
//! # Nearly collinear pins
//!
//! Three pins that are (nearly) collinear in the free layout or in their targets collapse the
//! map onto a line: the affine part of the map is undetermined (flat/developable charts:
//! K singular) or asked to be degenerate. The measure is the **spread** σ_min/σ_max of the
//! weighted centred 2×k matrix of the pins' positions (`spread`: 1 for an equilateral
//! triangle, 0 on a line), for the free positions and for the targets. With lines the
//! measure is the conditioning of the 6 affine functions of the free layout seen through the
//! rows (`gauge`), expressed so that it equals the spread for pins; the target side is the
//! spread of the vertices' images under the affine map the rows ask for.
//!
//! * spread < [`REFUSE_SPREAD`] = 0.05 (free or targets): refused, [`ConstraintError::IllPosed`]
//!   with the figures and advice;
//! * spread < [`WARN_SPREAD`] = 0.15: solved, with a warning.
//!
//! The bounds come from the fold counts of the paper's constrained map against the spread
//! (docs/constraints.md, "Rules per chart"); the test
//! `nearly_collinear_pins_on_the_beetle_are_refused` rebuilds a refused case.
//!
//! # Residuals and μ
//!
//! Every constraint's residual is reported in UV units ([`Residual`]): |t − c| for points and
//! segment vertices, |a·t − d| (unit a) for line vertices, max and RMS over the vertices. The
//! residual falls as 1/μ² (the pin is a spring of stiffness μ² w against the mesh). The
//! default is far into the "hard" regime, where the map's L² no longer changes with μ, and
//! shows no sign of ill-conditioning (measurements: docs/constraints.md, "Residuals and μ").
//!
//! Point constraints on a curved chart pull the pinned vertices out of a map that would rather
//! shrink (shrinking lowers tr(T B Tᵀ)): with few pins, badly placed pins (near holes or the
//! boundary) or targets far from the free layout, expect spikes at the pins and folds; the
//! report counts flipped triangles. The paper's observation, a constrained L² a little above
//! the free one, holds against alof's default free map (docs/constraints.md, "Residuals and
//! μ").

mod chart;
mod error;
mod file;
/// The coupled 2N system of lines and pins (§5) and its basis solutions.
#[cfg(feature = "stages")]
pub mod linear;
#[cfg(not(feature = "stages"))]
#[allow(dead_code, unused_imports)]
pub(crate) mod linear;
/// The decoupled N×N system of point constraints (Eq. 10) and its basis solutions.
#[cfg(feature = "stages")]
pub mod point;
#[cfg(not(feature = "stages"))]
#[allow(dead_code, unused_imports)]
pub(crate) mod point;
mod prepared;
mod refine;
mod spec;
mod warning;

pub use error::ConstraintError;
pub use file::{ConstraintFile, FILE_VERSION, parse_constraints, write_constraints};
pub use prepared::{
    ChartOutcome, ConstrainedMap, ConstrainedParameterization, Method, Parameterizer, Prepared,
    Residual, parameterize_constrained,
};
pub use refine::{PIN_STIFFNESS, PinnedRefinement, PinnedStart};
pub use spec::{
    ConstraintKind, Constraints, LineConstraint, PointConstraint, SegmentConstraint, UnitLine,
};
pub use warning::Warning;

#[cfg(feature = "stages")]
pub use chart::ChartSystem;
#[cfg(feature = "stages")]
pub use linear::{Gauge, LinearRows, PreparedLinear, gauge};
#[cfg(feature = "stages")]
pub use point::{PreparedPins, Similarity, fit_affine, spread};
#[cfg(feature = "stages")]
pub use spec::validate_values;

/// Default μ² as a multiple of mean diag(B) (see the module docs for the residuals it gives).
pub const DEFAULT_MU: f64 = 1e4;
/// Default spread (σ_min/σ_max) below which constraints are refused (the measurements behind
/// it: docs/constraints.md, "Rules per chart").
pub const REFUSE_SPREAD: f64 = 0.05;
/// Default spread below which a warning is given.
pub const WARN_SPREAD: f64 = 0.15;

/// Options of a constrained solve, every field with its default.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct ConstraintOptions {
    /// μ² as a multiple of mean diag(B) (default [`DEFAULT_MU`]).
    pub mu: f64,
    /// Refuse below this spread (default [`REFUSE_SPREAD`]).
    pub refuse_spread: f64,
    /// Warn below this spread (default [`WARN_SPREAD`]).
    pub warn_spread: f64,
}

impl Default for ConstraintOptions {
    fn default() -> Self {
        ConstraintOptions {
            mu: DEFAULT_MU,
            refuse_spread: REFUSE_SPREAD,
            warn_spread: WARN_SPREAD,
        }
    }
}

impl ConstraintOptions {
    /// Sets [`ConstraintOptions::mu`].
    pub fn with_mu(mut self, mu: f64) -> Self {
        self.mu = mu;
        self
    }

    /// Sets both spread thresholds.
    pub fn with_spread_thresholds(mut self, refuse: f64, warn: f64) -> Self {
        self.refuse_spread = refuse;
        self.warn_spread = warn;
        self
    }

    /// Checks that μ is a finite number > 0 and the thresholds are in [0, 1].
    pub fn validate(&self) -> Result<(), ConstraintError> {
        if !(self.mu.is_finite() && self.mu > 0.0) {
            return Err(ConstraintError::BadValue {
                constraint: "mu".into(),
                reason: format!(
                    "μ factor {} must be a finite number > 0 (μ² = factor × mean diag B)",
                    self.mu
                ),
            });
        }
        for (name, t) in [("refuse", self.refuse_spread), ("warn", self.warn_spread)] {
            if !(0.0..=1.0).contains(&t) {
                return Err(ConstraintError::BadValue {
                    constraint: format!("{name} spread threshold"),
                    reason: format!("{t} must lie in [0, 1]"),
                });
            }
        }
        Ok(())
    }
}
