//! One chart (connected component) ready for constrained solves: its alignment matrix B, the
//! symbolic analysis of B's pattern, and its free solution.

use std::sync::OnceLock;

use faer::sparse::SparseColMat;

use crate::Error;
use crate::align::factor::{FillOrdering, Symbolic};
use crate::align::sparse::mean_diagonal;
use crate::mesh::TriMesh;
use crate::pipeline::ChartReport;

/// A chart with everything a constrained solve needs that does not depend on the constraints.
///
/// B is N×N (N = the chart's vertices), symmetric positive semi-definite, in the storage that
/// [`crate::align::assemble::assemble`] returns (at least the lower triangle, rows sorted, every
/// diagonal entry stored; only entries with row ≥ column are read here). Its diagonal is in
/// area units (ω_i, the area of the flattened 1-ring, summed over the patches holding the
/// vertex); [`ChartSystem::mean_diag`] is the scale μ² is measured against.
#[derive(Debug)]
pub struct ChartSystem {
    mesh: TriMesh,
    b: SparseColMat<u32, f64>,
    mean_diag: f64,
    free_uv: Vec<[f64; 2]>,
    report: ChartReport,
    symbolic: OnceLock<Symbolic>,
}

impl ChartSystem {
    /// A chart of the pipeline with its free map (the eigen solution in surface units,
    /// aspect-corrected and refined as the options asked, centred at the origin) and its B
    /// (Eq. 8).
    ///
    /// Fails with [`Error::Numerical`] where B's mean diagonal is not positive and finite.
    pub(crate) fn new(
        mesh: TriMesh,
        free_uv: Vec<[f64; 2]>,
        b: SparseColMat<u32, f64>,
        report: ChartReport,
    ) -> Result<ChartSystem, Error> {
        let mean_diag = mean_diagonal(&b);
        if !(mean_diag > 0.0 && mean_diag.is_finite()) {
            return Err(Error::Numerical(format!(
                "the alignment matrix has mean diagonal {mean_diag}: every patch is degenerate"
            )));
        }
        Ok(ChartSystem {
            mesh,
            b,
            mean_diag,
            free_uv,
            report,
            symbolic: OnceLock::new(),
        })
    }

    /// The chart's mesh (local vertex numbering).
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// Number of vertices N.
    pub fn n_vertices(&self) -> usize {
        self.mesh.n_vertices()
    }

    /// The alignment matrix B (Eq. 8).
    pub fn b(&self) -> &SparseColMat<u32, f64> {
        &self.b
    }

    /// Mean of diag(B) (area units).
    pub fn mean_diag(&self) -> f64 {
        self.mean_diag
    }

    /// The free solution (surface units, centred at the origin, counter-clockwise).
    pub fn free_uv(&self) -> &[[f64; 2]] {
        &self.free_uv
    }

    /// The free solve's report (eigenvalues, distortion of the free map, …).
    pub fn report(&self) -> &ChartReport {
        &self.report
    }

    /// The symbolic Cholesky analysis of B's pattern, computed on first use and shared by
    /// every [`super::PreparedPins`] of this chart (K = B + μ² Σ w e eᵀ only changes the
    /// diagonal, which B always stores, so K has B's pattern).
    pub fn symbolic(&self) -> Result<&Symbolic, Error> {
        if let Some(s) = self.symbolic.get() {
            return Ok(s);
        }
        let s = Symbolic::analyze_with(&self.b, FillOrdering::Best(&self.mesh.positions))?;
        Ok(self.symbolic.get_or_init(|| s))
    }
}
