# SPDX-License-Identifier: GPL-3.0-or-later
"""The unwrapping methods the comparison (compare.py), the benchmark (bench.py) and the tests run, each
reduced to the same thing: per-corner UVs (F, 3, 2) in the input face order.

arappp (``unwrap`` and the LSCM/ARAP baselines, which take one disk: a seamed mesh is cut first by
``arappp.cut_along_seams``), xatlas, and Blender's own Unwrap, Smart UV Project and the add-on's operator.
Blender's run on a bpy mesh built from the very same vertex and face arrays, so loop ``3 f + k`` is
corner ``k`` of face ``f`` and no re-matching is needed (checked in :func:`read_loop_uvs`). What the
maps are measured by is ``uv_measure``; the meshes they run on are ``mesh_sets``.
"""

import time

import numpy as np

BLENDER_METHODS = ("ANGLE_BASED", "CONFORMAL", "MINIMUM_STRETCH")


# ---- methods outside Blender -----------------------------------------------------------------------

def run_xatlas(V, F):
    import xatlas
    t = time.perf_counter()
    vmap, idx, uvs = xatlas.parametrize(V.astype(np.float32), F.astype(np.uint32))
    sec = time.perf_counter() - t
    idx = idx.astype(np.int64)
    if idx.shape != F.shape or not np.array_equal(vmap[idx], F):
        raise RuntimeError("xatlas changed the face order or dropped faces")
    return uvs.astype(np.float64)[idx], sec


def run_arappp(V, F, seams=None, **opts):
    import arappp
    t = time.perf_counter()
    r = arappp.unwrap(V, F, seams=seams, **opts)
    return r, time.perf_counter() - t


def face_components(F, vertex_count):
    """(F,) label of each face's vertex-connected component, 0..k-1 in the order of the lowest face."""
    F = np.asarray(F, np.int64)
    label = np.arange(vertex_count)
    while True:  # propagate the least label over faces until no face joins two labels (a few passes)
        low = label[F].min(axis=1)
        new = label.copy()
        np.minimum.at(new, F.ravel(), np.repeat(low, 3))
        new = new[new]  # pointer jumping: follow the chain to its root
        if np.array_equal(new, label):
            break
        label = new
    _, first, comp = np.unique(label[F[:, 0]], return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first))  # renumber by lowest face
    return order[comp]


def run_baseline(fn, V, F, seams=None, **opts):
    """arappp.lscm / arappp.arap, which take one disk each: a seamed mesh is cut first, and every connected
    piece of the cut is solved on its own (a closed model's automatic cut can give several charts). UVs
    come back per corner; the result returned is the largest piece's (its history is the one reported)."""
    import arappp
    t0 = time.perf_counter()
    if seams is not None and len(seams):
        cut = arappp.cut_along_seams(F, seams, vertex_count=len(V))
        Vc, Fc = V[cut.original_vertex], cut.faces
    else:
        Vc, Fc = V, F
    comp = face_components(Fc, len(Vc))
    pieces = np.bincount(comp)
    t = time.perf_counter()
    if len(pieces) == 1:
        r = fn(Vc, Fc, **opts)
        return r, r.uv, time.perf_counter() - t, t - t0
    uv = np.empty((len(Fc), 3, 2))
    largest = None
    for k in range(len(pieces)):
        faces = np.flatnonzero(comp == k)
        used, local = np.unique(Fc[faces], return_inverse=True)
        r = fn(Vc[used], local.reshape(-1, 3), **opts)
        uv[faces] = r.uv
        if k == int(np.argmax(pieces)):
            largest = r
    return largest, uv, time.perf_counter() - t, t - t0


# ---- Blender ---------------------------------------------------------------------------------------

def ensure_operator():
    """Register addon/ from this checkout unless the extension's operator is already there."""
    # One loader for every script: the batch script's (its directory is on sys.path for all callers).
    import unwrap as batch
    return batch.ensure_operator()


def clear_scene():
    import unwrap as batch
    batch.clear_scene()


