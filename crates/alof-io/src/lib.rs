//! Mesh readers and writers for alof.
//!
//! Reads OBJ, OFF (ascii and `OFF BINARY`), PLY (ascii, binary little and big endian), STL
//! (ascii and binary) and glTF 2.0 (`.glb`, `.gltf`), each optionally gzip-compressed (`.gz`),
//! into a [`RawMesh`]: positions and polygons exactly as the file lists them (0-based indices
//! into the file's own vertex list; STL and glTF corners welded by position). Errors name the
//! file and the line (text formats), byte offset (binary formats) or element (glTF) and say what
//! is wrong. Writes OBJ ([`write_obj_with_uv`]) and glTF ([`write_gltf_with_uv`]) with UVs.
//! Writers go through a temporary file in the destination folder that is renamed at the end, so
//! a failed write never leaves a partial file behind.
//!
//! ```no_run
//! use std::path::Path;
//! let mesh = alof_io::read_path(Path::new("bunny.ply.gz"))?;
//! println!("{} vertices, {} faces", mesh.positions.len(), mesh.n_faces());
//! # Ok::<(), alof_io::ReadError>(())
//! ```
//!
//! # Formats and quirks handled
//!
//! * **Format detection** by extension, in any case: `.obj`, `.off`, `.ply`, `.stl`, `.glb`,
//!   `.gltf`, each optionally followed by `.gz` ([`format_from_path`]). Gzip data is recognised by its magic
//!   bytes `1f 8b` whatever the name, and decompressed by streaming; concatenated gzip members
//!   are read as one stream; a truncated or corrupt stream is an error.
//! * **OBJ**: `v x y z [w]` with extra values (vertex colours)
//!   ignored; faces `f` (and `fo`) with `v`, `v/vt`, `v//vn`, `v/vt/vn`, negative (relative)
//!   indices and forward references; polygons kept; `vt`, `vn`, `vp`, `g`, `o`, `s`, `usemtl`,
//!   `mtllib`, `l`, `p` and unknown statements skipped; comments (also at the end of a line),
//!   blank lines, CRLF and `\` line continuations. [`read_obj_with_uv`] also returns the texture
//!   coordinates per face corner.
//! * **OFF**: `OFF` and the `ST`/`C`/`N`/`4`/`n` prefixed variants (`COFF`, `NOFF`, `STOFF`,
//!   `nOFF`…; extra per-vertex values ignored), counts on the keyword line or later, headerless
//!   files, comments, CRLF, per-face colours after the indices. `OFF BINARY` in the four layouts
//!   big/little-endian × with/without per-face colour count, detected by trying each and keeping
//!   the one that is valid and consumes the file exactly (`beetle.off` is little-endian without
//!   colour counts, unlike the Geomview spec).
//! * **PLY**: ascii, `binary_little_endian`, `binary_big_endian`; `comment`/`obj_info`; `x y z`
//!   of any scalar type under either type name (`float`/`float32`, `uchar`/`uint8`…); extra
//!   vertex and face properties (including lists) skipped; `vertex_indices` or `vertex_index`
//!   lists with any integer count and index type; `tristrips` (`-1` restarts, alternate winding,
//!   degenerate glue triangles dropped); unknown elements skipped; elements in any order.
//! * **STL**: binary (80-byte header, count, 50-byte records) and ascii (any whitespace and
//!   case, several solids, polygons in a loop); binary files whose header starts with `solid`
//!   are recognised by their exact size `84 + 50·count`. Corners with bit-identical coordinates
//!   (`-0.0 == 0.0`) are welded into one vertex, in order of first appearance.
//! * **glTF 2.0**: GLB or JSON (told by the magic bytes, whatever the name); every `TRIANGLES`,
//!   `TRIANGLE_STRIP` and `TRIANGLE_FAN` primitive of the meshes the default scene's nodes
//!   instance (without a scene: every root node's), node transforms applied in f64 (winding
//!   reversed under a mirror), points and lines skipped; non-indexed primitives; positions
//!   welded like STL's (glTF splits vertices at seams); `KHR_mesh_quantization` and strided
//!   data; buffers from the GLB `BIN` chunk, base64 `data:` URIs or relative files beside the
//!   `.gltf` (never the network); sparse accessors and unknown required extensions (Draco,
//!   meshopt) refused with a message. [`read_obj_with_uv`] and [`read_gltf_bytes_with_uv`]
//!   return `TEXCOORD_0` with v flipped back (v = 1 − t). The writer's conventions (seams split,
//!   v flipped, normals, translation): [`gltf_with_uv_to_writer`].
//!
//! # Robustness
//!
//! No input makes a reader panic, hang or allocate more than the input could describe: counts
//! from headers only reserve what the remaining bytes could hold, and binary headers that
//! announce more data than the file has are an error up front. NaN and infinite coordinates are
//! passed through (cleaning reports them); an unparsable number is an error naming its line. An
//! empty file, or a file without faces, is an error. Readers check that every index is in range
//! and every face has at least 3 vertices; they do not look at geometry (degenerate or repeated
//! faces, unreferenced vertices): that is cleaning's job. glTF's references, offsets, lengths and
//! strides are all checked before use; node instancing is capped (2²⁷ vertices and indices
//! beyond what the file stores), node hierarchies must be trees.

mod binary;
mod error;
mod gltf_read;
mod gltf_write;
mod gz;
mod obj;
mod off;
mod ply;
mod raw;
mod source;
mod stl;
#[cfg(test)]
mod test_support;
mod text;
mod weld;
mod write;

pub use error::{Location, ReadError, WriteError};
pub use gltf_write::{
    GltfContainer, gltf_with_uv_bytes, gltf_with_uv_to_writer, write_gltf_with_uv,
};
pub use obj::UvLayer;
pub use raw::{Format, RawMesh};
pub use source::{
    format_from_path, read_bytes, read_gltf_bytes_with_uv, read_obj_bytes_with_uv,
    read_obj_with_uv, read_path,
};
pub use write::{ObjWithUv, obj_with_uv_to_writer, write_atomic, write_obj_with_uv};
