"""The uv.arappp_unwrap operator, registered from addon/ in a fresh bpy per test (see blender_helpers).

The installed-extension path (zip -> package_install_files -> enable -> run) is in
test_blender_extension.py; these tests cover behaviour.
"""

import pytest

from blender_helpers import SHARED_MESHES, run_in_blender

pytest.importorskip("bpy", reason="bpy (Blender as a Python module) is not installed")
pytest.importorskip("arappp", reason="the arappp binding is not installed (make develop)")

# Inside the subprocess: helpers, the add-on from source, and whether the core has no_flip / pins.
PRELUDE = """
import bpy, bmesh, math, sys
from blender_helpers import *
import numpy as np
import arappp
load_source_addon()
runs = record_runs()

def seam_islands(ob):
    # Islands the seams define, computed from the mesh alone (independent of the add-on).
    me = ob.data
    parent = list(range(len(me.polygons)))
    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]; x = parent[x]
        return x
    edge_faces = {}
    for p in me.polygons:
        for ek in p.edge_keys:
            edge_faces.setdefault(ek, []).append(p.index)
    seam = {e.key for e in me.edges if e.use_seam}
    for ek, fs in edge_faces.items():
        if ek not in seam and len(fs) == 2:
            a, b = find(fs[0]), find(fs[1])
            if a != b:
                parent[a] = b
    return len({find(i) for i in range(len(me.polygons))})
"""


def check_flips(res):
    """Zero flipped faces is the contract of the default (no_flip) unwrap."""
    assert res["flipped"] == 0


def test_suzanne_with_seams(tmp_path):
    res, out = run_in_blender(PRELUDE + """
ob = suzanne_with_seams()
expected = seam_islands(ob)
enter_edit([ob])
status = bpy.ops.uv.arappp_unwrap()
bpy.ops.object.mode_set(mode='OBJECT')
flipped, finite = flipped_and_finite(ob)
uvs = [c for f in face_uvs(ob).values() for uv in f for c in uv]
emit(dict(status=sorted(status), flipped=flipped, finite=finite, expected=expected,
          uv_islands=uv_island_count(ob), summary=runs.last,
          lo=min(uvs), hi=max(uvs)))
""", tmp_path)
    assert res["status"] == ["FINISHED"]
    assert res["finite"]
    assert res["summary"]["failed"] == []
    # Seams split islands: as many UV islands as the seams cut the mesh into (Suzanne's count > 1).
    assert res["expected"] > 1
    assert res["uv_islands"] == res["expected"] == res["summary"]["islands"]
    # Packed into the unit tile.
    assert -1e-6 <= res["lo"] and res["hi"] <= 1 + 1e-6
    assert "ARAP++: {} islands, 500 faces".format(res["expected"]) in out
    check_flips(res)


SHARED = [
    ("nefertiti.off", None),
    ("pig.off", None),
    ("blob-closed.off", "blob.selection.txt"),
    ("mushroom.off", None),
]


@pytest.mark.parametrize("name,seams", SHARED, ids=[n for n, _ in SHARED])
def test_shared_meshes(tmp_path, name, seams):
    path = SHARED_MESHES / name
    if not path.exists():
        pytest.skip("shared mesh {} not found (expected ../shared/meshes/ next to the repo)".format(path))
    seam_path = SHARED_MESHES / seams if seams else None
    res, _out = run_in_blender(PRELUDE + """
verts, faces = read_off({path!r})
ob = mesh_object("M", verts, faces)
seam_path = {seam_path!r}
if seam_path:
    ids = [int(x) for x in open(seam_path).read().splitlines()[2].split()]
    pairs = {{frozenset(p) for p in zip(ids[0::2], ids[1::2])}}
    for e in ob.data.edges:
        if frozenset(e.vertices) in pairs:
            e.use_seam = True
enter_edit([ob])
status = bpy.ops.uv.arappp_unwrap()
bpy.ops.object.mode_set(mode='OBJECT')
flipped, finite = flipped_and_finite(ob)
emit(dict(status=sorted(status), flipped=flipped, finite=finite, summary=runs.last,
          faces=len(ob.data.polygons), seams=sum(e.use_seam for e in ob.data.edges)))
""".format(path=str(path), seam_path=str(seam_path) if seam_path else None), tmp_path)
    assert res["status"] == ["FINISHED"]
    assert res["finite"]
    assert res["summary"]["failed"] == [], res["summary"]["failed"]
    assert res["summary"]["faces"] == res["faces"]
    if seams:
        assert res["seams"] > 0
    check_flips(res)


