"""The applications of §5.3 inside Blender: checker preview renders, distortion colours, remeshing.

Each test runs in a fresh bpy subprocess (see blender_helpers) with the add-on registered from addon/.
Renders are tiny (<= 128 px, a few samples) so the file stays well under a minute on two cores.
"""

import math

import pytest

from blender_helpers import REPO, SHARED_MESHES, run_in_blender

pytest.importorskip("bpy", reason="bpy (Blender as a Python module) is not installed")
pytest.importorskip("arappp", reason="the arappp binding is not installed (make develop)")

PRELUDE = """
import bpy, bmesh, math, os, sys
import numpy as np
from blender_helpers import *
load_source_addon()
import arap_pp_uv.apps as apps
import arap_pp_uv.distortion as dist
import arap_pp_uv.remesh as rem

def png_info(path):
    img = bpy.data.images.load(path)
    px = np.empty(img.size[0] * img.size[1] * 4, dtype=np.float32)
    img.pixels.foreach_get(px)
    info = dict(size=list(img.size), bytes=os.path.getsize(path), std=float(px.reshape(-1, 4)[:, :3].std()))
    rgb = px.reshape(-1, 4)[:, :3]
    bpy.data.images.remove(img)
    return info, rgb

def bump_disk(name="Disk", n=24, height=0.6):
    # A disk-topology bump: strongly curved in the middle, so conformal maps shrink its rim.
    xs = np.linspace(-1.0, 1.0, n + 1)
    X, Y = np.meshgrid(xs, xs)
    V = np.stack([X.ravel(), Y.ravel(), height * np.exp(-3.0 * (X.ravel() ** 2 + Y.ravel() ** 2))], 1)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    F = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    keep = np.linalg.norm(V[F][:, :, :2].mean(1), axis=1) < 0.95
    F = F[keep]
    used = np.unique(F)
    remap = -np.ones(len(V), dtype=np.int64)
    remap[used] = np.arange(len(used))
    return mesh_object(name, V[used].tolist(), remap[F].tolist())

def unwrap(ob, method):
    if not ob.data.uv_layers:
        ob.data.uv_layers.new(name="UVMap")
    enter_edit([ob])
    if method == "arappp":
        r = bpy.ops.uv.arappp_unwrap(pack_islands=True, correct_aspect=False)
    else:
        r = bpy.ops.uv.unwrap(method=method, margin=0.001, correct_aspect=False)
    bpy.ops.object.mode_set(mode='OBJECT')
    return sorted(r)

def surface_distance(original, remeshed):
    # Both objects share the matrix, so object space is the common frame.
    from mathutils.bvhtree import BVHTree
    me = original.data
    tree = BVHTree.FromPolygons([v.co.copy() for v in me.vertices], [tuple(p.vertices) for p in me.polygons],
                                epsilon=0.0)
    far = 0.0
    for v in remeshed.data.vertices:
        hit = tree.find_nearest(v.co)
        far = max(far, hit[3])
    lo = np.array([min(v.co[k] for v in me.vertices) for k in range(3)])
    hi = np.array([max(v.co[k] for v in me.vertices) for k in range(3)])
    return far, float(np.linalg.norm(hi - lo))

def remesh_case(ob, method, resolution=24, kind='QUAD'):
    status = unwrap(ob, method)
    bpy.ops.object.select_all(action='DESELECT')
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    r = bpy.ops.object.arappp_remesh(resolution=resolution, kind=kind)
    st = dict(apps.last_remesh)
    new = bpy.data.objects[st["object"]]
    far, diag = surface_distance(ob, new)
    sides = sorted({len(p.vertices) for p in new.data.polygons})
    areas = [p.area for p in new.data.polygons]
    bpy.data.objects.remove(new)
    return dict(method=method, unwrap=status, op=sorted(r), stats=st, far=far, diag=diag, sides=sides,
                blender_min=min(areas), blender_max=max(areas))
"""


