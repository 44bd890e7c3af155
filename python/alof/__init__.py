"""alof: flatten triangle meshes into the plane (UV parameterization), NumPy in, NumPy out.

The method is Chen, Liu, Zhang and Wang's *Surface Parameterization via Aligning Optimal
Local Flattening* (ALOF, 2007) with alof's fold-free refinement, seams and atlas packing:
the same library and the same defaults as the ``alof`` command-line tool, so that
``alof.flatten(V, F)`` gives bit for bit the UVs of ``alof flatten mesh.obj``.

Arrays go in as any array-like of the right shape (float32/64 positions, int32/64 indices,
C or Fortran order): they are converted once by NumPy (no per-element Python loop) and the
GIL is released while the library works, so several threads can flatten at once.

>>> import numpy as np, alof
>>> V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
>>> F = np.array([[0, 1, 2], [0, 2, 3]])
>>> m = alof.flatten(V, F)
>>> m.uv.shape, m.distortion["flipped"]
((4, 2), 0)
"""

from __future__ import annotations

import json as _json
import numbers as _numbers
import os as _os
import warnings as _warnings
from dataclasses import dataclass, field
from typing import Any, Dict, Iterator, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _alof

__version__: str = _alof.__version__

__all__ = [
    "AlofWarning",
    "Map",
    "Mesh",
    "Prepared",
    "atlas",
    "flatten",
    "metrics",
    "prepare",
    "read",
    "write",
]

ArrayLike = Any
Pins = Union[Mapping[int, Sequence[float]], Tuple[ArrayLike, ArrayLike], ArrayLike]


class AlofWarning(UserWarning):
    """What the CLI prints as a warning: what cleaning dropped or changed, a refinement that
    failed, overlaps, constraints that are nearly collinear or mirrored. The same text is in
    ``Map.warnings``."""


@dataclass(frozen=True, eq=False)
class Map:
    """A UV map, as ``alof flatten`` / ``alof atlas`` write it as OBJ.

    Attributes:
        uv: (k, 2) float64, one UV per output vertex (the OBJ's ``vt``). A vertex on a seam
            has one row per side.
        uv_faces: (m, 3) int64, each kept triangle's corners as rows of ``uv``.
        faces: (m, 3) int64, the same triangles as rows of the input ``V`` (the OBJ's ``v``
            of ``f v/vt``); oriented consistently, which may differ from the input's
            orientation where cleaning re-oriented a face.
        vertex: (k,) int64, the input vertex of each ``uv`` row (xatlas's ``vmapping``).
        face: (m,) int64, the row of F of each triangle (dropped zero-area and duplicate
            faces have none); with F from :func:`read`, ``mesh.face[m.face]`` is the file's
            face (polygon).
        distortion: Sander et al.'s L² and L∞ stretch, flipped and zero-area triangles,
            angle and area distortion of the whole map (``report["distortion"]``).
        report: the run's report, the same fields as the CLI's ``--json`` (timings of reading
            and writing files are 0: there are none). ``input_faces`` counts the rows of F.
        warnings: what the CLI would print as warnings (also issued as :class:`AlofWarning`).

    To score the map with :func:`metrics`, pass ``m.faces`` (the kept triangles), not F.
    """

    uv: np.ndarray
    uv_faces: np.ndarray
    faces: np.ndarray
    vertex: np.ndarray
    face: np.ndarray
    report: Dict[str, Any] = field(repr=False)
    warnings: Tuple[str, ...] = ()

    @property
    def distortion(self) -> Dict[str, Any]:
        return self.report.get("distortion", {})

    @property
    def charts(self) -> int:
        """Number of charts (connected UV pieces) of the map."""
        return len(self.report.get("charts", []))


class Mesh(tuple):
    """What :func:`read` returns: unpacks as ``V, F = alof.read(path)``.

    Attributes:
        V: (n, 3) float64 positions as the file lists them.
        F: (m, 3) int64 triangles (polygons fan-triangulated from their first vertex, as
            cleaning triangulates them).
        face: (m,) int64, the file's face of each triangle.
        report: counts of the file (vertices, faces, triangles, read time in ms) and
            ``report["cleaning"]``: what cleaning will change (the library's CleanReport), or
            ``{"error": message}`` where cleaning stops (a non-manifold edge, say).
    """

    V: np.ndarray
    F: np.ndarray
    face: np.ndarray
    report: Dict[str, Any]

    def __new__(cls, V: np.ndarray, F: np.ndarray, face: np.ndarray, report: Dict[str, Any]):
        self = super().__new__(cls, (V, F))
        self.V, self.F, self.face, self.report = V, F, face, report
        return self

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter((self.V, self.F))

    def __reduce__(self):
        return (Mesh, (self.V, self.F, self.face, self.report))