def test_pins_kept(tmp_path):
    res, out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_grid_add(x_subdivisions=8, y_subdivisions=8, size=2.0)
ob = bpy.context.object
# Bend it so the unwrap has work to do.
for v in ob.data.vertices:
    v.co.z = 0.3 * math.sin(2.0 * v.co.x)
bpy.ops.object.mode_set(mode='EDIT')
bpy.ops.mesh.select_all(action='SELECT')
bm = bmesh.from_edit_mesh(ob.data)
corners = sorted(bm.verts, key=lambda v: (v.co.x, v.co.y))
pinned_verts = {corners[0].index: (0.1, 0.2), corners[-1].index: (0.9, 0.7)}
pin_loops(bm, pinned_verts)
bmesh.update_edit_mesh(ob.data)
bpy.ops.object.mode_set(mode='OBJECT')
before = face_uvs(ob)
enter_edit([ob])
status = bpy.ops.uv.arappp_unwrap()
bpy.ops.object.mode_set(mode='OBJECT')
after = face_uvs(ob)
me = ob.data
pin_err = 0.0
pins_flag = True
for p in me.polygons:
    for k, li in enumerate(p.loop_indices):
        vi = me.loops[li].vertex_index
        if vi in pinned_verts:
            u, v = me.uv_layers.active.data[li].uv
            pins_flag = pins_flag and me.uv_layers.active.data[li].pin_uv
            pin_err = max(pin_err, abs(u - pinned_verts[vi][0]), abs(v - pinned_verts[vi][1]))
moved = sum(1 for f in before if before[f] != after[f])
flipped, finite = flipped_and_finite(ob)
emit(dict(status=sorted(status), pin_err=pin_err, pins_flag=pins_flag, moved=moved, faces=len(me.polygons),
          finite=finite, flipped=flipped, summary=runs.last))
""", tmp_path)
    assert res["status"] == ["FINISHED"]
    assert res["finite"]
    assert res["pins_flag"], "pin flags must survive"
    assert res["summary"]["failed"] == [], res
    assert res["pin_err"] < 1e-5
    assert res["moved"] > res["faces"] // 2
    check_flips(res)


def test_undo_restores_old_uvs(tmp_path):
    """Headless, bpy.ops calls from a script push no undo step of their own, so the test pushes the
    steps the UI would push around an UNDO operator, then undoes: the operator's whole change
    (solve, write, pack) must be one edit-mesh step that undo reverts."""
    res, _out = run_in_blender(PRELUDE + """
ob = suzanne_with_seams()
enter_edit([ob])
def cur():
    bm = bmesh.from_edit_mesh(ob.data); uvl = bm.loops.layers.uv.active
    return [tuple(l[uvl].uv) for f in bm.faces for l in f.loops]
before = cur()
bpy.ops.ed.undo_push(message="before ARAP++")
status = bpy.ops.uv.arappp_unwrap()
after = cur()
bpy.ops.ed.undo_push(message="ARAP++")
bpy.ops.ed.undo()
undone = cur()
emit(dict(status=sorted(status), changed=before != after, restored=undone == before))
""", tmp_path)
    assert res["status"] == ["FINISHED"]
    assert res["changed"]
    assert res["restored"]


@pytest.mark.parametrize("sync", [True, False], ids=["uv_sync_on", "uv_sync_off"])
def test_closed_island_warns_and_keeps_old_uvs(tmp_path, sync):
    res, out = run_in_blender(PRELUDE + """
