//! Wavefront OBJ reader.
//!
//! Reads `v x y z [w | r g b]` (values after z are ignored), `vt u [v [w]]` (only when texture
//! coordinates are wanted) and `f`/`fo` faces whose vertices are written `v`, `v/vt`, `v//vn` or
//! `v/vt/vn`, with 1-based or negative (relative: `-1` is the last vertex defined so far)
//! indices. Polygons are kept as polygons. Every other statement (`vn`, `vp`, `g`, `o`, `s`,
//! `usemtl`, `mtllib`, `l`, `p`, free-form geometry…) is skipped, as are comments (`#` up to the
//! end of the line) and blank lines. CRLF line endings and `\` line continuations are handled.
//!
//! Positive indices may refer to vertices defined later in the file (some exporters do this);
//! they are checked once the whole file is read and an error names the line of the largest
//! offending index.

use crate::error::{Location, PResult, ParseError};
use crate::raw::{MaxIndex, RawMesh};
use crate::text::{Lines, is_space, parse_f64, parse_i64, show, strip_bom, strip_comment, tokens};

/// Texture coordinates of a mesh read from an OBJ file, per face corner.
///
/// `face_uv_indices` has one entry per entry of the mesh's `face_indices` (so it shares the
/// mesh's `face_offsets`): corner `k` of face `f` has the texture coordinate
/// `uv[face_uv_indices[face_offsets[f] + k]]`. A vertex may have different texture coordinates
/// in different faces (seams).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UvLayer {
    /// The `vt` values (u, v) in file order; a missing v is 0.
    pub uv: Vec<[f64; 2]>,
    /// 0-based indices into `uv`, one per face corner.
    pub face_uv_indices: Vec<u32>,
}

/// Whether the faces seen so far carry texture indices, and the line of the first face.
#[derive(Clone, Copy)]
struct UvMode {
    with_vt: bool,
    first_line: usize,
}

struct ObjParser {
    want_uv: bool,
    mesh: RawMesh,
    uv: Vec<[f64; 2]>,
    face_uv: Vec<u32>,
    uv_mode: Option<UvMode>,
    max_v: MaxIndex,
    max_vt: MaxIndex,
}

/// Parses an OBJ file; with `want_uv`, also its texture coordinates when every face has them.
pub(crate) fn parse(data: &[u8], want_uv: bool) -> PResult<(RawMesh, Option<UvLayer>)> {
    let data = strip_bom(data);
    // A modest guess (real files use 25-40 bytes per vertex or face line): it saves a few
    // re-allocations and cannot be large since it is bounded by the input length.
    let guess = data.len() / 64;
    let mut p = ObjParser {
        want_uv,
        mesh: RawMesh::with_capacity(guess, guess, 3 * guess),
        uv: Vec::new(),
        face_uv: Vec::new(),
        uv_mode: None,
        max_v: MaxIndex::new(),
        max_vt: MaxIndex::new(),
    };
    let mut joined: Vec<u8> = Vec::new();
    let mut joined_line = 0;
    for (line_no, line) in Lines::new(data) {
        let end = line
            .iter()
            .rposition(|&b| !is_space(b))
            .map_or(0, |e| e + 1);
        let is_comment = line.iter().find(|&&b| !is_space(b)) == Some(&b'#');
        if !is_comment && line[..end].ends_with(b"\\") {
            // Line continuation: the statement goes on on the next line.
            if joined.is_empty() {
                joined_line = line_no;
            }
            joined.extend_from_slice(&line[..end - 1]);
            joined.push(b' ');
            continue;
        }
        if joined.is_empty() {
            p.statement(line, line_no)?;
        } else {
            joined.extend_from_slice(line);
            p.statement(&joined, joined_line)?;
            joined.clear();
        }
    }
    if !joined.is_empty() {
        p.statement(&joined, joined_line)?;
    }
    p.finish()
}

