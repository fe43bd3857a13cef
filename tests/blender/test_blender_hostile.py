"""Hostile meshes and failures in the uv.arappp_unwrap operator (nothing lost, nothing crashes).

Every case runs in a fresh bpy subprocess (see blender_helpers). The contract tested is the one the
operator documents in its execute():

- every island is solved before any UV is written;
- an island the solver rejects, or on which the core panics, keeps all its old UVs (byte for byte)
  and is named in a warning (an error for a panic), while the other islands get all-new UVs;
- any other exception while solving cancels the operation with no UV of any mesh changed and no UV
  map added;
- faces that are not selected, or are hidden, and UV maps other than the active one never change.

To tell "new" from "old" per face corner, every UV map starts out filled with distinct values
outside the unit tile (>= 10), while new UVs, packed or not, land inside it. Packing moves a whole
UV island, a corner left behind included, so the tests about half-written islands turn it off.

The 1M-face test takes about two minutes of this file's ~2.5 and is the suite's memory peak; it is
marked ``large``: leave it out with ``-m "not large"`` (``make test PYTEST_ARGS='-m "not large"'``).
"""

import pytest

from blender_helpers import run_in_blender

pytest.importorskip("bpy", reason="bpy (Blender as a Python module) is not installed")
pytest.importorskip("arappp", reason="the arappp binding is not installed (make develop)")

