"""The `arappp` Python API: result shapes and types, options, islands, seams,
baselines, the not-yet-implemented switch, and typing files."""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
import pytest

import arappp
from meshes import grid, grid_with_hole, height_field, l_shaped_disk

METRIC_KEYS = {"angle", "area", "l2_stretch", "flipped", "degenerate"}
TIMING_KEYS = {"setup", "factorization", "local", "solve", "start_map", "theta_search", "guarded", "polish",
               "stretch_polish", "total"}


def corners_agree_per_vertex(f: np.ndarray, uv: np.ndarray) -> bool:
    """On an uncut single island every corner of a vertex has the same UV."""
    first = np.full((f.max() + 1, 2), np.nan)
    flat_f, flat_uv = f.ravel(), uv.reshape(-1, 2)
    first[flat_f[::-1]] = flat_uv[::-1]  # the first corner of each vertex wins
    return bool(np.allclose(flat_uv, first[flat_f], atol=1e-12))


def test_result_types(bump):
    v, f = bump
    r = arappp.unwrap(v, f)
    assert isinstance(r, arappp.Unwrap)
    assert r.uv.shape == (len(f), 3, 2) and r.uv.dtype == np.float64 and r.uv.flags.c_contiguous
    assert set(r.metrics) == METRIC_KEYS
    assert isinstance(r.metrics["flipped"], int) and isinstance(r.metrics["angle"], float)
    assert set(r.timings) == TIMING_KEYS
    # The phases are parts of the whole call: each is measured inside it, and the call did work.
    t = r.timings
    assert t["total"] > 0 and t["setup"] + t["local"] + t["solve"] <= t["total"] and t["start_map"] <= t["setup"]
    assert r.history and all(set(h) == METRIC_KEYS | {"iteration", "energy"} for h in r.history)
    (island,) = r.islands
    assert island.ok and island.error is None and island.error_kind is None
    assert island.face_count == len(f) and np.array_equal(island.faces, np.arange(len(f)))
    assert island.metrics == r.metrics
    assert island.genus == 0 and island.boundaries == 1
    assert island.auto_seams.shape == (0, 2)
    assert "islands=1" in repr(r)


def test_uv_is_per_corner_in_input_order(bump):
    v, f = bump
    r = arappp.unwrap(v, f)
    assert corners_agree_per_vertex(f, r.uv)
    # Shuffling the faces shuffles the output the same way: each row of uv
    # belongs to the face in that row (checked through the face's own shape:
    # a UV triangle is close to isometric to its own 3D triangle).
    perm = np.random.default_rng(0).permutation(len(f))
    shuffled = arappp.unwrap(v, f[perm])
    e3 = np.linalg.norm(v[f[perm]][:, 1] - v[f[perm]][:, 0], axis=1)
    e2 = np.linalg.norm(shuffled.uv[:, 1] - shuffled.uv[:, 0], axis=1)
    assert np.median(np.abs(e2 / e3 - 1)) < 0.1
    assert shuffled.metrics["area"] == pytest.approx(r.metrics["area"], rel=0.05)


def test_flat_disk_comes_back_isometric(flat_grid):
    v, f = flat_grid
    # Local/global iteration converges linearly: run it to the end.
    r = arappp.unwrap(v, f, max_iterations=300, tolerance=0.0)
    assert r.metrics["angle"] < 1e-9 and r.metrics["area"] < 1e-9
    assert r.metrics["l2_stretch"] == pytest.approx(1.0, abs=1e-9)
    assert r.metrics["flipped"] == 0


@pytest.mark.parametrize("weights", ["uniform", "shape_preserving", "mean_value", "cotan", "intrinsic"])
@pytest.mark.parametrize("fitting", ["isometric", "conformal", "authalic"])
def test_every_weight_and_fitting(bump, weights, fitting):
    v, f = bump
    r = arappp.unwrap(v, f, weights=weights, fitting=fitting)
    assert np.isfinite(r.uv).all()
    assert r.metrics["degenerate"] == 0
    first = r.history[0]
    # Every variant improves on its initial map in the distortion it targets.
    target = {"isometric": "area", "conformal": "angle", "authalic": "area"}[fitting]
    assert r.metrics[target] < first[target]


def test_options_change_the_result(bump):
    v, f = bump
    # no_flip=False: the flip-free path picks its own stretch θ (see unwrap's docstring).
    base = arappp.unwrap(v, f, no_flip=False)
    for kwargs in (
        {"global_system": "symmetric"},
        {"stretch_theta": 0.5},
        {"max_iterations": 1},
        {"fixed_vertex": 0},
        {"weights": "cotan"},
    ):
        other = arappp.unwrap(v, f, no_flip=False, **kwargs)
        assert np.isfinite(other.uv).all()
        assert not np.allclose(other.uv, base.uv), kwargs


