# SPDX-License-Identifier: GPL-3.0-or-later
"""The demo: ARAP++ beside Blender's ANGLE_BASED and MINIMUM_STRETCH on the same seams, with pictures.

    python blender_scripts/apps_demo.py [IN ...] [--out-dir out] [options]      # with the bpy module
    blender --background --python blender_scripts/apps_demo.py -- [IN ...] [options]

IN is ``@demo`` (the default: Blender's Suzanne, subdivided twice, with a handful of seams this script
marks: down the back of the head and around the ears; the eyes are pieces of their own), ``@suzanne``
(the batch script's Suzanne, cut along Smart UV Project's islands), or any file the batch script
reads (blender_scripts/unwrap.py: .obj .ply .gltf .glb .blend .off, seams from IN.selection.txt).

Each method unwraps the same mesh, with the same seams, into the same UV map, reset to zero before each.
A method fails when its operator does not finish, when an island is left out (a face still at the reset
UVs) or when a UV is not finite; a failed method gets no figures and no pictures, and the script exits 1.
A closed island (no boundary, no seam) is cut first when ``--auto-cut`` is ``auto`` (the default) or
``on``: ARAP++'s auto_cut finds the cut (``arappp.unwrap(auto_cut=True)``) and the demo marks it as seams
on the (triangulated) mesh, so every method gets that same cut. ``--auto-cut off`` stops with exit 2.

For each method that worked: the time of the unwrap call, the area, angle and L2 stretch figures of
``arappp.distortion`` (each UV island scaled to its 3D area first, as in ``make compare``), the
per-face distortion colours (addon/distortion.py) and the remesh facet areas of the paper's Table 5
(addon/remesh.py). Written to OUT_DIR (a prefix ``NAME_`` when several inputs are given):

    index.html                     the page to open first: layouts, renders, distortion maps, table
    summary.png                    the same on one picture
    NAME_uv.obj                    the mesh with ARAP++'s UVs
    layout_METHOD.png              the UV layout, faces coloured by area distortion
    checker_METHOD.png             Cycles render (CPU) with a UV checker through the method's UVs
    distortion_area_METHOD.png     Cycles render of the area distortion colours
    distortion_angle_METHOD.png    Cycles render of the angle distortion colours
    apps_report.json               every figure above

Every picture carries its method, time and figures. ``--no-render`` leaves out the Cycles renders.
"""

import argparse
import html
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import unwrap as batch  # noqa: E402  (the batch script's importers, seams, writers and add-on loading)

METHODS = ("arappp", "angle_based", "minimum_stretch", "conformal")
DEFAULT_METHODS = ("arappp", "angle_based", "minimum_stretch")
LABEL = {"arappp": "ARAP++", "angle_based": "ANGLE_BASED", "conformal": "CONFORMAL",
         "minimum_stretch": "MINIMUM_STRETCH"}
# The faces of Suzanne beyond |x| = 0.85 are her ears: the loop where they meet the head is a seam.
EAR_X = 0.85


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="apps_demo.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("inputs", nargs="*", default=["@demo"])
    ap.add_argument("--out-dir", default="out")
    ap.add_argument("--seams", help="CGAL selection file (one input); default IN.selection.txt when it exists")
    ap.add_argument("--methods", default=",".join(DEFAULT_METHODS),
                    help="comma-separated subset of " + ", ".join(METHODS))
    ap.add_argument("--subdivisions", type=int, default=2, help="subdivision levels of the @demo Suzanne")
    ap.add_argument("--resolution", type=int, default=1024, help="render width and height in pixels")
    ap.add_argument("--samples", type=int, default=8, help="Cycles samples of the checker renders")
    ap.add_argument("--no-denoise", action="store_true", help="no OpenImageDenoise on the checker renders")
    ap.add_argument("--tiles", type=float, default=8.0, help="checker repeats across the UV tile")
    ap.add_argument("--pattern", default="UV_GRID", choices=["UV_GRID", "COLOR_GRID"],
                    help="Blender's generated checker image")
    ap.add_argument("--remesh-resolution", type=int, default=32,
                    help="remesh cells along the square root of the UV area")
    ap.add_argument("--remesh-kind", default="QUAD", choices=["QUAD", "TRI"])
    ap.add_argument("--no-render", action="store_true", help="figures and layouts only, no Cycles render")
    ap.add_argument("--auto-cut", default="auto", choices=["auto", "on", "off", "1", "0", "yes", "no"],
                    help="cut closed islands (auto: when the input has any); off: stop if there are")
    ap.add_argument("--addon-source", action="store_true", help="use addon/ from this checkout")
    args = ap.parse_args(argv)
    args.auto_cut = {"1": "on", "0": "off", "yes": "on", "no": "off"}.get(args.auto_cut, args.auto_cut)
    return args


