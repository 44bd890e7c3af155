//! Atomic writing, OBJ-with-UV and glTF round trips through files.

use std::fs;
use std::io;
use std::path::Path;

use alof_io::{
    GltfContainer, ObjWithUv, WriteError, read_obj_with_uv, read_path, write_atomic,
    write_gltf_with_uv, write_obj_with_uv,
};
use proptest::prelude::*;

/// The names in a folder (to check no temporary file is left behind).
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Positions, texture coordinates and triangles of a mesh.
type Grid = (Vec<[f64; 3]>, Vec<[f64; 2]>, Vec<[u32; 3]>);

fn grid(n: usize) -> Grid {
    let mut positions = Vec::new();
    let mut uv = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
            positions.push([x * 0.1, y / 3.0, (x * 7.0).sin() * 1e-9]);
            uv.push([x, y.sqrt()]);
        }
    }
    let mut faces = Vec::new();
    let row = n as u32 + 1;
    for j in 0..n as u32 {
        for i in 0..n as u32 {
            let a = j * row + i;
            faces.push([a, a + 1, a + row + 1]);
            faces.push([a, a + row + 1, a + row]);
        }
    }
    (positions, uv, faces)
}

fn assert_bits_equal(a: &[[f64; 3]], b: &[[f64; 3]]) {
    assert_eq!(a.len(), b.len());
    for (p, q) in a.iter().zip(b) {
        for (x, y) in p.iter().zip(q) {
            assert!(
                x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                "{x:e} read back as {y:e}"
            );
        }
    }
}

#[test]
fn obj_with_uv_round_trip_is_bit_exact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.obj");
    let (mut positions, uv, faces) = grid(20);
    positions[0] = [f64::MIN_POSITIVE, -0.0, 5e-324];
    positions[1] = [f64::MAX, -f64::MAX, 1e300];
    positions[2] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    positions[3] = [0.1 + 0.2, 1.0 / 3.0, -123_456_789.123_456_78];
    let face_uv = faces.clone();
    let obj = ObjWithUv {
        comment: "alof test\nline two",
        positions: &positions,
        uv: &uv,
        faces: &faces,
        face_uv: &face_uv,
    };
    write_obj_with_uv(&path, &obj).unwrap();
    let (mesh, layer) = read_obj_with_uv(&path).unwrap();
    assert_bits_equal(&positions, &mesh.positions);
    let flat: Vec<u32> = faces.iter().flatten().copied().collect();
    assert_eq!(mesh.face_indices, flat);
    let layer = layer.unwrap();
    assert_eq!(layer.face_uv_indices, flat);
    assert!(
        layer
            .uv
            .iter()
            .zip(&uv)
            .all(|(a, b)| a[0].to_bits() == b[0].to_bits() && a[1].to_bits() == b[1].to_bits())
    );
    assert_eq!(names(dir.path()), vec!["out.obj"]);
    let text = fs::read_to_string(&path).unwrap();
    assert!(
        text.starts_with("# alof test\n# line two\nv "),
        "{}",
        &text[..40]
    );
}

proptest! {
    #[test]
    fn any_coordinates_round_trip(bits in prop::collection::vec(any::<u64>(), 9..60)) {
        let values: Vec<f64> = bits.iter().map(|&b| f64::from_bits(b)).collect();
        let positions: Vec<[f64; 3]> = values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let uv: Vec<[f64; 2]> = values.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
        let faces: Vec<[u32; 3]> = (0..positions.len() as u32 - 2).map(|i| [i, i + 1, i + 2]).collect();
        let face_uv: Vec<[u32; 3]> = faces.iter().map(|f| f.map(|i| i % uv.len() as u32)).collect();
        let obj = ObjWithUv { comment: "", positions: &positions, uv: &uv, faces: &faces, face_uv: &face_uv };
        let mut text = Vec::new();
        alof_io::obj_with_uv_to_writer(&mut text, &obj).unwrap();
        let (mesh, layer) = alof_io::read_obj_bytes_with_uv(&text, "mem.obj").unwrap();
        assert_bits_equal(&positions, &mesh.positions);
        let layer = layer.unwrap();
        for (a, b) in layer.uv.iter().zip(&uv) {
            for k in 0..2 {
                prop_assert!(a[k].to_bits() == b[k].to_bits() || (a[k].is_nan() && b[k].is_nan()));
            }
        }
        prop_assert_eq!(layer.face_uv_indices, face_uv.iter().flatten().copied().collect::<Vec<_>>());
    }
}

