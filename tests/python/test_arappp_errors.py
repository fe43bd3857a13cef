"""Bad input raises arappp.MeshError (a ValueError) whose message names the
element at fault; nothing crashes, nothing comes back as NaN."""

from __future__ import annotations

import re

import numpy as np
import pytest

import arappp
from meshes import grid

# unwrap validates per island (after cutting at seams); lscm and arap take one
# disk and validate it whole, through the same core checks.
ALL_METHODS = [arappp.unwrap, arappp.lscm, arappp.arap]


def small():
    """3 × 3 grid: 16 vertices, 18 faces; faces 0 = (0, 1, 4) and 9 = (1, 5, 4) share edge (1, 4)."""
    return grid(3, 3)


def with_nan(value):
    v, f = small()
    v = v.copy()
    v[5, 1] = value
    return v, f


def raises_mesh_error(fn, v, f, pattern, kind, **kwargs):
    with pytest.raises(arappp.MeshError, match=pattern) as info:
        fn(v, f, **kwargs)
    assert isinstance(info.value, ValueError)
    assert info.value.kind == kind
    return info.value


@pytest.mark.parametrize("fn", ALL_METHODS, ids=lambda fn: fn.__name__)
class TestEveryMethod:
    def test_empty(self, fn):
        raises_mesh_error(fn, np.zeros((0, 3)), np.zeros((0, 3), np.int64), r"empty \(0 vertices, 0 faces\)", "Empty")
        raises_mesh_error(fn, [], [], "empty", "Empty")

    def test_faces_without_vertices(self, fn):
        raises_mesh_error(fn, np.zeros((0, 3)), [[0, 1, 2]], "face 0 refers to vertex 0", "IndexOutOfRange")

    @pytest.mark.parametrize("bad", [16, 99, -1, 2**40], ids=["V", "99", "negative", "2^40"])
    def test_index_out_of_range(self, fn, bad):
        v, f = small()
        f = np.vstack([f, [[0, bad, 2]]])
        raises_mesh_error(
            fn, v, f, f"face 18 refers to vertex {bad}, but the mesh has only 16 vertices", "IndexOutOfRange"
        )

    def test_index_out_of_range_uint32(self, fn):
        v, f = small()
        f = np.vstack([f, [[0, 20, 2]]]).astype(np.uint32)  # the zero-copy path: checked by the core
        raises_mesh_error(fn, v, f, "face 18 refers to vertex 20", "IndexOutOfRange")

    @pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf], ids=["nan", "inf", "-inf"])
    def test_non_finite_coordinate(self, fn, value):
        v, f = with_nan(value)
        raises_mesh_error(fn, v, f, "vertex 5 has a non-finite coordinate", "NonFiniteCoordinate")

    def test_inconsistent_orientation(self, fn):
        v, f = small()
        f = f.copy()
        f[3] = f[3, ::-1]
        raises_mesh_error(
            fn, v, f, r"faces 3 and 9 have inconsistent orientation across edge \(4, 5\)",
            "InconsistentOrientation",
        )

    def test_repeated_vertex(self, fn):
        v, f = small()
        raises_mesh_error(fn, v, np.vstack([f, [[0, 0, 1]]]), "face 18 uses vertex 0 twice", "RepeatedVertexInFace")

    def test_shape_errors(self, fn):
        v, f = small()
        raises_mesh_error(fn, v[:, :2], f, r"vertices must have shape \(V, 3\), got \(16, 2\)", "InvalidInput")
        raises_mesh_error(fn, v.ravel(), f, r"vertices must have shape \(V, 3\), got \(48,\)", "InvalidInput")
        raises_mesh_error(fn, v, f[:, :2], r"faces must have shape \(N, 3\), got \(18, 2\)", "InvalidInput")
        raises_mesh_error(fn, v, f[None], r"faces must have shape \(N, 3\)", "InvalidInput")
        raises_mesh_error(fn, [[0, 0, 0], [1, 0]], f, "vertices is not an array", "InvalidInput")

    def test_dtype_errors(self, fn):
        v, f = small()
        raises_mesh_error(fn, v, f.astype(np.float64), "faces must be integers, got dtype float64", "InvalidInput")
        raises_mesh_error(fn, v, f.astype(bool), "faces must be integers", "InvalidInput")
        raises_mesh_error(fn, v.astype(str), f, "vertices must be numbers", "InvalidInput")


