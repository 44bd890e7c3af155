//! The in-memory form of a mesh file as read: positions and polygons, before any cleaning.

use crate::error::{Location, ParseError};

/// The file formats alof reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Format {
    /// Wavefront OBJ.
    Obj,
    /// Object File Format (ascii or `OFF BINARY`).
    Off,
    /// Stanford PLY (ascii or binary).
    Ply,
    /// Stereolithography (ascii or binary).
    Stl,
    /// glTF 2.0 binary container (`.glb`). The glTF reader tells GLB from JSON by the magic
    /// bytes, so either name reads either form.
    Glb,
    /// glTF 2.0 JSON (`.gltf`), its buffers embedded as data URIs or in files beside it.
    Gltf,
}

impl Format {
    /// The usual file extension, without the dot (`"obj"`, `"off"`, `"ply"`, `"stl"`,
    /// `"glb"`, `"gltf"`).
    pub fn extension(self) -> &'static str {
        match self {
            Format::Obj => "obj",
            Format::Off => "off",
            Format::Ply => "ply",
            Format::Stl => "stl",
            Format::Glb => "glb",
            Format::Gltf => "gltf",
        }
    }

    /// True for the two glTF forms.
    pub fn is_gltf(self) -> bool {
        matches!(self, Format::Glb | Format::Gltf)
    }

    /// Every format the readers take, in the order of their extensions' documentation.
    pub const ALL: [Format; 6] = [
        Format::Obj,
        Format::Off,
        Format::Ply,
        Format::Stl,
        Format::Glb,
        Format::Gltf,
    ];

    /// The format for a file extension without the dot, ignoring case (`"OBJ"` → `Obj`).
    pub fn from_extension(extension: &str) -> Option<Format> {
        Format::ALL
            .into_iter()
            .find(|f| extension.eq_ignore_ascii_case(f.extension()))
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Format::Obj => "OBJ",
            Format::Off => "OFF",
            Format::Ply => "PLY",
            Format::Stl => "STL",
            Format::Glb => "GLB",
            Format::Gltf => "glTF",
        })
    }
}

/// A mesh as stored in a file: positions and polygonal faces, indices 0-based into `positions`.
///
/// Polygons are stored flat: face `f` has the vertex indices
/// `face_indices[face_offsets[f]..face_offsets[f + 1]]`, so `face_offsets.len() == n_faces + 1`
/// and `face_offsets[0] == 0`. Readers guarantee every index is `< positions.len()` and every
/// face has at least 3 indices; they do not check geometry (NaN, repeated indices, degenerate
/// faces): that is cleaning's job.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawMesh {
    /// Vertex positions, in the file's units.
    pub positions: Vec<[f64; 3]>,
    /// Start of each face in `face_indices`, plus one final entry equal to `face_indices.len()`.
    pub face_offsets: Vec<usize>,
    /// Vertex indices of all faces, concatenated.
    pub face_indices: Vec<u32>,
}

impl RawMesh {
    /// Number of faces (polygons) as stored.
    pub fn n_faces(&self) -> usize {
        self.face_offsets.len().saturating_sub(1)
    }

    /// Vertex indices of face `f`.
    pub fn face(&self, f: usize) -> &[u32] {
        &self.face_indices[self.face_offsets[f]..self.face_offsets[f + 1]]
    }

    /// Builds a mesh from triangles (a convenience for tests and procedural meshes).
    pub fn from_triangles(positions: Vec<[f64; 3]>, triangles: &[[u32; 3]]) -> Self {
        let face_indices: Vec<u32> = triangles.iter().flatten().copied().collect();
        let face_offsets = (0..=triangles.len()).map(|f| 3 * f).collect();
        RawMesh {
            positions,
            face_offsets,
            face_indices,
        }
    }

    /// Checks the invariants the readers guarantee: `face_offsets` starts at 0, is
    /// non-decreasing by at least 3 per face and ends at `face_indices.len()`, and every index is
    /// `< positions.len()`. Returns a description of the first violation.
    pub fn check_invariants(&self) -> Result<(), String> {
        if self.face_offsets.first() != Some(&0) {
            return Err("face_offsets must start with 0".into());
        }
        for (f, w) in self.face_offsets.windows(2).enumerate() {
            if w[1] < w[0] + 3 {
                return Err(format!(
                    "face {f} has {} indices, at least 3 needed",
                    w[1] as i64 - w[0] as i64
                ));
            }
        }
        if self.face_offsets.last() != Some(&self.face_indices.len()) {
            return Err("face_offsets must end with face_indices.len()".into());
        }
        if let Some(i) = self
            .face_indices
            .iter()
            .find(|&&i| i as usize >= self.positions.len())
        {
            return Err(format!(
                "index {i} out of range ({} vertices)",
                self.positions.len()
            ));
        }
        Ok(())
    }

    /// An empty mesh ready to receive faces (`face_offsets == [0]`).
    pub(crate) fn with_capacity(vertices: usize, faces: usize, indices: usize) -> Self {
        let mut face_offsets = Vec::with_capacity(faces + 1);
        face_offsets.push(0);
        RawMesh {
            positions: Vec::with_capacity(vertices),
            face_offsets,
            face_indices: Vec::with_capacity(indices),
        }
    }

    /// Closes the face made of the indices pushed since the last call.
    #[inline]
    pub(crate) fn end_face(&mut self) {
        self.face_offsets.push(self.face_indices.len());
    }
}

/// The largest vertex index met so far and where, for formats whose faces may refer to vertices
/// defined later (OBJ) or whose vertex element may follow the faces (PLY): indices are checked
/// against the final vertex count once the whole file is read, and the error names the place of
/// the largest offending index.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MaxIndex {
    value: Option<u64>,
    location: Location,
}

impl MaxIndex {
    pub(crate) fn new() -> Self {
        MaxIndex {
            value: None,
            location: Location::EndOfFile,
        }
    }

    /// Notes a 0-based index found at `location`.
    #[inline]
    pub(crate) fn note(&mut self, index: u64, location: impl FnOnce() -> Location) {
        if self.value.is_none_or(|v| index > v) {
            self.value = Some(index);
            self.location = location();
        }
    }

    /// Fails if the largest index is not below `count`; `what` names the index kind and
    /// `shown` turns the 0-based index into the number the file shows (OBJ: +1).
    pub(crate) fn check(
        &self,
        count: usize,
        what: &str,
        shown: impl Fn(u64) -> u64,
        of: &str,
    ) -> Result<(), ParseError> {
        match self.value {
            Some(v) if v >= count as u64 => Err(ParseError::new(
                self.location,
                format!("{what} {} out of range ({count} {of})", shown(v)),
            )),
            _ => Ok(()),
        }
    }
}
