//! The glTF 2.0 reader: `.glb` (binary container) and `.gltf` (JSON) into a [`RawMesh`], and
//! optionally `TEXCOORD_0` as a [`UvLayer`].
//!
//! What is read: every triangle primitive (`TRIANGLES`, `TRIANGLE_STRIP`, `TRIANGLE_FAN`) of
//! every mesh instanced by a node reachable from the default scene (`scene`; without one, from
//! every root node; a file without nodes: every mesh, untransformed), in depth-first node order
//! (children in listed order), primitives in order. Each instance's positions go through its
//! node's world transform (`matrix`, or `translation`·`rotation`·`scale`, parents first), in
//! f64; under a transform with a negative determinant the winding of its triangles is reversed,
//! as glTF prescribes, so that front faces stay counter-clockwise. Points and lines are
//! skipped; a file with no triangle left is an error.
//!
//! glTF splits vertices wherever an attribute differs (UV seams, hard edges), so positions are
//! welded like STL's: bit-identical coordinates after the transform (with `-0.0 == 0.0`) are one
//! vertex, numbered in order of first appearance. Strip and fan triangles with a repeated index
//! (the glue between strips) are dropped; `TRIANGLES` are kept as they are (cleaning deals with
//! degenerate faces); trailing indices that do not make a whole triangle are ignored.
//!
//! Attribute data: `POSITION` as `FLOAT` or, with `KHR_mesh_quantization`, any integer type
//! (normalized or not, decoded as the spec says); `TEXCOORD_0` as `FLOAT`, normalized
//! `UNSIGNED_BYTE` or `UNSIGNED_SHORT` (or the quantized types); indices `UNSIGNED_BYTE`,
//! `UNSIGNED_SHORT` or `UNSIGNED_INT`; any byte stride. Sparse accessors are refused (with a
//! message). Buffers: the GLB's `BIN` chunk, base64 `data:` URIs, and files named by a relative
//! URI (percent-decoded) beside the `.gltf` — nothing is ever fetched from the network. Images,
//! materials, animations, skins and morph targets are ignored. A required extension that alof
//! does not know (Draco or meshopt compression above all) is an error naming it.
//!
//! `TEXCOORD_0` is returned as alof's (u, v) = (s, 1 − t): glTF's texture origin is top-left.
//! One uv per glTF vertex of each instance, one uv index per corner.
//!
//! Robustness: every index, offset, length and stride is checked before use (in u64, without
//! overflow); nothing is allocated beyond what the file's bytes hold, except by instancing,
//! which is capped (see [`MAX_INSTANCED_ELEMENTS`]); node hierarchies must be trees (a node
//! reached twice is an error), walked without recursion.

use std::borrow::Cow;
use std::path::Path;

use base64::Engine as _;
use gltf_json as json;
use json::accessor::{ComponentType, Type};
use json::mesh::{Mode, Semantic};
use json::validation::Checked;

use crate::error::{Location, PResult, ParseError};
use crate::obj::UvLayer;
use crate::raw::RawMesh;
use crate::weld::Welder;

/// The largest number of vertices plus corner indices that node instancing may produce beyond
/// what the file stores (2²⁷ ≈ 134 million, about 2 GB of mesh): a small file whose nodes
/// instance a mesh millions of times is an error, not a request for gigabytes.
pub(crate) const MAX_INSTANCED_ELEMENTS: u64 = 1 << 27;

/// Required extensions that do not change how alof reads geometry (materials, textures,
/// lights, metadata) or that the reader implements (`KHR_mesh_quantization`).
fn extension_is_understood(name: &str) -> bool {
    name == "KHR_mesh_quantization"
        || name == "KHR_lights_punctual"
        || name == "KHR_xmp_json_ld"
        || name == "KHR_animation_pointer"
        || name.starts_with("KHR_materials_")
        || name.starts_with("KHR_texture_")
        || name.starts_with("EXT_texture_")
}

fn element(kind: &'static str, index: usize, message: impl Into<String>) -> ParseError {
    ParseError::new(
        Location::Element {
            kind,
            index: Some(index as u64),
        },
        message,
    )
}

fn document_error(kind: &'static str, message: impl Into<String>) -> ParseError {
    ParseError::new(Location::Element { kind, index: None }, message)
}

/// Parses a glTF file (GLB or JSON, told by the magic bytes `glTF`). `folder` is where
/// external buffers are looked for (`None`: reading bytes, external buffers are an error).
pub(crate) fn parse(
    data: &[u8],
    folder: Option<&Path>,
    want_uv: bool,
) -> PResult<(RawMesh, Option<UvLayer>)> {
    let (root, bin) = if data.starts_with(b"glTF") {
        let glb = split_glb(data)?;
        let root = parse_json(glb.json, Some(glb.json_offset))?;
        (root, glb.bin)
    } else {
        (parse_json(data, None)?, None)
    };
    check_document(&root)?;
    let mut buffers = Buffers {
        root: &root,
        bin,
        folder,
        loaded: vec![None; root.buffers.len()],
    };
    let instances = instances(&root)?;
    read_instances(&root, &mut buffers, &instances, want_uv)
}

/// The chunks of a GLB file.
struct Glb<'a> {
    json: &'a [u8],
    json_offset: usize,
    bin: Option<&'a [u8]>,
}

/// Splits a GLB: a 12-byte header (`glTF`, version 2, total length), a `JSON` chunk, then
/// optionally a `BIN\0` chunk; chunks of other types are skipped, as the spec requires.
fn split_glb(data: &[u8]) -> PResult<Glb<'_>> {
    let u32_at = |at: usize| -> Option<u32> {
        let b = data.get(at..at + 4)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let (Some(version), Some(length)) = (u32_at(4), u32_at(8)) else {
        return Err(ParseError::byte(
            data.len(),
            format!(
                "truncated GLB: {} bytes, shorter than its 12-byte header",
                data.len()
            ),
        ));
    };
    if version != 2 {
        return Err(ParseError::byte(
            4,
            format!("GLB version {version}: alof reads glTF 2.0 (version 2)"),
        ));
    }
    if length as usize != data.len() {
        return Err(ParseError::byte(
            8,
            format!(
                "the GLB header gives a length of {length} bytes but the file has {} \
                 (truncated or damaged)",
                data.len()
            ),
        ));
    }
    let mut at = 12usize;
    let mut json = None;
    let mut bin = None;
    while at < data.len() {
        let (Some(chunk_length), Some(kind)) = (u32_at(at), data.get(at + 4..at + 8)) else {
            return Err(ParseError::byte(
                at,
                "truncated GLB: a chunk header (8 bytes) is cut off",
            ));
        };
        let start = at + 8;
        let end = start as u64 + u64::from(chunk_length);
        if end > data.len() as u64 {
            return Err(ParseError::byte(
                at,
                format!(
                    "GLB chunk of {chunk_length} bytes runs past the end of the file ({} bytes \
                     left): truncated or damaged",
                    data.len() - start
                ),
            ));
        }
        let end = end as usize;
        let body = &data[start..end];
        match kind {
            b"JSON" if json.is_none() && at == 12 => json = Some((body, start)),
            b"BIN\0" if bin.is_none() && json.is_some() => bin = Some(body),
            b"JSON" | b"BIN\0" => {
                return Err(ParseError::byte(
                    at,
                    format!(
                        "unexpected GLB chunk {}: the JSON chunk must come first and each \
                         chunk type at most once",
                        String::from_utf8_lossy(kind).trim_end_matches('\0')
                    ),
                ));
            }
            _ if json.is_none() => {
                return Err(ParseError::byte(at, "the first GLB chunk must be JSON"));
            }
            _ => {} // unknown chunk types are skipped
        }
        // Chunks are 4-byte aligned; a writer that forgot the padding still reads.
        at = end.next_multiple_of(4).min(data.len());
    }
    let Some((json, json_offset)) = json else {
        return Err(ParseError::byte(12, "the GLB has no JSON chunk"));
    };
    Ok(Glb {
        json,
        json_offset,
        bin,
    })
}

