"""Helpers for the bpy tests: isolated Blender user dirs, source-tree add-on loading, scene set-up.

Each bpy test runs its body in a fresh subprocess (``run_in_blender``) because bpy keeps global
state (registered classes, preferences, undo stack) for the life of the process.
"""

import importlib.util
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ADDON_DIR = REPO / "addon"
SHARED_MESHES = REPO.parent / "shared" / "meshes"
PYTHON = sys.executable


def isolated_env(tmp):
    """Environment variables that keep Blender away from the real user's config and add-ons."""
    tmp = Path(tmp)
    env = dict(os.environ)
    for key, sub in (("HOME", "home"), ("BLENDER_USER_RESOURCES", "resources"),
                     ("BLENDER_USER_CONFIG", "resources/config"),
                     ("BLENDER_USER_SCRIPTS", "resources/scripts"),
                     ("BLENDER_USER_EXTENSIONS", "resources/extensions"),
                     ("BLENDER_USER_DATAFILES", "resources/datafiles")):
        path = tmp / sub
        path.mkdir(parents=True, exist_ok=True)
        env[key] = str(path)
    # A system scripts dir from the caller's shell would load add-ons these tests do not expect.
    env.pop("BLENDER_SYSTEM_SCRIPTS", None)
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO / "tests"), env.get("PYTHONPATH", "")) if p)
    return env


def run_in_blender(code, tmp, timeout=240, env_extra=None):
    """Run ``code`` in a fresh Python with bpy; returns the JSON it prints after ``RESULT:``."""
    env = isolated_env(tmp)
    env.update(env_extra or {})
    script = Path(tmp) / "body.py"
    script.write_text(textwrap.dedent(code))
    proc = subprocess.run([PYTHON, str(script)], env=env, capture_output=True, text=True,
                          timeout=timeout, cwd=str(tmp))
    out = proc.stdout + proc.stderr
    results = [line[len("RESULT:"):] for line in proc.stdout.splitlines() if line.startswith("RESULT:")]
    if proc.returncode != 0 or not results:
        raise AssertionError("bpy subprocess failed (rc={}):\n{}".format(proc.returncode, out[-6000:]))
    return json.loads(results[-1]), out


# The start of a subprocess body that drives the add-on's operator: bpy, the add-on from this
# checkout (``runs.last``: the summary of its last run) and an empty scene.
OPERATOR_PRELUDE = """
import bpy, bmesh, numpy as np, arappp
from blender_helpers import *
load_source_addon()
runs = record_runs()
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
"""


# ---- used inside the subprocess ---------------------------------------------------------------

def pin_loops(bm, pinned_verts):
    """Pins every corner of the vertices in ``pinned_verts`` (index -> (u, v)) at that UV."""
    uvl = bm.loops.layers.uv.active
    for f in bm.faces:
        for l in f.loops:
            if l.vert.index in pinned_verts:
                l[uvl].uv = pinned_verts[l.vert.index]
                l[uvl].pin_uv = True

def emit(obj):
    print("RESULT:" + json.dumps(obj), flush=True)


def load_source_addon():
    """Register the add-on straight from addon/ (for tests of logic; install tests use the zip)."""
    import bpy  # noqa: F401
    spec = importlib.util.spec_from_file_location(
        "arap_pp_uv", ADDON_DIR / "__init__.py", submodule_search_locations=[str(ADDON_DIR)])
    mod = importlib.util.module_from_spec(spec)
    sys.modules["arap_pp_uv"] = mod
    spec.loader.exec_module(mod)
    mod.register()
    return mod


def read_off(path):
    with open(path) as fh:
        tokens = [t for line in fh for t in line.split("#")[0].split()]
    assert tokens[0] == "OFF"
    nv, nf = int(tokens[1]), int(tokens[2])
    pos = 4
    verts = []
    for _ in range(nv):
        verts.append(tuple(float(x) for x in tokens[pos:pos + 3]))
        pos += 3
    faces = []
    for _ in range(nf):
        k = int(tokens[pos])
        faces.append(tuple(int(x) for x in tokens[pos + 1:pos + 1 + k]))
        pos += 1 + k
    return verts, faces


def mesh_object(name, verts, faces):
    import bpy
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    me.validate()
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def enter_edit(objs, select_all=True):
    import bpy
    if bpy.context.object is not None and bpy.context.object.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')
    bpy.ops.object.select_all(action='DESELECT')
    for ob in objs:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = objs[0]
    bpy.ops.object.mode_set(mode='EDIT')
    if select_all:
        bpy.ops.mesh.select_all(action='SELECT')


