"""ARAP++ against Blender's own unwraps, measured by one metrics code.

Claim: with default options, the add-on's operator gives lower area distortion than Blender 5.0's
ANGLE_BASED and CONFORMAL unwraps on the same mesh, and no flipped face. Every mesh runs in a fresh bpy
process (blender_helpers.run_in_blender); the three unwraps run on one bpy mesh built from the same
vertex and face arrays, and their per-corner UVs go through uv_measure.measure (arappp.distortion).
MINIMUM_STRETCH is left out: the claim is not about it, and it is the slow one (tens of seconds on
face.obj).
"""

import sys

import numpy as np
import pytest

from blender_helpers import REPO, SHARED_MESHES, run_in_blender

sys.path.insert(0, str(REPO / "blender_scripts"))
import mesh_sets as ms  # noqa: E402
import uv_measure as uvm  # noqa: E402

# Measured: bump-domain.obj is planar (z = 0 everywhere). ANGLE_BASED, CONFORMAL and ARAP++ all
# reproduce the plane; what is left is the rounding of Blender's float32 UV storage: area 1.46e-6
# (ANGLE_BASED), 1.49e-6 (CONFORMAL), 2.31e-6 (ARAP++ operator; arappp.unwrap itself gives 5e-12 in
# float64). "Strictly lower" is then a comparison of rounding noise, which ARAP++ loses.
# test_planar_mesh_is_reproduced holds ARAP++ to the real claim on this mesh.
BUMP_DOMAIN_XFAIL = pytest.mark.xfail(strict=True, reason=(
    "planar mesh, a tie at float32 UV rounding: area ANGLE_BASED 1.46e-6, CONFORMAL 1.49e-6, ARAP++ "
    "operator 2.31e-6 (arappp.unwrap alone 5e-12)"))
DISK_MESHES = ["nefertiti.off", "three_peaks.off", "mushroom.off", "camel_b.obj",
               pytest.param("bump-domain.obj", marks=BUMP_DOMAIN_XFAIL),
               "camelhead.off", "face.obj", "blob.off"]
MULTI_BOUNDARY_MESHES = ["pig.off", "head.off", "holes.off", "lion.off"]
GENERATED = ["gen_bumps", "gen_peak", "gen_holes"]

BODY = """
import sys
sys.path.insert(0, {scripts!r})
import numpy as np
import arappp
import mesh_sets as ms
import unwrap_methods as um
import uv_measure as uvm
um.ensure_operator()
from blender_helpers import emit
name = {name!r}
if name.startswith("gen_"):
    mesh = next(m for m in ms.generated_meshes() if m.name == name)
else:
    path = ms.SHARED_MESHES / name
    V, F = arappp.read_mesh(path)
    mesh = ms.Mesh(path.stem, V, F)
um.clear_scene()
ob = um.bpy_object(mesh.name, mesh.V, mesh.F)
out = dict(faces=len(mesh.F), boundary_loops=mesh.boundary_loops)
for method in ("ANGLE_BASED", "CONFORMAL"):
    uv, _ = um.blender_unwrap(ob, mesh.F, method)
    out[method] = uvm.measure(mesh.V, mesh.F, uv)
uv, _, summary = um.addon_unwrap(ob, mesh.F)
out["ARAPPP"] = uvm.measure(mesh.V, mesh.F, uv)
out["status"] = summary["status"]
out["failed"] = summary.get("failed")
emit(out)
"""


def unwrap_three(name, tmp_path):
    res, _ = run_in_blender(BODY.format(scripts=str(REPO / "blender_scripts"), name=name), tmp_path, timeout=300)
    return res


def check_claim(res, name):
    a, ab, cf = res["ARAPPP"], res["ANGLE_BASED"], res["CONFORMAL"]
    assert res["status"] == ["FINISHED"] and not res["failed"], res
    assert a["finite"], name
    assert a["flipped"] == 0, "{}: ARAP++ flipped {} faces".format(name, a["flipped"])
    assert a["area"] < ab["area"], "{}: ARAP++ area {:.4f} >= ANGLE_BASED {:.4f}".format(name, a["area"], ab["area"])
    assert a["area"] < cf["area"], "{}: ARAP++ area {:.4f} >= CONFORMAL {:.4f}".format(name, a["area"], cf["area"])


needs_shared = pytest.mark.skipif(not SHARED_MESHES.is_dir(), reason="../shared/meshes not found")


@needs_shared
@pytest.mark.parametrize("name", DISK_MESHES)
def test_disk_mesh_area_beats_blender(name, tmp_path):
    res = unwrap_three(name, tmp_path)
    assert res["boundary_loops"] == 1, "{} is expected to be a disk".format(name)
    check_claim(res, name)


