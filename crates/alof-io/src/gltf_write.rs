//! The glTF 2.0 writer: a triangle mesh with a UV map ([`ObjWithUv`]) as one mesh of one
//! primitive, one node and one scene, in a `.glb` (binary container) or a `.gltf` (JSON with
//! the buffer embedded as a base64 `data:` URI, so that the output is one file and its write
//! stays atomic).
//!
//! Conventions (also in `docs/output.md`):
//!
//! * **Vertices split at seams.** glTF has one index per corner for all attributes, so there is
//!   one glTF vertex per distinct (position index, uv index) pair that the faces use, numbered
//!   in order of first appearance in `faces` (corner by corner). A vertex on a seam becomes one
//!   glTF vertex per side; vertices no face uses are not written. Triangles keep their order
//!   and winding (counter-clockwise front faces, as glTF expects).
//! * **`TEXCOORD_0` = (u, 1 − v)**: glTF's texture origin is the top-left corner, OBJ's and
//!   alof's the bottom-left, so v is flipped (in f64, then rounded to f32). A reader that flips
//!   it back gets the OBJ's UVs to f32 precision.
//! * **`NORMAL`**: per input vertex, the area-weighted sum of the normals of the faces around
//!   it (so both sides of a seam get the same normal), normalized; a vertex whose sum is zero
//!   or not finite (only degenerate faces around it) gets (0, 0, 1). Always unit length.
//! * **`POSITION`** in f32, with the exact `min`/`max` of the written values. When the
//!   bounding box's centre is farther from the origin than the box's diagonal is long (CAD parts
//!   placed away from the origin, georeferenced data such as UTM coordinates, ~1e6), the centre
//!   goes into the node's `translation` and `POSITION` holds the offsets from it, computed in
//!   f64 and then rounded: f32 then keeps ~7 digits of the mesh's own size instead of the
//!   coordinates' magnitude. The translation is the centre rounded to a multiple of a power of
//!   two no larger than the diagonal, so that it is exact in f32 and its decimal form in the
//!   JSON reads back exactly in f64 too. Otherwise there is no translation and `POSITION`
//!   holds the positions.
//! * **Indices**: `UNSIGNED_SHORT` when there are at most 65 535 vertices (the largest index
//!   is then below the primitive restart value 65 535), `UNSIGNED_INT` otherwise; mode
//!   `TRIANGLES`.
//! * **Material**: one, double-sided, matte grey (metallic 0, roughness 1), so that viewers
//!   show open surfaces from both sides; no texture.
//! * The comment goes into `asset.extras.comment`; `asset.generator` is `alof-io VERSION`.

use std::collections::HashMap;
use std::io::{self, Write};
use std::path::Path;

use base64::Engine as _;
use gltf_json as json;
use json::accessor::{ComponentType, GenericComponentType, Type};
use json::buffer::Target;
use json::mesh::{Mode, Semantic};
use json::validation::{Checked::Valid, USize64};

use crate::error::WriteError;
use crate::write::{ObjWithUv, validate, write_atomic};

/// The two glTF 2.0 containers the writer makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GltfContainer {
    /// `.glb`: the binary container, a JSON chunk and a binary buffer chunk.
    Binary,
    /// `.gltf`: JSON text, the buffer embedded as a base64 `data:` URI (one self-contained
    /// file, a third larger than the `.glb`).
    Embedded,
}

impl GltfContainer {
    /// The usual file extension, without the dot (`"glb"`, `"gltf"`).
    pub fn extension(self) -> &'static str {
        match self {
            GltfContainer::Binary => "glb",
            GltfContainer::Embedded => "gltf",
        }
    }

    /// The container a file name announces: `.glb` or `.gltf`, in any case; `None` otherwise.
    pub fn from_path(path: &Path) -> Option<GltfContainer> {
        let extension = path.extension()?.to_str()?;
        [GltfContainer::Binary, GltfContainer::Embedded]
            .into_iter()
            .find(|c| extension.eq_ignore_ascii_case(c.extension()))
    }
}

/// Writes `mesh` atomically to `path` as glTF 2.0 (see [`gltf_with_uv_to_writer`] and
/// [`write_atomic`]): a failed write leaves no partial file.
pub fn write_gltf_with_uv(
    path: &Path,
    mesh: &ObjWithUv,
    container: GltfContainer,
) -> Result<(), WriteError> {
    write_atomic(path, |w| gltf_with_uv_to_writer(w, mesh, container))
}

