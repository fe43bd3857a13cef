"""Native half of :mod:`arappp`; use the wrappers in ``arappp`` instead.

These functions expect arrays already normalised by the Python half:
C-contiguous float64 vertices, uint32/int64/uint64 index arrays.
"""

from typing import Any

import numpy as np
import numpy.typing as npt

__version__: str
LARGE_ISLAND_FACES: int
DEFAULT_CHART_L2_BOUND: float
DEFAULT_CHART_AREA_BOUND: float

class MeshError(ValueError):
    """The mesh or the options cannot be used as given.

    The message names the element at fault. ``kind`` is the core's error
    variant (e.g. ``"NonManifoldEdge"``) or ``"InvalidInput"``; ``face`` and
    ``vertex`` are the first face and vertex the variant names (from its own
    fields, not its text), or None.
    """

    kind: str | None
    face: int | None
    vertex: int | None
    # Set only when raised for a failed island (on_island_error="raise"):
    island: int
    """Index of the first failed island in ``result.islands``."""
    result: Any
    """The partial :class:`arappp.Unwrap`, the other islands unwrapped."""

def unwrap(
    vertices: npt.NDArray[np.float64],
    faces: npt.NDArray[np.uint32] | npt.NDArray[np.int64] | npt.NDArray[np.uint64],
    seams: npt.NDArray[np.uint32] | npt.NDArray[np.int64] | npt.NDArray[np.uint64],
    pin_ids: npt.NDArray[np.int64],
    pin_uv: npt.NDArray[np.float64],
    *,
    weights: str,
    fitting: str,
    global_system: str,
    initial_map: str,
    holes: str,
    max_iterations: int,
    tolerance: float,
    stretch_theta: float | None,
    fixed_vertex: int | None,
    max_restarts: int,
    auto_cut: bool,
    no_flip: bool,
    auto_seams: bool = ...,
    chart_l2: float = ...,
    chart_area: float | None = ...,
    face_groups: npt.NDArray[np.uint32] | None = ...,
    vertex_ids: npt.NDArray[np.uint32] | None = ...,
    face_ids: npt.NDArray[np.uint32] | None = ...,
    face_island: npt.NDArray[np.uint32] | None = ...,
) -> dict[str, Any]: ...
def distortion(
    vertices: npt.NDArray[np.float64],
    faces: npt.NDArray[np.uint32] | npt.NDArray[np.int64] | npt.NDArray[np.uint64],
    uv: npt.NDArray[np.float64],
) -> dict[str, float | int]: ...
def overlaps(
    vertex_count: int,
    faces: npt.NDArray[np.uint32] | npt.NDArray[np.int64] | npt.NDArray[np.uint64],
    uv: npt.NDArray[np.float64],
) -> tuple[npt.NDArray[np.uint32], int, list[tuple[int, int, list[list[int]]]], npt.NDArray[np.uint32]]: ...
def _panic_for_test(message: str) -> None: ...
def lscm(
    vertices: npt.NDArray[np.float64],
    faces: npt.NDArray[np.uint32] | npt.NDArray[np.int64] | npt.NDArray[np.uint64],
    pin_ids: npt.NDArray[np.int64],
    pin_uv: npt.NDArray[np.float64],
) -> dict[str, Any]: ...
def arap(
    vertices: npt.NDArray[np.float64],
    faces: npt.NDArray[np.uint32] | npt.NDArray[np.int64] | npt.NDArray[np.uint64],
    *,
    max_iterations: int,
    tolerance: float,
    fixed_vertex: int | None,
) -> dict[str, Any]: ...
def face_islands(
    face_start: npt.NDArray[np.uint32] | npt.NDArray[np.int32] | npt.NDArray[np.int64],
    corner_edge: npt.NDArray[np.uint32] | npt.NDArray[np.int32] | npt.NDArray[np.int64],
    edge_count: int,
    selected: npt.NDArray[np.bool_] | None,
    seam: npt.NDArray[np.bool_] | None,
) -> tuple[npt.NDArray[np.uint32], npt.NDArray[np.uint32], npt.NDArray[np.uint32], npt.NDArray[np.uint32]]:
    """(faces, island_start, duplicate faces, duplicate group starts), CSR-style."""
    ...