def test_checker_preview_render(tmp_path):
    res, out = run_in_blender(PRELUDE + """
ob = suzanne_with_seams()
# The user's own materials and their assignment must survive the checker.
red, blue = bpy.data.materials.new("Red"), bpy.data.materials.new("Blue")
ob.data.materials.append(red); ob.data.materials.append(blue)
before = [p.index % 2 for p in ob.data.polygons]
ob.data.polygons.foreach_set("material_index", before)
unwrap(ob, "arappp")
scenes_before = [s.name for s in bpy.data.scenes]
camera_before = bpy.context.scene.camera.name if bpy.context.scene.camera else None
bpy.ops.object.select_all(action='DESELECT'); ob.select_set(True); bpy.context.view_layer.objects.active = ob
r1 = bpy.ops.object.arappp_checker(pattern='UV_GRID')
slots = [m.name for m in ob.data.materials]
checker_idx = sorted({p.material_index for p in ob.data.polygons})
path = os.path.join(os.getcwd(), "preview.png")
r2 = bpy.ops.object.arappp_preview_render(filepath=path, shading='CHECKER', resolution=96, samples=4)
info, rgb = png_info(path)
# The checker's colours vary over the surface; the background is one flat grey.
bg = rgb[0]
on_object = np.abs(rgb - bg).max(axis=1) > 0.02
obj_std = float(rgb[on_object].std()) if on_object.any() else 0.0
r3 = bpy.ops.object.arappp_checker_clear()
emit(dict(r=[sorted(r1), sorted(r2), sorted(r3)], slots=slots, checker_idx=checker_idx, info=info,
          object_fraction=float(on_object.mean()), obj_std=obj_std,
          restored=[p.material_index for p in ob.data.polygons] == before,
          slots_after=[m.name for m in ob.data.materials],
          stash_left=ob.data.attributes.get("arappp_checker_prev_material") is not None,
          scenes_after=[s.name for s in bpy.data.scenes], scenes_before=scenes_before,
          camera_after=bpy.context.scene.camera.name if bpy.context.scene.camera else None,
          camera_before=camera_before, engine=bpy.context.scene.render.engine))
""", tmp_path)
    assert res["r"] == [["FINISHED"]] * 3
    assert res["slots"] == ["Red", "Blue", "ARAP++ Checker"]
    assert res["checker_idx"] == [2]
    assert res["info"]["size"] == [96, 96]
    assert res["info"]["bytes"] > 1000
    assert res["info"]["std"] > 0.02
    # The camera frames the object: it covers a real part of the picture, not a speck or all of it.
    assert 0.1 < res["object_fraction"] < 0.95
    assert res["obj_std"] > 0.03
    assert res["restored"] and res["slots_after"] == ["Red", "Blue"] and not res["stash_left"]
    # The render used a temporary scene: the user's scenes and camera are as they were.
    assert res["scenes_after"] == res["scenes_before"]
    assert res["camera_after"] == res["camera_before"]


