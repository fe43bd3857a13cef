"""Round trips on the shared meshes (skipped when ../shared is absent)."""

from __future__ import annotations

import numpy as np
import pytest

import arappp
from meshes import assert_metrics_match, reference_metrics


def test_nefertiti_round_trip(shared_mesh, tmp_path):
    v, f = shared_mesh("nefertiti.off")
    r = arappp.unwrap(v, f)
    assert r.uv.shape == (562, 3, 2) and np.isfinite(r.uv).all()
    assert r.ok and r.metrics["flipped"] == 0 and r.metrics["degenerate"] == 0
    assert_metrics_match(r.metrics, reference_metrics(v, f, r.uv))
    # The sanity figures of docs/DESIGN.md, "Paper readings" (angle / area / L2 about 0.055 / 0.059 / 1.03):
    # far from them means a bug somewhere between the core and here.
    assert 0.02 < r.metrics["angle"] < 0.1
    assert 0.02 < r.metrics["area"] < 0.1
    assert 1.0 <= r.metrics["l2_stretch"] < 1.08
    # Iterating improves on the initial shape-preserving map in area.
    assert r.metrics["area"] < r.history[0]["area"]

    # Round trip through a file, the way the UVs leave the program: write an
    # OBJ with per-corner vt, read it back, measure it again.
    path = tmp_path / "nefertiti.obj"
    with path.open("w") as out:
        out.writelines(f"v {x} {y} {z}\n" for x, y, z in v)
        out.writelines(f"vt {s!r} {t!r}\n" for s, t in r.uv.reshape(-1, 2))
        out.writelines(
            f"f {a + 1}/{3 * k + 1} {b + 1}/{3 * k + 2} {c + 1}/{3 * k + 3}\n" for k, (a, b, c) in enumerate(f)
        )
    vt = np.array([[float(x) for x in ln.split()[1:]] for ln in path.read_text().splitlines() if ln.startswith("vt ")])
    measured = dict(arappp.distortion(v, f, vt.reshape(-1, 3, 2)))
    assert (measured.pop("uv_islands"), measured.pop("overlapping_islands")) == (1, 0)
    assert measured == r.metrics


@pytest.mark.parametrize("name", ["three_peaks.off", "bump-domain.obj", "camel_b.obj"])
def test_disk_meshes_round_trip(shared_mesh, name):
    """Flip counts are the core's to test; here: every corner gets a finite UV
    and the figures returned are those of the UVs returned."""
    v, f = shared_mesh(name)
    r = arappp.unwrap(v, f)
    assert r.ok and np.isfinite(r.uv).all() and r.uv.shape == (len(f), 3, 2)
    assert_metrics_match(r.metrics, reference_metrics(v, f, r.uv), rtol=1e-8)


def test_closed_blob_with_seams(shared_mesh, shared_meshes):
    v, f = shared_mesh("blob-closed.off")
    seams = arappp.read_seams(shared_meshes / "blob.selection.txt")
    with pytest.raises(arappp.MeshError, match="auto_cut"):
        arappp.unwrap(v, f)
    r = arappp.unwrap(v, f, seams=seams)
    assert r.ok and len(r.islands) == 1 and np.isfinite(r.uv).all()