/// Deserializes the glTF JSON; `glb_offset` is the JSON chunk's offset in a GLB.
fn parse_json(text: &[u8], glb_offset: Option<usize>) -> PResult<json::Root> {
    let text = text.strip_prefix(b"\xef\xbb\xbf").unwrap_or(text);
    json::Root::from_slice(text).map_err(|e| {
        let version = serde_json::from_slice::<serde_json::Value>(text)
            .ok()
            .and_then(|v| v.get("asset")?.get("version")?.as_str().map(String::from));
        let message = match version {
            Some(v) if !v.starts_with("2.") => {
                format!("glTF version {v}: alof reads glTF 2.0 (convert the file first)")
            }
            _ => format!("not a valid glTF 2.0 document: {e}"),
        };
        match glb_offset {
            Some(offset) => ParseError::byte(offset, format!("in the JSON chunk: {message}")),
            None if e.line() > 0 && !e.is_eof() => ParseError::line(e.line(), message),
            None => ParseError::eof(message),
        }
    })
}

/// The version, the required extensions and the references of the document.
fn check_document(root: &json::Root) -> PResult<()> {
    let v = &root.asset.version;
    if !v.starts_with("2.") {
        return Err(document_error(
            "asset",
            format!("glTF version {v}: alof reads glTF 2.0 (convert the file first)"),
        ));
    }
    let unknown: Vec<&str> = root
        .extensions_required
        .iter()
        .map(String::as_str)
        .filter(|e| !extension_is_understood(e))
        .collect();
    if !unknown.is_empty() {
        return Err(document_error(
            "extensionsRequired",
            format!(
                "the file requires {}, which alof cannot read (compressed or otherwise encoded \
                 geometry): decode it first, for example with gltf-transform",
                unknown.join(", ")
            ),
        ));
    }
    // Every reference is checked where it is followed (`get`, never `[]`): gltf-json's own
    // validation is not used, as it indexes some arrays unchecked (a POSITION accessor index
    // out of range panics) and refuses files that are readable (a POSITION without min/max).
    if let Some(scene) = root.scene
        && root.scenes.get(scene.value()).is_none()
    {
        return Err(document_error(
            "scene",
            format!(
                "the default scene is {}, but the file has {} scene(s)",
                scene.value(),
                root.scenes.len()
            ),
        ));
    }
    Ok(())
}

/// The buffers of the document, loaded when first used.
struct Buffers<'a> {
    root: &'a json::Root,
    bin: Option<&'a [u8]>,
    folder: Option<&'a Path>,
    loaded: Vec<Option<Cow<'a, [u8]>>>,
}

impl<'a> Buffers<'a> {
    /// The bytes of buffer `index` (its declared `byteLength`, checked against the data).
    fn get(&mut self, index: usize) -> PResult<&[u8]> {
        if self.loaded.get(index).is_some_and(Option::is_none) {
            let data = self.load(index)?;
            self.loaded[index] = Some(data);
        }
        match self.loaded.get(index) {
            Some(Some(data)) => Ok(data),
            _ => Err(element("buffer", index, "no such buffer")),
        }
    }

    fn load(&self, index: usize) -> PResult<Cow<'a, [u8]>> {
        let buffer = &self.root.buffers[index];
        let declared = buffer.byte_length.0;
        let err = |m: String| element("buffer", index, m);
        let data: Cow<'a, [u8]> = match &buffer.uri {
            None => match (index, self.bin) {
                (0, Some(bin)) => Cow::Borrowed(bin),
                (0, None) => return Err(err("no uri, and the file has no GLB BIN chunk".into())),
                _ => {
                    return Err(err(
                        "no uri: only the first buffer of a GLB may refer to its BIN chunk".into(),
                    ));
                }
            },
            Some(uri) if uri.len() >= 5 && uri[..5].eq_ignore_ascii_case("data:") => {
                Cow::Owned(decode_data_uri(uri).map_err(err)?)
            }
            Some(uri) => Cow::Owned(self.read_external(uri).map_err(err)?),
        };
        if (data.len() as u64) < declared {
            return Err(err(format!(
                "byteLength is {declared} but its data has {} bytes",
                data.len()
            )));
        }
        Ok(match data {
            Cow::Borrowed(b) => Cow::Borrowed(&b[..declared as usize]),
            Cow::Owned(mut v) => {
                v.truncate(declared as usize);
                Cow::Owned(v)
            }
        })
    }

    fn read_external(&self, uri: &str) -> Result<Vec<u8>, String> {
        let has_scheme = uri
            .split_once(':')
            .is_some_and(|(scheme, _)| is_uri_scheme(scheme));
        if has_scheme || uri.starts_with('/') || uri.starts_with('\\') {
            return Err(format!(
                "uri {}: not a relative file name; alof reads only buffers embedded in the file \
                 or in files beside it, never from the network (download it and refer to it by \
                 a relative uri)",
                shorten(uri)
            ));
        }
        let name = percent_decode(uri).ok_or_else(|| {
            format!(
                "uri {}: invalid percent-encoding or not UTF-8",
                shorten(uri)
            )
        })?;
        let Some(folder) = self.folder else {
            return Err(format!(
                "external buffer {name}: reading from bytes cannot resolve files; read the \
                 .gltf from its path"
            ));
        };
        let path = folder.join(&name);
        std::fs::read(&path)
            .map_err(|e| format!("cannot read the external buffer {}: {e}", path.display()))
    }
}

fn is_uri_scheme(s: &str) -> bool {
    let mut chars = s.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
        // A single letter is a Windows drive (C:\...), still not relative.
        || s.len() == 1
}

/// `uri` cut to a readable length for messages.
fn shorten(uri: &str) -> String {
    match uri.char_indices().nth(80) {
        Some((i, _)) => format!("'{}…'", &uri[..i]),
        None => format!("'{uri}'"),
    }
}

fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// The bytes of a `data:[type][;base64],DATA` URI (base64 only: glTF writers use nothing else).
fn decode_data_uri(uri: &str) -> Result<Vec<u8>, String> {
    let Some((header, payload)) = uri.split_once(',') else {
        return Err("data URI without a ',' before its data".into());
    };
    if !header.to_ascii_lowercase().ends_with(";base64") {
        return Err(format!(
            "data URI {}: only base64 data URIs are read",
            shorten(header)
        ));
    }
    base64::engine::general_purpose::STANDARD
        .decode(payload.trim_end())
        .map_err(|e| format!("data URI: invalid base64: {e}"))
}

/// One use of a mesh: its index, the world transform (column-major 4×4, f64) and whether it
/// reverses orientation.
struct Instance {
    mesh: usize,
    matrix: [f64; 16],
    flip: bool,
}

