//! Stanford PLY reader: `ascii`, `binary_little_endian` and `binary_big_endian`.
//!
//! The header may hold `comment` and `obj_info` lines and any elements. The `vertex` element
//! must have scalar `x`, `y`, `z` properties of any type (`char`/`int8`, `uchar`/`uint8`,
//! `short`/`int16`, `ushort`/`uint16`, `int`/`int32`, `uint`/`uint32`, `float`/`float32`,
//! `double`/`float64`; also `int64`/`uint64`); other vertex properties (normals, colours,
//! `confidence`, `intensity`…) are skipped, in binary files by their size. Faces come from the
//! `face` element's `vertex_indices` (or `vertex_index`) list, with any integer count and index
//! types; other face properties are skipped. Triangle strips come from a `tristrips` element's
//! `vertex_indices` list: `-1` restarts a strip, every other triangle has its winding flipped
//! back, and the degenerate triangles strips use as glue are dropped. Every other element is
//! skipped. Elements may come in any order (indices are checked once everything is read).
//!
//! Errors name the line in ascii files and the byte offset in binary files. A header that
//! announces more data than the file holds gives an error before anything big is allocated.

use crate::binary::Cursor;
use crate::error::{Location, PResult, ParseError};
use crate::raw::{MaxIndex, RawMesh};
use crate::text::{Lines, TokenStream, capped, parse_f64, parse_i64, show, tokens};

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &[u8]) -> Option<Scalar> {
        Some(match name {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"int64" | b"long" => Scalar::I64,
            b"uint64" | b"ulong" => Scalar::U64,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct Property {
    name: Vec<u8>,
    kind: Kind,
}

#[derive(Clone, Debug)]
struct Element {
    name: Vec<u8>,
    count: u64,
    properties: Vec<Property>,
    line: usize,
}

impl Element {
    /// Bytes per instance in binary if it has no list property.
    fn fixed_size(&self) -> Option<usize> {
        self.properties
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => Some(s.size()),
                Kind::List { .. } => None,
            })
            .sum()
    }

    fn find(&self, names: &[&[u8]]) -> Option<usize> {
        self.properties
            .iter()
            .position(|p| names.contains(&p.name.as_slice()))
    }

    /// "vertex 17 (header announced 35947 vertices)".
    fn describe(&self, i: u64) -> String {
        let name = String::from_utf8_lossy(&self.name);
        let plural = match self.name.as_slice() {
            b"vertex" => "vertices".to_string(),
            b"face" => "faces".to_string(),
            _ => format!("'{name}' elements"),
        };
        format!("{name} {i} (header announced {} {plural})", self.count)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Encoding {
    Ascii,
    Binary { big_endian: bool },
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the data after `end_header`.
    data_start: usize,
    /// Number of header lines (the data starts on the next line).
    lines: usize,
}

fn parse_header(data: &[u8]) -> PResult<Header> {
    let mut lines = Lines::new(data);
    match lines.next() {
        Some((_, l)) if tokens(l).eq([&b"ply"[..]]) => {}
        _ => {
            return Err(ParseError::line(
                1,
                "not a PLY file: the first line must be 'ply'",
            ));
        }
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    while let Some((line_no, line)) = lines.next() {
        let mut toks = tokens(line);
        let Some(keyword) = toks.next() else { continue };
        match keyword {
            b"comment" | b"obj_info" => {}
            b"format" => {
                encoding = Some(match toks.next().unwrap_or_default() {
                    b"ascii" => Encoding::Ascii,
                    b"binary_little_endian" => Encoding::Binary { big_endian: false },
                    b"binary_big_endian" => Encoding::Binary { big_endian: true },
                    other => {
                        return Err(ParseError::line(
                            line_no,
                            format!(
                                "unknown PLY format {} (expected ascii, binary_little_endian or \
                                 binary_big_endian)",
                                show(other)
                            ),
                        ));
                    }
                });
            }
            b"element" => {
                let (Some(name), count) = (toks.next(), toks.next().unwrap_or_default()) else {
                    return Err(ParseError::line(
                        line_no,
                        "element line without a name (expected 'element NAME COUNT')",
                    ));
                };
                let count = parse_i64(count)
                    .and_then(|c| u64::try_from(c).ok())
                    .ok_or_else(|| {
                        ParseError::line(
                            line_no,
                            format!(
                                "invalid element count {} (expected 'element NAME COUNT')",
                                show(count)
                            ),
                        )
                    })?;
                elements.push(Element {
                    name: name.to_vec(),
                    count,
                    properties: Vec::new(),
                    line: line_no,
                });
            }
            b"property" => {
                let Some(element) = elements.last_mut() else {
                    return Err(ParseError::line(
                        line_no,
                        "property line before any element line",
                    ));
                };
                let ty = |tok: Option<&[u8]>| -> PResult<Scalar> {
                    let tok = tok.unwrap_or_default();
                    Scalar::from_name(tok).ok_or_else(|| {
                        ParseError::line(line_no, format!("unknown property type {}", show(tok)))
                    })
                };
                let first = toks.next();
                let kind = if first == Some(b"list") {
                    let count = ty(toks.next())?;
                    let item = ty(toks.next())?;
                    if !count.is_integer() {
                        return Err(ParseError::line(
                            line_no,
                            "the count type of a list property must be an integer type",
                        ));
                    }
                    Kind::List { count, item }
                } else {
                    Kind::Scalar(ty(first)?)
                };
                let Some(name) = toks.next() else {
                    return Err(ParseError::line(line_no, "property line without a name"));
                };
                element.properties.push(Property {
                    name: name.to_vec(),
                    kind,
                });
            }
            b"end_header" => {
                let Some(encoding) = encoding else {
                    return Err(ParseError::line(
                        line_no,
                        "the PLY header has no 'format' line",
                    ));
                };
                return Ok(Header {
                    encoding,
                    elements,
                    data_start: lines.offset(),
                    lines: line_no,
                });
            }
            other => {
                return Err(ParseError::line(
                    line_no,
                    format!("unknown PLY header line starting with {}", show(other)),
                ));
            }
        }
    }
    Err(ParseError::eof(
        "the PLY header has no 'end_header' line (truncated or not a PLY file)",
    ))
}

/// What an element is used for.
enum Role {
    Vertex([usize; 3]),
    Faces(usize),
    Strips(usize),
    Skip,
}

fn roles(elements: &[Element]) -> PResult<Vec<Role>> {
    let mut seen_vertex = false;
    let mut seen_faces = false;
    let mut out = Vec::with_capacity(elements.len());
    for el in elements {
        let role = match el.name.as_slice() {
            b"vertex" => {
                if seen_vertex {
                    return Err(ParseError::line(el.line, "a second vertex element"));
                }
                seen_vertex = true;
                if el.count > u64::from(u32::MAX) {
                    return Err(ParseError::line(
                        el.line,
                        format!("{} vertices: at most {} are supported", el.count, u32::MAX),
                    ));
                }
                let mut xyz = [0; 3];
                for (slot, name) in xyz.iter_mut().zip(["x", "y", "z"]) {
                    let Some(k) = el.find(&[name.as_bytes()]) else {
                        return Err(ParseError::line(
                            el.line,
                            format!("the vertex element has no '{name}' property"),
                        ));
                    };
                    if let Kind::List { .. } = el.properties[k].kind {
                        return Err(ParseError::line(
                            el.line,
                            format!("vertex property '{name}' is a list, expected a number"),
                        ));
                    }
                    *slot = k;
                }
                Role::Vertex(xyz)
            }
            b"face" | b"tristrips" => {
                let strips = el.name == b"tristrips";
                seen_faces = true;
                let Some(k) = el.find(&[b"vertex_indices", b"vertex_index"]) else {
                    return Err(ParseError::line(
                        el.line,
                        format!(
                            "the {} element has no 'vertex_indices' list property",
                            String::from_utf8_lossy(&el.name)
                        ),
                    ));
                };
                match el.properties[k].kind {
                    Kind::List { item, .. } if item.is_integer() => {}
                    _ => {
                        return Err(ParseError::line(
                            el.line,
                            "'vertex_indices' must be a list of integers",
                        ));
                    }
                }
                if strips {
                    Role::Strips(k)
                } else {
                    Role::Faces(k)
                }
            }
            _ => Role::Skip,
        };
        out.push(role);
    }
    if !seen_vertex {
        return Err(ParseError::eof("the PLY header declares no vertex element"));
    }
    if !seen_faces {
        return Err(ParseError::eof(
            "the PLY header declares no face (or tristrips) element: this is a point cloud, not a mesh",
        ));
    }
    Ok(out)
}

/// Why reading a value failed.
enum Fail {
    Eof,
    Bad(String),
}

/// Values of the data part, ascii or binary.
trait Source {
    fn float(&mut self, t: Scalar) -> Result<f64, Fail>;
    fn int(&mut self, t: Scalar) -> Result<i64, Fail>;
    /// Skips `n` values of type `t`.
    fn skip(&mut self, t: Scalar, n: u64) -> Result<(), Fail>;
    /// Skips `n` elements of `size` bytes at once, if the encoding allows (binary).
    fn skip_fixed(&mut self, size: usize, n: u64) -> Option<Result<(), Fail>>;
    /// Where the last value read started.
    fn last(&self) -> Location;
    /// Where to report an unexpected end of file.
    fn end(&self) -> Location;
    fn remaining(&self) -> usize;
    /// Smallest number of bytes a value of type `t` takes.
    fn min_size(&self, t: Scalar) -> usize;
    /// Whether a header announcing more bytes than remain is an error up front (binary).
    fn sizes_are_exact(&self) -> bool;
}

struct Binary<'a> {
    cursor: Cursor<'a>,
    last: usize,
}

impl Source for Binary<'_> {
    #[inline]
    fn float(&mut self, t: Scalar) -> Result<f64, Fail> {
        self.last = self.cursor.pos();
        let c = &mut self.cursor;
        let v = match t {
            Scalar::F32 => c.f32().map(f64::from),
            Scalar::F64 => c.f64(),
            Scalar::I8 => c.i8().map(f64::from),
            Scalar::U8 => c.u8().map(f64::from),
            Scalar::I16 => c.i16().map(f64::from),
            Scalar::U16 => c.u16().map(f64::from),
            Scalar::I32 => c.i32().map(f64::from),
            Scalar::U32 => c.u32().map(f64::from),
            Scalar::I64 => c.i64().map(|v| v as f64),
            Scalar::U64 => c.u64().map(|v| v as f64),
        };
        v.ok_or(Fail::Eof)
    }

    #[inline]
    fn int(&mut self, t: Scalar) -> Result<i64, Fail> {
        self.last = self.cursor.pos();
        let c = &mut self.cursor;
        let v = match t {
            Scalar::I8 => c.i8().map(i64::from),
            Scalar::U8 => c.u8().map(i64::from),
            Scalar::I16 => c.i16().map(i64::from),
            Scalar::U16 => c.u16().map(i64::from),
            Scalar::I32 => c.i32().map(i64::from),
            Scalar::U32 => c.u32().map(i64::from),
            Scalar::I64 => c.i64(),
            // Saturates: such an index is out of range anyway.
            Scalar::U64 => c.u64().map(|v| i64::try_from(v).unwrap_or(i64::MAX)),
            Scalar::F32 => c.f32().map(|v| v as i64),
            Scalar::F64 => c.f64().map(|v| v as i64),
        };
        v.ok_or(Fail::Eof)
    }

    fn skip(&mut self, t: Scalar, n: u64) -> Result<(), Fail> {
        self.skip_fixed(t.size(), n).unwrap_or(Ok(()))
    }

    fn skip_fixed(&mut self, size: usize, n: u64) -> Option<Result<(), Fail>> {
        self.last = self.cursor.pos();
        let bytes = (size as u128) * u128::from(n);
        Some(match usize::try_from(bytes) {
            Ok(b) if b <= self.cursor.remaining() => {
                self.cursor.skip(b);
                Ok(())
            }
            _ => Err(Fail::Eof),
        })
    }

    fn last(&self) -> Location {
        Location::Byte(self.last as u64)
    }

    fn end(&self) -> Location {
        Location::Byte((self.cursor.pos() + self.cursor.remaining()) as u64)
    }

    fn remaining(&self) -> usize {
        self.cursor.remaining()
    }

    fn min_size(&self, t: Scalar) -> usize {
        t.size()
    }

    fn sizes_are_exact(&self) -> bool {
        true
    }
}

struct Ascii<'a>(TokenStream<'a>);

impl<'a> Ascii<'a> {
    #[inline]
    fn token(&mut self) -> Result<&'a [u8], Fail> {
        self.0.next_token().ok_or(Fail::Eof)
    }
}

