# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch UV unwrapping with the ARAP++ operator's run (the add-on's ``unwrap_objects``, which returns
its summary), through Blender's own importers and exporters.

    blender --background --python blender_scripts/unwrap.py -- IN OUT [options]
    python blender_scripts/unwrap.py IN OUT [options]          # with the bpy module

IN is a mesh file (.obj .ply .gltf .glb .blend, and .off read by this script), the word
``@suzanne`` (Blender's monkey with seams this script marks), or a folder of such files. OUT is a
.blend, .obj, .glb/.gltf or .ply file, or a folder when IN is a folder. Seams come from marked edges
(.blend) or a CGAL ``*.selection.txt`` file (``--seams``; line 3 = seam edges as pairs of 0-based
vertex ids in the input file's order), or from the active UV map's islands (``--seams-from-uv``).
Prints a metrics table, or JSON with ``--json``, on stdout; everything else goes to stderr.

Exit status: 0 when every island of every file unwrapped; 1 when a file could not be read or written,
a UV is not finite, or an island failed (``--allow-partial`` accepts failed islands in a file where
others unwrapped); 2 for bad arguments.
"""

import argparse
import concurrent.futures
import importlib
import importlib.util
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ADDON_DIR = HERE.parent / "addon"
MESH_EXTS = (".obj", ".ply", ".gltf", ".glb", ".blend", ".off")
OUT_EXTS = (".blend", ".obj", ".glb", ".gltf", ".ply")


def script_args(argv):
    # Inside the Blender binary our arguments follow "--"; with the bpy module they are plain.
    return argv[argv.index("--") + 1:] if "--" in argv else argv[1:]


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="unwrap.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--seams", help="CGAL selection file; default IN.selection.txt when it exists")
    ap.add_argument("--no-seam-file", action="store_true", help="ignore IN.selection.txt")
    # The core's defaults, from the one place they are written (arappp.unwrap's signature).
    import arappp
    d = arappp.unwrap_defaults()
    ap.add_argument("--weights", default=d["weights"],
                    choices=["mean_value", "cotan", "shape_preserving", "intrinsic", "uniform"])
    ap.add_argument("--fitting", default=d["fitting"], choices=["isometric", "conformal", "authalic"])
    ap.add_argument("--iterations", type=int, default=d["max_iterations"])
    ap.add_argument("--tolerance", type=float, default=d["tolerance"])
    ap.add_argument("--stretch-theta", type=float, default=d["stretch_theta"])
    ap.add_argument("--holes", default=d["holes"], choices=["virtual_nodes", "lscm_init"])
    ap.add_argument("--seams-from-uv", action="store_true",
                    help="mark seams where the active UV map is split, as UV > Seams from Islands does")
    ap.add_argument("--auto-cut", action="store_true", help="cut closed islands open")
    ap.add_argument("--allow-partial", action="store_true",
                    help="exit 0 when some islands of a file failed but others unwrapped")
    ap.add_argument("--allow-flip", action="store_true", help="do not ask for the no-flip guarantee")
    ap.add_argument("--no-pack", action="store_true", help="do not pack islands")
    ap.add_argument("--margin", type=float, default=0.001)
    ap.add_argument("--layout", help="also write the UV layout picture (.png via matplotlib, or .svg)")
    ap.add_argument("--metrics", help="also write the metrics as JSON to this file")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ap.add_argument("--jobs", type=int, default=max(1, min(2, os.cpu_count() or 1)),
                    help="worker processes for a folder")
    ap.add_argument("--addon-source", action="store_true",
                    help="use addon/ from this checkout even if the extension is installed")
    return ap.parse_args(argv)


# ---- add-on ------------------------------------------------------------------------------------

def ensure_operator(force_source=False):
    """Use the installed extension when enabled; otherwise register addon/ from this checkout."""
    import bpy
    if not force_source and hasattr(bpy.types, "UV_OT_arappp_unwrap"):
        return "installed"
    spec = importlib.util.spec_from_file_location(
        "arap_pp_uv", ADDON_DIR / "__init__.py", submodule_search_locations=[str(ADDON_DIR)])
    mod = importlib.util.module_from_spec(spec)
    sys.modules["arap_pp_uv"] = mod
    spec.loader.exec_module(mod)
    mod.register()
    return "source"


def addon_package():
    """The add-on's package, installed or from this checkout: the one whose operator is registered.

    Its ``unwrap_objects`` is what the operator runs, and returns the run's summary."""
    import bpy
    cls = getattr(bpy.types, "UV_OT_arappp_unwrap", None)
    if cls is None:
        raise BatchError("the ARAP++ operator is not registered")
    return importlib.import_module(cls.__module__.rpartition(".")[0])


def run_operator(**opts):
    """``bpy.ops.uv.arappp_unwrap(**opts)`` as a user runs it (operator machinery and undo step
    included, so it is timed like Blender's own unwraps); returns (status, summary). ``status`` is
    what ``bpy.ops`` returned, or ["ERROR: message"] when an ERROR report made it raise;
    ``summary`` is what the add-on's ``unwrap_objects`` (the operator's ``execute``) returned, or
    None. The summary is taken from that function's return value while the call lasts."""
    import bpy
    run = importlib.import_module(addon_package().__name__ + ".unwrap")
    original = run.unwrap_objects
    seen = []

    def recorded(*args, **kwargs):
        seen.append(original(*args, **kwargs))
        return seen[-1]
    run.unwrap_objects = recorded
    try:
        status = sorted(bpy.ops.uv.arappp_unwrap(**opts))
    except RuntimeError as ex:
        status = ["ERROR: {}".format(blender_error(ex))]
    finally:
        run.unwrap_objects = original
    return status, (seen[-1] if seen else None)


# ---- reading ---------------------------------------------------------------------------------

class BatchError(Exception):
    """What went wrong with one file (unreadable, not a mesh, refused by the operator): reported as
    one line naming the file, never as a traceback."""


def check_input(path):
    """Refuse a path that is missing, unreadable or of an unknown kind before Blender touches it."""
    if str(path) == "@suzanne":
        return
    if not path.exists():
        raise BatchError("no such file")
    if not path.is_file():
        raise BatchError("not a regular file")
    if path.suffix.lower() not in MESH_EXTS:
        raise BatchError("unsupported input format {!r}; expected one of {}".format(
            path.suffix or path.name, ", ".join(MESH_EXTS)))
    try:
        with open(path, "rb") as fh:
            first = fh.read(1)
    except OSError as ex:
        raise BatchError("cannot read it: {}".format(ex.strerror or ex)) from None
    if not first:
        raise BatchError("empty file")


def check_output(path, folder):
    if folder:
        if path.exists() and not path.is_dir():
            raise BatchError("the output of a folder must be a folder")
        return
    if path.suffix.lower() not in OUT_EXTS:
        raise BatchError("unsupported output format {!r}; expected one of {}".format(
            path.suffix or path.name, ", ".join(OUT_EXTS)))
    if path.is_dir():
        raise BatchError("the output is a folder; give a file name")


def read_off(path):
    """(vertex tuples, polygon tuples) of an OFF file, polygons as written (arappp.read_off)."""
    import arappp
    try:
        v, polys = arappp.read_off(path, triangulate=False)
    except arappp.MeshError as ex:
        raise BatchError(ex.reason) from None
    except OSError as ex:
        raise BatchError("cannot read it: {}".format(ex.strerror or ex)) from None
    return [tuple(p) for p in v.tolist()], [tuple(f.tolist()) for f in polys]


def obj_positions(path):
    """The OBJ's vertex positions in file order (arappp.read_mesh), or None when the binding's reader
    refuses the file (Blender's importer may still read it; only the seam-file mapping then loses its
    check)."""
    import arappp
    try:
        v, _ = arappp.read_mesh(path)
    except (arappp.MeshError, OSError):
        return None
    return [tuple(p) for p in v.tolist()]


def clear_scene():
    import bpy
    if bpy.context.object is not None and bpy.context.object.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)
    for me in list(bpy.data.meshes):
        bpy.data.meshes.remove(me)


def suzanne_with_seams(name="Suzanne"):
    """Blender's monkey with seams along Smart UV Project's island boundaries (at its default angle
    limit, 66 degrees), so every island is a disk: the one Suzanne of ``@suzanne``, the comparison
    (``mesh_sets.suzanne_mesh``) and the tests."""
    import bpy
    if bpy.context.object is not None and bpy.context.object.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')
    bpy.ops.mesh.primitive_monkey_add()
    ob = bpy.context.object
    ob.name = name
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    bpy.ops.uv.smart_project(angle_limit=math.radians(66.0), island_margin=0.0)
    bpy.ops.uv.select_all(action='SELECT')
    bpy.ops.uv.seams_from_islands(mark_seams=True)
    bpy.ops.object.mode_set(mode='OBJECT')
    return ob


def blender_error(ex):
    """The text of an error Blender's operators raise, on one line without their "Error: " prefix."""
    lines = [l.strip() for l in str(ex).splitlines() if l.strip()]
    lines = [l[len("Error: "):] if l.startswith("Error: ") else l for l in lines]
    return "; ".join(dict.fromkeys(lines)) or type(ex).__name__


def import_mesh(path):
    """Import IN; returns (mesh objects, vertex positions in file order or None)."""
    try:
        return _import_mesh(path)
    except RuntimeError as ex:  # how a Blender importer reports a file it cannot read
        raise BatchError(blender_error(ex)) from None
    except (OSError, UnicodeDecodeError) as ex:
        raise BatchError("cannot read it: {}".format(getattr(ex, "strerror", None) or ex)) from None


def _import_mesh(path):
    import bpy
    if str(path) == "@suzanne":
        clear_scene()
        return [suzanne_with_seams()], None
    ext = path.suffix.lower()
    if ext == ".blend":
        bpy.ops.wm.open_mainfile(filepath=str(path))
        objs = [ob for ob in bpy.context.scene.objects if ob.type == 'MESH']
        if not any(len(ob.data.polygons) for ob in objs):
            raise BatchError("no mesh with faces in it")
        return objs, None
    clear_scene()
    before = set(bpy.data.objects)
    file_positions = None
    if ext == ".obj":
        # Identity axes, so file coordinates, vertex order and the exported OBJ all agree.
        bpy.ops.wm.obj_import(filepath=str(path), forward_axis='Y', up_axis='Z')
        file_positions = obj_positions(path)
    elif ext == ".ply":
        bpy.ops.wm.ply_import(filepath=str(path), forward_axis='Y', up_axis='Z')
    elif ext in (".gltf", ".glb"):
        bpy.ops.import_scene.gltf(filepath=str(path))
    elif ext == ".off":
        verts, faces = read_off(path)
        me = bpy.data.meshes.new(path.stem)
        me.from_pydata(verts, [], faces)
        me.validate()
        ob = bpy.data.objects.new(path.stem, me)
        bpy.context.scene.collection.objects.link(ob)
        file_positions = verts
    else:
        raise BatchError("unsupported input format {!r}; expected one of {}".format(ext, ", ".join(MESH_EXTS)))
    objs = [ob for ob in bpy.data.objects if ob not in before and ob.type == 'MESH']
    if not objs or not any(len(ob.data.polygons) for ob in objs):
        raise BatchError("no mesh with faces in it")
    return objs, file_positions


def read_selection_seams(path):
    """Seam edges of a CGAL selection file as vertex-id pairs (arappp.read_seams)."""
    import arappp
    try:
        return [tuple(p) for p in arappp.read_seams(path).tolist()]
    except OSError as ex:
        raise BatchError("seam file {}: cannot read it: {}".format(path, ex.strerror or ex)) from None
    except arappp.MeshError as ex:
        raise BatchError("seam file {}: {}".format(path, ex.reason)) from None


def vertex_map(objs, file_positions):
    """File vertex id -> (object, mesh vertex index).

    Identity when the importer kept the order (checked position by position); otherwise matched by
    position with a KD-tree, because importers may reorder or merge vertices.
    """
    from mathutils import Vector, kdtree
    if len(objs) == 1 and file_positions is not None:
        me = objs[0].data
        if len(me.vertices) == len(file_positions) and all(
                (me.vertices[i].co - Vector(p)).length <= 1e-6 * (1.0 + Vector(p).length)
                for i, p in enumerate(file_positions)):
            return {i: (objs[0], i) for i in range(len(file_positions))}, "identity"
    if file_positions is None:
        # No independent copy of the positions (PLY, glTF): only the importer's order is available.
        counts = sum(len(ob.data.vertices) for ob in objs)
        if len(objs) != 1:
            raise BatchError("a seam file needs a single-object input for this format")
        return {i: (objs[0], i) for i in range(counts)}, "importer order (not verifiable)"
    size = sum(len(ob.data.vertices) for ob in objs)
    tree = kdtree.KDTree(size)
    owners = []
    for ob in objs:
        for v in ob.data.vertices:
            tree.insert(ob.matrix_world @ v.co, len(owners))
            owners.append((ob, v.index))
    tree.balance()
    result = {}
    for i, p in enumerate(file_positions):
        co, idx, dist = tree.find(Vector(p))
        if idx is not None and dist <= 1e-5 * (1.0 + Vector(p).length):
            result[i] = owners[idx]
    return result, "by position"


def mark_seams(objs, file_positions, pairs):
    vmap, how = vertex_map(objs, file_positions)
    keys = {}
    for ob in objs:
        for e in ob.data.edges:
            keys[(ob.name, min(e.vertices), max(e.vertices))] = e
    marked = missing = 0
    for a, b in pairs:
        if a not in vmap or b not in vmap or vmap[a][0] != vmap[b][0]:
            missing += 1
            continue
        ob, ia = vmap[a]
        ib = vmap[b][1]
        e = keys.get((ob.name, min(ia, ib), max(ia, ib)))
        if e is None:
            missing += 1
            continue
        e.use_seam = True
        marked += 1
    return dict(seam_edges=marked, seam_edges_missing=missing, vertex_order=how)


# ---- unwrapping and metrics --------------------------------------------------------------------

def unwrap_objects(objs, args):
    import bpy
    bpy.ops.object.select_all(action='DESELECT')
    for ob in objs:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = objs[0]
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    addon = addon_package()
    t0 = time.perf_counter()
    summary = addon.unwrap_objects(
        bpy.context, bpy.context.objects_in_mode_unique_data, report=_print_report,
        seams_from_uv=args.seams_from_uv, weights=args.weights, fitting=args.fitting,
        iterations=args.iterations, tolerance=args.tolerance,
        use_stretch=args.stretch_theta is not None,
        **(dict(stretch_theta=args.stretch_theta) if args.stretch_theta is not None else {}),
        holes=args.holes, auto_cut=args.auto_cut, no_flip=not args.allow_flip,
        pack_islands=not args.no_pack, margin=args.margin, correct_aspect=False)
    seconds = time.perf_counter() - t0
    bpy.ops.object.mode_set(mode='OBJECT')
    if 'FINISHED' not in summary["status"]:
        # A cancelled run changed nothing; its ERROR lines say why.
        errors = [msg for level, msg in summary["reports"] if level == 'ERROR']
        raise BatchError("; ".join(errors) or "cancelled")
    result = {'FINISHED'}
    return result, seconds, summary


def _print_report(level, message):
    # As Blender prints an operator's reports: "Info: ...", "Warning: ...", "Error: ...".
    print("{}: {}".format(sorted(level)[0].capitalize(), message), file=sys.stderr, flush=True)


def mesh_metrics(ob, skip_faces=()):
    """Distortion of the written UVs, measured by arappp on Blender's own triangulation.

    Faces in ``skip_faces`` were not unwrapped (their islands failed): their UVs are old or absent,
    so they are left out of the figures, and with nothing left the figures are None.
    """
    import numpy as np
    import arappp
    me = ob.data
    me.calc_loop_triangles()
    n = len(me.loop_triangles)
    tris = np.empty(n * 3, dtype=np.int64)
    me.loop_triangles.foreach_get("vertices", tris)
    loops = np.empty(n * 3, dtype=np.int64)
    me.loop_triangles.foreach_get("loops", loops)
    poly = np.empty(n, dtype=np.int64)
    me.loop_triangles.foreach_get("polygon_index", poly)
    keep = np.ones(n, dtype=bool)
    if len(skip_faces):
        keep[np.isin(poly, np.asarray(list(skip_faces), dtype=np.int64))] = False
    tris, loops = tris.reshape(-1, 3)[keep], loops.reshape(-1, 3)[keep]
    m = dict(faces=len(me.polygons), unwrapped_faces=len(me.polygons) - len(skip_faces),
             triangles=int(keep.sum()))
    uvl = me.uv_layers.active
    if m["triangles"] == 0 or uvl is None:
        m.update(angle=None, area=None, l2_stretch=None, flipped=0, finite=True)
        return m
    co = np.empty(len(me.vertices) * 3)
    me.vertices.foreach_get("co", co)
    uv_all = np.empty(len(me.loops) * 2)
    uvl.data.foreach_get("uv", uv_all)
    uv = uv_all.reshape(-1, 2)[loops.ravel()].reshape(-1, 3, 2)
    m.update(arappp.distortion(co.reshape(-1, 3), tris, uv))
    m["finite"] = bool(np.isfinite(uv).all())
    return {k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in m.items()}


def write_output(out, objs):
    try:
        _write_output(out, objs)
    except RuntimeError as ex:  # how a Blender exporter reports a file it cannot write
        raise BatchError("cannot write {}: {}".format(out, blender_error(ex))) from None
    except OSError as ex:
        raise BatchError("cannot write {}: {}".format(out, ex.strerror or ex)) from None


def _write_output(out, objs):
    import bpy
    out.parent.mkdir(parents=True, exist_ok=True)
    ext = out.suffix.lower()
    if ext == ".blend":
        bpy.ops.wm.save_as_mainfile(filepath=str(out), check_existing=False)
    elif ext == ".obj":
        bpy.ops.wm.obj_export(filepath=str(out), export_uv=True, export_materials=False,
                              forward_axis='Y', up_axis='Z', export_selected_objects=False)
    elif ext == ".ply":
        bpy.ops.wm.ply_export(filepath=str(out), export_uv=True, forward_axis='Y', up_axis='Z')
    elif ext in (".glb", ".gltf"):
        bpy.ops.export_scene.gltf(filepath=str(out), export_format='GLB' if ext == ".glb" else 'GLTF_SEPARATE',
                                  export_texcoords=True, export_materials='NONE')
    else:
        raise ValueError("unsupported output {!r}; expected one of {}".format(out.name, ", ".join(OUT_EXTS)))


def write_layout(path, objs):
    """UV layout picture: PNG drawn with matplotlib (Blender's PNG export needs a GPU), or SVG by Blender."""
    import bpy
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".svg":
        bpy.ops.object.select_all(action='DESELECT')
        for ob in objs:
            ob.select_set(True)
        bpy.context.view_layer.objects.active = objs[0]
        bpy.ops.object.mode_set(mode='EDIT')
        bpy.ops.uv.export_layout(filepath=str(path), mode='SVG', size=(1024, 1024), export_all=True)
        bpy.ops.object.mode_set(mode='OBJECT')
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    fig, ax = plt.subplots(figsize=(8, 8), dpi=128)
    n_faces = n_flipped = 0
    for ob in objs:
        me = ob.data
        uvl = me.uv_layers.active
        polys, colors = [], []
        me.calc_loop_triangles()
        flipped_polys = set()
        for lt in me.loop_triangles:
            (ax_, ay), (bx, by), (cx, cy) = (tuple(uvl.data[i].uv) for i in lt.loops)
            if (bx - ax_) * (cy - ay) - (by - ay) * (cx - ax_) < 0:
                flipped_polys.add(lt.polygon_index)
        for p in me.polygons:
            polys.append([tuple(uvl.data[i].uv) for i in p.loop_indices])
            colors.append("#e04040" if p.index in flipped_polys else "#a8c8f0")
        ax.add_collection(PolyCollection(polys, facecolors=colors, edgecolors="#203050", linewidths=0.3))
        n_faces += len(polys)
        n_flipped += len(flipped_polys)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_aspect("equal")
    ax.set_title("ARAP++ UV layout: {} faces, {} with a flipped triangle (red)".format(n_faces, n_flipped))
    fig.savefig(str(path), bbox_inches="tight")
    plt.close(fig)


def run_one(inp, out, args):
    check_input(inp)
    check_output(out, folder=False)
    where = ensure_operator(args.addon_source)
    t0 = time.perf_counter()
    objs, file_positions = import_mesh(inp)
    record = dict(input=str(inp), output=str(out), addon=where, objects=[ob.name for ob in objs])
    # A mesh without a UV map has no old UVs for a failed island to keep.
    had_uv = {ob.name: len(ob.data.uv_layers) > 0 for ob in objs}
    seam_file = args.seams
    if seam_file is None and not args.no_seam_file and str(inp) != "@suzanne":
        guess = inp.with_suffix(".selection.txt")
        seam_file = str(guess) if guess.exists() else None
    if seam_file:
        record.update(mark_seams(objs, file_positions, read_selection_seams(seam_file)))
        record["seam_file"] = seam_file
    status, seconds, summary = unwrap_objects(objs, args)
    # Counted after the unwrap, which marks the seams of --seams-from-uv.
    record["seams_marked"] = sum(e.use_seam for ob in objs for e in ob.data.edges)
    record["seams_from_uv"] = bool(args.seams_from_uv)
    record["status"] = sorted(status)
    record["unwrap_seconds"] = seconds
    record["islands"] = summary.get("islands")
    failed_faces = {name: list(faces) for name, faces in (summary.get("failed_faces") or {}).items()}
    record["failed_islands"] = [
        dict(object=o, faces=n, error=e, old_uvs_kept=had_uv.get(o, True))
        for o, n, e in summary.get("failed", [])]

    # Faces of failed islands on a mesh that had no UV map: with every island failed the map the
    # operator added goes again, so OUT has no UVs rather than zeros; otherwise they hold (0, 0).
    made_up = {}
    for ob in objs:
        skipped = failed_faces.get(ob.name, ())
        if not skipped or had_uv[ob.name]:
            continue
        if len(skipped) >= len(ob.data.polygons) and ob.data.uv_layers.active is not None:
            ob.data.uv_layers.remove(ob.data.uv_layers.active)
            ob.data.update()  # the exporters read the evaluated mesh, which still has the map
        else:
            made_up[ob.name] = len(skipped)
    record["uv_map_removed"] = sorted(ob.name for ob in objs if not had_uv[ob.name] and not ob.data.uv_layers)
    if out.suffix.lower() == ".ply" and record["uv_map_removed"] and any(ob.data.uv_layers for ob in objs):
        # PLY holds one mesh: UVs for some vertices means (0, 0) for the others.
        for name in record["uv_map_removed"]:
            made_up[name] = len(failed_faces[name])

    per_object = {ob.name: mesh_metrics(ob, failed_faces.get(ob.name, ())) for ob in objs}
    record["per_object"] = per_object
    tot_tris = sum(m["triangles"] for m in per_object.values())
    for key in ("angle", "area", "l2_stretch"):
        vals = [(m.get(key), m["triangles"]) for m in per_object.values() if m.get(key) is not None]
        record[key] = sum(v * w for v, w in vals) / tot_tris if vals and tot_tris else None
    record["flipped"] = sum(m["flipped"] for m in per_object.values())
    record["finite"] = all(m["finite"] for m in per_object.values())
    record["faces"] = sum(m["faces"] for m in per_object.values())
    record["unwrapped_faces"] = sum(m["unwrapped_faces"] for m in per_object.values())

    if made_up and not args.allow_partial:
        record["written"] = False
        record["not_written_because"] = (
            "{} not unwrapped and without old UVs to keep; --allow-partial writes them at (0, 0)".format(
                ", ".join('{} faces of "{}"'.format(n, o) for o, n in sorted(made_up.items()))))
    else:
        write_output(out, objs)
        record["written"] = True
        record["faces_at_zero_uv"] = made_up
        drawn = [ob for ob in objs if ob.data.uv_layers.active is not None]
        if args.layout and drawn:
            write_layout(Path(args.layout), drawn)
            record["layout"] = args.layout
        elif args.layout:
            record["layout"] = None
            record["layout_not_written_because"] = "no UVs to draw"
    record["seconds"] = time.perf_counter() - t0
    record["failure"] = failure(record, args.allow_partial)
    if args.metrics:
        write_metrics(args.metrics, record)
    return record


def failure(record, allow_partial):
    """Why this file's result is a failure (the exit status), or None."""
    if "error" in record:
        return record["error"]
    parts = []
    if not record.get("finite", False):
        parts.append("some UVs are not finite")
    failed = record.get("failed_islands") or []
    if failed and (not record.get("islands") or not allow_partial):
        first = failed[0]
        what = "{} island{} failed ({} faces); first: {} faces of \"{}\": {}".format(
            len(failed), "" if len(failed) == 1 else "s", sum(f["faces"] for f in failed),
            first["faces"], first["object"], first["error"])
        if any("auto_cut" in (f["error"] or "") for f in failed):
            what += " (this script's options: --auto-cut, --seams FILE, --seams-from-uv)"
        if not record.get("islands"):
            what = "nothing unwrapped: " + what
        else:
            what += "; --allow-partial accepts the rest"
        parts.append(what)
    if record.get("written") is False:
        parts.append("{} not written: {}".format(record["output"], record["not_written_because"]))
    return "; ".join(parts) or None


def write_metrics(path, data):
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(json_safe(data), indent=2) + "\n")