const IDENTITY: [f64; 16] = [
    1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
];

/// `a · b`, column-major.
fn mul(a: &[f64; 16], b: &[f64; 16]) -> [f64; 16] {
    std::array::from_fn(|i| {
        let (col, row) = (i / 4, i % 4);
        (0..4).map(|k| a[k * 4 + row] * b[col * 4 + k]).sum()
    })
}

fn local_matrix(node: &json::Node) -> [f64; 16] {
    if let Some(m) = node.matrix {
        return m.map(f64::from);
    }
    let t = node.translation.unwrap_or([0.0; 3]).map(f64::from);
    let s = node.scale.unwrap_or([1.0; 3]).map(f64::from);
    let q = node.rotation.unwrap_or_default().0.map(f64::from);
    let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    let [x, y, z, w] = if norm > 0.0 && norm.is_finite() {
        q.map(|c| c / norm)
    } else {
        [0.0, 0.0, 0.0, 1.0]
    };
    // Rotation matrix of the unit quaternion, columns scaled by s, then the translation.
    let r = [
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y + z * w),
        2.0 * (x * z - y * w),
        2.0 * (x * y - z * w),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z + x * w),
        2.0 * (x * z + y * w),
        2.0 * (y * z - x * w),
        1.0 - 2.0 * (x * x + y * y),
    ];
    [
        r[0] * s[0],
        r[1] * s[0],
        r[2] * s[0],
        0.0,
        r[3] * s[1],
        r[4] * s[1],
        r[5] * s[1],
        0.0,
        r[6] * s[2],
        r[7] * s[2],
        r[8] * s[2],
        0.0,
        t[0],
        t[1],
        t[2],
        1.0,
    ]
}

/// The determinant of the upper-left 3×3 block.
fn determinant3(m: &[f64; 16]) -> f64 {
    m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2])
        + m[8] * (m[1] * m[6] - m[5] * m[2])
}

/// The mesh instances of the scene, in depth-first order.
fn instances(root: &json::Root) -> PResult<Vec<Instance>> {
    if root.nodes.is_empty() {
        return Ok((0..root.meshes.len())
            .map(|mesh| Instance {
                mesh,
                matrix: IDENTITY,
                flip: false,
            })
            .collect());
    }
    let roots: Vec<usize> = match root.scene.and_then(|s| root.scenes.get(s.value())) {
        Some(scene) => scene.nodes.iter().map(|n| n.value()).collect(),
        None => {
            let mut has_parent = vec![false; root.nodes.len()];
            for node in &root.nodes {
                for child in node.children.iter().flatten() {
                    if let Some(p) = has_parent.get_mut(child.value()) {
                        *p = true;
                    }
                }
            }
            (0..root.nodes.len()).filter(|&n| !has_parent[n]).collect()
        }
    };
    let mut visited = vec![false; root.nodes.len()];
    let mut out = Vec::new();
    // Depth-first, children in order: push them reversed.
    let mut stack: Vec<(usize, [f64; 16])> = roots.iter().rev().map(|&n| (n, IDENTITY)).collect();
    while let Some((n, parent)) = stack.pop() {
        let Some(node) = root.nodes.get(n) else {
            return Err(element("node", n, "no such node"));
        };
        if std::mem::replace(&mut visited[n], true) {
            return Err(element(
                "node",
                n,
                "reached twice (a node loop, a node with two parents, or listed twice in the \
                 scene): glTF node hierarchies must be trees",
            ));
        }
        let matrix = mul(&parent, &local_matrix(node));
        if let Some(mesh) = node.mesh {
            out.push(Instance {
                mesh: mesh.value(),
                matrix,
                flip: determinant3(&matrix) < 0.0,
            });
        }
        for child in node.children.iter().flatten().rev() {
            stack.push((child.value(), matrix));
        }
    }
    Ok(out)
}

/// A triangle primitive's data as stored: positions, corner indices (all of them, before the
/// mode turns them into triangles), the mode, and TEXCOORD_0 flipped to alof's v.
struct Primitive {
    positions: Vec<[f64; 3]>,
    indices: Vec<u32>,
    mode: Mode,
    uv: Option<Vec<[f64; 2]>>,
}

impl Primitive {
    /// Vertices plus corner indices: what an instance of it costs.
    fn size(&self) -> u64 {
        (self.positions.len() + self.indices.len()) as u64
    }

    /// Calls `emit` with every triangle (local vertex indices).
    fn triangles(&self, mut emit: impl FnMut([u32; 3])) {
        let ix = &self.indices;
        match self.mode {
            Mode::Triangles => ix.chunks_exact(3).for_each(|t| emit([t[0], t[1], t[2]])),
            Mode::TriangleStrip => {
                for i in 0..ix.len().saturating_sub(2) {
                    let t = if i % 2 == 0 {
                        [ix[i], ix[i + 1], ix[i + 2]]
                    } else {
                        [ix[i], ix[i + 2], ix[i + 1]]
                    };
                    if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                        emit(t);
                    }
                }
            }
            Mode::TriangleFan => {
                for i in 1..ix.len().saturating_sub(1) {
                    let t = [ix[i], ix[i + 1], ix[0]];
                    if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                        emit(t);
                    }
                }
            }
            _ => {}
        }
    }
}

