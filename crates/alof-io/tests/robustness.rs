//! Readers never panic, hang or over-allocate, whatever the bytes: arbitrary input, and small
//! valid files of every format and encoding with bytes flipped, inserted or cut off, plain and
//! gzip-compressed. Whatever they accept satisfies the `RawMesh` invariants.

use std::io::Write;

use alof_io::{
    Format, GltfContainer, ObjWithUv, RawMesh, ReadError, gltf_with_uv_bytes, read_bytes,
    read_gltf_bytes_with_uv, read_obj_bytes_with_uv,
};
use flate2::Compression;
use flate2::write::GzEncoder;
use proptest::prelude::*;

const FORMATS: [Format; 6] = Format::ALL;

fn fuzz_cases() -> u32 {
    std::env::var("ALOF_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1024)
}

fn gzip(data: &[u8]) -> Vec<u8> {
    let mut e = GzEncoder::new(Vec::new(), Compression::fast());
    e.write_all(data).unwrap();
    e.finish().unwrap()
}

fn check(result: Result<RawMesh, ReadError>) -> Result<(), TestCaseError> {
    match result {
        Ok(mesh) => {
            prop_assert_eq!(mesh.check_invariants(), Ok(()));
            prop_assert!(mesh.n_faces() > 0);
        }
        Err(e) => {
            // Every error has a non-empty message.
            prop_assert!(!e.to_string().is_empty());
            if let ReadError::Parse { message, .. } = &e {
                prop_assert!(!message.is_empty());
            }
        }
    }
    Ok(())
}

fn check_all(bytes: &[u8]) -> Result<(), TestCaseError> {
    for format in FORMATS {
        check(read_bytes(bytes, format, "fuzz"))?;
    }
    for read_with_uv in [read_obj_bytes_with_uv, read_gltf_bytes_with_uv] {
        check_with_uv(read_with_uv(bytes, "fuzz"))?;
    }
    Ok(())
}

fn check_with_uv(
    result: Result<(RawMesh, Option<alof_io::UvLayer>), ReadError>,
) -> Result<(), TestCaseError> {
    match result {
        Ok((mesh, uv)) => {
            prop_assert_eq!(mesh.check_invariants(), Ok(()));
            if let Some(uv) = uv {
                prop_assert_eq!(uv.face_uv_indices.len(), mesh.face_indices.len());
                prop_assert!(
                    uv.face_uv_indices
                        .iter()
                        .all(|&i| (i as usize) < uv.uv.len())
                );
            }
        }
        Err(e) => prop_assert!(!e.to_string().is_empty()),
    }
    Ok(())
}

fn le_or_be(big: bool, v: [u8; 4]) -> [u8; 4] {
    if big { [v[3], v[2], v[1], v[0]] } else { v }
}

/// A glTF of two triangles with a seam, in the given container, as alof writes it.
fn gltf_seed(container: GltfContainer) -> Vec<u8> {
    let positions = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.5],
    ];
    let uv = [[0.0, 0.0], [0.5, 0.0], [0.0, 0.5], [0.6, 0.6], [1.0, 0.5]];
    gltf_with_uv_bytes(
        &ObjWithUv {
            comment: "seed",
            positions: &positions,
            uv: &uv,
            faces: &[[0, 1, 2], [1, 3, 2]],
            face_uv: &[[0, 1, 2], [4, 3, 2]],
        },
        container,
    )
    .unwrap()
}

