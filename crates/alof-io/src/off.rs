//! OFF (Object File Format) reader, ascii and `OFF BINARY`.
//!
//! # Ascii
//!
//! The header keyword is `OFF` with the optional Geomview prefixes `ST`, `C`, `N`, `4`, `n`
//! (`COFF`, `NOFF`, `STOFF`, `CNOFF`, `4OFF`, `nOFF`…); they only add values per vertex, which
//! are ignored: the first three numbers of a vertex line are x y z. `nOFF` is followed by the
//! space dimension (at least 3). The counts `vertices faces [edges]` may be on the keyword's own
//! line (`OFF 8 6 12`) or on a later one; a file starting directly with the counts (no keyword)
//! is accepted too. Then one vertex per line and one face per line, `n i0 … i(n-1)` with 0-based
//! indices, optionally followed by colour values (ignored). `#` starts a comment anywhere, blank
//! lines are skipped, CRLF line endings are fine, anything after the last face is ignored.
//!
//! # `OFF BINARY`
//!
//! After the line `OFF BINARY` come three 4-byte integers (vertices, faces, edges), the vertices
//! as 4-byte floats (3 per vertex plus the prefixes' extra values: normal 3, colour 4, texture
//! 2), then for each face a 4-byte count `n`, `n` 4-byte indices and, in the Geomview spec, a
//! colour count `k` (0 to 4) followed by `k` 4-byte colour values. The spec says big-endian, but
//! real files differ: `beetle.off` of the pmp-library is little-endian and has no colour count.
//! So four layouts are tried — big/little-endian × with/without colour count — and the one whose
//! counts and indices are all valid and that consumes the file exactly (up to trailing
//! whitespace) is kept. If none does, the error of the layout that read furthest is reported.

use crate::binary::Cursor;
use crate::error::{PResult, ParseError};
use crate::raw::RawMesh;
use crate::text::{
    Lines, capped, is_blank, is_space, parse_f64, parse_i64, show, strip_bom, strip_comment, tokens,
};

/// The optional parts of the header keyword `[ST][C][N][4][n]OFF`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Keyword {
    texture: bool,
    colour: bool,
    normal: bool,
    four: bool,
    dimension: bool,
}

fn parse_keyword(tok: &[u8]) -> Option<Keyword> {
    let split = tok.len().checked_sub(3)?;
    if !tok[split..].eq_ignore_ascii_case(b"OFF") {
        return None;
    }
    let mut rest = &tok[..split];
    let mut k = Keyword::default();
    // Upper-case `N` is normals, lower-case `n` the dimension; the others in any case.
    for (prefix, case_sensitive, flag) in [
        (&b"ST"[..], false, &mut k.texture),
        (b"C", false, &mut k.colour),
        (b"N", true, &mut k.normal),
        (b"4", true, &mut k.four),
        (b"n", true, &mut k.dimension),
    ] {
        let matches = rest.len() >= prefix.len()
            && if case_sensitive {
                rest.starts_with(prefix)
            } else {
                rest[..prefix.len()].eq_ignore_ascii_case(prefix)
            };
        if matches {
            rest = &rest[prefix.len()..];
            *flag = true;
        }
    }
    rest.is_empty().then_some(k)
}

/// Next line with something other than whitespace and comments.
fn next_significant<'a>(lines: &mut Lines<'a>) -> Option<(usize, &'a [u8])> {
    lines.find_map(|(n, l)| {
        let l = strip_comment(l);
        (!is_blank(l)).then_some((n, l))
    })
}

