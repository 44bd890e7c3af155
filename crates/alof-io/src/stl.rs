//! STL reader, ascii and binary, with vertex welding.
//!
//! STL lists every triangle with its own three corner positions; corners with bit-identical
//! coordinates (with `-0.0` equal to `0.0`) are welded into one vertex, numbered in order of
//! first appearance. Nothing else is merged: nearly-equal positions stay distinct.
//!
//! Ascii or binary is decided by the size first: a binary STL is an 80-byte header, a
//! little-endian `u32` triangle count and 50 bytes per triangle, so `84 + 50·count` must be the
//! file length. Some binary files begin with the word `solid` (like ascii ones), so a file of
//! exactly that length is read as binary unless its start is plain text containing `facet`. A
//! file of another length is read as ascii if it starts with `solid` and is an error otherwise.
//!
//! Ascii: `solid name … facet normal nx ny nz outer loop vertex x y z … endloop endfacet …
//! endsolid name`, keywords in any case, any whitespace (including line breaks anywhere), several
//! solids in one file, a missing final `endsolid` tolerated. Normals are skipped unparsed (some
//! exporters write `nan` or worse there). A loop with more than three vertices is kept as a
//! polygon.

use crate::binary::Cursor;
use crate::error::{PResult, ParseError};
use crate::raw::RawMesh;
use crate::text::{TokenStream, capped, parse_f64, show};
use crate::weld::Welder;

/// Parses an STL file, ascii or binary.
pub(crate) fn parse(data: &[u8]) -> PResult<RawMesh> {
    let count = data
        .get(80..84)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
    let binary_size = count.map(|n| 84 + 50 * u64::from(n));
    let exact = binary_size == Some(data.len() as u64);
    let start = data
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(data.len());
    let starts_solid = data[start..]
        .get(..5)
        .is_some_and(|w| w.eq_ignore_ascii_case(b"solid"));
    if exact && !(starts_solid && looks_like_ascii(data)) {
        return parse_binary(data);
    }
    if starts_solid {
        let ascii = parse_ascii(data).and_then(|m| {
            if m.n_faces() == 0 {
                return Err(ParseError::eof("no facets found"));
            }
            Ok(m)
        });
        return ascii.map_err(|mut e| {
            if let (Some(n), Some(size)) = (count, binary_size) {
                if !looks_like_ascii(data) {
                    e.message.push_str(&format!(
                        " (the file starts with 'solid' but holds binary data: if it is a binary \
                         STL, it is damaged: its header announces {n} triangles, which take {size} \
                         bytes, but the file has {} bytes)",
                        data.len()
                    ));
                }
            }
            e
        });
    }
    match (count, binary_size) {
        (Some(n), Some(size)) => Err(ParseError::byte(
            80,
            format!(
                "not an ascii STL (it does not start with 'solid') and not a binary STL: the binary \
                 header announces {n} triangles, which take 84 + 50·{n} = {size} bytes, but the file \
                 has {} bytes (truncated or not an STL file)",
                data.len()
            ),
        )),
        _ => Err(ParseError::eof(format!(
            "not an STL file: it does not start with 'solid' and at {} bytes is too short for a \
             binary STL (84-byte header)",
            data.len()
        ))),
    }
}

/// Whether the first kilobyte is plain text mentioning `facet` (ascii STL), as opposed to a
/// binary STL whose 80-byte header happens to start with `solid`.
fn looks_like_ascii(data: &[u8]) -> bool {
    let head = &data[..data.len().min(1024)];
    head.iter()
        .all(|&b| b.is_ascii_graphic() || b.is_ascii_whitespace())
        && head.windows(5).any(|w| w.eq_ignore_ascii_case(b"facet"))
}

