"""The mesh tools the binding exposes so that scripts, add-on and tests need no copies of their own:
reading OFF/OBJ and CGAL seam files, cutting along seams, labelling UV islands, per-face distortion."""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
import pytest

import arappp
from meshes import grid, height_field

# ---- files ---------------------------------------------------------------------------------------

QUAD_OFF = """OFF
# a unit square as one quad and a triangle beside it
5 2 0
0 0 0
1 0 0
1 1 0
0 1 0
2 0.5 0
4 0 1 2 3
3 1 4 2
"""


def write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_read_off_keeps_or_fans_polygons(tmp_path):
    p = write(tmp_path, "quad.off", QUAD_OFF)
    v, polys = arappp.read_off(p, triangulate=False)
    assert v.shape == (5, 3) and v.dtype == np.float64 and v[4].tolist() == [2.0, 0.5, 0.0]
    assert [q.tolist() for q in polys] == [[0, 1, 2, 3], [1, 4, 2]]
    v2, f = arappp.read_off(p)
    assert np.array_equal(v, v2)
    assert f.dtype == np.int64 and f.tolist() == [[0, 1, 2], [0, 2, 3], [1, 4, 2]]


@pytest.mark.parametrize("text,line,words", [
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 x 0\n3 0 1 2\n", 5, "not a number"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", 6, 'vertex "7"'),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", 6, "face 0 has 2 corners"),
    ("OFF\n100 10 0\n0 0 0\n", 3, "ends before coordinate 1 of vertex 1"),
    ("OFF\nthree 1 0\n", 2, "vertex count"),
])
def test_a_malformed_off_file_names_its_line(tmp_path, text, line, words):
    p = write(tmp_path, "bad.off", text)
    with pytest.raises(arappp.MeshError) as info:
        arappp.read_off(p)
    err = info.value
    assert err.kind == "InvalidFile" and err.line == line
    assert str(err).startswith(f"{p}: line {line}: malformed OFF file") and words in str(err), str(err)
    assert err.path == str(p) and str(err) == f"{p}: {err.reason}"


def test_not_an_off_file_and_a_missing_file(tmp_path):
    p = write(tmp_path, "picture.off", "\x89PNG\r\n")
    with pytest.raises(arappp.MeshError, match=r"not an OFF file \(no OFF header\)") as info:
        arappp.read_mesh(p)
    assert info.value.line is None
    with pytest.raises(FileNotFoundError, match="nothing.off"):
        arappp.read_mesh(tmp_path / "nothing.off")
    with pytest.raises(arappp.MeshError, match="unknown mesh format"):
        arappp.read_mesh(write(tmp_path, "m.ply", "ply\n"))


