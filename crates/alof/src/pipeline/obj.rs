//! Writing a [`Parameterization`] as OBJ in the input's own vertex numbering, or as glTF.

use std::path::Path;

use super::Parameterization;
use crate::io::{
    GltfContainer, ObjWithUv, RawMesh, WriteError, write_gltf_with_uv, write_obj_with_uv,
};

/// A map as the OBJ stores it: one UV per vertex of [`Parameterization::mesh`] (non-finite
/// ones as (0, 0)), and per triangle with UVs, in input face order, its corners as input
/// vertices (`faces`) and as output vertices (`face_uv`).
#[derive(Clone, Debug, PartialEq)]
pub struct ObjArrays {
    /// UV per output vertex (the OBJ's `vt`).
    pub uv: Vec<[f64; 2]>,
    /// Triangles over the input's vertices (the `v` of `f v/vt`).
    pub faces: Vec<[u32; 3]>,
    /// The same triangles over the output vertices (the `vt` of `f v/vt`).
    pub face_uv: Vec<[u32; 3]>,
}

impl Parameterization {
    /// Writes the map as OBJ (atomically: a failed write leaves no partial file): every input
    /// vertex of `raw` as `v`, in its own order; one `vt` per vertex of [`Parameterization::mesh`]
    /// (one per side of a seam; (0, 0) for a skipped closed component); one `f v/vt` per
    /// triangle with UVs, in input face order. `raw` is the mesh this map was made from.
    pub fn write_obj(&self, raw: &RawMesh, path: &Path) -> Result<(), WriteError> {
        let comment = format!(
            "alof {} — UV parameterization\n\
             v: the input's {} vertices in its own order; vt: one per vertex of the cleaned \
             mesh (one per side of a seam); f: the kept triangles in input face order",
            env!("CARGO_PKG_VERSION"),
            raw.positions.len(),
        );
        self.write_obj_with_comment(raw, path, &comment)
    }

    /// [`Parameterization::write_obj`] with the given comment (written as `# ` lines at the top).
    pub fn write_obj_with_comment(
        &self,
        raw: &RawMesh,
        path: &Path,
        comment: &str,
    ) -> Result<(), WriteError> {
        let ObjArrays { uv, faces, face_uv } = self.obj_arrays();
        write_obj_with_uv(
            path,
            &ObjWithUv {
                comment,
                positions: &raw.positions,
                uv: &uv,
                faces: &faces,
                face_uv: &face_uv,
            },
        )
    }

    /// Writes the map as glTF 2.0 (atomically), `.glb` or `.gltf` as `container` says: the
    /// arrays of [`Parameterization::write_obj`], with vertices split at seams, `TEXCOORD_0` =
    /// (u, 1 − v) and area-weighted normals (conventions: [`crate::io::gltf_with_uv_to_writer`]).
    /// The input's vertex numbering is not kept (glTF vertices are numbered in order of first
    /// use); `raw` is the mesh this map was made from.
    pub fn write_gltf(
        &self,
        raw: &RawMesh,
        path: &Path,
        container: GltfContainer,
    ) -> Result<(), WriteError> {
        let comment = format!("alof {} — UV parameterization", env!("CARGO_PKG_VERSION"));
        let ObjArrays { uv, faces, face_uv } = self.obj_arrays();
        write_gltf_with_uv(
            path,
            &ObjWithUv {
                comment: &comment,
                positions: &raw.positions,
                uv: &uv,
                faces: &faces,
                face_uv: &face_uv,
            },
            container,
        )
    }

    /// The map as the OBJ stores it ([`ObjArrays`]).
    pub fn obj_arrays(&self) -> ObjArrays {
        let clean = &self.mesh;
        let uv: Vec<[f64; 2]> = self
            .uv
            .iter()
            .map(|p| if p[0].is_finite() { *p } else { [0.0, 0.0] })
            .collect();
        let mut faces = Vec::with_capacity(clean.mesh.n_triangles());
        let mut face_uv = Vec::with_capacity(clean.mesh.n_triangles());
        for (t, tri) in clean.mesh.triangles.iter().enumerate() {
            if self.triangle_has_uv[t] {
                faces.push(tri.map(|v| clean.vertex_origin[v as usize]));
                face_uv.push(*tri);
            }
        }
        ObjArrays { uv, faces, face_uv }
    }

    /// The number of triangles with UVs (all but those of skipped closed components).
    pub fn n_mapped_triangles(&self) -> usize {
        self.triangle_has_uv.iter().filter(|&&t| t).count()
    }
}