/// Small valid files of every format and encoding.
fn seeds() -> Vec<(Format, Vec<u8>)> {
    let mut out = vec![
        (Format::Obj, b"# c\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\ng g\nf 1/1/1 2/2/1 3/3/1\nf -4/1 -2/3 -1/2\n".to_vec()),
        (Format::Obj, b"v 0 0 0\r\nv 1 0 0\r\nv 0 1 0 \\\r\n\r\nf 1//1 2//1 3//1 \r\nf 1 2 3 1\r\n".to_vec()),
        (Format::Off, b"OFF\n# c\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n4 0 1 2 3 255 0 0\n".to_vec()),
        (Format::Off, b"COFF 3 1 3\r\n0 0 0 1 1 1 1\r\n1 0 0 1 1 1 1\r\n0 1 0 1 1 1 1\r\n3 0 1 2\r\n".to_vec()),
        (Format::Ply, b"ply\nformat ascii 1.0\ncomment c\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\nelement tristrips 1\nproperty list int int vertex_indices\nend_header\n0 0 0 1\n1 0 0 2\n1 1 0 3\n0 1 0 4\n3 0 1 2\n5 0 1 2 -1 3\n".to_vec()),
        (Format::Stl, b"solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nendloop\nendfacet\nendsolid s\n".to_vec()),
    ];
    for big in [false, true] {
        for colour_count in [false, true] {
            let mut off = b"OFF BINARY\n".to_vec();
            for v in [4i32, 2, 0] {
                off.extend(le_or_be(big, v.to_le_bytes()));
            }
            for x in [
                0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0,
            ] {
                off.extend(le_or_be(big, x.to_le_bytes()));
            }
            for face in [&[0i32, 1, 2][..], &[0, 1, 2, 3]] {
                off.extend(le_or_be(big, (face.len() as i32).to_le_bytes()));
                for &i in face {
                    off.extend(le_or_be(big, i.to_le_bytes()));
                }
                if colour_count {
                    off.extend(le_or_be(big, 1i32.to_le_bytes()));
                    off.extend(le_or_be(big, 7i32.to_le_bytes()));
                }
            }
            out.push((Format::Off, off));
        }
        let mut ply = format!(
            "ply\nformat {} 1.0\nelement vertex 3\nproperty double x\nproperty float y\nproperty short z\nproperty uchar q\nelement face 1\nproperty list uchar uint vertex_indices\nproperty float a\nelement other 1\nproperty list uchar char junk\nend_header\n",
            if big { "binary_big_endian" } else { "binary_little_endian" }
        )
        .into_bytes();
        for (x, y, z) in [(0.0f64, 0.0f32, 0i16), (1.0, 0.0, 0), (0.0, 1.0, 1)] {
            ply.extend(if big {
                x.to_be_bytes()
            } else {
                x.to_le_bytes()
            });
            ply.extend(le_or_be(big, y.to_le_bytes()));
            ply.extend(if big {
                z.to_be_bytes()
            } else {
                z.to_le_bytes()
            });
            ply.push(9);
        }
        ply.push(3);
        for i in [0u32, 1, 2] {
            ply.extend(le_or_be(big, i.to_le_bytes()));
        }
        ply.extend(le_or_be(big, 0.5f32.to_le_bytes()));
        ply.extend([2, 1, 2]);
        out.push((Format::Ply, ply));
    }
    for header in [&b"binary"[..], b"solid binary"] {
        let mut stl = header.to_vec();
        stl.resize(80, 0);
        stl.extend(2u32.to_le_bytes());
        for tri in [
            [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0],
        ] {
            stl.extend([0u8; 12]);
            for x in tri {
                stl.extend(x.to_le_bytes());
            }
            stl.extend([0u8; 2]);
        }
        out.push((Format::Stl, stl));
    }
    out.push((Format::Glb, gltf_seed(GltfContainer::Binary)));
    out.push((Format::Gltf, gltf_seed(GltfContainer::Embedded)));
    out
}

#[test]
fn seeds_are_valid() {
    for (i, (format, bytes)) in seeds().into_iter().enumerate() {
        let mesh = read_bytes(&bytes, format, "seed").unwrap_or_else(|e| panic!("seed {i}: {e}"));
        mesh.check_invariants().unwrap();
        let zipped = read_bytes(&gzip(&bytes), format, "seed.gz").unwrap();
        assert_eq!(mesh, zipped);
    }
}