@pytest.mark.parametrize("fn", [arappp.lscm, arappp.arap], ids=lambda fn: fn.__name__)
class TestWholeMeshValidation:
    """lscm and arap hand the mesh to the core's topology check as it is."""

    def test_non_manifold_edge(self, fn):
        v, f = small()
        v = np.vstack([v, [[0.2, 0.2, 0.5]]])
        raises_mesh_error(
            fn, v, np.vstack([f, [[1, 4, 16]]]), r"edge \(1, 4\) is non-manifold: it is shared by 3 faces",
            "NonManifoldEdge",
        )

    def test_closed_mesh(self, fn, closed_sphere):
        raises_mesh_error(fn, *closed_sphere, "the mesh is closed", "ClosedMesh")

    def test_two_components(self, fn):
        v, f = grid(2, 2)
        raises_mesh_error(
            fn, np.vstack([v, v + [3, 0, 0]]), np.vstack([f, f + len(v)]), "2 connected components",
            "MultipleComponents",
        )


class TestUnwrapIslands:
    def test_closed_mesh_names_the_island(self, closed_sphere):
        err = raises_mesh_error(
            arappp.unwrap, *closed_sphere, r"island 0 \(128 faces\) could not be unwrapped: .*auto_cut", "ClosedIsland"
        )
        assert err.island == 0
        assert isinstance(err.result, arappp.Unwrap)  # the partial result travels with the error

    def test_keep_returns_the_failure_without_nan(self, closed_sphere):
        v, f = closed_sphere
        result = arappp.unwrap(v, f, on_island_error="keep")
        (island,) = result.islands
        assert not result.ok and result.failed_islands == [island]
        assert island.error_kind == "ClosedIsland" and "not a disk" in island.error
        assert island.metrics is None
        assert np.all(result.uv == 0.0)  # failed islands are left at (0, 0), never NaN

    def test_one_bad_island_does_not_block_the_others(self, closed_sphere):
        vs, fs = closed_sphere
        vg, fg = grid(5, 5)
        v = np.vstack([vg, vs + [3, 0, 0]])
        f = np.vstack([fg, fs + len(vg)])
        result = arappp.unwrap(v, f, on_island_error="keep")
        good, bad = result.islands
        assert good.ok and good.face_count == len(fg)
        assert bad.error_kind == "ClosedIsland" and bad.face_count == len(fs)
        assert np.isfinite(result.uv).all()
        assert np.ptp(result.uv[: len(fg)], axis=(0, 1)).min() > 0.5  # the good island really got UVs
        with pytest.raises(arappp.MeshError, match=r"island 1 \(128 faces\)"):
            arappp.unwrap(v, f)

    def test_every_island_failed_has_no_metrics(self, closed_sphere):
        result = arappp.unwrap(*closed_sphere, on_island_error="keep")
        assert not any(i.ok for i in result.islands)
        # No figure rather than zeros, which would read as a perfect map.
        assert result.metrics is None
        assert result.unwrapped_faces == 0
        assert "metrics=None" in repr(result)

    def test_partial_failure_counts_the_faces_measured(self, closed_sphere):
        vs, fs = closed_sphere
        vg, fg = grid(5, 5)
        result = arappp.unwrap(np.vstack([vg, vs + [3, 0, 0]]), np.vstack([fg, fs + len(vg)]), on_island_error="keep")
        assert result.unwrapped_faces == len(fg)
        measured = dict(arappp.distortion(vg, fg, result.uv[: len(fg)]))
        assert (measured.pop("uv_islands"), measured.pop("overlapping_islands")) == (1, 0)
        assert result.metrics == measured

    def test_seam_that_is_not_an_edge(self):
        v, f = small()
        raises_mesh_error(arappp.unwrap, v, f, seams=[[0, 15]], pattern=r"seam \(0, 15\) is not an edge", kind="SeamNotAnEdge")

    def test_negative_seam(self):
        v, f = small()
        raises_mesh_error(arappp.unwrap, v, f, seams=[[0, -1]], pattern="seam 0 refers to vertex -1", kind="InvalidInput")

    @pytest.mark.parametrize(
        "pins, pattern, kind",
        [
            ({10**6: (0, 0)}, r"pin 0 \(vertex 1000000, uv \[0.0, 0.0\]\) is invalid: the mesh has only 16", "InvalidPin"),
            ({3: (0, 0), -1: (0, 0)}, r"pin 1 \(vertex -1, .*\) is invalid: not a vertex id", "InvalidInput"),
            ({0: (np.nan, 0)}, "pin 0 .* is invalid: the UV is not finite", "InvalidPin"),
            ({0: (1, 2, 3)}, r"pin values must be \(u, v\) pairs", "InvalidInput"),
            ({"a": (0, 0)}, "pin key 'a' is not a vertex id", "InvalidInput"),
            ([(0, 0)], "pins must be a mapping", "InvalidInput"),
        ],
    )
    def test_bad_pins(self, pins, pattern, kind):
        v, f = small()
        raises_mesh_error(arappp.unwrap, v, f, pins=pins, pattern=pattern, kind=kind)

    def test_seam_shape(self):
        v, f = small()
        raises_mesh_error(arappp.unwrap, v, f, seams=[0, 1, 2], pattern=r"seams must have shape \(N, 2\)", kind="InvalidInput")

    def test_non_manifold_edge_is_opened(self):
        """Documented core behaviour (cut.rs): unwrap opens a non-manifold edge
        like a seam, as Blender does, instead of rejecting the mesh."""
        v, f = small()
        v = np.vstack([v, [[0.2, 0.2, 0.5]]])
        result = arappp.unwrap(v, np.vstack([f, [[1, 4, 16]]]))
        assert result.ok and len(result.islands) >= 2
        assert np.isfinite(result.uv).all()