def test_read_mesh_obj_with_negative_indices_and_polygons(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1 4/1\nf -4 -2 -1\n"
    v, f = arappp.read_mesh(write(tmp_path, "m.obj", text))
    assert v.shape == (4, 3) and f.tolist() == [[0, 1, 2], [0, 2, 3], [0, 2, 3]]


def test_read_seams(tmp_path):
    p = write(tmp_path, "s.selection.txt", "1 2\n\n35 125 96 1 24 96\n")
    s = arappp.read_seams(p)
    assert s.dtype == np.int64 and s.tolist() == [[35, 125], [96, 1], [24, 96]]
    assert arappp.read_seams(write(tmp_path, "short.selection.txt", "1 2\n")).shape == (0, 2)
    for bad, words in (("\n\n1 2 3\n", "odd number (3)"), ("\n\n1 -2\n", '"-2" is not a vertex id')):
        with pytest.raises(arappp.MeshError) as info:
            arappp.read_seams(write(tmp_path, "bad.selection.txt", bad))
        assert info.value.kind == "InvalidFile" and info.value.line == 3 and words in str(info.value), str(info.value)


def test_shared_seam_file_cuts_the_closed_blob_open(shared_meshes):
    v, f = arappp.read_mesh(shared_meshes / "blob-closed.off")
    seams = arappp.read_seams(shared_meshes / "blob.selection.txt")
    assert len(seams) and seams.max() < len(v)
    cut = arappp.cut_along_seams(f, seams, vertex_count=len(v))
    assert cut.seam_count == len(np.unique(np.sort(seams, axis=1), axis=0))
    assert boundary_loops(cut.faces) == 1  # the seam file cuts the closed blob to one disk


# ---- cutting ------------------------------------------------------------------------------------


def boundary_loops(f: np.ndarray) -> int:
    """Boundary loops of a triangle mesh: components of its edges used by one face (test oracle)."""
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    uniq, counts = np.unique(e, axis=0, return_counts=True)
    parent: dict[int, int] = {}

    def find(x: int) -> int:
        parent.setdefault(x, x)
        while parent[x] != x:
            x = parent[x]
        return x
    for a, b in uniq[counts == 1].tolist():
        parent[find(a)] = find(b)
    return len({find(x) for x in uniq[counts == 1].ravel().tolist()})


def grid_vertex(n: int, i: int, j: int) -> int:
    return j * (n + 1) + i  # meshes.grid numbering


def test_a_seam_loop_cuts_a_disk_in_two_and_doubles_its_vertices():
    n = 8
    v, f = grid(n, n)
    # The square loop through grid points (2..6, 2..6): 16 edges, 16 vertices, all interior.
    ring = [(i, 2) for i in range(2, 6)] + [(6, j) for j in range(2, 6)] + \
        [(i, 6) for i in range(6, 2, -1)] + [(2, j) for j in range(6, 2, -1)]
    ids = [grid_vertex(n, i, j) for i, j in ring]
    seams = np.array([(ids[k], ids[(k + 1) % len(ids)]) for k in range(len(ids))])
    cut = arappp.cut_along_seams(f, seams)
    assert cut.seam_count == 16
    assert cut.vertex_count == len(v) + 16  # every vertex of the loop once more, nothing else
    assert np.array_equal(cut.original_vertex[: len(v)], np.arange(len(v)))
    assert np.array_equal(np.sort(cut.original_vertex[len(v):]), np.sort(ids))
    assert np.array_equal(cut.original_vertex[cut.faces], f)  # same faces, same corners
    assert boundary_loops(f) == 1 and boundary_loops(cut.faces) == 3  # outer, and the loop's two sides


def test_an_open_slit_duplicates_its_inner_vertices_only():
    n = 8
    v, f = grid(n, n)
    ids = [grid_vertex(n, i, 4) for i in range(2, 7)]  # 4 edges, 3 inner vertices
    seams = np.array(list(zip(ids[:-1], ids[1:])))
    cut = arappp.cut_along_seams(f, seams[:, ::-1])  # either order
    assert cut.vertex_count == len(v) + 3
    assert sorted(cut.original_vertex[len(v):].tolist()) == sorted(ids[1:-1])
    assert boundary_loops(cut.faces) == 2  # the slit is a hole's boundary now


def test_a_seam_that_is_not_an_edge_is_refused():
    v, f = grid(3, 3)
    with pytest.raises(arappp.MeshError) as info:
        arappp.cut_along_seams(f, [[0, 15]])
    assert info.value.kind == "SeamNotAnEdge"
    with pytest.raises(arappp.MeshError, match="vertex 99"):
        arappp.cut_along_seams(f, [[0, 99]], vertex_count=len(v))


# ---- UV islands ---------------------------------------------------------------------------------


def test_uv_islands_join_across_edges_not_corners():
    f = np.array([[0, 1, 2], [2, 1, 3], [2, 3, 4]])
    uv = np.array([[[0, 0], [1, 0], [0, 1]], [[0, 1], [1, 0], [1, 1]], [[0, 1], [1, 1], [0, 2]]], float)
    assert arappp.uv_islands(f, uv).tolist() == [0, 0, 0]
    # Move face 2 away along edge 2-3 but keep vertex 2 at the same UV: it touches at a corner only.
    uv2 = uv.copy()
    uv2[2, 1] = [5, 5]
    assert arappp.uv_islands(f, uv2).tolist() == [0, 0, 1]
    # A seam between faces 0 and 1 (edge 1-2 with other UVs on face 1).
    uv3 = uv.copy()
    uv3[1:] += 3.0
    assert arappp.uv_islands(f, uv3).tolist() == [0, 1, 1]


def test_uv_islands_of_an_unwrap_are_its_islands():
    v, f = height_field(12, 12)
    seam = np.array([(grid_vertex(12, 6, j), grid_vertex(12, 6, j + 1)) for j in range(12)])
    r = arappp.unwrap(v, f, seams=seam)
    labels = arappp.uv_islands(f, r.uv)
    assert len(r.islands) == 2 and labels.max() == 1
    for island in r.islands:
        assert len(np.unique(labels[island.faces])) == 1
    assert np.array_equal(labels, arappp.overlaps(f, r.uv).face_island)


# ---- per-face distortion ------------------------------------------------------------------------


def aggregate(fd: arappp.FaceDistortion) -> dict:
    ok = ~fd.degenerate
    a3, a2 = fd.area_3d, np.abs(fd.uv_area)
    return {
        "angle": fd.angle.mean(),
        "area": np.abs(a3 / a3.sum() - a2 / a2.sum()).sum(),
        "l2_stretch": np.sqrt(a2[ok].sum() / a3[ok].sum()) * np.sqrt((fd.l2_stretch[ok] ** 2 * a3[ok]).sum() / a3[ok].sum()),
        "flipped": int(fd.flipped.sum()),
        "degenerate": int(fd.degenerate.sum()),
    }


def test_per_face_distortion_aggregates_to_the_metrics():
    v, f = height_field(20, 20)
    uv = arappp.unwrap(v, f).uv.copy()
    uv[7, 1], uv[7, 2] = uv[7, 2].copy(), uv[7, 1].copy()   # one face reversed
    uv[11, 2] = uv[11, 0] + 2.0 * (uv[11, 1] - uv[11, 0])  # one face of zero area
    fd = arappp.face_distortion(v, f, uv)
    assert fd.flipped[7] and not fd.degenerate[7] and fd.degenerate[11] and not fd.flipped[11]
    got, want = aggregate(fd), arappp.distortion(v, f, uv)
    assert got["flipped"] == want["flipped"] == 1 and got["degenerate"] == want["degenerate"] == 1
    for key in ("angle", "area", "l2_stretch"):
        assert got[key] == pytest.approx(want[key], rel=1e-12), key
    assert np.all(fd.sigma[:, 0] >= fd.sigma[:, 1])
    # A degenerate face has no UV-to-surface map: its σ and L² are +∞ by definition, on every machine.
    assert fd.sigma[11].tolist() == [np.inf, np.inf] and fd.l2_stretch[11] == np.inf
    ok = ~fd.degenerate
    assert np.isfinite(fd.sigma[ok]).all()
    np.testing.assert_allclose(fd.l2_stretch[ok], np.sqrt((fd.sigma[ok] ** 2).sum(axis=1) / 2), rtol=1e-12)
    # σ1 σ2 is the area ratio of the UV-to-surface map.
    np.testing.assert_allclose(fd.sigma[ok].prod(axis=1), fd.area_3d[ok] / np.abs(fd.uv_area[ok]), rtol=1e-9)


def test_singular_values_of_a_known_stretch():
    v, f = grid(6, 5, jitter=0.3, seed=2)
    uv = v[f][:, :, :2] * np.array([2.0, 1.0])  # UV twice as wide as the surface
    fd = arappp.face_distortion(v * 1e-150, f, uv)  # in the units given, even far from 1
    np.testing.assert_allclose(fd.sigma, np.tile([1e-150, 0.5e-150], (len(f), 1)), rtol=1e-12)
    np.testing.assert_allclose(fd.uv_area, 2.0 * fd.area_3d * 1e300, rtol=1e-12)
    assert not fd.flipped.any() and not fd.degenerate.any()


def test_face_distortion_refuses_what_distortion_refuses():
    v, f = grid(2, 2)
    with pytest.raises(arappp.MeshError, match=r"\(F, 3, 2\)"):
        arappp.face_distortion(v, f, np.zeros((len(f), 2)))
    with pytest.raises(arappp.MeshError) as info:
        arappp.face_distortion(v, f + 100, np.zeros((len(f), 3, 2)))
    assert info.value.kind == "IndexOutOfRange"


def test_the_tools_are_documented_typed_and_keyword_only():
    stub = (Path(arappp.__file__).parent / "_arappp.pyi").read_text()
    for name in ("read_mesh", "read_off_polygons", "read_seams", "cut_along_seams", "uv_islands", "face_distortion"):
        assert f"def {name}(" in stub
    for fn in (arappp.read_mesh, arappp.read_off, arappp.read_seams, arappp.cut_along_seams, arappp.uv_islands,
               arappp.face_distortion):
        assert fn.__doc__ and len(fn.__doc__) > 150 and fn.__name__ in arappp.__all__
        positional = ("path", "vertices", "faces", "uv", "seams")
        assert all(p.kind is p.KEYWORD_ONLY for p in inspect.signature(fn).parameters.values() if p.name not in positional)