impl Source for Ascii<'_> {
    #[inline]
    fn float(&mut self, _t: Scalar) -> Result<f64, Fail> {
        let tok = self.token()?;
        parse_f64(tok).ok_or_else(|| Fail::Bad(format!("invalid number {}", show(tok))))
    }

    #[inline]
    fn int(&mut self, _t: Scalar) -> Result<i64, Fail> {
        let tok = self.token()?;
        parse_i64(tok).ok_or_else(|| Fail::Bad(format!("invalid integer {}", show(tok))))
    }

    fn skip(&mut self, _t: Scalar, n: u64) -> Result<(), Fail> {
        for _ in 0..n {
            self.token()?;
        }
        Ok(())
    }

    fn skip_fixed(&mut self, _size: usize, _n: u64) -> Option<Result<(), Fail>> {
        None
    }

    fn last(&self) -> Location {
        Location::Line(self.0.last_line())
    }

    fn end(&self) -> Location {
        Location::EndOfFile
    }

    fn remaining(&self) -> usize {
        self.0.remaining()
    }

    fn min_size(&self, _t: Scalar) -> usize {
        2
    }

    fn sizes_are_exact(&self) -> bool {
        false
    }
}

/// Parses a PLY file.
pub(crate) fn parse(data: &[u8]) -> PResult<RawMesh> {
    let header = parse_header(data)?;
    let roles = roles(&header.elements)?;
    match header.encoding {
        Encoding::Ascii => {
            let mut src = Ascii(TokenStream::new(data, header.data_start, header.lines + 1));
            read_data(&mut src, &header.elements, &roles)
        }
        Encoding::Binary { big_endian } => {
            let mut src = Binary {
                cursor: Cursor::new(data, header.data_start, big_endian),
                last: header.data_start,
            };
            read_data(&mut src, &header.elements, &roles)
        }
    }
}