PRELUDE = """
import bpy, bmesh, math, mathutils, sys, resource, time
from blender_helpers import *
import numpy as np
import arappp
load_source_addon()
runs = record_runs()

def object_mode():
    if bpy.context.object is not None and bpy.context.object.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')

def uv_array(me, layer):
    a = np.empty(len(me.loops) * 2, dtype=np.float32)
    layer.data.foreach_get("uv", a)
    return a.reshape(-1, 2)

def fill_distinct(seed=1):
    # Old UVs nobody could produce by accident: distinct per corner and outside the unit tile.
    rng = np.random.default_rng(seed)
    for me in bpy.data.meshes:
        for k, layer in enumerate(me.uv_layers):
            a = (10.0 + k + rng.random((len(me.loops), 2))).astype(np.float32)
            layer.data.foreach_set("uv", a.ravel())

def snapshot():
    # Object mode only: every UV map of every mesh, as raw bytes, plus which map is active.
    snap = {}
    for me in bpy.data.meshes:
        layers = {}
        for layer in me.uv_layers:
            a = uv_array(me, layer)
            pins = np.empty(len(me.loops), dtype=bool)
            layer.data.foreach_get("pin_uv", pins)
            layers[layer.name] = (a.copy(), a.tobytes(), pins.tobytes())
        snap[me.name] = dict(layers=layers, order=[l.name for l in me.uv_layers],
                             active=me.uv_layers.active_index,
                             render=[l.active_render for l in me.uv_layers])
    return snap

def snapshot_diff(before, after):
    # Everything that differs, by name; [] means byte-identical UVs everywhere.
    diff = []
    for name in sorted(set(before) | set(after)):
        b, a = before.get(name), after.get(name)
        if b is None or a is None:
            diff.append((name, "mesh added or removed"))
            continue
        for key in ("order", "active", "render"):
            if b[key] != a[key]:
                diff.append((name, key, b[key], a[key]))
        for lname in b["layers"]:
            if lname in a["layers"]:
                if b["layers"][lname][1:] != a["layers"][lname][1:]:
                    diff.append((name, lname, "bytes differ"))
    return diff

def selected_islands(bm):
    # The islands the operator promises, computed here independently: selected visible faces joined
    # across non-seam edges used by exactly two of them; ordered by their lowest face index.
    bm.faces.index_update()
    sel = {f for f in bm.faces if f.select and not f.hide}
    seen, out = set(), []
    for f0 in bm.faces:
        if f0 not in sel or f0 in seen:
            continue
        seen.add(f0)
        comp, stack = [], [f0]
        while stack:
            f = stack.pop()
            comp.append(f.index)
            for e in f.edges:
                linked = [g for g in e.link_faces if g in sel]
                if e.seam or len(linked) != 2:
                    continue
                for g in linked:
                    if g not in seen:
                        seen.add(g)
                        stack.append(g)
        out.append(sorted(comp))
    return out

def run_case(objs, edit_hook=None, ensure_map=True, **op_kw):
    '''Fill, snapshot, run the operator on objs in edit mode, classify every island of every mesh.

    ensure_map gives map-less meshes (from_pydata makes none) a UV map first, so that old and new
    can be told apart on every island; test_no_uv_map turns it off.'''
    object_mode()
    if ensure_map:
        for me in bpy.data.meshes:
            if not me.uv_layers:
                me.uv_layers.new(name="UVMap")
    fill_distinct()
    before = snapshot()
    enter_edit(objs)
    islands = {}
    meshes = {}
    hidden_before = {}
    for ob in bpy.context.objects_in_mode_unique_data:
        bm = bmesh.from_edit_mesh(ob.data)
        if edit_hook is not None:
            edit_hook(ob, bm)
            bmesh.update_edit_mesh(ob.data)
        islands[ob.name] = selected_islands(bm)
        meshes[ob.name] = ob.data.name
        hidden_before[ob.name] = [f.hide for f in bm.faces]
    error = None
    try:
        status = sorted(bpy.ops.uv.arappp_unwrap(**op_kw))
    except RuntimeError as ex:   # an ERROR report raises when called from a script
        status, error = None, str(ex)
    summary = runs.last
    object_mode()
    after = snapshot()
    result = dict(status=status, error=error, summary=summary, objects={}, order=list(islands))
    for obname, isl in islands.items():
        me = bpy.data.meshes[meshes[obname]]
        b = before[me.name]
        a = after[me.name]
        act = b["order"][b["active"]] if b["order"] else None
        new_act = a["order"][a["active"]] if a["order"] else None
        starts = [p.loop_start for p in me.polygons]
        totals = [p.loop_total for p in me.polygons]
        rows_after = uv_array(me, me.uv_layers[new_act]) if new_act else None
        if act is not None:
            old = b["layers"][act][0]
            # Byte equality per corner: the (u, v) float32 pair viewed as one 64-bit word.
            same = old.view(np.uint64).ravel() == rows_after.view(np.uint64).ravel()
        states = []
        in_island = np.zeros(len(me.loops), dtype=bool)
        for faces in isl:
            loops = np.concatenate([np.arange(starts[f], starts[f] + totals[f]) for f in faces])
            in_island[loops] = True
            uv = rows_after[loops] if rows_after is not None else None
            fresh = (uv is not None and bool(np.isfinite(uv).all())
                     and bool((uv >= -1e-6).all() and (uv <= 1 + 1e-6).all()))
            if act is None and (uv is None or not uv.any()):
                state = "old"      # no UV map before, and none or an untouched all-zero one after
            elif act is not None and same[loops].all():
                state = "old"
            elif (act is None or not same[loops].any()) and fresh:
                state = "new"
            else:
                state = "mixed"
            states.append(dict(faces=len(faces), first=faces[0], state=state))
        other_layers_same = all(a["layers"].get(n, (None, None))[1:] == b["layers"][n][1:]
                                for n in b["order"] if n != act)
        outside_same = bool(same[~in_island].all()) if act is not None else True
        result["objects"][obname] = dict(
            islands=states, other_layers_same=other_layers_same, outside_same=outside_same,
            layers_before=b["order"], layers_after=a["order"], active_before=b["active"],
            active_after=a["active"],
            hidden_same=hidden_before.get(obname) == [p.hide for p in me.polygons])
    result["diff"] = [list(map(str, d)) for d in snapshot_diff(before, after)]
    return result
"""


def check_contract(res, out):
    """What holds for every hostile mesh: no half-written island, nothing else touched, and every
    island that kept its old UVs is named (object, island number, first face) in a report line."""
    assert res["status"] == ["FINISHED"] or res["error"], res
    lines = [l for l in out.splitlines() if l.startswith(("Warning:", "Error:"))]
    n_old = 0
    for obname, o in res["objects"].items():
        assert o["other_layers_same"], (obname, "a UV map other than the active one changed")
        assert o["outside_same"], (obname, "UVs of faces outside the unwrapped islands changed")
        assert o["hidden_same"], (obname, "hide flags changed")
        for k, isl in enumerate(o["islands"], start=1):
            assert isl["state"] != "mixed", (obname, k, isl, "half-written island")
            if isl["state"] == "old":
                n_old += 1
                tag = 'island {} ({} face{}, e.g. face {}) on "{}"'.format(
                    k, isl["faces"], "" if isl["faces"] == 1 else "s", isl["first"], obname)
                assert any(tag in l for l in lines), (tag, lines)
    if res["summary"] is not None:
        assert len(res["summary"]["failed"]) == n_old, (res["summary"]["failed"], res["objects"])
        assert res["summary"]["finite"]


