"""Overlap detection (`arappp.overlaps`, and the counts `arappp.distortion` adds): an island whose UV
boundary crosses itself gives two places of the surface the same texels, which no flip count shows.

The core's near-linear grid search is checked against an all-pairs reference written here from the
definition, on generated maps and on ARAP++'s maps of closed real meshes."""

from __future__ import annotations

import numpy as np
import pytest
from meshes import grid, height_field

import arappp


def _spiral_strip(turns: float, n: int = 40) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A flat strip of n quads (a flat surface) laid in UV along an annulus of `turns` turns.

    Every UV triangle keeps the surface's orientation, so nothing is flipped; with more than one
    turn the strip lies over its own start.
    """
    idx = np.arange(n + 1)
    bottom, top = idx, idx + n + 1
    faces = []
    for j in range(n):
        faces.append([bottom[j], bottom[j + 1], top[j + 1]])
        faces.append([bottom[j], top[j + 1], top[j]])
    faces = np.array(faces, dtype=np.int64)
    s = idx / n
    verts = np.concatenate([np.column_stack([s * 10, np.zeros_like(s), np.zeros_like(s)]),
                            np.column_stack([s * 10, np.ones_like(s), np.zeros_like(s)])])
    t = s * turns * 2 * np.pi
    # The second turn's samples fall between the first turn's, so its chords cross them.
    uv_bottom = np.column_stack([np.cos(t), np.sin(t)]) * 2.0
    uv_top = np.column_stack([np.cos(t), np.sin(t)]) * 1.4
    per_vertex = np.concatenate([uv_bottom, uv_top])
    corner = per_vertex[faces]
    e1, e2 = corner[:, 1] - corner[:, 0], corner[:, 2] - corner[:, 0]
    if np.mean(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) < 0:
        faces = faces[:, [0, 2, 1]]
    return verts, faces, per_vertex


def _reference(faces: np.ndarray, uv: np.ndarray, tol_rel: float = 1e-6) -> tuple[int, dict[int, int]]:
    """Islands and boundary crossings per island, from the definition, all pairs."""
    faces = np.asarray(faces)
    span = uv.reshape(-1, 2).max(axis=0) - uv.reshape(-1, 2).min(axis=0)
    tol = float(np.hypot(*span)) * tol_rel
    uses: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for f, tri in enumerate(faces):
        for c in range(3):
            a, b = int(tri[c]), int(tri[(c + 1) % 3])
            uses.setdefault((min(a, b), max(a, b)), []).append((f, c))
    parent = list(range(len(faces)))

    def root(x: int) -> int:
        while parent[x] != x:
            x = parent[x]
        return x

    interior: set[tuple[int, int]] = set()
    for (a, b), hs in uses.items():
        if len(hs) != 2 or hs[0][0] == hs[1][0]:
            continue
        (f, c), (g, d) = hs

        def uv_at(face: int, corner: int, vertex: int) -> np.ndarray:
            k = [int(x) for x in faces[face]].index(vertex)
            return uv[face, k]

        if all(np.all(np.abs(uv_at(f, c, v) - uv_at(g, d, v)) <= tol) for v in (a, b)):
            interior.update(hs)
            ra, rb = root(f), root(g)
            parent[max(ra, rb)] = min(ra, rb)
    roots = [root(f) for f in range(len(faces))]
    label = {r: i for i, r in enumerate(dict.fromkeys(roots))}
    island = np.array([label[r] for r in roots])
    segments: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}
    for f in range(len(faces)):
        for c in range(3):
            if (f, c) not in interior:
                segments.setdefault(int(island[f]), []).append((uv[f, c], uv[f, (c + 1) % 3]))
    crossings = {}
    for i, segs in segments.items():
        p = np.array([s[0] for s in segs])
        q = np.array([s[1] for s in segs])

        def orient(a, b, c):
            return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])

        P, Q = p[:, None], q[:, None]
        R, S = p[None, :], q[None, :]
        o1, o2, o3, o4 = orient(P, Q, R), orient(P, Q, S), orient(R, S, P), orient(R, S, Q)
        cross = (o1 * o2 < 0) & (o3 * o4 < 0)
        count = int(np.triu(cross, 1).sum())
        if count:
            crossings[i] = count
    return len(label), crossings


def test_a_flip_free_strip_wound_over_itself_overlaps_though_nothing_is_flipped():
    v, f, uv = _spiral_strip(1.5)
    d = arappp.distortion(v, f, uv)
    assert d["flipped"] == 0 and d["degenerate"] == 0
    assert d["uv_islands"] == 1
    assert d["overlapping_islands"] == 1
    o = arappp.overlaps(f, uv[f])
    assert o.island_count == 1 and len(o.overlapping) == 1
    count, want = _reference(f, uv[f])
    assert o.overlapping[0].crossings == want[0]
    a, b = o.overlapping[0].example_edges
    edges = {tuple(sorted((int(t[c]), int(t[(c + 1) % 3])))) for t in f for c in range(3)}
    assert tuple(sorted(a)) in edges and tuple(sorted(b)) in edges


def test_less_than_a_turn_does_not_overlap():
    v, f, uv = _spiral_strip(0.9)
    d = arappp.distortion(v, f, uv)
    assert (d["uv_islands"], d["overlapping_islands"], d["flipped"]) == (1, 0, 0)


def test_islands_split_where_uvs_disagree_and_overlap_between_islands_is_not_counted():
    v, f = grid(6, 6)
    uv = v[f][:, :, :2].copy()
    # The faces of the right half keep their UVs but get an own copy of the shared column's: two
    # islands that lie side by side, then the right one moved onto the left one.
    right = uv[:, :, 0].min(axis=1) >= 0.5 - 1e-12
    uv[right, :, 0] -= 0.3
    d = arappp.distortion(v, f, uv)
    assert d["uv_islands"] == 2
    assert d["overlapping_islands"] == 0
    o = arappp.overlaps(f, uv)
    assert set(np.unique(o.face_island[right])) != set(np.unique(o.face_island[~right]))


def test_per_vertex_and_per_corner_uvs_count_the_same():
    v, f, uv = _spiral_strip(1.25)
    assert arappp.distortion(v, f, uv)["overlapping_islands"] == arappp.distortion(v, f, uv[f])["overlapping_islands"] == 1


def test_arappp_maps_of_a_disk_do_not_overlap():
    v, f = height_field(20, 20)
    r = arappp.unwrap(v, f)
    o = arappp.overlaps(f, r.uv)
    assert o.island_count == 1 and o.overlapping == []


def test_shape_errors_name_the_array():
    v, f = grid(2, 2)
    with pytest.raises(arappp.MeshError, match="uv"):
        arappp.overlaps(f, np.zeros((len(f), 2)))


@pytest.mark.parametrize("name", ["cow.obj", "homer.obj"])
def test_grid_search_agrees_with_all_pairs_on_auto_cut_real_meshes(shared_mesh, name):
    v, f = shared_mesh(f"real/{name}")
    uv = arappp.unwrap(v, f, auto_cut=True).uv
    # The auto-cut map no longer overlaps (its cut is extended where it would):
    # folded about its median u, every island lands on itself many times over.
    uv[:, :, 0] = np.abs(uv[:, :, 0] - np.median(uv[:, :, 0]))
    o = arappp.overlaps(f, uv)
    count, want = _reference(f, uv)
    assert want
    assert o.island_count == count
    assert {x.island: x.crossings for x in o.overlapping} == want


@pytest.mark.parametrize("name", ["cow.obj", "homer.obj"])
def test_auto_cut_is_extended_where_the_disk_would_overlap(shared_mesh, name):
    # The single auto-cut disk of cow and homer lands on itself (7 and 12 crossing
    # boundary pairs); the cut is extended until no island does.
    v, f = shared_mesh(f"real/{name}")
    r = arappp.unwrap(v, f, auto_cut=True)
    assert len(r.islands) > 1 and all(i.error is None for i in r.islands)
    assert r.overlapping_islands == [] and _reference(f, r.uv)[1] == {}
    assert r.metrics["flipped"] == 0
    # Every seam of the map (chart borders and each chart's cut) is reported.
    reported = {tuple(sorted(e)) for i in r.islands for e in i.auto_seams.tolist()}
    assert {tuple(sorted(e)) for e in arappp.overlaps(f, r.uv).seams.tolist()} <= reported
    assert sum(i.auto_seam_length for i in r.islands) > 0


def test_seams_are_the_edges_where_uvs_disagree():
    v, f = grid(6, 6)
    uv = v[f][:, :, :2].copy()
    right = uv[:, :, 0].min(axis=1) >= 0.5 - 1e-12
    uv[right, :, 0] += 2.0
    seams = arappp.overlaps(f, uv).seams
    # The column x = 0.5 of a 6 × 6 grid: six edges, each between the two halves.
    assert seams.shape == (6, 2)
    assert np.allclose(v[seams][:, :, 0], 0.5)
    assert arappp.overlaps(f, v[f][:, :, :2]).seams.shape == (0, 2)


@pytest.mark.parametrize("name", ["cow.obj", "homer.obj", "cheburashka.obj"])
def test_unwrap_says_which_islands_overlap(shared_mesh, name):
    v, f = shared_mesh(f"real/{name}")
    r = arappp.unwrap(v, f, auto_cut=True)
    _, want = _reference(f, r.uv)
    assert sum(i.overlaps for i in r.islands) == sum(want.values())
    assert [i.overlaps > 0 for i in r.islands] == [bool(want)] * len(r.islands)
    assert r.overlapping_islands == [i for i in r.islands if i.overlaps]


def test_unwrap_of_a_disk_reports_no_overlap():
    v, f = height_field(12, 12)
    r = arappp.unwrap(v, f)
    assert [i.overlaps for i in r.islands] == [0] and r.overlapping_islands == []


def _helical_ramp(turns: float = 2.0, n: int = 160, m: int = 3, pitch: float = 0.15):
    """A ramp wound `turns` times round an axis (radii 1 to 1.3, rising `pitch` a turn): a disk whose
    near-isometric flattening curls round about `turns` times, so it lies over itself."""
    t = np.linspace(0.0, turns * 2 * np.pi, n + 1)
    s = np.linspace(1.0, 1.3, m + 1)
    T, S = np.meshgrid(t, s, indexing="ij")
    v = np.column_stack([(S * np.cos(T)).ravel(), (S * np.sin(T)).ravel(), (pitch * T / (2 * np.pi)).ravel()])
    idx = np.arange((n + 1) * (m + 1)).reshape(n + 1, m + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    f = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return v, f


def test_unwrap_counts_an_islands_crossings_on_its_own_boundary_as_the_whole_map_search_does(monkeypatch):
    # One island solved as it came: the core counts its crossings on its boundary loops, and the
    # count is the one the whole map's search (here the all-pairs reference) finds; that search is
    # then not run at all.
    v, f = _helical_ramp()
    want_islands, want = _reference(f, arappp.unwrap(v, f).uv)
    assert want_islands == 1 and sum(want.values()) > 0, "the ramp's map should lie over itself"

    def no_whole_map_search(*args, **kwargs):
        raise AssertionError("the whole map was searched for an island the core had counted")

    monkeypatch.setattr(arappp._arappp, "overlaps", no_whole_map_search)
    r = arappp.unwrap(v, f)
    assert [i.overlaps for i in r.islands] == [sum(want.values())]
    assert r.overlapping_islands == r.islands
