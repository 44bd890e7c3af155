"""A reader of the OBJ files alof writes (`v`, `vt`, `f a/ta b/tb c/tc`), for comparing
them with the Python package's arrays. Not a general OBJ reader: it reads what
`alof_io::obj_with_uv_to_writer` writes (shortest round-trip numbers, 1-based indices)."""

import numpy as np


def read_obj_with_uv(path):
    """(V (n, 3), uv (k, 2), faces (m, 3), uv_faces (m, 3)), indices 0-based."""
    v, vt, f, ft = [], [], [], []
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if line.startswith("v "):
                v.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("vt "):
                vt.append([float(x) for x in line.split()[1:3]])
            elif line.startswith("f "):
                corners = [c.split("/") for c in line.split()[1:]]
                f.append([int(c[0]) - 1 for c in corners])
                ft.append([int(c[1]) - 1 for c in corners])
    as_i = lambda a: np.asarray(a, dtype=np.int64).reshape(-1, 3)
    return (
        np.asarray(v, dtype=np.float64).reshape(-1, 3),
        np.asarray(vt, dtype=np.float64).reshape(-1, 2),
        as_i(f),
        as_i(ft),
    )