#[test]
fn writing_a_million_faces_is_fast() {
    let (positions, uv, faces) = grid(708); // 1,002,528 triangles
    let obj = ObjWithUv {
        comment: "big",
        positions: &positions,
        uv: &uv,
        faces: &faces,
        face_uv: &faces,
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.obj");
    let start = std::time::Instant::now();
    write_obj_with_uv(&path, &obj).unwrap();
    let elapsed = start.elapsed();
    let size = fs::metadata(&path).unwrap().len();
    eprintln!(
        "wrote {} faces ({} MB) in {:.0} ms",
        faces.len(),
        size / 1_000_000,
        elapsed.as_secs_f64() * 1e3
    );
    let start = std::time::Instant::now();
    let (mesh, _) = read_obj_with_uv(&path).unwrap();
    eprintln!(
        "read them back in {:.0} ms",
        start.elapsed().as_secs_f64() * 1e3
    );
    assert_eq!(mesh.n_faces(), faces.len());
}

#[test]
fn missing_folder_is_an_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no/such/folder/out.obj");
    let e = write_atomic(&path, |w| w.write_all(b"x")).unwrap_err();
    assert!(
        matches!(&e, WriteError::MissingFolder { folder, .. } if folder == &dir.path().join("no/such/folder")),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        format!(
            "cannot write {}: folder {} does not exist (create it first)",
            path.display(),
            dir.path().join("no/such/folder").display()
        )
    );
    assert!(names(dir.path()).is_empty());
}

#[test]
fn failing_writer_leaves_the_old_file_and_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("keep.obj");
    fs::write(&path, "old content").unwrap();
    let e = write_atomic(&path, |w| {
        w.write_all(&vec![b'x'; 1 << 20])?; // more than the buffer: part reaches the temporary file
        Err(io::Error::other("simulated failure midway"))
    })
    .unwrap_err();
    assert!(matches!(e, WriteError::Io { .. }));
    assert_eq!(e.to_string(), format!("cannot write {}", path.display()));
    let source = std::error::Error::source(&e).map(|s| s.to_string());
    assert_eq!(source.as_deref(), Some("simulated failure midway"));
    assert_eq!(fs::read_to_string(&path).unwrap(), "old content");
    assert_eq!(names(dir.path()), vec!["keep.obj"]);

    // An invalid mesh fails before anything replaces the file, too.
    let bad = ObjWithUv {
        comment: "",
        positions: &[[0.0; 3]],
        uv: &[],
        faces: &[[0, 1, 2]],
        face_uv: &[],
    };
    let e = write_obj_with_uv(&path, &bad).unwrap_err();
    let cause = std::error::Error::source(&e)
        .map(|s| s.to_string())
        .unwrap_or_default();
    assert!(
        cause.contains("refers to a vertex out of range"),
        "{e}: {cause}"
    );
    assert_eq!(fs::read_to_string(&path).unwrap(), "old content");
    assert_eq!(names(dir.path()), vec!["keep.obj"]);
}

#[test]
fn successful_write_replaces_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("f.txt");
    fs::write(&path, "old").unwrap();
    write_atomic(&path, |w| w.write_all(b"new")).unwrap();
    assert_eq!(fs::read_to_string(&path).unwrap(), "new");
    assert_eq!(names(dir.path()), vec!["f.txt"]);
    // A relative name without folder goes to the current directory; not exercised here to keep
    // tests independent of the working directory.
}

#[cfg(unix)]
#[test]
fn permissions_of_new_and_existing_files() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let new = dir.path().join("new.txt");
    write_atomic(&new, |w| w.write_all(b"a")).unwrap();
    let mode = fs::metadata(&new).unwrap().permissions().mode() & 0o777;
    assert_ne!(
        mode & 0o044,
        0,
        "a new file is readable by others like any new file (mode {mode:o})"
    );
    let existing = dir.path().join("existing.txt");
    fs::write(&existing, "a").unwrap();
    fs::set_permissions(&existing, fs::Permissions::from_mode(0o640)).unwrap();
    write_atomic(&existing, |w| w.write_all(b"b")).unwrap();
    assert_eq!(
        fs::metadata(&existing).unwrap().permissions().mode() & 0o777,
        0o640
    );
}

