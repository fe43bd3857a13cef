"""Array inputs: any float/int dtype, any memory layout, read in place when
they already have the core's layout."""

from __future__ import annotations

import numpy as np
import pytest

import arappp
from meshes import height_field


@pytest.fixture(scope="module")
def mesh():
    v, f = height_field(14, 12)
    # Coordinates exactly representable in float32, so a float32 copy is the
    # same mesh and must give the same UVs to the last bit.
    return v.astype(np.float32).astype(np.float64), f


@pytest.fixture(scope="module")
def reference(mesh):
    v, f = mesh
    return arappp.unwrap(v, f.astype(np.uint32)).uv


def same(result, reference):
    np.testing.assert_allclose(result.uv, reference, rtol=0, atol=1e-12)


def test_reference_is_a_real_map(reference):
    assert reference.shape[1:] == (3, 2) and np.isfinite(reference).all()
    assert np.ptp(reference, axis=(0, 1)).min() > 0.5


@pytest.mark.parametrize("dtype", [np.float32, np.float64, ">f8"], ids=str)
def test_vertex_dtypes(mesh, reference, dtype):
    v, f = mesh
    same(arappp.unwrap(v.astype(dtype), f), reference)


def test_integer_vertices(mesh):
    v, f = mesh
    vi = np.round(v * 1000)
    same(arappp.unwrap(vi.astype(np.int32), f), arappp.unwrap(vi, f).uv)


@pytest.mark.parametrize("dtype", [np.int64, np.int32, np.int16, np.uint16, np.uint32, np.uint64, ">i8"], ids=str)
def test_face_dtypes(mesh, reference, dtype):
    v, f = mesh
    same(arappp.unwrap(v, f.astype(dtype)), reference)


def test_python_lists(mesh, reference):
    v, f = mesh
    same(arappp.unwrap(v.tolist(), f.tolist()), reference)


def test_non_contiguous_views(mesh, reference):
    v, f = mesh
    wide_v = np.zeros((len(v), 6))
    wide_v[:, ::2] = v
    wide_f = np.zeros((len(f) * 2, 3), dtype=np.int64)
    wide_f[::2] = f
    assert not wide_v[:, ::2].flags.c_contiguous and not wide_f[::2].flags.c_contiguous
    same(arappp.unwrap(wide_v[:, ::2], wide_f[::2]), reference)


def test_fortran_order(mesh, reference):
    v, f = mesh
    same(arappp.unwrap(np.asfortranarray(v), np.asfortranarray(f)), reference)


def test_inputs_are_not_modified(mesh):
    v, f = mesh
    v0, f0 = v.copy(), f.copy()
    arappp.unwrap(v, f)
    assert np.array_equal(v, v0) and np.array_equal(f, f0)


def test_core_layout_is_passed_without_copy(mesh):
    """C-contiguous float64 vertices and uint32 faces reach the native module
    as the caller's own arrays (the native side then views them in place)."""
    v, f = mesh
    f32 = np.ascontiguousarray(f, dtype=np.uint32)
    assert arappp._vertices(v) is v
    assert arappp._indices(f32, "faces", 3) is f32
    # ...and anything else is converted, never reinterpreted.
    assert arappp._vertices(v.astype(np.float32)).dtype == np.float64
    assert arappp._indices(f, "faces", 3).dtype == np.int64


def test_distortion_accepts_any_layout(mesh, reference):
    v, f = mesh
    want = arappp.distortion(v, f, reference)
    assert arappp.distortion(v.astype(np.float32), f.astype(np.int32), reference.astype(np.float32)) == pytest.approx(
        want, rel=1e-5
    )
    wide = np.zeros(reference.shape[:2] + (4,))
    wide[..., ::2] = reference
    assert arappp.distortion(v, f, wide[..., ::2]) == want


def test_seams_any_int_dtype(mesh):
    v, f = mesh
    nx = 14
    # The interior grid line x = 7 from bottom to top, cutting the bump in two.
    column = np.arange(13) * (nx + 1) + 7
    seams = np.column_stack([column[:-1], column[1:]])
    results = [arappp.unwrap(v, f, seams=seams.astype(dtype)) for dtype in (np.int64, np.uint32, np.int16)]
    assert all(len(r.islands) == 2 for r in results)
    for r in results[1:]:
        same(r, results[0].uv)
