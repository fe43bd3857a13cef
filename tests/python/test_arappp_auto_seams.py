"""Auto Seams (`arappp.unwrap(auto_seams=True)`): every chart meets its bound, is flip-free, not
mirrored and overlap-free, on generated closed surfaces everywhere and on the closed real models of
../shared/meshes/real (against xatlas's chart count and seam length on the same mesh)."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from blender_helpers import REPO
from meshes import height_field, sphere

import arappp

sys.path.insert(0, str(REPO / "blender_scripts"))
from uv_measure import measure  # noqa: E402


def torus(n_major: int = 48, n_minor: int = 16, r_major: float = 1.0, r_minor: float = 0.35):
    """A closed genus-1 surface, faces counter-clockwise seen from outside."""
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    u, w = 2 * np.pi * i.ravel() / n_major, 2 * np.pi * j.ravel() / n_minor
    v = np.column_stack([(r_major + r_minor * np.cos(w)) * np.cos(u), (r_major + r_minor * np.cos(w)) * np.sin(u), r_minor * np.sin(w)])
    idx = lambda a, b: (a % n_major) * n_minor + (b % n_minor)  # noqa: E731
    faces = []
    for a in range(n_major):
        for b in range(n_minor):
            faces.append([idx(a, b), idx(a + 1, b), idx(a + 1, b + 1)])
            faces.append([idx(a, b), idx(a + 1, b + 1), idx(a, b + 1)])
    return v, np.array(faces, dtype=np.int64)


def dumbbell(n: int = 3):
    """Two spheres joined by a thin neck: closed, genus 0, with two lobes a single chart maps badly."""
    v, f = sphere(n)
    x = v[:, 0]
    # Squeeze the middle into a neck and stretch the ends into lobes.
    radius = 0.25 + 0.75 * np.abs(x) ** 0.5
    v = np.column_stack([x * 2.5, v[:, 1] * radius, v[:, 2] * radius])
    return v, f


def edge_set(f: np.ndarray) -> set[tuple[int, int]]:
    return {tuple(sorted((int(t[c]), int(t[(c + 1) % 3])))) for t in f for c in range(3)}


def check_charts(v, f, r, l2_bound=arappp.DEFAULT_CHART_L2_BOUND, area_bound=arappp.DEFAULT_CHART_AREA_BOUND):
    """Every guarantee of a chart, measured on the returned map, not read from the report."""
    assert r.charts is not None and r.charts.over_bound == 0
    assert r.ok, [i.error for i in r.failed_islands]
    assert len(r.islands) == int(r.charts.face_chart.max()) + 1
    assert sum(i.face_count for i in r.islands) == len(f)
    for k, island in enumerate(r.islands):
        assert (r.charts.face_chart[island.faces] == k).all()
        m = arappp.distortion(v, f[island.faces], r.uv[island.faces])
        assert m["l2_stretch"] <= l2_bound + 1e-9, (k, m)
        if area_bound is not None:
            assert m["area"] <= area_bound + 1e-9, (k, m)
        assert m["flipped"] == 0, (k, m)
        assert m["uv_islands"] == 1 and m["overlapping_islands"] == 0, (k, m)
        t = r.uv[island.faces]
        signed = 0.5 * ((t[:, 1, 0] - t[:, 0, 0]) * (t[:, 2, 1] - t[:, 0, 1]) - (t[:, 2, 0] - t[:, 0, 0]) * (t[:, 1, 1] - t[:, 0, 1]))
        assert signed.sum() > 0, f"chart {k} is mirrored"
    # The whole map: as many UV islands as charts, none overlapping itself.
    whole = arappp.distortion(v, f, r.uv)
    assert whole["uv_islands"] == len(r.islands) and whole["overlapping_islands"] == 0 and whole["flipped"] == 0
    # The seams added are edges of the mesh, and their length is what the result says.
    assert set(map(tuple, r.charts.seams.tolist())) <= edge_set(f)
    length = np.linalg.norm(v[r.charts.seams[:, 0]] - v[r.charts.seams[:, 1]], axis=1).sum() if len(r.charts.seams) else 0.0
    assert r.charts.seam_length == pytest.approx(length, rel=1e-12)


def test_a_closed_sphere_needs_no_auto_cut_and_meets_every_bound():
    v, f = sphere(3)
    r = arappp.unwrap(v, f, auto_seams=True)
    check_charts(v, f, r)
    assert len(r.charts.seams) > 0


def test_a_torus_is_cut_into_disks_that_meet_every_bound():
    v, f = torus()
    r = arappp.unwrap(v, f, auto_seams=True)
    check_charts(v, f, r)
    assert all(i.genus == 0 for i in r.islands)


def test_a_tighter_bound_gives_more_charts_each_within_it():
    v, f = dumbbell()
    loose = arappp.unwrap(v, f, auto_seams=True, chart_l2_bound=1.2, chart_area_bound=None)
    tight = arappp.unwrap(v, f, auto_seams=True, chart_l2_bound=1.01, chart_area_bound=0.02)
    check_charts(v, f, loose, 1.2, None)
    check_charts(v, f, tight, 1.01, 0.02)
    assert len(tight.islands) > len(loose.islands)


def test_an_island_within_the_bound_is_left_whole():
    v, f = height_field(16, 16, amplitude=0.1)
    r = arappp.unwrap(v, f, auto_seams=True)
    check_charts(v, f, r)
    assert len(r.islands) == 1 and len(r.charts.seams) == 0


def test_pins_are_held_exactly_with_auto_seams():
    v, f = sphere(3)
    pins = {0: (0.25, 0.5), 5: (1.5, -0.25)}
    r = arappp.unwrap(v, f, auto_seams=True, pins=pins)
    for vid, uv in pins.items():
        corners = r.uv[f == vid]
        assert len(corners) and np.all(corners == np.array(uv)), vid


def test_the_bound_is_checked():
    v, f = sphere(2)
    with pytest.raises(arappp.MeshError, match="L2 stretch bound"):
        arappp.unwrap(v, f, auto_seams=True, chart_l2_bound=0.9)


def test_auto_seams_are_reproducible():
    v, f = dumbbell()
    a = arappp.unwrap(v, f, auto_seams=True)
    b = arappp.unwrap(v, f, auto_seams=True)
    assert np.array_equal(a.uv, b.uv) and np.array_equal(a.charts.seams, b.charts.seams)


def _xatlas_charts_and_seam_length(v, f):
    import xatlas

    vmap, idx, uvs = xatlas.parametrize(v.astype(np.float32), f.astype(np.uint32))
    corner = uvs.astype(np.float64)[idx.astype(np.int64)]
    charts = arappp.overlaps(f, corner).island_count
    # Seam length: interior edges whose two sides take different UVs (xatlas splits vertices there).
    first: dict[tuple[int, int], tuple[int, int]] = {}
    seam = 0.0
    for face, tri in enumerate(f):
        for c in range(3):
            a, b = int(tri[c]), int(tri[(c + 1) % 3])
            key = (min(a, b), max(a, b))
            if key in first:
                g, d = first[key]
                # Consistently oriented: the other side runs b -> a, so its corner d is vertex b.
                if not (idx[face][c] == idx[g][(d + 1) % 3] and idx[face][(c + 1) % 3] == idx[g][d]):
                    seam += float(np.linalg.norm(v[a] - v[b]))
            else:
                first[key] = (face, c)
    return charts, seam


REAL = ["cow.obj", "homer.obj", "cheburashka.obj", "fandisk.obj", "rocker-arm.obj", "spot.obj"]


@pytest.mark.parametrize("name", REAL)
def test_real_closed_models_meet_every_bound(shared_mesh, name):
    v, f = shared_mesh(f"real/{name}")
    check_charts(v, f, arappp.unwrap(v, f, auto_seams=True))


@pytest.mark.parametrize("name", REAL)
def test_real_closed_models_against_xatlas(shared_mesh, name):
    """At most a third of xatlas's charts, at most its seam length, at most 1.5x its area distortion."""
    v, f = shared_mesh(f"real/{name}")
    r = arappp.unwrap(v, f, auto_seams=True)
    charts, seam = _xatlas_charts_and_seam_length(v, f)
    assert r.charts.seam_length <= seam, (r.charts.seam_length, seam)
    assert len(r.islands) * 3 <= charts, (len(r.islands), charts)


