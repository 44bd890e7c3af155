//! Atomic file writing and the OBJ-with-UV writer.
//!
//! [`write_atomic`] writes into a temporary file in the destination's folder (named
//! `.NAME.XXXXXX.tmp`), buffered, then flushes it, syncs it to disk and renames it over the
//! destination. Renaming within one folder is atomic, so readers see either the old file or the
//! complete new one, and an error at any step (including one returned by the caller's closure)
//! removes the temporary file and leaves an existing destination untouched.

use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::Path;

use crate::error::WriteError;

/// Writes a file atomically: `write` gets a buffered writer into a temporary file in the
/// destination's folder, which replaces `path` only once everything was written, flushed and
/// synced.
///
/// On any error — the closure's own, a full disk, no permission — nothing is left behind and an
/// existing file at `path` keeps its content. A missing folder, a parent that is a file and a
/// destination that is a directory are reported as such. An existing destination keeps its
/// permissions (Unix); a new one gets the usual `0o666` minus the umask.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), WriteError> {
    let io_error = |source: io::Error| WriteError::Io {
        path: path.to_path_buf(),
        source,
    };
    if path.is_dir() {
        return Err(WriteError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    let Some(name) = path.file_name() else {
        return Err(WriteError::IsDirectory {
            path: path.to_path_buf(),
        });
    };
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match fs::metadata(folder) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(WriteError::NotAFolder {
                path: path.to_path_buf(),
                folder: folder.to_path_buf(),
            });
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(WriteError::MissingFolder {
                path: path.to_path_buf(),
                folder: folder.to_path_buf(),
            });
        }
        Err(e) => return Err(io_error(e)),
    }

    let mut prefix = std::ffi::OsString::from(".");
    prefix.push(name);
    prefix.push(".");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let permissions = match fs::metadata(path) {
            Ok(m) => m.permissions(),
            Err(_) => fs::Permissions::from_mode(0o666),
        };
        builder.permissions(permissions);
    }
    // tempfile's error names its random temporary path, which the user never asked for: say
    // which folder refused the file instead, with the system's reason.
    let mut tmp = builder.tempfile_in(folder).map_err(|e| {
        // Its message is "REASON at path \"TEMPORARY\"".
        let text = e.to_string();
        let reason = text.split(" at path ").next().unwrap_or(&text);
        io_error(io::Error::new(
            e.kind(),
            format!(
                "cannot create a file in folder {}: {reason}",
                folder.display()
            ),
        ))
    })?;
    {
        let mut out = BufWriter::with_capacity(1 << 16, tmp.as_file_mut());
        write(&mut out).map_err(io_error)?;
        out.flush().map_err(io_error)?;
    }
    tmp.as_file().sync_all().map_err(io_error)?;
    tmp.persist(path).map_err(|e| io_error(e.error))?;
    // Make the rename itself durable; failing to sync a folder is not worth an error.
    #[cfg(unix)]
    if let Ok(dir) = fs::File::open(folder) {
        let _ = dir.sync_all();
    }
    Ok(())
}

/// A triangle mesh with a UV map, as [`write_obj_with_uv`] writes it.
///
/// `faces[f]` are 0-based indices into `positions` and `face_uv[f]` 0-based indices into `uv`
/// for the same three corners, so a vertex can have different texture coordinates in different
/// faces (seams). With `face_uv` and `uv` both empty, faces are written without texture
/// indices.
#[derive(Clone, Copy, Debug)]
pub struct ObjWithUv<'a> {
    /// Written as `# ` comment lines at the top (one per line of the text; empty: none).
    pub comment: &'a str,
    /// Vertex positions, written as `v x y z`.
    pub positions: &'a [[f64; 3]],
    /// Texture coordinates, written as `vt u v`.
    pub uv: &'a [[f64; 2]],
    /// Triangles, 0-based indices into `positions`.
    pub faces: &'a [[u32; 3]],
    /// Per-triangle texture indices, 0-based indices into `uv`; same length as `faces`.
    pub face_uv: &'a [[u32; 3]],
}