@needs_shared
@pytest.mark.parametrize("name", MULTI_BOUNDARY_MESHES)
def test_multi_boundary_mesh_area_beats_blender(name, tmp_path):
    res = unwrap_three(name, tmp_path)
    assert res["boundary_loops"] > 1, "{} is expected to have holes".format(name)
    check_claim(res, name)


@pytest.mark.parametrize("name", GENERATED)
def test_generated_mesh_area_beats_blender(name, tmp_path):
    res = unwrap_three(name, tmp_path)
    assert res["boundary_loops"] == (3 if name == "gen_holes" else 1)
    check_claim(res, name)


@needs_shared
def test_planar_mesh_is_reproduced(tmp_path):
    # On a plane the best map is the plane itself; ARAP++ must get there, to float32 storage in Blender.
    res = unwrap_three("bump-domain.obj", tmp_path)
    assert res["ARAPPP"]["area"] < 1e-5 and res["ARAPPP"]["angle"] < 1e-5, res["ARAPPP"]
    assert res["ARAPPP"]["flipped"] == 0
    import arappp
    V, F = arappp.read_mesh(SHARED_MESHES / "bump-domain.obj")
    m = arappp.unwrap(V, F).metrics
    assert m["area"] < 1e-9 and m["angle"] < 1e-9, m


@needs_shared
# The comparison's approach-1 rows once came back with 186 (pig), 30 (head) and 33 (lion) flipped faces
# under the default no_flip=True; the README promises none.
def test_no_flip_guarantee_holds_for_approach_1():
    import arappp
    flipped = {}
    for name in ("pig.off", "head.off", "holes.off", "lion.off"):
        V, F = arappp.read_mesh(SHARED_MESHES / name)
        flipped[name] = arappp.unwrap(V, F, holes="lscm_init").metrics["flipped"]
    assert not any(flipped.values()), flipped


# ---- the measuring code itself (no bpy) ------------------------------------------------------------

def test_measure_ignores_island_scale_and_placement():
    # Packers scale and move islands differently; measure() must not see that.
    V, F = ms.heightfield(12, "bumps")
    half = len(F) // 2
    Vd = np.concatenate([V, V + [3.0, 0, 0]])
    Fd = np.concatenate([F, F + len(V)])
    uv = np.concatenate([V[F][:, :, :2], V[F][:, :, :2]])
    moved = uv.copy()
    moved[len(F):] = moved[len(F):] * 0.1 + [5.0, 5.0]
    a, b = uvm.measure(Vd, Fd, uv), uvm.measure(Vd, Fd, moved)
    assert a["islands"] == b["islands"] == 2
    for key in ("angle", "area", "l2_stretch"):
        assert a[key] == pytest.approx(b[key], rel=1e-9, abs=1e-12)
    assert half > 0


def test_chart_flips_tells_mirrored_charts_from_folds():
    V, F = ms.heightfield(8, "bumps")
    uv = V[F][:, :, :2].copy()
    mirrored = uv.copy()
    mirrored[:, :, 0] *= -1.0  # a reflection of the whole chart: every face reversed, no fold
    c = uvm.chart_flips(V, F, mirrored)
    assert c == dict(charts=1, mirrored_charts=1, folds=0, charts_with_folds=0, raw_flipped=len(F))
    folded = uv.copy()
    # Drag one interior vertex (in all its corners, so the chart stays connected) past its neighbours.
    v = 3 * 8 + 3
    folded[F == v] = uv[F == v + 2][0] + [0.3, 0.0]
    c = uvm.chart_flips(V, F, folded)
    assert c["charts"] == 1 and c["mirrored_charts"] == 0
    assert 0 < c["folds"] == c["raw_flipped"] < len(F) // 2


@needs_shared
def test_the_baselines_cut_opens_blob_closed_to_a_disk():
    import arappp
    V, F = arappp.read_mesh(SHARED_MESHES / "blob-closed.off")
    seams = arappp.read_seams(SHARED_MESHES / "blob.selection.txt")
    cut = arappp.cut_along_seams(F, seams, vertex_count=len(V))
    Fc = cut.faces
    assert ms.boundary_loop_count(Fc) == 1
    e = np.unique(np.sort(np.concatenate([Fc[:, [0, 1]], Fc[:, [1, 2]], Fc[:, [2, 0]]]), axis=1), axis=0)
    assert cut.vertex_count - len(e) + len(Fc) == 1  # Euler characteristic of a disk
    assert np.array_equal(cut.original_vertex[Fc], F)