fn read_instances(
    root: &json::Root,
    buffers: &mut Buffers<'_>,
    instances: &[Instance],
    want_uv: bool,
) -> PResult<(RawMesh, Option<UvLayer>)> {
    // Decode each instanced mesh once.
    let mut decoded: Vec<Option<Vec<Primitive>>> = (0..root.meshes.len()).map(|_| None).collect();
    let mut stored = 0u64;
    let mut skipped = 0usize;
    for instance in instances {
        let m = instance.mesh;
        let Some(mesh) = root.meshes.get(m) else {
            return Err(element("mesh", m, "no such mesh"));
        };
        if decoded[m].is_some() {
            continue;
        }
        let mut primitives = Vec::new();
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let Checked::Valid(mode) = primitive.mode else {
                return Err(element(
                    "mesh",
                    m,
                    format!("primitive {p}: invalid mode (glTF modes are 0 to 6)"),
                ));
            };
            if !matches!(
                mode,
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            ) {
                skipped += 1;
                continue;
            }
            let decoded = read_primitive(root, buffers, (m, p), primitive, mode, want_uv)?;
            stored += decoded.size();
            primitives.push(decoded);
        }
        decoded[m] = Some(primitives);
    }
    let instanced: u64 = instances
        .iter()
        .flat_map(|i| decoded[i.mesh].iter().flatten())
        .map(Primitive::size)
        .sum();
    if instanced > stored.max(MAX_INSTANCED_ELEMENTS) {
        return Err(document_error(
            "nodes",
            format!(
                "the nodes instance the meshes' {stored} vertices and indices into \
                 {instanced}: more than alof reads (at most {MAX_INSTANCED_ELEMENTS}, or what \
                 the file stores)"
            ),
        ));
    }

    let mut w = Welder::new(0, 0);
    let mut uv: Vec<[f64; 2]> = Vec::new();
    let mut face_uv: Vec<u32> = Vec::new();
    // (with, without) TEXCOORD_0: the first primitive of each kind, for the mixed-case message.
    let mut with_uv: Option<(usize, usize)> = None;
    let mut without_uv: Option<(usize, usize)> = None;
    let mut local = Vec::new();
    for instance in instances {
        for (p, prim) in decoded[instance.mesh].iter().flatten().enumerate() {
            let slot = if prim.uv.is_some() {
                &mut with_uv
            } else {
                &mut without_uv
            };
            slot.get_or_insert((instance.mesh, p));
            let m = &instance.matrix;
            local.clear();
            local.extend(prim.positions.iter().map(|q| {
                let x = std::array::from_fn(|r| {
                    m[r] * q[0] + m[4 + r] * q[1] + m[8 + r] * q[2] + m[12 + r]
                });
                w.vertex(x)
            }));
            let uv_base = uv.len();
            if let Some(t) = &prim.uv {
                uv.extend_from_slice(t);
            }
            prim.triangles(|t| {
                let t = if instance.flip { [t[0], t[2], t[1]] } else { t };
                for c in t {
                    w.mesh.face_indices.push(local[c as usize]);
                    if prim.uv.is_some() {
                        // In range: uv_base + c < uv.len() ≤ the number of corners so far.
                        face_uv.push((uv_base + c as usize) as u32);
                    }
                }
                w.mesh.end_face();
            });
        }
    }
    if uv.len() > u32::MAX as usize {
        return Err(document_error(
            "meshes",
            "more than 4 294 967 295 texture coordinates",
        ));
    }
    let mesh = w.finish()?;
    if mesh.n_faces() == 0 {
        let why = if instances.is_empty() {
            "no node of the scene has a mesh".to_string()
        } else if skipped > 0 {
            format!("its {skipped} primitive(s) are points or lines")
        } else {
            "its triangle primitives are empty".to_string()
        };
        return Err(ParseError::eof(format!("the file has no triangles: {why}")));
    }
    let layer = match (want_uv, with_uv, without_uv) {
        (true, Some(_), None) => Some(UvLayer {
            uv,
            face_uv_indices: face_uv,
        }),
        (true, Some((wm, wp)), Some((om, op))) => {
            return Err(element(
                "mesh",
                om,
                format!(
                    "primitive {op} has no TEXCOORD_0 but mesh {wm} primitive {wp} has: give \
                     every primitive texture coordinates, or none"
                ),
            ));
        }
        _ => None,
    };
    Ok((mesh, layer))
}

/// Primitive `p` of mesh `m`, a triangle `mode`.
fn read_primitive(
    root: &json::Root,
    buffers: &mut Buffers<'_>,
    (m, p): (usize, usize),
    primitive: &json::mesh::Primitive,
    mode: Mode,
    want_uv: bool,
) -> PResult<Primitive> {
    let attribute = |s: Semantic| {
        primitive
            .attributes
            .get(&Checked::Valid(s))
            .map(|a| a.value())
    };
    let Some(position) = attribute(Semantic::Positions) else {
        return Err(element(
            "mesh",
            m,
            format!("primitive {p} has no POSITION attribute"),
        ));
    };
    let what = |name: &str| format!("mesh {m} primitive {p} {name}");
    let positions = read_floats::<3>(root, buffers, position, &what("POSITION"))?;
    let n = positions.len();
    let indices = match primitive.indices {
        Some(a) => {
            let indices = read_indices(root, buffers, a.value(), &what("indices"))?;
            if let Some((k, &i)) = indices.iter().enumerate().find(|&(_, &i)| i as usize >= n) {
                return Err(element(
                    "accessor",
                    a.value(),
                    format!(
                        "{}: index {k} is {i}, out of range ({n} vertices)",
                        what("indices")
                    ),
                ));
            }
            indices
        }
        None => {
            let n32 = u32::try_from(n).map_err(|_| {
                element("mesh", m, format!("primitive {p}: more than 2³² vertices"))
            })?;
            (0..n32).collect()
        }
    };
    let uv = match attribute(Semantic::TexCoords(0)) {
        Some(a) if want_uv => {
            let t = read_floats::<2>(root, buffers, a, &what("TEXCOORD_0"))?;
            if t.len() != n {
                return Err(element(
                    "accessor",
                    a,
                    format!(
                        "{}: {} values for {n} vertices (POSITION): must be as many",
                        what("TEXCOORD_0"),
                        t.len()
                    ),
                ));
            }
            Some(t.into_iter().map(|[s, t]| [s, 1.0 - t]).collect())
        }
        _ => None,
    };
    Ok(Primitive {
        positions,
        indices,
        mode,
        uv,
    })
}

/// An accessor's bytes after checking every bound: the element stride, the count, the
/// component type and whether integers are normalized; `data[i * stride..]` is element `i`.
struct Raw<'b> {
    data: &'b [u8],
    stride: usize,
    count: usize,
    component: ComponentType,
    normalized: bool,
}

fn component_size(c: ComponentType) -> usize {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

fn accessor_bytes<'b>(
    root: &json::Root,
    buffers: &'b mut Buffers<'_>,
    a: usize,
    what: &str,
    want: Type,
) -> PResult<Raw<'b>> {
    let err = |m: String| element("accessor", a, format!("{what}: {m}"));
    let Some(accessor) = root.accessors.get(a) else {
        return Err(element("accessor", a, format!("{what}: no such accessor")));
    };
    let (Checked::Valid(type_), Checked::Valid(component)) =
        (accessor.type_, accessor.component_type)
    else {
        return Err(err("invalid type or componentType".into()));
    };
    let component = component.0;
    if type_ != want {
        return Err(err(format!(
            "type {type_:?}, expected {want:?}",
            type_ = type_,
            want = want
        )));
    }
    if accessor.sparse.is_some() {
        return Err(err(
            "sparse accessors are not supported: densify the file first, for example with \
             gltf-transform"
                .into(),
        ));
    }
    let count = accessor.count.0;
    let Some(view_index) = accessor.buffer_view else {
        return Err(err("no bufferView".into()));
    };
    let v = view_index.value();
    let Some(view) = root.buffer_views.get(v) else {
        return Err(err(format!("no buffer view {v}")));
    };
    let element_size = (component_size(component) * type_.multiplicity()) as u64;
    let stride = view.byte_stride.map_or(element_size, |s| s.0 as u64);
    if stride < element_size {
        return Err(err(format!(
            "byteStride {stride} of buffer view {v} is smaller than an element ({element_size} \
             bytes)"
        )));
    }
    let buffer = view.buffer.value();
    let view_offset = view.byte_offset.map_or(0, |o| o.0);
    let view_length = view.byte_length.0;
    let offset = accessor.byte_offset.map_or(0, |o| o.0);
    let data = buffers.get(buffer)?;
    let view_end = view_offset
        .checked_add(view_length)
        .filter(|&e| e <= data.len() as u64)
        .ok_or_else(|| {
            element(
                "bufferView",
                v,
                format!(
                    "bytes {view_offset}..+{view_length} run past the end of buffer {buffer} \
                     ({} bytes)",
                    data.len()
                ),
            )
        })?;
    if count == 0 {
        return Ok(Raw {
            data: &[],
            stride: stride as usize,
            count: 0,
            component,
            normalized: accessor.normalized,
        });
    }
    let needed = (count - 1)
        .checked_mul(stride)
        .and_then(|x| x.checked_add(element_size))
        .and_then(|x| x.checked_add(offset));
    match needed {
        Some(needed) if needed <= view_length => {
            let start = (view_offset + offset) as usize;
            let end = (view_offset + needed) as usize;
            debug_assert!(end as u64 <= view_end);
            Ok(Raw {
                data: &data[start..end],
                stride: stride as usize,
                count: count as usize,
                component,
                normalized: accessor.normalized,
            })
        }
        _ => Err(err(format!(
            "{count} elements of {element_size} bytes (stride {stride}) from byte {offset} do \
             not fit in buffer view {v} ({view_length} bytes)"
        ))),
    }
}

