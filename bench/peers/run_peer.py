#!/usr/bin/env python3
"""Runs ONE peer UV parameterization method on a mesh, for `alof-bench bench-peers`.

Usage:
    run_peer.py METHOD IN.obj OUT.obj
    run_peer.py versions

IN.obj is a triangle mesh (`v x y z`, `f a b c`; `alof-bench bench-peers` writes the cleaned mesh so
that every method sees the same triangles). OUT.obj gets the input's vertices (`v`, same order),
texture coordinates (`vt`, written with full precision) and the input's faces in the input's
order as `f v/vt` (one `vt` per face corner where the method stores UVs per corner). The score
is computed by `alof metrics` code, not here.

Prints exactly one JSON line on stdout: {"method", "seconds", "error"} (xatlas adds "atlas":
{"width", "height", "utilization", "charts", "atlases", "texels_per_unit"}, xatlas's own
figures; its UVs are divided by width and height); `seconds` is the
in-process time of the method alone (no file I/O, no interpreter start-up, no module import),
`error` is null or a message. The exit code is 0 when the JSON line says what happened (also
for an error of the method), non-zero only if this script itself broke. The caller enforces
the time cap (it kills the process).

Methods (each module is imported only when needed):
  igl-lscm           libigl LSCM, two pinned boundary vertices of the longest boundary loop,
                     far apart in 3D (double sweep: the vertex farthest from the loop's first
                     vertex, and the one farthest from it), pinned at their 3D distance.
                     Pinned LSCM depends on the pins (on face_holes.off the exactly farthest
                     pair gives L2 1.0195, the double sweep 1.0205, the pins of libigl's
                     tutorial, loop[0] and loop[n/2], 1.0224).
  igl-harmonic       libigl harmonic map (igl.harmonic, k = 1: cotangent Laplacian) with the
                     longest boundary loop on the unit circle by arc length
                     (igl.map_vertices_to_circle); other loops (holes) are free.
  igl-slim           libigl SLIM, symmetric Dirichlet energy, 30 iterations, no constraints,
                     from a harmonic start as in libigl's tutorial 710: the igl-harmonic map,
                     or the uniform-weight (Tutte) harmonic map when that one has flipped
                     triangles; the time includes the start.
  xatlas             xatlas with default options (charts + packing): the calls of
                     xatlas.parametrize, through xatlas.Atlas to read its figures.
  blender-angle      bpy.ops.uv.unwrap(method='ANGLE_BASED'), other options at their defaults
  blender-conformal  ... method='CONFORMAL'
  blender-minstretch ... method='MINIMUM_STRETCH' (Blender >= 4.3)

The libigl methods handle a mesh of several connected components one component at a time
(each needs a boundary) and lay the charts side by side.
"""

import json
import os
import sys
import time
import traceback

METHODS = (
    "igl-lscm",
    "igl-harmonic",
    "igl-slim",
    "xatlas",
    "blender-angle",
    "blender-conformal",
    "blender-minstretch",
)

BLENDER_METHODS = {
    "blender-angle": "ANGLE_BASED",
    "blender-conformal": "CONFORMAL",
    "blender-minstretch": "MINIMUM_STRETCH",
}


class PeerError(Exception):
    """A failure of the method on this input (reported in the JSON line)."""


def read_obj(path):
    """Vertices (n x 3 float64) and triangles (m x 3 int64) of a plain OBJ file."""
    import numpy as np

    verts, faces = [], []
    with open(path, "r", encoding="utf-8") as fh:
        for line in fh:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                verts.append([float(x) for x in parts[1:4]])
            elif parts[0] == "f":
                idx = [int(p.split("/")[0]) for p in parts[1:]]
                idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
                for k in range(1, len(idx) - 1):
                    faces.append([idx[0], idx[k], idx[k + 1]])
    return np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int64)


