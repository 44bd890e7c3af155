//! `alof edit` builds its charts with the same pipeline as `alof flatten`: a closed mesh with
//! handles is cut open (it was refused before), and so is the OBJ that `flatten` wrote for it.
//!
//! The test needs the shared meshes (`../shared/meshes` beside the repository) and is ignored
//! when the folder is missing (see `cli_common::shared_meshes`).

mod editor_common;

use std::process::Command;

use editor_common::*;

/// The editor's mesh and state: every UV finite, one per vertex of the cut mesh.
fn check_session(editor: &Editor) -> (u64, u64) {
    let mesh = get(editor.port, "/api/mesh").json();
    let state = get(editor.port, "/api/state").json();
    let vertices = mesh["vertices"].as_u64().expect("mesh.vertices");
    let input = mesh["input_vertices"]
        .as_u64()
        .expect("mesh.input_vertices");
    let uv = uv_of(&state["uv"]);
    assert_eq!(uv.len() as u64, vertices);
    assert!(uv.iter().all(|p| p[0].is_finite() && p[1].is_finite()));
    (input, vertices)
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn opens_a_closed_mesh_with_handles_and_its_own_flatten_output() {
    let mesh = shared_meshes().join("42400-IDGH.stl");
    // The closed genus-10 mesh: cut open (seam vertices added), every vertex mapped.
    let editor = Editor::start(&mesh, &[]);
    let (input, vertices) = check_session(&editor);
    assert!(
        vertices > input,
        "no seam was cut: {vertices} vertices for {input} input ones"
    );
    drop(editor);

    // The OBJ that `alof flatten` writes for it has the same closed surface (its `v`/`f`).
    let dir = scratch("editor_closed");
    let out = dir.join("idgh.obj");
    let status = Command::new(ALOF)
        .args(["flatten", "-q", "-o"])
        .arg(&out)
        .arg(&mesh)
        .status()
        .expect("run alof flatten");
    assert!(status.success());
    let editor = Editor::start(&out, &[]);
    let (input2, vertices2) = check_session(&editor);
    assert_eq!((input2, vertices2), (input, vertices));
}
