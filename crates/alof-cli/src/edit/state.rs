//! The editor's state: the mesh, its charts (built once), the current constraints with their
//! prepared solve, the current UVs and their metrics.
//!
//! A solve either reuses the prepared basis (the constraint *structure* is unchanged: same
//! pinned vertices, weights and line directions, only targets and offsets moved: the drag,
//! O(sN), no factorization) or prepares a new one (a numeric factorization per constrained
//! chart). Nothing of the state changes unless the whole solve succeeds.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use alof::constraints::{
    ConstraintError, ConstraintFile, ConstraintOptions, Constraints, Parameterizer, Prepared,
    write_constraints,
};
use alof::io::RawMesh;
use alof::metrics::{LiveFigures, LiveMetrics};

/// At most this many pinned vertices (points plus the vertices of segments): each one is a
/// basis vector of N numbers (8·N bytes), so the bound keeps a request from asking for
/// gigabytes.
pub const MAX_PINNED: usize = 256;
/// At most this many line constraints.
pub const MAX_LINES: usize = 64;
/// At most this many segment constraints.
pub const MAX_SEGMENTS: usize = 64;
use crate::args::REFINE_BUDGET_MS;

/// Where Save writes, fixed on the command line (never taken from a request).
#[derive(Clone, Debug)]
pub struct SavePaths {
    /// The OBJ with UVs.
    pub obj: PathBuf,
    /// The constraints file (schema version 1).
    pub constraints: PathBuf,
}

/// Why a solve or a save was refused or failed.
#[derive(Debug)]
pub enum StateError {
    /// The request asks for something the mesh or the method cannot do (bad vertex, nearly
    /// collinear pins, too many constraints): the client's fault.
    Refused(String),
    /// An internal failure (numerical, or a file that could not be written).
    Failed(String),
}

impl StateError {
    fn from_constraints(e: ConstraintError) -> StateError {
        if e.is_bad_input() {
            StateError::Refused(e.to_string())
        } else {
            StateError::Failed(e.to_string())
        }
    }
}

/// What one solve did.
#[derive(Clone, Debug)]
pub struct SolveOutcome {
    /// True when the structure changed and a new factorization was prepared.
    pub prepared: bool,
    /// Time to prepare (zero for a drag).
    pub prepare_time: Duration,
    /// Time of the basis update (`Prepared::update_uv`).
    pub solve_time: Duration,
    /// Time of the refinement (`Prepared::solve`), where asked for.
    pub refine_time: Option<Duration>,
    /// The refinement budget ([`Session::set_refine_budget`]) cut the refinement short: the
    /// same request again continues it.
    pub refine_pending: bool,
    /// Time of the metrics.
    pub metrics_time: Duration,
}

/// The editor's session over one mesh.
pub struct Session<'p> {
    raw: &'p RawMesh,
    param: &'p Parameterizer,
    name: String,
    paths: SavePaths,
    prepared: Prepared<'p>,
    /// The constraints the current UVs solve (same structure as `prepared`'s).
    current: Constraints,
    mu: f64,
    uv: Vec<[f64; 2]>,
    /// The cleaned triangles that have UVs (all but those of skipped closed components),
    /// prepared for the live metrics.
    live: LiveMetrics,
    metrics: LiveFigures,
    warnings: Vec<String>,
    revision: u64,
    /// How long one reply may refine ([`Session::set_refine_budget`]).
    refine_budget: Option<Duration>,
}