def write_obj(path, verts, uv, faces, face_uv, comment):
    """Writes OBJ with `v`, `vt` (repr: round-trips exactly) and `f v/vt`, atomically."""
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(f"# {comment}\n")
        fh.write("".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in verts.tolist()))
        fh.write("".join(f"vt {u!r} {v!r}\n" for u, v in uv.tolist()))
        fh.write(
            "".join(
                f"f {a + 1}/{ta + 1} {b + 1}/{tb + 1} {c + 1}/{tc + 1}\n"
                for (a, b, c), (ta, tb, tc) in zip(faces.tolist(), face_uv.tolist())
            )
        )
    os.replace(tmp, path)


# ---------------------------------------------------------------- libigl


def components(faces):
    """Lists of face indices, one per vertex-connected component (in order of first face)."""
    import numpy as np
    import igl

    if len(faces) == 0:
        return []
    labels = igl.vertex_components(faces)
    face_label = labels[faces[:, 0]]
    order = []
    seen = {}
    for lab in face_label.tolist():
        if lab not in seen:
            seen[lab] = len(order)
            order.append(lab)
    return [np.nonzero(face_label == lab)[0] for lab in order]


def submesh(verts, faces, face_ids):
    """Compacted sub-mesh: (local vertices, local faces, global ids of local vertices)."""
    import numpy as np

    sub = faces[face_ids]
    used = np.unique(sub)
    local = np.full(len(verts), -1, dtype=np.int64)
    local[used] = np.arange(len(used))
    return np.ascontiguousarray(verts[used]), np.ascontiguousarray(local[sub]), used


def longest_loop(faces):
    import igl

    loop = igl.boundary_loop(faces)
    if len(loop) < 3:
        raise PeerError("a component has no boundary (closed): nothing to cut along")
    return loop


def far_apart(verts, loop):
    """Two vertices of `loop` far apart in 3D, by a double sweep: the vertex farthest from
    loop[0], and the vertex farthest from that one."""
    import numpy as np

    p = verts[loop]
    i = int(np.argmax(((p - p[0]) ** 2).sum(axis=1)))
    j = int(np.argmax(((p - p[i]) ** 2).sum(axis=1)))
    return int(loop[i]), int(loop[j])


def igl_lscm(verts, faces):
    import numpy as np
    import igl

    loop = longest_loop(faces)
    a, b = far_apart(verts, loop)
    dist = float(np.linalg.norm(verts[a] - verts[b]))
    bnd = np.array([a, b], dtype=np.int64)
    bc = np.array([[0.0, 0.0], [dist, 0.0]], dtype=np.float64)
    result = igl.lscm(verts, faces, bnd, bc)
    uv = result[0] if isinstance(result, tuple) else result
    if uv is None or len(uv) != len(verts):
        raise PeerError("igl.lscm failed (no solution)")
    return np.asarray(uv, dtype=np.float64)


def circle_boundary(verts, faces):
    import numpy as np
    import igl

    loop = longest_loop(faces)
    bnd_uv = igl.map_vertices_to_circle(np.asfortranarray(verts), np.ascontiguousarray(loop, dtype=np.int32))
    return loop.astype(np.int64), np.asarray(bnd_uv, dtype=np.float64)


def igl_harmonic(verts, faces):
    """Cotangent-weight harmonic map, boundary on the circle (libigl tutorial 501)."""
    import numpy as np
    import igl

    loop, bnd_uv = circle_boundary(verts, faces)
    uv = igl.harmonic(verts, faces, loop, bnd_uv, 1)
    return np.asarray(uv, dtype=np.float64)