/// Component `k` of an element, as f64 (normalized integers mapped as glTF specifies).
#[inline]
fn component(raw: &Raw<'_>, at: usize) -> f64 {
    let d = raw.data;
    match raw.component {
        ComponentType::F32 => {
            f64::from(f32::from_le_bytes([d[at], d[at + 1], d[at + 2], d[at + 3]]))
        }
        ComponentType::U32 => {
            f64::from(u32::from_le_bytes([d[at], d[at + 1], d[at + 2], d[at + 3]]))
        }
        ComponentType::I8 => {
            let c = f64::from(d[at] as i8);
            if raw.normalized {
                (c / 127.0).max(-1.0)
            } else {
                c
            }
        }
        ComponentType::U8 => {
            let c = f64::from(d[at]);
            if raw.normalized { c / 255.0 } else { c }
        }
        ComponentType::I16 => {
            let c = f64::from(i16::from_le_bytes([d[at], d[at + 1]]));
            if raw.normalized {
                (c / 32767.0).max(-1.0)
            } else {
                c
            }
        }
        ComponentType::U16 => {
            let c = f64::from(u16::from_le_bytes([d[at], d[at + 1]]));
            if raw.normalized { c / 65535.0 } else { c }
        }
    }
}

/// A VEC`N` accessor as f64.
fn read_floats<const N: usize>(
    root: &json::Root,
    buffers: &mut Buffers<'_>,
    a: usize,
    what: &str,
) -> PResult<Vec<[f64; N]>> {
    let want = if N == 3 { Type::Vec3 } else { Type::Vec2 };
    let raw = accessor_bytes(root, buffers, a, what, want)?;
    if raw.component == ComponentType::U32 {
        return Err(element(
            "accessor",
            a,
            format!("{what}: UNSIGNED_INT is not allowed for vertex attributes"),
        ));
    }
    let size = component_size(raw.component);
    Ok((0..raw.count)
        .map(|i| std::array::from_fn(|k| component(&raw, i * raw.stride + k * size)))
        .collect())
}

