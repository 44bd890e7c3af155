"""The Python package against the `alof` CLI on every shared mesh: the same UVs (to 1e-12),
the same triangles, the same figures, and the same errors."""

import json
import subprocess

import numpy as np
import pytest

import alof
from conftest import shared_mesh_names
from objfile import read_obj_with_uv

NAMES = shared_mesh_names() or ["<no shared meshes>"]


def run_cli(cli, *args):
    return subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True)


def assert_same_map(m: alof.Map, obj_path, report_path=None):
    V, uv, faces, uv_faces = read_obj_with_uv(obj_path)
    # The OBJ's numbers read back to the identical f64: the same UVs, bit for bit.
    np.testing.assert_array_equal(m.uv, uv)
    np.testing.assert_array_equal(m.uv_faces, uv_faces)
    np.testing.assert_array_equal(m.faces, faces)
    # Each UV row's input vertex is the OBJ's `v` of the same corner.
    np.testing.assert_array_equal(m.vertex[m.uv_faces], m.faces)
    if report_path is not None:
        cli_report = json.loads(report_path.read_text())
        for key in ("distortion", "overlaps", "cleaning", "seam_vertices", "input_vertices"):
            assert m.report[key] == cli_report[key], key
        assert len(m.report["charts"]) == len(cli_report["charts"])
        if "atlas" in cli_report:
            # All but the times (`wall_ms`, `packing_cuts_ms`, `packing_ms`).
            ours = {k: v for k, v in m.report["atlas"].items() if not k.endswith("_ms")}
            theirs = {k: v for k, v in cli_report["atlas"].items() if not k.endswith("_ms")}
            assert ours == theirs


def flatten_both(cli, path, tmp_path, command, **kwargs):
    """Runs `alof COMMAND path` and the Python call; where the default fails on a
    non-manifold edge, both fail the same way and both run again with cut_nonmanifold."""
    out, rep = tmp_path / "out.obj", tmp_path / "report.json"
    V, F = alof.read(path)
    call = alof.flatten if command == "flatten" else alof.atlas
    r = run_cli(cli, command, path, "-o", out, "--json", rep, "-q")
    if command == "flatten" and r.returncode == 1 and "non-manifold edge" in r.stderr:
        with pytest.raises(ValueError, match="non-manifold edge") as err:
            call(V, F, name=str(path))
        # The library's message, word for word.
        assert str(err.value).split("non-manifold edge", 1)[1] in r.stderr
        assert not out.exists()
        r = run_cli(cli, command, path, "--cut-nonmanifold", "-o", out, "--json", rep, "-q")
        kwargs["cut_nonmanifold"] = True
    assert r.returncode == 0, r.stderr
    m = call(V, F, name=str(path), **kwargs)
    return m, out, rep


@pytest.mark.parametrize("name", NAMES)
def test_flatten_same_as_cli(meshes, cli, tmp_path, name):
    m, out, rep = flatten_both(cli, meshes / name, tmp_path, "flatten")
    assert_same_map(m, out, rep)
    assert m.distortion["flipped"] == 0 and m.distortion["zero_area"] == 0


@pytest.mark.parametrize("name", NAMES)
def test_atlas_same_as_cli(meshes, cli, tmp_path, name):
    m, out, rep = flatten_both(cli, meshes / name, tmp_path, "atlas")
    assert_same_map(m, out, rep)
    assert m.uv.min() >= 0.0 and m.uv.max() <= 1.0
    assert m.report["atlas"]["padding_conflicts"] == 0


def test_atlas_without_packing_cuts_same_as_cli(meshes, cli, tmp_path):
    path = meshes / "plane_holes.obj"
    out, rep = tmp_path / "out.obj", tmp_path / "report.json"
    r = run_cli(cli, "atlas", path, "--no-packing-cuts", "-o", out, "--json", rep, "-q")
    assert r.returncode == 0, r.stderr
    V, F = alof.read(path)
    m = alof.atlas(V, F, packing_cuts=False, name=str(path))
    assert_same_map(m, out, rep)
    assert m.report["atlas"]["packing_cuts"] == 0
    cut = alof.atlas(V, F, name=str(path))
    assert cut.report["atlas"]["packing_cuts"] > 0
    assert cut.report["atlas"]["utilization"] > m.report["atlas"]["utilization"]