def _positions(V: ArrayLike, name: str = "V") -> np.ndarray:
    a = np.asarray(V)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"{name} must hold numbers, got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float64)


def _indices(F: ArrayLike, columns: int, name: str) -> np.ndarray:
    a = np.asarray(F)
    if a.size == 0:
        a = a.reshape(0, columns).astype(np.int64)
    if a.dtype.kind not in "iu":
        raise ValueError(f"{name} must hold integer indices, got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] != columns:
        raise ValueError(f"{name} must have shape (m, {columns}), got {a.shape}")
    if a.dtype.kind == "u" and a.size and a.max() > np.iinfo(np.int64).max:
        raise ValueError(f"{name} holds an index beyond int64")
    return np.ascontiguousarray(a, dtype=np.int64)


def _uv(uv: ArrayLike, name: str) -> np.ndarray:
    a = np.asarray(uv)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"{name} must hold numbers, got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{name} must have shape (k, 2), got {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float64)


def _vertex_list(vertices: ArrayLike, name: str) -> np.ndarray:
    """A 1-D list of vertex indices (integers only: 3.5 is refused, not truncated)."""
    a = np.asarray(vertices)
    if a.ndim != 1:
        raise ValueError(f"{name} must be a 1-D list of vertex indices, got shape {a.shape}")
    return np.ascontiguousarray(_indices(a.reshape(-1, 1), 1, name)[:, 0])


def _pins(pins: Pins) -> Tuple[np.ndarray, np.ndarray]:
    """Pins as (vertex indices (k,), targets (k, 2)) from a dict, a pair or a (k, 3) array."""
    if isinstance(pins, Mapping):
        vertices = list(pins.keys())
        targets = np.asarray([pins[v] for v in vertices], dtype=np.float64).reshape(-1, 2)
        return _vertex_list(vertices, "pins (the keys)"), _uv(targets, "pin targets")
    if isinstance(pins, tuple) and len(pins) == 2:
        return _vertex_list(pins[0], "pin vertices"), _uv(pins[1], "pin targets")
    a = np.asarray(pins, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(
            "pins: give {vertex: (u, v)}, (vertices, targets) or a (k, 3) array of "
            f"vertex, u, v rows; got shape {a.shape}"
        )
    col = a[:, 0]
    if not np.all((col == np.round(col)) & (np.abs(col) < 2.0**53)):
        raise ValueError("pins: the first column (vertex) must hold integer vertex indices")
    return np.ascontiguousarray(col.astype(np.int64)), np.ascontiguousarray(a[:, 1:])


def _integer(x: Any, name: str) -> int:
    if isinstance(x, bool) or not isinstance(x, _numbers.Integral):
        raise ValueError(f"{name}={x!r}: give an integer")
    return int(x)


def _json_default(o: Any) -> Any:
    """NumPy scalars and arrays inside a constraints dict, as JSON numbers and lists."""
    if hasattr(o, "tolist"):
        return o.tolist()
    raise TypeError(f"constraints: {type(o).__name__} is not JSON serializable")


def _map(d: Dict[str, Any]) -> Map:
    warnings = tuple(d["warnings"])
    for w in warnings:
        _warnings.warn(w, AlofWarning, stacklevel=3)
    return Map(
        uv=d["uv"],
        uv_faces=d["uv_faces"],
        faces=d["faces"],
        vertex=d["vertex"],
        face=d["face"],
        report=_json.loads(d["report"]),
        warnings=warnings,
    )


def flatten(
    V: ArrayLike,
    F: ArrayLike,
    *,
    refine: Union[str, bool] = "auto",
    cut: str = "auto",
    pins: Optional[Pins] = None,
    constraints: Optional[Union[Mapping[str, Any], str, "_os.PathLike[str]"]] = None,
    mu: Optional[float] = None,
    raw: bool = False,
    cut_nonmanifold: bool = False,
    skip_closed: bool = False,
    uv_scale: str = "unit",
    allow_overlaps: bool = False,
    solver: str = "auto",
    name: str = "<arrays>",
) -> Map:
    """Flattens the triangle mesh (V, F) as ``alof flatten`` does (same defaults, same UVs).

    Args:
        V: (n, 3) vertex positions.
        F: (m, 3) triangles, 0-based indices into V.
        refine: "auto" (refine where it is valid and lowers the energy), "always", "off"
            (the paper's map, aspect-corrected); True means "auto", False "off".
        cut: "auto" (cut handles and closed components open, seams where a chart's
            fold-free map fails) or "off".
        pins: point constraints, as ``{vertex: (u, v)}``, ``(vertices, targets)`` or a (k, 3)
            array of ``vertex, u, v`` rows; the UVs are then in the pins' units (not refit
            into [0, 1]²) and ``report["constraints"]`` gives every residual.
        constraints: a constraints document (docs/constraints.md: points, lines, segments,
            weights, "mu") as a dict, JSON text or a path to a JSON file. Pins come after its
            points.
        mu: μ² of the constraints as a multiple of mean diag(B) (default 1e4, or the
            document's "mu").
        raw: the paper's exact output: no aspect correction, no refinement.
        cut_nonmanifold: cut edges of 3+ faces apart instead of failing.
        skip_closed: drop closed components (with ``cut="off"`` or ``raw``).
        uv_scale: "unit" (uniformly into [0, 1]²) or "surface" (UV area = surface area).
        allow_overlaps: let the refinement move a boundary across itself.
        solver: eigen solver of the alignment: "auto", "direct", "multilevel".
        name: how messages and the report name the mesh.

    Raises:
        ValueError: bad input (shapes, NaN, indices out of range, a non-manifold edge, bad
            constraints), with the library's message.
        RuntimeError: an internal or numerical failure.
    """
    if isinstance(refine, bool):
        refine = "auto" if refine else "off"
    document = None
    if constraints is not None:
        if isinstance(constraints, Mapping):
            document = _json.dumps(constraints, default=_json_default)
        elif isinstance(constraints, _os.PathLike) or (
            isinstance(constraints, str) and not constraints.lstrip().startswith("{")
        ):
            with open(constraints, encoding="utf-8") as f:
                document = f.read()
        else:
            document = str(constraints)
    pin_vertices = pin_uv = None
    if pins is not None:
        pin_vertices, pin_uv = _pins(pins)
        if len(pin_vertices) != len(pin_uv):
            raise ValueError(
                f"pins: {len(pin_vertices)} vertices but {len(pin_uv)} targets"
            )
    return _map(
        _alof.flatten(
            _positions(V),
            _indices(F, 3, "F"),
            refine=refine,
            cut=cut,
            raw=raw,
            cut_nonmanifold=cut_nonmanifold,
            skip_closed=skip_closed,
            uv_scale=uv_scale,
            allow_overlaps=allow_overlaps,
            solver=solver,
            pin_vertices=pin_vertices,
            pin_uv=pin_uv,
            constraints=document,
            mu=mu,
            name=name,
        )
    )


def atlas(
    V: ArrayLike,
    F: ArrayLike,
    *,
    resolution: int = 1024,
    padding: int = 2,
    texels_per_unit: Optional[float] = None,
    max_stretch: float = 1.03,
    max_stretch_inf: float = 2.5,
    packing_cuts: bool = True,
    seam_weight: Optional[float] = None,
    name: str = "<arrays>",
) -> Map:
    """A packed texture atlas of any mesh (closed, with handles, non-manifold, several
    parts), as ``alof atlas`` makes it: charts split where the stretch would exceed
    ``max_stretch``, packed at one texel density with ``padding`` texels between charts at
    ``resolution``² into [0, 1]². ``packing_cuts=False`` keeps every chart whole (no cuts of
    charts that fill their bounding box poorly: fewer charts and seams, a lower utilization);
    ``seam_weight`` (≥ 0; ``None``: ``alof atlas``'s default) prices a cut's seam against the
    room it saves, larger values making fewer cuts. ``report["atlas"]`` gives the charts, seams and packing.
    """
    return _map(
        _alof.atlas(
            _positions(V),
            _indices(F, 3, "F"),
            resolution=_integer(resolution, "resolution"),
            padding=_integer(padding, "padding"),
            texels_per_unit=None if texels_per_unit is None else float(texels_per_unit),
            max_stretch=float(max_stretch),
            max_stretch_inf=float(max_stretch_inf),
            packing_cuts=bool(packing_cuts),
            seam_weight=None if seam_weight is None else float(seam_weight),
            name=name,
        )
    )


def metrics(
    V: ArrayLike,
    F: ArrayLike,
    uv: ArrayLike,
    uv_faces: ArrayLike,
    *,
    name: str = "<arrays>",
) -> Dict[str, Any]:
    """The figures of ``alof metrics`` for any UV map: ``uv`` (k, 2) and ``uv_faces`` (m, 3),
    the UV corners of each triangle of F. Distortion (Sander L²/L∞ stretch, flipped and
    zero-area triangles, angle and area distortion), charts, mirrored charts and the overlap
    check, as a dict with the fields of ``alof metrics --json``. For a map of this package,
    ``metrics(V, m.faces, m.uv, m.uv_faces)``. As ``alof metrics`` does, a NaN or infinite
    position or UV is scored, not refused (its triangles give NaN figures: ``None`` here).
    """
    return _json.loads(
        _alof.metrics(
            _positions(V),
            _indices(F, 3, "F"),
            _uv(uv, "uv"),
            _indices(uv_faces, 3, "uv_faces"),
            name=name,
        )
    )


def read(path: Union[str, "_os.PathLike[str]"], *, cut_nonmanifold: bool = False) -> Mesh:
    """Reads a mesh file (OBJ, OFF, PLY, STL, each optionally .gz; glTF .glb/.gltf) with
    alof's readers.

    Returns a :class:`Mesh`, which unpacks as ``V, F``; its ``report`` says what cleaning
    (with ``cut_nonmanifold`` as given) will change.

    Raises:
        FileNotFoundError, PermissionError, OSError: the file cannot be opened.
        ValueError: the file does not parse (the message names the file and the line or
            byte), or its name tells no format alof reads.
    """
    d = _alof.read(_os.fspath(path), cut_nonmanifold=cut_nonmanifold)
    return Mesh(d["V"], d["F"], d["face"], _json.loads(d["report"]))


def write(path: Union[str, "_os.PathLike[str]"], V: ArrayLike, m: Map, *, name: str = "<arrays>") -> None:
    """Writes the map ``m`` over the positions ``V`` as the CLI writes it, in the format of the
    extension: ``.obj`` (``v`` in V's order, ``vt``, ``f v/vt``), ``.glb`` or ``.gltf``
    (glTF 2.0: vertices split at seams, TEXCOORD_0 = (u, 1 − v), normals; docs/output.md).
    Written atomically: a failed write leaves no partial file.

    Raises:
        ValueError: an unknown extension, or arrays that do not fit together.
        FileNotFoundError, IsADirectoryError, PermissionError, OSError: the file cannot be
            written (a missing folder is not created).
    """
    _alof.write(
        _os.fspath(path),
        _positions(V),
        _uv(m.uv, "uv"),
        _indices(m.faces, 3, "faces"),
        _indices(m.uv_faces, 3, "uv_faces"),
        name=name,
    )


class Prepared:
    """Pins prepared once for real-time solves (§4 of the paper): see :func:`prepare`."""

    def __init__(self, inner: Any):
        self._inner = inner
        arrays = inner.arrays()
        # Shared by every live map of these pins: read-only, so that no edit reaches the next.
        for key in ("uv_faces", "faces", "vertex", "face", "targets"):
            arrays[key].flags.writeable = False
        self._uv_faces = arrays["uv_faces"]
        self._faces = arrays["faces"]
        self._vertex = arrays["vertex"]
        self._face = arrays["face"]
        self.targets: np.ndarray = arrays["targets"]
        """(k, 2), read-only: the targets the pins were prepared with."""

    @property
    def n_pins(self) -> int:
        """The number of pins (rows of ``targets``)."""
        return self._inner.n_pins

    def solve(self, targets: ArrayLike, *, refine: bool = True) -> Map:
        """The map with the pins at ``targets`` ((k, 2), in pin order).

        ``refine=True``: the full constrained solve (refined, fold-free), the map of
        ``alof.flatten(V, F, pins=...)`` with the same pins and ``mu``. ``refine=False``:
        the paper's real-time update from the precomputed basis (no factorization:
        milliseconds at 50k vertices, for sliders and drags; not refined, so it may fold);
        its ``report`` is ``{"solve_ms": ...}`` and its index arrays are shared, read-only,
        by every live map of these pins. Both have the same rows of ``uv``.
        """
        t = _uv(targets, "targets")
        if refine:
            return _map(self._inner.solve(t))
        uv, ms = self._inner.update(t)
        return Map(
            uv=uv,
            uv_faces=self._uv_faces,
            faces=self._faces,
            vertex=self._vertex,
            face=self._face,
            report={"solve_ms": ms},
        )


def prepare(
    V: ArrayLike,
    F: ArrayLike,
    pin_vertices: ArrayLike,
    *,
    targets: Optional[ArrayLike] = None,
    mu: Optional[float] = None,
    refine: str = "auto",
    cut: str = "auto",
    cut_nonmanifold: bool = False,
    name: str = "<arrays>",
) -> Prepared:
    """Flattens (V, F) and prepares pins on ``pin_vertices`` (k input vertex indices) for
    many solves: ``p = alof.prepare(V, F, [3, 70, 512]); p.solve(targets)``.

    Preparing costs the free flattening plus one factorization and k basis solves; the
    structure (which vertices, μ) is fixed, only the targets change per solve. ``targets``
    ((k, 2)) are the starting targets that preparing checks (pins not nearly collinear);
    by default each pin's place in the free map ([0, 1]² units), kept in ``p.targets``.
    """
    vertices = _vertex_list(pin_vertices, "pin_vertices")
    inner = _alof.PreparedPins(
        _positions(V),
        _indices(F, 3, "F"),
        vertices,
        None if targets is None else _uv(targets, "targets"),
        mu=mu,
        refine=refine,
        cut=cut,
        cut_nonmanifold=cut_nonmanifold,
        name=name,
    )
    return Prepared(inner)