def states(res, obname):
    return [i["state"] for i in res["objects"][obname]["islands"]]


# ---- hostile meshes ---------------------------------------------------------------------------

def test_loose_edges_wire_edges_isolated_vertices(tmp_path):
    res, out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_grid_add(x_subdivisions=6, y_subdivisions=6)
ob = bpy.context.object
bpy.ops.object.mode_set(mode='EDIT')
bm = bmesh.from_edit_mesh(ob.data)
corner = min(bm.verts, key=lambda v: (v.co.x, v.co.y))
far = [bm.verts.new((5.0 + k, 0.0, 0.0)) for k in range(5)]
bm.edges.new((corner, bm.verts.new((-2.0, -2.0, 1.0))))   # wire edge hanging off the mesh
bm.edges.new((far[0], far[1]))                           # loose edges, no face at all
bm.edges.new((far[1], far[2]))
# far[3], far[4]: isolated vertices
bmesh.update_edit_mesh(ob.data)
res = run_case([ob])
res["loose_edges"] = sum(1 for e in ob.data.edges if not any(e.key in p.edge_keys for p in ob.data.polygons))
emit(res)
""", tmp_path)
    check_contract(res, out)
    assert res["loose_edges"] == 3
    assert res["status"] == ["FINISHED"]
    assert states(res, "Grid") == ["new"]


def test_zero_area_and_duplicate_vertex_faces(tmp_path):
    """A grid with a row collapsed onto its neighbour (quads whose corners coincide pairwise), a quad
    with all four corners at one point, a collinear triangle and one good quad, in one object."""
    res, out = run_in_blender(PRELUDE + """
verts, faces = [], []
n = 6
for j in range(n + 1):
    for i in range(n + 1):
        verts.append((i / n, (j if j != 3 else 2) / n, 0.0))   # row 3 onto row 2
for j in range(n):
    for i in range(n):
        a = j * (n + 1) + i
        faces.append((a, a + 1, a + n + 2, a + n + 1))
b = len(verts)
verts += [(3.0, 3.0, 3.0)] * 4                      # four distinct vertices, one position
faces.append((b, b + 1, b + 2, b + 3))
b = len(verts)
verts += [(5.0, 0.0, 0.0), (6.0, 0.0, 0.0), (7.0, 0.0, 0.0)]
faces.append((b, b + 1, b + 2))                     # zero area, distinct positions
b = len(verts)
verts += [(9.0, 0.0, 0.0), (10.0, 0.0, 0.0), (10.0, 1.0, 0.2), (9.0, 1.0, 0.0)]
faces.append((b, b + 1, b + 2, b + 3))
ob = mesh_object("Degenerate", verts, faces)
me = ob.data
res = run_case([ob])
res["areas"] = [p.area for p in me.polygons]
res["n_faces"] = len(me.polygons)
emit(res)
""", tmp_path)
    assert res["n_faces"] == 36 + 3, "validate() must not have removed the degenerate faces"
    assert sum(a < 1e-12 for a in res["areas"]) == 6 + 2
    check_contract(res, out)
    s = states(res, "Degenerate")
    assert len(s) == 4
    # The good quad is its own island and must not be dragged down by its degenerate neighbours.
    assert s[3] == "new", s


def test_non_manifold_edges(tmp_path):
    """A fin on an interior edge of a grid (three faces on one edge) and a three-page "book"."""
    res, out = run_in_blender(PRELUDE + """
n = 5
verts = [(i / n, j / n, 0.0) for j in range(n + 1) for i in range(n + 1)]
faces = [(j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i)
         for j in range(n) for i in range(n)]
a, b = 2 * (n + 1) + 2, 2 * (n + 1) + 3                 # an interior edge of the grid
top = len(verts)
verts += [(verts[a][0], verts[a][1], 0.5), (verts[b][0], verts[b][1], 0.5)]
faces.append((a, b, top + 1, top))
base = len(verts)
verts += [(3, 0, 0), (3, 0, 1), (4, 0, 0), (2, 0, 0), (3, 1, 0)]
faces += [(base, base + 1, base + 2), (base + 1, base, base + 3), (base, base + 1, base + 4)]
ob = mesh_object("NonManifold", verts, faces)
res = run_case([ob])
res["nm_edges"] = sum(1 for e in ob.data.edges
                      if sum(e.key in p.edge_keys for p in ob.data.polygons) > 2)