def addon_modules(force_source):
    import bpy
    if force_source or not hasattr(bpy.types, "OBJECT_OT_arappp_remesh"):
        batch.ensure_operator(force_source=True)
    for name, mod in list(sys.modules.items()):
        if name.endswith("arap_pp_uv.apps"):
            base = name[:-len(".apps")]
            return sys.modules[base + ".preview"], sys.modules[base + ".distortion"], sys.modules[base + ".remesh"]
    raise RuntimeError("the ARAP++ UV add-on's apps module is not loaded")


# ---- the demo mesh --------------------------------------------------------------------------------

def demo_suzanne(levels):
    """Blender's monkey with the seams an artist would start from, then subdivided (seams follow)."""
    import bpy
    import numpy as np
    batch.clear_scene()
    bpy.ops.mesh.primitive_monkey_add()
    ob = bpy.context.object
    ob.name = "Suzanne"
    me = ob.data
    co = np.array([v.co[:] for v in me.vertices])
    ears = np.array([abs(p.center.x) > EAR_X for p in me.polygons])
    edge_faces = {}
    for p in me.polygons:
        for k in p.edge_keys:
            edge_faces.setdefault(k, []).append(p.index)
    for e in me.edges:
        a, b = e.vertices
        # Down the back of the head: the mirror line behind the crown (y > 0), from the top to the neck.
        back = abs(co[a, 0]) < 1e-6 and abs(co[b, 0]) < 1e-6 and min(co[a, 1], co[b, 1]) > 0.05
        fs = edge_faces.get(tuple(sorted((a, b))), [])
        ear_root = len(fs) == 2 and ears[fs[0]] != ears[fs[1]]
        e.use_seam = bool(back or ear_root)
    if levels > 0:
        mod = ob.modifiers.new("Subdivision", 'SUBSURF')
        mod.levels = mod.render_levels = levels
        bpy.ops.object.modifier_apply(modifier=mod.name)  # split edges keep their seam flag
    return [ob]


def closed_islands(ob):
    """Islands (as Blender's Unwrap splits them: seams, non-manifold edges; `arappp.face_islands`) with no
    boundary edge and no seam edge, as arrays of face indices."""
    import numpy as np
    import arappp
    me = ob.data
    n_poly, n_edge = len(me.polygons), len(me.edges)
    starts = np.empty(n_poly, np.int32)
    me.polygons.foreach_get("loop_start", starts)
    loop_edge = np.empty(len(me.loops), np.int32)
    me.loops.foreach_get("edge_index", loop_edge)
    seam = np.zeros(n_edge, bool)
    me.edges.foreach_get("use_seam", seam)
    face_start = np.append(starts, len(me.loops)).astype(np.int32)
    # An island whose every edge is used by exactly two of its corners and is no seam has no boundary.
    open_edge = seam | (np.bincount(loop_edge, minlength=n_edge) != 2)
    islands = arappp.face_islands(face_start, loop_edge, seam=seam, edge_count=n_edge)
    return [faces for faces in islands
            if not open_edge[np.concatenate([loop_edge[face_start[f]:face_start[f + 1]] for f in faces])].any()]