def uniform_harmonic(verts, faces, loop, bnd_uv):
    """Harmonic map with uniform (graph Laplacian) weights: Tutte's embedding, the C++
    overload igl::harmonic(F, b, bc, k) that the Python binding does not offer."""
    import numpy as np
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla
    import igl

    adj = igl.adjacency_matrix(faces).astype(np.float64).tocsr()
    lap = adj - sp.diags(np.asarray(adj.sum(axis=1)).ravel())
    n = len(verts)
    free = np.setdiff1d(np.arange(n), loop)
    uv = np.zeros((n, 2), dtype=np.float64)
    uv[loop] = bnd_uv
    l_ff = lap[free][:, free].tocsc()
    rhs = -(lap[free][:, loop] @ bnd_uv)
    solve = sla.factorized(l_ff)
    uv[free, 0] = solve(np.ascontiguousarray(rhs[:, 0]))
    uv[free, 1] = solve(np.ascontiguousarray(rhs[:, 1]))
    return uv


def flipped(uv, faces):
    a, b, c = uv[faces[:, 0]], uv[faces[:, 1]], uv[faces[:, 2]]
    area2 = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    return int((area2 < 0).sum())


def igl_slim(verts, faces):
    """SLIM from a harmonic start as in libigl tutorial 710: the cotangent harmonic map, or
    the uniform-weight one when the former has flipped triangles (SLIM needs a flip-free
    start)."""
    import numpy as np
    import igl

    loop, bnd_uv = circle_boundary(verts, faces)
    start = np.asarray(igl.harmonic(verts, faces, loop, bnd_uv, 1), dtype=np.float64)
    if flipped(start, faces) > 0:
        start = uniform_harmonic(verts, faces, loop, bnd_uv)
    data = igl.slim_precompute(
        np.asfortranarray(verts),
        np.asfortranarray(faces.astype(np.int32)),
        np.asfortranarray(start),
        igl.MappingEnergyType.SYMMETRIC_DIRICHLET,
        np.zeros(0, dtype=np.int32),
        np.asfortranarray(np.zeros((0, 2), dtype=np.float64)),
        0.0,
    )
    uv = igl.slim_solve(data, 30)
    return np.asarray(uv, dtype=np.float64)[:, :2]


IGL = {"igl-lscm": igl_lscm, "igl-harmonic": igl_harmonic, "igl-slim": igl_slim}


def run_igl(method, verts, faces):
    """Per component, charts laid side by side. Returns (uv per vertex, seconds)."""
    import numpy as np

    uv = np.zeros((len(verts), 2), dtype=np.float64)
    seconds = 0.0
    x = 0.0
    for face_ids in components(faces):
        v, f, ids = submesh(verts, faces, face_ids)
        t = time.perf_counter()
        chart = IGL[method](v, f)
        seconds += time.perf_counter() - t
        if not np.all(np.isfinite(chart)):
            raise PeerError(f"{method} produced non-finite UVs")
        lo, hi = chart.min(axis=0), chart.max(axis=0)
        chart = chart - lo + np.array([x, 0.0])
        x += (hi[0] - lo[0]) * 1.02 + 1e-12
        uv[ids] = chart
    return uv, seconds


# ---------------------------------------------------------------- xatlas


def run_xatlas(verts, faces):
    """xatlas with default options, through the binding's Atlas class: exactly what
    xatlas.parametrize does (Atlas(), add_mesh, generate() with default ChartOptions and
    PackOptions, atlas[0]), timed over the same calls, plus the atlas's own figures.

    The binding returns UVs divided by the atlas's width and height (each in [0, 1]); the
    returned `atlas` dict gives width and height (texels), xatlas's own utilization (texels
    covered by charts / (width * height)), chart count, atlas count and texels per unit."""
    import numpy as np
    import xatlas

    pos = np.ascontiguousarray(verts, dtype=np.float32)
    idx = np.ascontiguousarray(faces, dtype=np.uint32)
    t = time.perf_counter()
    atlas = xatlas.Atlas()
    atlas.add_mesh(pos, idx)
    atlas.generate()
    vmapping, indices, uvs = atlas[0]
    seconds = time.perf_counter() - t
    info = {
        "width": int(atlas.width),
        "height": int(atlas.height),
        "utilization": float(atlas.utilization),
        "charts": int(atlas.chart_count),
        "atlases": int(atlas.atlas_count),
        "texels_per_unit": float(atlas.texels_per_unit),
    }
    indices = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    if len(indices) != len(faces):
        raise PeerError(f"xatlas returned {len(indices)} faces for {len(faces)}")
    out_faces = np.asarray(vmapping, dtype=np.int64)[indices]
    return np.asarray(uvs, dtype=np.float64), out_faces, indices, seconds, info


