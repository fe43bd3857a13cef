# SPDX-License-Identifier: GPL-3.0-or-later
"""Surface remeshing from a UV map (the paper's §5.3, after Hormann, Labsik and Greiner 2001).

A regular lattice is laid over each UV island: squares (QUAD) or equilateral triangles (TRI). Every
lattice node that falls inside a UV triangle is mapped back to the surface with that triangle's
barycentric coordinates; a lattice cell becomes a facet when all its corners were mapped. Point location
uses the lattice itself as the bucket grid: each UV triangle enumerates the nodes of its bounding box.

The cell size is the same for every island, h = sqrt(ΣA_uv) / resolution, so the remesh has about
resolution² cells whatever the chart's shape or packing, and remeshes of different UV maps of the same
mesh have comparable facet counts. Every lattice cell has the same UV area, so the spread of the 3D
facet areas (max / min, as in the paper's Table 5) measures the UV map's area distortion.

Limits: islands are remeshed separately (no stitching across seams), and a cell whose corners are all
inside a concave chart may still bridge a notch of the boundary.
"""

import numpy as np

KIND_ITEMS = (
    ('QUAD', "Quads", "Regular square grid in UV space"),
    ('TRI', "Triangles", "Regular (equilateral) triangulation in UV space"),
)


def _lattice(kind, h):
    """(row spacing, column offset of row j) of the lattice."""
    if kind == 'TRI':
        return h * np.sqrt(3.0) / 2.0, lambda j: 0.5 * (j & 1)
    return h, lambda j: 0.0 * j


def locate_nodes(uv, origin, h, kind):
    """Lattice nodes inside the UV triangles ``uv`` (T,3,2).

    Returns (i, j, tri, bary) for each node found (first containing triangle wins).
    """
    hv, offset = _lattice(kind, h)
    lo = uv.min(axis=1)
    hi = uv.max(axis=1)
    j0 = np.ceil((lo[:, 1] - origin[1]) / hv - 1e-9).astype(np.int64)
    j1 = np.floor((hi[:, 1] - origin[1]) / hv + 1e-9).astype(np.int64)
    i0 = np.floor((lo[:, 0] - origin[0]) / h - 0.5).astype(np.int64)
    i1 = np.ceil((hi[:, 0] - origin[0]) / h).astype(np.int64)
    nj = np.maximum(j1 - j0 + 1, 0)
    ni = np.maximum(i1 - i0 + 1, 0)
    count = nj * ni
    tri = np.repeat(np.arange(len(uv)), count)
    if tri.size == 0:
        return (np.empty(0, np.int64),) * 3 + (np.empty((0, 3)),)
    start = np.cumsum(count) - count
    local = np.arange(tri.size) - np.repeat(start, count)
    j = j0[tri] + local // ni[tri]
    i = i0[tri] + local % ni[tri]
    p = np.stack([origin[0] + (i + offset(j)) * h, origin[1] + j * hv], axis=1)
    a, b, c = uv[tri, 0], uv[tri, 1], uv[tri, 2]

    def cross(u, v):
        return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    den = cross(b - a, c - a)
    with np.errstate(divide="ignore", invalid="ignore"):
        b1 = cross(p - a, c - a) / den
        b2 = cross(b - a, p - a) / den
    b0 = 1.0 - b1 - b2
    tol = -1e-10
    inside = (den != 0) & (b0 >= tol) & (b1 >= tol) & (b2 >= tol)
    i, j, tri = i[inside], j[inside], tri[inside]
    bary = np.clip(np.stack([b0[inside], b1[inside], b2[inside]], axis=1), 0.0, 1.0)
    bary /= bary.sum(axis=1, keepdims=True)
    # A node on a shared edge is found by both triangles; either gives the same surface point.
    key = (j - j.min()) * (i.max() - i.min() + 1) + (i - i.min()) if i.size else i
    _, first = np.unique(key, return_index=True)
    return i[first], j[first], tri[first], bary[first]


def _cells(ii, jj, kind):
    """Facets as lists of node indices (counter-clockwise in UV) from mapped lattice nodes (ii, jj)."""
    if ii.size == 0:
        return []
    imin, jmin = ii.min(), jj.min()
    grid = -np.ones((jj.max() - jmin + 2, ii.max() - imin + 2), dtype=np.int64)
    grid[jj - jmin, ii - imin] = np.arange(ii.size)
    g00 = grid[:-1, :-1]
    g10 = grid[:-1, 1:]   # (i+1, j)
    g01 = grid[1:, :-1]   # (i, j+1)
    g11 = grid[1:, 1:]    # (i+1, j+1)
    if kind == 'QUAD':
        quads = np.stack([g00, g10, g11, g01], axis=-1).reshape(-1, 4)
        return quads[(quads >= 0).all(axis=1)]
    # Rows alternate their offset; which diagonal the triangles use depends on the row's parity.
    even = ((np.arange(g00.shape[0]) + jmin) & 1 == 0)[:, None]
    even = np.broadcast_to(even, g00.shape)
    up = np.where(even[..., None], np.stack([g00, g10, g01], -1), np.stack([g00, g10, g11], -1))
    down = np.where(even[..., None], np.stack([g10, g11, g01], -1), np.stack([g00, g11, g01], -1))
    tris = np.concatenate([up.reshape(-1, 3), down.reshape(-1, 3)])
    return tris[(tris >= 0).all(axis=1)]