def test_max_iterations_bounds_the_history(bump):
    v, f = bump
    for n in (0, 1, 3):
        r = arappp.unwrap(v, f, max_iterations=n, tolerance=0.0)
        # The start and n ARAP++ iterations; the flip-free path's polish, when its map is kept, adds one record.
        assert [h["iteration"] for h in r.history][:n + 1] == list(range(n + 1))
        assert len(r.history) in (n + 1, n + 2), r.history
        plain = arappp.unwrap(v, f, max_iterations=n, tolerance=0.0, no_flip=False)
        assert len(plain.history) == n + 1


def test_seams_split_islands():
    v, f = height_field(10, 8)
    # The grid line x = 5 from the bottom edge to the top edge.
    column = np.arange(9) * 11 + 5
    seams = np.column_stack([column[:-1], column[1:]])
    r = arappp.unwrap(v, f, seams=seams)
    assert len(r.islands) == 2 and r.ok
    left = v[f][:, :, 0].mean(axis=1) < 0.5
    for island in r.islands:
        side = left[island.faces]
        assert side.all() or not side.any()  # each island is one side of the seam
    assert sum(i.face_count for i in r.islands) == len(f)
    # Both copies of a seam vertex get their own UV.
    corners = np.argwhere(f == column[4])
    uvs = {tuple(np.round(r.uv[a, b], 12)) for a, b in corners}
    assert len(uvs) == 2


def test_two_components_are_two_islands():
    v, f = grid(4, 4)
    r = arappp.unwrap(np.vstack([v, v + [2, 0, 0]]), np.vstack([f, f + len(v)]))
    assert [i.face_count for i in r.islands] == [len(f), len(f)]
    assert np.array_equal(r.islands[1].faces, np.arange(len(f), 2 * len(f)))
    assert all(i.ok and i.metrics["flipped"] == 0 for i in r.islands)
    # Each island is in its own frame: the second is not stacked onto the first.
    assert np.isfinite(r.uv).all() and np.ptp(r.uv[len(f) :], axis=(0, 1)).min() > 0.5


@pytest.mark.parametrize("holes", ["virtual_nodes", "lscm_init"])
def test_holes(holes):
    v, f = grid_with_hole()
    r = arappp.unwrap(v, f, holes=holes)
    assert r.ok and r.islands[0].boundaries == 2
    assert np.isfinite(r.uv).all() and r.metrics["flipped"] == 0


def test_the_two_hole_methods_differ():
    v, f = grid_with_hole()
    a = arappp.unwrap(v, f, holes="virtual_nodes")
    b = arappp.unwrap(v, f, holes="lscm_init")
    assert not np.allclose(a.uv, b.uv)  # the option reaches the core


def test_auto_cut_unwraps_a_closed_mesh(closed_sphere):
    v, f = closed_sphere
    r = arappp.unwrap(v, f, auto_cut=True)
    (island,) = r.islands
    assert island.ok and len(island.auto_seams) > 0 and island.auto_seam_length > 0
    assert np.isfinite(r.uv).all()


def test_no_flip_is_the_default_and_removes_folds():
    assert inspect.signature(arappp.unwrap).parameters["no_flip"].default is True
    v, f = height_field(30, 30, amplitude=3.0, jitter=0.5)  # steep and irregular
    plain = arappp.unwrap(v, f, no_flip=False)
    assert plain.metrics["flipped"] > 0  # hard enough to fold plain ARAP++
    r = arappp.unwrap(v, f)
    assert r.metrics["flipped"] == 0 and r.metrics["degenerate"] == 0
    d1, d2 = r.uv[:, 1] - r.uv[:, 0], r.uv[:, 2] - r.uv[:, 0]
    assert (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0] > 0).all()  # checked here, not only by the core


def test_pins_are_kept(bump):
    v, f = bump
    pins = {0: (0.0, 0.0), 24: (2.0, 0.5), np.int64(300): (1.0, 1.5)}
    r = arappp.unwrap(v, f, pins=pins)
    assert r.ok and r.islands[0].pins == 3
    for vertex, uv in pins.items():
        at = r.uv[f == vertex]
        assert len(at) > 0
        np.testing.assert_allclose(at, np.broadcast_to(uv, at.shape), rtol=0, atol=1e-12)
    free = arappp.unwrap(v, f)
    assert not np.allclose(free.uv[f == 300], (1.0, 1.5))  # the pin did something


def test_lscm_is_exact_on_a_plane(flat_grid):
    v, f = flat_grid
    r = arappp.lscm(v, f)
    assert r.metrics["angle"] < 1e-9 and r.metrics["flipped"] == 0
    assert corners_agree_per_vertex(f, r.uv)
    assert r.history[0]["energy"] < 1e-18