impl ObjParser {
    fn statement(&mut self, line: &[u8], line_no: usize) -> PResult<()> {
        let line = strip_comment(line);
        let mut toks = tokens(line);
        let Some(keyword) = toks.next() else {
            return Ok(());
        };
        match keyword {
            b"v" => {
                let mut xyz = [0.0; 3];
                for (k, c) in xyz.iter_mut().enumerate() {
                    let Some(tok) = toks.next() else {
                        return Err(ParseError::line(
                            line_no,
                            format!("vertex has {k} coordinates, expected 3 (v x y z)"),
                        ));
                    };
                    *c = parse_f64(tok).ok_or_else(|| {
                        ParseError::line(line_no, format!("invalid number {} in vertex", show(tok)))
                    })?;
                }
                self.mesh.positions.push(xyz);
            }
            b"vt" if self.want_uv => {
                let mut uv = [0.0; 2];
                for (k, c) in uv.iter_mut().enumerate() {
                    match toks.next() {
                        Some(tok) => {
                            *c = parse_f64(tok).ok_or_else(|| {
                                ParseError::line(
                                    line_no,
                                    format!("invalid number {} in texture coordinate", show(tok)),
                                )
                            })?;
                        }
                        None if k == 0 => {
                            return Err(ParseError::line(
                                line_no,
                                "texture coordinate without values (expected vt u v)",
                            ));
                        }
                        None => {}
                    }
                }
                self.uv.push(uv);
            }
            b"f" | b"fo" => self.face(toks, line_no)?,
            _ => {}
        }
        Ok(())
    }

    fn face<'a>(&mut self, toks: impl Iterator<Item = &'a [u8]>, line_no: usize) -> PResult<()> {
        let mut n = 0usize;
        let mut n_vt = 0usize;
        for tok in toks {
            let (v, vt) = split_corner(tok).ok_or_else(|| {
                ParseError::line(
                    line_no,
                    format!(
                        "invalid face vertex {} (expected v, v/vt, v//vn or v/vt/vn with integer indices)",
                        show(tok)
                    ),
                )
            })?;
            let index = resolve(
                v,
                self.mesh.positions.len(),
                &mut self.max_v,
                line_no,
                "vertex",
            )?;
            self.mesh.face_indices.push(index);
            if let (Some(vt), true) = (vt, self.want_uv) {
                let index = resolve(vt, self.uv.len(), &mut self.max_vt, line_no, "texture")?;
                self.face_uv.push(index);
                n_vt += 1;
            }
            n += 1;
        }
        if n < 3 {
            return Err(ParseError::line(
                line_no,
                format!("face has {n} vertices, at least 3 are needed"),
            ));
        }
        if self.want_uv {
            if n_vt != 0 && n_vt != n {
                return Err(ParseError::line(
                    line_no,
                    "some corners of this face have a texture index (v/vt) and some do not",
                ));
            }
            let with_vt = n_vt == n;
            match self.uv_mode {
                None => {
                    self.uv_mode = Some(UvMode {
                        with_vt,
                        first_line: line_no,
                    })
                }
                Some(mode) if mode.with_vt != with_vt => {
                    let (this, first) = if with_vt {
                        ("has", "none")
                    } else {
                        ("has no", "them")
                    };
                    return Err(ParseError::line(
                        line_no,
                        format!(
                            "this face {this} texture indices (v/vt) but the first face, at line {}, \
                             has {first}: a UV map needs texture indices on every face",
                            mode.first_line
                        ),
                    ));
                }
                Some(_) => {}
            }
        }
        self.mesh.end_face();
        Ok(())
    }

    fn finish(self) -> PResult<(RawMesh, Option<UvLayer>)> {
        if self.mesh.positions.len() > u32::MAX as usize {
            return Err(ParseError::eof(format!(
                "{} vertices: at most {} are supported",
                self.mesh.positions.len(),
                u32::MAX
            )));
        }
        self.max_v.check(
            self.mesh.positions.len(),
            "face index",
            |v| v + 1,
            "vertices",
        )?;
        let layer = match self.uv_mode {
            Some(UvMode { with_vt: true, .. }) => {
                self.max_vt.check(
                    self.uv.len(),
                    "texture index",
                    |v| v + 1,
                    "texture coordinates",
                )?;
                Some(UvLayer {
                    uv: self.uv,
                    face_uv_indices: self.face_uv,
                })
            }
            _ => None,
        };
        Ok((self.mesh, layer))
    }
}

/// Splits a face corner `v`, `v/vt`, `v//vn` or `v/vt/vn` into its vertex and (non-empty)
/// texture index tokens, after checking that each present part is an integer.
#[inline]
fn split_corner(tok: &[u8]) -> Option<(i64, Option<i64>)> {
    let mut parts = tok.split(|&b| b == b'/');
    let v = parse_i64(parts.next()?)?;
    let vt = match parts.next() {
        None | Some(b"") => None,
        Some(t) => Some(parse_i64(t)?),
    };
    if let Some(vn) = parts.next() {
        if !vn.is_empty() {
            parse_i64(vn)?;
        }
    }
    if parts.next().is_some() {
        return None;
    }
    Some((v, vt))
}

