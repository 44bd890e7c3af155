"""glTF from the CLI as Python users load it: trimesh sees the OBJ's UV layer, and
`alof.read` reads the glTF back to the same mesh."""

import os
import subprocess

import numpy as np
import pytest

import alof
from objfile import read_obj_with_uv


def trimesh_or_skip():
    try:
        import trimesh
    except ImportError:
        if os.environ.get("ALOF_REQUIRE_MESHES") == "1":
            raise
        pytest.skip("SKIPPED: trimesh is not installed (pip install ./python[test])")
    return trimesh


@pytest.mark.parametrize("command, name", [("flatten", "42400-IDGH.stl"), ("atlas", "camelhead.off")])
@pytest.mark.parametrize("ext", [".glb", ".gltf"])
def test_trimesh_loads_the_uv_layer_of_the_obj(meshes, cli, tmp_path, command, name, ext):
    trimesh = trimesh_or_skip()
    obj, gl = tmp_path / "out.obj", tmp_path / f"out{ext}"
    for out in (obj, gl):
        r = subprocess.run([str(cli), command, str(meshes / name), "-o", str(out), "-q"], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
    V, uv, faces, uv_faces = read_obj_with_uv(obj)
    tm = trimesh.load(gl, force="mesh", process=False)
    # Triangle by triangle, corner by corner: positions to f32, UVs to f32 (trimesh undoes the
    # glTF v flip).
    assert tm.faces.shape == faces.shape
    np.testing.assert_allclose(tm.vertices[tm.faces], V[faces], rtol=0, atol=2e-7 * np.ptp(V, axis=0).max())
    np.testing.assert_allclose(tm.visual.uv[tm.faces], uv[uv_faces], rtol=0, atol=1e-7)
    # Seams are split: one glTF vertex per (vertex, UV) pair of the OBJ.
    assert len(tm.vertices) == len({(a, b) for a, b in zip(faces.ravel(), uv_faces.ravel())})


def test_read_gltf_gives_the_mesh_back(meshes, cli, tmp_path):
    gl = tmp_path / "fh.glb"
    r = subprocess.run([str(cli), "flatten", str(meshes / "face_holes.off"), "-o", str(gl), "-q"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    V0, F0 = alof.read(meshes / "face_holes.off")
    V, F = alof.read(gl)  # positions welded back: the input's connectivity
    assert V.shape == V0.shape and F.shape == F0.shape
    m = alof.flatten(V, F)
    assert m.distortion["flipped"] == 0 and m.charts == 1