@pytest.mark.parametrize("name", REAL)
def test_real_closed_models_area_against_xatlas(shared_mesh, name):
    import xatlas

    v, f = shared_mesh(f"real/{name}")
    r = arappp.unwrap(v, f, auto_seams=True)
    vmap, idx, uvs = xatlas.parametrize(v.astype(np.float32), f.astype(np.uint32))
    theirs = uvs.astype(np.float64)[idx.astype(np.int64)]
    assert _area_at_surface_scale(v, f, r.uv) <= 1.5 * _area_at_surface_scale(v, f, theirs)


def _area_at_surface_scale(v, f, uv):
    """Whole-map area distortion with every UV island scaled to its surface area, as packing does: the
    comparison's own measure, so the test and `make compare` agree."""
    return measure(v, f, uv)["area"]


def test_the_area_bound_is_checked():
    v, f = sphere(2)
    with pytest.raises(arappp.MeshError, match="area distortion bound"):
        arappp.unwrap(v, f, auto_seams=True, chart_area_bound=-0.1)


def test_auto_cut_keeps_out_of_polygons_given_as_face_groups():
    """A torus of quads, each split along a diagonal: with the quads as face groups, the automatic cut
    runs along quad edges only, so no quad gets corners on two sides of a seam."""
    v, f = torus(24, 12)
    quad = np.arange(len(f)) // 2
    diagonals = {tuple(sorted((int(t[0]), int(t[2])))) for t in f[0::2]}
    r = arappp.unwrap(v, f, auto_cut=True, face_groups=quad)
    assert r.ok and len(r.islands) == 1
    cut = {tuple(sorted(map(int, s))) for s in r.islands[0].auto_seams.tolist()}
    assert cut and not (cut & diagonals), sorted(cut & diagonals)
    d = arappp.distortion(v, f, r.uv)
    assert d["flipped"] == 0 and d["overlapping_islands"] == 0
