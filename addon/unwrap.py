# SPDX-License-Identifier: GPL-3.0-or-later
"""The unwrap the operator runs, as a plain function: ``unwrap_objects(context, objects, ...)``.

One ``arappp.unwrap`` call per mesh (``solve_mesh``): the selected faces' triangles, with seams and
non-manifold edges as cuts (the edge of the selection is the edge of what is passed), pins, and the
Blender ids errors are to name. The core splits the islands, solves them in parallel and reports
each one. ``unwrap_objects`` then places, writes, packs and summarises; it returns the summary,
which is how scripts (the batch tool, the comparison, the tests) get the result.

Why the add-on still labels islands (``mesh_io.collect_islands``, Blender's own rule): each
island's vertices are numbered in the order its faces first use them, the numbering the core
solved before it took a whole mesh, so every island's UVs stay the same bit for bit (see
docs/DESIGN.md, "The add-on's core call").
"""

import time

import numpy as np

from . import mesh_io
from .settings import ADDON_OPTIONS, CORE_OPTIONS, default_settings, solver_options  # noqa: F401


# ---- the core call -------------------------------------------------------------------------------

class CoreInput:
    """The arrays of one core call over ``islands`` of a mesh.

    Island k owns triangles ``tri_start[k]:tri_start[k + 1]`` (its faces' triangles, in island
    order) and vertices ``vert_start[k]:vert_start[k + 1]``: its own copy of every vertex it uses,
    numbered in order of first use by those triangles. ``verts`` is the Blender vertex of each,
    ``tri_face`` the Blender face of each triangle, ``seams`` the island-interior seams and
    non-manifold edges (island by island), ``pin_ids``/``pin_uv`` the pinned vertices.
    """

    __slots__ = ("V", "tris", "tri_corners", "tri_face", "tri_start", "verts", "vert_start", "seams",
                 "seam_start", "pin_ids", "pin_uv", "pin_start")