def cut_closed(objs, mode, distortion):
    """Mark an auto_cut of every closed island as seams (triangulating its mesh); returns what was done."""
    import bmesh
    import numpy as np
    import arappp
    done = []
    for ob in objs:
        closed = closed_islands(ob)
        if not closed:
            continue
        if mode == "off":
            raise SystemExit("apps_demo: {!r} has {} closed island(s) (no boundary, no seam); give it seams, or "
                             "run with --auto-cut on (make demo AUTO_CUT=1)".format(ob.name, len(closed)))
        # The cut runs along triangle edges; triangulating first makes every one of them a mesh edge.
        bm = bmesh.new()
        bm.from_mesh(ob.data)
        bmesh.ops.triangulate(bm, faces=bm.faces[:])
        bm.to_mesh(ob.data)
        bm.free()
        me = ob.data
        if not me.uv_layers:
            me.uv_layers.new(name="UVMap")
        V, F, _uv, _poly = distortion.mesh_triangles(me)
        ev = np.empty(2 * len(me.edges), np.int64)
        me.edges.foreach_get("vertices", ev)
        ev = ev.reshape(-1, 2)
        seam = np.zeros(len(me.edges), bool)
        me.edges.foreach_get("use_seam", seam)
        r = arappp.unwrap(V, F, seams=ev[seam], auto_cut=True, on_island_error="keep")
        pairs = [isl.auto_seams for isl in r.islands if len(isl.auto_seams)]
        pairs = np.sort(np.concatenate(pairs).astype(np.int64), axis=1) if pairs else np.zeros((0, 2), np.int64)
        key = np.sort(ev, axis=1) @ np.array([len(V), 1])
        flags = np.isin(key, pairs @ np.array([len(V), 1]))
        me.edges.foreach_set("use_seam", seam | flags)
        me.update()
        done.append(dict(object=ob.name, closed_islands=len(closed), seam_edges=int(flags.sum()),
                         seam_length=float(sum(isl.auto_seam_length for isl in r.islands))))
    return done


# ---- unwrapping and measuring ----------------------------------------------------------------------

def reset_uvs(objs):
    import numpy as np
    for ob in objs:
        if not ob.data.uv_layers:
            ob.data.uv_layers.new(name="UVMap")
        ob.data.uv_layers.active.data.foreach_set("uv", np.zeros(2 * len(ob.data.loops), np.float32))


def unwrap_with(objs, method):
    """Run one method on every face; returns (status, seconds, the ARAP++ operator's summary or None)."""
    import bpy
    bpy.ops.object.select_all(action='DESELECT')
    for ob in objs:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = objs[0]
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    t0 = time.perf_counter()
    summary = None
    try:
        if method == "arappp":
            # Through bpy.ops, as Blender's own methods below, so the times compare alike.
            status, summary = batch.run_operator(pack_islands=True, margin=0.001, correct_aspect=False)
        else:
            status = bpy.ops.uv.unwrap(method=method.upper(), margin=0.001, correct_aspect=False)
    except RuntimeError as ex:  # an operator that reports an error raises from a script
        status = {"ERROR: {}".format(str(ex).strip().splitlines()[-1])}
    seconds = time.perf_counter() - t0
    bpy.ops.object.mode_set(mode='OBJECT')
    return sorted(status), seconds, summary


def what_failed(objs, status, summary):
    """Why a method's map cannot be shown, or None: not finished, faces left out, UVs not finite."""
    import numpy as np
    if status != ["FINISHED"]:
        return "operator returned {}".format(", ".join(status))
    if summary and summary.get("failed"):
        o, n, err = summary["failed"][0]
        return "{} island(s) not unwrapped, e.g. {} faces of {!r}: {}".format(len(summary["failed"]), n, o, err)
    for ob in objs:
        me = ob.data
        uv = np.empty(2 * len(me.loops), np.float32)
        me.uv_layers.active.data.foreach_get("uv", uv)
        uv = uv.reshape(-1, 2)
        if not np.isfinite(uv).all():
            return "non-finite UVs on {!r}".format(ob.name)
        totals = np.empty(len(me.polygons), np.int64)
        me.polygons.foreach_get("loop_total", totals)
        face = np.repeat(np.arange(len(me.polygons)), totals)
        moved = np.bincount(face, weights=(uv != 0).any(axis=1), minlength=len(me.polygons)) > 0
        if not moved.all():
            return "{} of {} faces of {!r} were left at the reset UVs (not unwrapped)".format(
                int((~moved).sum()), len(moved), ob.name)
    return None