emit(res)
""", tmp_path)
    assert res["nm_edges"] == 2
    check_contract(res, out)
    s = states(res, "NonManifold")
    # The grid (still one island around the fin's edge), the fin, the three pages.
    assert len(s) == 5, s
    assert s[0] == "new", s


@pytest.mark.parametrize("sync", [True, False], ids=["uv_sync_on", "uv_sync_off"])
def test_hidden_faces_untouched(tmp_path, sync):
    """Hidden faces, some still flagged selected (as a script can leave them), next to unwrapped
    ones, plus a closed cube whose failure sends the operator through its hide/unhide packing path."""
    res, out = run_in_blender(PRELUDE + """
bpy.context.scene.tool_settings.use_uv_select_sync = """ + str(sync) + """
bpy.ops.mesh.primitive_grid_add(x_subdivisions=8, y_subdivisions=8)
grid = bpy.context.object
bpy.ops.mesh.primitive_cube_add(location=(4, 0, 0))
cube = bpy.context.object
cube.name = "ClosedCube"
def hook(ob, bm):
    if ob is grid:
        bm.faces.ensure_lookup_table()
        for f in bm.faces:
            if f.calc_center_median().x > 0.3:
                f.hide = True
                f.select = f.index % 2 == 0
res = run_case([grid, cube], edit_hook=hook)
res["hidden"] = sum(p.hide for p in grid.data.polygons)
emit(res)
""", tmp_path)
    assert res["hidden"] > 10
    check_contract(res, out)
    assert states(res, "Grid") == ["new"]
    assert states(res, "ClosedCube") == ["old"]


def test_several_uv_maps_only_active_changes(tmp_path):
    res, out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_grid_add(x_subdivisions=5, y_subdivisions=5)
ob = bpy.context.object
me = ob.data
me.uv_layers.new(name="Second")
me.uv_layers.new(name="Third")
me.uv_layers.active_index = 1
me.uv_layers["Third"].active_render = True
emit(run_case([ob]))
""", tmp_path)
    check_contract(res, out)
    o = res["objects"]["Grid"]
    assert o["layers_before"] == o["layers_after"] == ["UVMap", "Second", "Third"]
    assert o["active_before"] == o["active_after"] == 1
    assert states(res, "Grid") == ["new"]
    # Only the active map differs (check_contract showed the others are byte-identical).
    assert res["diff"] == [["Grid", "Second", "bytes differ"]], res["diff"]


def test_no_uv_map(tmp_path):
    """A map is created and written. The closed cube, which fails, gets one too, as Blender's own
    Unwrap does, but nothing is written to it (all corners at the default (0, 0))."""
    res, out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=4)
grid = bpy.context.object
bpy.ops.mesh.primitive_cube_add(location=(4, 0, 0))
cube = bpy.context.object
cube.name = "ClosedCube"
for ob in (grid, cube):
    while ob.data.uv_layers:
        ob.data.uv_layers.remove(ob.data.uv_layers[0])
res = run_case([grid, cube], ensure_map=False)
res["grid_finite"] = flipped_and_finite(grid)[1]
res["cube_layers"] = len(cube.data.uv_layers)
emit(res)
""", tmp_path)
    check_contract(res, out)
    assert res["objects"]["Grid"]["layers_after"] == ["UVMap"]
    assert res["grid_finite"] and states(res, "Grid") == ["new"]
    assert res["cube_layers"] == 1 and states(res, "ClosedCube") == ["old"]
    assert res["summary"]["failed"][0][0] == "ClosedCube"


def test_linked_duplicates_unwrapped_once(tmp_path):
    res, out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_grid_add(x_subdivisions=6, y_subdivisions=6)
a = bpy.context.object
a.name = "Original"
b = a.copy()
b.name = "Duplicate"
b.location.x = 3
b.scale = (2.0, 0.5, 1.0)    # object transforms must not leak into the shared mesh's UVs
bpy.context.scene.collection.objects.link(b)
bpy.ops.mesh.primitive_grid_add(x_subdivisions=3, y_subdivisions=3, location=(-3, 0, 0))
c = bpy.context.object
res = run_case([b, a, c])
res["shared"] = a.data == b.data
res["n_faces"] = len(a.data.polygons) + len(c.data.polygons)
emit(res)
""", tmp_path)
    assert res["shared"]
    check_contract(res, out)
    # One entry per mesh (the one in edit mode first names the shared one), not per object.
    assert len(res["objects"]) == 2, res["objects"].keys()
    assert res["summary"]["islands"] == 2
    assert res["summary"]["faces"] == res["n_faces"]
    assert all(s == ["new"] for s in (states(res, n) for n in res["objects"]))