/// A mutation of a seed file.
#[derive(Clone, Debug)]
enum Mutation {
    Set(prop::sample::Index, u8),
    Flip(prop::sample::Index, u8),
    Insert(prop::sample::Index, Vec<u8>),
    Remove(prop::sample::Index, usize),
    Truncate(prop::sample::Index),
    /// Overwrite with a decimal number (lying counts in text headers).
    Number(prop::sample::Index, u64),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<prop::sample::Index>(), any::<u8>()).prop_map(|(i, b)| Mutation::Set(i, b)),
        (any::<prop::sample::Index>(), 0u8..8).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (
            any::<prop::sample::Index>(),
            prop::collection::vec(any::<u8>(), 1..8)
        )
            .prop_map(|(i, v)| Mutation::Insert(i, v)),
        (any::<prop::sample::Index>(), 1usize..16).prop_map(|(i, n)| Mutation::Remove(i, n)),
        any::<prop::sample::Index>().prop_map(Mutation::Truncate),
        (
            any::<prop::sample::Index>(),
            prop_oneof![
                Just(u64::from(u32::MAX)),
                Just(u64::MAX),
                any::<u64>(),
                0u64..10
            ]
        )
            .prop_map(|(i, n)| Mutation::Number(i, n)),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    if bytes.is_empty() {
        return;
    }
    match m {
        Mutation::Set(i, b) => {
            let i = i.index(bytes.len());
            bytes[i] = *b;
        }
        Mutation::Flip(i, bit) => {
            let i = i.index(bytes.len());
            bytes[i] ^= 1 << bit;
        }
        Mutation::Insert(i, v) => {
            let i = i.index(bytes.len() + 1);
            bytes.splice(i..i, v.iter().copied());
        }
        Mutation::Remove(i, n) => {
            let i = i.index(bytes.len());
            let end = (i + n).min(bytes.len());
            bytes.drain(i..end);
        }
        Mutation::Truncate(i) => {
            let i = i.index(bytes.len());
            bytes.truncate(i);
        }
        Mutation::Number(i, n) => {
            let i = i.index(bytes.len());
            let digits = n.to_string().into_bytes();
            let end = (i + digits.len().min(3)).min(bytes.len());
            bytes.splice(i..end, digits);
        }
    }
}

proptest! {
    // ALOF_FUZZ_CASES=100000 for a longer hunt.
    #![proptest_config(ProptestConfig { cases: fuzz_cases(), ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..1500)) {
        check_all(&bytes)?;
    }

    #[test]
    fn arbitrary_bytes_behind_magic_numbers_never_panic(
        prefix in prop::sample::select(vec![&b"ply\nformat binary_little_endian 1.0\n"[..], b"ply\nformat ascii 1.0\nelement vertex 3\n", b"OFF BINARY\n", b"OFF\n", b"solid ", b"\x1f\x8b", b"v 1 2 3\nf ", b"glTF\x02\0\0\0", b"{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"byteLength\":"]),
        bytes in prop::collection::vec(any::<u8>(), 0..600),
    ) {
        let mut data = prefix.to_vec();
        data.extend(bytes);
        check_all(&data)?;
    }

    #[test]
    fn gzipped_arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..800)) {
        check_all(&gzip(&bytes))?;
    }

    #[test]
    fn mutated_valid_files_never_panic(
        seed in any::<prop::sample::Index>(),
        mutations in prop::collection::vec(mutation(), 1..5),
        zip_before in any::<bool>(),
    ) {
        let seeds = seeds();
        let (_, original) = &seeds[seed.index(seeds.len())];
        let mut bytes = if zip_before { gzip(original) } else { original.clone() };
        for m in &mutations {
            apply(&mut bytes, m);
        }
        check_all(&bytes)?;
        if !zip_before {
            check_all(&gzip(&bytes))?;
        }
    }
}

