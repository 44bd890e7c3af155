//! The spectral problem of §3.3 (Eqs. 5–7) as the solvers see it: the options, which solver
//! runs ([`Solver`]), and what a solve returns ([`Spectrum`]). The direct solver
//! ([`super::eigen`]) and the multilevel one ([`super::multilevel`]) both build on these types.

use std::time::Duration;

use faer::Par;

use super::factor::OrderingKind;

/// Options of the eigen solve, every field with its default.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct EigenOptions {
    /// Krylov block size (default 2; at least 2).
    pub block_size: usize,
    /// Maximum block steps before giving up with `Error::EigenNotConverged` (default 40).
    pub max_steps: usize,
    /// Relative Lanczos residual ‖Ay − θy‖/θ at which a pair counts as converged (default 1e-10).
    pub tolerance: f64,
    /// Shift δ relative to mean(diag B) (default 1e-12).
    pub shift: f64,
    /// Matrices with at most this many rows are solved densely (default 300).
    pub dense_below: usize,
    /// Seed of the deterministic random start block (default 0x5eed).
    pub seed: u64,
    /// Parallelism of the numeric factorization; `None` (default) picks it by size (see
    /// `align::factor::parallelism`: sequential below 500k vertices, all cores above).
    pub par: Option<Par>,
    /// Which solver the pipeline uses (default [`Solver::Auto`]).
    pub solver: Solver,
    /// Options of the multilevel solver.
    pub multilevel: MultilevelOptions,
}

/// The eigen solver the pipeline runs on a chart.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Solver {
    /// The multilevel solver from [`MultilevelOptions::from_vertices`]
    /// vertices on, the direct one below.
    #[default]
    Auto,
    /// Shift-invert Lanczos with a sparse Cholesky factor of the fine B (dense when small).
    Direct,
    /// The multilevel solve (LOBPCG with V-cycles), except on charts small enough for the dense
    /// path.
    Multilevel,
}

impl Solver {
    /// Whether a chart of `n` vertices is solved by the multilevel path.
    pub fn multilevel_for(self, n: usize, options: &EigenOptions) -> bool {
        let dense = n
            <= options
                .dense_below
                .max(options.block_size * (options.max_steps + 1) + 2);
        match self {
            Solver::Direct => false,
            Solver::Multilevel => !dense,
            Solver::Auto => !dense && n >= options.multilevel.from_vertices,
        }
    }
}

impl Default for EigenOptions {
    fn default() -> Self {
        EigenOptions {
            block_size: 2,
            max_steps: 40,
            tolerance: 1e-10,
            shift: 1e-12,
            dense_below: 300,
            seed: 0x5eed,
            par: None,
            solver: Solver::Auto,
            multilevel: MultilevelOptions::default(),
        }
    }
}

/// How the spectrum was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EigenMethod {
    /// Dense symmetric eigendecomposition (small matrices).
    Dense,
    /// Shift-invert block Lanczos with a sparse Cholesky factor.
    ShiftInvertLanczos,
    /// The multilevel solve of `crate::align::multilevel` (LOBPCG with V-cycles).
    Multilevel,
}

/// The two wanted eigenpairs of B and how they were obtained.
#[derive(Clone, Debug)]
pub struct Spectrum {
    /// Unit eigenvectors, orthogonal to each other and to 𝟏; `vectors[0]` belongs to the smaller
    /// eigenvalue (λ₂), `vectors[1]` to λ₃.
    pub vectors: [Vec<f64>; 2],
    /// λ₂ ≤ λ₃ as Rayleigh quotients yᵀ B y.
    pub eigenvalues: [f64; 2],
    /// Estimate of λ₄ (the gap to the unwanted spectrum), where known.
    pub next_eigenvalue: Option<f64>,
    /// True residuals ‖B y − λ y‖ of both pairs.
    pub residuals: [f64; 2],
    /// Block steps taken (0 for the dense path).
    pub steps: usize,
    /// Linear solves with the factor (right-hand sides).
    pub solves: usize,
    /// Which method ran.
    pub method: EigenMethod,
    /// The absolute shift δ used.
    pub shift: f64,
    /// Stored values of the Cholesky factor (0 for the dense path).
    pub factor_nnz: usize,
    /// The factor's fill-reducing ordering (`None` for the dense path).
    pub ordering: Option<OrderingKind>,
    /// Time of the symbolic analysis.
    pub time_symbolic: Duration,
    /// Time of the numeric factorization.
    pub time_numeric: Duration,
    /// Time of the Krylov iteration (or the dense solve).
    pub time_iterate: Duration,
    /// Vertex counts of the multilevel hierarchy, finest first (empty for the direct paths).
    pub levels: Vec<usize>,
    /// LOBPCG iterations per level, finest first (empty for the direct paths).
    pub level_iterations: Vec<usize>,
    /// The multilevel solve's estimate of the angle between its subspace and the wanted
    /// eigenvectors' (`None` for the direct paths, whose residual tolerance is far tighter).
    pub subspace_estimate: Option<f64>,
    /// Whether the multilevel solve was tried first and did not converge (then the direct
    /// solve ran and these figures are its).
    pub multilevel_fell_back: bool,
    /// Whether the multilevel solve stopped before its finest level because the caller's test
    /// found the map of the prolonged coarse eigenvectors not worth finishing (the pipeline's:
    /// it folds, or it is a start as good for the refinement that replaces the paper's map
    /// anyway): `vectors`, `eigenvalues` and `residuals` are then the prolonged vectors' on the
    /// fine B.
    pub fine_skipped: bool,
}

/// Options of the multilevel solve, every field with its default.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct MultilevelOptions {
    /// Charts with at least this many vertices use the multilevel solve in the pipeline
    /// (default 150,000); below it the direct solve, since curved charts of that size often do
    /// not converge and a failed attempt costs its time (docs/method.md, "The eigen solver").
    pub from_vertices: usize,
    /// Coarsen until a level has at most this many vertices (default 16,000).
    pub coarsest: usize,
    /// Coarse vertices are more than this many edges apart (default 1: about 4× fewer
    /// vertices per level). With 2 (about 9× fewer) the fine iteration crept without
    /// converging on curved real meshes, where the interpolation reproduces the wanted
    /// vectors only to second order in the coarse spacing; on a nearly flat disk 2 was faster
    /// (docs/method.md, "The eigen solver").
    pub radius: usize,
    /// Coarse vertices each fine vertex is interpolated from (default 4).
    pub support: usize,
    /// Chebyshev smoothing degree per half-cycle (default 2).
    pub degree: usize,
    /// The smoother damps the band [λ_max/alpha, λ_max] of D⁻¹B (default 16).
    pub alpha: f64,
    /// Vectors in the block: the 2 wanted plus guards (default 3; at most 4).
    pub block: usize,
    /// Subspace accuracy on the finest level (default 1e-5).
    pub tolerance: f64,
    /// Subspace accuracy on the intermediate levels (default 1e-4).
    pub coarse_tolerance: f64,
    /// Iterations per level before `Error::EigenNotConverged` (default 40).
    pub max_iterations: usize,
}

impl Default for MultilevelOptions {
    fn default() -> Self {
        MultilevelOptions {
            from_vertices: 150_000,
            coarsest: 16_000,
            radius: 1,
            support: 4,
            degree: 2,
            alpha: 16.0,
            block: 3,
            tolerance: 1e-5,
            coarse_tolerance: 1e-4,
            max_iterations: 40,
        }
    }
}
