//! The input of the renderers: 3D triangles with per-corner UV triangles.

use crate::error::RenderError;

/// A triangle mesh with a UV map, checked: every index is in range.
///
/// Triangle `t` has 3D corners `positions[triangles[t][k]]` and UV corners
/// `uv[uv_triangles[t][k]]`, k = 0, 1, 2, so a vertex can have different UVs in different
/// triangles (seams) and a map can have several charts. UVs may be non-finite (such triangles
/// are left out of the layout and drawn grey in the checker views). Positions are in the
/// input's units, UVs in UV units.
#[derive(Clone, Copy, Debug)]
pub struct UvMesh<'a> {
    positions: &'a [[f64; 3]],
    triangles: &'a [[u32; 3]],
    uv: &'a [[f64; 2]],
    uv_triangles: &'a [[u32; 3]],
}

impl<'a> UvMesh<'a> {
    /// Checks that `triangles` and `uv_triangles` have the same length and that every index is
    /// in range; errors name the first offending triangle.
    pub fn new(
        positions: &'a [[f64; 3]],
        triangles: &'a [[u32; 3]],
        uv: &'a [[f64; 2]],
        uv_triangles: &'a [[u32; 3]],
    ) -> Result<UvMesh<'a>, RenderError> {
        if triangles.len() != uv_triangles.len() {
            return Err(RenderError::LengthMismatch {
                triangles: triangles.len(),
                uv_triangles: uv_triangles.len(),
            });
        }
        for (t, (tri, uv_tri)) in triangles.iter().zip(uv_triangles).enumerate() {
            if let Some(&index) = tri.iter().find(|&&i| i as usize >= positions.len()) {
                return Err(RenderError::VertexIndex {
                    triangle: t,
                    index,
                    count: positions.len(),
                });
            }
            if let Some(&index) = uv_tri.iter().find(|&&i| i as usize >= uv.len()) {
                return Err(RenderError::UvIndex {
                    triangle: t,
                    index,
                    count: uv.len(),
                });
            }
        }
        Ok(UvMesh {
            positions,
            triangles,
            uv,
            uv_triangles,
        })
    }

    /// Vertex positions (input units).
    pub fn positions(&self) -> &'a [[f64; 3]] {
        self.positions
    }

    /// Triangles, indices into [`UvMesh::positions`].
    pub fn triangles(&self) -> &'a [[u32; 3]] {
        self.triangles
    }

    /// Texture coordinates (UV units).
    pub fn uv(&self) -> &'a [[f64; 2]] {
        self.uv
    }

    /// UV triangles, indices into [`UvMesh::uv`], one per triangle.
    pub fn uv_triangles(&self) -> &'a [[u32; 3]] {
        self.uv_triangles
    }

    /// Number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.triangles.len()
    }

    /// The three UV corners of triangle `t`.
    pub fn uv_corners(&self, t: usize) -> [[f64; 2]; 3] {
        self.uv_triangles[t].map(|i| self.uv[i as usize])
    }

    /// The three 3D corners of triangle `t`.
    pub fn corners(&self, t: usize) -> [[f64; 3]; 3] {
        self.triangles[t].map(|i| self.positions[i as usize])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_indices_are_errors_naming_the_triangle() {
        let p = [[0.0; 3]; 3];
        let uv = [[0.0; 2]; 3];
        let good = [[0, 1, 2]];
        let bad = [[0, 1, 2], [0, 1, 3]];
        assert!(UvMesh::new(&p, &good, &uv, &good).is_ok());
        let e = UvMesh::new(&p, &bad, &uv, &[[0, 1, 2], [0, 1, 2]]).unwrap_err();
        assert!(matches!(
            e,
            RenderError::VertexIndex {
                triangle: 1,
                index: 3,
                count: 3
            }
        ));
        let e = UvMesh::new(&p, &[[0, 1, 2], [0, 1, 2]], &uv, &bad).unwrap_err();
        assert!(matches!(e, RenderError::UvIndex { triangle: 1, .. }));
        assert!(e.to_string().contains("texture coordinate 3"));
        let e = UvMesh::new(&p, &good, &uv, &bad).unwrap_err();
        assert!(matches!(e, RenderError::LengthMismatch { .. }));
    }
}