/// Parses an OFF file (ascii or binary).
pub(crate) fn parse(data: &[u8]) -> PResult<RawMesh> {
    let body = strip_bom(data);
    let bom = data.len() - body.len();
    let mut lines = Lines::new(body);
    let Some((line_no, header)) = next_significant(&mut lines) else {
        return Err(ParseError::eof(
            "no OFF header: the file holds only blank lines or comments",
        ));
    };
    let mut toks = tokens(header).peekable();
    let first = toks.peek().copied().unwrap_or_default();
    let keyword = match parse_keyword(first) {
        Some(k) => {
            toks.next();
            k
        }
        // Headerless OFF: the first line is the counts line.
        None if parse_i64(first).is_some() => Keyword::default(),
        None => {
            return Err(ParseError::line(
                line_no,
                format!(
                    "not an OFF file: expected the header 'OFF', found {}",
                    show(first)
                ),
            ));
        }
    };
    if toks
        .peek()
        .is_some_and(|t| t.eq_ignore_ascii_case(b"BINARY"))
    {
        return parse_binary(data, bom + lines.offset(), keyword, line_no);
    }
    let mut numbers: Vec<(usize, &[u8])> = toks.map(|t| (line_no, t)).collect();
    let needed = if keyword.dimension { 3 } else { 2 };
    while numbers.len() < needed {
        let Some((n, line)) = next_significant(&mut lines) else {
            return Err(ParseError::eof(
                "the OFF header has no counts line (expected 'vertices faces edges')",
            ));
        };
        numbers.extend(tokens(line).map(|t| (n, t)));
    }
    let mut numbers = numbers.into_iter();
    let mut count = |what: &str| -> PResult<u64> {
        let (n, tok) = numbers.next().unwrap_or((line_no, &b""[..]));
        parse_i64(tok)
            .and_then(|v| u64::try_from(v).ok())
            .ok_or_else(|| {
                ParseError::line(
                    n,
                    format!(
                        "invalid {what} {} in the OFF header (expected 'vertices faces edges')",
                        show(tok)
                    ),
                )
            })
    };
    if keyword.dimension {
        let dim = count("dimension")?;
        if dim < 3 {
            return Err(ParseError::line(
                line_no,
                format!("nOFF dimension {dim} is not supported (need at least 3)"),
            ));
        }
    }
    let nv = count("vertex count")?;
    let nf = count("face count")?;
    if nv > u64::from(u32::MAX) {
        return Err(ParseError::line(
            line_no,
            format!("{nv} vertices: at most {} are supported", u32::MAX),
        ));
    }
    // Extra per-vertex values (4OFF's fourth coordinate, nOFF's further ones, normals, colours,
    // texture coordinates) follow x y z on the vertex line and are ignored.
    parse_ascii_body(lines, nv, nf)
}

fn parse_ascii_body(mut lines: Lines<'_>, nv: u64, nf: u64) -> PResult<RawMesh> {
    // Shortest lines: "0 0 0\n" per vertex, "3 0 0 0\n" per face.
    let remaining = lines.remaining();
    let mut mesh = RawMesh::with_capacity(
        capped(nv, remaining, 6),
        capped(nf, remaining, 8),
        3 * capped(nf, remaining, 8),
    );
    for i in 0..nv {
        let Some((line_no, line)) = next_significant(&mut lines) else {
            return Err(ParseError::eof(format!(
                "unexpected end of file while reading vertex {i} (header announced {nv} vertices)"
            )));
        };
        let mut toks = tokens(line);
        let mut p = [0.0; 3];
        for (k, c) in p.iter_mut().enumerate() {
            let Some(tok) = toks.next() else {
                return Err(ParseError::line(
                    line_no,
                    format!(
                        "vertex {i} has {k} coordinates, expected 3 (one vertex per line: x y z)"
                    ),
                ));
            };
            *c = parse_f64(tok).ok_or_else(|| {
                ParseError::line(
                    line_no,
                    format!("invalid number {} in vertex {i}", show(tok)),
                )
            })?;
        }
        mesh.positions.push(p);
    }
    for f in 0..nf {
        let Some((line_no, line)) = next_significant(&mut lines) else {
            return Err(ParseError::eof(format!(
                "unexpected end of file while reading face {f} (header announced {nf} faces)"
            )));
        };
        let mut toks = tokens(line);
        let tok = toks.next().unwrap_or_default();
        let n = parse_i64(tok).ok_or_else(|| {
            ParseError::line(
                line_no,
                format!(
                    "invalid vertex count {} of face {f} (expected 'n i0 … i(n-1)')",
                    show(tok)
                ),
            )
        })?;
        if n < 3 {
            return Err(ParseError::line(
                line_no,
                format!("face {f} has {n} vertices, at least 3 are needed"),
            ));
        }
        let mut listed = 0i64;
        while listed < n {
            let Some(tok) = toks.next() else {
                return Err(ParseError::line(
                    line_no,
                    format!(
                        "face {f} announces {n} vertices but lists {listed} (one face per line: n i0 … i(n-1))"
                    ),
                ));
            };
            let index = parse_i64(tok).ok_or_else(|| {
                ParseError::line(
                    line_no,
                    format!("invalid face index {} in face {f}", show(tok)),
                )
            })?;
            if index < 0 || index as u64 >= nv {
                return Err(ParseError::line(
                    line_no,
                    format!("face index {index} out of range ({nv} vertices)"),
                ));
            }
            mesh.face_indices.push(index as u32);
            listed += 1;
        }
        mesh.end_face();
    }
    Ok(mesh)
}