def test_atlas_seam_weight_same_as_cli(meshes, cli, tmp_path):
    path = meshes / "camelhead.off"
    out, rep = tmp_path / "out.obj", tmp_path / "report.json"
    r = run_cli(cli, "atlas", path, "--seam-weight", "0.05", "-o", out, "--json", rep, "-q")
    assert r.returncode == 0, r.stderr
    V, F = alof.read(path)
    m = alof.atlas(V, F, seam_weight=0.05, name=str(path))
    assert_same_map(m, out, rep)
    default = alof.atlas(V, F, name=str(path))
    assert m.report["atlas"]["packing_cuts"] < default.report["atlas"]["packing_cuts"]


def test_pins_same_as_cli(meshes, cli, tmp_path):
    path = meshes / "face_holes.off"
    pins = {0: (0.1, 0.2), 100: (0.5, 0.5), 2000: (0.9, 0.7)}
    out, rep = tmp_path / "out.obj", tmp_path / "report.json"
    args = [f"--pin={v}:{u},{w}" for v, (u, w) in pins.items()]
    r = run_cli(cli, "flatten", path, *args, "-o", out, "--json", rep, "-q")
    assert r.returncode == 0, r.stderr
    V, F = alof.read(path)
    m = alof.flatten(V, F, pins=pins, name=str(path))
    assert_same_map(m, out, rep)
    ours = [(x["max"], x["rms"]) for x in m.report["constraints"]["residuals"]]
    theirs = [(x["max"], x["rms"]) for x in json.loads(rep.read_text())["constraints"]["residuals"]]
    assert ours == theirs
    # The same pins as an array and as a (vertices, targets) pair.
    rows = np.array([[v, u, w] for v, (u, w) in pins.items()])
    for given in (rows, (rows[:, 0].astype(np.int32), rows[:, 1:])):
        np.testing.assert_array_equal(alof.flatten(V, F, pins=given).uv, m.uv)


@pytest.mark.parametrize("name", ["42400-IDGH.stl", "camelhead.off", "bun_zipper_res4.ply"])
def test_metrics_same_as_cli(meshes, cli, tmp_path, name):
    out, rep = tmp_path / "out.obj", tmp_path / "metrics.json"
    r = run_cli(cli, "atlas", meshes / name, "-o", out, "-q")
    assert r.returncode == 0, r.stderr
    r = run_cli(cli, "metrics", out, "--json", rep)
    assert r.returncode == 0, r.stderr
    V, uv, faces, uv_faces = read_obj_with_uv(out)
    ours = alof.metrics(V, faces, uv, uv_faces)
    theirs = json.loads(rep.read_text())
    for key in ("distortion", "charts", "mirrored_charts", "triangles", "uv_points"):
        assert ours[key] == theirs[key], key
    for key in ("overlapping_pairs", "boundary_intersections", "boundary_edges"):
        assert ours["overlap"][key] == theirs["overlap"][key], key


@pytest.mark.parametrize("ext", [".obj", ".glb", ".gltf"])
def test_write_gives_the_cli_file(meshes, cli, tmp_path, ext):
    path = meshes / "42400-IDGH.stl"
    ours, theirs = tmp_path / f"ours{ext}", tmp_path / f"theirs{ext}"
    r = run_cli(cli, "flatten", path, "-o", theirs, "-q")
    assert r.returncode == 0, r.stderr
    V, F = alof.read(path)
    alof.write(ours, V, alof.flatten(V, F), name=str(path))
    # The same bytes: only the file comment names the mesh, and it is named alike.
    assert ours.read_bytes() == theirs.read_bytes()


def test_write_errors_leave_no_file(tmp_path):
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    m = alof.flatten(V, [[0, 1, 2]])
    with pytest.raises(ValueError, match="unknown output format"):
        alof.write(tmp_path / "x.txt", V, m)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        alof.write(tmp_path / "no" / "x.obj", V, m)
    with pytest.raises(ValueError, match="out of range"):
        alof.write(tmp_path / "x.glb", V[:2], m)
    assert list(tmp_path.iterdir()) == []