bpy.context.scene.tool_settings.use_uv_select_sync = """ + str(sync) + """
bpy.ops.mesh.primitive_cube_add(location=(0, 0, 0))
cube = bpy.context.object
cube.name = "ClosedCube"
bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=4, location=(5, 0, 0))
grid = bpy.context.object
enter_edit([cube, grid])
# Recognisable old UVs on the cube.
bm = bmesh.from_edit_mesh(cube.data)
uvl = bm.loops.layers.uv.active
for f in bm.faces:
    for k, l in enumerate(f.loops):
        l[uvl].uv = (0.25 + 0.01 * k, 0.5 + 0.001 * f.index)
bmesh.update_edit_mesh(cube.data)
bpy.ops.object.mode_set(mode='OBJECT')
cube_before, grid_before = face_uvs(cube), face_uvs(grid)
enter_edit([cube, grid])
status = bpy.ops.uv.arappp_unwrap()
bpy.ops.object.mode_set(mode='OBJECT')
cube_after, grid_after = face_uvs(cube), face_uvs(grid)
gu = [c for f in grid_after.values() for uv in f for c in uv]
emit(dict(status=sorted(status), cube_same=cube_before == cube_after, grid_changed=grid_before != grid_after,
          summary=runs.last, grid_finite=flipped_and_finite(grid)[1], glo=min(gu), ghi=max(gu)))
""", tmp_path)
    assert res["status"] == ["FINISHED"]
    assert res["cube_same"], "a failed island must keep its old UVs exactly (also through packing)"
    assert res["grid_changed"] and res["grid_finite"]
    # Packed (scaled to fill the tile) in both selection modes, while the cube stayed put.
    assert -1e-6 <= res["glo"] and res["ghi"] <= 1 + 1e-6 and res["ghi"] > 0.9
    assert res["summary"]["failed"] == [["ClosedCube", 6, res["summary"]["failed"][0][2]]]
    warnings = [l for l in out.splitlines() if l.startswith("Warning:") and "ClosedCube" in l]
    assert len(warnings) == 1, out[-3000:]
    assert "6 faces" in warnings[0] and "disk" in warnings[0].lower()


def test_multi_object_and_shared_mesh(tmp_path):
    res, _out = run_in_blender(PRELUDE + """
a = suzanne_with_seams("A")
bpy.ops.mesh.primitive_grid_add(x_subdivisions=6, y_subdivisions=6, location=(4, 0, 0))
b = bpy.context.object
# A linked duplicate: same mesh data, so it must be unwrapped once.
c = a.copy()
c.location.x = -4
bpy.context.scene.collection.objects.link(c)
expected = seam_islands(a) + 1
enter_edit([a, b, c])
in_mode = sorted(o.name for o in bpy.context.objects_in_mode)
unique = len(bpy.context.objects_in_mode_unique_data)
status = bpy.ops.uv.arappp_unwrap()
bpy.ops.object.mode_set(mode='OBJECT')
emit(dict(status=sorted(status), in_mode=in_mode, unique=unique, shared=c.data == a.data, expected=expected, summary=runs.last,
          a=flipped_and_finite(a), b=flipped_and_finite(b),
          faces=len(a.data.polygons) + len(b.data.polygons)))
""", tmp_path)
    assert res["status"] == ["FINISHED"]
    assert res["shared"] and res["unique"] == 2, res["in_mode"]
    assert res["summary"]["islands"] == res["expected"]
    assert res["summary"]["faces"] == res["faces"]
    assert res["a"][1] and res["b"][1]


def test_ngons_concave(tmp_path):
    """A flat mesh with concave n-gons. Each n-gon's UV polygon must have the 3D polygon's corner
    angles (reflex corners stay reflex) and near-uniform edge scale: a wrong loop-to-corner mapping
    or a bad triangulation of the concave faces would break both. (The solver is not exact on
    planar input, ~1-2% length error, hence the tolerances.)"""
    res, _out = run_in_blender(PRELUDE + """
import math as m
# An L-shaped 6-gon, a quad, a rectangle with two extra collinear corners, plus a separate star-shaped 10-gon, all in z=0.
verts = [(0,0,0),(2,0,0),(2,1,0),(1,1,0),(1,2,0),(0,2,0),
         (3,0,0),(3,1,0),(3,2,0),(2,2,0)]
