//! The error type of the renderers.

/// Why a picture could not be drawn.
///
/// Everything but [`RenderError::Png`] is the input's or the caller's fault
/// ([`RenderError::is_bad_input`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// `triangles` and `uv_triangles` differ in length.
    #[error(
        "{triangles} triangles but {uv_triangles} UV triangles: one UV triangle per triangle is needed"
    )]
    LengthMismatch {
        /// 3D triangles.
        triangles: usize,
        /// UV triangles.
        uv_triangles: usize,
    },
    /// A triangle names a vertex that does not exist.
    #[error("triangle {triangle} uses vertex {index}, but there are only {count} vertices")]
    VertexIndex {
        /// 0-based triangle.
        triangle: usize,
        /// The offending 0-based vertex index.
        index: u32,
        /// Number of vertices.
        count: usize,
    },
    /// A UV triangle names a texture coordinate that does not exist.
    #[error(
        "triangle {triangle} uses texture coordinate {index}, but there are only {count} of them"
    )]
    UvIndex {
        /// 0-based triangle.
        triangle: usize,
        /// The offending 0-based UV index.
        index: u32,
        /// Number of texture coordinates.
        count: usize,
    },
    /// There is no triangle to draw.
    #[error("nothing to draw: {0}")]
    NothingToDraw(String),
    /// The UV coordinates that can be drawn span no area (all on one point or one line), or
    /// their extent overflows.
    #[error(
        "the UV layout cannot be drawn: its bounding box is {width} × {height} UV units (all texture coordinates on one point or one line, or too far apart)"
    )]
    DegenerateExtent {
        /// Width of the UV bounding box (UV units).
        width: f64,
        /// Height of the UV bounding box (UV units).
        height: f64,
    },
    /// An option is out of its range.
    #[error("{0}")]
    BadOption(String),
    /// PNG encoding or decoding failed.
    #[error("PNG: {0}")]
    Png(String),
}

impl RenderError {
    /// Whether the error is the input's or the caller's fault (bad mesh, bad option), as
    /// opposed to a failure of the encoder.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, RenderError::Png(_))
    }
}
