"""Test meshes every test can build (a fresh clone has no ../shared) and the reference metrics they are
checked against; the path to the shared meshes and the one way to skip when they are absent.

Generated meshes are plain numpy (V, 3) float64 / (F, 3) int64 arrays,
counter-clockwise seen from +z (or from outside), so every test file, with or
without bpy, can use them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
SHARED_MESHES = REPO_ROOT.parent / "shared" / "meshes"


def grid(nx: int, ny: int, *, jitter: float = 0.0, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A unit square split into nx × ny cells, two triangles each.

    ``jitter`` moves interior vertices by up to that fraction of a cell, so
    the triangulation is irregular (no symmetry to hide a bug behind).
    """
    xs, ys = np.meshgrid(np.linspace(0.0, 1.0, nx + 1), np.linspace(0.0, 1.0, ny + 1))
    v = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    if jitter:
        rng = np.random.default_rng(seed)
        interior = (xs.ravel() > 0) & (xs.ravel() < 1) & (ys.ravel() > 0) & (ys.ravel() < 1)
        step = np.array([1.0 / nx, 1.0 / ny])
        v[interior, :2] += rng.uniform(-jitter, jitter, (interior.sum(), 2)) * step
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    a = (j * (nx + 1) + i).ravel()
    b, c, d = a + 1, a + nx + 1, a + nx + 2
    f = np.concatenate([np.column_stack([a, b, c]), np.column_stack([b, d, c])])
    return v, f.astype(np.int64)


def height_field(nx: int, ny: int, *, amplitude: float = 0.3, jitter: float = 0.25, seed: int = 0):
    """A grid lifted into a smooth Gaussian bump: curved, disk topology."""
    v, f = grid(nx, ny, jitter=jitter, seed=seed)
    r2 = (v[:, 0] - 0.5) ** 2 + (v[:, 1] - 0.45) ** 2
    v[:, 2] = amplitude * np.exp(-r2 / 0.08)
    return v, f


