"""Issue 27 on real/ogre.obj (45 parts; the largest an open island of 51,988 faces with 8 boundary
loops, on which the Tutte/Floater start collapses in floating point): every island unwraps with 0
flipped faces, and the largest one's area distortion is at or below Blender's MINIMUM_STRETCH on the
same cut, measured in the same run; in the operator too. A few minutes: the island's flip-free
polish from the conditioned start is the costliest solve of the suite."""


import pytest

from blender_helpers import REPO, SHARED_MESHES, run_in_blender

pytest.importorskip("bpy", reason="bpy (Blender as a Python module) is not installed")
pytest.importorskip("arappp", reason="the arappp binding is not installed (make develop)")

OGRE = SHARED_MESHES / "real" / "ogre.obj"

BODY = """
import sys
sys.path.insert(0, {scripts!r})
import numpy as np
import arappp
import unwrap_methods as um
from blender_helpers import emit
V, F = arappp.read_mesh({path!r})
r = arappp.unwrap(V, F, auto_cut=True, on_island_error="keep")
big = max(r.islands, key=lambda i: i.face_count)
fi = np.asarray(big.faces)
out = dict(islands=len(r.islands), failed=[str(i.error) for i in r.islands if not i.ok],
           flipped=int(arappp.distortion(V, F, r.uv)["flipped"]), largest_faces=int(len(fi)),
           largest=dict(arappp.distortion(V, F[fi], r.uv[fi])))
seams = np.concatenate([np.asarray(i.auto_seams).reshape(-1, 2) for i in r.islands]).astype(np.int64)
um.ensure_operator()
um.clear_scene()
ob = um.bpy_object("ogre", V, F, seams)
uv, _ = um.blender_unwrap(ob, F, "MINIMUM_STRETCH")
out["MINIMUM_STRETCH"] = dict(arappp.distortion(V, F[fi], uv[fi]))
um.clear_scene()
ob = um.bpy_object("ogre", V, F)
uv, _, summary = um.operator_unwrap(ob, F, auto_cut=True)
out["operator"] = dict(status=summary["status"], failed=summary.get("failed"),
                       flipped=int(arappp.distortion(V, F, uv)["flipped"]),
                       largest=dict(arappp.distortion(V, F[fi], uv[fi])))
emit(out)
"""


def test_every_ogre_island_is_flip_free_and_beats_minimum_stretch(tmp_path):
    if not OGRE.exists():
        pytest.skip("shared mesh {} not found (expected ../shared/meshes/ next to the repo)".format(OGRE))
    res, _ = run_in_blender(BODY.format(scripts=str(REPO / "blender_scripts"), path=str(OGRE)), tmp_path,
                            timeout=900)
    assert res["islands"] == 45 and res["failed"] == [], res["failed"]
    assert res["flipped"] == 0
    assert res["largest_faces"] == 51988
    assert res["largest"]["flipped"] == 0 and res["largest"]["degenerate"] == 0
    assert res["largest"]["area"] <= res["MINIMUM_STRETCH"]["area"], (res["largest"], res["MINIMUM_STRETCH"])
    op = res["operator"]
    assert op["status"] == ["FINISHED"] and not op["failed"], op
    assert op["flipped"] == 0
    assert op["largest"]["area"] <= res["MINIMUM_STRETCH"]["area"], (op["largest"], res["MINIMUM_STRETCH"])


