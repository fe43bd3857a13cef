"""``arappp.face_islands`` against the add-on's original Python walk (``island_reference``).

The walk's order numbers the solver's vertices in the Blender add-on, so the islands must agree
face for face, in order, not just as sets. Random polygon meshes (triangles to hexagons) with
seams, partial selection and non-manifold edges, and grids with long depth-first walks.
"""

from __future__ import annotations

import numpy as np
import pytest

import arappp
from island_reference import corner_arrays, duplicate_groups_reference, face_islands_reference


def random_polygons(rng, n_verts, n_faces):
    """Faces of 3 to 6 distinct random vertices: many non-manifold and boundary edges."""
    faces = []
    for _ in range(n_faces):
        k = int(rng.integers(3, 7))
        faces.append(rng.choice(n_verts, size=k, replace=False).tolist())
    return faces


def grid_polygons(rng, nx, ny):
    """A grid of quads, some split into two triangles, some pairs merged into hexagons."""
    vid = lambda i, j: j * (nx + 1) + i  # noqa: E731
    faces = []
    for j in range(ny):
        i = 0
        while i < nx:
            a, b, c, d = vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)
            r = rng.random()
            if r < 0.2:
                faces += [[a, b, c], [a, c, d]]
            elif r < 0.3 and i + 1 < nx:
                faces.append([a, b, vid(i + 2, j), vid(i + 2, j + 1), c, d])
                i += 1
            else:
                faces.append([a, b, c, d])
            i += 1
    return faces


def check(faces, rng, p_seam, p_selected):
    face_start, corner_edge, n_edges = corner_arrays(faces)
    seam = rng.random(n_edges) < p_seam
    selected = rng.random(len(faces)) < p_selected
    ref = face_islands_reference(face_start, corner_edge, n_edges, selected, seam)
    got, dups = arappp.face_islands(face_start, corner_edge, selected=selected, seam=seam, edge_count=n_edges,
                                    return_duplicates=True)
    assert [g.tolist() for g in got] == ref
    assert all(g.dtype == np.int64 for g in got)
    assert [g.tolist() for g in dups] == duplicate_groups_reference(face_start, corner_edge, selected)
    return ref


@pytest.mark.parametrize("seed", range(12))
def test_random_polygons_match_reference(seed):
    rng = np.random.default_rng(seed)
    faces = random_polygons(rng, n_verts=int(rng.integers(8, 200)), n_faces=int(rng.integers(1, 300)))
    check(faces, rng, p_seam=rng.uniform(0, 0.4), p_selected=rng.uniform(0.3, 1.0))


@pytest.mark.parametrize("seed", range(6))
def test_grids_match_reference(seed):
    rng = np.random.default_rng(100 + seed)
    faces = grid_polygons(rng, int(rng.integers(5, 60)), int(rng.integers(5, 60)))
    ref = check(faces, rng, p_seam=rng.uniform(0, 0.15), p_selected=rng.uniform(0.6, 1.0))
    assert max(len(i) for i in ref) > 1


def test_whole_grid_is_one_island_in_walk_order():
    rng = np.random.default_rng(7)
    faces = grid_polygons(rng, 80, 70)
    face_start, corner_edge, n_edges = corner_arrays(faces)
    got = arappp.face_islands(face_start, corner_edge)
    ref = face_islands_reference(face_start, corner_edge, n_edges, np.ones(len(faces), bool), np.zeros(n_edges, bool))
    assert len(got) == 1 and got[0].tolist() == ref[0]
    # Depth-first, not breadth-first or sorted: the walk's order is the contract.
    assert got[0].tolist() != sorted(got[0].tolist())


def test_defaults_and_dtypes_agree():
    rng = np.random.default_rng(3)
    faces = grid_polygons(rng, 20, 15)
    face_start, corner_edge, n_edges = corner_arrays(faces)
    everything = [g.tolist() for g in arappp.face_islands(face_start, corner_edge)]
    explicit = arappp.face_islands(face_start, corner_edge, selected=np.ones(len(faces), bool),
                                   seam=np.zeros(n_edges, bool), edge_count=n_edges)
    assert [g.tolist() for g in explicit] == everything
    for fs_dtype, ce_dtype in ((np.int32, np.uint32), (np.uint32, np.int64), (np.int64, np.int32)):
        got = arappp.face_islands(face_start.astype(fs_dtype), corner_edge.astype(ce_dtype))
        assert [g.tolist() for g in got] == everything
    assert [g.tolist() for g in arappp.face_islands(face_start.tolist(), corner_edge.tolist())] == everything