fn read_data<S: Source>(src: &mut S, elements: &[Element], roles: &[Role]) -> PResult<RawMesh> {
    let mut mesh = RawMesh::with_capacity(0, 0, 0);
    let mut max = MaxIndex::new();
    let mut strip: Vec<i64> = Vec::new();
    let mut n_vertices = 0usize;
    for (el, role) in elements.iter().zip(roles) {
        let eof = |src: &S, i: u64| {
            ParseError::new(
                src.end(),
                format!("unexpected end of file while reading {}", el.describe(i)),
            )
        };
        let bad = |src: &S, i: u64, m: String| {
            ParseError::new(src.last(), format!("{m} in {}", el.describe(i)))
        };
        let fail = |src: &S, i: u64, f: Fail| match f {
            Fail::Eof => eof(src, i),
            Fail::Bad(m) => bad(src, i, m),
        };
        // The least bytes one instance takes; a header announcing more than remains is caught
        // here (binary) and never drives an allocation (both).
        let min: usize = el
            .properties
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => src.min_size(s),
                Kind::List { count, .. } => src.min_size(count),
            })
            .sum::<usize>();
        if src.sizes_are_exact() && (min as u128) * u128::from(el.count) > src.remaining() as u128 {
            return Err(ParseError::new(
                src.end(),
                format!(
                    "unexpected end of file: the header announces {} '{}' elements of at least {min} bytes \
                     ({} bytes) but only {} bytes follow",
                    el.count,
                    String::from_utf8_lossy(&el.name),
                    (min as u128) * u128::from(el.count),
                    src.remaining()
                ),
            ));
        }
        let room = capped(el.count, src.remaining(), min.max(1));
        match *role {
            Role::Vertex(xyz) => {
                mesh.positions.reserve(room);
                for i in 0..el.count {
                    let mut p = [0.0; 3];
                    for (k, prop) in el.properties.iter().enumerate() {
                        match prop.kind {
                            Kind::Scalar(t) => {
                                if let Some(axis) = xyz.iter().position(|&a| a == k) {
                                    p[axis] = src.float(t).map_err(|f| fail(src, i, f))?;
                                } else {
                                    src.skip(t, 1).map_err(|f| fail(src, i, f))?;
                                }
                            }
                            Kind::List { count, item } => {
                                skip_list(src, count, item).map_err(|f| fail(src, i, f))?
                            }
                        }
                    }
                    mesh.positions.push(p);
                }
                n_vertices = mesh.positions.len();
            }
            Role::Faces(list) | Role::Strips(list) => {
                let strips = matches!(role, Role::Strips(_));
                if !strips {
                    mesh.face_offsets.reserve(room);
                    mesh.face_indices.reserve(room.saturating_mul(3));
                }
                for i in 0..el.count {
                    for (k, prop) in el.properties.iter().enumerate() {
                        match prop.kind {
                            Kind::Scalar(t) => src.skip(t, 1).map_err(|f| fail(src, i, f))?,
                            Kind::List { count, item } if k != list => {
                                skip_list(src, count, item).map_err(|f| fail(src, i, f))?
                            }
                            Kind::List { count, item } => {
                                let n = src.int(count).map_err(|f| fail(src, i, f))?;
                                if n < 0 {
                                    return Err(bad(src, i, format!("negative list length {n}")));
                                }
                                if !strips && n < 3 {
                                    return Err(ParseError::new(
                                        src.last(),
                                        format!("face {i} has {n} vertices, at least 3 are needed"),
                                    ));
                                }
                                if src.sizes_are_exact()
                                    && (n as u128) * (item.size() as u128) > src.remaining() as u128
                                {
                                    return Err(eof(src, i));
                                }
                                strip.clear();
                                for _ in 0..n {
                                    let index = src.int(item).map_err(|f| fail(src, i, f))?;
                                    if index < 0 && !(strips && index == -1) {
                                        return Err(bad(
                                            src,
                                            i,
                                            format!("negative vertex index {index}"),
                                        ));
                                    }
                                    if index >= 0 {
                                        max.note(index as u64, || src.last());
                                    }
                                    if strips {
                                        strip.push(index);
                                    } else {
                                        // Checked against the vertex count at the end; a value
                                        // above u32::MAX is out of range anyway.
                                        mesh.face_indices
                                            .push(u32::try_from(index).unwrap_or(u32::MAX));
                                    }
                                }
                                if strips {
                                    push_strips(&mut mesh, &strip);
                                } else {
                                    mesh.end_face();
                                }
                            }
                        }
                    }
                }
            }
            // Instances without properties take no space (and looping over a huge count of
            // them would take forever).
            Role::Skip if el.properties.is_empty() => {}
            Role::Skip => {
                if let Some(size) = el.fixed_size() {
                    if let Some(result) = src.skip_fixed(size, el.count) {
                        result.map_err(|f| fail(src, 0, f))?;
                        continue;
                    }
                }
                for i in 0..el.count {
                    for prop in &el.properties {
                        match prop.kind {
                            Kind::Scalar(t) => src.skip(t, 1),
                            Kind::List { count, item } => skip_list(src, count, item),
                        }
                        .map_err(|f| fail(src, i, f))?;
                    }
                }
            }
        }
    }
    max.check(n_vertices, "face index", |v| v, "vertices")?;
    Ok(mesh)
}

