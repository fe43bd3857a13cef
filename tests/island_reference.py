"""The add-on's original island walk, in Python: the reference ``arappp.face_islands`` must equal.

Plain numpy, no bpy, so the binding's tests and the Blender tests (through ``blender_helpers``'s
PYTHONPATH) share it.
"""

import numpy as np


def duplicate_groups_reference(face_start, corner_edge, selected):
    """Groups (sorted, by first face) of selected faces with the same edges."""
    keys: dict[tuple, list[int]] = {}
    for f in np.flatnonzero(np.asarray(selected, dtype=bool)).tolist():
        keys.setdefault(tuple(sorted(np.asarray(corner_edge)[face_start[f]:face_start[f + 1]].tolist())), []).append(f)
    return sorted(g for g in keys.values() if len(g) > 1)


def face_islands_reference(face_start, corner_edge, n_edges, selected, seam):
    """Islands of the selected faces as lists of face ids, in the order the add-on always used.

    An edge joins two faces of an island only when it is not a seam and exactly two selected
    corners use it. Islands come in the order of their lowest face, each grown depth-first from it
    (a face's neighbours pushed in its corner order, the last pushed visited first). A selected
    face with the same edges as another selected face (a duplicate) joins nothing.
    """
    face_start = np.asarray(face_start, dtype=np.int64)
    corner_edge = np.asarray(corner_edge, dtype=np.int64)
    selected = np.asarray(selected, dtype=bool)
    seam = np.asarray(seam, dtype=bool)
    n_faces = len(face_start) - 1
    n_corners = len(corner_edge)
    face_of_corner = np.repeat(np.arange(n_faces), np.diff(face_start))
    sel_corner = selected[face_of_corner]
    uses = np.bincount(corner_edge[sel_corner], minlength=n_edges)
    joins = sel_corner & (uses[corner_edge] == 2) & ~seam[corner_edge]
    c = np.flatnonzero(joins)
    pairs = c[np.argsort(corner_edge[c], kind="stable")].reshape(-1, 2)
    other = np.full(n_corners, -1, dtype=np.int64)
    other[pairs[:, 0]] = face_of_corner[pairs[:, 1]]
    other[pairs[:, 1]] = face_of_corner[pairs[:, 0]]
    keys: dict[tuple, list[int]] = {}
    for f in np.flatnonzero(selected).tolist():
        keys.setdefault(tuple(sorted(corner_edge[face_start[f]:face_start[f + 1]].tolist())), []).append(f)
    for group in keys.values():
        if len(group) > 1:
            for f in group:
                other[face_start[f]:face_start[f + 1]] = -1
    has = other >= 0
    nb = other[has].tolist()
    nb_start = np.concatenate(([0], np.cumsum(np.bincount(face_of_corner[has],
                                                           minlength=n_faces)))).tolist()
    seen = bytearray(n_faces)
    islands = []
    for f0 in np.flatnonzero(selected).tolist():
        if seen[f0]:
            continue
        seen[f0] = 1
        stack = [f0]
        members = []
        while stack:
            f = stack.pop()
            members.append(f)
            for g in nb[nb_start[f]:nb_start[f + 1]]:
                if not seen[g]:
                    seen[g] = 1
                    stack.append(g)
        islands.append(members)
    return islands


def corner_arrays(faces):
    """(face_start, corner_edge, n_edges) of a polygon mesh given as vertex-id lists.

    Corner k of a face uses the edge from its vertex to the next one; edges are numbered in order
    of first use.
    """
    lens = [len(f) for f in faces]
    face_start = np.concatenate(([0], np.cumsum(lens))).astype(np.int64)
    ids = {}
    corner_edge = []
    for f in faces:
        for k, a in enumerate(f):
            b = f[(k + 1) % len(f)]
            corner_edge.append(ids.setdefault((min(a, b), max(a, b)), len(ids)))
    return face_start, np.array(corner_edge, dtype=np.int32), len(ids)