def test_distortion_attributes_and_render(tmp_path):
    res, out = run_in_blender(PRELUDE + """
ob = suzanne_with_seams()
unwrap(ob, "arappp")
bpy.ops.object.select_all(action='DESELECT'); ob.select_set(True); bpy.context.view_layer.objects.active = ob
r = bpy.ops.object.arappp_distortion()
me = ob.data
found = {}
for name, field in (("arappp_area_distortion", "value"), ("arappp_angle_distortion", "value"),
                    ("arappp_area_color", "color"), ("arappp_angle_color", "color")):
    a = me.attributes[name]
    width = 4 if field == "color" else 1
    vals = np.empty(len(a.data) * width, dtype=np.float32)
    a.data.foreach_get(field, vals)
    found[name] = dict(domain=a.domain, type=a.data_type, n=len(a.data), finite=bool(np.isfinite(vals).all()),
                       lo=float(vals.min()), hi=float(vals.max()))
    if field == "color":
        # One colour per face, repeated on its corners.
        per_corner = vals.reshape(-1, 4)
        found[name]["flat"] = all(np.ptp(per_corner[list(p.loop_indices)], axis=0).max() == 0 for p in me.polygons)
        found[name]["active"] = me.color_attributes.active_color_name
st = apps.last_distortion[ob.name]

# Known values on a flat grid: UV (2x, y) doubles one direction -> log(σ1/σ2) = log 2 on every face and,
# after normalising by the total ratio, zero area distortion; enlarging x > 0 by 2 more in u makes those
# faces log(2) too big in area relative to the rest.
grid = mesh_object("Grid", [(x, y, 0.0) for y in range(5) for x in range(5)],
                   [(j * 5 + i, j * 5 + i + 1, (j + 1) * 5 + i + 1, (j + 1) * 5 + i) for j in range(4) for i in range(4)])
uvl = grid.data.uv_layers.new(name="UVMap")
for l in grid.data.loops:
    x, y = grid.data.vertices[l.vertex_index].co[:2]
    uvl.data[l.index].uv = (2.0 * x, y)
area_s, angle_s, degen_s = dist.face_distortion(grid.data)
for l in grid.data.loops:
    x, y = grid.data.vertices[l.vertex_index].co[:2]
    uvl.data[l.index].uv = (2.0 * x if x <= 2 else 4.0 + 4.0 * (x - 2.0), y)
area_u, angle_u, _ = dist.face_distortion(grid.data)
left = [p.index for p in grid.data.polygons if p.center.x < 2]
right = [p.index for p in grid.data.polygons if p.center.x > 2]

# The face-domain colours render: area colours of that grid, seen from above, are bluish and reddish.
dist.write_distortion(grid.data)
bpy.ops.object.select_all(action='DESELECT'); grid.select_set(True); bpy.context.view_layer.objects.active = grid
path = os.path.join(os.getcwd(), "area.png")
r2 = bpy.ops.object.arappp_preview_render(filepath=path, shading='AREA', resolution=64, samples=2)
info, rgb = png_info(path)
# Display colours by the documented scale: left (0.55, 0.59, 0.85), right (0.88, 0.59, 0.65); grey background.
reddish = int(((rgb[:, 0] - rgb[:, 2]) > 0.12).sum())
bluish = int(((rgb[:, 2] - rgb[:, 0]) > 0.12).sum())
emit(dict(r=sorted(r), r2=sorted(r2), found=found, faces=len(me.polygons), corners=len(me.loops), st=st,
          stretch=[float(np.abs(area_s).max()), float(angle_s.min()), float(angle_s.max()), int(degen_s.sum())],
          uneven=[float(np.mean(area_u[left])), float(np.mean(area_u[right])), float(np.mean(angle_u[right]))],
          reddish=reddish, bluish=bluish, size=info["size"]))
""", tmp_path)
    assert res["r"] == ["FINISHED"] and res["r2"] == ["FINISHED"]
    for name, a in res["found"].items():
        if name.endswith("_color"):
            # Colour attributes are per corner (what Blender shows as colour attributes), flat per face.
            assert a["domain"] == "CORNER" and a["n"] == res["corners"] and a["flat"], name
        else:
            assert a["domain"] == "FACE" and a["n"] == res["faces"], name
        assert a["finite"], name
    assert res["found"]["arappp_area_color"]["active"] == "arappp_area_color"
    assert res["found"]["arappp_area_color"]["type"] == "FLOAT_COLOR"
    assert 0.0 <= res["found"]["arappp_area_color"]["lo"] and res["found"]["arappp_area_color"]["hi"] <= 1.0
    assert res["found"]["arappp_angle_distortion"]["lo"] >= 0.0
    for key in ("area", "angle"):
        s = res["st"][key]
        assert s["min"] <= s["median"] <= s["max"]
    area_max, angle_min, angle_max, degenerate = res["stretch"]
    assert area_max < 1e-6 and degenerate == 0
    assert abs(angle_min - math.log(2)) < 1e-6 and abs(angle_max - math.log(2)) < 1e-6
    # Left faces have UV area 2 per unit, right ones 4: the mean ratio is 3, so log(2/3) and log(4/3).
    left, right, right_angle = res["uneven"]
    assert abs(left - math.log(2 / 3)) < 1e-6 and abs(right - math.log(4 / 3)) < 1e-6
    assert abs(right_angle - math.log(4)) < 1e-6
    assert res["size"] == [64, 64]
    assert res["reddish"] > 50 and res["bluish"] > 50


def test_distortion_status_line(tmp_path):
    res, out = run_in_blender(PRELUDE + """
ob = suzanne_with_seams()
unwrap(ob, "arappp")
# From Edit Mode: the operator needs object-mode data and must hand Edit Mode back.
enter_edit([ob])
r = bpy.ops.object.arappp_distortion(show='ANGLE')
mode = bpy.context.object.mode
bpy.ops.object.mode_set(mode='OBJECT')
r2 = bpy.ops.object.arappp_preview_render(shading='ANGLE', resolution=32, samples=1)
emit(dict(r=sorted(r), r2=sorted(r2), mode=mode, active=ob.data.color_attributes.active_color_name,
          default_png=os.path.exists(os.path.join(os.getcwd(), "arappp_preview.png"))))
""", tmp_path)
    assert res["r"] == ["FINISHED"] and res["mode"] == "EDIT"
    assert res["active"] == "arappp_angle_color"
    # The default "//" path of an unsaved file lands in the working directory.
    assert res["r2"] == ["FINISHED"] and res["default_png"]
    lines = [l for l in out.splitlines() if "ARAP++ distortion of" in l]
    assert len(lines) == 1
    assert "min" in lines[0] and "median" in lines[0] and "max" in lines[0]


