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
    """(vertex tuples, polygon tuples) of an OFF file, polygons as written (``arappp.read_off``)."""
    import arappp
    v, polys = arappp.read_off(path, triangulate=False)
    return [tuple(p) for p in v.tolist()], [tuple(f.tolist()) for f in polys]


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
    """Suzanne with seams along Smart UV Project's island boundaries (so every island is a disk): the
    batch script's ``@suzanne``, one definition for the demo, the comparison and the tests."""
    if str(REPO / "blender_scripts") not in sys.path:
        sys.path.insert(0, str(REPO / "blender_scripts"))
    import unwrap as batch
    return batch.suzanne_with_seams(name)


def face_uvs(ob):
    """{face index: [(u, v) per loop]} of the active UV map (object mode data)."""
    me = ob.data
    uvl = me.uv_layers.active
    return {p.index: [tuple(uvl.data[li].uv) for li in p.loop_indices] for p in me.polygons}


def _loop_triangles(ob):
    """(positions (V, 3), triangles (T, 3), per-corner UVs (T, 3, 2), polygon of each triangle) of the
    active UV map, through the add-on's own reader of Blender's triangulation."""
    import numpy as np
    spec = importlib.util.spec_from_file_location("_arappp_distortion", ADDON_DIR / "distortion.py")
    distortion = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(distortion)
    co, tv, tuv, tpoly = distortion.mesh_triangles(ob.data)
    return np.asarray(co, np.float64), tv, np.asarray(tuv, np.float64), tpoly


def flipped_and_finite(ob):
    """(flipped triangle count, all finite) of the active UV map, over the mesh's loop triangles;
    flipped as ``arappp.distortion`` counts it (reversed, not degenerate)."""
    import numpy as np
    import arappp
    co, tv, tuv, _ = _loop_triangles(ob)
    if len(tv) == 0:
        return 0, True
    return int(arappp.face_distortion(co, tv, tuv).flipped.sum()), bool(np.isfinite(tuv).all())


def uv_island_count(ob, faces=None):
    """UV islands of the polygons ``faces`` (all by default): ``arappp.uv_islands`` on Blender's
    triangulation, faces joined across edges whose UVs agree."""
    import numpy as np
    import arappp
    _, tv, tuv, tpoly = _loop_triangles(ob)
    if faces is not None:
        keep = np.isin(tpoly, np.asarray(list(faces), dtype=np.int64))
        tv, tuv = tv[keep], tuv[keep]
    if len(tv) == 0:
        return 0
    return int(arappp.uv_islands(tv, tuv).max()) + 1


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