def bpy_object(name, V, F, seams=None):
    """A bpy mesh with exactly V and F (same order) and the seams marked on its edges."""
    import bpy
    me = bpy.data.meshes.new(name)
    me.vertices.add(len(V))
    me.vertices.foreach_set("co", np.asarray(V, np.float32).ravel())
    nF = len(F)
    me.loops.add(3 * nF)
    me.loops.foreach_set("vertex_index", np.asarray(F, np.int32).ravel())
    me.polygons.add(nF)
    me.polygons.foreach_set("loop_start", np.arange(0, 3 * nF, 3, dtype=np.int32))
    me.update(calc_edges=True)
    if len(me.vertices) != len(V) or len(me.polygons) != nF:
        raise RuntimeError("{}: Blender changed the mesh".format(name))
    if seams is not None and len(seams):
        ev = np.empty(2 * len(me.edges), np.int64)
        me.edges.foreach_get("vertices", ev)
        ev = np.sort(ev.reshape(-1, 2), axis=1)
        key = ev[:, 0] * len(V) + ev[:, 1]
        s = np.sort(np.asarray(seams, np.int64), axis=1)
        skey = s[:, 0] * len(V) + s[:, 1]
        flags = np.isin(key, skey)
        if flags.sum() != len(np.unique(skey)):
            raise RuntimeError("{}: {} seam edges are not mesh edges".format(name, len(np.unique(skey)) - flags.sum()))
        me.edges.foreach_set("use_seam", flags)
    me.uv_layers.new(name="UVMap")
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def edit_all(ob):
    import bpy
    if bpy.context.object is not None and bpy.context.object.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')
    for o in bpy.context.scene.objects:
        o.select_set(o == ob)
    bpy.context.view_layer.objects.active = ob
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')


def read_loop_uvs(ob, F):
    import bpy
    if bpy.context.object is not None and bpy.context.object.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')
    me = ob.data
    lv = np.empty(len(me.loops), np.int64)
    me.loops.foreach_get("vertex_index", lv)
    if not np.array_equal(lv, np.asarray(F).ravel()):
        raise RuntimeError("loop order differs from the face arrays")
    uv = np.empty(2 * len(me.loops))
    me.uv_layers.active.data.foreach_get("uv", uv)
    return uv.reshape(len(F), 3, 2)


def blender_unwrap(ob, F, method):
    """Blender's own Unwrap at its defaults except margin=0; returns (per-corner UVs, seconds)."""
    import bpy
    edit_all(ob)
    t = time.perf_counter()
    bpy.ops.uv.unwrap(method=method, margin=0.0)
    sec = time.perf_counter() - t
    return read_loop_uvs(ob, F), sec


def operator_unwrap(ob, F, **opts):
    """The add-on's operator as a user runs it (``bpy.ops``, undo step included; defaults unless
    given); returns (per-corner UVs, seconds, summary): what the add-on's ``unwrap_objects`` (the
    operator's ``execute``) returned, with ``status`` what ``bpy.ops`` returned."""
    import unwrap as batch
    edit_all(ob)
    t = time.perf_counter()
    status, summary = batch.run_operator(**opts)
    sec = time.perf_counter() - t
    summary = dict(summary or {})
    summary["status"] = status
    return read_loop_uvs(ob, F), sec, summary


def addon_unwrap(ob, F, **opts):
    """The same run through the add-on's ``unwrap_objects`` (what the operator's ``execute`` calls),
    which returns the run's summary; returns (per-corner UVs, seconds, summary)."""
    import bpy
    import unwrap as batch
    edit_all(ob)
    addon = batch.addon_package()
    t = time.perf_counter()
    summary = addon.unwrap_objects(bpy.context, **opts)
    sec = time.perf_counter() - t
    return read_loop_uvs(ob, F), sec, summary


def smart_project(ob, F):
    """Blender's Smart UV Project at its defaults except margin 0; returns (per-corner UVs, seconds)."""
    import bpy
    edit_all(ob)
    t = time.perf_counter()
    bpy.ops.uv.smart_project(island_margin=0.0)
    sec = time.perf_counter() - t
    return read_loop_uvs(ob, F), sec
