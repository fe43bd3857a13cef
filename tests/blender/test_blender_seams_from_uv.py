"""The operator's "Seams from UV Islands" option: an asset's seams, kept only in its UVs, come back as
marked edges (through Blender's own Seams from Islands) before the unwrap."""

import pytest

from blender_helpers import OPERATOR_PRELUDE, run_in_blender

pytest.importorskip("bpy", reason="bpy (Blender as a Python module) is not installed")
pytest.importorskip("arappp", reason="the arappp binding is not installed (make develop)")

PRELUDE = OPERATOR_PRELUDE


@pytest.mark.parametrize("sync", [True, False], ids=["uv_sync_on", "uv_sync_off"])
def test_option_marks_the_uv_island_boundaries_then_unwraps(tmp_path, sync):
    res, _ = run_in_blender(PRELUDE + """
bpy.context.scene.tool_settings.use_uv_select_sync = {sync}
ob, seams = cube_with_uv_islands()
enter_edit([ob])
if not {sync}:
    # Faces selected, their UVs not: the option must not depend on the user's UV selection.
    bpy.ops.uv.select_all(action='DESELECT')
plain = None
try:
    plain = sorted(bpy.ops.uv.arappp_unwrap(seams_from_uv=False))
except RuntimeError as ex:
    plain = str(ex)
plain_failed = len(runs.last["failed"])
status = sorted(bpy.ops.uv.arappp_unwrap(seams_from_uv=True))
bpy.ops.object.mode_set(mode='OBJECT')
def on_cube_edge(v):
    return sum(abs(abs(c) - 1.0) < 1e-6 for c in v.co) >= 2
me = ob.data
marked = {{e.index for e in me.edges if e.use_seam}}
expected = {{e.index for e in me.edges if all(on_cube_edge(me.vertices[i]) for i in e.vertices)}}
emit(dict(seams=seams, plain_failed=plain_failed, status=status, same=marked == expected, n=len(marked),
          summary=runs.last, flipped=flipped_and_finite(ob)[0], uv_islands=uv_island_count(ob)))
""".format(sync=sync), tmp_path)
    assert res["seams"] == 36 and res["plain_failed"] == 1, "without the option the closed cube fails"
    assert res["status"] == ["FINISHED"]
    assert res["same"] and res["n"] == 36, "exactly the cube's edges, where the UV map was split"
    assert res["summary"]["islands"] == 6 and res["summary"]["failed"] == []
    assert res["flipped"] == 0 and res["uv_islands"] == 6


def test_option_on_a_mesh_without_uv_map_changes_nothing(tmp_path):
    res, out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_cube_add()
ob = bpy.context.object
ob.data.uv_layers.remove(ob.data.uv_layers[0])
enter_edit([ob])
try:
    bpy.ops.uv.arappp_unwrap(seams_from_uv=True)
    error = None
except RuntimeError as ex:
    error = str(ex)
bpy.ops.object.mode_set(mode='OBJECT')
emit(dict(error=error, uv_maps=len(ob.data.uv_layers), seams=sum(e.use_seam for e in ob.data.edges),
          summary=runs.last))
""", tmp_path)
    assert res["error"] and 'no UV map to take seams from on "Cube"' in res["error"], res
    assert "nothing was changed" in res["error"]
    assert res["uv_maps"] == 0 and res["seams"] == 0 and res["summary"] is None



def test_option_covers_every_object_in_edit_mode(tmp_path):
    res, _ = run_in_blender(PRELUDE + """
a, _ = cube_with_uv_islands("A")
b, _ = cube_with_uv_islands("B")
b.location.x = 5
enter_edit([a, b])
status = sorted(bpy.ops.uv.arappp_unwrap(seams_from_uv=True))
bpy.ops.object.mode_set(mode='OBJECT')
emit(dict(status=status, seams=[sum(e.use_seam for e in o.data.edges) for o in (a, b)],
          islands=runs.last["islands"], failed=runs.last["failed"]))
""", tmp_path)
    assert res == dict(status=["FINISHED"], seams=[36, 36], islands=12, failed=[])