faces = [(0,1,2,3,4,5), (1,6,7,2), (2,7,8,9,4,3)]
star = []
for k in range(10):
    r = 1.0 if k % 2 == 0 else 0.4
    star.append((6.0 + r * m.cos(m.pi * k / 5), 1.0 + r * m.sin(m.pi * k / 5), 0.0))
faces.append(tuple(range(len(verts), len(verts) + 10)))
verts += star
ob = mesh_object("Ngons", verts, faces)
enter_edit([ob])
status = bpy.ops.uv.arappp_unwrap(pack_islands=False)
bpy.ops.object.mode_set(mode='OBJECT')
me = ob.data
uvl = me.uv_layers.active

def corner_angles(pts):
    n = len(pts)
    out = []
    for k in range(n):
        ax, ay = pts[k - 1][0] - pts[k][0], pts[k - 1][1] - pts[k][1]
        bx, by = pts[(k + 1) % n][0] - pts[k][0], pts[(k + 1) % n][1] - pts[k][1]
        # Interior angle of a counter-clockwise polygon, in (0, 2*pi).
        ang = m.atan2(bx * ay - by * ax, ax * bx + ay * by)
        out.append(ang if ang > 0 else ang + 2 * m.pi)
    return out

angle_err = 0.0
spreads = []
reflex = 0
for p in me.polygons:
    idx = list(p.loop_indices)
    p3 = [tuple(me.vertices[me.loops[li].vertex_index].co)[:2] for li in idx]
    p2 = [tuple(uvl.data[li].uv) for li in idx]
    a3, a2 = corner_angles(p3), corner_angles(p2)
    angle_err = max(angle_err, max(abs(x - y) for x, y in zip(a3, a2)))
    reflex += sum(1 for x, y in zip(a3, a2) if x > m.pi and y > m.pi)
    r = [m.dist(p2[k], p2[(k + 1) % len(idx)]) / m.dist(p3[k], p3[(k + 1) % len(idx)]) for k in range(len(idx))]
    spreads.append((max(r) - min(r)) / max(r))
flipped, finite = flipped_and_finite(ob)
emit(dict(status=sorted(status), sizes=[len(p.vertices) for p in me.polygons], finite=finite,
          flipped=flipped, angle_err=angle_err, spread=max(spreads), reflex=reflex,
          summary=runs.last))
""", tmp_path)
    assert res["status"] == ["FINISHED"]
    assert sorted(res["sizes"]) == [4, 6, 6, 10]
    assert res["summary"]["islands"] == 2 and res["summary"]["failed"] == []
    assert res["finite"]
    assert res["flipped"] == 0
    # Reflex corners: 1 (the L) + 5 (the star); the other 6-gon has two straight (180°) corners.
    assert res["reflex"] == 6, res
    assert res["angle_err"] < 0.1, res
    assert res["spread"] < 0.05, res


def test_selection_edge_splits_islands(tmp_path):
    res, _out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_grid_add(x_subdivisions=6, y_subdivisions=6)
ob = bpy.context.object
bpy.ops.object.mode_set(mode='EDIT')
bpy.ops.mesh.select_all(action='DESELECT')
bm = bmesh.from_edit_mesh(ob.data)
# Two bands of faces with an unselected band between them: two islands, unselected faces untouched.
for f in bm.faces:
    x = f.calc_center_median().x
    f.select_set(x < -0.3 or x > 0.3)
bm.select_flush_mode()
bmesh.update_edit_mesh(ob.data)
bm.faces.index_update()
unselected = [f.index for f in bm.faces if not f.select]
bpy.ops.object.mode_set(mode='OBJECT')
before = face_uvs(ob)
bpy.ops.object.mode_set(mode='EDIT')
status = bpy.ops.uv.arappp_unwrap()
bpy.ops.object.mode_set(mode='OBJECT')
after = face_uvs(ob)
emit(dict(status=sorted(status), islands=runs.last["islands"],
          untouched=all(before[i] == after[i] for i in unselected), n_unselected=len(unselected)))
""", tmp_path)
    assert res["status"] == ["FINISHED"]
    assert res["n_unselected"] > 0
    assert res["islands"] == 2
    assert res["untouched"]