/// One binary layout to try.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Layout {
    big_endian: bool,
    colour_count: bool,
}

/// How far a failed layout got: the fraction of the announced vertices and faces it read. (A
/// wrong endianness announces absurd counts, so its fraction stays tiny even if it reads many
/// garbage vertices.)
type Progress = f64;

fn parse_binary(
    data: &[u8],
    start: usize,
    keyword: Keyword,
    header_line: usize,
) -> PResult<RawMesh> {
    // Spec layout first, then the variants seen in the wild.
    let layouts = [
        Layout {
            big_endian: true,
            colour_count: true,
        },
        Layout {
            big_endian: false,
            colour_count: false,
        },
        Layout {
            big_endian: false,
            colour_count: true,
        },
        Layout {
            big_endian: true,
            colour_count: false,
        },
    ];
    let mut trailing_ok: Option<RawMesh> = None;
    let mut best_error: Option<(Progress, ParseError)> = None;
    for layout in layouts {
        let failure = match parse_binary_layout(data, start, keyword, layout) {
            Ok((mesh, end)) if end == data.len() => return Ok(mesh),
            Ok((mesh, end)) => {
                if data[end..]
                    .iter()
                    .all(|&b| b == 0 || is_space(b) || b == b'\n')
                {
                    trailing_ok.get_or_insert(mesh);
                    continue;
                }
                let left = data.len() - end;
                let message = format!(
                    "{left} unexpected bytes after the last face: the OFF BINARY data matches none \
                     of the layouts tried (big/little-endian, with/without per-face colour count)"
                );
                (1.0, ParseError::byte(end, message))
            }
            Err(failure) => failure,
        };
        if best_error.as_ref().is_none_or(|(p, _)| failure.0 > *p) {
            best_error = Some(failure);
        }
    }
    if let Some(mesh) = trailing_ok {
        return Ok(mesh);
    }
    Err(best_error
        .map(|(_, e)| e)
        .unwrap_or_else(|| ParseError::line(header_line, "invalid OFF BINARY data")))
}