def test_empty_and_unselected():
    assert arappp.face_islands([0], []) == []
    face_start, corner_edge, _n = corner_arrays([[0, 1, 2], [2, 1, 3]])
    assert arappp.face_islands(face_start, corner_edge, selected=[False, False]) == []
    assert [g.tolist() for g in arappp.face_islands(face_start, corner_edge, selected=[False, True])] == [[1]]


@pytest.mark.parametrize("kwargs, pattern", [
    (dict(face_start=[0, 3, 6], corner_edge=[0, 1, 2, 2, 3]), "ends at 6 but there are 5 corners"),
    (dict(face_start=[1, 3], corner_edge=[0, 1, 2]), "must begin at 0"),
    (dict(face_start=[0, 4, 3], corner_edge=[0, 1, 2]), "negative corner count"),
    (dict(face_start=[0, 3], corner_edge=[0, 1, 2], edge_count=2), "uses edge 2, but there are only 2 edges"),
    (dict(face_start=[0, 3], corner_edge=[0, -1, 2]), r"corner_edge\[1\] is -1"),
    (dict(face_start=[0, 3], corner_edge=[0, 1, 2], selected=[True, True]), r"selected must have shape \(1,\)"),
    (dict(face_start=[0, 3], corner_edge=[0, 1, 2], seam=[True], edge_count=3), r"seam must have shape \(3,\)"),
    (dict(face_start=[0, 3], corner_edge=[0, 1, 2], seam=[True]), "uses edge 1, but there are only 1 edges"),
    (dict(face_start=[], corner_edge=[]), "at least one entry"),
    (dict(face_start=[[0, 3]], corner_edge=[0, 1, 2]), "one-dimensional"),
    (dict(face_start=[0.0, 3.0], corner_edge=[0, 1, 2]), "must be integers"),
])
def test_bad_input_raises_mesh_error(kwargs, pattern):
    kwargs = dict(kwargs)
    args = (kwargs.pop("face_start"), kwargs.pop("corner_edge"))
    with pytest.raises(arappp.MeshError, match=pattern):
        arappp.face_islands(*args, **kwargs)


def quad_grid_arrays(n):
    """(face_start, corner_edge) of an n x n grid of quads, built in numpy (millions of corners)."""
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")
    i, j = i.ravel(), j.ravel()
    horizontal = lambda i, j: j * n + i  # noqa: E731  edge (i, j)-(i+1, j), j in 0..n
    vertical = lambda i, j: n * (n + 1) + j * (n + 1) + i  # noqa: E731  edge (i, j)-(i, j+1)
    corner_edge = np.stack([horizontal(i, j), vertical(i + 1, j), horizontal(i, j + 1), vertical(i, j)], axis=1)
    return np.arange(0, 4 * n * n + 1, 4), corner_edge.ravel().astype(np.int32)


def test_runs_without_the_gil():
    from test_arappp_threads import threshold, ticks_during
    face_start, corner_edge = quad_grid_arrays(1200)
    assert len(arappp.face_islands(face_start, corner_edge)) == 1

    def calls():
        for _ in range(4):
            arappp.face_islands(face_start, corner_edge)

    during, elapsed = ticks_during(calls)
    if elapsed < 0.1:
        pytest.skip(f"face_islands took only {elapsed:.3f} s: too short to observe the GIL")
    assert during >= threshold(elapsed), (during, elapsed)


def test_duplicate_faces_are_islands_of_their_own():
    # A strip of three quads; quad 1 repeated as it is and reversed.
    faces = [[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [1, 2, 6, 5], [5, 6, 2, 1]]
    face_start, corner_edge, n_edges = corner_arrays(faces)
    islands, dups = arappp.face_islands(face_start, corner_edge, return_duplicates=True)
    assert [g.tolist() for g in dups] == [[1, 3, 4]]
    # The quads either side keep to themselves (the copies' edges have three or more users anyway).
    assert [g.tolist() for g in islands] == [[0], [1], [2], [3], [4]]
    # Unselect two copies: the third is an ordinary face again and joins its neighbours.
    islands, dups = arappp.face_islands(face_start, corner_edge, selected=[True, True, True, False, False],
                                        return_duplicates=True)
    assert dups == [] and [sorted(g.tolist()) for g in islands] == [[0, 1, 2]]