#[test]
fn lying_headers_fail_fast_without_allocating() {
    // Each announces billions of elements in a tiny file; each must fail quickly (an attempt to
    // reserve such sizes would abort the test process).
    let cases: Vec<(Format, Vec<u8>)> = vec![
        (Format::Off, b"OFF\n4000000000 4000000000 0\n0 0 0\n".to_vec()),
        (Format::Off, {
            let mut v = b"OFF BINARY\n".to_vec();
            for n in [i32::MAX, i32::MAX, 0] {
                v.extend(n.to_le_bytes());
            }
            v
        }),
        (Format::Ply, b"ply\nformat binary_big_endian 1.0\nelement vertex 4294967295\nproperty float x\nproperty float y\nproperty float z\nelement face 18446744073709551615\nproperty list uint int vertex_indices\nend_header\n\0\0\0\0".to_vec()),
        (Format::Ply, b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n0 0 0 1 0 0 0 1 0 4294967295 0 1 2\n".to_vec()),
        (Format::Ply, b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\xff\xff\xff\xff".to_vec()),
        (Format::Stl, {
            let mut v = vec![0u8; 80];
            v.extend(u32::MAX.to_le_bytes());
            v
        }),
        (Format::Glb, {
            let mut v = b"glTF\x02\0\0\0\x14\0\0\0".to_vec();
            v.extend(u32::MAX.to_le_bytes());
            v.extend(b"JSON");
            v
        }),
        (Format::Gltf, br#"{"asset": {"version": "2.0"}, "buffers": [{"byteLength": 18446744073709551615, "uri": "data:,"}], "bufferViews": [{"buffer": 0, "byteLength": 18446744073709551615, "byteStride": 4}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 18446744073709551615, "type": "VEC3"}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]}"#.to_vec()),
        (Format::Gltf, br#"{"asset": {"version": "2.0"}, "buffers": [{"byteLength": 12, "uri": "data:;base64,AAAAAAAAAAAAAAAA"}], "bufferViews": [{"buffer": 0, "byteLength": 12}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4000000000, "type": "VEC3"}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]}"#.to_vec()),
    ];
    for (format, bytes) in cases {
        let start = std::time::Instant::now();
        let e = read_bytes(&bytes, format, "liar").unwrap_err();
        assert!(start.elapsed().as_secs_f64() < 1.0, "{e}");
        eprintln!("{e}");
    }
}

/// A PLY header with the given encoding, counts and types, as generated below.
fn ply_header(
    encoding: &str,
    n_vertex: u64,
    n_face: u64,
    coord: &str,
    count: &str,
    index: &str,
) -> Vec<u8> {
    format!(
        "ply\nformat {encoding} 1.0\nelement vertex {n_vertex}\nproperty {coord} x\nproperty {coord} y\nproperty {coord} z\nelement face {n_face}\nproperty list {count} {index} vertex_indices\nend_header\n"
    )
    .into_bytes()
}

/// Counts a header may announce: small, around the 32-bit limit, and huge.
fn any_count() -> impl Strategy<Value = u64> {
    prop_oneof![
        0u64..8,
        Just(u64::from(u32::MAX)),
        Just(u64::from(u32::MAX) + 1),
        Just(4_000_000_000),
        Just(u64::MAX),
        any::<u64>(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: fuzz_cases(), ..ProptestConfig::default() })]

    /// PLY in all three encodings (binary big-endian included) with arbitrary element counts
    /// and property types, followed by arbitrary bytes: a mesh or an error, quickly, and no
    /// allocation beyond what the bytes could describe (a reservation of what a lying count
    /// announces would abort the test process).
    #[test]
    fn ply_headers_with_lying_counts_never_panic(
        encoding in prop::sample::select(vec!["ascii", "binary_little_endian", "binary_big_endian"]),
        n_vertex in any_count(),
        n_face in any_count(),
        coord in prop::sample::select(vec!["float", "double", "uchar", "int", "short", "float64"]),
        count in prop::sample::select(vec!["uchar", "ushort", "uint", "int", "char"]),
        index in prop::sample::select(vec!["int", "uint", "uchar", "short", "uint32"]),
        body in prop::collection::vec(any::<u8>(), 0..400),
    ) {
        let mut bytes = ply_header(encoding, n_vertex, n_face, coord, count, index);
        bytes.extend(body);
        let start = std::time::Instant::now();
        check_all(&bytes)?;
        prop_assert!(start.elapsed().as_secs_f64() < 2.0);
    }

    /// `OFF BINARY` with arbitrary counts in either byte order, then arbitrary bytes.
    #[test]
    fn off_binary_with_lying_counts_never_panic(
        counts in prop::array::uniform3(prop_oneof![0i32..8, Just(i32::MAX), Just(-1), any::<i32>()]),
        big in any::<bool>(),
        body in prop::collection::vec(any::<u8>(), 0..400),
    ) {
        let mut bytes = b"OFF BINARY\n".to_vec();
        for c in counts {
            bytes.extend(if big { c.to_be_bytes() } else { c.to_le_bytes() });
        }
        bytes.extend(body);
        let start = std::time::Instant::now();
        check_all(&bytes)?;
        check_all(&gzip(&bytes))?;
        prop_assert!(start.elapsed().as_secs_f64() < 2.0);
    }

    /// Binary STL with an arbitrary triangle count and a body that may not match it.
    #[test]
    fn stl_binary_with_lying_counts_never_panic(
        header in prop::collection::vec(any::<u8>(), 80),
        count in prop_oneof![0u32..8, Just(u32::MAX), any::<u32>()],
        body in prop::collection::vec(any::<u8>(), 0..400),
    ) {
        let mut bytes = header;
        bytes.extend(count.to_le_bytes());
        bytes.extend(body);
        check_all(&bytes)?;
    }
}
