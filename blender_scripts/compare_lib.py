# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared code of the comparison (compare.py), the benchmark (bench.py) and tests/test_blender_compare.py.

Every method's result is reduced to the same thing, per-corner UVs (F, 3, 2) in the input face order,
and measured by ONE function, :func:`measure` (``arappp.distortion``). Blender's unwraps run on a bpy mesh
built with ``from_pydata`` from the very same vertex and face arrays, so loop ``3 f + k`` is corner ``k``
of face ``f`` and no re-matching is needed (checked in :func:`read_loop_uvs`).
"""

import math
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
SHARED_MESHES = REPO.parent / "shared" / "meshes"

BLENDER_METHODS = ("ANGLE_BASED", "CONFORMAL", "MINIMUM_STRETCH")

# Closed shared meshes and the seam file that cuts each to a disk. Open meshes are used as they are:
# their seam files (lion*.selection.txt) are slits, not cuts; only closed meshes take a seam file.
SEAM_FILES = {"blob-closed": "blob.selection.txt"}


# ---- meshes ---------------------------------------------------------------------------------------

class Mesh:
    """A triangle mesh with optional seams (vertex-id pairs), plus how it was obtained."""

    def __init__(self, name, vertices, faces, seams=None, source="", note=""):
        self.name = name
        self.V = np.ascontiguousarray(vertices, dtype=np.float64)
        self.F = np.ascontiguousarray(faces, dtype=np.int64)
        self.seams = None if seams is None or len(seams) == 0 else np.asarray(seams, dtype=np.int64).reshape(-1, 2)
        self.source = source
        self.note = note

    @property
    def boundary_loops(self):
        return boundary_loop_count(self.F)

    def __repr__(self):
        return "Mesh({}, V={}, F={})".format(self.name, len(self.V), len(self.F))


def read_off(path):
    tokens = [t for line in open(path) for t in line.split("#")[0].split()]
    if tokens[0] != "OFF":
        raise ValueError("{}: not an OFF file".format(path))
    nv, nf = int(tokens[1]), int(tokens[2])
    V = np.array(tokens[4:4 + 3 * nv], dtype=np.float64).reshape(nv, 3)
    pos = 4 + 3 * nv
    F = []
    for _ in range(nf):
        k = int(tokens[pos])
        if k != 3:
            raise ValueError("{}: face with {} corners; the shared meshes are triangles".format(path, k))
        F.append(tokens[pos + 1:pos + 4])
        pos += 1 + k
    return V, np.array(F, dtype=np.int64)


def read_obj(path):
    """Positions and triangles of an OBJ in file order (only ``v`` and ``f``; ``vt`` ignored)."""
    V, F = [], []
    for line in open(path, errors="replace"):
        if line.startswith("v "):
            V.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            ids = [int(t.split("/")[0]) for t in line.split()[1:]]
            ids = [i - 1 if i > 0 else len(V) + i for i in ids]
            for k in range(1, len(ids) - 1):  # fan, though the shared OBJs are triangles
                F.append([ids[0], ids[k], ids[k + 1]])
    return np.array(V, dtype=np.float64), np.array(F, dtype=np.int64)


def read_selection_seams(path):
    lines = Path(path).read_text().splitlines()
    ids = [int(x) for x in (lines[2].split() if len(lines) > 2 else [])]
    return np.array(ids, dtype=np.int64).reshape(-1, 2)


def boundary_loop_count(F):
    """Number of boundary loops (0 for a closed mesh)."""
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    uniq, counts = np.unique(e, axis=0, return_counts=True)
    b = uniq[counts == 1]
    if len(b) == 0:
        return 0
    parent = {}

    def find(x):
        parent.setdefault(x, x)
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x
    for a, c in b:
        ra, rc = find(int(a)), find(int(c))
        if ra != rc:
            parent[ra] = rc
    return len({find(int(v)) for v in b.ravel()})


def shared_meshes(folder=SHARED_MESHES):
    """Every mesh in ../shared/meshes, closed ones with their seam file or flagged for auto_cut."""
    out = []
    for p in sorted(Path(folder).iterdir()):
        if p.suffix.lower() not in (".off", ".obj"):
            continue
        V, F = read_off(p) if p.suffix.lower() == ".off" else read_obj(p)
        m = Mesh(p.stem, V, F, source=str(p))
        if boundary_loop_count(F) == 0:
            seam = p.parent / SEAM_FILES.get(p.stem, p.stem + ".selection.txt")
            if seam.exists():
                m.seams = read_selection_seams(seam)
                m.note = "closed; cut with {}".format(seam.name)
            else:
                m.note = "closed, no seam file: cut by arappp auto_cut, the same cut given to every method"
        out.append(m)
    return out


def closed_meshes(folder=SHARED_MESHES / "real"):
    """The closed production-style models of ../shared/meshes/real (when present) and a generated torus:
    the meshes Auto Seams is measured on."""
    out = []
    if Path(folder).is_dir():
        for p in sorted(Path(folder).iterdir()):
            if p.suffix.lower() == ".obj":
                V, F = read_obj(p)
                out.append(Mesh(p.stem, V, F, source=str(p), note="closed model, no seams"))
    n_major, n_minor = 64, 20
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    u, w = 2 * np.pi * i.ravel() / n_major, 2 * np.pi * j.ravel() / n_minor
    V = np.column_stack([(1 + 0.35 * np.cos(w)) * np.cos(u), (1 + 0.35 * np.cos(w)) * np.sin(u), 0.35 * np.sin(w)])
    a, b = i.ravel(), j.ravel()
    idx = lambda x, y: (x % n_major) * n_minor + (y % n_minor)  # noqa: E731
    F = np.concatenate([np.column_stack([idx(a, b), idx(a + 1, b), idx(a + 1, b + 1)]),
                        np.column_stack([idx(a, b), idx(a + 1, b + 1), idx(a, b + 1)])]).astype(np.int64)
    out.append(Mesh("gen_torus", V, F, source="generated", note="closed genus 1, generated"))
    return out


def seam_length(V, F, uv):
    """Total 3D length of a per-corner UV map's seams (arappp.overlaps: edges whose UVs disagree)."""
    import arappp
    s = arappp.overlaps(F, uv).seams.astype(np.int64)
    return float(np.linalg.norm(V[s[:, 0]] - V[s[:, 1]], axis=1).sum()) if len(s) else 0.0