def test_creates_uv_map_and_reports_no_selection(tmp_path):
    res, out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_grid_add(x_subdivisions=3, y_subdivisions=3)
ob = bpy.context.object
ob.data.uv_layers.remove(ob.data.uv_layers[0])
n_before = len(ob.data.uv_layers)
bpy.ops.object.mode_set(mode='EDIT')
bpy.ops.mesh.select_all(action='DESELECT')
try:
    r_none = bpy.ops.uv.arappp_unwrap()
except RuntimeError as ex:  # an ERROR report raises when called from a script
    r_none = {'CANCELLED'} if "no selected faces" in str(ex) else {str(ex)}
bpy.ops.mesh.select_all(action='SELECT')
r = bpy.ops.uv.arappp_unwrap()
bpy.ops.object.mode_set(mode='OBJECT')
emit(dict(n_before=n_before, n_after=len(ob.data.uv_layers), active=ob.data.uv_layers.active is not None,
          r_none=sorted(r_none), r=sorted(r), finite=flipped_and_finite(ob)[1]))
""", tmp_path)
    assert res["n_before"] == 0 and res["n_after"] == 1 and res["active"]
    assert res["r_none"] == ["CANCELLED"]
    assert res["r"] == ["FINISHED"] and res["finite"]


def test_menu_entries_draw(tmp_path):
    """Headless Blender has no window, so menus are drawn with a recording layout: every draw
    function of the menus (Blender's and ours) runs for real and must not raise, and the UV > Unwrap
    menu of both editors must end up offering uv.arappp_unwrap."""
    res, _out = run_in_blender(PRELUDE + """
class Props:
    def __init__(self, idname):
        mod, name = idname.split(".")
        self._rna = getattr(getattr(bpy.ops, mod), name).get_rna_type()
    def __setattr__(self, key, value):
        if key != "_rna" and key not in self._rna.properties:
            raise AttributeError("operator has no property " + key)
        object.__setattr__(self, key, value)

class Layout:
    def __init__(self, log):
        self.log = log
        self.operator_context = 'INVOKE_REGION_WIN'
    def operator(self, idname, text="", **kw):
        mod, name = idname.split(".")
        assert hasattr(getattr(bpy.ops, mod), name), idname
        self.log.append((idname, text, self.operator_context))
        return Props(idname)
    def menu_contents(self, menu):
        draw_menu(getattr(bpy.types, menu), self.log)
    def separator(self, *a, **k): pass
    def template_node_operator_asset_menu_items(self, **k): pass
    def menu(self, *a, **k): pass

def draw_menu(cls, log):
    fake = type("FakeMenu", (), {})()
    fake.layout = Layout(log)
    funcs = getattr(cls.draw, "_draw_funcs", [cls.draw])
    for f in funcs:            # directly, so an exception fails the test (Blender's wrapper swallows it)
        f(fake, bpy.context)

ob = suzanne_with_seams()
enter_edit([ob])
logs = {}
for name in ("IMAGE_MT_uvs_unwrap", "VIEW3D_MT_uv_map"):
    log = []
    draw_menu(getattr(bpy.types, name), log)
    logs[name] = [e for e in log if e[0] == "uv.arappp_unwrap"]
emit(dict(logs=logs, label=bpy.types.UV_OT_arappp_unwrap.bl_label,
          tooltip=bpy.ops.uv.arappp_unwrap.get_rna_type().description,
          poll_edit=bpy.ops.uv.arappp_unwrap.poll()))
""", tmp_path)
    for name in ("IMAGE_MT_uvs_unwrap", "VIEW3D_MT_uv_map"):
        assert res["logs"][name] == [["uv.arappp_unwrap", "ARAP++", "INVOKE_REGION_WIN"]], res["logs"]
    assert res["label"] == "ARAP++"
    assert res["tooltip"].startswith("Unwrap the selected faces with ARAP++")
    assert res["poll_edit"] is True


@pytest.mark.parametrize("correct", [True, False], ids=["aspect_on", "aspect_off"])
def test_correct_aspect(tmp_path, correct):
    """A 2:1 image on the material: with Correct Aspect a square face must span half as much U as V."""
    res, _out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=4, size=2.0)
ob = bpy.context.object
mat = bpy.data.materials.new("M")
mat.use_nodes = True
node = mat.node_tree.nodes.new("ShaderNodeTexImage")
node.image = bpy.data.images.new("wide", 200, 100)
mat.node_tree.nodes.active = node
ob.data.materials.append(mat)
enter_edit([ob])
status = bpy.ops.uv.arappp_unwrap(pack_islands=False, correct_aspect=""" + str(correct) + """)
bpy.ops.object.mode_set(mode='OBJECT')
uv = [uv for f in face_uvs(ob).values() for uv in f]
w = max(u for u, v in uv) - min(u for u, v in uv)
h = max(v for u, v in uv) - min(v for u, v in uv)
emit(dict(status=sorted(status), ratio=w / h))
""", tmp_path)
    assert res["status"] == ["FINISHED"]
    # The solver may rotate the square, but a rotated square's bounding box is still square, and
    # after scaling U by 1/2 its width/height is 1/2 whatever the angle. Margins: the solver is ~1% off.
    if correct:
        assert 0.45 < res["ratio"] < 0.55, res
    else:
        assert 0.9 < res["ratio"] < 1.1, res