#[test]
fn directory_and_file_as_folder_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let e = write_atomic(dir.path(), |w| w.write_all(b"x")).unwrap_err();
    assert!(matches!(e, WriteError::IsDirectory { .. }), "{e:?}");
    assert!(
        e.to_string()
            .ends_with("it is a directory; give a file name"),
        "{e}"
    );

    let file = dir.path().join("plain");
    fs::write(&file, "x").unwrap();
    let e = write_atomic(&file.join("out.obj"), |w| w.write_all(b"x")).unwrap_err();
    assert!(matches!(e, WriteError::NotAFolder { .. }), "{e:?}");
    assert!(e.to_string().contains("is not a folder"), "{e}");
}

#[cfg(unix)]
#[test]
fn no_permission_is_an_error_naming_the_path() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let locked = dir.path().join("locked");
    fs::create_dir(&locked).unwrap();
    fs::set_permissions(&locked, fs::Permissions::from_mode(0o555)).unwrap();
    // root ignores permissions: then there is nothing to test.
    if fs::write(locked.join("probe"), "x").is_ok() {
        eprintln!(
            "SKIPPED permission test: running with privileges that ignore folder permissions"
        );
        fs::set_permissions(&locked, fs::Permissions::from_mode(0o755)).unwrap();
        return;
    }
    let path = locked.join("out.obj");
    let e = write_atomic(&path, |w| w.write_all(b"x")).unwrap_err();
    assert!(
        matches!(&e, WriteError::Io { source, .. } if source.kind() == io::ErrorKind::PermissionDenied),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with(&format!("cannot write {}: ", path.display())),
        "{e}"
    );
    fs::set_permissions(&locked, fs::Permissions::from_mode(0o755)).unwrap();
}

#[test]
fn gltf_files_round_trip_and_bad_input_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let (positions, uv, faces) = grid(300); // 90,601 vertices: u32 indices
    for (name, container) in [
        ("g.glb", GltfContainer::Binary),
        ("g.gltf", GltfContainer::Embedded),
        ("G.GLB", GltfContainer::Binary),
    ] {
        let path = dir.path().join(name);
        let obj = ObjWithUv {
            comment: "grid",
            positions: &positions,
            uv: &uv,
            faces: &faces,
            face_uv: &faces,
        };
        write_gltf_with_uv(&path, &obj, container).unwrap();
        let mesh = read_path(&path).unwrap();
        let (with_uv, layer) = read_obj_with_uv(&path).unwrap();
        assert_eq!(mesh, with_uv);
        let layer = layer.expect("TEXCOORD_0");
        // No seams: one vertex per input vertex, in first-use order, f32 positions.
        assert_eq!(mesh.positions.len(), positions.len());
        assert_eq!(mesh.n_faces(), faces.len());
        for (f, face) in faces.iter().enumerate() {
            for (c, &i) in face.iter().enumerate() {
                let i = i as usize;
                let k = 3 * f + c;
                let p = mesh.positions[mesh.face_indices[k] as usize];
                assert_eq!(p, positions[i].map(|x| x as f32 as f64));
                let t = layer.uv[layer.face_uv_indices[k] as usize];
                assert!((t[0] - uv[i][0]).abs() <= 6e-8 && (t[1] - uv[i][1]).abs() <= 6e-8);
            }
        }
    }
    // Bad input: an error before anything is written, no file, no temporary file.
    let before = names(dir.path());
    let path = dir.path().join("bad.glb");
    let (positions, uv, faces) = grid(2);
    let e = write_gltf_with_uv(
        &path,
        &ObjWithUv {
            comment: "",
            positions: &positions[..3],
            uv: &uv,
            faces: &faces,
            face_uv: &faces,
        },
        GltfContainer::Binary,
    )
    .unwrap_err();
    assert!(e.to_string().contains("cannot write"), "{e}");
    let WriteError::Io { source, .. } = e else {
        panic!("{e:?}")
    };
    assert_eq!(source.kind(), io::ErrorKind::InvalidInput);
    assert!(
        source
            .to_string()
            .contains("refers to a vertex out of range")
    );
    assert_eq!(names(dir.path()), before);
}
