"""The add-on's bulk (numpy) mesh reading against the element-by-element BMesh reference.

``mesh_io.read_mesh`` reads an edit mesh through ``update_from_editmode`` + ``to_mesh`` and
foreach_get; ``read_mesh_bmesh`` reads the same fields from BMesh elements. They must agree on a
mesh edited in Edit Mode (elements deleted and added, hidden, deselected, seams, pins, a non-basis
shape key active, modifiers), and the operator must leave bpy.data as it found it.
"""

import pytest

from blender_helpers import run_in_blender

pytest.importorskip("bpy", reason="bpy (Blender as a Python module) is not installed")
pytest.importorskip("arappp", reason="the arappp binding is not installed (make develop)")


def test_bulk_read_matches_bmesh_reference(tmp_path):
    res, _out = run_in_blender("""
import bpy, bmesh
import numpy as np
from blender_helpers import *
load_source_addon()
import arap_pp_uv.mesh_io as core
import arap_pp_uv.unwrap as run

bpy.ops.mesh.primitive_grid_add(x_subdivisions=7, y_subdivisions=7)
ob = bpy.context.object
ob.shape_key_add(name="Basis")
key = ob.shape_key_add(name="Lifted")
ob.modifiers.new("Mirror", 'MIRROR')
ob.modifiers.new("Subsurf", 'SUBSURF')
ob.active_shape_key_index = 1
bpy.ops.object.mode_set(mode='EDIT')
bm = bmesh.from_edit_mesh(ob.data)
bm.faces.ensure_lookup_table()
bmesh.ops.delete(bm, geom=[bm.faces[4], bm.faces[20]], context='FACES_ONLY')
a, b, c, d = (bm.verts.new(p) for p in ((5, 5, 0), (6, 5, 0), (6, 6, 0.5), (5, 6, 0)))
bm.faces.new((a, b, c, d))
bm.faces.ensure_lookup_table()
bm.edges.ensure_lookup_table()
bm.verts.ensure_lookup_table()
for v in list(bm.verts)[::3]:
    v.co.z += 0.25          # on the active (non-basis) shape key
bm.faces[7].hide = True
bm.faces[9].select = False
for e in list(bm.edges)[10:40:3]:
    e.seam = True
uvl = bm.loops.layers.uv.active
for f in list(bm.faces)[::5]:
    l = f.loops[1]
    l[uvl].pin_uv = True
    l[uvl].uv = (0.125 * f.index, 0.5)
bmesh.update_edit_mesh(ob.data)
bpy.context.view_layer.update()

bm = bmesh.from_edit_mesh(ob.data)
n_meshes = len(bpy.data.meshes)
bulk = core.read_mesh(ob, bm)
ref = core.read_mesh_bmesh(bm)
diff = []
for name in ("n_verts", "n_edges", "n_faces", "n_corners", "n_selected"):
    if getattr(bulk, name) != getattr(ref, name):
        diff.append(name)
for name in ("co", "face_start", "face_len", "face_of_corner", "corner_vert", "corner_edge",
             "edge_verts", "seam", "selected", "pin", "pin_uv"):
    x, y = getattr(bulk, name), getattr(ref, name)
    if (x is None) != (y is None) or (x is not None and not np.array_equal(x, y)):
        diff.append(name)

# Stale loop indices must not change the triangulation's corners.
core.bmesh_triangles(bm, bulk)
good = bulk.tri_corners.copy()
for f in bm.faces:
    for l in f.loops:
        l.index = 7
core.bmesh_triangles(bm, bulk)
stale_ok = bool(np.array_equal(good, bulk.tri_corners))

from island_reference import face_islands_reference
islands = core.collect_islands(bulk, ob.name)
islands_ref = core.collect_islands(ref, ob.name)
walk = face_islands_reference(ref.face_start, ref.corner_edge, ref.n_edges, ref.selected, ref.seam)
same_islands = ([i.faces.tolist() for i in islands] == [i.faces.tolist() for i in islands_ref] == walk)

status = sorted(bpy.ops.uv.arappp_unwrap(pack_islands=False))
emit(dict(diff=diff, stale_ok=stale_ok, same_islands=same_islands, n_islands=len(islands),
          pins=int(ref.pin.sum()) if ref.pin is not None else 0, status=status,
          meshes_added=len(bpy.data.meshes) - n_meshes,
          n_shape=len(ob.data.shape_keys.key_blocks)))
""", tmp_path)
    assert res["diff"] == [], res
    assert res["pins"] > 0
    assert res["stale_ok"]
    assert res["same_islands"] and res["n_islands"] >= 1
    assert res["status"] == ["FINISHED"]
    # A temporary mesh in bpy.data would make the next undo a global one (reloading every object).
    assert res["meshes_added"] == 0
    assert res["n_shape"] == 2