def test_lscm_pins_are_kept(bump):
    v, f = bump
    r = arappp.lscm(v, f, pins={0: (0.0, 0.0), 24: (2.0, 0.5)})
    at = {int(vid): r.uv[a, b] for (a, b), vid in np.ndenumerate(f) if vid in (0, 24)}
    np.testing.assert_allclose(at[0], [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(at[24], [2.0, 0.5], atol=1e-12)


def test_arap_is_exact_on_a_plane(flat_grid):
    v, f = flat_grid
    r = arappp.arap(v, f, max_iterations=300, tolerance=0.0)
    assert r.metrics["area"] < 1e-9 and r.metrics["l2_stretch"] == pytest.approx(1.0, abs=1e-9)


def test_arap_with_defaults_reproduces_a_non_convex_plane():
    # A plane must come back as a plane with the defaults, not only after hundreds of iterations:
    # an L shape is far from Floater's circle, so the start decides (libigl and CGAL start ARAP
    # from a harmonic or LSCM map).
    v, f = l_shaped_disk(22)
    assert 350 < len(v) < 450
    r = arappp.arap(v, f)
    assert r.metrics["angle"] < 1e-6 and r.metrics["area"] < 1e-6, r.metrics
    assert r.metrics["flipped"] == 0
    # Rigid, not only similar: every edge keeps its 3D length.
    uv = r.uv
    for c in range(3):
        d3 = np.linalg.norm(v[f[:, (c + 1) % 3]] - v[f[:, c]], axis=1)
        d2 = np.linalg.norm(uv[:, (c + 1) % 3] - uv[:, c], axis=1)
        np.testing.assert_allclose(d2, d3, rtol=1e-6)


def test_baselines_return_the_same_type(bump):
    v, f = bump
    for fn in (arappp.lscm, arappp.arap):
        r = fn(v, f)
        assert isinstance(r, arappp.Unwrap) and r.uv.shape == (len(f), 3, 2)
        assert r.ok and r.islands[0].face_count == len(f)
        assert r.metrics["flipped"] == 0
        # A different method gives a different map of the same surface.
        assert not np.allclose(r.uv, arappp.unwrap(v, f).uv)


def test_version_and_exception():
    assert arappp.__version__ == arappp._arappp.__version__
    assert arappp.__version__.count(".") == 2
    assert issubclass(arappp.MeshError, ValueError)
    assert arappp.MeshError.__module__ == "arappp"


def test_typing_files_are_installed():
    package = Path(arappp.__file__).parent
    assert (package / "py.typed").is_file()
    stub = (package / "_arappp.pyi").read_text()
    for name in ("def unwrap(", "def distortion(", "def lscm(", "def arap(", "def face_islands(",
                 "class MeshError(ValueError)"):
        assert name in stub
    for fn in (arappp.unwrap, arappp.distortion, arappp.lscm, arappp.arap, arappp.face_islands):
        assert fn.__doc__ and len(fn.__doc__) > 200
        params = inspect.signature(fn).parameters.values()
        positional = ("vertices", "faces", "uv", "face_start", "corner_edge")
        assert all(p.kind is p.KEYWORD_ONLY for p in params if p.name not in positional)


def test_default_global_system_is_eq6_below_the_large_island_size(bump):
    """The default ("auto") is the paper's Eq. (6) on islands up to LARGE_ISLAND_FACES faces."""
    v, f = bump
    assert len(f) <= arappp.LARGE_ISLAND_FACES
    default = arappp.unwrap(v, f)
    eq6 = arappp.unwrap(v, f, global_system="eq6")
    symmetric = arappp.unwrap(v, f, global_system="symmetric")
    np.testing.assert_array_equal(default.uv, eq6.uv)
    assert not np.array_equal(default.uv, symmetric.uv)


def test_zero_area_faces_are_reported_and_cost_nothing():
    # Issue 27: a vertex moved onto its neighbour (coincident corners) and one onto the midpoint of two
    # neighbours (collinear corners) make zero-area triangles; the island still unwraps flip-free and
    # names them.
    v, f = height_field(16, 16, jitter=0.0)
    n = 17
    v[5 * n + 5] = v[5 * n + 6]
    v[10 * n + 10] = 0.5 * (v[10 * n + 11] + v[11 * n + 10])
    a = np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1) / 2
    zero = np.flatnonzero(a <= 1e-12 * a.sum())
    assert len(zero) >= 3
    r = arappp.unwrap(v, f)
    (island,) = r.islands
    assert island.ok, island.error
    assert island.zero_area_faces.tolist() == zero.tolist()
    assert r.metrics["flipped"] == 0 and r.metrics["degenerate"] == 0
    v2, f2 = height_field(8, 8)
    assert arappp.unwrap(v2, f2).islands[0].zero_area_faces.tolist() == []
