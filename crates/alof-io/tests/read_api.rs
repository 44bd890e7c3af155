//! The public reading API: path handling, format detection, gzip, error messages.

use std::fs;
use std::io::Write;
use std::path::Path;

use alof_io::{
    Format, Location, ReadError, format_from_path, read_bytes, read_obj_with_uv, read_path,
};
use flate2::Compression;
use flate2::write::GzEncoder;

const OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
const OFF: &str = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
const PLY: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                   element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
const STL: &str = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";

fn gzip(data: &[u8]) -> Vec<u8> {
    let mut e = GzEncoder::new(Vec::new(), Compression::fast());
    e.write_all(data).unwrap();
    e.finish().unwrap()
}

fn triangle() -> Vec<[f64; 3]> {
    vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
}

#[test]
fn format_detection_from_names() {
    let cases = [
        ("a.obj", Some(Format::Obj)),
        ("dir.x/A.OBJ", Some(Format::Obj)),
        ("a.Off", Some(Format::Off)),
        ("a.ply.gz", Some(Format::Ply)),
        ("a.STL.GZ", Some(Format::Stl)),
        ("a.tar.gz", None),
        ("a.gz", None),
        ("obj", None),
        ("a.objx", None),
        ("", None),
    ];
    for (name, format) in cases {
        assert_eq!(format_from_path(Path::new(name)), format, "{name}");
    }
}

#[test]
fn reads_every_format_plain_and_gzipped_from_paths() {
    let dir = tempfile::tempdir().unwrap();
    for (name, src) in [
        ("t.obj", OBJ),
        ("t.off", OFF),
        ("t.ply", PLY),
        ("t.stl", STL),
    ] {
        let plain = dir.path().join(name);
        fs::write(&plain, src).unwrap();
        let zipped = dir.path().join(format!("{name}.GZ"));
        fs::write(&zipped, gzip(src.as_bytes())).unwrap();
        // gzip is recognised by its magic bytes even without .gz in the name.
        let sneaky = dir.path().join(format!("sneaky_{name}"));
        fs::write(&sneaky, gzip(src.as_bytes())).unwrap();
        for path in [plain, zipped, sneaky] {
            let mesh = read_path(&path).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(mesh.positions, triangle(), "{}", path.display());
            assert_eq!(mesh.face(0), &[0, 1, 2]);
        }
    }
}

#[test]
fn path_errors_are_clear() {
    let dir = tempfile::tempdir().unwrap();
    let e = read_path(dir.path()).unwrap_err();
    assert!(matches!(e, ReadError::IsDirectory { .. }), "{e:?}");
    assert!(
        e.to_string().ends_with("is a directory, not a mesh file"),
        "{e}"
    );

    let missing = dir.path().join("missing.obj");
    let e = read_path(&missing).unwrap_err();
    assert!(
        matches!(&e, ReadError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound),
        "{e:?}"
    );
    // The cause is the error's source (printed by a chain-aware reporter), not repeated
    // in its own message.
    assert_eq!(e.to_string(), format!("cannot read {}", missing.display()));
    assert!(std::error::Error::source(&e).is_some());

    let txt = dir.path().join("mesh.txt");
    fs::write(&txt, OBJ).unwrap();
    let e = read_path(&txt).unwrap_err();
    assert!(matches!(e, ReadError::UnknownFormat { .. }), "{e:?}");
    assert!(
        e.to_string().contains(
            "unknown mesh format: expected a file name ending in .obj, .off, .ply, .stl, .glb or .gltf"
        ),
        "{e}"
    );

    let e = read_obj_with_uv(dir.path()).unwrap_err();
    assert!(matches!(e, ReadError::IsDirectory { .. }));
    let e = read_obj_with_uv(&missing).unwrap_err();
    assert!(matches!(e, ReadError::Io { .. }));
}

#[test]
fn parse_error_display_names_file_and_place() {
    let src = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 1203\n";
    let e = read_bytes(src.as_bytes(), Format::Off, "face_holes.off").unwrap_err();
    assert_eq!(
        e.to_string(),
        "face_holes.off: line 6: face index 1203 out of range (3 vertices)"
    );
    match e {
        ReadError::Parse { file, location, .. } => {
            assert_eq!(file, "face_holes.off");
            assert_eq!(location, Location::Line(6));
        }
        other => panic!("{other:?}"),
    }
    // The same error through gzip: line numbers are those of the decompressed text.
    let e = read_bytes(&gzip(src.as_bytes()), Format::Off, "f.off.gz").unwrap_err();
    assert_eq!(
        e.to_string(),
        "f.off.gz: line 6: face index 1203 out of range (3 vertices)"
    );
}

#[test]
fn empty_and_faceless_files_are_errors() {
    for format in [Format::Obj, Format::Off, Format::Ply, Format::Stl] {
        let e = read_bytes(b"", format, "empty").unwrap_err();
        assert_eq!(e.to_string(), "empty: end of file: the file is empty");
        let e = read_bytes(&gzip(b""), format, "empty.gz").unwrap_err();
        assert_eq!(e.to_string(), "empty.gz: end of file: the file is empty");
    }
    let e = read_bytes(b"# nothing\nv 1 2 3\n", Format::Obj, "points.obj").unwrap_err();
    assert_eq!(
        e.to_string(),
        "points.obj: end of file: no faces found (1 vertices): not a mesh, or not an OBJ file"
    );
    let e = read_bytes(b"OFF\n1 0 0\n0 0 0\n", Format::Off, "p.off").unwrap_err();
    assert!(e.to_string().contains("no faces found"), "{e}");
    let e = read_bytes(b"solid x\nendsolid x\n", Format::Stl, "e.stl").unwrap_err();
    assert!(e.to_string().contains("no facets found"), "{e}");
    let e = read_bytes(b"\x00\x01garbage", Format::Obj, "g.obj").unwrap_err();
    assert!(e.to_string().contains("no faces found"), "{e}");
}

#[test]
fn truncated_gzip_is_an_error() {
    let z = gzip(OBJ.repeat(100).as_bytes());
    let e = read_bytes(&z[..z.len() - 10], Format::Obj, "cut.obj.gz").unwrap_err();
    let text = e.to_string();
    assert!(text.starts_with("cut.obj.gz: byte "), "{text}");
    assert!(text.contains("gzip data is truncated or corrupt"), "{text}");
}

#[test]
fn obj_with_uv_from_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("uv.obj.gz");
    let src = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";
    fs::write(&path, gzip(src.as_bytes())).unwrap();
    let (mesh, uv) = read_obj_with_uv(&path).unwrap();
    assert_eq!(mesh.positions, triangle());
    let uv = uv.unwrap();
    assert_eq!(uv.uv, vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
    assert_eq!(uv.face_uv_indices, vec![0, 1, 2]);

    let mixed = dir.path().join("mixed.obj");
    fs::write(&mixed, format!("{src}f 1 2 3\n")).unwrap();
    let e = read_obj_with_uv(&mixed).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!(
            "{}: line 8: this face has no texture indices",
            mixed.display()
        )),
        "{e}"
    );
    // read_path does not care about texture indices.
    assert_eq!(read_path(&mixed).unwrap().n_faces(), 2);
}