def measure(objs, distortion):
    """arappp.distortion over all objects (uv_measure.measure: islands at their 3D scale) and flips."""
    import numpy as np
    import uv_measure as uvm
    Vs, Fs, UVs, off = [], [], [], 0
    for ob in objs:
        co, tv, tuv, _ = distortion.mesh_triangles(ob.data)
        Vs.append(co)
        Fs.append(tv + off)
        UVs.append(tuv)
        off += len(co)
    V, F, uv = np.concatenate(Vs), np.concatenate(Fs), np.concatenate(UVs)
    m = uvm.measure(V, F, uv)
    return {k: (float(v) if isinstance(v, (float, np.floating)) else int(v) if isinstance(v, (np.integer,)) else v)
            for k, v in m.items()}


def remesh_stats(objs, distortion, remesh, resolution, kind):
    out = {}
    for ob in objs:
        co, tv, tuv, _ = distortion.mesh_triangles(ob.data)
        verts, faces, _isl = remesh.remesh(co, tv, tuv, resolution=resolution, kind=kind)
        out[ob.name] = remesh.area_stats(verts, faces)
    return out


# ---- pictures ---------------------------------------------------------------------------------------

def caption(entry):
    m = entry["metrics"]
    return "{}   {:.2f} s   area {:.4f}   angle {:.4f}   L2 stretch {:.4f}   flipped {}".format(
        LABEL[entry["method"]], entry["unwrap_seconds"], m["area"], m["angle"], m["l2_stretch"], m["flipped"])


def annotate(png, title, text, out_path):
    """The picture at its own pixel size with a caption strip below (method, time, figures)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt
    img = mpimg.imread(str(png))
    h, w = img.shape[:2]
    strip = max(60, w // 14)
    fig = plt.figure(figsize=(w / 100, (h + strip) / 100), dpi=100)
    ax = fig.add_axes([0, strip / (h + strip), 1, h / (h + strip)])
    ax.imshow(img)
    ax.set_axis_off()
    fig.text(0.01, (strip * 0.62) / (h + strip), title, fontsize=max(8, w // 60), weight="bold", va="center")
    fig.text(0.01, (strip * 0.24) / (h + strip), text, fontsize=max(7, w // 75), va="center")
    fig.savefig(str(out_path), dpi=100)
    plt.close(fig)


def layout_picture(objs, distortion, entry, out_path, size=1024):
    """UV faces filled with their area distortion colour (the scale of the renders), thin edges."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.collections import PolyCollection
    fig = plt.figure(figsize=(size / 100, (size + 90) / 100), dpi=100)
    ax = fig.add_axes([0.02, 90 / (size + 90), 0.96, (size - 20) / (size + 90)])
    for ob in objs:
        me = ob.data
        area, _angle, _deg = distortion.face_distortion(me)
        uv = np.empty(2 * len(me.loops))
        me.uv_layers.active.data.foreach_get("uv", uv)
        uv = uv.reshape(-1, 2)
        polys = [uv[p.loop_start:p.loop_start + p.loop_total] for p in me.polygons]
        ax.add_collection(PolyCollection(polys, facecolors=distortion.area_colors(area, linear=False),
                                         edgecolors=(0.1, 0.1, 0.2, 0.35), linewidths=0.15))
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    fig.text(0.02, 60 / (size + 90), "{} UV layout, faces coloured by area distortion".format(LABEL[entry["method"]]),
             fontsize=14, weight="bold", va="center")
    fig.text(0.02, 25 / (size + 90), caption(entry), fontsize=11, va="center")
    fig.savefig(str(out_path), dpi=100)
    plt.close(fig)