class TestOptions:
    @pytest.mark.parametrize(
        "kwargs, pattern",
        [
            ({"weights": "nope"}, r'unknown weights "nope"; expected one of \["uniform"'),
            ({"fitting": "rigid"}, 'unknown fitting "rigid"'),
            ({"global_system": "cg"}, 'unknown global system "cg"'),
            ({"holes": "fill"}, 'unknown holes "fill"'),
            ({"initial_map": "tutte"}, 'unknown initial map "tutte"'),
            ({"tolerance": -1.0}, "tolerance must be finite and >= 0"),
            ({"tolerance": float("nan")}, "tolerance must be finite and >= 0"),
            ({"stretch_theta": float("inf")}, "stretch_theta must be finite"),
        ],
    )
    def test_core_rejects(self, kwargs, pattern):
        v, f = small()
        raises_mesh_error(arappp.unwrap, v, f, pattern=pattern, kind="InvalidOption", **kwargs)

    @pytest.mark.parametrize(
        "kwargs, pattern",
        [
            ({"max_iterations": -1}, "max_iterations must be an integer >= 0, got -1"),
            ({"max_iterations": 2.5}, "max_iterations must be an integer"),
            ({"max_restarts": True}, "max_restarts must be an integer"),
            ({"fixed_vertex": -3}, "fixed_vertex must be a vertex id, got -3"),
            ({"on_island_error": "ignore"}, "on_island_error must be 'raise' or 'keep'"),
        ],
    )
    def test_binding_rejects(self, kwargs, pattern):
        v, f = small()
        raises_mesh_error(arappp.unwrap, v, f, pattern=re.escape(pattern), kind="InvalidInput", **kwargs)

    def test_options_are_keyword_only(self):
        v, f = small()
        with pytest.raises(TypeError):
            arappp.unwrap(v, f, None)  # type: ignore[misc]

    def test_lscm_pins(self):
        v, f = small()
        raises_mesh_error(arappp.lscm, v, f, pins={0: (0, 0)}, pattern="exactly two pins or none, got 1", kind="InvalidInput")
        raises_mesh_error(arappp.lscm, v, f, pins=[(0, 0)], pattern="pins must be a mapping", kind="InvalidInput")

    def test_arap_fixed_vertex(self):
        v, f = small()
        raises_mesh_error(arappp.arap, v, f, fixed_vertex=99, pattern="fixed vertex 99", kind="InvalidFixedVertex")