def l_shaped_disk(n: int = 20, *, jitter: float = 0.3, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A planar L-shaped disk (a jittered n × n grid without its upper-right quarter) on a tilted
    plane in 3D, every vertex used: a non-convex planar disk for the ARAP baseline."""
    v, f = grid(n, n, jitter=jitter, seed=seed)
    centre = v[f].mean(axis=1)
    f = f[~((centre[:, 0] > 0.5) & (centre[:, 1] > 0.5))]
    used, f = np.unique(f, return_inverse=True)
    f = f.reshape(-1, 3)
    e1 = np.array([1.0, 0.4, -0.3]) / np.linalg.norm([1.0, 0.4, -0.3])
    t = np.array([0.2, 1.0, 0.7])
    e2 = t - (t @ e1) * e1
    e2 /= np.linalg.norm(e2)
    xy = v[used, :2]
    return np.array([0.5, -1.0, 2.0]) + xy[:, :1] * e1 + xy[:, 1:] * e2, f.astype(np.int64)


def octahedron() -> tuple[np.ndarray, np.ndarray]:
    """A closed genus-0 surface, faces counter-clockwise seen from outside."""
    v = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)
    f = np.array(
        [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]],
        dtype=np.int64,
    )
    return v, f


def sphere(subdivisions: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """An octahedron subdivided and projected to the unit sphere (closed)."""
    v, f = octahedron()
    verts = [tuple(p) for p in v]
    faces = [tuple(t) for t in f]
    for _ in range(subdivisions):
        mid: dict[tuple[int, int], int] = {}

        def midpoint(a: int, b: int) -> int:
            key = (min(a, b), max(a, b))
            if key not in mid:
                p = (np.array(verts[a]) + np.array(verts[b])) / 2
                verts.append(tuple(p / np.linalg.norm(p)))
                mid[key] = len(verts) - 1
            return mid[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = midpoint(a, b), midpoint(b, c), midpoint(c, a)
            new += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
        faces = new
    return np.array(verts, dtype=np.float64), np.array(faces, dtype=np.int64)


def read_mesh(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """OFF or OBJ (triangles, or polygons fanned) as (V, 3) float64, (F, 3) int64: the binding's
    reader, which is the core's."""
    import arappp

    return arappp.read_mesh(path)


def grid_with_hole(n: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """An n × n height field with the faces of its middle cells removed: two boundary loops."""
    v, f = height_field(n, n, amplitude=0.2)
    cell = np.arange(len(f)) % (n * n)  # grid() lists the two triangles of cell k at k and k + n²
    i, j = cell % n, cell // n
    lo, hi = n // 3, n - n // 3
    hole = (i >= lo) & (i < hi) & (j >= lo) & (j < hi)
    return v, f[~hole]


# ---- an independent implementation of the paper's §3.2 metrics -------------


def corner_angles(p: np.ndarray) -> np.ndarray:
    """(F, 3) interior angles of triangles p (F, 3, D), D = 2 or 3."""
    out = np.empty(p.shape[:2])
    for c in range(3):
        e1 = p[:, (c + 1) % 3] - p[:, c]
        e2 = p[:, (c + 2) % 3] - p[:, c]
        if p.shape[2] == 3:
            s = np.linalg.norm(np.cross(e1, e2), axis=1)
        else:
            s = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        out[:, c] = np.arctan2(s, np.einsum("ij,ij->i", e1, e2))
    return out


def reference_metrics(v: np.ndarray, f: np.ndarray, uv: np.ndarray) -> dict:
    """Paper §3.2 for a map without degenerate UV faces.

    * Dist_angle = 1/(3F) Σ_j Σ_i |θ_ji − φ_ji|.
    * Dist_area = Σ_j |area(T_j)/Σ area(T) − area(T*_j)/Σ area(T*)|.
    * L²(T) = sqrt((σ1² + σ2²)/2) with σ the singular values of the Jacobian
      of the affine map from the UV triangle to the 3D triangle (Sander et
      al. 2001: stretch of the texture-to-surface map);
      L²(S) = sqrt(ΣA*/ΣA) · sqrt(Σ L²(T)² A(T) / ΣA).
    """
    x = v[f]  # (F, 3, 3)
    q = uv  # (F, 3, 2)
    theta, phi = corner_angles(x), corner_angles(q)
    a3 = 0.5 * np.linalg.norm(np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), axis=1)
    d1, d2 = q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]
    a2_signed = 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    a2 = np.abs(a2_signed)
    # J (3×2) with J [d1 d2] = [x1−x0 x2−x0]; σ1² + σ2² = ‖J‖²_F.
    du = np.stack([d1, d2], axis=2)  # (F, 2, 2), columns d1, d2
    dx = np.stack([x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]], axis=2)  # (F, 3, 2)
    jac = dx @ np.linalg.inv(du)
    l2t_sq = 0.5 * np.sum(jac**2, axis=(1, 2))
    sv = np.linalg.svd(jac, compute_uv=False)  # the same, through the SVD the paper names
    np.testing.assert_allclose(l2t_sq, 0.5 * (sv[:, 0] ** 2 + sv[:, 1] ** 2), rtol=1e-9)
    return {
        "angle": np.abs(theta - phi).sum() / (3 * len(f)),
        "area": np.abs(a3 / a3.sum() - a2 / a2.sum()).sum(),
        "l2_stretch": np.sqrt(a2.sum() / a3.sum()) * np.sqrt((l2t_sq * a3).sum() / a3.sum()),
        "flipped": int((a2_signed < 0).sum()),
        "degenerate": 0,
    }


def assert_metrics_match(got: dict, want: dict, rtol: float = 1e-9) -> None:
    # arappp.distortion adds the overlap counts to the §3.2 metrics an unwrap reports.
    assert set(got) - {"uv_islands", "overlapping_islands"} == {"angle", "area", "l2_stretch", "flipped", "degenerate"}
    for key in ("angle", "area", "l2_stretch"):
        assert got[key] == pytest.approx(want[key], rel=rtol, abs=1e-12), key
    assert got["flipped"] == want["flipped"]
    assert got["degenerate"] == want["degenerate"]


def require_shared_meshes() -> Path:
    """``../shared/meshes`` beside the repository; skips the calling test, saying where it looked, when absent."""
    if not SHARED_MESHES.is_dir():
        pytest.skip(f"shared meshes not found at {SHARED_MESHES} (a plain clone has no ../shared)")
    return SHARED_MESHES