fn parse_binary(data: &[u8]) -> PResult<RawMesh> {
    let mut c = Cursor::new(data, 80, false);
    let n = u64::from(c.u32().unwrap_or(0));
    // The size was checked by the caller, so every read below succeeds.
    let room = capped(n, c.remaining(), 50);
    let mut w = Welder::new(room / 2, room);
    for t in 0..n {
        let eof = || {
            ParseError::byte(
                data.len(),
                format!("unexpected end of file while reading triangle {t}"),
            )
        };
        c.skip(12).ok_or_else(eof)?;
        for _ in 0..3 {
            let (Some(x), Some(y), Some(z)) = (c.f32(), c.f32(), c.f32()) else {
                return Err(eof());
            };
            w.corner([f64::from(x), f64::from(y), f64::from(z)]);
        }
        c.skip(2).ok_or_else(eof)?;
        w.mesh.end_face();
    }
    w.finish()
}

fn parse_ascii(data: &[u8]) -> PResult<RawMesh> {
    let mut t = TokenStream::new(data, 0, 1);
    // Shortest facet: about 100 bytes of keywords and numbers.
    let room = capped(u64::MAX, data.len(), 100);
    let mut w = Welder::new(room / 2, room);
    let mut facets = 0usize;
    let eof = |what: &str| ParseError::eof(format!("unexpected end of file {what}"));
    while let Some(tok) = t.next_token() {
        if tok.eq_ignore_ascii_case(b"solid") || tok.eq_ignore_ascii_case(b"endsolid") {
            t.skip_line(); // the solid's name
            continue;
        }
        if !tok.eq_ignore_ascii_case(b"facet") {
            return Err(ParseError::line(
                t.last_line(),
                format!(
                    "expected 'facet', 'endsolid' or 'solid', found {}",
                    show(tok)
                ),
            ));
        }
        let inside = format!("in facet {facets}");
        let expect = |t: &mut TokenStream<'_>, word: &[u8]| -> PResult<()> {
            match t.next_token() {
                Some(tok) if tok.eq_ignore_ascii_case(word) => Ok(()),
                Some(tok) => Err(ParseError::line(
                    t.last_line(),
                    format!(
                        "expected '{}' {inside}, found {}",
                        String::from_utf8_lossy(word),
                        show(tok)
                    ),
                )),
                None => Err(eof(&inside)),
            }
        };
        expect(&mut t, b"normal")?;
        for _ in 0..3 {
            t.next_token().ok_or_else(|| eof(&inside))?;
        }
        expect(&mut t, b"outer")?;
        expect(&mut t, b"loop")?;
        let mut corners = 0;
        loop {
            let tok = t.next_token().ok_or_else(|| eof(&inside))?;
            if tok.eq_ignore_ascii_case(b"endloop") {
                break;
            }
            if !tok.eq_ignore_ascii_case(b"vertex") {
                return Err(ParseError::line(
                    t.last_line(),
                    format!(
                        "expected 'vertex' or 'endloop' {inside}, found {}",
                        show(tok)
                    ),
                ));
            }
            let mut p = [0.0; 3];
            for x in &mut p {
                let tok = t.next_token().ok_or_else(|| eof(&inside))?;
                *x = parse_f64(tok).ok_or_else(|| {
                    ParseError::line(
                        t.last_line(),
                        format!("invalid number {} in a vertex {inside}", show(tok)),
                    )
                })?;
            }
            w.corner(p);
            corners += 1;
        }
        if corners < 3 {
            return Err(ParseError::line(
                t.last_line(),
                format!("facet {facets} has {corners} vertices, at least 3 are needed"),
            ));
        }
        expect(&mut t, b"endfacet")?;
        w.mesh.end_face();
        facets += 1;
    }
    w.finish()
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

    const ASCII: &str = "solid square\n  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 0 0\n      vertex 1 1 0\n    endloop\n  endfacet\n\
        facet normal nan nan nan\nouter loop\nvertex 0 0 0\nvertex 1 1 0\nvertex 0 1 -0\nendloop\nendfacet\nendsolid square\n";

    #[test]
    fn ascii_welds_in_order_of_appearance() {
        let m = mesh(ASCII.as_bytes());
        assert_eq!(
            m.positions,
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0]
            ]
        );
        assert_eq!(faces(&m), vec![vec![0, 1, 2], vec![0, 2, 3]]);
    }

    #[test]
    fn ascii_whitespace_case_and_several_solids() {
        let src = "SOLID a\r\nFACET NORMAL 0 0 1 OUTER LOOP VERTEX 0 0 0 VERTEX 1 0 0 VERTEX 0 1 0 ENDLOOP ENDFACET\r\n\
                   ENDSOLID a\r\n\tsolid b\n facet normal 0 0 1\n\touter\tloop\n vertex -0 0 0\n vertex 0 0 1 vertex 1 0 0\n \
                   endloop endfacet\n\n";
        let m = mesh(src.as_bytes());
        assert_eq!(m.positions.len(), 4, "-0 welds with 0");
        assert_eq!(faces(&m), vec![vec![0, 1, 2], vec![0, 3, 1]]);
        // A quad loop stays a polygon.
        let quad = "solid q\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\n";
        assert_eq!(faces(&mesh(quad.as_bytes())), vec![vec![0, 1, 2, 3]]);
    }

    fn binary(header: &[u8], tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
        let mut out = header.to_vec();
        out.resize(80, b' ');
        out.extend((tris.len() as u32).to_le_bytes());
        for t in tris {
            out.extend([0u8; 12]);
            for p in t {
                for x in p {
                    out.extend(x.to_le_bytes());
                }
            }
            out.extend([0u8; 2]);
        }
        out
    }

    const TRIS: [[[f32; 3]; 3]; 2] = [
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]],
        [[-0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
    ];

    #[test]
    fn binary_plain_and_starting_with_solid() {
        for header in [&b"binary header"[..], b"solid but binary"] {
            let m = mesh(&binary(header, &TRIS));
            assert_eq!(m.positions.len(), 4);
            assert_eq!(faces(&m), vec![vec![0, 1, 2], vec![0, 2, 3]]);
        }
    }

    #[test]
    fn errors() {
        let full = binary(b"x", &TRIS);
        let e = err(&full[..full.len() - 1]);
        assert_eq!(e.location, Location::Byte(80));
        assert!(
            e.message.contains(
                "announces 2 triangles, which take 84 + 50·2 = 184 bytes, but the file has 183"
            ),
            "{}",
            e.message
        );
        let e = err(b"hello");
        assert!(e.message.contains("too short"), "{}", e.message);

        let damaged = binary(b"solid damaged", &TRIS);
        let e = err(&damaged[..damaged.len() - 1]);
        assert!(e.message.contains("it is damaged"), "{}", e.message);

        let e = err(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\n");
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::Line(6),
                "facet 0 has 2 vertices, at least 3 are needed"
            )
        );
        let e = err(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 q 0\n");
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::Line(5),
                "invalid number 'q' in a vertex in facet 0"
            )
        );
        let e = err(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n");
        assert_eq!(
            (e.location, e.message.as_str()),
            (Location::EndOfFile, "unexpected end of file in facet 0")
        );
        let e = err(b"solid x\nfacet normal 0 0 1\nloop\n");
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::Line(3),
                "expected 'outer' in facet 0, found 'loop'"
            )
        );
        let e = err(b"solid x\nfacet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 vertex 0 1 0 endloop\nbanana\n");
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::Line(3),
                "expected 'endfacet' in facet 0, found 'banana'"
            )
        );
        let e = err(b"solid x\nvertex 1 2 3\n");
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::Line(2),
                "expected 'facet', 'endsolid' or 'solid', found 'vertex'"
            )
        );
        let e = err(b"solid x\nfacet normal 0 0 1 outer loop vertex 0 0 0 nonsense");
        assert!(
            e.message.starts_with("expected 'vertex' or 'endloop'"),
            "{}",
            e.message
        );
    }
}