# ---------------------------------------------------------------- Blender


def run_blender(method, verts, faces):
    import numpy as np
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    mesh = bpy.data.meshes.new("peer")
    mesh.from_pydata(verts.tolist(), [], faces.tolist())
    mesh.update()
    if len(mesh.polygons) != len(faces) or len(mesh.vertices) != len(verts):
        raise PeerError(
            f"Blender kept {len(mesh.vertices)} vertices / {len(mesh.polygons)} faces "
            f"of {len(verts)} / {len(faces)}"
        )
    obj = bpy.data.objects.new("peer", mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    mesh.uv_layers.new(name="UV")
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    t = time.perf_counter()
    result = bpy.ops.uv.unwrap(method=BLENDER_METHODS[method])
    seconds = time.perf_counter() - t
    bpy.ops.object.mode_set(mode="OBJECT")
    if "FINISHED" not in result:
        raise PeerError(f"bpy.ops.uv.unwrap returned {sorted(result)}")
    n_loops = len(mesh.loops)
    uv = np.empty(2 * n_loops, dtype=np.float32)
    mesh.uv_layers.active.data.foreach_get("uv", uv)
    loop_vertex = np.empty(n_loops, dtype=np.int64)
    mesh.loops.foreach_get("vertex_index", loop_vertex)
    loop_start = np.empty(len(mesh.polygons), dtype=np.int64)
    mesh.polygons.foreach_get("loop_start", loop_start)
    corners = loop_start[:, None] + np.arange(3)[None, :]
    out_faces = loop_vertex[corners]
    if not np.array_equal(out_faces, faces):
        raise PeerError("Blender changed the face corners")
    return uv.reshape(-1, 2).astype(np.float64), out_faces, corners, seconds


# ---------------------------------------------------------------- main


def versions():
    from importlib import metadata

    out = {}
    for dist in ("libigl", "xatlas", "bpy", "numpy"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    out["python"] = sys.version.split()[0]
    return out


def run(method, src, dst, extra):
    """Runs the method; returns its seconds and puts method-specific figures into `extra`."""
    verts, faces = read_obj(src)
    if len(faces) == 0:
        raise PeerError("the input has no face")
    comment = f"{method} UV map of {os.path.basename(src)} (bench/peers/run_peer.py)"
    if method in IGL:
        uv, seconds = run_igl(method, verts, faces)
        write_obj(dst, verts, uv, faces, faces, comment)
    elif method == "xatlas":
        uv, out_faces, face_uv, seconds, info = run_xatlas(verts, faces)
        write_obj(dst, verts, uv, out_faces, face_uv, comment)
        extra["atlas"] = info
    elif method in BLENDER_METHODS:
        uv, out_faces, face_uv, seconds = run_blender(method, verts, faces)
        write_obj(dst, verts, uv, out_faces, face_uv, comment)
    else:
        raise PeerError(f"unknown method {method!r}; known: {', '.join(METHODS)}")
    return seconds


def main(argv):
    if len(argv) == 2 and argv[1] == "versions":
        print(json.dumps(versions()))
        return 0
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    method, src, dst = argv[1:]
    seconds, error, extra = None, None, {}
    try:
        seconds = run(method, src, dst, extra)
    except ImportError as e:
        error = f"not installed: {e} (run bench/peers/install.sh)"
    except PeerError as e:
        error = str(e)
    except Exception as e:  # the method crashed: a finding, reported in the table
        traceback.print_exc(file=sys.stderr)
        error = f"crashed: {type(e).__name__}: {e}"
    sys.stdout.flush()
    print(json.dumps({"method": method, "seconds": seconds, "error": error, **extra}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
