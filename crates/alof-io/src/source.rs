//! Entry points: from a path or bytes to a [`RawMesh`], with format detection and gunzip.

use std::path::Path;

use crate::error::{PResult, ParseError, ReadError};
use crate::obj::UvLayer;
use crate::raw::{Format, RawMesh};
use crate::{gltf_read, gz, obj, off, ply, stl};

/// The format a file name announces: its extension (`.obj`, `.off`, `.ply`, `.stl`, `.glb`,
/// `.gltf`, in any case), optionally followed by `.gz`. `None` for anything else.
///
/// ```
/// use alof_io::{Format, format_from_path};
/// use std::path::Path;
/// assert_eq!(format_from_path(Path::new("dir/Bunny.PLY")), Some(Format::Ply));
/// assert_eq!(format_from_path(Path::new("motorBike.obj.gz")), Some(Format::Obj));
/// assert_eq!(format_from_path(Path::new("scene.GLB")), Some(Format::Glb));
/// assert_eq!(format_from_path(Path::new("notes.txt")), None);
/// ```
pub fn format_from_path(path: &Path) -> Option<Format> {
    let name = path.file_name()?.to_string_lossy().to_ascii_lowercase();
    let name = name.strip_suffix(".gz").unwrap_or(&name);
    let (_, extension) = name.rsplit_once('.')?;
    Format::from_extension(extension)
}

/// Reads a mesh file, choosing the reader from the file name (see [`format_from_path`]) and
/// decompressing gzip data (recognised by its magic bytes, whatever the name).
///
/// Errors: [`ReadError::IsDirectory`], [`ReadError::Io`] (missing file, no permission…),
/// [`ReadError::UnknownFormat`], [`ReadError::Parse`] naming the line, byte or (glTF) element.
/// A file without any face is a parse error too. A `.gltf` may name buffer files beside it.
pub fn read_path(path: &Path) -> Result<RawMesh, ReadError> {
    let format = check_path(path)?;
    let format = format.ok_or_else(|| ReadError::UnknownFormat {
        path: path.to_path_buf(),
    })?;
    let bytes = read_file(path)?;
    let name = path.display().to_string();
    let data = gunzipped(&bytes, &name)?;
    parse(&data, format, Some(folder_of(path))).map_err(|e| e.with_file(&name))
}

/// Reads a mesh from the bytes of a file of the given format, gzip-compressed or not (detected
/// by the magic bytes). `name` is the file name used in error messages. A glTF file read this
/// way cannot refer to external buffer files (data URIs and GLB are fine).
pub fn read_bytes(bytes: &[u8], format: Format, name: &str) -> Result<RawMesh, ReadError> {
    let data = gunzipped(bytes, name)?;
    parse(&data, format, None).map_err(|e| e.with_file(name))
}

/// Reads a mesh file with its texture coordinates, to score an existing UV map: OBJ's `vt`,
/// glTF's `TEXCOORD_0`.
///
/// OBJ: the [`UvLayer`] is present when every face has texture indices (`f v/vt …` or
/// `f v/vt/vn …`), absent when none has; a file where some faces have them and others do not is
/// an error, as are texture indices out of range. glTF (`.glb`, `.gltf`): present when every
/// triangle primitive has `TEXCOORD_0`, absent when none has, an error otherwise; the v
/// coordinate is flipped back to alof's bottom-left origin (`v = 1 − t`); see
/// [`read_gltf_bytes_with_uv`]. A file named like another format (`.off`, `.ply`, `.stl`,
/// optionally `.gz`) is read by that format's reader and has no UV layer; any other name is
/// read as OBJ.
pub fn read_obj_with_uv(path: &Path) -> Result<(RawMesh, Option<UvLayer>), ReadError> {
    match check_path(path)? {
        Some(format) if format.is_gltf() => {
            let bytes = read_file(path)?;
            let name = path.display().to_string();
            let data = gunzipped(&bytes, &name)?;
            gltf_read::parse(&data, Some(folder_of(path)), true).map_err(|e| e.with_file(&name))
        }
        Some(format) if format != Format::Obj => read_path(path).map(|m| (m, None)),
        _ => {
            let bytes = read_file(path)?;
            read_obj_bytes_with_uv(&bytes, &path.display().to_string())
        }
    }
}