impl<'p> Session<'p> {
    /// Prepares and solves `constraints` (the starting state) on `param`.
    pub fn new(
        raw: &'p RawMesh,
        param: &'p Parameterizer,
        name: String,
        paths: SavePaths,
        constraints: Constraints,
        mu: f64,
    ) -> Result<Session<'p>, StateError> {
        check_limits(&constraints)?;
        let options = constraint_options(mu)?;
        let prepared = param
            .prepare(&constraints, &options)
            .map_err(StateError::from_constraints)?;
        let mesh = &param.clean_mesh().mesh;
        let mut uv = vec![[f64::NAN; 2]; mesh.n_vertices()];
        prepared
            .update_uv(&constraints, &mut uv)
            .map_err(StateError::from_constraints)?;
        let has_uv = param_triangle_has_uv(param, &uv);
        let kept: Vec<[u32; 3]> = mesh
            .triangles
            .iter()
            .zip(&has_uv)
            .filter(|(_, h)| **h)
            .map(|(t, _)| *t)
            .collect();
        let live = LiveMetrics::new(&mesh.positions, &kept);
        let metrics = live.evaluate(&uv);
        let warnings = prepared
            .warnings()
            .iter()
            .map(ToString::to_string)
            .collect();
        Ok(Session {
            raw,
            param,
            name,
            paths,
            prepared,
            current: constraints,
            mu,
            uv,
            live,
            metrics,
            warnings,
            revision: 0,
            refine_budget: Some(Duration::from_millis(REFINE_BUDGET_MS)),
        })
    }

    /// How long the refinement of one [`Session::solve`] may run before the map is returned,
    /// unconverged ([`SolveOutcome::refine_pending`]; the same request again continues it);
    /// `None`: until it converges. [`REFINE_BUDGET_MS`] by default.
    pub fn set_refine_budget(&mut self, budget: Option<Duration>) {
        self.refine_budget = budget;
    }

    /// The input mesh as read.
    pub fn raw(&self) -> &RawMesh {
        self.raw
    }

    /// The charts and the cleaned mesh.
    pub fn parameterizer(&self) -> &Parameterizer {
        self.param
    }

    /// The mesh's name (its path as given).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Where Save writes.
    pub fn paths(&self) -> &SavePaths {
        &self.paths
    }

    /// The current μ factor.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// One UV per cleaned vertex (NaN for skipped closed components).
    pub fn uv(&self) -> &[[f64; 2]] {
        &self.uv
    }

    /// L², L∞ and fold counts of the current map.
    pub fn metrics(&self) -> &LiveFigures {
        &self.metrics
    }

    /// Warnings of the current prepared constraints (nearly collinear pins, …).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Counts successful solves: 0 at the start, +1 per solve.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Solves for `constraints` with μ factor `mu` (the current one if `None`): reuses the
    /// prepared basis when only targets and offsets changed, prepares otherwise. On any error
    /// the state is left as it was.
    ///
    /// With `refine`, the map is then refined (fold-free and overlap-free) instead of left as
    /// the paper's constrained solve (the live update during a drag): from the last refined
    /// map where only the targets moved ([`alof::constraints::Prepared::solve_following`]),
    /// which agrees with the map `save` writes ([`alof::constraints::Prepared::solve`], from
    /// scratch) up to the refinement's tolerance. The refinement returns once the budget
    /// ([`Session::set_refine_budget`]) is spent
    /// ([`alof::constraints::Prepared::solve_following_until`]); the same constraints again
    /// continue it, and return the finished map as it is.
    pub fn solve(
        &mut self,
        constraints: Constraints,
        mu: Option<f64>,
        refine: bool,
    ) -> Result<SolveOutcome, StateError> {
        // The refinement budget counts from here: a reply that prepared first refines less.
        let began = Instant::now();
        check_limits(&constraints)?;
        let mu = mu.unwrap_or(self.mu);
        let same = mu == self.mu
            && self
                .prepared
                .constraints()
                .same_structure(&constraints)
                .is_ok();
        let mut fresh = None;
        let mut prepare_time = Duration::ZERO;
        // A drag: the targets must pass the checks preparing would apply (no collapse onto a
        // line or a point), which `update_uv` leaves out.
        let mut drag_warnings = None;
        if same {
            drag_warnings = Some(
                self.prepared
                    .check_targets(&constraints)
                    .map_err(StateError::from_constraints)?,
            );
        } else {
            let options = constraint_options(mu)?;
            let start = Instant::now();
            fresh = Some(
                self.param
                    .prepare(&constraints, &options)
                    .map_err(StateError::from_constraints)?,
            );
            prepare_time = start.elapsed();
        }
        let prepared = fresh.as_ref().unwrap_or(&self.prepared);
        let start = Instant::now();
        let mut uv = vec![[f64::NAN; 2]; self.uv.len()];
        prepared
            .update_uv(&constraints, &mut uv)
            .map_err(StateError::from_constraints)?;
        let solve_time = start.elapsed();
        let mut refine_time = None;
        let mut refine_pending = false;
        if refine {
            let start = Instant::now();
            let map = match self.refine_budget {
                Some(budget) => prepared.solve_following_until(&constraints, began + budget),
                None => prepared.solve_following(&constraints),
            }
            .map_err(StateError::from_constraints)?;
            refine_pending = map.refinement_cut_short();
            uv = map.uv;
            refine_time = Some(start.elapsed());
        }
        let start = Instant::now();
        let metrics = self.live.evaluate(&uv);
        let metrics_time = start.elapsed();
        // Everything succeeded: commit.
        if let Some(p) = fresh {
            self.warnings = p.warnings().iter().map(ToString::to_string).collect();
            self.prepared = p;
        } else if let Some(w) = drag_warnings {
            // Preparing's own warnings that do not depend on the targets stay.
            let mut all: Vec<String> = self
                .prepared
                .warnings()
                .iter()
                .filter(|x| !x.depends_on_targets())
                .map(ToString::to_string)
                .collect();
            all.extend(w.iter().map(ToString::to_string));
            self.warnings = all;
        }
        self.uv = uv;
        self.current = constraints;
        self.mu = mu;
        self.metrics = metrics;
        self.revision += 1;
        Ok(SolveOutcome {
            prepared: !same,
            prepare_time,
            solve_time,
            refine_time,
            refine_pending,
            metrics_time,
        })
    }

    /// The current constraints as a version-1 constraints file (what Save writes).
    pub fn constraints_file(&self) -> String {
        write_constraints(&ConstraintFile {
            constraints: self.current.clone(),
            mu: Some(self.mu),
        })
    }

    /// Writes the OBJ and the constraints file, each atomically, to the paths of the command
    /// line. The OBJ's map is refined from scratch ([`alof::constraints::Prepared::solve`]), so
    /// that `alof flatten MESH --constraints FILE.json` with the same options reads the file
    /// back to the same map; it agrees with the refined map on screen (refined from the last
    /// one) up to the refinement's tolerance.
    pub fn save(&self) -> Result<(), StateError> {
        let map = self
            .prepared
            .solve(&self.current)
            .map_err(StateError::from_constraints)?;
        let result = self.param.to_parameterization(&map);
        crate::solve::write_result(self.raw, &result, &self.name, &self.paths.obj)
            .map_err(|e| StateError::Failed(format!("{e:#}")))?;
        let text = self.constraints_file();
        alof::io::write_atomic(&self.paths.constraints, |w| w.write_all(text.as_bytes()))
            .map_err(|e| StateError::Failed(e.to_string()))?;
        Ok(())
    }
}