def core_input(mesh, islands):
    """``CoreInput`` of ``islands`` (``mesh_io.SelectionIsland``) of ``mesh``; ``mesh_triangles`` must have run."""
    n_isl = len(islands)
    faces = np.concatenate([isl.faces for isl in islands]).astype(np.int64)
    n_faces = np.array([len(isl.faces) for isl in islands], dtype=np.int64)
    all_tris = mesh.n_corners == 3 * mesh.n_faces
    if all_tris:
        # All triangles: face f is triangle f, and owns corners 3f, 3f + 1, 3f + 2.
        tri_corners = mesh.tri_corners[faces]
        n_tris = n_faces
        corners = tri_corners.ravel()
        corner_count = 3 * n_faces
    else:
        per_face = mesh.tri_start[faces + 1] - mesh.tri_start[faces]
        tri_corners = mesh.tri_corners[mesh_io._ranges(mesh.tri_start[faces], per_face)]
        face_isl = np.repeat(np.arange(n_isl), n_faces)
        n_tris = np.bincount(face_isl, weights=per_face, minlength=n_isl).astype(np.int64)
        corners = mesh_io._ranges(mesh.face_start[faces], mesh.face_len[faces])
        corner_count = np.bincount(face_isl, weights=mesh.face_len[faces], minlength=n_isl).astype(np.int64)
    c = CoreInput()
    c.tri_corners = tri_corners
    c.tri_start = np.concatenate(([0], np.cumsum(n_tris)))
    # Blender's indices are non-negative int32: the same bits as uint32, which arappp reads in place.
    c.tri_face = mesh.face_of_corner[tri_corners[:, 0]].view(np.uint32)
    tv = mesh.corner_vert[tri_corners].ravel()
    nv = np.int64(mesh.n_verts)

    # Per-island vertex copies in order of first use. One island: a linear pass over a scratch map.
    if n_isl == 1:
        scratch = mesh.scratch("vert")
        verts = tv[mesh_io._first_uses(tv, scratch)]
        scratch[verts] = np.arange(len(verts), dtype=scratch.dtype)
        try:
            new = scratch[tv].view(np.uint32)
        finally:
            scratch[verts] = -1
        c.verts = verts.view(np.uint32)
        c.vert_start = np.array([0, len(verts)], dtype=np.int64)
        key_sorted = None

        def local(vertex, _isl):
            scratch[c.verts] = np.arange(len(c.verts), dtype=scratch.dtype)
            try:
                return scratch[vertex].astype(np.int64)
            finally:
                scratch[c.verts] = -1
    else:
        # Islands' triangles come one island after another, so first uses over the whole array
        # are first uses within each island, islands in order.
        tri_isl = np.repeat(np.arange(n_isl, dtype=np.int64), n_tris)
        key = np.repeat(tri_isl, 3) * nv + tv
        key_sorted, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        rank = np.empty(len(first), dtype=np.int64)
        by_first = np.argsort(first, kind="stable")
        rank[by_first] = np.arange(len(first), dtype=np.int64)
        new = rank[inverse.ravel()].astype(np.uint32)
        c.verts = (key_sorted[by_first] % nv).astype(np.uint32)
        c.vert_start = np.searchsorted(key_sorted[by_first] // nv, np.arange(n_isl + 1), side="left").astype(np.int64)

        def local(vertex, isl):
            k = isl * nv + np.asarray(vertex, dtype=np.int64)
            return rank[np.searchsorted(key_sorted, k)]
    c.tris = new.reshape(-1, 3)
    c.V = mesh.co[c.verts].astype(np.float64)

    # Cuts inside an island: seams used by two of its faces and non-manifold edges. An edge can be
    # used by two islands only where it is a seam or non-manifold, so only those are counted per island.
    ce = mesh.corner_edge[corners]
    n_use = np.bincount(ce, minlength=mesh.n_edges)
    cand = (n_use >= 2) & (mesh.seam | (n_use > 2))
    pick = cand[ce]
    corner_isl = (np.zeros(len(corners), dtype=np.int64) if n_isl == 1
                  else np.repeat(np.arange(n_isl, dtype=np.int64), corner_count))
    if pick.any():
        k2, cnt = np.unique(corner_isl[pick] * np.int64(mesh.n_edges) + ce[pick], return_counts=True)
        isl_of, edge = k2 // mesh.n_edges, k2 % mesh.n_edges
        keep = (cnt >= 2) & (mesh.seam[edge] | (cnt > 2))
        isl_of, edge = isl_of[keep], edge[keep]
        ev = mesh.edge_verts[edge]
        seams = np.stack([local(ev[:, 0], isl_of), local(ev[:, 1], isl_of)], axis=1)
        if len(seams) and (seams < 0).any():
            raise KeyError("seam vertex outside its island's triangles")
        c.seams = seams.astype(np.uint32).reshape(-1, 2)
        c.seam_start = np.searchsorted(isl_of, np.arange(n_isl + 1), side="left")
    else:
        c.seams = np.zeros((0, 2), dtype=np.uint32)
        c.seam_start = np.zeros(n_isl + 1, dtype=np.int64)

    c.pin_ids = np.zeros(0, dtype=np.int64)
    c.pin_uv = np.zeros((0, 2), dtype=np.float64)
    c.pin_start = np.zeros(n_isl + 1, dtype=np.int64)
    if mesh.pin is not None:
        sel = mesh.pin[corners]
        pc, pisl = corners[sel], corner_isl[sel]
        puv = mesh.pin_uv[pc]
        keep = np.isfinite(puv).all(axis=1)
        pc, pisl, puv = pc[keep], pisl[keep], puv[keep]
        if len(pc):
            vid = local(mesh.corner_vert[pc], pisl)
            if (vid < 0).any():
                raise KeyError("pinned vertex outside its island's triangles")
            # The first finite pinned corner of each vertex, in island order, gives its pin.
            _u, pfirst = np.unique(vid, return_index=True)
            pfirst = np.sort(pfirst)
            c.pin_ids = vid[pfirst].astype(np.int64)
            c.pin_uv = puv[pfirst].astype(np.float64)
            c.pin_start = np.searchsorted(pisl[pfirst], np.arange(n_isl + 1), side="left")
    for k, isl in enumerate(islands):
        isl.tri_count = int(n_tris[k])
        isl.has_pins = bool(c.pin_start[k + 1] > c.pin_start[k])
        isl.tri_corners = tri_corners[c.tri_start[k]:c.tri_start[k + 1]]
    return c


def _call(arappp, c, lo, hi, options):
    """``arappp.unwrap`` over islands ``lo:hi`` of ``c``, ids renumbered from 0, errors in Blender ids."""
    t0, t1 = c.tri_start[lo], c.tri_start[hi]
    v0, v1 = c.vert_start[lo], c.vert_start[hi]
    s0, s1 = c.seam_start[lo], c.seam_start[hi]
    p0, p1 = c.pin_start[lo], c.pin_start[hi]
    whole = lo == 0 and hi == len(c.tri_start) - 1
    tris = c.tris if whole else c.tris[t0:t1] - np.uint32(v0)
    seams = c.seams if whole else c.seams[s0:s1] - np.uint32(v0)
    pins = {int(v) - int(v0): (float(u[0]), float(u[1])) for v, u in zip(c.pin_ids[p0:p1], c.pin_uv[p0:p1])}
    tri_isl = np.repeat(np.arange(lo, hi, dtype=np.uint32), np.diff(c.tri_start[lo:hi + 1]))
    extra = {}
    if options.get("auto_seams") or options.get("auto_cut"):
        # Triangles of one polygon stay in one chart (an overlapping auto-cut disk is split into
        # charts too), or its corners would take UVs from two charts.
        extra["face_groups"] = c.tri_face[t0:t1]
    return arappp.unwrap(
        c.V[v0:v1], tris, seams=seams if len(seams) else None, pins=pins or None, on_island_error="keep",
        # What errors name: Blender's vertex and face ids, and the add-on's 1-based island number.
        vertex_ids=c.verts[v0:v1], face_ids=c.tri_face[t0:t1], face_island=tri_isl + 1,
        **options, **extra)


def solve_mesh(arappp, mesh, islands, options, timings=None):
    """Solve ``islands`` of one mesh with one core call; fill each island's UVs or its ``error``.

    Never raises for a bad island: the caller must be able to keep old UVs and go on. Reads the mesh
    only. ``timings``, a dict, gets the seconds of the core input, the core calls and the rest
    added to its ``input``, ``core`` and ``distribute``. If the call as a whole is refused (pins
    of two islands on one UV, a panic in the core), each island is solved on its own, so the
    defect costs only its island.
    """
    work = [isl for isl in islands if len(isl.faces)]
    if not work:
        return
    clock = _Clock(timings)
    c = core_input(mesh, work)
    clock("input")
    for k, isl in enumerate(work):
        if isl.tri_count == 0:
            isl.error = "no triangles"
    try:
        result = _call(arappp, c, 0, len(work), options)
    except (ValueError, RuntimeError, ArithmeticError, TypeError):
        result = None
    clock("core")
    if result is not None:
        _take(arappp, result, c, work, 0, len(work), mesh, options)
        clock("distribute")
        return
    for k, isl in enumerate(work):
        if isl.tri_count == 0:
            continue
        try:
            one = _call(arappp, c, k, k + 1, options)
        except (ValueError, RuntimeError, ArithmeticError, TypeError) as ex:
            # MeshError is a ValueError; anything the solver rejects stays a per-island problem.
            # RuntimeError is how the binding reports a panic in the core: a bug, not bad input.
            isl.internal_error = isinstance(ex, RuntimeError)
            isl.error = str(ex) or type(ex).__name__
            continue
        finally:
            clock("core")
        _take(arappp, one, c, work, k, k + 1, mesh, options)
        clock("distribute")


def _take(arappp, result, c, islands, lo, hi, mesh, options):
    """Distribute ``result`` (of islands ``lo:hi`` of ``c``) over those islands."""
    t_base, v_base = c.tri_start[lo], c.vert_start[lo]
    tri_isl = np.repeat(np.arange(lo, hi), np.diff(c.tri_start[lo:hi + 1]))
    reports = [[] for _ in range(hi - lo)]
    for rep in result.islands:
        reports[int(tri_isl[int(rep.faces[0])]) - lo].append(rep)
    dup_of = [[] for _ in range(hi - lo)]
    for group in result.duplicate_faces:
        dup_of[int(tri_isl[int(group[0])]) - lo].append(group)
    uv_all = np.asarray(result.uv, dtype=np.float64)
    chart_seams = None
    if result.charts is not None:
        pairs = np.asarray(result.charts.seams, dtype=np.int64).reshape(-1, 2)
        chart_seams = (np.searchsorted(c.vert_start[lo:hi + 1] - v_base, pairs[:, 0], side="right") - 1, pairs)
    for k in range(lo, hi):
        isl = islands[k]
        if isl.error is not None:
            continue
        reps = reports[k - lo]
        errors = [r.error for r in reps if r.error]
        if errors:
            isl.error = "; ".join(errors)
            continue
        a, b = c.tri_start[k] - t_base, c.tri_start[k + 1] - t_base
        uv = uv_all[a:b]
        if uv.shape != (isl.tri_count, 3, 2):
            isl.error = "solver returned UVs of shape {} for {} triangles".format(uv.shape, isl.tri_count)
            continue
        if not np.isfinite(uv).all():
            isl.error = "solver returned non-finite UVs"
            continue
        flips = sum(int((r.metrics or {}).get("flipped", 1)) for r in reps)
        if not isl.has_pins and flips:
            # A global mirror is not a distortion: if the solver's frame is mirrored, flip it back
            # rather than report every face as flipped. (The core returns each island in its own
            # frame and does not do this itself.) With no face flipped the sum is positive: no
            # need to look.
            if _signed_areas(uv).sum() < 0.0:
                uv[:, :, 0] *= -1.0
        # A corner shared by two triangles of a face takes the later triangle's UV, as a per-corner
        # write in triangle order would. Only faces with more than three corners share corners: a
        # triangulation has 3 (n - 2) >= n slots for an n-gon, equal only for triangles.
        flat = isl.tri_corners.ravel()
        uv = uv.reshape(-1, 2)
        if len(flat) != int(mesh.face_len[isl.faces].sum()):
            # First uses in the reversed list are the last uses; ascending, for a cache-friendly gather.
            last = (len(flat) - 1 - mesh_io._first_uses(flat[::-1], mesh.scratch("corner")))[::-1]
            flat, uv = flat[last], uv[last]
        # Otherwise ``uv`` is a view of the call's UVs: islands own disjoint slices of them, so
        # each can be transformed in place.
        isl.corners = flat
        isl.uv = uv
        isl.lo, isl.hi = mesh_io._bounds(uv)
        if len(reps) == 1:
            isl.metrics = dict(reps[0].metrics or {})
        else:
            m = arappp.distortion(c.V[c.vert_start[k]:c.vert_start[k + 1]],
                                  c.tris[c.tri_start[k]:c.tri_start[k + 1]] - np.uint32(c.vert_start[k]),
                                  uv_all[a:b])
            isl.metrics = {key: m[key] for key in ("angle", "area", "l2_stretch", "flipped", "degenerate")}
        isl.overlaps = sum(r.overlaps for r in reps)
        if chart_seams is not None:
            owner, pairs = chart_seams
            isl.charts = len(reps)
            mine = pairs[owner == k - lo] + v_base
            isl.chart_seams = [(int(x), int(y)) for x, y in c.verts[mine].tolist()]
        isl.pin_flips = sum(int(r.pin_flips) for r in reps)
        tri_faces = c.tri_face[c.tri_start[k]:c.tri_start[k + 1]]
        isl.duplicates = [sorted({int(tri_faces[int(t) - a]) for t in group}) for group in dup_of[k - lo]]


class _Clock:
    """Adds the seconds since its last call to ``timings[phase]`` (nothing when ``timings`` is None)."""

    def __init__(self, timings):
        self.timings = timings
        self.last = time.perf_counter()

    def __call__(self, phase):
        now = time.perf_counter()
        if self.timings is not None:
            self.timings[phase] = self.timings.get(phase, 0.0) + (now - self.last)
        self.last = now


def _signed_areas(uv):
    """Twice the signed area of each UV triangle, uv: (T, 3, 2)."""
    a = uv[:, 1] - uv[:, 0]
    b = uv[:, 2] - uv[:, 0]
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


# ---- the whole run -------------------------------------------------------------------------------

def image_aspect(context, ob):
    """(aspx, aspy) of the image the UVs are for, as Blender's Unwrap looks it up."""
    image = None
    space = getattr(context, "space_data", None)
    if space is not None and space.type == 'IMAGE_EDITOR':
        image = space.image
    if image is None:
        mat = ob.active_material
        tree = getattr(mat, "node_tree", None) if mat is not None else None
        if tree is not None:
            node = tree.nodes.active
            if node is None or node.type != 'TEX_IMAGE' or node.image is None:
                node = next((n for n in tree.nodes if n.type == 'TEX_IMAGE' and n.image is not None), None)
            if node is not None:
                image = node.image
    if image is None:
        return 1.0, 1.0
    w, h = image.size
    if w <= 0 or h <= 0:
        return 1.0, 1.0
    return float(w), float(h)


def _set_uv_selected(face, uv_layer):
    if hasattr(face, "uv_select_set"):  # Blender 5.0+: selection lives on the face corners.
        # Selecting a face flushes down to its corners' vertex and edge selection.
        face.uv_select_set(True)
    else:
        for l in face.loops:
            luv = l[uv_layer]
            luv.select = True
            luv.select_edge = True


class _Reports:
    """Collects (level, message) pairs and passes each on to ``report`` (an operator's), if given."""

    def __init__(self, report):
        self.lines = []
        self._report = report

    def __call__(self, level, message):
        self.lines.append((sorted(level)[0], message))
        if self._report is not None:
            self._report(level, message)


def unwrap_objects(context, objects=None, report=None, show_summary=True, **settings):
    """Unwrap the selected faces of ``objects`` (default: ``context.objects_in_mode_unique_data``), in
    Edit Mode, as the ARAP++ operator does; the operator's ``execute`` is this function.

    ``settings`` are the operator's options by name (``default_settings()`` for any not given).
    ``report(level, message)`` receives every status line (an operator passes ``self.report``).
    Returns the summary: ``status`` (['FINISHED'] or ['CANCELLED']), ``reports`` [(level, message)],
    and for a finished run the counts and figures (``islands``, ``faces``, ``triangles``,
    ``seconds``, ``flipped``, ``overlapping``, ``charts``, ``finite``, ``failed`` [(object, faces,
    error)], ``failed_faces`` {object: [Blender face ids]}, ``duplicates``, ``pin_flips``,
    ``options``, ``angle``/``area``/``l2_stretch``, and ``timings``: seconds per phase, ``read``,
    ``label``, ``input`` (the core's arrays), ``core`` (the ``arappp.unwrap`` calls), ``distribute``,
    ``place``, ``write``, ``pack`` and ``report``).
    """
    import bmesh
    reports = _Reports(report)
    unknown = set(settings) - set(CORE_OPTIONS) - set(ADDON_OPTIONS)
    if unknown:
        raise TypeError("unknown option(s): {}".format(", ".join(sorted(unknown))))
    s = dict(default_settings(), **settings)
    objects = list(context.objects_in_mode_unique_data if objects is None else objects)

    def cancelled(message):
        reports({'ERROR'}, message)
        return dict(status=['CANCELLED'], reports=reports.lines)

    try:
        import arappp
    except ImportError as ex:
        return cancelled("ARAP++: the arappp solver is not installed ({})".format(ex))

    t_start = time.perf_counter()
    # Seconds per phase, summed over meshes, for the summary (``timings``) and the benchmark.
    timings = {}
    clock = _Clock(timings)
    if s["seams_from_uv"]:
        problem = _seams_from_uv(context, objects)
        if problem:
            return cancelled("ARAP++: " + problem + "; nothing was changed")

    # Gather every mesh once (objects sharing a mesh come through once).
    work = []
    for ob in objects:
        if ob.type != 'MESH':
            continue
        bm = bmesh.from_edit_mesh(ob.data)
        mesh = mesh_io.read_mesh(ob, bm)
        if not mesh.n_selected:
            continue
        clock("read")
        work.append((ob, bm, mesh, mesh_io.collect_islands(mesh, ob.name)))
        clock("label")

    if not work:
        return cancelled("ARAP++: no selected faces")

    options = solver_options(s)
    # Progress counts faces, one mesh at a time (a mesh is one core call).
    n_faces = sum(mesh.n_selected for _, _, mesh, _ in work)
    wm = context.window_manager
    wm.progress_begin(0, n_faces)
    done = 0
    written = []  # (ob, bm, uv_layer, mesh, islands that succeeded)
    failed = []   # (ob, bm, uv_layer, island)
    # What a failure leaves behind: every island is solved before any UV is written, so
    #  - an island the solver rejects, or on which the core panics, keeps all its old UVs while
    #    the other islands get all their new ones;
    #  - any other exception while solving cancels the whole operation with no UV changed, and
    #    no UV map added.
    # A missing UV map is added before solving, so every island is solved against the map it is
    # written to. Like Blender's Unwrap, a finished run keeps it even on a mesh whose
    # islands all failed; a cancelled run takes it back.
    added = []  # (ob, bm, uv_layer) created by this run
    ob = None
    try:
        for ob, bm, mesh, islands in work:
            uv_layer = bm.loops.layers.uv.active
            if uv_layer is None:
                uv_layer = bm.loops.layers.uv.new("UVMap")
                added.append((ob, bm, uv_layer))
            mesh_io.mesh_triangles(bm, mesh)
            aspx, aspy = image_aspect(context, ob) if s["correct_aspect"] else (1.0, 1.0)
            clock("read")
            solve_mesh(arappp, mesh, islands, options, timings)
            clock.last = time.perf_counter()
            ok = []
            for island in islands:
                if island.error is None:
                    if not island.has_pins and aspx != aspy:
                        if aspx > aspy:
                            mesh_io.transform_island(island, aspy / aspx, 1.0, (0.0, 0.0))
                        else:
                            mesh_io.transform_island(island, 1.0, aspx / aspy, (0.0, 0.0))
                    ok.append(island)
                else:
                    failed.append((ob, bm, uv_layer, island))
            done += mesh.n_selected
            wm.progress_update(done)
            written.append((ob, bm, uv_layer, mesh, ok))
    except Exception as ex:
        for o, bm, uv_layer in added:
            bm.loops.layers.uv.remove(uv_layer)
            bmesh.update_edit_mesh(o.data, loop_triangles=False, destructive=False)
        where = "\"{}\"".format(ob.name) if ob is not None else "set-up"
        return cancelled("ARAP++: unexpected error in {}: {}: {}; no UVs were changed".format(
            where, type(ex).__name__, ex))
    finally:
        wm.progress_end()

    _place_islands([isl for *_, ok in written for isl in ok])
    clock("place")
    # The UVs each mesh holds after the write, for the report; None where it must re-read them.
    wrote = []
    for ob, bm, uv_layer, mesh, ok in written:
        # With packing next, the report re-reads the packed UVs: no need to keep what was written.
        wrote.append(mesh_io.write_uvs(ok, bm, uv_layer, mesh, written=not s["pack_islands"]) if ok else None)
        # Auto Seams' cuts become the mesh's seams, for the artist to see, edit and re-unwrap.
        mesh_io.mark_seams(bm, [e for isl in ok for e in isl.chart_seams])
        bmesh.update_edit_mesh(ob.data, loop_triangles=False, destructive=False)
    clock("write")

    if s["pack_islands"] and any(ok for *_, ok in written):
        _pack(context, written, failed, s, reports)
        # Packing moves, turns and scales islands in float32; a sliver's sign could change.
        wrote = [None] * len(written)
    clock("pack")

    summary = _report(written, failed, time.perf_counter() - t_start, show_summary, options, s, wrote, reports)
    clock("report")
    summary.update(status=['FINISHED'], reports=reports.lines, timings=timings)
    return summary


def _seams_from_uv(context, objects):
    """Mark seams along the active UV map's island boundaries with Blender's own operator.

    Returns what stops it (a mesh with selected faces but no UV map), or None when done.
    """
    import bmesh
    import bpy
    obs = [ob for ob in objects if ob.type == 'MESH' and ob.data.total_face_sel]
    missing = [ob.name for ob in obs if bmesh.from_edit_mesh(ob.data).loops.layers.uv.active is None]
    if missing:
        return "no UV map to take seams from on {}".format(", ".join('"{}"'.format(n) for n in missing))
    if not obs:
        return None
    if not context.scene.tool_settings.use_uv_select_sync:
        # Without sync selection Seams from Islands reads only the selected UVs: select those of
        # the selected faces, as the packer later needs anyway.
        bpy.ops.uv.select_all(action='SELECT')
    try:
        bpy.ops.uv.seams_from_islands(mark_seams=True, mark_sharp=False)
    except RuntimeError as ex:
        return "Seams from Islands failed: {}".format(str(ex).strip())
    return None


def _place_islands(islands):
    """Bring unpinned islands into the unit tile at one common scale.

    Pinned islands stay where their pins put them. Relative island sizes are kept so that texel
    density is uniform; packing (when enabled) then arranges them.
    """
    free = [isl for isl in islands if not isl.has_pins]
    if not free:
        return
    extent = 0.0
    for isl in free:
        lo, hi = mesh_io.island_bounds(isl)
        extent = max(extent, float((hi - lo).max()))
    scale = 1.0 / extent if extent > 0.0 else 1.0
    for isl in free:
        mesh_io.transform_island(isl, scale, scale, (0.0, 0.0))


def _pack(context, written, failed, s, reports):
    """Pack the new islands only: failed islands keep their old UVs, pinned ones stay put."""
    import bmesh
    import bpy
    sync = context.scene.tool_settings.use_uv_select_sync
    hidden = []
    for ob, bm, uv_layer, island in failed:
        for f in mesh_io.bm_faces(bm, island.faces):
            # Hidden faces are invisible to the packer, so old UVs cannot move.
            hidden.append((bm, f, [(l, l.uv_select_vert, l.uv_select_edge) for l in f.loops]
                           if hasattr(f, "uv_select") else None))
            f.hide_set(True)
    if not sync:
        # Without sync selection the packer reads UV selection: select what was unwrapped.
        for ob, bm, uv_layer, mesh, ok in written:
            mesh_io.select_uvs(bm, uv_layer, ok, mesh, _set_uv_selected)
    for ob, *_ in written:
        bmesh.update_edit_mesh(ob.data, loop_triangles=False, destructive=False)
    try:
        bpy.ops.uv.pack_islands(margin=s["margin"], shape_method=s["pack_shape"], pin=True, pin_method='LOCKED')
    except RuntimeError as ex:
        # The unwrap itself is done and valid; an unpackable context should not throw it away.
        reports({'WARNING'}, "ARAP++: islands not packed: {}".format(ex))
    finally:
        for bm, f, uv_sel in hidden:
            f.hide_set(False)
            f.select_set(True)
            if uv_sel is not None:
                for l, sv, se in uv_sel:
                    l.uv_select_vert_set(sv)
                    l.uv_select_edge_set(se)
        for ob, *_ in written:
            bmesh.update_edit_mesh(ob.data, loop_triangles=False, destructive=False)


def _report(written, failed, seconds, show_summary, options, s, wrote, reports):
    n_ok = 0
    n_faces = 0
    n_tris = 0
    flipped = 0
    weighted = {}
    finite = True
    for (ob, bm, uv_layer, mesh, ok), uv in zip(written, wrote):
        # What is in the mesh now, after packing: the counts describe the UVs the user gets.
        if ok and uv is None:
            uv = mesh_io.read_uvs(ob, bm, uv_layer)
        for island in ok:
            n_ok += 1
            n_faces += len(island.faces)
            n_tris += island.tri_count
            island_flipped, island_finite = mesh_io.flipped_and_finite(island, uv, mesh)
            flipped += island_flipped
            finite = finite and island_finite
            for key in ("angle", "area", "l2_stretch"):
                val = (island.metrics or {}).get(key)
                if val is not None:
                    acc = weighted.setdefault(key, [0.0, 0])
                    acc[0] += float(val) * island.tri_count
                    acc[1] += island.tri_count
    parts = ["ARAP++: {} island{}".format(n_ok, "" if n_ok == 1 else "s"),
             "{} faces".format(_count(n_faces)),
             "{:.2f} s".format(seconds)]
    if show_summary:
        for key, label in (("area", "area distortion"), ("angle", "angle distortion")):
            if key in weighted and weighted[key][1]:
                parts.append("{} {:.3g}".format(label, weighted[key][0] / weighted[key][1]))
    parts.append("{} flipped".format(flipped))
    overlapping = [(ob, island) for ob, _bm, _uvl, _mesh, ok in written for island in ok if island.overlaps]
    if overlapping:
        parts.append("{} overlapping".format(len(overlapping)))
    if failed:
        parts.append("{} skipped".format(len(failed)))
    # Faces that cost only themselves: duplicates (each unwrapped on its own) and pins that
    # force flips (held anyway). Named here, since the numbers above do not show them.
    notes = []
    duplicates = []
    pin_flips = 0
    for ob, bm, uv_layer, mesh, ok in written:
        groups = list(mesh.duplicates or []) + [g for island in ok for g in island.duplicates]
        if groups:
            duplicates.append((ob.name, groups))
            shown = "; ".join("faces " + _and(g) for g in groups[:5])
            more = " and {} more groups".format(len(groups) - 5) if len(groups) > 5 else ""
            notes.append("ARAP++: duplicate faces on \"{}\" (same vertices), each unwrapped as an island "
                         "of its own: {}{}".format(ob.name, shown, more))
        for island in ok:
            if island.pin_flips:
                pin_flips += island.pin_flips
                notes.append("ARAP++: the pins of {} on \"{}\" allow no flip-free map: they force {} "
                             "flipped triangle{} (pins held)".format(island.describe(), ob.name, island.pin_flips,
                                                                 "" if island.pin_flips == 1 else "s"))
    summary = dict(
        islands=n_ok, faces=n_faces, triangles=n_tris, seconds=seconds, flipped=flipped,
        overlapping=len(overlapping), charts=sum(isl.charts for *_, ok in written for isl in ok),
        finite=finite, failed=[(ob.name, len(isl.faces), isl.error) for ob, _bm, _uvl, isl in failed],
        # Blender face indices of the failed islands, per object: the batch tool measures and
        # reports the other faces only.
        failed_faces=_failed_faces(failed),
        duplicates=duplicates, pin_flips=pin_flips,
        options=dict(options, pack_islands=s["pack_islands"], margin=s["margin"],
                     pack_shape=s["pack_shape"], correct_aspect=s["correct_aspect"]),
        **{k: (v[0] / v[1] if v[1] else None) for k, v in weighted.items()},
    )
    reports({'INFO'}, ", ".join(parts))
    for note in notes:
        reports({'WARNING'}, note)
    # A panic in the core is a bug to report, not a property of the mesh: always an ERROR, never
    # cut off by the limit (and from a script bpy.ops then raises, so batch runs notice it).
    for ob, _bm, _uvl, island in failed:
        if island.internal_error:
            reports({'ERROR'}, "ARAP++: solver error, kept old UVs of {} on \"{}\": {}".format(
                island.describe(), ob.name, island.error))
    for ob, island in overlapping[:10]:
        reports({'WARNING'}, "ARAP++: {} on \"{}\" overlaps itself ({} crossing{} of its UV boundary); "
                    "add seams there or use Auto Seams".format(island.describe(), ob.name, island.overlaps,
                                                                "" if island.overlaps == 1 else "s"))
    limit = 10
    plain = [(ob, island) for ob, _bm, _uvl, island in failed if not island.internal_error]
    for ob, island in plain[:limit]:
        reports({'WARNING'}, "ARAP++: kept old UVs of {} on \"{}\": {}".format(
            island.describe(), ob.name, island.error))
    if len(plain) > limit:
        reports({'WARNING'}, "ARAP++: {} more islands not unwrapped".format(len(plain) - limit))
    return summary


def _failed_faces(failed):
    out = {}
    for ob, _bm, _uvl, island in failed:
        out.setdefault(ob.name, []).extend(int(f) for f in island.faces)
    return {name: sorted(faces) for name, faces in out.items()}


def _and(ids):
    """"3 and 7", "3, 7 and 9"."""
    ids = [str(i) for i in ids]
    return ids[0] if len(ids) == 1 else "{} and {}".format(", ".join(ids[:-1]), ids[-1])


def _count(n):
    if n >= 10000:
        return "{:.0f}k".format(n / 1000)
    if n >= 1000:
        return "{:.1f}k".format(n / 1000)
    return str(n)