def test_object_with_modifiers(tmp_path):
    """Subdivision + mirror: the operator unwraps the base mesh only and leaves the stack alone."""
    res, out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=4, location=(0.5, 0, 0))
ob = bpy.context.object
for v in ob.data.vertices:
    v.co.z = 0.2 * math.sin(3 * v.co.y)
mir = ob.modifiers.new("Mirror", 'MIRROR')
mir.use_axis = (True, False, False)
sub = ob.modifiers.new("Subsurf", 'SUBSURF')
sub.levels = 2
def stack():
    return [(m.name, m.type, m.show_viewport, getattr(m, "levels", None)) for m in ob.modifiers]
stack_before = stack()
base_faces = len(ob.data.polygons)
res = run_case([ob])
dg = bpy.context.evaluated_depsgraph_get()
ev = ob.evaluated_get(dg).data
uv = np.empty(len(ev.loops) * 2, dtype=np.float32)
ev.uv_layers.active.data.foreach_get("uv", uv)
res.update(stack_same=stack() == stack_before, base_same=len(ob.data.polygons) == base_faces,
           base_faces=base_faces, eval_faces=len(ev.polygons), eval_finite=bool(np.isfinite(uv).all()))
emit(res)
""", tmp_path)
    check_contract(res, out)
    assert res["stack_same"] and res["base_same"]
    assert res["summary"]["faces"] == res["base_faces"] == 16
    assert res["eval_faces"] == 16 * 2 * 16      # mirrored, then two subdivision levels
    assert res["eval_finite"]
    assert states(res, "Grid") == ["new"]


# NaN through vertex.co, as a user script would; inf through foreach_set, because vertex.co clamps
# inf to FLT_MAX (see test_huge_coordinate).
@pytest.mark.parametrize("value", ["nan", "inf"])
def test_non_finite_coordinate(tmp_path, value):
    """One island with a non-finite vertex: its warning names the object, the island and Blender's
    own vertex index (not the solver's island-local one), and it keeps its UVs; the other island
    still unwraps."""
    res, out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=4)
ob = bpy.context.object
bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=4, location=(3, 0, 0))
other = bpy.context.object
bpy.ops.object.select_all(action='DESELECT')
ob.select_set(True); other.select_set(True)
bpy.context.view_layer.objects.active = ob
bpy.ops.object.join()
ob.name = "Broken"
me = ob.data
# The centre vertex of the second grid (world and object space agree: the join kept ob's origin).
bad = min(range(len(me.vertices)), key=lambda i: (me.vertices[i].co - mathutils.Vector((3, 0, 0))).length)
if """ + repr(value) + """ == "nan":
    me.vertices[bad].co.y = float("nan")
else:
    co = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.vertices.foreach_get("co", co)
    co[3 * bad + 1] = np.inf
    me.vertices.foreach_set("co", co)
assert not math.isfinite(me.vertices[bad].co.y)
res = run_case([ob])
res["bad"] = bad
emit(res)
""", tmp_path)
    check_contract(res, out)
    assert states(res, "Broken") == ["new", "old"]
    warning = [l for l in out.splitlines() if l.startswith("Warning:") and "Broken" in l]
    assert len(warning) == 1, out[-3000:]
    assert 'island 2 (16 faces' in warning[0]
    assert "vertex {} has a non-finite coordinate".format(res["bad"]) in warning[0], (res["bad"], warning)


@pytest.mark.parametrize("scale", ["flt_max", "tiny"])
def test_huge_or_tiny_coordinates(tmp_path, scale):
    """vertex.co = inf stores FLT_MAX (3.4e38); a grid scaled to 1e-30 has edges far below float
    precision of ordinary meshes. Either may unwrap or be refused, but never half-written or crash."""
    res, out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=4)
ob = bpy.context.object
if """ + repr(scale) + """ == "flt_max":
    ob.data.vertices[12].co.y = float("inf")
    assert ob.data.vertices[12].co.y > 3e38
