"""Type stubs of the compiled module `alof._alof` (python/src/lib.rs). Users call the
wrappers in `alof/__init__.py`, which convert array-likes into exactly these dtypes."""

from typing import Any, Dict, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

F64_2D = npt.NDArray[np.float64]
I64_1D = npt.NDArray[np.int64]
I64_2D = npt.NDArray[np.int64]

def flatten(
    vertices: F64_2D,
    faces: I64_2D,
    *,
    refine: str,
    cut: str,
    raw: bool,
    cut_nonmanifold: bool,
    skip_closed: bool,
    uv_scale: str,
    allow_overlaps: bool,
    solver: str,
    pin_vertices: Optional[I64_1D] = None,
    pin_uv: Optional[F64_2D] = None,
    constraints: Optional[str] = None,
    mu: Optional[float] = None,
    name: str,
) -> Dict[str, Any]: ...
def atlas(
    vertices: F64_2D,
    faces: I64_2D,
    *,
    resolution: int,
    padding: int,
    texels_per_unit: Optional[float] = None,
    max_stretch: float,
    max_stretch_inf: float,
    packing_cuts: bool = True,
    name: str,
) -> Dict[str, Any]: ...
def metrics(
    vertices: F64_2D, faces: I64_2D, uv: F64_2D, uv_faces: I64_2D, *, name: str
) -> str: ...
def read(path: str, *, cut_nonmanifold: bool) -> Dict[str, Any]: ...
def write(
    path: str, vertices: F64_2D, uv: F64_2D, faces: I64_2D, uv_faces: I64_2D, *, name: str
) -> None: ...

class PreparedPins:
    def __init__(
        self,
        vertices: F64_2D,
        faces: I64_2D,
        pin_vertices: I64_1D,
        pin_uv: Optional[F64_2D] = None,
        *,
        mu: Optional[float],
        refine: str,
        cut: str,
        cut_nonmanifold: bool,
        name: str,
    ) -> None: ...
    @property
    def n_pins(self) -> int: ...
    def solve(self, targets: F64_2D) -> Dict[str, Any]: ...
    def update(self, targets: F64_2D) -> Tuple[F64_2D, float]: ...
    def arrays(self) -> Dict[str, Any]: ...