def chart_report(V, F, uv):
    """Per-chart figures of any per-corner map: charts, the largest chart L2, overlapping and mirrored
    charts, seam length (relative to sqrt of the surface area, so meshes of any size compare)."""
    import arappp
    o = arappp.overlaps(F, uv)
    lab = o.face_island
    worst = 0.0
    for k in range(o.island_count):
        sel = lab == k
        if sel.sum():
            m = arappp.distortion(V, F[sel], uv[sel])
            worst = max(worst, float(m["l2_stretch"]))
    cf = chart_flips(F, uv, lab)
    return dict(charts=int(o.island_count), max_chart_l2=worst, overlapping=len(o.overlapping),
                mirrored=cf["mirrored_charts"], folds=cf["folds"],
                seam_length=seam_length(V, F, uv) / float(np.sqrt(_areas3d(V, F).sum())))


def smart_project(ob, F):
    """Blender's Smart UV Project at its defaults except margin 0; returns (per-corner UVs, seconds)."""
    import bpy
    edit_all(ob)
    t = time.perf_counter()
    bpy.ops.uv.smart_project(island_margin=0.0)
    sec = time.perf_counter() - t
    return read_loop_uvs(ob, F), sec


def heightfield(n, kind="bumps", holes=False):
    """An n x n-vertex grid over [-1, 1]^2 lifted by a height function; arappp-independent.

    ``bumps``: three Gaussian bumps (smooth, moderate curvature). ``peak``: one tall narrow Gaussian
    (high curvature, hard for area). ``holes=True`` removes two discs: a multi-boundary surface.
    """
    x, y = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n), indexing="xy")
    if kind == "bumps":
        z = (0.45 * np.exp(-((x - 0.35) ** 2 + (y - 0.3) ** 2) / 0.08)
             + 0.35 * np.exp(-((x + 0.4) ** 2 + (y + 0.2) ** 2) / 0.05)
             - 0.25 * np.exp(-((x - 0.1) ** 2 + (y + 0.55) ** 2) / 0.04))
    elif kind == "peak":
        z = 1.2 * np.exp(-(x ** 2 + y ** 2) / 0.06)
    else:
        raise ValueError(kind)
    V = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    a = (i * n + j).ravel()
    b, c, d = a + 1, a + n, a + n + 1
    # Alternate the diagonal so the triangulation has no preferred direction.
    alt = ((i + j) % 2 == 0).ravel()
    F1 = np.where(alt[:, None], np.stack([a, b, d], 1), np.stack([a, b, c], 1))
    F2 = np.where(alt[:, None], np.stack([a, d, c], 1), np.stack([b, d, c], 1))
    F = np.concatenate([F1, F2])
    if holes:
        cen = V[F].mean(axis=1)
        keep = np.ones(len(F), bool)
        for cx, cy, r in ((0.45, -0.35, 0.18), (-0.45, 0.4, 0.14)):
            keep &= (cen[:, 0] - cx) ** 2 + (cen[:, 1] - cy) ** 2 > r * r
        F = F[keep]
        used = np.unique(F)
        remap = -np.ones(len(V), np.int64)
        remap[used] = np.arange(len(used))
        V, F = V[used], remap[F]
    return V, F


