"""Fixtures of the tests that drive Blender (the bpy module): each test body runs in a fresh bpy process
(``blender_helpers.run_in_blender``), so what is shared here is only what the parent process needs."""

from pathlib import Path

import pytest

from meshes import require_shared_meshes


@pytest.fixture(scope="session")
def shared_meshes() -> Path:
    """``../shared/meshes`` beside the repository; skips the test when absent."""
    return require_shared_meshes()