/// Writes `mesh` as glTF 2.0 in the given container (conventions: this module's
/// documentation, also `docs/output.md`). `mesh.comment` goes into `asset.extras`; with `uv`
/// and `face_uv` empty, no `TEXCOORD_0` is written.
///
/// Everything is checked before the first byte is written: indices out of range, `face_uv`
/// of the wrong length, a position of a used vertex or a uv that is not finite (or out of
/// f32's range), more vertices than 32-bit indices can address; each is an `InvalidInput`
/// error naming the element.
pub fn gltf_with_uv_to_writer(
    w: &mut dyn Write,
    mesh: &ObjWithUv,
    container: GltfContainer,
) -> io::Result<()> {
    let bytes = gltf_with_uv_bytes(mesh, container)?;
    w.write_all(&bytes)?;
    w.flush()
}

/// The bytes of the glTF file [`gltf_with_uv_to_writer`] writes.
pub fn gltf_with_uv_bytes(mesh: &ObjWithUv, container: GltfContainer) -> io::Result<Vec<u8>> {
    let with_uv = !(mesh.face_uv.is_empty() && mesh.uv.is_empty());
    validate(mesh, with_uv)?;
    if mesh.faces.is_empty() {
        return Err(invalid(
            "no faces: a glTF mesh needs at least one triangle".into(),
        ));
    }
    let split = split_vertices(mesh, with_uv)?;
    let data = vertex_data(mesh, &split, with_uv)?;
    let (root, bin) = document(mesh, &split, &data, container)?;
    let to_io = |e: &dyn std::fmt::Display| io::Error::other(format!("glTF serialization: {e}"));
    match container {
        GltfContainer::Binary => {
            let json = root.to_vec().map_err(|e| to_io(&e))?;
            let glb = gltf::binary::Glb {
                header: gltf::binary::Header {
                    magic: *b"glTF",
                    version: 2,
                    // Computed by `to_vec` from the chunks.
                    length: 0,
                },
                json: json.into(),
                bin: Some(bin.into()),
            };
            glb.to_vec().map_err(|e| to_io(&e))
        }
        GltfContainer::Embedded => {
            let mut json = root.to_vec_pretty().map_err(|e| to_io(&e))?;
            json.push(b'\n');
            Ok(json)
        }
    }
}

/// The glTF vertices: one per distinct (position, uv) pair used by the faces.
#[derive(Debug, PartialEq)]
struct Split {
    /// The input position of each glTF vertex.
    position: Vec<u32>,
    /// The uv of each glTF vertex (empty without a UV map).
    uv: Vec<u32>,
    /// The triangles over the glTF vertices, in the order of `faces`.
    triangles: Vec<[u32; 3]>,
}

/// Splits the vertices at seams: one glTF vertex per distinct (position index, uv index) pair,
/// numbered in order of first appearance (face by face, corner by corner).
fn split_vertices(mesh: &ObjWithUv, with_uv: bool) -> io::Result<Split> {
    let n_keys = if with_uv {
        mesh.uv.len()
    } else {
        mesh.positions.len()
    };
    // The first glTF vertex of each uv (or position): (position, vertex); u32::MAX: none yet.
    // A uv used with a second position (not made by alof, but allowed) goes to `others`.
    let mut first = vec![(u32::MAX, u32::MAX); n_keys];
    let mut others: HashMap<(u32, u32), u32> = HashMap::new();
    let mut split = Split {
        position: Vec::new(),
        uv: Vec::new(),
        triangles: Vec::with_capacity(mesh.faces.len()),
    };
    for (f, face) in mesh.faces.iter().enumerate() {
        let mut triangle = [0u32; 3];
        for c in 0..3 {
            let p = face[c];
            let key = if with_uv { mesh.face_uv[f][c] } else { p };
            let new_vertex = |split: &mut Split| -> io::Result<u32> {
                let v = u32::try_from(split.position.len())
                    .ok()
                    .filter(|&v| v < u32::MAX)
                    .ok_or_else(|| invalid("more than 4 294 967 294 glTF vertices".into()))?;
                split.position.push(p);
                if with_uv {
                    split.uv.push(key);
                }
                Ok(v)
            };
            let slot = &mut first[key as usize];
            triangle[c] = if slot.1 == u32::MAX {
                let v = new_vertex(&mut split)?;
                *slot = (p, v);
                v
            } else if slot.0 == p {
                slot.1
            } else if let Some(&v) = others.get(&(p, key)) {
                v
            } else {
                let v = new_vertex(&mut split)?;
                others.insert((p, key), v);
                v
            };
        }
        split.triangles.push(triangle);
    }
    Ok(split)
}