def json_safe(obj):
    """Strict JSON: non-finite numbers (e.g. the stretch of a degenerate map) become null."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


def print_table(records, stream):
    cols = ("input", "faces", "islands", "failed", "angle", "area", "l2_stretch", "flipped", "seconds")
    rows = []
    for r in records:
        if "error" in r:
            rows.append((Path(r["input"]).name, "-", "-", "-", "-", "-", "-", "-", "error: " + r["error"]))
            continue
        fmt = lambda x: "-" if x is None else ("{:.4g}".format(x) if isinstance(x, float) else str(x))  # noqa: E731
        rows.append((Path(r["input"]).name, fmt(r["faces"]), fmt(r["islands"]), str(len(r["failed_islands"])),
                     fmt(r["angle"]), fmt(r["area"]), fmt(r["l2_stretch"]), fmt(r["flipped"]),
                     "{:.2f}".format(r["unwrap_seconds"])))
    widths = [max(len(c), *(len(row[i]) for row in rows)) for i, c in enumerate(cols)]
    print("  ".join(c.ljust(w) for c, w in zip(cols, widths)), file=stream)
    for row in rows:
        print("  ".join(v.ljust(w) for v, w in zip(row, widths)), file=stream)
    for r in records:
        name = Path(r["input"]).name
        for f in r.get("failed_islands", []):
            if f.get("old_uvs_kept", True):
                what = "kept old UVs of {} faces".format(f["faces"])
            elif f["object"] in r.get("uv_map_removed", ()):
                what = "did not unwrap {} faces (no UV map written)".format(f["faces"])
            else:
                what = "did not unwrap {} faces (no old UVs; {} at (0, 0))".format(
                    f["faces"], "written" if r.get("written") else "not written")
            print("  {}: {} on {}: {}".format(name, what, f["object"], f["error"]), file=stream)
        if r.get("written") is False:
            print("  {}: {} not written: {}".format(name, r["output"], r["not_written_because"]), file=stream)
        if r.get("layout_not_written_because"):
            print("  {}: layout not written: {}".format(name, r["layout_not_written_because"]), file=stream)


def worker_command(inp, out, args, passthrough):
    """The command that runs this script on one file in a fresh Blender (binary or bpy module)."""
    # Inside the Blender binary bpy is already loaded; with the bpy module the parent never loads it
    # (it only dispatches), so each worker is a fresh interpreter either way.
    bpy = sys.modules.get("bpy")
    binary = bpy.app.binary_path if bpy is not None else ""
    base = ([binary, "--background", "--python", __file__, "--"]
            if binary else [sys.executable, __file__])
    return base + [str(inp), str(out), "--json"] + passthrough


def worker_record(path, proc):
    """The record a worker printed, or a readable one-line error when it printed none."""
    try:
        recs = json.loads(proc.stdout)
        if isinstance(recs, list) and len(recs) == 1 and isinstance(recs[0], dict):
            return recs[0]
    except ValueError:
        pass
    lines = [l.strip() for l in (proc.stderr or "").splitlines() if l.strip()]
    prefix = "unwrap.py: {}: ".format(path)
    last = lines[-1] if lines else ""
    if last.startswith(prefix):
        last = last[len(prefix):]
    if proc.returncode < 0:
        why = "the worker was killed by signal {}".format(-proc.returncode)
    else:
        why = "the worker exited with status {} and no result".format(proc.returncode)
    return dict(input=str(path), error="{}{}".format(why, ": " + last if last else ""))


def run_folder(inp, out, args, argv):
    files = sorted(p for p in inp.iterdir() if p.suffix.lower() in MESH_EXTS and p.is_file())
    if not files:
        raise BatchError("no mesh files ({}) in this folder".format(", ".join(MESH_EXTS)))
    check_output(out, folder=True)
    out.mkdir(parents=True, exist_ok=True)
    # Per-file options only; folder-level outputs (--metrics, --layout) are written here.
    passthrough, skip = [], False
    for a in argv[2:]:
        if skip:
            skip = False
            continue
        if a in ("--json",):
            continue
        if a in ("--metrics", "--layout", "--jobs", "--seams"):
            skip = True
            continue
        if a.startswith(("--metrics=", "--layout=", "--jobs=", "--seams=")):
            continue
        passthrough.append(a)

    def one(path):
        target = out / (path.stem + ".obj" if path.suffix.lower() != ".blend" else path.stem + ".blend")
        proc = subprocess.run(worker_command(path, target, args, passthrough), capture_output=True, text=True)
        # The worker's own verdict comes with its record (it had the same --allow-partial).
        return worker_record(path, proc)

    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        return list(pool.map(one, files))


def claim_stdout():
    """From here on fd 1 is stderr; returns a stream on the real stdout for the result alone.

    Blender's C code (operator reports, the importers' and exporters' lines) writes to fd 1, so
    replacing ``sys.stdout`` would not be enough. Whatever was still buffered for fd 1 is flushed
    after the switch, so it lands on stderr too.
    """
    real = os.dup(1)
    os.dup2(2, 1)
    sys.stdout.flush()
    return os.fdopen(real, "w", encoding="utf-8")


def main(argv=None):
    argv = script_args(sys.argv if argv is None else argv)
    args = parse_args(argv)
    result_out = claim_stdout()
    inp = Path(args.input) if args.input != "@suzanne" else "@suzanne"
    out = Path(args.output)
    folder = inp != "@suzanne" and inp.is_dir()
    try:
        if folder:
            records = run_folder(inp, out, args, argv)
        else:
            records = [run_one(inp, out, args)]
    except BatchError as ex:
        records = [dict(input=str(inp), output=str(out), error=str(ex))]
    except ImportError as ex:
        if getattr(ex, "name", None) not in ("bpy", "arappp"):
            raise
        records = [dict(input=str(inp), output=str(out), error="cannot import {} ({}): run this inside Blender "
                        "or with the bpy module, and install arappp (make develop)".format(ex.name, ex))]
    for r in records:
        r.setdefault("failure", failure(r, args.allow_partial))
    if args.metrics and (folder or "error" in records[0]):
        # A file that could not be read still gets its metrics file, saying why it has no figures.
        write_metrics(args.metrics, records if folder else records[0])
    if args.json:
        result_out.write(json.dumps(json_safe(records), allow_nan=False) + "\n")
    elif folder or "error" not in records[0]:
        print_table(records, result_out)
    result_out.flush()
    bad = [r for r in records if r["failure"]]
    for r in bad:
        print("unwrap.py: {}: {}".format(r["input"], r["failure"]), file=sys.stderr)
    sys.stderr.flush()
    return 1 if bad else 0


if __name__ == "__main__":
    code = main()
    if "--" in sys.argv:
        # Inside the Blender binary sys.exit would be swallowed as a script error; exit explicitly.
        sys.stdout.flush()
        os._exit(code)
    sys.exit(code)
