#!/usr/bin/env python3
"""Loads a glTF that alof wrote with a third-party reader and compares its UV layer with the OBJ
of the same run (`alof flatten IN -o x.obj` and `-o x.glb`): triangle by triangle, corner by
corner, positions and UVs. Not part of CI: a check by hand of what another tool sees.

Usage:
  python scripts/gltf-uv-check.py --loader trimesh x.obj x.glb   # pip install trimesh numpy
  python scripts/gltf-uv-check.py --loader bpy x.obj x.glb       # pip install bpy (Blender)

Both loaders turn glTF's top-left texture origin back into the bottom-left one (v = 1 - t),
so their UVs are compared with the OBJ's `vt` as they are. Blender also turns glTF's +Y up
into its +Z up, (x, y, z) -> (x, -z, y); that rotation is undone before comparing positions.
Prints the largest differences and exits 1 when a triangle's positions differ by more than
1e-6 of the mesh size or its UVs by more than 1e-6.
"""

import argparse
import sys


def read_obj(path):
    v, vt, f = [], [], []
    with open(path) as file:
        for line in file:
            w = line.split()
            if not w:
                continue
            if w[0] == "v":
                v.append(tuple(float(x) for x in w[1:4]))
            elif w[0] == "vt":
                vt.append(tuple(float(x) for x in w[1:3]))
            elif w[0] == "f":
                f.append([tuple(int(i) - 1 for i in c.split("/")[:2]) for c in w[1:4]])
    return v, vt, f


def load_trimesh(path):
    """Corner positions and UVs per triangle, as trimesh loads them."""
    import trimesh

    mesh = trimesh.load(path, force="mesh", process=False)
    uv = mesh.visual.uv
    return [
        [(tuple(mesh.vertices[i]), tuple(uv[i])) for i in face] for face in mesh.faces
    ], f"trimesh {trimesh.__version__}"


def load_bpy(path):
    """Corner positions (world, back in glTF axes) and UVs per polygon, as Blender imports them."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=path)
    triangles = []
    for obj in bpy.context.scene.objects:
        if obj.type != "MESH":
            continue
        mesh = obj.data
        layer = mesh.uv_layers.active
        if layer is None:
            sys.exit(f"{path}: Blender imported mesh {obj.name} without a UV layer")
        world = obj.matrix_world
        for poly in mesh.polygons:
            corners = []
            for li in poly.loop_indices:
                p = world @ mesh.vertices[mesh.loops[li].vertex_index].co
                # Blender's +Z up back to glTF's +Y up: (x, y, z)_blender = (x, -z, y)_glTF.
                corners.append(((p.x, p.z, -p.y), tuple(layer.data[li].uv)))
            triangles.append(corners)
    return triangles, f"Blender {bpy.app.version_string}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--loader", choices=["trimesh", "bpy"], default="trimesh")
    parser.add_argument("obj")
    parser.add_argument("gltf")
    args = parser.parse_args()
    v, vt, f = read_obj(args.obj)
    triangles, who = (load_trimesh if args.loader == "trimesh" else load_bpy)(args.gltf)
    if len(triangles) != len(f):
        sys.exit(f"{who}: {len(triangles)} triangles, the OBJ has {len(f)}")
    used = {i for face in f for i, _ in face}
    size = max(
        max(v[i][k] for i in used) - min(v[i][k] for i in used) for k in range(3)
    )
    worst_p = worst_uv = 0.0
    for t, (face, tri) in enumerate(zip(f, triangles)):
        if len(tri) != 3:
            sys.exit(f"{who}: polygon {t} has {len(tri)} corners")
        # Same corners, possibly rotated (a reader may start a triangle at another corner).
        best = None
        for shift in range(3):
            dp = du = 0.0
            for c in range(3):
                (p, uv), (vi, ti) = tri[(c + shift) % 3], face[c]
                dp = max(dp, max(abs(p[k] - v[vi][k]) for k in range(3)))
                du = max(du, max(abs(uv[k] - vt[ti][k]) for k in range(2)))
            if best is None or dp < best[0]:
                best = (dp, du)
        worst_p = max(worst_p, best[0])
        worst_uv = max(worst_uv, best[1])
    n_vertices = len({p for tri in triangles for p, _ in tri})
    print(
        f"{who}: {len(triangles)} triangles, {n_vertices} distinct corner positions; "
        f"positions within {worst_p:.2e} (mesh size {size:.3g}), UVs within {worst_uv:.2e} "
        f"of the OBJ"
    )
    if worst_p > 1e-6 * size or worst_uv > 1e-6:
        sys.exit(1)


if __name__ == "__main__":
    main()