fn invalid(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message)
}

/// The attribute arrays of the glTF vertices, as written (f32).
struct VertexData {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    texcoords: Vec<[f32; 2]>,
    /// The node's translation (added to `positions` to get the input's coordinates).
    translation: Option<[f32; 3]>,
}

/// The f32 value of `x`, if it is finite there.
fn finite_f32(x: f64) -> Option<f32> {
    let y = x as f32;
    y.is_finite().then_some(y)
}

fn vertex_data(mesh: &ObjWithUv, split: &Split, with_uv: bool) -> io::Result<VertexData> {
    // The bounding box of the used positions, each checked.
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &p in &split.position {
        let q = mesh.positions[p as usize];
        if q.iter().any(|&x| finite_f32(x).is_none()) {
            return Err(invalid(format!(
                "vertex {p} at {q:?} is used by a face but its position is not finite in f32: \
                 glTF cannot store it"
            )));
        }
        for k in 0..3 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    let mut translation = None;
    let mut origin = [0.0f64; 3];
    if !split.position.is_empty() {
        let centre: [f64; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
        let diagonal = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
        let distance = centre.iter().map(|c| c * c).sum::<f64>().sqrt();
        if distance > diagonal {
            // A multiple of a power of two q ≤ the diagonal: exact in f32 (up to 2²⁴·q) and
            // short in decimal, so that a reader parsing the JSON in f64 gets the same value.
            let q = if diagonal > 0.0 {
                2f64.powi(diagonal.log2().floor() as i32)
            } else {
                1.0
            };
            let t = centre.map(|c| ((c / q).round() * q) as f32);
            origin = t.map(f64::from);
            translation = Some(t);
        }
    }
    let positions = split
        .position
        .iter()
        .map(|&p| {
            let q = mesh.positions[p as usize];
            std::array::from_fn(|k| (q[k] - origin[k]) as f32)
        })
        .collect();

    // Area-weighted normals per input position (f64), over all faces.
    let mut sums = vec![[0.0f64; 3]; mesh.positions.len()];
    for face in mesh.faces {
        let [a, b, c] = face.map(|i| mesh.positions[i as usize]);
        let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        // |e1 × e2| is twice the area: the sum is area-weighted.
        let n = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        for &i in face {
            let s = &mut sums[i as usize];
            for k in 0..3 {
                s[k] += n[k];
            }
        }
    }
    let normals = split
        .position
        .iter()
        .map(|&p| unit_or_up(sums[p as usize]))
        .collect();

    let mut texcoords = Vec::with_capacity(if with_uv { split.uv.len() } else { 0 });
    for &t in &split.uv {
        let [u, v] = mesh.uv[t as usize];
        match (finite_f32(u), finite_f32(1.0 - v)) {
            (Some(u), Some(v)) => texcoords.push([u, v]),
            _ => {
                return Err(invalid(format!(
                    "uv {t} ({u}, {v}) is used by a face but is not finite in f32: glTF cannot \
                     store it"
                )));
            }
        }
    }
    Ok(VertexData {
        positions,
        normals,
        texcoords,
        translation,
    })
}

/// `n` normalized, rounded to f32 and renormalized there; (0, 0, 1) when `n` has no direction.
fn unit_or_up(n: [f64; 3]) -> [f32; 3] {
    // Scale first so that tiny or huge sums do not underflow or overflow when squared.
    let m = n.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(m > 0.0 && m.is_finite()) {
        return [0.0, 0.0, 1.0];
    }
    let s = n.map(|x| x / m);
    let len = s.iter().map(|x| x * x).sum::<f64>().sqrt();
    s.map(|x| (x / len) as f32)
}

/// Per-component minimum and maximum of `values`.
fn bounds<const N: usize>(values: &[[f32; N]]) -> ([f32; N], [f32; N]) {
    let mut lo = [f32::INFINITY; N];
    let mut hi = [f32::NEG_INFINITY; N];
    for v in values {
        for k in 0..N {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    (lo, hi)
}

fn json_array<const N: usize>(values: [f32; N]) -> json::Value {
    json::Value::from(values.map(f64::from).to_vec())
}

/// The glTF document and its binary buffer (without GLB padding).
fn document(
    mesh: &ObjWithUv,
    split: &Split,
    data: &VertexData,
    container: GltfContainer,
) -> io::Result<(json::Root, Vec<u8>)> {
    let n = split.position.len();
    let short = n <= usize::from(u16::MAX);
    let index_size = if short { 2 } else { 4 };
    let mut bin = Vec::with_capacity(n * (12 + 12 + 8) + 3 * split.triangles.len() * index_size);
    let section = |bin: &mut Vec<u8>, write: &dyn Fn(&mut Vec<u8>)| {
        let start = bin.len();
        write(bin);
        let length = bin.len() - start;
        // Every section starts 4-byte aligned (positions, normals, uv: 4-byte floats).
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        (start, length)
    };
    let floats = |values: &[f32], bin: &mut Vec<u8>| {
        for x in values {
            bin.extend_from_slice(&x.to_le_bytes());
        }
    };
    let positions = section(&mut bin, &|b| floats(data.positions.as_flattened(), b));
    let normals = section(&mut bin, &|b| floats(data.normals.as_flattened(), b));
    let texcoords = (!data.texcoords.is_empty())
        .then(|| section(&mut bin, &|b| floats(data.texcoords.as_flattened(), b)));
    let indices = section(&mut bin, &|b| {
        for &i in split.triangles.as_flattened() {
            if short {
                // In range: short means fewer than 65 536 vertices.
                b.extend_from_slice(&(i as u16).to_le_bytes());
            } else {
                b.extend_from_slice(&i.to_le_bytes());
            }
        }
    });
    // No trailing padding in the buffer itself (the GLB chunk pads).
    bin.truncate(indices.0 + indices.1);

    let mut root = json::Root::default();
    let comment = serde_json::json!({ "comment": mesh.comment });
    root.asset = json::Asset {
        generator: Some(format!("alof-io {}", env!("CARGO_PKG_VERSION"))),
        extras: (!mesh.comment.is_empty())
            .then(|| serde_json::value::to_raw_value(&comment))
            .transpose()
            .map_err(io::Error::other)?,
        ..Default::default()
    };
    let uri = match container {
        GltfContainer::Binary => None,
        GltfContainer::Embedded => Some(format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bin)
        )),
    };
    let buffer = root.push(json::Buffer {
        byte_length: USize64::from(bin.len()),
        name: None,
        uri,
        extensions: None,
        extras: Default::default(),
    });
    let accessor = |root: &mut json::Root,
                    (offset, length): (usize, usize),
                    target: Target,
                    component: ComponentType,
                    type_: Type,
                    count: usize,
                    min_max: Option<(json::Value, json::Value)>| {
        let view = root.push(json::buffer::View {
            buffer,
            byte_length: USize64::from(length),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: Some(Valid(target)),
            extensions: None,
            extras: Default::default(),
        });
        let (min, max) = min_max.unzip();
        root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    };
    let (lo, hi) = bounds(&data.positions);
    let position_accessor = accessor(
        &mut root,
        positions,
        Target::ArrayBuffer,
        ComponentType::F32,
        Type::Vec3,
        n,
        (n > 0).then(|| (json_array(lo), json_array(hi))),
    );
    let normal_accessor = accessor(
        &mut root,
        normals,
        Target::ArrayBuffer,
        ComponentType::F32,
        Type::Vec3,
        n,
        None,
    );
    let texcoord_accessor = texcoords.map(|t| {
        accessor(
            &mut root,
            t,
            Target::ArrayBuffer,
            ComponentType::F32,
            Type::Vec2,
            n,
            None,
        )
    });
    let index_accessor = accessor(
        &mut root,
        indices,
        Target::ElementArrayBuffer,
        if short {
            ComponentType::U16
        } else {
            ComponentType::U32
        },
        Type::Scalar,
        3 * split.triangles.len(),
        None,
    );
    let material = root.push(json::Material {
        name: Some("alof".into()),
        double_sided: true,
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor([0.8, 0.8, 0.8, 1.0]),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(1.0),
            ..Default::default()
        },
        ..Default::default()
    });
    let mut attributes = std::collections::BTreeMap::new();
    attributes.insert(Valid(Semantic::Positions), position_accessor);
    attributes.insert(Valid(Semantic::Normals), normal_accessor);
    if let Some(t) = texcoord_accessor {
        attributes.insert(Valid(Semantic::TexCoords(0)), t);
    }
    let gltf_mesh = root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: Some("alof".into()),
        primitives: vec![json::mesh::Primitive {
            attributes,
            extensions: None,
            extras: Default::default(),
            indices: Some(index_accessor),
            material: Some(material),
            mode: Valid(Mode::Triangles),
            targets: None,
        }],
        weights: None,
    });
    let node = root.push(json::Node {
        mesh: Some(gltf_mesh),
        name: Some("alof".into()),
        translation: data.translation,
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: None,
        nodes: vec![node],
    });
    root.scene = Some(scene);
    Ok((root, bin))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Positions, uvs, faces, face uvs.
    type Arrays = (Vec<[f64; 3]>, Vec<[f64; 2]>, Vec<[u32; 3]>, Vec<[u32; 3]>);

    /// Two triangles sharing an edge, the second one across a seam: vertex 1 and 2 have two
    /// uvs each.
    fn seam_mesh() -> Arrays {
        let positions = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [9.0, 9.0, 9.0], // unused
        ];
        let uv = vec![
            [0.0, 0.0],
            [0.5, 0.0],
            [0.0, 0.5],
            [0.6, 0.6],
            [1.0, 0.5],
            [0.5, 1.0],
        ];
        let faces = vec![[0, 1, 2], [1, 3, 2]];
        let face_uv = vec![[0, 1, 2], [4, 3, 5]];
        (positions, uv, faces, face_uv)
    }

    fn obj<'a>(
        p: &'a [[f64; 3]],
        uv: &'a [[f64; 2]],
        f: &'a [[u32; 3]],
        fu: &'a [[u32; 3]],
    ) -> ObjWithUv<'a> {
        ObjWithUv {
            comment: "test",
            positions: p,
            uv,
            faces: f,
            face_uv: fu,
        }
    }

    #[test]
    fn seam_vertices_are_split_in_order_of_first_appearance() {
        let (p, uv, f, fu) = seam_mesh();
        let split = split_vertices(&obj(&p, &uv, &f, &fu), true).unwrap();
        assert_eq!(split.position, vec![0, 1, 2, 1, 3, 2]);
        assert_eq!(split.uv, vec![0, 1, 2, 4, 3, 5]);
        assert_eq!(split.triangles, vec![[0, 1, 2], [3, 4, 5]]);
        // Without UVs, one glTF vertex per used position.
        let split = split_vertices(&obj(&p, &[], &f, &[]), false).unwrap();
        assert_eq!(split.position, vec![0, 1, 2, 3]);
        assert_eq!(split.triangles, vec![[0, 1, 2], [1, 3, 2]]);
        // A uv shared by two positions (not alof's output, but valid input) splits too.
        let split = split_vertices(&obj(&p, &uv, &f, &[[0, 1, 2], [0, 1, 2]]), true).unwrap();
        assert_eq!(split.position, vec![0, 1, 2, 1, 3]);
        assert_eq!(split.uv, vec![0, 1, 2, 0, 1]);
        assert_eq!(split.triangles, vec![[0, 1, 2], [3, 4, 2]]);
    }

    #[test]
    fn normals_are_area_weighted_unit_and_continuous_across_seams() {
        // A vertex shared by a big face in z = 0 and a small one in x = 0.
        let p = [
            [0.0, 0.0, 0.0],
            [4.0, 0.0, 0.0],
            [0.0, 4.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0],
            [5.0, 5.0, 5.0],
        ];
        let f = [[0, 1, 2], [0, 4, 3], [5, 5, 5]];
        let uv = [[0.0; 2]; 7];
        let fu = [[0, 1, 2], [3, 4, 5], [6, 6, 6]];
        let m = obj(&p, &uv, &f, &fu);
        let split = split_vertices(&m, true).unwrap();
        let data = vertex_data(&m, &split, true).unwrap();
        // Vertex 0 is split (uv 0 and uv 3) and both copies have one normal: areas 8 and 0.5.
        let expected = {
            let n = [0.5f64, 0.0, 8.0];
            let l = (n[0] * n[0] + n[2] * n[2]).sqrt();
            [(n[0] / l) as f32, 0.0, (n[2] / l) as f32]
        };
        assert_eq!(split.position[0], 0);
        assert_eq!(split.position[3], 0);
        assert_eq!(data.normals[0], expected);
        assert_eq!(data.normals[3], expected);
        // The degenerate face's vertex gets the fallback.
        assert_eq!(data.normals[6], [0.0, 0.0, 1.0]);
        for n in &data.normals {
            let len = n.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>().sqrt();
            assert!((len - 1.0).abs() < 1e-6, "{n:?} has length {len}");
        }
        // Tiny and huge faces still give unit normals.
        assert_eq!(unit_or_up([1e-300, 0.0, 0.0]), [1.0, 0.0, 0.0]);
        assert_eq!(unit_or_up([0.0, -1e300, 1e300]).map(|x| x.abs()), {
            let h = std::f32::consts::FRAC_1_SQRT_2;
            [0.0, h, h]
        });
        assert_eq!(unit_or_up([f64::NAN, 0.0, 0.0]), [0.0, 0.0, 1.0]);
    }

    #[test]
    fn far_away_meshes_are_centred_and_translated() {
        // UTM-like coordinates: ~4.7e6 in y, a 3 m triangle.
        let p = [
            [500_000.25, 4_700_000.3, 100.0],
            [500_003.25, 4_700_000.3, 100.0],
            [500_000.25, 4_700_003.3, 101.0],
        ];
        let uv = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let m = obj(&p, &uv, &[[0, 1, 2]], &[[0, 1, 2]]);
        let split = split_vertices(&m, true).unwrap();
        let data = vertex_data(&m, &split, true).unwrap();
        let t = data.translation.expect("translated");
        for (i, q) in data.positions.iter().enumerate() {
            for k in 0..3 {
                let back = f64::from(t[k]) + f64::from(q[k]);
                // The offsets are ~1.5: f32 keeps them to ~1e-7, where f32 coordinates would
                // be 0.5 off.
                assert!((back - p[i][k]).abs() < 1e-6, "{back} vs {}", p[i][k]);
            }
        }
        assert!((p[0][1] as f32 as f64 - p[0][1]).abs() > 0.1);
        // A mesh around the origin is not translated.
        let near = [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.5]];
        let m = obj(&near, &uv, &[[0, 1, 2]], &[[0, 1, 2]]);
        let data = vertex_data(&m, &split_vertices(&m, true).unwrap(), true).unwrap();
        assert_eq!(data.translation, None);
        assert_eq!(data.positions[2], [0.0, 1.0, 0.5]);
    }

    #[test]
    fn bad_input_is_an_error_before_anything_is_written() {
        let (p, uv, f, fu) = seam_mesh();
        let mut out = Vec::new();
        let check = |m: &ObjWithUv, out: &mut Vec<u8>, want: &str| {
            for c in [GltfContainer::Binary, GltfContainer::Embedded] {
                let e = gltf_with_uv_to_writer(out, m, c).unwrap_err();
                assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
                assert!(e.to_string().contains(want), "{e}");
            }
        };
        check(&obj(&p[..3], &uv, &f, &fu), &mut out, "refers to a vertex");
        check(&obj(&p, &uv[..5], &f, &fu), &mut out, "uv out of range");
        check(&obj(&p, &uv, &f, &fu[..1]), &mut out, "one entry per face");
        let mut nan = p.clone();
        nan[3][2] = f64::NAN;
        check(&obj(&nan, &uv, &f, &fu), &mut out, "vertex 3 at");
        let mut big = p.clone();
        big[1][0] = 1e300;
        check(&obj(&big, &uv, &f, &fu), &mut out, "not finite in f32");
        let mut bad_uv = uv.clone();
        bad_uv[5][1] = f64::INFINITY;
        check(&obj(&p, &bad_uv, &f, &fu), &mut out, "uv 5 (0.5, inf)");
        assert!(out.is_empty());
        // An unused vertex may be anything.
        let mut unused = p.clone();
        unused[4] = [f64::NAN; 3];
        gltf_with_uv_bytes(&obj(&unused, &uv, &f, &fu), GltfContainer::Binary).unwrap();
    }

    #[test]
    fn container_from_path() {
        assert_eq!(
            GltfContainer::from_path(Path::new("a/b.GLB")),
            Some(GltfContainer::Binary)
        );
        assert_eq!(
            GltfContainer::from_path(Path::new("b.gltf")),
            Some(GltfContainer::Embedded)
        );
        assert_eq!(GltfContainer::from_path(Path::new("b.obj")), None);
        assert_eq!(GltfContainer::from_path(Path::new("glb")), None);
    }
}