def test_triangles_and_written_uvs_without_bmesh_match_bmesh(tmp_path):
    """Triangles and quads are triangulated from the snapshot (``read_mesh``), n-gons by BMesh;
    both must be BMesh's own ``calc_loop_triangles``, quads that flip their diagonal included. And
    the UVs ``write_uvs`` says it wrote must be what the mesh then holds."""
    res, _out = run_in_blender("""
import bpy, bmesh
import numpy as np
import arappp
from blender_helpers import *
load_source_addon()
import arap_pp_uv.mesh_io as core
import arap_pp_uv.unwrap as run

rng = np.random.default_rng(5)
n = 14
verts = [(i + rng.uniform(-0.3, 0.3), j + rng.uniform(-0.3, 0.3), rng.uniform(-0.6, 0.6))
         for j in range(n + 1) for i in range(n + 1)]
vid = lambda i, j: j * (n + 1) + i
quads = [(vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)) for j in range(n) for i in range(n)]
# Concave quads whose 0-2 diagonal runs outside them (corner 1 moved into triangle 0 2 3) make
# BMesh split them on 1-3 instead.
for j in range(1, n - 1, 3):
    for i in range(1, n - 1, 3):
        a, b, c, d = quads[j * n + i]
        verts[b] = tuple((verts[a][t] + verts[c][t] + verts[d][t]) / 3 for t in range(3))
tris = [(q[0], q[1], q[2]) for q in quads[::5]] + [(q[0], q[2], q[3]) for q in quads[::5]]
quads = [q for k, q in enumerate(quads) if k % 5] + tris

results = {}
all_tris = [(q[0], q[1], q[2]) for q in quads if len(q) == 4] + [(q[0], q[2], q[3]) for q in quads if len(q) == 4]
for name, faces in (("quads", quads), ("triangles", all_tris),
                    ("ngon", quads + [(vid(0, n), vid(n, n), len(verts), len(verts) + 1, len(verts) + 2)])):
    vs = verts + [(n * 0.6, n + 1.5, 0), (n * 0.5, n + 0.4, 0.2), (n * 0.3, n + 1.5, 0)]
    me = bpy.data.meshes.new(name)
    me.from_pydata(vs, [], faces)
    me.validate()
    me.uv_layers.new(name="UVMap")
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    enter_edit([ob])
    bm = bmesh.from_edit_mesh(ob.data)
    bulk = core.read_mesh(ob, bm)
    from_snapshot = bulk.tri_corners is not None
    snap = None if bulk.tri_corners is None else (bulk.tri_corners.copy(), bulk.tri_start.copy())
    core.bmesh_triangles(bm, bulk)
    ref = (bulk.tri_corners, bulk.tri_start)
    same = snap is None or (np.array_equal(snap[0], ref[0]) and np.array_equal(snap[1], ref[1]))
    lens = np.diff(bulk.face_start)
    # A quad split on 1-3 has (0, 1, 3) for its first triangle, instead of (0, 1, 2).
    quad_tri = ref[1][:-1][lens == 4]
    flips = int(np.count_nonzero(ref[0][quad_tri, 2] == bulk.face_start[:-1][lens == 4] + 3))

    islands = core.collect_islands(bulk, ob.name)
    uv_layer = bm.loops.layers.uv.active
    run.solve_mesh(arappp, bulk, islands, dict(max_iterations=2))
    ok = [isl for isl in islands if isl.error is None]
    for isl in ok:
        isl.uv += rng.uniform(-1e-3, 1e-3, isl.uv.shape)  # not float32-exact values
    wrote = core.write_uvs(ok, bm, uv_layer, bulk)
    bmesh.update_edit_mesh(ob.data)
    held = core.read_uvs(ob, bm, uv_layer)
    corners = np.concatenate([isl.corners for isl in ok])
    results[name] = dict(from_snapshot=from_snapshot, same=bool(same), flips=flips, ok=len(ok),
                         islands=len(islands),
                         wrote_exact=wrote is not None and bool(np.array_equal(wrote[corners], held[corners])))
    bpy.ops.object.mode_set(mode='OBJECT')
emit(results)
""", tmp_path)
    quads, tris, ngon = res["quads"], res["triangles"], res["ngon"]
    assert quads["from_snapshot"] and tris["from_snapshot"] and not ngon["from_snapshot"]
    assert quads["same"] and tris["same"]
    assert quads["flips"] > 0, res
    for r in (quads, tris, ngon):
        assert r["ok"] >= 1 and r["wrote_exact"], res