fn parse_binary_layout(
    data: &[u8],
    start: usize,
    keyword: Keyword,
    layout: Layout,
) -> Result<(RawMesh, usize), (Progress, ParseError)> {
    let mut c = Cursor::new(data, start, layout.big_endian);
    let end = data.len();
    let header_fail = |pos: usize, message: String| (0.0, ParseError::byte(pos, message));
    let mut dim = 3usize;
    if keyword.dimension {
        let pos = c.pos();
        let d = c.i32().ok_or_else(|| {
            header_fail(
                end,
                "unexpected end of file while reading the dimension".into(),
            )
        })?;
        if !(3..=1000).contains(&d) {
            return Err(header_fail(
                pos,
                format!("nOFF dimension {d} is not supported (need 3 to 1000)"),
            ));
        }
        dim = d as usize;
    }
    if keyword.four {
        dim += 1;
    }
    let floats_per_vertex = dim
        + if keyword.normal { 3 } else { 0 }
        + if keyword.colour { 4 } else { 0 }
        + if keyword.texture { 2 } else { 0 };
    let counts_pos = c.pos();
    let (Some(nv), Some(nf), Some(_edges)) = (c.i32(), c.i32(), c.i32()) else {
        return Err(header_fail(
            end,
            "unexpected end of file while reading the counts (vertices faces edges)".into(),
        ));
    };
    if nv < 0 || nf < 0 {
        return Err(header_fail(
            counts_pos,
            format!("invalid counts in the OFF BINARY header: {nv} vertices, {nf} faces"),
        ));
    }
    let (nv, nf) = (nv as u64, nf as u64);
    let announced = (nv + nf).max(1) as f64;
    let fail = |items: u64, pos: usize, message: String| -> (Progress, ParseError) {
        (items as f64 / announced, ParseError::byte(pos, message))
    };
    let eof = |items: u64, what: String| {
        fail(
            items,
            end,
            format!("unexpected end of file while reading {what}"),
        )
    };
    let vertex_bytes = 4 * floats_per_vertex;
    let face_min = if layout.colour_count { 20 } else { 16 };
    let mut mesh = RawMesh::with_capacity(
        capped(nv, c.remaining(), vertex_bytes),
        capped(nf, c.remaining(), face_min),
        3 * capped(nf, c.remaining(), face_min),
    );
    for i in 0..nv {
        let Some(bytes) = c.take(vertex_bytes) else {
            return Err(eof(
                i,
                format!("vertex {i} (header announced {nv} vertices)"),
            ));
        };
        let mut v = Cursor::new(bytes, 0, layout.big_endian);
        let mut p = [0.0; 3];
        for x in &mut p {
            *x = f64::from(v.f32().unwrap_or(f32::NAN));
        }
        mesh.positions.push(p);
    }
    for f in 0..nf {
        let items = nv + f;
        let pos = c.pos();
        let n = c
            .i32()
            .ok_or_else(|| eof(items, format!("face {f} (header announced {nf} faces)")))?;
        if n < 3 {
            return Err(fail(
                items,
                pos,
                format!("face {f} has {n} vertices, at least 3 are needed"),
            ));
        }
        if (n as usize).saturating_mul(4) > c.remaining() {
            return Err(eof(
                items,
                format!("face {f} (header announced {nf} faces; this face announces {n} vertices)"),
            ));
        }
        for _ in 0..n {
            let pos = c.pos();
            let index = c
                .i32()
                .ok_or_else(|| eof(items, format!("face {f} (header announced {nf} faces)")))?;
            if index < 0 || index as u64 >= nv {
                return Err(fail(
                    items,
                    pos,
                    format!("face index {index} out of range ({nv} vertices)"),
                ));
            }
            mesh.face_indices.push(index as u32);
        }
        if layout.colour_count {
            let pos = c.pos();
            let k = c
                .i32()
                .ok_or_else(|| eof(items, format!("the colour count of face {f}")))?;
            if !(0..=4).contains(&k) {
                return Err(fail(
                    items,
                    pos,
                    format!("invalid colour count {k} of face {f} (expected 0 to 4)"),
                ));
            }
            c.skip(4 * k as usize)
                .ok_or_else(|| eof(items, format!("the colour of face {f}")))?;
        }
        mesh.end_face();
    }
    Ok((mesh, c.pos()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Location;
    use crate::test_support::{checked_mesh, expect_error, faces};

    fn mesh(src: &[u8]) -> RawMesh {
        checked_mesh(parse(src))
    }

    fn err(src: &[u8]) -> ParseError {
        expect_error(src, parse(src))
    }

    const QUAD: &str = "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n4 0 1 2 3\n";

    #[test]
    fn ascii_basic_and_polygons() {
        let m = mesh(QUAD.as_bytes());
        assert_eq!(m.positions.len(), 4);
        assert_eq!(faces(&m), vec![vec![0, 1, 2], vec![0, 1, 2, 3]]);
    }

    #[test]
    fn ascii_comments_crlf_blank_lines_and_colours() {
        let src = "# made by hand\r\nOFF # keyword\r\n\r\n# counts next\r\n3 1 3\r\n\
                   0 0 0 # a vertex\r\n\r\n1.5e0 0 0\r\n0 1 0\r\n3 0 1 2 255 0 0\r\ntrailing junk\r\n";
        let m = mesh(src.as_bytes());
        assert_eq!(m.positions[1], [1.5, 0.0, 0.0]);
        assert_eq!(faces(&m), vec![vec![0, 1, 2]]);
    }

    #[test]
    fn ascii_variants() {
        let coff =
            "COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2\n";
        assert_eq!(mesh(coff.as_bytes()).positions[1], [1.0, 0.0, 0.0]);
        let noff = "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n";
        assert_eq!(mesh(noff.as_bytes()).positions[2], [0.0, 1.0, 0.0]);
        let stoff = "STOFF 3 1 0\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 2 1 0\n";
        assert_eq!(faces(&mesh(stoff.as_bytes())), vec![vec![2, 1, 0]]);
        let noff_dim = "nOFF\n3\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
        assert_eq!(mesh(noff_dim.as_bytes()).n_faces(), 1);
        let same_line = "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
        assert_eq!(mesh(same_line.as_bytes()).n_faces(), 1);
        let headerless = "3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
        assert_eq!(mesh(headerless.as_bytes()).n_faces(), 1);
        let cn = "CNOFF\n3 1 0\n0 0 0 0 0 1 1 1 1 1\n1 0 0 0 0 1 1 1 1 1\n0 1 0 0 0 1 1 1 1 1\n3 0 1 2\n";
        assert_eq!(mesh(cn.as_bytes()).n_faces(), 1);
        assert_eq!(
            parse_keyword(b"STCN4nOFF"),
            Some(Keyword {
                texture: true,
                colour: true,
                normal: true,
                four: true,
                dimension: true
            })
        );
        assert_eq!(parse_keyword(b"XOFF"), None);
        assert_eq!(parse_keyword(b"off"), Some(Keyword::default()));
    }

    #[test]
    fn ascii_errors() {
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
        assert_eq!(
            (e.location, e.message.as_str()),
            (Location::Line(6), "face index 3 out of range (3 vertices)")
        );
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n");
        assert_eq!(e.message, "face index -1 out of range (3 vertices)");
        let e = err(b"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::EndOfFile,
                "unexpected end of file while reading face 1 (header announced 2 faces)"
            )
        );
        let e = err(b"OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n");
        assert_eq!(e.location, Location::EndOfFile);
        assert!(e.message.contains("vertex 3"), "{}", e.message);
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n");
        assert_eq!(e.location, Location::Line(4));
        assert!(
            e.message.contains("vertex 1 has 2 coordinates"),
            "{}",
            e.message
        );
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n");
        assert_eq!(e.message, "invalid number 'x' in vertex 1");
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n");
        assert_eq!(e.message, "face 0 has 2 vertices, at least 3 are needed");
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n");
        assert!(
            e.message.contains("announces 4 vertices but lists 3"),
            "{}",
            e.message
        );
        let e = err(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2.5\n");
        assert_eq!(e.message, "invalid face index '2.5' in face 0");
        let e = err(b"PLY\n3 1 0\n");
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::Line(1),
                "not an OFF file: expected the header 'OFF', found 'PLY'"
            )
        );
        let e = err(b"OFF\n");
        assert!(e.message.contains("no counts line"), "{}", e.message);
        let e = err(b"OFF\nthree 1 0\n");
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::Line(2),
                "invalid vertex count 'three' in the OFF header (expected 'vertices faces edges')"
            )
        );
        let e = err(b"# only a comment\n");
        assert_eq!(e.location, Location::EndOfFile);
        let e = err(b"OFF\n99999999999 1 0\n");
        assert!(e.message.contains("at most"), "{}", e.message);
        let e = err(b"nOFF\n2\n3 1 0\n");
        assert!(e.message.contains("dimension 2"), "{}", e.message);
    }

    #[test]
    fn ascii_lying_header_does_not_allocate() {
        // 4 billion faces announced, a few bytes given: a clear error, no giant reservation.
        let e = err(b"OFF\n3 4000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
        assert!(
            e.message
                .contains("face 1 (header announced 4000000000 faces)"),
            "{}",
            e.message
        );
    }

    /// An `OFF BINARY` file of one triangle and one quad in the given layout.
    fn binary(big_endian: bool, colour_count: bool) -> Vec<u8> {
        let mut out = b"OFF BINARY\n".to_vec();
        let int = |out: &mut Vec<u8>, v: i32| {
            out.extend(if big_endian {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            })
        };
        let float = |out: &mut Vec<u8>, v: f32| {
            out.extend(if big_endian {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            })
        };
        for v in [4, 2, 0] {
            int(&mut out, v);
        }
        for p in [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.5],
            [0.0, 1.0, 0.0],
        ] {
            for x in p {
                float(&mut out, x);
            }
        }
        for face in [&[0, 1, 2][..], &[0, 1, 2, 3]] {
            int(&mut out, face.len() as i32);
            for &i in face {
                int(&mut out, i);
            }
            if colour_count {
                int(&mut out, 3);
                for c in [1.0, 0.5, 0.0] {
                    float(&mut out, c);
                }
            }
        }
        out
    }

    #[test]
    fn binary_all_layouts() {
        for big_endian in [false, true] {
            for colour_count in [false, true] {
                let m = mesh(&binary(big_endian, colour_count));
                assert_eq!(
                    m.positions[2],
                    [1.0, 1.0, 0.5],
                    "be={big_endian} cc={colour_count}"
                );
                assert_eq!(faces(&m), vec![vec![0, 1, 2], vec![0, 1, 2, 3]]);
            }
        }
        let mut with_newline = binary(false, false);
        with_newline.push(b'\n');
        assert_eq!(mesh(&with_newline).n_faces(), 2);
    }

    #[test]
    fn binary_errors() {
        let full = binary(false, false);
        let e = err(&full[..full.len() - 3]);
        assert_eq!(e.location, Location::Byte(full.len() as u64 - 3));
        assert!(
            e.message.starts_with(
                "unexpected end of file while reading face 1 (header announced 2 faces"
            ),
            "{}",
            e.message
        );

        let mut bad = full.clone();
        let n = bad.len();
        bad[n - 4..].copy_from_slice(&7i32.to_le_bytes());
        let e = err(&bad);
        assert_eq!(e.location, Location::Byte(n as u64 - 4));
        assert_eq!(e.message, "face index 7 out of range (4 vertices)");

        let mut junk = full.clone();
        junk.extend(b"garbage");
        let e = err(&junk);
        assert!(
            e.message.contains("7 unexpected bytes after the last face"),
            "{}",
            e.message
        );

        let e = err(b"OFF BINARY\n\x01\x00");
        assert!(e.message.contains("counts"), "{}", e.message);

        // A header that lies: 2 billion vertices in a few bytes.
        let mut lie = b"OFF BINARY\n".to_vec();
        for v in [2_000_000_000i32, 1, 0] {
            lie.extend(v.to_le_bytes());
        }
        lie.extend([0u8; 30]);
        let e = err(&lie);
        assert!(
            e.message
                .starts_with("unexpected end of file while reading vertex 2 (header announced"),
            "{}",
            e.message
        );
    }
}