def heightfield_faces(target_faces, kind="bumps"):
    """The heightfield whose face count, 2 (n-1)^2, is nearest ``target_faces``."""
    n = int(round(math.sqrt(target_faces / 2.0))) + 1
    return heightfield(n, kind)


def generated_meshes():
    out = []
    V, F = heightfield(41, "bumps")
    out.append(Mesh("gen_bumps", V, F, source="generated height field, 3 Gaussian bumps"))
    V, F = heightfield(41, "peak")
    out.append(Mesh("gen_peak", V, F, source="generated height field, one tall Gaussian (high curvature)"))
    V, F = heightfield(51, "bumps", holes=True)
    out.append(Mesh("gen_holes", V, F, source="generated height field with 2 holes (3 boundary loops)"))
    return out


# ---- cutting ---------------------------------------------------------------------------------------

def cut_mesh(V, F, seams):
    """Split V along seam edges: returns (V', F', original vertex of each new vertex).

    Two corners of a vertex stay one vertex when their faces are joined, around it, by non-seam edges.
    For the baselines (arappp.lscm, arappp.arap) that take one disk without seams.
    """
    F = np.asarray(F, np.int64)
    seamset = {(min(a, b), max(a, b)) for a, b in np.asarray(seams).reshape(-1, 2).tolist()}
    nF = len(F)
    parent = list(range(3 * nF))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x
    # For every undirected edge (a, b), the corners of a and b in the faces on either side.
    edge_faces = {}
    Fl = F.tolist()
    for f, (a, b, c) in enumerate(Fl):
        for (p, q), (kp, kq) in (((a, b), (0, 1)), ((b, c), (1, 2)), ((c, a), (2, 0))):
            key = (p, q) if p < q else (q, p)
            edge_faces.setdefault(key, []).append((f, {p: kp, q: kq}))
    for key, lst in edge_faces.items():
        if len(lst) != 2 or key in seamset:
            continue
        (f1, k1), (f2, k2) = lst
        for v in key:
            r1, r2 = find(3 * f1 + k1[v]), find(3 * f2 + k2[v])
            if r1 != r2:
                parent[r1] = r2
    roots = np.array([find(i) for i in range(3 * nF)])
    uniq, new_ids = np.unique(roots, return_inverse=True)
    first = np.full(len(uniq), -1, np.int64)
    order = np.arange(3 * nF)[::-1]
    first[new_ids[order]] = order  # the last write wins: the smallest corner index of each group
    orig = F.ravel()[first]
    return V[orig], new_ids.reshape(nF, 3).astype(np.int64), orig


# ---- metrics ---------------------------------------------------------------------------------------

def uv_islands(F, uv):
    """Face labels of the UV islands: faces joined where a vertex has the same UV in both."""
    nF = len(F)
    corner_key = np.empty(3 * nF, dtype=[("v", np.int64), ("u", np.float64), ("w", np.float64)])
    corner_key["v"] = F.ravel()
    corner_key["u"] = uv[:, :, 0].ravel()
    corner_key["w"] = uv[:, :, 1].ravel()
    _, group = np.unique(corner_key, return_inverse=True)
    group = group.ravel()
    # Label propagation: each face takes the smallest label among faces sharing a corner group.
    label = np.arange(nF)
    face_of_corner = np.repeat(np.arange(nF), 3)
    while True:
        g = np.full(group.max() + 1, nF, np.int64)
        np.minimum.at(g, group, label[face_of_corner])
        new = g[group].reshape(nF, 3).min(axis=1)
        new = new[new]  # pointer jumping speeds up long chains
        if np.array_equal(new, label):
            break
        label = new
    _, lab = np.unique(label, return_inverse=True)
    return lab.ravel()


def _areas3d(V, F):
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)


def _areas2d(uv):
    a = uv[:, 1] - uv[:, 0]
    b = uv[:, 2] - uv[:, 0]
    return 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])