class TestDistortion:
    def test_shape_mismatch(self):
        v, f = small()
        uv = v[:, :2][f]
        raises_mesh_error(arappp.distortion, v, f, uv=uv[:-1], pattern="18 faces but 17 UV triangles", kind="ShapeMismatch")
        raises_mesh_error(arappp.distortion, v, f, uv=v[:-1, :2], pattern="16 vertices but 15 UVs", kind="ShapeMismatch")
        raises_mesh_error(arappp.distortion, v, f, uv=uv[:, :2], pattern=r"uv must have shape \(F, 3, 2\) or \(V, 2\)", kind="InvalidInput")

    def test_index_out_of_range(self):
        v, f = small()
        f = np.vstack([f, [[0, 1, 30]]])
        raises_mesh_error(arappp.distortion, v, f, uv=np.zeros((19, 3, 2)), pattern="face 18 refers to vertex 30", kind="IndexOutOfRange")
        raises_mesh_error(arappp.distortion, v, f, uv=np.zeros((16, 2)), pattern="face 18 refers to vertex 30", kind="IndexOutOfRange")


# The one-disk baselines refuse a duplicate by name; unwrap sets it apart (TestLocalDefects).
@pytest.mark.parametrize("fn", [arappp.lscm, arappp.arap], ids=lambda fn: fn.__name__)
@pytest.mark.parametrize("rotate", [False, True], ids=["same", "rotated"])
def test_duplicate_face_in_a_baseline(fn, rotate):
    v, f = small()
    dup = f[4:5, [1, 2, 0]] if rotate else f[4:5]
    raises_mesh_error(fn, v, np.vstack([f, dup]), "faces 4 and 18 are duplicates", "DuplicateFace")


class TestLocalDefects:
    """A defect local to a few faces costs at most those faces' island, never the mesh."""

    @pytest.mark.parametrize("reverse", [False, True], ids=["same", "reversed"])
    @pytest.mark.parametrize("face", [0, 37], ids=["boundary", "interior"])
    def test_duplicate_face_is_set_apart_and_named(self, face, reverse):
        v, f = grid(8, 8, jitter=0.2)
        v[:, 2] = 0.3 * np.sin(3 * v[:, 0]) * v[:, 1]  # curved, so the unwrap has work to do
        n = len(f)
        copy = f[face, [0, 2, 1]] if reverse else f[face, [1, 2, 0]]
        rest = np.delete(f, face, axis=0)
        for no_flip in (False, True):
            reference = arappp.unwrap(v, rest, no_flip=no_flip)
            result = arappp.unwrap(v, np.vstack([f, copy]), no_flip=no_flip)  # on_island_error="raise": nothing fails
            assert result.ok
            assert [g.tolist() for g in result.duplicate_faces] == [[face, n]]
            # The other faces: bit for bit the unwrap without the pair.
            others = np.delete(result.uv, [face, n], axis=0)
            assert np.array_equal(others, reference.uv)
            for mine, other in ((face, n), (n, face)):
                (island,) = [i for i in result.islands if i.faces.tolist() == [mine]]
                assert island.duplicate_of.tolist() == [other]
                assert island.metrics["angle"] < 1e-12 and island.metrics["flipped"] == 0
            assert result.unwrapped_faces == n + 1

    def test_face_repeating_a_vertex_fails_alone(self):
        v, f = small()
        result = arappp.unwrap(v, np.vstack([f, [[0, 0, 1]]]), on_island_error="keep")
        (bad,) = result.failed_islands
        assert bad.faces.tolist() == [18] and bad.error_kind == "RepeatedVertexInFace"
        assert "face 18 uses vertex 0 twice" in bad.error
        assert np.array_equal(result.uv[:18], arappp.unwrap(v, f).uv)

    def test_non_finite_vertex_fails_only_the_faces_around_it(self):
        v, f = grid(6, 6)
        bad = 9  # interior: six faces around it
        around = np.flatnonzero((f == bad).any(axis=1))
        reference = arappp.unwrap(v, np.delete(f, around, axis=0))
        v = v.copy()
        v[bad, 2] = np.nan
        result = arappp.unwrap(v, f, on_island_error="keep")
        (failed,) = result.failed_islands
        assert failed.faces.tolist() == around.tolist() and failed.error_kind == "NonFiniteCoordinate"
        assert "vertex 9 has a non-finite coordinate" in failed.error
        assert np.array_equal(np.delete(result.uv, around, axis=0), reference.uv)
        assert result.unwrapped_faces == len(f) - len(around)