def suzanne_with_seams(name="Suzanne"):
    """Suzanne with seams along Smart UV Project's island boundaries (so every island is a disk)."""
    import bpy
    if bpy.context.object is not None and bpy.context.object.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')
    bpy.ops.mesh.primitive_monkey_add()
    ob = bpy.context.object
    ob.name = name
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    bpy.ops.uv.smart_project(angle_limit=1.15, island_margin=0.0)
    bpy.ops.uv.select_all(action='SELECT')
    bpy.ops.uv.seams_from_islands(mark_seams=True)
    bpy.ops.object.mode_set(mode='OBJECT')
    return ob


def face_uvs(ob):
    """{face index: [(u, v) per loop]} of the active UV map (object mode data)."""
    me = ob.data
    uvl = me.uv_layers.active
    return {p.index: [tuple(uvl.data[li].uv) for li in p.loop_indices] for p in me.polygons}


def flipped_and_finite(ob):
    """(flipped triangle count, all finite) of the active UV map, over the mesh's loop triangles."""
    import math
    me = ob.data
    me.calc_loop_triangles()
    uvl = me.uv_layers.active
    flipped = 0
    finite = True
    for lt in me.loop_triangles:
        (ax, ay), (bx, by), (cx, cy) = (tuple(uvl.data[i].uv) for i in lt.loops)
        finite = finite and all(math.isfinite(c) for c in (ax, ay, bx, by, cx, cy))
        if (bx - ax) * (cy - ay) - (by - ay) * (cx - ax) < 0:
            flipped += 1
    return flipped, finite


def uv_island_count(ob, faces=None):
    """Islands as connected components of faces sharing a vertex with the *same* UV."""
    me = ob.data
    uvl = me.uv_layers.active
    faces = set(range(len(me.polygons))) if faces is None else set(faces)
    parent = {f: f for f in faces}

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x
    key_owner = {}
    for p in me.polygons:
        if p.index not in faces:
            continue
        for li in p.loop_indices:
            v = me.loops[li].vertex_index
            u = uvl.data[li].uv
            key = (v, round(u[0], 6), round(u[1], 6))
            if key in key_owner:
                a, b = find(key_owner[key]), find(p.index)
                if a != b:
                    parent[a] = b
            else:
                key_owner[key] = p.index
    return len({find(f) for f in faces})


def cube_with_uv_islands(name="UVCube", cuts=2):
    """A closed, subdivided cube whose seams live only in its UVs: Blender's own Unwrap with seams
    on the cube's 12 edges makes 6 islands, then the seams are cleared.

    Returns (object, seam edge count before clearing). The UV map is then split exactly along
    those edges, so Seams from Islands must find them all and nothing else.
    """
    import bpy
    if bpy.context.object is not None and bpy.context.object.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')
    bpy.ops.mesh.primitive_cube_add()
    ob = bpy.context.object
    ob.name = name
    enter_edit([ob])
    bpy.ops.mesh.subdivide(number_cuts=cuts)
    bpy.ops.object.mode_set(mode='OBJECT')
    me = ob.data

    def on_cube_edge(v):
        return sum(abs(abs(c) - 1.0) < 1e-6 for c in v.co) >= 2
    for e in me.edges:
        e.use_seam = all(on_cube_edge(me.vertices[i]) for i in e.vertices)
    seams = sum(e.use_seam for e in me.edges)
    enter_edit([ob])
    bpy.ops.uv.unwrap(method='ANGLE_BASED', margin=0.02)
    bpy.ops.object.mode_set(mode='OBJECT')
    for e in me.edges:
        e.use_seam = False
    return ob, seams


# ---- the add-on's run summaries ---------------------------------------------------------------

class RunRecorder:
    """Keeps the summary of the add-on's last run (``unwrap_objects``, what the operator's execute
    calls) while tests drive the operator itself through ``bpy.ops``: ``last`` is that summary, or
    None when the run was cancelled or none has run."""

    def __init__(self, package):
        import importlib
        self.last = None
        self._run = importlib.import_module(package + ".unwrap")
        original = self._run.unwrap_objects

        def recorded(*args, **kwargs):
            self.last = None
            summary = original(*args, **kwargs)
            self.last = summary if "FINISHED" in summary["status"] else None
            return summary
        self._run.unwrap_objects = recorded


def record_runs(package="arap_pp_uv"):
    return RunRecorder(package)