/// Per cleaned triangle: whether all its corners have (finite) UVs.
fn param_triangle_has_uv(param: &Parameterizer, uv: &[[f64; 2]]) -> Vec<bool> {
    param
        .clean_mesh()
        .mesh
        .triangles
        .iter()
        .map(|t| t.iter().all(|&v| uv[v as usize][0].is_finite()))
        .collect()
}

fn constraint_options(mu: f64) -> Result<ConstraintOptions, StateError> {
    let options = ConstraintOptions::default().with_mu(mu);
    options
        .validate()
        .map_err(|e| StateError::Refused(e.to_string()))?;
    Ok(options)
}

/// Refuses more than [`MAX_PINNED`] pinned vertices, [`MAX_LINES`] lines or
/// [`MAX_SEGMENTS`] segments.
fn check_limits(c: &Constraints) -> Result<(), StateError> {
    let pinned = c.points.len() + c.segments.iter().map(|s| s.vertices.len()).sum::<usize>();
    for (what, n, max) in [
        (
            "pinned vertices (points and segment vertices)",
            pinned,
            MAX_PINNED,
        ),
        ("lines", c.lines.len(), MAX_LINES),
        ("segments", c.segments.len(), MAX_SEGMENTS),
    ] {
        if n > max {
            return Err(StateError::Refused(format!(
                "{n} {what}: the editor takes at most {max}"
            )));
        }
    }
    Ok(())
}