def _check_remesh(res):
    for case in res["cases"]:
        assert case["unwrap"] == ["FINISHED"] and case["op"] == ["FINISHED"], case
        assert case["stats"]["facets"] > 100, case
        # Every remesh vertex is a barycentric combination of an original triangle's corners.
        assert case["far"] < 1e-6 * case["diag"], case
        if case["kind"] == "TRI":
            # For triangles the reported areas are exactly Blender's own polygon areas of the new object.
            assert abs(case["blender_min"] - case["stats"]["min_area"]) <= 1e-6 * case["stats"]["min_area"]
            assert abs(case["blender_max"] - case["stats"]["max_area"]) <= 1e-6 * case["stats"]["max_area"]
        else:
            # A non-planar quad counts as its two triangles; Blender's (Newell) area is never larger.
            assert case["blender_max"] <= case["stats"]["max_area"] * (1 + 1e-6)
    by = {c["method"]: c["stats"]["ratio"] for c in res["cases"] if c["kind"] == "QUAD"}
    # Table 5's claim: remeshing through ARAP++ gives more even facets than through a conformal map.
    assert by["arappp"] < by["CONFORMAL"], by


REMESH = PRELUDE + """
cases = []
for method in ("arappp", "CONFORMAL"):
    for kind in KINDS:
        c = remesh_case(ob, method, resolution=RES, kind=kind)
        c["kind"] = kind
        cases.append(c)
emit(dict(cases=cases))
"""


def test_remesh_generated_disk(tmp_path):
    res, out = run_in_blender(REMESH.replace("KINDS", "('QUAD', 'TRI')").replace("RES", "24").replace(
        "cases = []", "ob = bump_disk()\ncases = []"), tmp_path)
    _check_remesh(res)
    sides = {c["kind"]: c["sides"] for c in res["cases"]}
    assert sides == {"QUAD": [4], "TRI": [3]}


@pytest.mark.parametrize("name", ["nefertiti.off", "mushroom.off"])
def test_remesh_shared_mesh(tmp_path, name):
    path = SHARED_MESHES / name
    if not path.exists():
        pytest.skip("{} not found: the shared test meshes (../shared/meshes) are absent".format(path))
    res, out = run_in_blender(REMESH.replace("KINDS", "('QUAD',)").replace("RES", "32").replace(
        "cases = []", "V, F = read_off({!r})\nob = mesh_object('M', V, F)\ncases = []".format(str(path))), tmp_path)
    _check_remesh(res)


def _demo(args, tmp_path, timeout=300):
    import subprocess
    import sys
    from blender_helpers import isolated_env
    return subprocess.run([sys.executable, str(REPO / "blender_scripts" / "apps_demo.py")] + args,
                          env=isolated_env(tmp_path), capture_output=True, text=True, timeout=timeout,
                          cwd=str(tmp_path))


def test_apps_demo_script(tmp_path):
    # The demo's own mesh (Suzanne, subdivided once here to keep it quick) with tiny renders.
    import json
    out = tmp_path / "out"
    proc = _demo(["--out-dir", str(out), "--subdivisions", "1", "--resolution", "48", "--samples", "2",
                  "--remesh-resolution", "12"], tmp_path)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    methods = ("arappp", "angle_based", "minimum_stretch")
    names = ["index.html", "summary.png", "suzanne_uv.obj", "apps_report.json"]
    for m in methods:
        names += ["layout_{}.png".format(m), "checker_{}.png".format(m), "distortion_area_{}.png".format(m),
                  "distortion_angle_{}.png".format(m)]
    for name in names:
        assert (out / name).stat().st_size > 500, name
    rec = json.loads((out / "apps_report.json").read_text())["inputs"][0]
    assert list(rec["methods"]) == list(methods)
    page = (out / "index.html").read_text()
    for m in methods:
        e = rec["methods"][m]
        assert e["status"] == ["FINISHED"] and "failed" not in e, e
        # The figures in the table are the ones measured for this method.
        assert "{:.4f}".format(e["metrics"]["area"]) in page
        for f in e["files"].values():
            assert "src='{}'".format(f) in page
    # Five islands: the head, two ears and the two eyes.
    assert rec["methods"]["arappp"]["metrics"]["islands"] == 5
    assert "ARAP++" in proc.stdout and "MINIMUM_STRETCH" in proc.stdout


def _closed_obj(path):
    from meshes import sphere
    V, F = sphere(3)
    path.write_text("".join("v {} {} {}\n".format(*p) for p in V) +
                    "".join("f {} {} {}\n".format(*(f + 1)) for f in F))
    return path