def test_duplicate_faces_cost_only_themselves_and_are_named(tmp_path):
    """Two triangles on the same three vertices (as some downloaded files have them) must not cost
    the island around them: every island is unwrapped and the warning names the faces."""
    res, out = run_in_blender(PRELUDE + """
verts = [(x * 0.25, y * 0.25, 0.1 * math.sin(x)) for y in range(5) for x in range(5)]
faces = []
for j in range(4):
    for i in range(4):
        a = j * 5 + i
        faces += [(a, a + 1, a + 6), (a, a + 6, a + 5)]
n = len(faces)
faces.append(faces[10])          # an interior face repeated as it is: face n
faces.append(faces[0][::-1])     # a boundary face repeated reversed: face n + 1
me = bpy.data.meshes.new("Dup")
me.from_pydata(verts, [], faces)  # no validate(): it would delete the duplicates
me.update()
ob = bpy.data.objects.new("Dup", me)
bpy.context.scene.collection.objects.link(ob)
enter_edit([ob])
status = bpy.ops.uv.arappp_unwrap()
bpy.ops.object.mode_set(mode='OBJECT')
flipped, finite = flipped_and_finite(ob)
emit(dict(status=sorted(status), n=n, polys=len(ob.data.polygons), finite=finite, flipped=flipped,
          summary=runs.last))
""", tmp_path)
    n = res["n"]
    assert res["polys"] == n + 2, "the test mesh must keep its duplicates"
    assert res["status"] == ["FINISHED"]
    assert res["summary"]["failed"] == [], res["summary"]["failed"]
    assert res["summary"]["faces"] == n + 2 and res["finite"] and res["flipped"] == 0
    assert res["summary"]["duplicates"] == [["Dup", [[0, n + 1], [10, n]]]]
    warnings = [l for l in out.splitlines() if l.startswith("Warning:") and "duplicate" in l]
    assert len(warnings) == 1, out[-3000:]
    assert '"Dup"' in warnings[0]
    assert "faces 0 and {}".format(n + 1) in warnings[0] and "faces 10 and {}".format(n) in warnings[0]


def test_pins_that_force_flips_are_held_and_reported(tmp_path):
    """Pins mirrored against the surface allow no flip-free map: the island is still unwrapped, the
    pins hold, and a warning says how many triangles they force to flip."""
    res, out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_grid_add(x_subdivisions=8, y_subdivisions=8, size=2.0)
ob = bpy.context.object
ob.name = "Mirrored"
for v in ob.data.vertices:
    v.co.z = 0.3 * math.sin(2.0 * v.co.x)
