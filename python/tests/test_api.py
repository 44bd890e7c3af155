"""The Python API on its own: analytic cases, array conventions, errors, threads, trimesh."""

import os
import pickle
import threading
import time
import warnings
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import alof


def grid(n=12, z=lambda x, y: 0.0 * x):
    """An n × n grid of unit squares (two triangles each) over z(x, y)."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1))
    x, y = i.ravel().astype(float), j.ravel().astype(float)
    V = np.column_stack([x, y, z(x, y)])
    idx = lambda a, b: b * (n + 1) + a
    F = []
    for b in range(n):
        for a in range(n):
            F.append([idx(a, b), idx(a + 1, b), idx(a + 1, b + 1)])
            F.append([idx(a, b), idx(a + 1, b + 1), idx(a, b + 1)])
    return V, np.array(F)


def similarity_residual(P, Q):
    """Least-squares residual of Q ≈ s R P + t over 2D points (R a rotation, no reflection)."""
    p, q = P - P.mean(0), Q - Q.mean(0)
    zp, zq = p[:, 0] + 1j * p[:, 1], q[:, 0] + 1j * q[:, 1]
    a = np.vdot(zp, zq) / np.vdot(zp, zp)
    return np.linalg.norm(a * zp - zq) / np.linalg.norm(zq)


def test_flat_grid_comes_back_as_itself_up_to_a_similarity():
    V, F = grid()
    m = alof.flatten(V, F)
    assert m.uv.shape == (len(V), 2) and m.uv_faces.shape == F.shape
    np.testing.assert_array_equal(m.vertex, np.arange(len(V)))
    assert similarity_residual(V[:, :2], m.uv) < 1e-9
    assert abs(m.distortion["l2"] - 1.0) < 1e-9
    assert m.distortion["flipped"] == 0
    assert m.uv.min() >= 0.0 and m.uv.max() <= 1.0 + 1e-12


def test_developable_cylinder_patch_is_an_isometry():
    # A quarter of a cylinder of radius 5: developable, so the map is an isometry (surface units).
    n = 16
    V, F = grid(n)
    theta = V[:, 0] / n * (np.pi / 2)
    V3 = np.column_stack([5 * np.cos(theta), 5 * np.sin(theta), V[:, 1] * (5 * np.pi / 2) / n])
    m = alof.flatten(V3, F, uv_scale="surface")
    d = m.distortion
    assert d["l2"] < 1.002 and d["flipped"] == 0
    # Every edge keeps its length (to 1e-6 of it): an isometry.
    for a, b in [(0, 1), (1, 2), (2, 0)]:
        l3 = np.linalg.norm(V3[m.faces[:, a]] - V3[m.faces[:, b]], axis=1)
        luv = np.linalg.norm(m.uv[m.uv_faces[:, a]] - m.uv[m.uv_faces[:, b]], axis=1)
        assert np.max(np.abs(luv / l3 - 1)) < 1e-6


@pytest.mark.parametrize(
    "convert",
    [
        lambda V, F: (V.astype(np.float32), F.astype(np.int32)),
        lambda V, F: (np.asfortranarray(V), np.asfortranarray(F)),
        lambda V, F: (V.tolist(), F.tolist()),
        lambda V, F: (V, F.astype(np.uint32)),
    ],
    ids=["float32-int32", "fortran", "lists", "uint32"],
)
def test_array_likes_give_the_same_map(convert):
    V, F = grid(8, z=lambda x, y: 0.02 * (x - 4) ** 2)
    want = alof.flatten(V, F)
    V2, F2 = convert(V, F)
    got = alof.flatten(V2, F2)
    if np.asarray(V2).dtype == np.float32:
        got_ref = alof.flatten(np.asarray(V2, dtype=np.float64), F)
        np.testing.assert_array_equal(got.uv, got_ref.uv)
    else:
        np.testing.assert_array_equal(got.uv, want.uv)


@pytest.mark.parametrize(
    "V, F, match",
    [
        (np.zeros((4, 2)), [[0, 1, 2]], r"V must have shape \(n, 3\)"),
        (np.zeros((4, 3)), [[0, 1]], r"F must have shape \(m, 3\)"),
        (np.zeros((4, 3)), [[0, 1, 2.0]], "F must hold integer indices"),
        (np.array([["a", "b", "c"]]), [[0, 0, 0]], "V must hold numbers"),
        (np.eye(3), [[0, 1, 3]], "face 0, corner 2: vertex index 3 is out of range"),
        (np.eye(3), [[0, -1, 2]], "vertex index -1 is out of range"),
        (np.array([[0, 0, 0], [1, 0, np.nan], [0, 1, 0]]), [[0, 1, 2]], "vertex 1 has a non-finite"),
        (np.eye(3), np.zeros((0, 3), dtype=int), "no usable face"),
    ],
)
def test_bad_input_is_a_value_error_with_the_library_message(V, F, match):
    with pytest.raises(ValueError, match=match):
        alof.flatten(V, F)


def test_bad_options_name_the_keyword():
    V, F = grid(4)
    with pytest.raises(ValueError, match=r'refine="sometimes": expected one of'):
        alof.flatten(V, F, refine="sometimes")
    with pytest.raises(ValueError, match=r"resolution=8: give an atlas side from 16 to 8192"):
        alof.atlas(V, F, resolution=8)
    with pytest.raises(ValueError, match=r"max_stretch=0.5: give a finite stretch"):
        alof.atlas(V, F, max_stretch=0.5)
    with pytest.raises(ValueError, match=r"seam_weight=-1: give a finite weight"):
        alof.atlas(V, F, seam_weight=-1)


def test_closed_mesh_with_cut_off_is_a_value_error():
    # An octahedron: closed, so it cannot be flattened without a cut.
    V = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    with pytest.raises(ValueError, match=r"is closed: it has no boundary"):
        alof.flatten(V, F, cut="off")
    m = alof.flatten(V, F)  # cut open by default
    assert m.distortion["flipped"] == 0 and len(m.uv) > len(V)
    np.testing.assert_array_equal(V[m.vertex][m.uv_faces], V[m.faces])


def test_bad_constraints_and_pins():
    V, F = grid(6)
    with pytest.raises(ValueError, match="vertex 999 does not exist"):
        alof.flatten(V, F, pins={999: (0, 0), 1: (1, 1), 5: (0, 1)})
    with pytest.raises(ValueError, match="constraints"):
        alof.flatten(V, F, constraints={"version": 1, "points": [{"vertex": "x"}]})
    with pytest.raises(ValueError, match="first column"):
        alof.flatten(V, F, pins=[[0.5, 0, 0]])


def test_read_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="cannot read"):
        alof.read(tmp_path / "missing.obj")
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
    with pytest.raises(ValueError, match=r"bad.off: line 6: .*7"):
        alof.read(bad)
    with pytest.raises(ValueError, match="unknown mesh format"):
        alof.read(tmp_path / "mesh.xyz")


def test_read_triangulates_polygons_and_reports_cleaning(tmp_path):
    quad = tmp_path / "quads.obj"
    quad.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nf 1 2 3 4\nf 2 5 6 3\nf 1 2 3 4\n")
    mesh = alof.read(quad)
    V, F = mesh
    assert V.shape == (6, 3) and F.shape == (6, 3)
    np.testing.assert_array_equal(mesh.face, [0, 0, 1, 1, 2, 2])
    assert mesh.report["faces"] == 3
    assert mesh.report["cleaning"]["duplicate_triangles"] == 2


def test_prepared_pins_live_update_and_refined_solve():
    V, F = grid(20, z=lambda x, y: 0.05 * np.sin(x / 3) * np.cos(y / 4) * 4)
    pins = [0, 20, 440]
    p = alof.prepare(V, F, pins)
    assert p.n_pins == 3 and p.targets.shape == (3, 2)
    free = alof.flatten(V, F)
    np.testing.assert_allclose(p.targets, free.uv[pins], atol=0)  # no seams: row = vertex
    targets = p.targets * 1.5 + [0.1, -0.2]
    live = p.solve(targets, refine=False)
    assert live.report["solve_ms"] < 1000
    # Soft pins at μ = 1e4 × mean diag B: the live map meets them to a small residual.
    assert np.max(np.abs(live.uv[pins] - targets)) < 1e-3
    refined = p.solve(targets)
    assert refined.uv.shape == live.uv.shape
    assert refined.distortion["flipped"] == 0
    residuals = refined.report["constraints"]["residuals"]
    assert len(residuals) == 3 and max(r["max"] for r in residuals) < 1e-3
    # The refined solve is alof.flatten with the same pins, bit for bit.
    again = alof.flatten(V, F, pins=(np.array(pins), targets))
    np.testing.assert_array_equal(refined.uv, again.uv)
    with pytest.raises(ValueError, match=r"targets: expected shape \(3, 2\)"):
        p.solve(targets[:2])


def test_two_threads_flatten_at_once_with_the_gil_released():
    V1, F1 = grid(150, z=lambda x, y: 0.002 * (x - 75) ** 2)
    V2, F2 = grid(120, z=lambda x, y: 0.002 * (y - 60) ** 2)
    want = [alof.flatten(V1, F1).uv, alof.flatten(V2, F2).uv]
    with ThreadPoolExecutor(2) as pool:
        got = list(pool.map(lambda a: alof.flatten(*a).uv, [(V1, F1), (V2, F2)]))
    for w, g in zip(want, got):
        np.testing.assert_array_equal(w, g)
    # While one thread flattens, this one keeps running Python code.
    done = threading.Event()
    failure = []

    def work():
        try:
            alof.flatten(V1, F1)
        except BaseException as e:  # reported below, never a hang
            failure.append(e)
        finally:
            done.set()

    worker = threading.Thread(target=work)
    ticks, start = 0, time.perf_counter()
    worker.start()
    while not done.is_set() and time.perf_counter() - start < 120:
        ticks += 1
        time.sleep(0.001)
    worker.join(timeout=120)
    elapsed = time.perf_counter() - start
    assert not failure, failure
    assert done.is_set(), "the solve did not end within 120 s"
    assert elapsed > 0.05, "the solve was too quick to tell"
    # Held GIL: about no tick at all; released: one per ~1 ms (a tenth of that is asked).
    assert ticks > 0.1 * elapsed / 0.001, (ticks, elapsed)


def test_trimesh_interop(meshes):
    try:
        import trimesh
    except ImportError:
        if os.environ.get("ALOF_REQUIRE_MESHES") == "1":
            raise
        pytest.skip("SKIPPED: trimesh is not installed (pip install ./python[test])")
    tm = trimesh.load(meshes / "camelhead.off", process=False)
    m = alof.flatten(tm.vertices, tm.faces)
    out = trimesh.Trimesh(
        vertices=np.asarray(tm.vertices)[m.vertex],
        faces=m.uv_faces,
        visual=trimesh.visual.TextureVisuals(uv=m.uv),
        process=False,
    )
    assert abs(out.area - tm.area) < 1e-9 * tm.area
    assert m.distortion["flipped"] == 0
    # Through trimesh's glTF writer and reader (f32 UVs), the map survives.
    data = out.export(file_type="glb")
    back = trimesh.load(trimesh.util.wrap_as_stream(data), file_type="glb", process=False, force="mesh")
    np.testing.assert_array_equal(back.faces, m.uv_faces)
    assert np.max(np.abs(back.visual.uv - m.uv)) < 1e-7
    score = alof.metrics(back.vertices, back.faces, back.visual.uv, back.faces)
    assert abs(score["distortion"]["l2"] - m.distortion["l2"]) < 1e-5
    assert score["distortion"]["flipped"] == 0 and score["overlap"]["overlapping_pairs"] == 0


def test_inputs_are_not_coerced_silently():
    V, F = grid(6)
    with pytest.raises(ValueError, match="integer"):
        alof.flatten(V, F, pins={3.5: (0, 0), 1: (1, 1), 5: (0, 1)})
    with pytest.raises(ValueError, match="integer vertex indices"):
        alof.flatten(V, F, pins=[[1e20, 0, 0], [1, 1, 1], [5, 0, 1]])
    with pytest.raises(ValueError, match=r"resolution=2.7: give an integer"):
        alof.atlas(V, F, resolution=2.7)
    with pytest.raises(ValueError, match=r"resolution=-1: out of range"):
        alof.atlas(V, F, resolution=-1)
    with pytest.raises(ValueError, match="1-D list of vertex indices"):
        alof.prepare(V, F, [[0, 1], [2, 3]])
    with pytest.raises(ValueError, match=r"F must have shape|no usable face"):
        alof.flatten(V, [])
    # refine as a bool
    np.testing.assert_array_equal(alof.flatten(V, F, refine=False).uv, alof.flatten(V, F, refine="off").uv)


def test_cleaning_changes_are_warnings():
    V, F = grid(6)
    F2 = np.vstack([F, F[:1]])  # a duplicate triangle, dropped by cleaning
    with pytest.warns(alof.AlofWarning, match="1 duplicate triangles dropped"):
        m = alof.flatten(V, F2)
    assert m.warnings == ("1 duplicate triangles dropped",)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert alof.flatten(V, F).warnings == ()


def test_mesh_pickles_and_prepared_arrays_are_read_only(tmp_path):
    path = tmp_path / "sheet.off"
    V, F = grid(5)
    path.write_text(
        "OFF\n%d %d 0\n" % (len(V), len(F))
        + "".join("%r %r %r\n" % tuple(float(x) for x in v) for v in V)
        + "".join("3 %d %d %d\n" % tuple(f) for f in F)
    )
    mesh = alof.read(path)
    back = pickle.loads(pickle.dumps(mesh))
    np.testing.assert_array_equal(back.V, V)
    np.testing.assert_array_equal(back.F, F)
    assert back.report == mesh.report
    p = alof.prepare(V, F, [0, 5, 35])
    live = p.solve(p.targets, refine=False)
    with pytest.raises(ValueError, match="read-only"):
        live.uv_faces[0, 0] = 1
    live.uv[0, 0] = 5.0  # its own
    assert p.solve(p.targets, refine=False).uv[0, 0] != 5.0