/// Writes `obj` atomically to `path` as an OBJ file (see [`obj_with_uv_to_writer`] and
/// [`write_atomic`]).
pub fn write_obj_with_uv(path: &Path, obj: &ObjWithUv) -> Result<(), WriteError> {
    write_atomic(path, |w| obj_with_uv_to_writer(w, obj))
}

/// Writes `obj` as OBJ text: `# comment` lines, `v x y z`, `vt u v`, then
/// `f a/ta b/tb c/tc` with 1-based indices.
///
/// Numbers are written in the shortest form that reads back to the identical `f64` (so a
/// round trip through [`crate::read_obj_with_uv`] is bit-exact); NaN and infinities are written
/// `nan`, `inf`, `-inf`. Indices out of range or `face_uv` of the wrong length are an
/// `InvalidInput` error before anything is written.
pub fn obj_with_uv_to_writer(w: &mut dyn Write, obj: &ObjWithUv) -> io::Result<()> {
    let with_uv = !(obj.face_uv.is_empty() && obj.uv.is_empty());
    validate(obj, with_uv)?;
    let mut out = Chunked {
        w,
        buf: Vec::with_capacity(CHUNK + 256),
    };
    let mut floats = zmij::Buffer::new();
    let mut ints = itoa::Buffer::new();
    for line in obj.comment.lines() {
        out.buf.extend_from_slice(b"# ");
        out.buf.extend_from_slice(line.as_bytes());
        out.buf.push(b'\n');
        out.maybe_flush()?;
    }
    for p in obj.positions {
        push_float_row(&mut out.buf, &mut floats, b"v", p);
        out.maybe_flush()?;
    }
    for t in obj.uv {
        push_float_row(&mut out.buf, &mut floats, b"vt", t);
        out.maybe_flush()?;
    }
    for (f, face) in obj.faces.iter().enumerate() {
        out.buf.push(b'f');
        let texture = if with_uv { obj.face_uv[f] } else { [0; 3] };
        for (&v, &t) in face.iter().zip(&texture) {
            out.buf.push(b' ');
            out.buf
                .extend_from_slice(ints.format(u64::from(v) + 1).as_bytes());
            if with_uv {
                out.buf.push(b'/');
                out.buf
                    .extend_from_slice(ints.format(u64::from(t) + 1).as_bytes());
            }
        }
        out.buf.push(b'\n');
        out.maybe_flush()?;
    }
    out.w.write_all(&out.buf)?;
    out.w.flush()
}

/// Checks `obj`'s lengths and indices (`InvalidInput` naming the first bad element).
pub(crate) fn validate(obj: &ObjWithUv, with_uv: bool) -> io::Result<()> {
    let invalid = |m: String| Err(io::Error::new(io::ErrorKind::InvalidInput, m));
    if with_uv && obj.face_uv.len() != obj.faces.len() {
        return invalid(format!(
            "{} faces but {} texture faces: face_uv must have one entry per face",
            obj.faces.len(),
            obj.face_uv.len()
        ));
    }
    let n = obj.positions.len();
    if let Some((f, face)) = obj
        .faces
        .iter()
        .enumerate()
        .find(|(_, t)| t.iter().any(|&i| i as usize >= n))
    {
        return invalid(format!(
            "face {f} {face:?} refers to a vertex out of range ({n} vertices)"
        ));
    }
    let n = obj.uv.len();
    if let Some((f, face)) = obj
        .face_uv
        .iter()
        .enumerate()
        .find(|(_, t)| t.iter().any(|&i| i as usize >= n))
    {
        return invalid(format!(
            "texture face {f} {face:?} refers to a uv out of range ({n} uvs)"
        ));
    }
    Ok(())
}

const CHUNK: usize = 1 << 16;

/// A reusable byte buffer handed to the writer in large chunks.
struct Chunked<'a> {
    w: &'a mut dyn Write,
    buf: Vec<u8>,
}

impl Chunked<'_> {
    #[inline]
    fn maybe_flush(&mut self) -> io::Result<()> {
        if self.buf.len() >= CHUNK {
            self.w.write_all(&self.buf)?;
            self.buf.clear();
        }
        Ok(())
    }
}