def equalize_island_scales(V, F, uv, labels=None):
    """Scale each UV island to its 3D area.

    Packers (Blender's, xatlas's, the operator's) choose the islands' relative scales in different ways;
    the area metric over several islands would then partly measure the packer. A per-island uniform
    scale changes neither angles nor any island's own area distortion.
    """
    labels = uv_islands(F, uv) if labels is None else labels
    n = labels.max() + 1 if len(labels) else 0
    if n <= 1:
        return uv, n
    a3 = np.bincount(labels, _areas3d(V, F), n)
    a2 = np.bincount(labels, np.abs(_areas2d(uv)), n)
    s = np.sqrt(np.where(a2 > 0, a3 / np.where(a2 > 0, a2, 1.0), 1.0))
    return uv * s[labels][:, None, None], n


def measure(V, F, uv):
    """THE metrics of every method: arappp.distortion on per-corner UVs, islands at their 3D scale."""
    import arappp
    uv = np.asarray(uv, np.float64).reshape(len(F), 3, 2)
    finite = bool(np.isfinite(uv).all())
    if not finite:
        return dict(angle=float("nan"), area=float("nan"), l2_stretch=float("nan"), flipped=-1,
                    degenerate=-1, islands=0, finite=False)
    uv2, n = equalize_island_scales(V, F, uv)
    m = dict(arappp.distortion(V, F, uv2))
    m["islands"] = int(n)
    m["finite"] = True
    return m


def per_face_area_log_ratio(V, F, uv):
    """log2 of each face's share of UV area over its share of 3D area (0 = no area distortion)."""
    a3 = _areas3d(V, F)
    a2 = np.abs(_areas2d(uv))
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (a2 / a2.sum()) / (a3 / a3.sum())
        return np.log2(np.where(r > 0, r, 1e-6))


def chart_flips(F, uv, labels=None):
    """Per chart: faces, faces of the chart's minority orientation (folds), whether it is mirrored.

    xatlas may lay a chart out mirrored; a mirrored chart is a reflection, not a fold. So a chart's flips
    are counted against its own majority orientation.
    """
    labels = uv_islands(F, uv) if labels is None else labels
    neg = _areas2d(uv) < 0
    n = labels.max() + 1
    faces = np.bincount(labels, minlength=n)
    negs = np.bincount(labels, neg.astype(np.int64), minlength=n)
    mirrored = negs * 2 > faces
    folds = np.where(mirrored, faces - negs, negs)
    return dict(charts=int(n), mirrored_charts=int(mirrored.sum()), folds=int(folds.sum()),
                charts_with_folds=int((folds > 0).sum()), raw_flipped=int(neg.sum()))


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


def run_baseline(fn, V, F, seams=None, **opts):
    """arappp.lscm / arappp.arap on one disk: a seamed mesh is cut first; UVs mapped back per corner."""
    t0 = time.perf_counter()
    if seams is not None and len(seams):
        Vc, Fc, _ = cut_mesh(V, F, seams)
    else:
        Vc, Fc = V, F
    t = time.perf_counter()
    r = fn(Vc, Fc, **opts)
    sec = time.perf_counter() - t
    return r, r.uv, sec, t - t0


# ---- Blender ---------------------------------------------------------------------------------------

def ensure_operator():
    """Register addon/ from this checkout unless the extension's operator is already there."""
    # One loader for every script: the batch script's (its directory is on sys.path for all callers).
    import unwrap as batch
    return batch.ensure_operator()


def clear_scene():
    import bpy
    if bpy.context.object is not None and bpy.context.object.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)
    for me in list(bpy.data.meshes):
        bpy.data.meshes.remove(me)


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


def suzanne_mesh():
    """Blender's monkey, triangulated, with seams along Smart UV Project's islands (several islands)."""
    import bpy
    import bmesh
    clear_scene()
    bpy.ops.mesh.primitive_monkey_add()
    ob = bpy.context.object
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    bpy.ops.uv.smart_project(angle_limit=math.radians(66.0), island_margin=0.0)
    bpy.ops.uv.select_all(action='SELECT')
    bpy.ops.uv.seams_from_islands(mark_seams=True)
    bpy.ops.object.mode_set(mode='OBJECT')
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    bmesh.ops.triangulate(bm, faces=bm.faces[:])
    V = np.array([v.co[:] for v in bm.verts], np.float64)
    F = np.array([[v.index for v in f.verts] for f in bm.faces], np.int64)
    seams = np.array([[e.verts[0].index, e.verts[1].index] for e in bm.edges if e.seam], np.int64)
    bm.free()
    clear_scene()
    # Triangulating the monkey yields a few coincident triangles (same three vertices); a manifold
    # mesh is what every method here is meant for, so keep the first of each.
    _, first = np.unique(np.sort(F, axis=1), axis=0, return_index=True)
    F = F[np.sort(first)]
    return Mesh("suzanne", V, F, seams, source="Blender's monkey, triangulated",
                note="seams from Smart UV Project islands (several islands)")