else:
    for v in ob.data.vertices:
        v.co *= 1e-30
res = run_case([ob])
emit(res)
""", tmp_path)
    check_contract(res, out)
    assert len(states(res, "Grid")) == 1


# ---- nothing lost -----------------------------------------------------------------------------

def test_all_islands_fail_nothing_changes(tmp_path):
    """Closed islands without Auto-Cut, on several objects with several UV maps (and one mesh not in
    edit mode at all): every UV of every mesh stays byte-identical."""
    res, out = run_in_blender(PRELUDE + """
bpy.ops.mesh.primitive_cube_add()
cube = bpy.context.object
cube.data.uv_layers.new(name="Extra")
bpy.ops.mesh.primitive_uv_sphere_add(location=(3, 0, 0), segments=12, ring_count=6)
sphere = bpy.context.object
bpy.ops.mesh.primitive_torus_add(location=(-3, 0, 0), major_segments=12, minor_segments=6)
torus = bpy.context.object
bpy.ops.mesh.primitive_grid_add(location=(0, 4, 0))
bystander = bpy.context.object
res = run_case([cube, sphere, torus], auto_cut=False, pack_islands=False)
emit(res)
""", tmp_path)
    check_contract(res, out)
    assert res["status"] == ["FINISHED"]
    assert res["diff"] == [], res["diff"]
    assert res["summary"]["islands"] == 0
    assert len(res["summary"]["failed"]) == 3
    assert all(s == ["old"] for s in (states(res, n) for n in res["objects"]))


# How the patched arappp.unwrap fails whenever its input holds island 2 of object B (the whole-mesh
# call of B, then the retry of that island alone), over three objects with four islands.
FAILURES = {
    # A solver rejection: that island keeps its UVs, the others are written (per-island contract).
    "mesh_error": "raise arappp.MeshError('simulated rejection')",
    # A real Rust panic through the binding's catch_unwind: per island too, but reported as an error.
    "panic": "arappp._arappp._panic_for_test('simulated panic in island 2')",
    # Anything else (here: out of memory): the whole operation is cancelled, nothing written.
    "memory_error": "raise MemoryError('simulated out of memory')",
    "unexpected": "raise KeyError('simulated add-on bug')",
}


@pytest.mark.parametrize("kind", list(FAILURES))
def test_failure_in_island_k(tmp_path, kind):
    res, out = run_in_blender(PRELUDE + """
real_unwrap = arappp.unwrap
calls = []
def flaky_unwrap(*args, **kw):
    # face_island numbers each triangle's island within its object, as the add-on counts them. B is
    # the only mesh with two islands: a call holding island 2 is B's (whole, or that island alone).
    islands = sorted(set(kw["face_island"].tolist()))
    calls.append((len(args[1]), islands))
    if 2 in islands:
        """ + FAILURES[kind] + """
    return real_unwrap(*args, **kw)
arappp.unwrap = flaky_unwrap

bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=4)
a = bpy.context.object
a.name = "A"
bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=4, location=(3, 0, 0))
b = bpy.context.object
b.name = "B"
bpy.ops.mesh.primitive_grid_add(x_subdivisions=3, y_subdivisions=3, location=(6, 0, 0))
c = bpy.context.object
c.name = "C"
c.data.uv_layers.remove(c.data.uv_layers[0])     # no map: a cancelled run must not add one
# A second island in B, cut off by seams along a row of edges.
enter_edit([b])
bm = bmesh.from_edit_mesh(b.data)
for e in bm.edges:
    if all(abs(v.co.y) < 1e-6 for v in e.verts):
        e.seam = True
