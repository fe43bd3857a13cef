"""The operator's Auto Seams: a closed mesh becomes charts that are flip-free and overlap-free after
Blender's packer, with the cuts marked as seams, pins held, and no polygon split between charts."""

import pytest

from blender_helpers import OPERATOR_PRELUDE, SHARED_MESHES, run_in_blender

pytest.importorskip("bpy", reason="bpy (Blender as a Python module) is not installed")
pytest.importorskip("arappp", reason="the arappp binding is not installed (make develop)")

PRELUDE = OPERATOR_PRELUDE + """
def loop_triangle_uvs(ob):
    me = ob.data
    me.calc_loop_triangles()
    uvl = me.uv_layers.active
    tris = np.array([lt.vertices[:] for lt in me.loop_triangles], dtype=np.int64)
    uv = np.array([[uvl.data[i].uv[:] for i in lt.loops] for lt in me.loop_triangles], dtype=np.float64)
    polys = np.array([lt.polygon_index for lt in me.loop_triangles])
    co = np.array([v.co[:] for v in me.vertices], dtype=np.float64)
    return co, tris, uv, polys

def measured(ob):
    co, tris, uv, polys = loop_triangle_uvs(ob)
    d = arappp.distortion(co, tris, uv)
    islands = arappp.overlaps(tris, uv).face_island
    # A polygon split between charts would have triangles in two UV islands.
    split = sum(len(set(islands[polys == p].tolist())) > 1 for p in np.unique(polys))
    return dict(flipped=int(d["flipped"]), overlapping=int(d["overlapping_islands"]),
                uv_islands=int(d["uv_islands"]), split_polygons=int(split),
                seams=sum(e.use_seam for e in ob.data.edges), finite=bool(np.isfinite(uv).all()))
"""


def test_closed_primitive_with_auto_seams_pins_and_packing(tmp_path):
    res, _ = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_uv_sphere_add(segments=32, ring_count=16)
ob = bpy.context.object
for e in ob.data.edges:
    e.use_seam = False
enter_edit([ob])
try:
    plain = sorted(bpy.ops.uv.arappp_unwrap(auto_seams=False, auto_cut=False))
except RuntimeError as ex:
    plain = "error"
plain_failed = len(runs.last["failed"]) if runs.last else None
status = sorted(bpy.ops.uv.arappp_unwrap(auto_seams=True, pack_islands=True))
summary = runs.last
bpy.ops.object.mode_set(mode='OBJECT')
first = measured(ob)

# Pin two corners of one vertex's loops at a chosen UV, then unwrap again with Auto Seams.
me = ob.data
uvl = me.uv_layers.active
loops = [l.index for l in me.loops if l.vertex_index == 40]
for li in loops:
    uvl.data[li].uv = (0.25, 0.75)
    uvl.data[li].pin_uv = True
bpy.ops.object.mode_set(mode='EDIT')
status2 = sorted(bpy.ops.uv.arappp_unwrap(auto_seams=True, pack_islands=True))
bpy.ops.object.mode_set(mode='OBJECT')
held = [tuple(round(c, 6) for c in ob.data.uv_layers.active.data[li].uv) for li in loops]
emit(dict(plain_failed=plain_failed, status=status, status2=status2, summary=summary, first=first,
          second=measured(ob), held=held))
""", tmp_path)
    assert res["plain_failed"] == 1, "without Auto Seams or Auto-Cut the closed sphere is refused"
    assert res["status"] == ["FINISHED"] and res["status2"] == ["FINISHED"]
    s = res["summary"]
    assert s["failed"] == [] and s["flipped"] == 0 and s["overlapping"] == 0 and s["charts"] >= 1
    for m in (res["first"], res["second"]):
        assert m["finite"] and m["flipped"] == 0 and m["overlapping"] == 0
        assert m["split_polygons"] == 0
        assert m["seams"] > 0, "the cuts are marked as seams"
    assert res["first"]["uv_islands"] == s["charts"]
    assert {tuple(p) for p in res["held"]} == {(0.25, 0.75)}


@pytest.mark.skipif(not (SHARED_MESHES / "real" / "homer.obj").is_file(),
                    reason=f"shared mesh {SHARED_MESHES / 'real' / 'homer.obj'} not found (a plain clone has no ../shared)")
def test_homer_with_auto_seams(tmp_path):
    res, _ = run_in_blender(PRELUDE + """
bpy.ops.wm.obj_import(filepath={path!r})
ob = bpy.context.selected_objects[0]
enter_edit([ob])
status = sorted(bpy.ops.uv.arappp_unwrap(auto_seams=True, pack_islands=True))
summary = runs.last
bpy.ops.object.mode_set(mode='OBJECT')
emit(dict(status=status, summary=summary, m=measured(ob)))
""".format(path=str(SHARED_MESHES / "real" / "homer.obj")), tmp_path)
    s, m = res["summary"], res["m"]
    assert res["status"] == ["FINISHED"] and s["failed"] == []
    assert m["finite"] and m["flipped"] == 0 and m["overlapping"] == 0 and m["split_polygons"] == 0
    # xatlas makes 124 charts of homer; Auto Seams must stay at a third of that or fewer.
    assert 1 < s["charts"] <= 41 and m["uv_islands"] == s["charts"]


@pytest.mark.skipif(not (SHARED_MESHES / "real" / "cow.obj").is_file(),
                    reason=f"shared mesh {SHARED_MESHES / 'real' / 'cow.obj'} not found (a plain clone has no ../shared)")
def test_auto_cut_mending_keeps_quads_whole(tmp_path):
    """Cow's auto-cut disk overlaps itself, so Auto-Cut splits it into parts; with the mesh joined into
    quads, no part border may run through a quad's diagonal."""
    res, _ = run_in_blender(PRELUDE + """
bpy.ops.wm.obj_import(filepath={path!r})
ob = bpy.context.selected_objects[0]
bpy.context.view_layer.objects.active = ob
bpy.ops.object.mode_set(mode='EDIT')
bpy.ops.mesh.select_all(action='SELECT')
bpy.ops.mesh.tris_convert_to_quads()
bpy.ops.object.mode_set(mode='OBJECT')
quads = sum(len(p.vertices) == 4 for p in ob.data.polygons)
enter_edit([ob])
status = sorted(bpy.ops.uv.arappp_unwrap(auto_cut=True, auto_seams=False, pack_islands=True))
summary = runs.last
bpy.ops.object.mode_set(mode='OBJECT')
emit(dict(status=status, summary=summary, m=measured(ob), quads=quads))
""".format(path=str(SHARED_MESHES / "real" / "cow.obj")), tmp_path)
    s, m = res["summary"], res["m"]
    assert res["quads"] > 1000, "the mesh was joined into quads"
    assert res["status"] == ["FINISHED"] and s["failed"] == []
    # The disk was mended (split into parts), and no quad was split between two of them: a quad whose
    # triangles the core put in two parts gets its corners from both, so it folds and joins them
    # into one UV island that crosses itself.
    assert m["uv_islands"] > 1
    assert m["finite"] and m["flipped"] == 0 and m["overlapping"] == 0 and m["split_polygons"] == 0, (m, s)
