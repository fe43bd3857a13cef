"""Fixtures of the tests of the Python package alone (no bpy): generated meshes and the shared ones."""

from pathlib import Path

import pytest

from meshes import grid, height_field, read_mesh, require_shared_meshes, sphere


@pytest.fixture(scope="session")
def shared_meshes() -> Path:
    """``../shared/meshes`` beside the repository; skips the test when absent."""
    return require_shared_meshes()


@pytest.fixture(scope="session")
def shared_mesh(shared_meshes):
    """Factory: ``shared_mesh("nefertiti.off")`` -> (V, F); skips when that file is absent."""

    def load(name: str):
        path = shared_meshes / name
        if not path.is_file():
            pytest.skip(f"shared mesh {path} not found")
        return read_mesh(path)

    return load


@pytest.fixture(scope="session")
def flat_grid():
    """An irregular planar 12 × 10 grid: every good map of it is an isometry."""
    return grid(12, 10, jitter=0.3, seed=1)


@pytest.fixture(scope="session")
def bump():
    """A curved 24 × 24 height field (1152 faces): the everyday test mesh."""
    return height_field(24, 24)


@pytest.fixture(scope="session")
def large_bump():
    """A 200 × 200 height field (80k faces): long enough to watch other threads run."""
    return height_field(200, 200, jitter=0.2, seed=3)


@pytest.fixture(scope="session")
def closed_sphere():
    """A closed genus-0 sphere (128 faces): no boundary, must be cut to unwrap."""
    return sphere(2)
