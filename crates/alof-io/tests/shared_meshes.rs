//! Reads every mesh of the shared test folder and checks its vertex and face counts against the
//! table of its MANIFEST.md (for STL, V counts vertices after welding equal coordinates).
//!
//! The folder is `../shared/meshes` beside the repository. Where it is missing the tests are
//! ignored (see `paths::shared_meshes`).

use std::path::Path;
use std::time::Instant;

use alof_io::{RawMesh, read_obj_with_uv, read_path};

mod paths;

use paths::shared_meshes;

/// (file, V, F, polygon size of every face)
const EXPECTED: &[(&str, usize, usize, usize)] = &[
    ("hole_capsule.off", 89, 76, 4),
    ("bun_zipper_res4.ply", 453, 948, 3),
    ("beetle.obj", 1148, 2053, 3),
    ("face_holes.off", 4291, 8288, 3),
    ("beetle.off", 5105, 9664, 3),
    ("plane_holes.obj", 8519, 16747, 3),
    ("camelhead.off", 11381, 22704, 3),
    ("human_neutral.obj", 10475, 20908, 3),
    ("AcrossRiver.stl.gz", 10464, 20520, 3),
    ("face.obj", 17157, 34144, 3),
    ("bifurcation.off", 16285, 32352, 3),
    ("bun_zipper.ply", 35947, 69451, 3),
    ("42400-IDGH.stl", 5500, 11036, 3),
    ("turbineblade.ply", 99519, 199034, 3),
    ("motorBike.obj.gz", 132871, 331653, 3),
];

fn read(dir: &Path, name: &str) -> RawMesh {
    let start = Instant::now();
    let mesh = read_path(&dir.join(name)).unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "read {name}: {} V, {} F in {:.1} ms",
        mesh.positions.len(),
        mesh.n_faces(),
        start.elapsed().as_secs_f64() * 1e3
    );
    mesh.check_invariants()
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    mesh
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn every_shared_mesh_has_the_manifest_counts() {
    let dir = shared_meshes();
    for &(name, v, f, poly) in EXPECTED {
        let mesh = read(&dir, name);
        assert_eq!(
            (mesh.positions.len(), mesh.n_faces()),
            (v, f),
            "{name}: V and F"
        );
        assert!(
            (0..mesh.n_faces()).all(|i| mesh.face(i).len() == poly),
            "{name}: every face has {poly} vertices"
        );
        assert!(
            mesh.positions.iter().flatten().all(|x| x.is_finite()),
            "{name}: finite coordinates"
        );
    }
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn every_mesh_file_in_the_folder_is_covered() {
    let dir = shared_meshes();
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| alof_io::format_from_path(Path::new(n)).is_some())
        .collect();
    names.sort();
    let mut expected: Vec<String> = EXPECTED.iter().map(|e| e.0.to_string()).collect();
    expected.sort();
    assert_eq!(names, expected);
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn uv_layers_of_the_shared_obj_files() {
    let dir = shared_meshes();
    // human_neutral.obj has `f v/vt/vn`: a full UV layer.
    let (mesh, uv) =
        read_obj_with_uv(&dir.join("human_neutral.obj")).unwrap_or_else(|e| panic!("{e}"));
    let uv = uv.expect("human_neutral.obj has texture coordinates on every face");
    assert_eq!(uv.face_uv_indices.len(), mesh.face_indices.len());
    assert!(
        uv.face_uv_indices
            .iter()
            .all(|&i| (i as usize) < uv.uv.len())
    );
    // beetle.obj has `f v//vn`: no UV layer.
    let (mesh, uv) = read_obj_with_uv(&dir.join("beetle.obj")).unwrap_or_else(|e| panic!("{e}"));
    assert!(uv.is_none());
    assert_eq!(mesh.n_faces(), 2053);
    // Other formats: the mesh and no UV layer.
    let (mesh, uv) = read_obj_with_uv(&dir.join("beetle.off")).unwrap_or_else(|e| panic!("{e}"));
    assert!(uv.is_none());
    assert_eq!(mesh.n_faces(), 9664);
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn truncated_real_files_give_clear_errors() {
    let dir = shared_meshes();
    let beetle = std::fs::read(dir.join("beetle.off")).unwrap();
    let e = alof_io::read_bytes(&beetle[..4096], alof_io::Format::Off, "beetle.off").unwrap_err();
    assert_eq!(
        e.to_string(),
        "beetle.off: byte 4096: unexpected end of file while reading vertex 339 (header announced 5105 vertices)"
    );
    let cut = beetle.len() - 16 * 9647 + 5;
    let e = alof_io::read_bytes(&beetle[..cut], alof_io::Format::Off, "beetle.off").unwrap_err();
    assert!(e.to_string().starts_with(&format!("beetle.off: byte {cut}: unexpected end of file while reading face 17 (header announced 9664 faces")), "{e}");

    let gz = std::fs::read(dir.join("motorBike.obj.gz")).unwrap();
    let e = alof_io::read_bytes(
        &gz[..gz.len() / 2],
        alof_io::Format::Obj,
        "motorBike.obj.gz",
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("gzip data is truncated or corrupt"),
        "{e}"
    );

    let ply = std::fs::read(dir.join("turbineblade.ply")).unwrap();
    let e = alof_io::read_bytes(
        &ply[..ply.len() - 7],
        alof_io::Format::Ply,
        "turbineblade.ply",
    )
    .unwrap_err();
    assert!(
        e.to_string().starts_with(&format!(
            "turbineblade.ply: byte {}: unexpected end of file while reading face 199033",
            ply.len() - 7
        )),
        "{e}"
    );
}