fn skip_list<S: Source>(src: &mut S, count: Scalar, item: Scalar) -> Result<(), Fail> {
    let n = src.int(count)?;
    let n = u64::try_from(n).map_err(|_| Fail::Bad(format!("negative list length {n}")))?;
    src.skip(item, n)
}

/// Appends the triangles of a strip list (`-1` separates strips), dropping degenerate ones.
fn push_strips(mesh: &mut RawMesh, list: &[i64]) {
    for strip in list.split(|&i| i == -1) {
        for (k, w) in strip.windows(3).enumerate() {
            let (a, b, c) = (w[0], w[1], w[2]);
            if a == b || b == c || a == c {
                continue;
            }
            // Every second triangle of a strip has the opposite orientation.
            let tri = if k % 2 == 0 { [a, b, c] } else { [b, a, c] };
            // Indices were checked non-negative; values past u32::MAX fail the range check.
            mesh.face_indices
                .extend(tri.map(|i| u32::try_from(i).unwrap_or(u32::MAX)));
            mesh.end_face();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{checked_mesh, expect_error, faces};

    fn mesh(src: &[u8]) -> RawMesh {
        checked_mesh(parse(src))
    }

    fn err(src: &[u8]) -> ParseError {
        expect_error(src, parse(src))
    }

    const ASCII: &str = "ply\nformat ascii 1.0\ncomment made by hand\nobj_info x\n\
        element vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
        property float confidence\nproperty uchar red\n\
        element face 2\nproperty list uchar int vertex_indices\nproperty int flags\n\
        element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n\
        0 0 0 0.5 1\n1 0 0 0.5 2\n1 1 0 0.5 3\n0 1 0 0.5 4\n3 0 1 2 7\n4 0 1 2 3 8\n0 1\n";

    #[test]
    fn ascii_with_extra_properties_and_elements() {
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
        assert_eq!(faces(&m), vec![vec![0, 1, 2], vec![0, 1, 2, 3]]);
        let crlf = ASCII.replace('\n', "\r\n");
        assert_eq!(mesh(crlf.as_bytes()), m);
    }

    #[test]
    fn ascii_vertex_index_name_faces_first_and_int_coordinates() {
        let src = "ply\nformat ascii 1.0\nelement face 1\nproperty list int uint vertex_index\n\
                   element vertex 3\nproperty int x\nproperty int y\nproperty int z\nend_header\n\
                   3 2 1 0\n0 0 0\n1 0 0\n0 1 0\n";
        let m = mesh(src.as_bytes());
        assert_eq!(faces(&m), vec![vec![2, 1, 0]]);
        assert_eq!(m.positions[1], [1.0, 0.0, 0.0]);
    }

    #[test]
    fn tristrips() {
        let src = "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\n\
                   element tristrips 1\nproperty list int int vertex_indices\nend_header\n\
                   0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 2 0\n1 2 0\n\
                   9 0 1 2 3 -1 3 3 4 5\n";
        let m = mesh(src.as_bytes());
        // Strip 0 1 2 3 → (0,1,2), (2,1,3); strip 3 3 4 5 → (3,3,4) dropped, (4,3,5) flipped.
        assert_eq!(faces(&m), vec![vec![0, 1, 2], vec![2, 1, 3], vec![4, 3, 5]]);
    }

    /// A binary PLY with the given encoding: 3 double vertices with an extra uchar, one face
    /// with a ushort count and uint indices plus an extra float, and an unknown element.
    fn binary(big_endian: bool) -> Vec<u8> {
        let fmt = if big_endian {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        };
        let mut out = format!(
            "ply\nformat {fmt} 1.0\nelement vertex 3\nproperty float64 x\nproperty uint8 quality\n\
             property float64 y\nproperty float64 z\nproperty list uchar int32 neighbours\n\
             element face 1\nproperty float32 area\nproperty list ushort uint vertex_indices\n\
             element material 2\nproperty uchar r\nproperty float g\nend_header\n"
        )
        .into_bytes();
        macro_rules! put {
            ($v:expr) => {
                out.extend(if big_endian {
                    $v.to_be_bytes()
                } else {
                    $v.to_le_bytes()
                })
            };
        }
        for (i, p) in [[0.0f64, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.25]]
            .iter()
            .enumerate()
        {
            put!(p[0]);
            put!(7u8);
            put!(p[1]);
            put!(p[2]);
            put!(i as u8); // list of i neighbours
            for _ in 0..i {
                put!(-5i32);
            }
        }
        put!(0.5f32);
        put!(3u16);
        for i in [0u32, 1, 2] {
            put!(i);
        }
        for _ in 0..2 {
            put!(1u8);
            put!(0.5f32);
        }
        out
    }

    #[test]
    fn binary_both_endiannesses() {
        for big_endian in [false, true] {
            let m = mesh(&binary(big_endian));
            assert_eq!(
                m.positions,
                vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.25]]
            );
            assert_eq!(faces(&m), vec![vec![0, 1, 2]]);
        }
    }

    #[test]
    fn binary_truncated_and_bad_index() {
        let full = binary(false);
        let e = err(&full[..full.len() - 6]);
        assert!(matches!(e.location, Location::Byte(_)));
        assert!(e.message.contains("'material' elements"), "{}", e.message);

        let cut = full.len() - 10 - 8; // inside the face's indices
        let e = err(&full[..cut]);
        assert_eq!(e.location, Location::Byte(cut as u64));
        assert_eq!(
            e.message,
            "unexpected end of file while reading face 0 (header announced 1 faces)"
        );

        let mut bad = full.clone();
        let at = full.len() - 10 - 4; // the last index
        bad[at..at + 4].copy_from_slice(&9u32.to_le_bytes());
        let e = err(&bad);
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::Byte(at as u64),
                "face index 9 out of range (3 vertices)"
            )
        );
    }

    #[test]
    fn elements_without_properties_take_no_time() {
        for format in ["ascii", "binary_little_endian"] {
            let src = format!(
                "ply\nformat {format} 1.0\nelement nothing 9223372036854775807\nelement vertex 3\n\
                 property uchar x\nproperty uchar y\nproperty uchar z\nelement face 1\n\
                 property list uchar uchar vertex_indices\nend_header\n"
            );
            let mut data = src.into_bytes();
            if format == "ascii" {
                data.extend(b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
            } else {
                data.extend([0, 0, 0, 1, 0, 0, 0, 1, 0, 3, 0, 1, 2]);
            }
            let m = mesh(&data);
            assert_eq!(m.positions[2], [0.0, 1.0, 0.0]);
            assert_eq!(faces(&m), vec![vec![0, 1, 2]]);
        }
    }

    #[test]
    fn lying_header_fails_before_allocating() {
        let src = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n\
                    property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                    end_header\n\0\0\0\0";
        let e = err(src);
        assert!(
            e.message
                .contains("announces 4000000000 'vertex' elements of at least 12 bytes"),
            "{}",
            e.message
        );
        let src = b"ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\n\
                    property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                    end_header\n0 0 0\n";
        let e = err(src);
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::EndOfFile,
                "unexpected end of file while reading vertex 1 (header announced 4000000000 vertices)"
            )
        );
        let src =
            b"ply\nformat ascii 1.0\nelement vertex 5000000000\nproperty float x\nend_header\n";
        assert!(err(src).message.contains("at most"));
    }

    #[test]
    fn ascii_errors() {
        let base = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                    element face 1\nproperty list uchar int vertex_indices\nend_header\n";
        let e = err(format!("{base}0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n").as_bytes());
        assert_eq!(
            (e.location, e.message.as_str()),
            (Location::Line(13), "face index 3 out of range (3 vertices)")
        );
        let e = err(format!("{base}0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n").as_bytes());
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::Line(11),
                "invalid number 'x' in vertex 1 (header announced 3 vertices)"
            )
        );
        let e = err(format!("{base}0 0 0\n1 0 0\n0 1 0\n2 0 1\n").as_bytes());
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::Line(13),
                "face 0 has 2 vertices, at least 3 are needed"
            )
        );
        let e = err(format!("{base}0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n").as_bytes());
        assert_eq!(
            e.message,
            "negative vertex index -1 in face 0 (header announced 1 faces)"
        );
        let e = err(format!("{base}0 0 0\n1 0 0\n0 1 0\n3 0 1\n").as_bytes());
        assert_eq!(
            (e.location, e.message.as_str()),
            (
                Location::EndOfFile,
                "unexpected end of file while reading face 0 (header announced 1 faces)"
            )
        );
        let e = err(format!("{base}0 0 0\n1 0 0\n0 1 0\n3 0 1 2.0\n").as_bytes());
        assert_eq!(
            e.message,
            "invalid integer '2.0' in face 0 (header announced 1 faces)"
        );
    }

    #[test]
    fn header_errors() {
        let cases: &[(&str, Location, &str)] = &[
            ("plx\n", Location::Line(1), "not a PLY file"),
            (
                "ply\nformat ascii 1.0\nelement vertex 3\n",
                Location::EndOfFile,
                "no 'end_header'",
            ),
            (
                "ply\nelement vertex 0\nend_header\n",
                Location::Line(3),
                "no 'format' line",
            ),
            (
                "ply\nformat utf8 1.0\n",
                Location::Line(2),
                "unknown PLY format 'utf8'",
            ),
            (
                "ply\nformat ascii 1.0\nproperty float x\n",
                Location::Line(3),
                "before any element",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\n",
                Location::Line(4),
                "unknown property type 'float128'",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex -1\n",
                Location::Line(3),
                "invalid element count '-1'",
            ),
            (
                "ply\nformat ascii 1.0\nelement\n",
                Location::Line(3),
                "element line without a name",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty list float int x\n",
                Location::Line(4),
                "count type",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float\n",
                Location::Line(4),
                "without a name",
            ),
            (
                "ply\nformat ascii 1.0\nbogus\n",
                Location::Line(3),
                "unknown PLY header line starting with 'bogus'",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n",
                Location::Line(3),
                "no 'z' property",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty list uchar float z\nend_header\n",
                Location::Line(3),
                "is a list",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
                Location::EndOfFile,
                "point cloud",
            ),
            (
                "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n",
                Location::EndOfFile,
                "no vertex element",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty int a\nend_header\n",
                Location::Line(7),
                "no 'vertex_indices'",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar float vertex_indices\nend_header\n",
                Location::Line(7),
                "list of integers",
            ),
        ];
        for (src, location, part) in cases {
            let e = err(src.as_bytes());
            assert_eq!(e.location, *location, "{src:?}: {e:?}");
            assert!(e.message.contains(part), "{src:?}: {}", e.message);
        }
    }
}