/// Shortest round-trip decimal form (zmij: the Schubfach/yy algorithm, several times faster than
/// `{}` formatting and also exact); NaN and infinities in the spelling `str::parse` reads back.
#[inline]
/// Appends one line `TAG x y …` (shortest round-trip floats).
fn push_float_row(buf: &mut Vec<u8>, floats: &mut zmij::Buffer, tag: &[u8], values: &[f64]) {
    buf.extend_from_slice(tag);
    for &x in values {
        buf.push(b' ');
        push_float(buf, floats, x);
    }
    buf.push(b'\n');
}

fn push_float(buf: &mut Vec<u8>, floats: &mut zmij::Buffer, x: f64) {
    if x.is_finite() {
        buf.extend_from_slice(floats.format_finite(x).as_bytes());
    } else if x.is_nan() {
        buf.extend_from_slice(b"nan");
    } else if x > 0.0 {
        buf.extend_from_slice(b"inf");
    } else {
        buf.extend_from_slice(b"-inf");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(obj: &ObjWithUv) -> String {
        let mut out = Vec::new();
        obj_with_uv_to_writer(&mut out, obj).unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn writes_obj_text() {
        let obj = ObjWithUv {
            comment: "made by alof\nsecond line",
            positions: &[
                [0.0, 0.5, -1.0],
                [1e-7, 123456.789, 0.1],
                [f64::NAN, f64::INFINITY, -0.0],
            ],
            uv: &[[0.0, 0.0], [1.0, 0.25]],
            faces: &[[0, 1, 2]],
            face_uv: &[[0, 1, 0]],
        };
        let t = text(&obj);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines[0], "# made by alof");
        assert_eq!(lines[1], "# second line");
        assert_eq!(lines[4], "v nan inf -0.0");
        assert_eq!(lines[7], "f 1/1 2/2 3/1");
        // Every number reads back identically.
        let v: Vec<f64> = lines[3][2..]
            .split(' ')
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(v, vec![1e-7, 123456.789, 0.1]);
        assert_eq!(lines[2], "v 0.0 0.5 -1.0");
        assert_eq!(lines[6], "vt 1.0 0.25");
    }

    #[test]
    fn writes_plain_faces_without_uv() {
        let obj = ObjWithUv {
            comment: "",
            positions: &[[0.0; 3]; 3],
            uv: &[],
            faces: &[[0, 1, 2]],
            face_uv: &[],
        };
        assert!(text(&obj).ends_with("\nf 1 2 3\n"));
        assert!(!text(&obj).contains('#'));
    }

    #[test]
    fn rejects_inconsistent_input() {
        let mut out = Vec::new();
        let bad_face = ObjWithUv {
            comment: "",
            positions: &[[0.0; 3]; 2],
            uv: &[],
            faces: &[[0, 1, 2]],
            face_uv: &[],
        };
        let e = obj_with_uv_to_writer(&mut out, &bad_face).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(
            e.to_string()
                .contains("face 0 [0, 1, 2] refers to a vertex out of range (2 vertices)"),
            "{e}"
        );
        let bad_len = ObjWithUv {
            comment: "",
            positions: &[[0.0; 3]; 3],
            uv: &[[0.0; 2]],
            faces: &[[0, 1, 2]],
            face_uv: &[],
        };
        assert!(
            obj_with_uv_to_writer(&mut out, &bad_len)
                .unwrap_err()
                .to_string()
                .contains("one entry per face")
        );
        let bad_uv = ObjWithUv {
            comment: "",
            positions: &[[0.0; 3]; 3],
            uv: &[[0.0; 2]],
            faces: &[[0, 1, 2]],
            face_uv: &[[0, 0, 1]],
        };
        assert!(
            obj_with_uv_to_writer(&mut out, &bad_uv)
                .unwrap_err()
                .to_string()
                .contains("uv out of range (1 uvs)")
        );
        assert!(out.is_empty(), "nothing written before validation");
    }
}