/// Reads a glTF file (`.glb` or `.gltf`, told apart by the magic bytes; gzip-compressed or not)
/// with its `TEXCOORD_0` as a [`UvLayer`] in alof's convention (origin bottom-left: glTF's t
/// becomes v = 1 − t): present when every triangle primitive has `TEXCOORD_0`, absent when
/// none has, an error when only some have. The mesh is what [`read_bytes`] reads (positions
/// welded); the layer has one uv per glTF vertex and one uv index per face corner. `name` is
/// used in error messages; external buffer files cannot be resolved from bytes.
pub fn read_gltf_bytes_with_uv(
    bytes: &[u8],
    name: &str,
) -> Result<(RawMesh, Option<UvLayer>), ReadError> {
    let data = gunzipped(bytes, name)?;
    check_empty(&data)
        .and_then(|()| gltf_read::parse(&data, None, true))
        .map_err(|e| e.with_file(name))
}

/// The data, gunzipped if it starts with the gzip magic bytes.
fn gunzipped<'a>(bytes: &'a [u8], name: &str) -> Result<std::borrow::Cow<'a, [u8]>, ReadError> {
    if gz::is_gzip(bytes) {
        Ok(gz::gunzip(bytes).map_err(|e| e.with_file(name))?.into())
    } else {
        Ok(bytes.into())
    }
}

/// The folder holding `path` (`.` for a bare file name): where a `.gltf`'s buffers are.
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Like [`read_obj_with_uv`], from the bytes of an OBJ file (gzip-compressed or not); `name` is
/// used in error messages.
pub fn read_obj_bytes_with_uv(
    bytes: &[u8],
    name: &str,
) -> Result<(RawMesh, Option<UvLayer>), ReadError> {
    let data = gunzipped(bytes, name)?;
    let parsed = check_empty(&data)
        .and_then(|()| obj::parse(&data, true))
        .and_then(|(mesh, uv)| {
            check_faces(&mesh, Format::Obj)?;
            Ok((mesh, uv))
        });
    parsed.map_err(|e| e.with_file(name))
}

/// Rejects directories; returns the format the name announces.
fn check_path(path: &Path) -> Result<Option<Format>, ReadError> {
    if path.is_dir() {
        return Err(ReadError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    Ok(format_from_path(path))
}

fn read_file(path: &Path) -> Result<Vec<u8>, ReadError> {
    std::fs::read(path).map_err(|source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn check_empty(data: &[u8]) -> PResult<()> {
    if data.is_empty() {
        return Err(ParseError::eof("the file is empty"));
    }
    Ok(())
}

fn check_faces(mesh: &RawMesh, format: Format) -> PResult<()> {
    if mesh.n_faces() == 0 {
        return Err(ParseError::eof(format!(
            "no faces found ({} vertices): not a mesh, or not {} {format} file",
            mesh.positions.len(),
            if format == Format::Obj { "an" } else { "a" }
        )));
    }
    debug_assert_eq!(mesh.check_invariants(), Ok(()));
    Ok(())
}

/// Parses decompressed data; `folder` holds a `.gltf`'s external buffers.
fn parse(data: &[u8], format: Format, folder: Option<&Path>) -> PResult<RawMesh> {
    check_empty(data)?;
    let mesh = match format {
        Format::Obj => obj::parse(data, false)?.0,
        Format::Off => off::parse(data)?,
        Format::Ply => ply::parse(data)?,
        Format::Stl => stl::parse(data)?,
        Format::Glb | Format::Gltf => gltf_read::parse(data, folder, false)?.0,
    };
    check_faces(&mesh, format)?;
    Ok(mesh)
}
