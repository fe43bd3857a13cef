# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading a mesh file (and its seams) into Blender's scene, and writing the result.

Every output is written under a temporary name in its folder and renamed over the target, so a reader (or
a crash in the middle of an export) never sees a half-written file.
"""

import math
import os
from pathlib import Path

from . import MESH_EXTS, OUT_EXTS, BatchError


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
        check_finite(file_positions)
    elif ext == ".ply":
        bpy.ops.wm.ply_import(filepath=str(path), forward_axis='Y', up_axis='Z')
    elif ext in (".gltf", ".glb"):
        bpy.ops.import_scene.gltf(filepath=str(path))
    elif ext == ".off":
        verts, faces = read_off(path)
        check_finite(verts)  # before Mesh.validate, which would zero them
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


def check_finite(positions):
    """Refuse a file with a NaN or infinite coordinate, which Blender's OBJ importer and ``Mesh.validate``
    turn into 0 (a made-up vertex instead of an error); for the other formats the solver names it."""
    if positions is None:
        return
    for i, p in enumerate(positions):
        if not all(math.isfinite(c) for c in p):
            raise BatchError("vertex {} has a non-finite coordinate ({}) in the file".format(
                i, ", ".join(repr(float(c)) for c in p)))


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


def temporary_dir(out):
    """Where ``out`` is written before the rename: a hidden folder beside it (so the rename is atomic),
    named after it and this process's id (so two workers never share one). The exporter writes
    ``out``'s very name inside it, so files that refer to each other (a .gltf and its .bin) agree."""
    out = Path(out)
    return out.with_name(".{}.part-{}".format(out.name, os.getpid()))


def partial_files(out):
    """The temporary folders a killed writer of ``out`` may have left behind."""
    out = Path(out)
    return sorted(out.parent.glob(".{}.part-*".format(glob_escape(out.name))))


def glob_escape(name):
    return "".join("[{}]".format(c) if c in "*?[]" else c for c in name)


def remove_partial(out):
    """Remove what a killed writer of ``out`` left behind; the target itself is never touched."""
    import shutil
    for p in partial_files(out):
        shutil.rmtree(p, ignore_errors=True)


def write_output(out, objs):
    """Export ``objs`` to ``out`` (its extension says the format) in a temporary folder, then rename
    each file into place, the main one last."""
    import shutil
    out = Path(out)
    tmp = temporary_dir(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir()
        _write_output(tmp / out.name, objs)
        if not (tmp / out.name).is_file():
            raise BatchError("cannot write {}: the exporter wrote nothing".format(out))
        for p in sorted(tmp.iterdir(), key=lambda p: p.name == out.name):
            os.replace(p, out.parent / p.name)
    except RuntimeError as ex:  # how a Blender exporter reports a file it cannot write
        raise BatchError("cannot write {}: {}".format(out, blender_error(ex))) from None
    except OSError as ex:
        raise BatchError("cannot write {}: {}".format(out, ex.strerror or ex)) from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _write_output(out, objs):
    import bpy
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