def test_demo_cuts_a_closed_mesh_for_every_method(tmp_path):
    # A closed sphere has no boundary: without a cut no method can unwrap it. The demo cuts it once
    # (ARAP++'s auto_cut) and gives every method that same cut, so each one really maps it.
    import json
    mesh = _closed_obj(tmp_path / "closed.obj")
    out = tmp_path / "out"
    proc = _demo([str(mesh), "--out-dir", str(out), "--no-render", "--remesh-resolution", "12"], tmp_path)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    rec = json.loads((out / "apps_report.json").read_text())["inputs"][0]
    assert rec["auto_cut"] and rec["auto_cut"][0]["closed_islands"] == 1 and rec["auto_cut"][0]["seam_edges"] > 0
    areas = []
    for m, e in rec["methods"].items():
        assert "failed" not in e, (m, e)
        assert e["metrics"]["finite"] and e["metrics"]["islands"] == 1, (m, e["metrics"])
        assert e["metrics"]["flipped"] == 0, (m, e["metrics"])
        # A sphere cut open along one path flattens with bounded area distortion (0 to 2 is the scale).
        assert e["metrics"]["area"] < 0.6, (m, e["metrics"])
        areas.append(e["metrics"]["area"])
    # Three methods, three different maps (the old demo printed one unchanged map three times).
    assert len(set(round(a, 6) for a in areas)) == 3, areas


def test_demo_refuses_a_closed_mesh_without_auto_cut(tmp_path):
    mesh = _closed_obj(tmp_path / "closed.obj")
    proc = _demo([str(mesh), "--out-dir", str(tmp_path / "out"), "--no-render", "--auto-cut", "off"], tmp_path)
    assert proc.returncode == 2, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "1 closed island(s) (no boundary, no seam)" in proc.stderr and "AUTO_CUT=1" in proc.stderr
    # No figures for methods that never ran.
    assert "time (s)" not in proc.stdout
    assert not (tmp_path / "out" / "apps_report.json").exists()


def test_demo_prints_no_figures_for_a_failed_method(tmp_path):
    # ARAP++ on a closed island it is not allowed to cut fails; Blender's methods leave its faces at the
    # reset UVs. The table must say "failed", never print the figures of whatever UVs are left.
    import bpy  # noqa: F401  (only the parent's check that bpy is importable)
    res, out = run_in_blender(PRELUDE + """
sys.path.insert(0, {scripts!r})
import apps_demo
from meshes import sphere
V, F = sphere(2)
ob = mesh_object("Closed", V.tolist(), F.tolist())
objs = [ob]
rows = {{}}
for method in ("arappp", "angle_based"):
    apps_demo.reset_uvs(objs)
    status, seconds, summary = apps_demo.unwrap_with(objs, method)
    rows[method] = apps_demo.what_failed(objs, status, summary)
record = dict(name="closed", methods={{m: dict(method=m, status=["FINISHED"], unwrap_seconds=0.0, failed=f)
                                      for m, f in rows.items()}})
apps_demo.print_table([record])
emit(rows)
""".format(scripts=str(REPO / "blender_scripts")), tmp_path)
    assert res["arappp"] and "not unwrapped" in res["arappp"], res
    assert res["angle_based"] and "left at the reset UVs" in res["angle_based"], res
    table = [l for l in out.splitlines() if l.startswith("closed")]
    assert len(table) == 2 and all("failed:" in l for l in table), out[-2000:]


@pytest.mark.xfail(strict=True, reason=(
    "known: ARAP++'s no-flip map of mushroom.off has a band of ~130 faces (3%) on the stem enlarged ~7x in UV "
    "with σ1/σ2 up to ~84; a fine triangle lattice maps to slivers there (min facet area 5.8e-6 vs 5.5e-5 for "
    "CONFORMAL), so max/min is 60 against 38. Quads at resolution 32 or 85 still favour ARAP++ (10 and 17)."))
def test_remesh_mushroom_fine_triangles(tmp_path):
    path = SHARED_MESHES / "mushroom.off"
    if not path.exists():
        pytest.skip("{} not found: the shared test meshes (../shared/meshes) are absent".format(path))
    res, out = run_in_blender(REMESH.replace("KINDS", "('TRI',)").replace("RES", "85").replace(
        "cases = []", "V, F = read_off({!r})\nob = mesh_object('M', V, F)\ncases = []".format(str(path))), tmp_path)
    by = {c["method"]: c["stats"]["ratio"] for c in res["cases"]}
    assert by["arappp"] < by["CONFORMAL"], by