bpy.ops.object.mode_set(mode='EDIT')
bpy.ops.mesh.select_all(action='SELECT')
bm = bmesh.from_edit_mesh(ob.data)
bm.faces.ensure_lookup_table()
# One quad's four corners pinned at their (x, y) mirrored in x: both its triangles must flip.
quad = bm.faces[27]
pinned_verts = {v.index: (0.5 - 0.25 * v.co.x, 0.5 + 0.25 * v.co.y) for v in quad.verts}
pin_loops(bm, pinned_verts)
bmesh.update_edit_mesh(ob.data)
bpy.ops.object.mode_set(mode='OBJECT')
enter_edit([ob])
status = bpy.ops.uv.arappp_unwrap()
bpy.ops.object.mode_set(mode='OBJECT')
me = ob.data
pin_err = 0.0
for p in me.polygons:
    for li in p.loop_indices:
        vi = me.loops[li].vertex_index
        if vi in pinned_verts:
            u, v = me.uv_layers.active.data[li].uv
            pin_err = max(pin_err, abs(u - pinned_verts[vi][0]), abs(v - pinned_verts[vi][1]))
emit(dict(status=sorted(status), pin_err=pin_err, summary=runs.last))
""", tmp_path)
    assert res["status"] == ["FINISHED"]
    assert res["summary"]["failed"] == [], res["summary"]["failed"]
    assert res["pin_err"] < 1e-5
    assert res["summary"]["pin_flips"] >= 2
    assert res["summary"]["flipped"] >= 2
    warnings = [l for l in out.splitlines() if l.startswith("Warning:") and "Mirrored" in l]
    assert len(warnings) == 1, out[-3000:]
    assert "force {} flipped triangles".format(res["summary"]["pin_flips"]) in warnings[0]


def test_one_core_call_per_mesh(tmp_path):
    """Every island of a mesh goes to the core in one ``arappp.unwrap`` call; a failed island costs
    only itself there too, and its warning names it by the add-on's island number and Blender's faces."""
    res, out = run_in_blender(PRELUDE + """
calls = []
plain_unwrap = arappp.unwrap
def counted(vertices, faces, **kw):
    calls.append(len(faces))
    return plain_unwrap(vertices, faces, **kw)
arappp.unwrap = counted

# Mesh 1: a grid cut by two seam columns into three islands, plus a closed cube (no seams, no
# Auto-Cut: it fails). Mesh 2: another grid, whole.
bpy.ops.mesh.primitive_grid_add(x_subdivisions=9, y_subdivisions=5)
grid = bpy.context.object
columns = sorted({round(v.co.x, 5) for v in grid.data.vertices})
cuts = {columns[3], columns[6]}
for e in grid.data.edges:
    xs = [round(grid.data.vertices[v].co.x, 5) for v in e.vertices]
    e.use_seam = xs[0] == xs[1] and xs[0] in cuts
bpy.ops.mesh.primitive_cube_add(location=(4, 0, 0))
cube = bpy.context.object
bpy.ops.object.select_all(action='DESELECT')
grid.select_set(True); cube.select_set(True)
bpy.context.view_layer.objects.active = grid
bpy.ops.object.join()
bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=4, location=(0, 4, 0))
other = bpy.context.object
enter_edit([grid, other])
try:
    status = sorted(bpy.ops.uv.arappp_unwrap())
except RuntimeError as ex:
    status = str(ex)
bpy.ops.object.mode_set(mode='OBJECT')
cube_faces = sorted(p.index for p in grid.data.polygons if p.center.x > 2.5)
emit(dict(status=status, calls=calls, summary=runs.last, cube_first=cube_faces[0], n_cube=len(cube_faces)))
""", tmp_path)
    assert res["status"] == ["FINISHED"], res["status"]
    s = res["summary"]
    # 3 grid islands + the cube in one call, the second grid in another.
    assert len(res["calls"]) == 2, res["calls"]
    assert s["islands"] == 4 and len(s["failed"]) == 1, s
    obj, n_faces, error = s["failed"][0]
    assert n_faces == res["n_cube"] == 6
    assert "island 4 is not a disk" in error, error
    warning = [l for l in out.splitlines() if l.startswith("Warning:") and "kept old UVs" in l]
    assert len(warning) == 1 and "island 4 (6 faces, e.g. face {})".format(res["cube_first"]) in warning[0], warning