/// Turns a 1-based or negative OBJ index into a 0-based one. Negative indices count back from
/// the `defined` items so far; positive ones are noted in `max` to be checked at the end.
#[inline]
fn resolve(i: i64, defined: usize, max: &mut MaxIndex, line_no: usize, what: &str) -> PResult<u32> {
    if i > 0 {
        let index = (i - 1) as u64;
        max.note(index, || Location::Line(line_no));
        u32::try_from(index).map_err(|_| {
            ParseError::line(
                line_no,
                format!(
                    "{what} index {i} is too large (at most {} supported)",
                    u32::MAX
                ),
            )
        })
    } else if i == 0 {
        Err(ParseError::line(
            line_no,
            format!(
                "{what} index 0 is invalid: OBJ indices start at 1 (negative ones count back from the \
                 last {what} defined)"
            ),
        ))
    } else {
        let resolved = defined as i64 + i;
        if resolved < 0 {
            return Err(ParseError::line(
                line_no,
                format!(
                    "relative {what} index {i} points before the first {what} ({defined} defined so far)"
                ),
            ));
        }
        // resolved < defined, and a file cannot define more than u32::MAX before we fail.
        u32::try_from(resolved).map_err(|_| {
            ParseError::line(
                line_no,
                format!(
                    "{what} index {i} is too large (at most {} supported)",
                    u32::MAX
                ),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{checked_mesh, expect_error, faces};

    fn mesh(src: &str) -> RawMesh {
        checked_mesh(parse(src.as_bytes(), false).map(|(m, _)| m))
    }

    fn err(src: &str) -> ParseError {
        expect_error(src.as_bytes(), parse(src.as_bytes(), true))
    }

    const SQUARE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

    #[test]
    fn plain_triangles_and_polygons() {
        let m = mesh(&format!("{SQUARE}f 1 2 3\nf 1 3 4\nf 1 2 3 4\n"));
        assert_eq!(m.positions.len(), 4);
        assert_eq!(
            faces(&m),
            vec![vec![0, 1, 2], vec![0, 2, 3], vec![0, 1, 2, 3]]
        );
        assert_eq!(m.positions[2], [1.0, 1.0, 0.0]);
    }

    #[test]
    fn all_corner_syntaxes() {
        let src = format!(
            "{SQUARE}vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\nf 1/1 2/2 3/3\nf 1//1 2//1 3//1\nf 1/1/1 3/3/1 4/2/1\n"
        );
        assert_eq!(
            faces(&mesh(&src)),
            vec![vec![0, 1, 2], vec![0, 1, 2], vec![0, 2, 3]]
        );
    }

    #[test]
    fn negative_indices_are_relative() {
        let m = mesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 1 1 0\nf -3 -2 -1\nf -4/-1 1 2\n");
        assert_eq!(faces(&m), vec![vec![0, 1, 2], vec![1, 2, 3], vec![0, 0, 1]]);
    }

    #[test]
    fn extra_values_statements_comments_crlf() {
        let src = "# comment\r\nmtllib a.mtl\r\no thing\r\ng group\r\ns 1\r\nusemtl m\r\n\r\n\
                   v 0 0 0 1\r\nv 1 0 0 0.5 0.5 0.5\r\nv 0 1 0   # trailing comment\r\n\
                   vp 0.5\r\nl 1 2\r\np 1\r\ncstype bezier\r\nf 1 2 3 # why not\r\n   \t\r\n";
        let m = mesh(src);
        assert_eq!(
            m.positions,
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        );
        assert_eq!(faces(&m), vec![vec![0, 1, 2]]);
    }

    #[test]
    fn line_continuation() {
        let m = mesh("v 0 0 0\nv 1 0 \\\n 0\nv 0 1 0\nf 1 2 \\\n3\n# a comment \\\nv 5 5 5\n");
        assert_eq!(
            m.positions.len(),
            4,
            "a comment ending in a backslash does not continue"
        );
        assert_eq!(faces(&m), vec![vec![0, 1, 2]]);
        let e = err("v 0 0 0\nv 1 0 0\nf 1 2 \\\n 9\nv 0 1 0\n");
        assert_eq!(e.location, Location::Line(3), "{e:?}");
    }

    #[test]
    fn forward_references_allowed() {
        let m = mesh("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n");
        assert_eq!(faces(&m), vec![vec![0, 1, 2]]);
    }

    #[test]
    fn nan_and_inf_pass_through() {
        let m = mesh("v nan 0 0\nv inf 0 0\nv -inf 1 0\nf 1 2 3\n");
        assert!(m.positions[0][0].is_nan());
        assert_eq!(m.positions[1][0], f64::INFINITY);
    }

    #[test]
    fn errors_name_the_line_and_problem() {
        let e = err(&format!("{SQUARE}f 1 2 3\n\nf 1 2 9\n"));
        assert_eq!(e.location, Location::Line(7));
        assert_eq!(e.message, "face index 9 out of range (4 vertices)");

        let e = err(&format!("{SQUARE}f 0 1 2\n"));
        assert_eq!(e.location, Location::Line(5));
        assert!(e.message.contains("index 0 is invalid"), "{}", e.message);

        let e = err(&format!("{SQUARE}f -5 1 2\n"));
        assert!(
            e.message
                .contains("points before the first vertex (4 defined so far)"),
            "{}",
            e.message
        );

        let e = err(&format!("{SQUARE}f 1 2\n"));
        assert_eq!(e.message, "face has 2 vertices, at least 3 are needed");
        assert_eq!(
            err(&format!("{SQUARE}f\n")).message,
            "face has 0 vertices, at least 3 are needed"
        );

        let e = err("v 0 0\n");
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::Line(1),
                "vertex has 2 coordinates, expected 3 (v x y z)"
            )
        );

        let e = err("v 0 0 0\nv 0 1,5 0\n");
        assert_eq!(e.location, Location::Line(2));
        assert_eq!(e.message, "invalid number '1,5' in vertex");

        let e = err(&format!("{SQUARE}f 1 2 x\n"));
        assert!(
            e.message.starts_with("invalid face vertex 'x'"),
            "{}",
            e.message
        );
        let e = err(&format!("{SQUARE}f 1 2 3/1/1/1\n"));
        assert!(
            e.message.starts_with("invalid face vertex '3/1/1/1'"),
            "{}",
            e.message
        );
        let e = err(&format!("{SQUARE}f 1 2 3//x\n"));
        assert!(
            e.message.starts_with("invalid face vertex"),
            "{}",
            e.message
        );

        let e = err(&format!("{SQUARE}f 1 2 99999999999\n"));
        assert!(e.message.contains("too large"), "{}", e.message);
    }

    #[test]
    fn uv_layer() {
        let src = format!(
            "{SQUARE}vt 0 0\nvt 1 0\nvt 1 1\nvt 0.5\nf 1/1 2/2 3/3\nf 1/1/1 3/-2/1 4/4/1\n"
        );
        let (m, uv) = parse(src.as_bytes(), true).unwrap();
        let uv = uv.expect("every face has vt");
        assert_eq!(uv.uv, vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.5, 0.0]]);
        assert_eq!(uv.face_uv_indices, vec![0, 1, 2, 0, 2, 3]);
        assert_eq!(uv.face_uv_indices.len(), m.face_indices.len());

        // No vt at all, or vt lines without faces using them: no layer.
        let (_, uv) = parse(format!("{SQUARE}f 1 2 3\n").as_bytes(), true).unwrap();
        assert!(uv.is_none());
        let (_, uv) = parse(
            format!("{SQUARE}vt 0 0\nf 1//1 2//1 3//1\n").as_bytes(),
            true,
        )
        .unwrap();
        assert!(uv.is_none());
        // Without want_uv, texture indices are not checked.
        assert!(
            parse(format!("{SQUARE}f 1/7 2/8 3/9\n").as_bytes(), false)
                .unwrap()
                .1
                .is_none()
        );
    }

    #[test]
    fn uv_errors() {
        let e = err(&format!("{SQUARE}vt 0 0\nf 1/1 2/1 3/1\nf 1 3 4\n"));
        assert_eq!(e.location, Location::Line(7));
        assert!(
            e.message.starts_with(
                "this face has no texture indices (v/vt) but the first face, at line 6, has them"
            ),
            "{}",
            e.message
        );
        let e = err(&format!("{SQUARE}vt 0 0\nf 1 2 3\nf 1/1 3/1 4/1\n"));
        assert!(
            e.message.contains("first face, at line 6, has none"),
            "{}",
            e.message
        );
        let e = err(&format!("{SQUARE}vt 0 0\nf 1/1 2 3/1\n"));
        assert!(e.message.contains("some corners"), "{}", e.message);
        let e = err(&format!("{SQUARE}vt 0 0\nf 1/1 2/2 3/1\n"));
        assert_eq!(
            e.message,
            "texture index 2 out of range (1 texture coordinates)"
        );
        assert_eq!(e.location, Location::Line(6));
        let e = err(&format!("{SQUARE}vt\n"));
        assert!(
            e.message.contains("texture coordinate without values"),
            "{}",
            e.message
        );
        let e = err(&format!("{SQUARE}vt 0 q\n"));
        assert_eq!(e.message, "invalid number 'q' in texture coordinate");
    }
}