def summary_picture(record, out_path):
    """One picture: a table of the figures, then a column per method (layout, checker, area, angle)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt
    entries = [e for e in record["methods"].values()]
    kinds = [k for k in ("layout", "checker", "area", "angle") if any(k in e.get("files", {}) for e in entries)]
    n = len(entries)
    fig = plt.figure(figsize=(5.0 * n, 2.0 + 5.0 * len(kinds)), dpi=110)
    top = 2.0 / (2.0 + 5.0 * len(kinds))
    tab = fig.add_axes([0.02, 1 - top * 0.95, 0.96, top * 0.75])
    tab.set_axis_off()
    cols = ["method", "time (s)", "area", "angle", "L2 stretch", "flipped", "remesh max/min"]
    cells = []
    for e in entries:
        if e.get("failed"):
            cells.append([LABEL[e["method"]], "failed", "-", "-", "-", "-", "-"])
            continue
        m = e["metrics"]
        ratios = [st["ratio"] for st in e.get("remesh", {}).values() if st.get("ratio")]
        cells.append([LABEL[e["method"]], "{:.2f}".format(e["unwrap_seconds"]), "{:.4f}".format(m["area"]),
                      "{:.4f}".format(m["angle"]), "{:.4f}".format(m["l2_stretch"]), str(m["flipped"]),
                      "{:.2f}".format(max(ratios)) if ratios else "-"])
    t = tab.table(cellText=cells, colLabels=cols, loc="center", cellLoc="center")
    t.auto_set_font_size(False)
    t.set_fontsize(11)
    t.scale(1, 1.6)
    tab.set_title("{}: ARAP++ against Blender's unwraps on the same seams (lower is better; area, angle and L2 "
                  "by arappp.distortion)".format(record["name"]), fontsize=13)
    h = (1 - top) / len(kinds)
    for col, e in enumerate(entries):
        for row, kind in enumerate(kinds):
            ax = fig.add_axes([col / n + 0.005, 1 - top - (row + 1) * h + 0.005, 1 / n - 0.01, h - 0.01])
            ax.set_axis_off()
            p = e.get("files", {}).get(kind)
            if p:
                ax.imshow(mpimg.imread(str(Path(record["out_dir"]) / p)))
            else:
                ax.text(0.5, 0.5, "{}: {}".format(LABEL[e["method"]], e.get("failed") or "not rendered"),
                        ha="center", va="center", wrap=True, fontsize=10)
    fig.savefig(str(out_path))
    plt.close(fig)


def index_html(records, out_path):
    parts = ["<!doctype html><meta charset='utf-8'><title>ARAP++ UV demo</title>",
             "<style>body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse}"
             "td,th{border:1px solid #aaa;padding:.3em .7em;text-align:right}th:first-child,td:first-child"
             "{text-align:left}img{width:100%;height:auto}.grid{display:grid;gap:8px}</style>",
             "<h1>ARAP++ UV demo</h1>",
             "<p>ARAP++ (Wang et al. 2016) beside Blender's own unwraps on the same seams. Every figure was "
             "measured in this run: the time of the unwrap call, and area, angle and L2 stretch by "
             "<code>arappp.distortion</code> (each UV island scaled to its 3D area first). Lower is better "
             "(L2 stretch: 1 is ideal). Remesh max/min: the paper's Table 5, facet areas of a regular lattice "
             "laid over the UVs.</p>"]
    for r in records:
        entries = list(r["methods"].values())
        parts.append("<h2>{}</h2><p>{}</p>".format(html.escape(r["name"]), html.escape(r["description"])))
        parts.append("<table><tr><th>method</th><th>time (s)</th><th>area</th><th>angle</th><th>L2 stretch</th>"
                     "<th>flipped</th><th>remesh max/min</th></tr>")
        for e in entries:
            if e.get("failed"):
                parts.append("<tr><td>{}</td><td colspan=6 style='text-align:left'>failed: {}</td></tr>".format(
                    LABEL[e["method"]], html.escape(e["failed"])))
                continue
            m = e["metrics"]
            ratios = [st["ratio"] for st in e.get("remesh", {}).values() if st.get("ratio")]
            parts.append("<tr><td>{}</td><td>{:.2f}</td><td>{:.4f}</td><td>{:.4f}</td><td>{:.4f}</td><td>{}</td>"
                         "<td>{}</td></tr>".format(LABEL[e["method"]], e["unwrap_seconds"], m["area"], m["angle"],
                                                   m["l2_stretch"], m["flipped"],
                                                   "{:.2f}".format(max(ratios)) if ratios else "-"))
        parts.append("</table>")
        for kind, title in (("layout", "UV layouts, faces coloured by area distortion (blue compressed, white "
                                       "exact, red enlarged)"),
                            ("checker", "Checker through the UVs (Cycles): even squares mean even texel density"),
                            ("area", "Area distortion on the surface (blue compressed, white exact, red enlarged)"),
                            ("angle", "Angle distortion on the surface (white conformal, red sheared)")):
            shown = [e for e in entries if kind in e.get("files", {})]
            if not shown:
                continue
            parts.append("<h3>{}</h3><div class='grid' style='grid-template-columns:repeat({},1fr)'>".format(
                title, len(entries)))
            for e in entries:
                p = e.get("files", {}).get(kind)
                parts.append("<a href='{0}'><img src='{0}' alt='{1}'></a>".format(html.escape(p), LABEL[e["method"]])
                             if p else "<p>{}: {}</p>".format(LABEL[e["method"]], html.escape(e.get("failed") or "-")))
            parts.append("</div>")
        if r.get("mesh_file"):
            parts.append("<p>The mesh with ARAP++'s UVs: <a href='{0}'>{0}</a>. All figures: "
                         "<a href='apps_report.json'>apps_report.json</a>.</p>".format(html.escape(r["mesh_file"])))
    Path(out_path).write_text("\n".join(parts) + "\n")


# ---- one input ------------------------------------------------------------------------------------

def describe(inp, args, objs, cuts):
    faces = sum(len(ob.data.polygons) for ob in objs)
    seams = sum(e.use_seam for ob in objs for e in ob.data.edges)
    if inp == "@demo":
        text = ("Blender's Suzanne, subdivided {} time(s) ({} faces), with {} seam edges: down the back of the "
                "head and around the ears; the eyes are pieces of their own.".format(args.subdivisions, faces, seams))
    else:
        text = "{}: {} faces, {} seam edges.".format(inp, faces, seams)
    for c in cuts:
        text += " {} closed island(s) of {!r} were cut by ARAP++'s auto_cut (the mesh triangulated first; {} " \
                "seam edges, length {:.3g}), and every method got that cut.".format(c["closed_islands"], c["object"], c["seam_edges"],
                                                       c["seam_length"])
    return text


def run_input(inp, args, modules, out_dir, prefix):
    preview, distortion, remesh = modules
    name = "suzanne" if inp in ("@demo", "@suzanne") else Path(inp).stem
    if inp == "@demo":
        objs, file_positions = demo_suzanne(args.subdivisions), None
    else:
        objs, file_positions = batch.import_mesh(inp if inp == "@suzanne" else Path(inp))
    record = dict(input=str(inp), name=name, objects=[ob.name for ob in objs], methods={}, out_dir=str(out_dir))
    seam_file = args.seams
    if seam_file is None and not inp.startswith("@"):
        guess = Path(inp).with_suffix(".selection.txt")
        seam_file = str(guess) if guess.exists() else None
    if seam_file:
        record.update(batch.mark_seams(objs, file_positions, batch.read_selection_seams(seam_file)))
    record["auto_cut"] = cut_closed(objs, args.auto_cut, distortion)
    record["seams_marked"] = sum(e.use_seam for ob in objs for e in ob.data.edges)
    record["description"] = describe(inp, args, objs, record["auto_cut"])
    for ob in objs:
        ob.data.shade_smooth()
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise SystemExit("apps_demo: unknown method(s) {}; choose from {}".format(", ".join(unknown), ", ".join(METHODS)))
    checker = None if args.no_render else preview.checker_material(args.pattern, 1024, args.tiles)
    for method in methods:
        reset_uvs(objs)
        status, seconds, summary = unwrap_with(objs, method)
        entry = dict(method=method, status=status, unwrap_seconds=seconds, files={})
        record["methods"][method] = entry
        failed = what_failed(objs, status, summary)
        if failed:
            entry["failed"] = failed
            print("apps_demo: {} on {} failed: {}".format(LABEL[method], name, failed), flush=True)
            continue
        entry["metrics"] = measure(objs, distortion)
        entry["distortion"] = {ob.name: distortion.write_distortion(ob.data) for ob in objs}
        entry["remesh"] = remesh_stats(objs, distortion, remesh, args.remesh_resolution, args.remesh_kind)
        if method == "arappp":
            mesh_file = out_dir / "{}_uv.obj".format(prefix + name)
            batch.write_output(mesh_file, objs)
            record["mesh_file"] = mesh_file.name
        files = entry["files"]
        files["layout"] = "{}layout_{}.png".format(prefix, method)
        layout_picture(objs, distortion, entry, out_dir / files["layout"])
        if not args.no_render:
            shots = (("checker", "{}checker_{}.png", dict(material=checker, samples=args.samples,
                                                         denoise=not args.no_denoise),
                      "{}: checker through the UVs"),
                     ("area", "{}distortion_area_{}.png", dict(), "{}: area distortion (blue shrunk, red enlarged)"),
                     ("angle", "{}distortion_angle_{}.png", dict(), "{}: angle distortion (red sheared)"))
            for kind, pattern, kw, title in shots:
                path = out_dir / pattern.format(prefix, method)
                t0 = time.perf_counter()
                if kind == "checker":
                    preview.render_preview(objs, path, args.resolution, **kw)
                else:
                    # Flat emission colours: a few samples anti-alias them; noise-free without a denoiser.
                    preview.render_distortion(objs, path, kind, resolution=args.resolution, samples=4)
                entry.setdefault("render_seconds", {})[kind] = time.perf_counter() - t0
                annotate(path, title.format(LABEL[method]), caption(entry), path)
                files[kind] = path.name
    if record["methods"]:
        summary_file = out_dir / (prefix + "summary.png")
        summary_picture(record, summary_file)
        record["summary"] = summary_file.name
    return record


def print_table(records):
    print("{:<12} {:<16} {:>8} {:>8} {:>8} {:>10} {:>8} {:>14}".format(
        "mesh", "method", "time (s)", "area", "angle", "L2 stretch", "flipped", "remesh max/min"))
    for r in records:
        for method, e in r["methods"].items():
            if e.get("failed"):
                print("{:<12} {:<16} failed: {}".format(r["name"][:12], LABEL[method], e["failed"]))
                continue
            m = e["metrics"]
            ratios = [st["ratio"] for st in e["remesh"].values() if st.get("ratio")]
            print("{:<12} {:<16} {:>8.2f} {:>8.4f} {:>8.4f} {:>10.4f} {:>8} {:>14}".format(
                r["name"][:12], LABEL[method], e["unwrap_seconds"], m["area"], m["angle"], m["l2_stretch"],
                m["flipped"], "{:.2f}".format(max(ratios)) if ratios else "-"))


def main(argv=None):
    argv = batch.script_args(sys.argv if argv is None else argv)
    args = parse_args(argv)
    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    modules = addon_modules(args.addon_source)
    t0 = time.perf_counter()
    records = []
    for inp in args.inputs:
        prefix = "" if len(args.inputs) == 1 else (Path(inp).stem if not inp.startswith("@") else inp[1:]) + "_"
        records.append(run_input(inp, args, modules, out_dir, prefix))
    print_table(records)
    index_html(records, out_dir / "index.html")
    report = dict(seconds=time.perf_counter() - t0, inputs=records)
    (out_dir / "apps_report.json").write_text(json.dumps(batch.json_safe(report), indent=2) + "\n")
    failed = [(r["name"], m) for r in records for m, e in r["methods"].items() if e.get("failed")]
    print("apps_demo: wrote {} ({:.0f} s){}".format(out_dir / "index.html", report["seconds"],
                                                     "; FAILED: " + ", ".join("{} on {}".format(LABEL[m], n)
                                                                             for n, m in failed) if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    try:
        code = main()
    except SystemExit as ex:  # a clear stop (closed mesh with --auto-cut off, bad method): message, exit 2
        if isinstance(ex.code, str):
            print(ex.code, file=sys.stderr)
            code = 2
        else:
            code = ex.code or 0
    if "--" in sys.argv:
        sys.stdout.flush()
        import os
        os._exit(code)
    sys.exit(code)