/// An index accessor (SCALAR, unsigned integers, not normalized).
fn read_indices(
    root: &json::Root,
    buffers: &mut Buffers<'_>,
    a: usize,
    what: &str,
) -> PResult<Vec<u32>> {
    let raw = accessor_bytes(root, buffers, a, what, Type::Scalar)?;
    let d = raw.data;
    let s = raw.stride;
    let out = match raw.component {
        ComponentType::U8 => (0..raw.count).map(|i| u32::from(d[i * s])).collect(),
        ComponentType::U16 => (0..raw.count)
            .map(|i| u32::from(u16::from_le_bytes([d[i * s], d[i * s + 1]])))
            .collect(),
        ComponentType::U32 => (0..raw.count)
            .map(|i| u32::from_le_bytes([d[i * s], d[i * s + 1], d[i * s + 2], d[i * s + 3]]))
            .collect(),
        other => {
            return Err(element(
                "accessor",
                a,
                format!(
                    "{what}: component type {other:?}; indices must be UNSIGNED_BYTE, \
                     UNSIGNED_SHORT or UNSIGNED_INT"
                ),
            ));
        }
    };
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Positions, uvs, faces, face uvs.
    type Arrays = (Vec<[f64; 3]>, Vec<[f64; 2]>, Vec<[u32; 3]>, Vec<[u32; 3]>);
    use crate::gltf_write::{GltfContainer, gltf_with_uv_bytes};
    use crate::test_support::expect_error;
    use crate::write::ObjWithUv;
    use serde_json::{Value, json};

    fn read(data: &[u8]) -> PResult<(RawMesh, Option<UvLayer>)> {
        parse(data, None, true)
    }

    fn ok(data: &[u8]) -> (RawMesh, Option<UvLayer>) {
        let (m, uv) = read(data).unwrap_or_else(|e| panic!("{e:?}"));
        m.check_invariants().unwrap();
        if let Some(uv) = &uv {
            assert_eq!(uv.face_uv_indices.len(), m.face_indices.len());
        }
        (m, uv)
    }

    /// A glTF JSON document with one buffer holding `bin` as a data URI, and the given
    /// buffer views, accessors, meshes, nodes and scenes (serde_json values; `extra` merged in
    /// at the top level).
    fn doc(bin: &[u8], extra: Value) -> Vec<u8> {
        let mut d = json!({
            "asset": {"version": "2.0"},
            "buffers": [{
                "byteLength": bin.len(),
                "uri": format!(
                    "data:application/octet-stream;base64,{}",
                    base64::engine::general_purpose::STANDARD.encode(bin)
                )
            }]
        });
        for (k, v) in extra.as_object().unwrap() {
            d[k] = v.clone();
        }
        serde_json::to_vec(&d).unwrap()
    }

    fn f32s(values: &[f32]) -> Vec<u8> {
        values.iter().flat_map(|x| x.to_le_bytes()).collect()
    }

    /// A unit square as two triangles: 4 positions (48 bytes) then 6 u16 indices (12 bytes).
    fn square_bin() -> Vec<u8> {
        let mut bin = f32s(&[0., 0., 0., 1., 0., 0., 1., 1., 0., 0., 1., 0.]);
        for i in [0u16, 1, 2, 0, 2, 3] {
            bin.extend(i.to_le_bytes());
        }
        bin
    }

    fn square_views() -> Value {
        json!([
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 12}
        ])
    }

    fn square_accessors() -> Value {
        json!([
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ])
    }

    fn square(nodes: Value, scene: Value) -> Vec<u8> {
        let mut extra = json!({
            "bufferViews": square_views(),
            "accessors": square_accessors(),
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
            "nodes": nodes,
        });
        if !scene.is_null() {
            extra["scenes"] = json!([{"nodes": scene}]);
            extra["scene"] = json!(0);
        }
        doc(&square_bin(), extra)
    }

    fn triangles(m: &RawMesh) -> Vec<[[f64; 3]; 3]> {
        (0..m.n_faces())
            .map(|f| {
                let t = m.face(f);
                [0, 1, 2].map(|c| m.positions[t[c] as usize])
            })
            .collect()
    }

    /// A small seam mesh: a strip of 3 quads wrapped half around, cut between the last and
    /// the first column (so the uv of the seam's vertices differ on its two sides).
    fn seam_obj() -> Arrays {
        let mut positions = Vec::new();
        for row in 0..2 {
            for col in 0..4 {
                let a = std::f64::consts::PI * f64::from(col) / 3.0;
                positions.push([a.cos() * 3.7, a.sin() * 3.7, f64::from(row) * 1.3 + 0.1]);
            }
        }
        // A closed loop of 4 columns: column 3 connects back to column 0 across the seam.
        let mut uv = Vec::new();
        for row in 0..2 {
            for col in 0..5 {
                uv.push([
                    f64::from(col) / 4.0 + 0.01,
                    f64::from(row) * 0.7 + 0.123_456_789,
                ]);
            }
        }
        let mut faces = Vec::new();
        let mut face_uv = Vec::new();
        for col in 0..4u32 {
            let next = (col + 1) % 4;
            let (a, b, c, d) = (col, next, 4 + next, 4 + col);
            let (ta, tb, tc, td) = (col, col + 1, 5 + col + 1, 5 + col);
            faces.push([a, b, c]);
            face_uv.push([ta, tb, tc]);
            faces.push([a, c, d]);
            face_uv.push([ta, tc, td]);
        }
        (positions, uv, faces, face_uv)
    }

    #[test]
    fn written_files_read_back_with_the_same_triangles_positions_and_uvs() {
        let (p, uv, f, fu) = seam_obj();
        let obj = ObjWithUv {
            comment: "seam test",
            positions: &p,
            uv: &uv,
            faces: &f,
            face_uv: &fu,
        };
        for container in [GltfContainer::Binary, GltfContainer::Embedded] {
            let bytes = gltf_with_uv_bytes(&obj, container).unwrap();
            assert_eq!(
                bytes.starts_with(b"glTF"),
                container == GltfContainer::Binary
            );
            let (m, layer) = ok(&bytes);
            let layer = layer.expect("TEXCOORD_0 read");
            // Welding undoes the seam split: one vertex per input position.
            assert_eq!(m.positions.len(), p.len());
            assert_eq!(m.n_faces(), f.len());
            // The uvs: one per glTF vertex, i.e. per (position, uv) pair: 8 positions + the
            // 2 seam vertices' second uvs.
            assert_eq!(layer.uv.len(), 10);
            for (t, face) in f.iter().enumerate() {
                let got = m.face(t);
                for c in 0..3 {
                    let want = p[face[c] as usize];
                    let back = m.positions[got[c] as usize];
                    for k in 0..3 {
                        assert_eq!(back[k], want[k] as f32 as f64, "face {t} corner {c}");
                    }
                    let [u, v] = uv[fu[t][c] as usize];
                    let [bu, bv] = layer.uv[layer.face_uv_indices[3 * t + c] as usize];
                    assert_eq!(bu, u as f32 as f64);
                    // Flipped on the way out (1 - v rounded to f32) and back.
                    assert_eq!(bv, 1.0 - f64::from((1.0 - v) as f32));
                    assert!((bv - v).abs() <= 6e-8, "{bv} vs {v}");
                }
            }
            // The glTF vertices were split at the seam: corners of the same input vertex on
            // the two sides have distinct uv indices.
            let mut uvs_of_vertex_0 = std::collections::BTreeSet::new();
            for (k, &v) in m.face_indices.iter().enumerate() {
                if m.positions[v as usize] == m.positions[m.face(0)[0] as usize] {
                    uvs_of_vertex_0.insert(layer.face_uv_indices[k]);
                }
            }
            assert_eq!(uvs_of_vertex_0.len(), 2);
        }
    }

    #[test]
    fn written_documents_are_valid_for_gltf_json_with_exact_bounds_and_unit_normals() {
        let (p, uv, f, fu) = seam_obj();
        let obj = ObjWithUv {
            comment: "",
            positions: &p,
            uv: &uv,
            faces: &f,
            face_uv: &fu,
        };
        let text = gltf_with_uv_bytes(&obj, GltfContainer::Embedded).unwrap();
        let root = json::Root::from_slice(&text).unwrap();
        check_document(&root).unwrap();
        let prim = &root.meshes[0].primitives[0];
        let pos = &root.accessors[prim.attributes[&Checked::Valid(Semantic::Positions)].value()];
        assert_eq!(pos.count.0, 10);
        let mut buffers = Buffers {
            root: &root,
            bin: None,
            folder: None,
            loaded: vec![None; 1],
        };
        let positions = read_floats::<3>(&root, &mut buffers, 0, "p").unwrap();
        let lo: Vec<f64> = (0..3)
            .map(|k| positions.iter().map(|q| q[k]).fold(f64::INFINITY, f64::min))
            .collect();
        assert_eq!(pos.min.as_ref().unwrap(), &json!(lo));
        let normals = read_floats::<3>(&root, &mut buffers, 1, "n").unwrap();
        for n in normals {
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert!((len - 1.0).abs() < 1e-6);
        }
        let indices = &root.accessors[prim.indices.unwrap().value()];
        assert!(matches!(
            indices.component_type,
            Checked::Valid(json::accessor::GenericComponentType(ComponentType::U16))
        ));
        assert!(root.asset.extras.is_none());
    }

    #[test]
    fn node_transforms_apply_parents_first_and_mirrors_reverse_the_winding() {
        // Node 0 translates by (10, 0, 0) and has child 1, which scales x by -1 (a mirror) and
        // holds the mesh; node 2 holds the mesh untransformed (a matrix form of identity).
        let bytes = square(
            json!([
                {"translation": [10.0, 0.0, 0.0], "children": [1]},
                {"scale": [-1.0, 1.0, 1.0], "mesh": 0},
                {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1], "mesh": 0}
            ]),
            json!([0, 2]),
        );
        let (m, uv) = ok(&bytes);
        assert!(uv.is_none());
        let t = triangles(&m);
        assert_eq!(t.len(), 4);
        // Mirrored then translated: x ↦ 10 - x, winding reversed (corners 1 and 2 swapped).
        assert_eq!(t[0], [[10.0, 0.0, 0.0], [9.0, 1.0, 0.0], [9.0, 0.0, 0.0]]);
        // The z-translated copy.
        assert_eq!(t[2], [[0.0, 0.0, 5.0], [1.0, 0.0, 5.0], [1.0, 1.0, 5.0]]);
        // Normals of the mirrored copy still point +z (counter-clockwise seen from +z).
        let [a, b, c] = t[0];
        let cross_z = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        assert!(cross_z > 0.0);
        // A rotation of 90° about z: (x, y) ↦ (-y, x).
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let bytes = square(
            json!([{"rotation": [0.0, 0.0, h, h], "mesh": 0}]),
            json!([0]),
        );
        let t = triangles(&ok(&bytes).0);
        for (got, want) in t[0][1].iter().zip([0.0, 1.0, 0.0]) {
            assert!((got - want).abs() < 1e-7, "{:?}", t[0]);
        }
        // Without a scene: every root node (node 1 is node 0's child).
        let bytes = square(
            json!([{"children": [1]}, {"mesh": 0}, {"mesh": 0, "translation": [0, 0, 1]}]),
            Value::Null,
        );
        assert_eq!(ok(&bytes).0.n_faces(), 4);
    }

    #[test]
    fn positions_are_welded_across_primitives_and_instances() {
        // Two instances of the square at the same place weld into one set of 4 vertices.
        let bytes = square(json!([{"mesh": 0}, {"mesh": 0}]), json!([0, 1]));
        let (m, _) = ok(&bytes);
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.n_faces(), 4);
    }

    #[test]
    fn strips_fans_non_indexed_and_points_are_converted_or_skipped() {
        // Five vertices along a zigzag; strip, fan, triangles without indices, points.
        let bin = f32s(&[0., 0., 0., 0., 1., 0., 1., 0., 0., 1., 1., 0., 2., 0., 0.]);
        let mut bin = bin;
        for i in [0u8, 1, 2, 3, 4, 4] {
            bin.push(i);
        }
        let bytes = doc(
            &bin,
            json!({
                "bufferViews": [
                    {"buffer": 0, "byteLength": 60},
                    {"buffer": 0, "byteOffset": 60, "byteLength": 6}
                ],
                "accessors": [
                    {"bufferView": 0, "componentType": 5126, "count": 5, "type": "VEC3"},
                    {"bufferView": 1, "componentType": 5121, "count": 6, "type": "SCALAR"},
                    {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}
                ],
                "meshes": [{"primitives": [
                    {"attributes": {"POSITION": 0}, "indices": 1, "mode": 5},
                    {"attributes": {"POSITION": 0}, "mode": 6},
                    {"attributes": {"POSITION": 2}},
                    {"attributes": {"POSITION": 0}, "mode": 0}
                ]}],
                "nodes": [{"mesh": 0}],
                "scenes": [{"nodes": [0]}],
                "scene": 0
            }),
        );
        let (m, _) = ok(&bytes);
        let faces: Vec<Vec<u32>> = (0..m.n_faces()).map(|f| m.face(f).to_vec()).collect();
        assert_eq!(
            faces,
            vec![
                // Strip 0 1 2 3 4 4: (0 1 2), (1 3 2), (2 3 4); (3 4 4) is glue, dropped.
                vec![0, 1, 2],
                vec![1, 3, 2],
                vec![2, 3, 4],
                // Fan over 0..5: (1 2 0), (2 3 0), (3 4 0).
                vec![1, 2, 0],
                vec![2, 3, 0],
                vec![3, 4, 0],
                // Non-indexed triangles: the first 3 vertices.
                vec![0, 1, 2],
            ]
        );
    }

    #[test]
    fn quantized_and_strided_attributes_are_decoded() {
        // POSITION as i16 (not normalized) interleaved with TEXCOORD_0 as normalized u16:
        // stride 12 = 6 bytes position + 2 padding + 4 bytes uv.
        let mut bin = Vec::new();
        for (p, t) in [
            ([0i16, 0, 0], [0u16, 65535]),
            ([100, 0, 0], [65535, 65535]),
            ([0, -100, 7], [0, 0]),
        ] {
            for x in p {
                bin.extend(x.to_le_bytes());
            }
            bin.extend([0, 0]);
            for x in t {
                bin.extend(x.to_le_bytes());
            }
        }
        let bytes = doc(
            &bin,
            json!({
                "extensionsUsed": ["KHR_mesh_quantization"],
                "extensionsRequired": ["KHR_mesh_quantization"],
                "bufferViews": [{"buffer": 0, "byteLength": 36, "byteStride": 12}],
                "accessors": [
                    {"bufferView": 0, "componentType": 5122, "count": 3, "type": "VEC3"},
                    {"bufferView": 0, "byteOffset": 8, "componentType": 5123,
                     "normalized": true, "count": 3, "type": "VEC2"}
                ],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}}]}]
            }),
        );
        let (m, uv) = ok(&bytes);
        assert_eq!(
            m.positions,
            vec![[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [0.0, -100.0, 7.0]]
        );
        assert_eq!(uv.unwrap().uv, vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
    }

    #[test]
    fn external_buffers_are_read_beside_the_file_and_urls_are_refused() {
        let dir = std::env::temp_dir().join(format!("alof-gltf-ext-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("my square.bin"), square_bin()).unwrap();
        let with_uri = |uri: &str| {
            let mut d: Value =
                serde_json::from_slice(&square(json!([{"mesh": 0}]), json!([0]))).unwrap();
            d["buffers"][0]["uri"] = json!(uri);
            serde_json::to_vec(&d).unwrap()
        };
        let (m, _) = parse(&with_uri("my%20square.bin"), Some(&dir), false).unwrap();
        assert_eq!(m.n_faces(), 2);
        let e = parse(&with_uri("my%20square.bin"), None, false).unwrap_err();
        assert!(e.message.contains("read the .gltf from its path"), "{e:?}");
        let e = parse(&with_uri("missing.bin"), Some(&dir), false).unwrap_err();
        assert_eq!(
            e.location,
            Location::Element {
                kind: "buffer",
                index: Some(0)
            }
        );
        assert!(e.message.contains("missing.bin"), "{e:?}");
        for uri in [
            "https://example.com/a.bin",
            "file:///etc/passwd",
            "/etc/passwd",
            "C:\\a.bin",
        ] {
            let e = parse(&with_uri(uri), Some(&dir), false).unwrap_err();
            assert!(e.message.contains("never from the network"), "{uri}: {e:?}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_documents_are_errors_naming_the_element() {
        let base: Value =
            serde_json::from_slice(&square(json!([{"mesh": 0}]), json!([0]))).unwrap();
        type Case = (Box<dyn Fn(&mut Value)>, &'static str, &'static str);
        let cases: Vec<Case> = vec![
            (
                Box::new(|d| d["accessors"][1]["count"] = json!(7)),
                "accessor 1",
                "do not fit in buffer view 1",
            ),
            (
                Box::new(|d| d["bufferViews"][1]["byteLength"] = json!(1000)),
                "bufferView 1",
                "run past the end of buffer 0",
            ),
            (
                Box::new(|d| d["buffers"][0]["byteLength"] = json!(1000)),
                "buffer 0",
                "byteLength is 1000 but its data has 60 bytes",
            ),
            (
                Box::new(|d| d["meshes"][0]["primitives"][0]["indices"] = json!(9)),
                "accessor 9",
                "mesh 0 primitive 0 indices: no such accessor",
            ),
            (
                Box::new(|d| d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(9)),
                "accessor 9",
                "mesh 0 primitive 0 POSITION: no such accessor",
            ),
            (
                Box::new(|d| d["nodes"][0]["mesh"] = json!(3)),
                "mesh 3",
                "no such mesh",
            ),
            (
                Box::new(|d| d["scenes"][0]["nodes"] = json!([0, 5])),
                "node 5",
                "no such node",
            ),
            (
                Box::new(|d| d["scene"] = json!(1)),
                "scene",
                "the default scene is 1, but the file has 1 scene(s)",
            ),
            (
                Box::new(|d| d["accessors"][0]["bufferView"] = json!(4)),
                "accessor 0",
                "no buffer view 4",
            ),
            (
                Box::new(|d| d["bufferViews"][0]["buffer"] = json!(2)),
                "buffer 2",
                "no such buffer",
            ),
            (
                Box::new(|d| d["accessors"][0]["componentType"] = json!(5000)),
                "accessor 0",
                "invalid type or componentType",
            ),
            (
                Box::new(|d| {
                    d["accessors"][0]["sparse"] = json!({"count": 1,
                    "indices": {"bufferView": 1, "componentType": 5123},
                    "values": {"bufferView": 0}})
                }),
                "accessor 0",
                "sparse accessors are not supported",
            ),
            (
                Box::new(|d| {
                    d["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
                    d["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
                }),
                "extensionsRequired",
                "requires KHR_draco_mesh_compression",
            ),
            (
                Box::new(|d| d["nodes"] = json!([{"mesh": 0, "children": [0]}])),
                "node 0",
                "reached twice",
            ),
            (
                Box::new(|d| d["meshes"][0]["primitives"][0]["mode"] = json!(1)),
                "end of file",
                "no triangles: its 1 primitive(s) are points or lines",
            ),
            (
                Box::new(|d| d["meshes"][0]["primitives"][0]["mode"] = json!(9)),
                "mesh 0",
                "primitive 0: invalid mode",
            ),
            (
                Box::new(|d| d["nodes"] = json!([{}])),
                "end of file",
                "no node of the scene has a mesh",
            ),
            (
                Box::new(|d| d["accessors"][1]["type"] = json!("VEC2")),
                "accessor 1",
                "expected Scalar",
            ),
            (
                Box::new(|d| d["asset"]["version"] = json!("1.0")),
                "asset",
                "glTF version 1.0",
            ),
            (
                Box::new(|d| {
                    d["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@")
                }),
                "buffer 0",
                "invalid base64",
            ),
        ];
        for (edit, location, message) in cases {
            let mut d = base.clone();
            edit(&mut d);
            let bytes = serde_json::to_vec(&d).unwrap();
            let e = expect_error(&bytes, read(&bytes));
            assert_eq!(e.location.to_string(), location, "{e:?}");
            assert!(e.message.contains(message), "{e:?}");
        }
        // An index out of range of the POSITION accessor.
        let mut bin = square_bin();
        bin[48 + 10] = 4;
        let bytes = doc(
            &bin,
            json!({"bufferViews": square_views(), "accessors": square_accessors(),
                   "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}]}),
        );
        let e = expect_error(&bytes, read(&bytes));
        assert!(
            e.message
                .contains("index 5 is 4, out of range (4 vertices)"),
            "{e:?}"
        );
        // Not JSON at all, JSON but not glTF, and JSON errors name their line.
        let e = expect_error(
            b"{\n\"asset\": {\"version\": \"2.0\"},\n\"nodes\": 7}",
            read(b"{\n\"asset\": {\"version\": \"2.0\"},\n\"nodes\": 7}"),
        );
        assert_eq!(e.location, Location::Line(3), "{e:?}");
        let e = expect_error(b"[1, 2]", read(b"[1, 2]"));
        assert!(e.message.contains("not a valid glTF 2.0 document"), "{e:?}");
        // glTF 1.0 has objects where 2.0 has arrays.
        let v1 = br#"{"asset": {"version": "1.0"}, "accessors": {"a": {}}}"#;
        let e = expect_error(v1, read(v1));
        assert!(
            e.message.contains("glTF version 1.0: alof reads glTF 2.0"),
            "{e:?}"
        );
    }

    #[test]
    fn mixed_texture_coordinates_are_an_error_for_the_uv_reader_only() {
        let bin = {
            let mut b = square_bin();
            b.extend(f32s(&[0., 0., 1., 0., 1., 1., 0., 1.]));
            b
        };
        let bytes = doc(
            &bin,
            json!({
                "bufferViews": [
                    {"buffer": 0, "byteLength": 48},
                    {"buffer": 0, "byteOffset": 48, "byteLength": 12},
                    {"buffer": 0, "byteOffset": 60, "byteLength": 32}
                ],
                "accessors": [
                    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
                    {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"},
                    {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}
                ],
                "meshes": [
                    {"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 2}, "indices": 1}]},
                    {"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}
                ]
            }),
        );
        assert_eq!(parse(&bytes, None, false).unwrap().0.n_faces(), 4);
        let e = expect_error(&bytes, read(&bytes));
        assert_eq!(e.location.to_string(), "mesh 1");
        assert!(
            e.message
                .contains("has no TEXCOORD_0 but mesh 0 primitive 0 has"),
            "{e:?}"
        );
    }

    #[test]
    fn instancing_beyond_the_cap_is_an_error() {
        // A primitive of 4 vertices and 2^20 u8 indices, instanced by 129 nodes: 129·(2^20 +
        // 4) elements > 2^27, from a file of 1.4 MB.
        let count = 1usize << 20;
        let mut bin = f32s(&[0., 0., 0., 1., 0., 0., 1., 1., 0., 0., 1., 0.]);
        bin.extend((0..count).map(|i| (i % 3) as u8));
        let n = (MAX_INSTANCED_ELEMENTS as usize).div_ceil(count) + 1;
        let extra = |instances: usize| {
            let mut nodes = vec![json!({"children": (1..=instances).collect::<Vec<_>>()})];
            nodes.extend(std::iter::repeat_n(json!({"mesh": 0}), instances));
            json!({
                "bufferViews": [
                    {"buffer": 0, "byteLength": 48},
                    {"buffer": 0, "byteOffset": 48, "byteLength": count}
                ],
                "accessors": [
                    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
                    {"bufferView": 1, "componentType": 5121, "count": count, "type": "SCALAR"}
                ],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
                "nodes": nodes,
                "scenes": [{"nodes": [0]}],
                "scene": 0
            })
        };
        let bytes = doc(&bin, extra(n));
        let e = expect_error(&bytes[..200], read(&bytes));
        assert!(
            e.message.contains(&format!(
                "instance the meshes' {} vertices and indices into {}",
                count + 4,
                n * (count + 4)
            )),
            "{e:?}"
        );
        // Two instances are fine.
        assert_eq!(ok(&doc(&bin, extra(2))).0.n_faces(), 2 * count / 3);
    }

    #[test]
    fn damaged_glb_files_are_errors_not_panics() {
        let (p, uv, f, fu) = seam_obj();
        let obj = ObjWithUv {
            comment: "x",
            positions: &p,
            uv: &uv,
            faces: &f,
            face_uv: &fu,
        };
        let glb = gltf_with_uv_bytes(&obj, GltfContainer::Binary).unwrap();
        ok(&glb);
        // Every truncation.
        for n in 0..glb.len() {
            let e = expect_error(&glb[..n], read(&glb[..n]));
            assert!(!e.message.is_empty());
        }
        let e = expect_error(&glb[..100], read(&glb[..100]));
        assert!(e.message.contains("truncated or damaged"), "{e:?}");
        // Every single-byte corruption: no panic; whatever is accepted is a valid mesh.
        for at in 0..glb.len() {
            for x in [0x00, 0xff, 0x80] {
                let mut bad = glb.clone();
                bad[at] ^= x | 1;
                if let Ok((m, uv)) = read(&bad) {
                    m.check_invariants().unwrap();
                    if let Some(uv) = uv {
                        assert_eq!(uv.face_uv_indices.len(), m.face_indices.len());
                        assert!(
                            uv.face_uv_indices
                                .iter()
                                .all(|&i| (i as usize) < uv.uv.len())
                        );
                    }
                }
            }
        }
        // A header that announces another length, another version, a chunk too long.
        let mut bad = glb.clone();
        bad[8] ^= 4;
        assert_eq!(read(&bad).unwrap_err().location, Location::Byte(8));
        let mut bad = glb.clone();
        bad[4] = 1;
        assert!(read(&bad).unwrap_err().message.contains("GLB version 1"));
        let mut bad = glb.clone();
        bad[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(
            read(&bad)
                .unwrap_err()
                .message
                .contains("runs past the end")
        );
        // Unknown chunks after the BIN chunk are skipped.
        let mut extended = glb.clone();
        extended.extend(4u32.to_le_bytes());
        extended.extend(b"XTRA");
        extended.extend([1, 2, 3, 4]);
        let length = extended.len() as u32;
        extended[8..12].copy_from_slice(&length.to_le_bytes());
        assert_eq!(ok(&extended).0, ok(&glb).0);
    }
}
