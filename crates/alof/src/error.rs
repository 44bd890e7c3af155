//! The library's error type: bad input kept apart from internal (numerical) failures.

/// Everything that can go wrong in alof's library.
///
/// Vertex and face numbers in these errors are the user's: 0-based positions in the input
/// file's own vertex and face lists (see [`crate::mesh::CleanMesh::vertex_origin`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The mesh has no face left to parameterize (after dropping degenerate faces).
    #[error("the mesh has no usable face ({0})")]
    EmptyMesh(String),
    /// The input breaks the [`crate::io::RawMesh`] contract (an index out of range, a face with
    /// fewer than 3 vertices, inconsistent face offsets: only hand-built meshes can, the readers
    /// check it), or is too large for alof's 32-bit indices.
    #[error("malformed input mesh: {reason}")]
    MalformedInput {
        /// What is wrong, naming the input face.
        reason: String,
    },
    /// A vertex position is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate {position:?}")]
    NonFinitePosition {
        /// Input vertex index.
        vertex: u32,
        /// Its coordinates as read.
        position: [f64; 3],
    },
    /// An edge is shared by three or more faces.
    #[error(
        "non-manifold edge between vertices {a} and {b}: shared by {faces} faces \
         (cut such edges apart with `CleanOptions::cut_nonmanifold`, or repair the mesh)"
    )]
    NonManifoldEdge {
        /// Input vertex index of one end.
        a: u32,
        /// Input vertex index of the other end.
        b: u32,
        /// How many faces share it.
        faces: usize,
    },
    /// A component cannot be oriented consistently (Möbius-like).
    #[error(
        "the mesh is not orientable: face {face} cannot be oriented consistently with its neighbours"
    )]
    NonOrientable {
        /// Input face index where the contradiction was found.
        face: u32,
    },
    /// A component has no boundary, so it cannot be flattened without a cut.
    #[error(
        "component {component} ({n_vertices} vertices, {n_triangles} triangles) is closed: it has no \
         boundary; cut it open first (`CutMode::Auto`, the default, does), or drop closed \
         components with `Options::skip_closed`"
    )]
    ClosedComponent {
        /// Component number (in output order).
        component: usize,
        /// Its vertex count.
        n_vertices: usize,
        /// Its triangle count.
        n_triangles: usize,
    },
    /// No valid map was found for a component: after every fallback (Tutte start, untangling,
    /// seams) a chart still has flipped or zero-area UV triangles, so writing it would ship a
    /// map that textures cannot use.
    #[error(
        "component {component} ({n_vertices} vertices, {n_triangles} triangles): no valid map \
         found, {flipped} flipped and {zero_area} zero-area UV triangles remain ({why}); repair or \
         remove the component (near-degenerate or needle triangles are the usual cause), or \
         keep the paper's map as it is with `RefineMode::Off`"
    )]
    DegenerateChart {
        /// Component number (in output order).
        component: usize,
        /// Vertices of the chart.
        n_vertices: usize,
        /// Triangles of the chart.
        n_triangles: usize,
        /// Flipped UV triangles left.
        flipped: usize,
        /// Zero-area UV triangles left.
        zero_area: usize,
        /// What the refinement reported.
        why: String,
    },
    /// The charts of an atlas cannot be packed as asked (a fixed density too high for the
    /// resolution, or too many charts for the resolution and the padding).
    #[error("cannot pack the atlas: {0}")]
    Packing(crate::layout::TexelError),
    /// The mesh violates an invariant that cleaning should have established (internal error).
    #[error("internal error: mesh invariant violated: {0}")]
    Invariant(String),
    /// A sparse factorization failed (internal/numerical error).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// The eigen solver did not converge.
    #[error(
        "the eigen solver did not converge after {iterations} iterations \
         (residuals {residuals:?}, tolerance {tolerance:e})"
    )]
    EigenNotConverged {
        /// Krylov steps taken.
        iterations: usize,
        /// Residual norms ‖Bv − λv‖ of the wanted pairs at the end.
        residuals: Vec<f64>,
        /// The tolerance they had to meet.
        tolerance: f64,
    },
}

impl Error {
    /// True where the error is the input's fault (exit code 1 in the CLI), false for internal
    /// or numerical failures (exit code 2).
    pub fn is_bad_input(&self) -> bool {
        !matches!(
            self,
            Error::Invariant(_) | Error::Numerical(_) | Error::EigenNotConverged { .. }
        )
    }
}