class TestTypedFields:
    """``err.kind``, ``err.face`` and ``err.vertex`` come from the core's error variant, not its text."""

    def test_an_out_of_range_index_names_its_face(self):
        v, f = small()
        f = f.copy()
        f[7, 2] = 99
        err = raises_mesh_error(arappp.lscm, v, f, pattern="face 7", kind="IndexOutOfRange")
        assert (err.face, err.vertex) == (7, None)

    def test_a_non_finite_coordinate_names_its_vertex(self):
        v, f = with_nan(np.nan)
        err = raises_mesh_error(arappp.lscm, v, f, pattern="vertex 5", kind="NonFiniteCoordinate")
        assert (err.face, err.vertex) == (None, 5)

    def test_a_seam_that_is_not_an_edge_names_its_first_vertex(self):
        v, f = small()
        err = raises_mesh_error(arappp.unwrap, v, f, seams=[[0, 15]], pattern="not an edge", kind="SeamNotAnEdge")
        assert (err.face, err.vertex) == (None, 0)

    def test_input_the_core_never_sees_names_no_element(self):
        err = raises_mesh_error(arappp.unwrap, np.zeros((3, 2)), [[0, 1, 2]], pattern="shape", kind="InvalidInput")
        assert (err.face, err.vertex) == (None, None)


class TestCallerIds:
    """``vertex_ids``, ``face_ids`` and ``face_island`` rename what an island's error names, in its
    typed fields and in its text (how the Blender add-on gets Blender's indices back)."""

    def test_a_failed_island_names_the_callers_vertex_face_and_island(self):
        v, f = small()
        v = v.copy()
        v[5, 1] = np.nan  # the faces around vertex 5 fail together
        vertex_ids = np.arange(len(v)) + 100
        face_ids = np.arange(len(f)) + 1000
        result = arappp.unwrap(v, f, on_island_error="keep", vertex_ids=vertex_ids, face_ids=face_ids,
                               face_island=np.full(len(f), 7))
        failed = result.failed_islands
        assert len(failed) == 1
        island = failed[0]
        assert island.error_kind == "NonFiniteCoordinate"
        assert island.error_vertex == 105 and island.error_face is None
        assert "vertex 105 has a non-finite coordinate" in island.error

    def test_a_closed_island_is_named_by_the_callers_island_number(self):
        from meshes import sphere

        v, f = sphere(2)
        plain = arappp.unwrap(v, f, on_island_error="keep").islands[0]
        named = arappp.unwrap(v, f, on_island_error="keep", face_island=np.full(len(f), 4)).islands[0]
        assert plain.error.startswith("island 0 is not a disk")
        assert named.error.startswith("island 4 is not a disk")

    def test_a_repeated_vertex_names_the_callers_face_and_vertex(self):
        v, f = small()
        f = f.copy()
        f[3] = [f[3][0], f[3][0], f[3][2]]
        err = raises_mesh_error(arappp.unwrap, v, f, pattern="face 1003 uses vertex", kind="RepeatedVertexInFace",
                                vertex_ids=np.arange(len(v)) + 100, face_ids=np.arange(len(f)) + 1000)
        assert (err.face, err.vertex) == (1003, f[3][0] + 100)

    def test_ids_are_checked(self):
        v, f = small()
        raises_mesh_error(arappp.unwrap, v, f, pattern="vertex_ids", kind="InvalidInput", vertex_ids=[-1])