def facet_areas(verts, faces):
    """3D area of each facet (a quad as the sum of its two triangles 0-1-2 and 0-2-3)."""
    faces = np.asarray(faces)
    if len(faces) == 0:
        return np.empty(0)
    p = verts[faces]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    if faces.shape[1] == 4:
        area += 0.5 * np.linalg.norm(np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]), axis=1)
    return area


def remesh(co, tri_verts, tri_uv, resolution=32, kind='QUAD'):
    """Remesh from per-corner UVs. Returns (vertices (N,3), faces (M,3|4), island id per facet)."""
    import arappp
    uv = np.asarray(tri_uv, dtype=float)
    co = np.asarray(co, dtype=float)
    if len(uv) == 0:
        raise ValueError("the UV map has no area")
    total = np.abs(arappp.face_distortion(co, tri_verts, uv).uv_area).sum()
    if not np.isfinite(total) or total <= 0:
        raise ValueError("the UV map has no area")
    h = np.sqrt(total) / float(resolution)
    # The islands Blender's packer and Seams from Islands see: faces joined across edges whose UVs agree.
    islands = arappp.uv_islands(tri_verts, uv)
    verts, faces, face_island = [], [], []
    base = 0
    for isl in range(islands.max() + 1):
        sel = np.flatnonzero(islands == isl)
        iuv = uv[sel]
        origin = iuv.reshape(-1, 2).min(axis=0)
        ii, jj, tri, bary = locate_nodes(iuv, origin, h, kind)
        if ii.size == 0:
            continue
        corners = co[tri_verts[sel[tri]]]                     # (N, 3, 3)
        pts = np.einsum("nk,nkd->nd", bary, corners)
        cells = _cells(ii, jj, kind)
        verts.append(pts)
        if len(cells):
            faces.append(cells + base)
            face_island.append(np.full(len(cells), isl))
        base += len(pts)
    width = 4 if kind == 'QUAD' else 3
    verts = np.concatenate(verts) if verts else np.empty((0, 3))
    faces = np.concatenate(faces) if faces else np.empty((0, width), dtype=np.int64)
    face_island = np.concatenate(face_island) if face_island else np.empty(0, dtype=np.int64)
    return verts, faces, face_island


def area_stats(verts, faces):
    a = facet_areas(verts, faces)
    if a.size == 0:
        return dict(facets=0, vertices=len(verts), min_area=None, max_area=None, ratio=None, mean_area=None)
    return dict(facets=int(a.size), vertices=int(len(verts)), min_area=float(a.min()), max_area=float(a.max()),
                mean_area=float(a.mean()), ratio=float(a.max() / a.min()) if a.min() > 0 else float("inf"))


def remesh_object(ob, resolution=32, kind='QUAD', uv_name=None, name=None):
    """Build a new object next to ``ob`` (object mode) from its UV map; returns (object, stats)."""
    import bpy
    from . import distortion
    co, tv, tuv, _ = distortion.mesh_triangles(ob.data, uv_name)
    verts, faces, _isl = remesh(co, tv, tuv, resolution=resolution, kind=kind)
    # Unused nodes (inside the chart but in no full cell) would be loose vertices; drop them.
    used = np.zeros(len(verts), dtype=bool)
    used[faces.ravel()] = True
    remap = np.cumsum(used) - 1
    verts, faces = verts[used], remap[faces]
    me = bpy.data.meshes.new((name or ob.name + " Remesh"))
    me.from_pydata(verts.tolist(), [], faces.tolist())
    me.validate()
    new = bpy.data.objects.new(name or ob.name + " Remesh", me)
    new.matrix_world = ob.matrix_world.copy()
    for coll in ob.users_collection:
        coll.objects.link(new)
    st = area_stats(verts, faces)
    st.update(kind=kind, resolution=resolution)
    return new, st


def format_report(name, st):
    if not st["facets"]:
        return "ARAP++ remesh of \"{}\": no complete cell; raise the resolution".format(name)
    return ("ARAP++ remesh of \"{}\": {} {} facets, facet area min {:.4g}, max {:.4g}, max/min {:.3g}"
            .format(name, st["facets"], "quad" if st["kind"] == 'QUAD' else "triangle",
                    st["min_area"], st["max_area"], st["ratio"]))
