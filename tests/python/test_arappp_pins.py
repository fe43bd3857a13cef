"""Pins never make an island fail: they are held exactly, the map is flip-free whenever they allow
it, and pins that force flips (mirrored against the surface) are reported, not failed."""

from __future__ import annotations

import numpy as np
import pytest

import arappp
from meshes import grid_with_hole, height_field


def signed_areas(uv: np.ndarray) -> np.ndarray:
    d1, d2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    return d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]


def assert_pins_held(result, f, pins):
    for vertex, uv in pins.items():
        at = result.uv[f == vertex]
        assert len(at) > 0
        # Exactly: the pin is the user's UV, to the bit.
        assert (at == np.asarray(uv, dtype=np.float64)).all(), (vertex, at[:2], uv)


@pytest.fixture(scope="module")
def field_and_map():
    """A 64 × 64 height field (8192 faces) and its default unwrap, per vertex."""
    v, f = height_field(64, 64)
    base = arappp.unwrap(v, f)
    uv = np.zeros((len(v), 2))
    uv[f.ravel()] = base.uv.reshape(-1, 2)
    return v, f, uv


def pins_from(uv, vertices, *, scale_u=1.1, offsets=0.1, seed=1, mirror=False):
    """Pins at the unwrap's own UVs, u scaled, each moved by up to ``offsets``; ``mirror`` flips u."""
    rng = np.random.default_rng(seed)
    pins = {}
    for p in vertices:
        du, dv = rng.uniform(-offsets, offsets, 2)
        u = -uv[p, 0] if mirror else uv[p, 0]
        pins[int(p)] = (float(u * scale_u + du), float(uv[p, 1] + dv))
    return pins


def test_three_pins_the_way_the_surface_lies_are_flip_free(field_and_map):
    v, f, uv = field_and_map
    n = 65
    pins = pins_from(uv, [0, n * n // 2 + 32, n * n - 1])
    result = arappp.unwrap(v, f, pins=pins)  # on_island_error="raise": nothing may fail
    assert result.ok
    assert_pins_held(result, f, pins)
    assert result.metrics["flipped"] == 0 and result.metrics["degenerate"] == 0
    assert (signed_areas(result.uv) > 0).all()
    assert result.islands[0].pin_flips == 0 and result.pin_flips == 0


@pytest.mark.parametrize("seed", [2, 3])
def test_many_pins_off_the_start_map_are_reached_without_a_fold(field_and_map, seed):
    # Eight pins, each off where the start map's best affine fit puts it: setting them folds the
    # start, so they must be moved there.
    v, f, uv = field_and_map
    rng = np.random.default_rng(seed)
    picks = rng.choice(len(v), 8, replace=False)
    pins = pins_from(uv, picks, scale_u=1.05, offsets=0.05, seed=seed)
    result = arappp.unwrap(v, f, pins=pins)
    assert result.ok
    assert_pins_held(result, f, pins)
    assert result.metrics["flipped"] == 0 and (signed_areas(result.uv) > 0).all()
    assert result.pin_flips == 0


def test_mirrored_pins_are_held_and_the_forced_flips_reported(field_and_map):
    # The three corners of one face pinned at their own UVs mirrored in u: every map that holds
    # them flips that face, so no flip-free map exists.
    v, f, uv = field_and_map
    pins = {int(p): (float(-uv[p, 0]), float(uv[p, 1])) for p in f[2000]}
    result = arappp.unwrap(v, f, pins=pins)  # must not raise: the island is never failed for its pins
    assert result.ok
    assert_pins_held(result, f, pins)
    island = result.islands[0]
    flipped = int((signed_areas(result.uv) < 0).sum())
    assert flipped >= 1 and signed_areas(result.uv[2000:2001])[0] < 0
    assert island.pin_flips == island.metrics["flipped"] == flipped
    assert result.pin_flips == flipped


def test_pins_on_an_island_with_a_hole_are_held():
    # §4.5 flattens an island with holes as it is but cannot hold pins: the island is cut open
    # between its holes (the cut comes back in auto_seams) instead of failing.
    v, f = grid_with_hole(16)
    free = arappp.unwrap(v, f)
    assert free.islands[0].boundaries == 2 and len(free.islands[0].auto_seams) == 0
    uv = np.zeros((len(v), 2))
    uv[f.ravel()] = free.uv.reshape(-1, 2)
    corners = [0, 16, 17 * 17 - 1]
    pins = {p: (float(1.1 * uv[p, 0]), float(uv[p, 1])) for p in corners}
    result = arappp.unwrap(v, f, pins=pins)
    assert result.ok
    island = result.islands[0]
    assert len(island.auto_seams) > 0 and island.pin_flips == 0
    assert_pins_held(result, f, pins)
    assert result.metrics["flipped"] == 0 and (signed_areas(result.uv) > 0).all()