bmesh.update_edit_mesh(b.data)
bpy.ops.object.mode_set(mode='OBJECT')
# No packing here: the packer would drag a corner left behind by a half-written island into the
# tile along with the rest, hiding exactly what this test looks for.
res = run_case([a, b, c], ensure_map=False, pack_islands=False)
res["calls"] = calls
# The operator is usable again afterwards.
arappp.unwrap = real_unwrap
object_mode()
enter_edit([a, b, c])
res["again"] = sorted(bpy.ops.uv.arappp_unwrap())
emit(res)
""", tmp_path)
    assert res["again"] == ["FINISHED"]
    assert sorted(res["order"]) == ["A", "B", "C"]
    assert [len(res["objects"][n]["islands"]) for n in "ABC"] == [1, 2, 1]
    island_sets = [k for _n, k in res["calls"]]
    tag = 'island 2 ('
    if kind in ("mesh_error", "panic"):
        check_contract(res, out)
        # One call per mesh; B's, refused, is retried island by island, so only island 2 fails.
        assert len(res["calls"]) == 5 and island_sets.count([1, 2]) == 1, res["calls"]
        assert island_sets.count([1]) == 3 and island_sets.count([2]) == 1, res["calls"]
        for n in "ABC":
            want = ["new", "old"] if n == "B" else ["new"]
            assert states(res, n) == want, (n, res["objects"])
        if kind == "panic":
            assert res["status"] is None and "panicked" in res["error"], res
            assert "solver error, kept old UVs of " + tag in res["error"]
            assert '"B"' in res["error"]
        else:
            assert res["status"] == ["FINISHED"] and "simulated rejection" in out
    else:
        assert res["status"] is None and "no UVs were changed" in res["error"], res
        assert '"B"' in res["error"], res["error"]
        # The operation stops at B's call: the meshes before it were solved, none after.
        assert len(res["calls"]) == res["order"].index("B") + 1, "the operation stops at the failure"
        assert res["diff"] == [], res["diff"]
        for n in "ABC":
            assert all(s == "old" for s in states(res, n)), n
        assert res["objects"]["C"]["layers_after"] == [], "a cancelled run must not add a UV map"


# ---- size -------------------------------------------------------------------------------------

@pytest.mark.large
def test_one_million_faces_peak_memory(tmp_path, capsys):
    """A 1000 x 1000 quad grid lifted into a bump (1M faces, 2M triangles, one island) unwraps in
    one process. Peak resident memory and time are measurements, printed to the terminal even under
    capture, not asserted, except that the run must fit the machine and give valid UVs. About two
    minutes on 2 cores (half in the core, half in the add-on's Python); the subprocess timeout
    bounds it so a regression shows up as a failure, not a hung `make test`."""
    res, out = run_in_blender(PRELUDE + """
N = 1000
xs, ys = np.meshgrid(np.linspace(0, 1, N + 1), np.linspace(0, 1, N + 1))
z = 0.3 * np.exp(-((xs - 0.5) ** 2 + (ys - 0.45) ** 2) / 0.08)
co = np.column_stack([xs.ravel(), ys.ravel(), z.ravel()]).astype(np.float32)
i, j = np.meshgrid(np.arange(N), np.arange(N))
a = (j * (N + 1) + i).ravel()
quads = np.column_stack([a, a + 1, a + N + 2, a + N + 1]).astype(np.int32)
me = bpy.data.meshes.new("Big")
me.vertices.add(len(co))
me.vertices.foreach_set("co", co.ravel())
me.loops.add(quads.size)
me.loops.foreach_set("vertex_index", quads.ravel())
me.polygons.add(len(quads))
me.polygons.foreach_set("loop_start", np.arange(0, quads.size, 4, dtype=np.int32))
me.update(calc_edges=True)
ob = bpy.data.objects.new("Big", me)
bpy.context.scene.collection.objects.link(ob)
rss_mesh = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
enter_edit([ob])
t = time.perf_counter()
status = sorted(bpy.ops.uv.arappp_unwrap())
seconds = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
object_mode()
uv = uv_array(me, me.uv_layers.active)
s = runs.last
emit(dict(status=status, faces=len(me.polygons), seconds=seconds, solver_seconds=s["seconds"],
          peak_mib=peak / 1024, mesh_mib=rss_mesh / 1024, failed=s["failed"], flipped=s["flipped"],
          finite=bool(np.isfinite(uv).all()), lo=float(uv.min()), hi=float(uv.max()),
          area=s.get("area")))
""", tmp_path, timeout=480)
    with capsys.disabled():
        print("\n1M faces: operator {:.1f} s, peak RSS {:.0f} MiB ({:.0f} MiB after building the mesh), "
              "area distortion {:.3g}".format(res["seconds"], res["peak_mib"], res["mesh_mib"], res["area"]))
    assert res["status"] == ["FINISHED"] and res["faces"] == 1_000_000
    assert res["failed"] == [] and res["finite"] and res["flipped"] == 0
    assert -1e-6 <= res["lo"] and res["hi"] <= 1 + 1e-6
    # The machine has 24 GiB; a run that needs more than 16 would not leave room for Blender's UI.
    assert res["peak_mib"] < 16 * 1024, res
