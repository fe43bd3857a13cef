# SPDX-License-Identifier: GPL-3.0-or-later
"""How the comparison, the benchmark, the demo and the tests measure ANY per-corner UV map (F, 3, 2).

Every figure comes from the core through the binding: the §3.2 metrics (``arappp.distortion``), their
per-face terms (``arappp.face_distortion``: 3D and signed UV areas, flips), the UV islands
(``arappp.uv_islands``, faces joined across edges whose UVs agree) and the seams and overlaps
(``arappp.overlaps``). This module only groups them: per island, per chart, for a picture.
"""

import numpy as np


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
    fd = arappp.face_distortion(V, F, uv)
    cf = chart_flips(V, F, uv, lab, fd)
    return dict(charts=int(o.island_count), max_chart_l2=worst, overlapping=len(o.overlapping),
                mirrored=cf["mirrored_charts"], folds=cf["folds"],
                seam_length=seam_length(V, F, uv) / float(np.sqrt(fd.area_3d.sum())))


def equalize_island_scales(V, F, uv, labels=None):
    """Scale each UV island to its 3D area.

    Packers (Blender's, xatlas's, the operator's) choose the islands' relative scales in different ways;
    the area metric over several islands would then partly measure the packer. A per-island uniform
    scale changes neither angles nor any island's own area distortion.
    """
    import arappp
    labels = arappp.uv_islands(F, uv) if labels is None else labels
    n = labels.max() + 1 if len(labels) else 0
    if n <= 1:
        return uv, n
    fd = arappp.face_distortion(V, F, uv)
    a3 = np.bincount(labels, fd.area_3d, n)
    a2 = np.bincount(labels, np.abs(fd.uv_area), n)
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
    import arappp
    fd = arappp.face_distortion(V, F, uv)
    a3, a2 = fd.area_3d, np.abs(fd.uv_area)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (a2 / a2.sum()) / (a3 / a3.sum())
        return np.log2(np.where(r > 0, r, 1e-6))


def chart_flips(V, F, uv, labels=None, fd=None):
    """Per chart: faces, faces of the chart's minority orientation (folds), whether it is mirrored.

    xatlas may lay a chart out mirrored; a mirrored chart is a reflection, not a fold. So a chart's flips
    are counted against its own majority orientation. A face is reversed as ``arappp.distortion`` counts
    it (``FaceDistortion.flipped``: negative UV area, not degenerate).
    """
    import arappp
    labels = arappp.uv_islands(F, uv) if labels is None else labels
    fd = arappp.face_distortion(V, F, uv) if fd is None else fd
    neg = fd.flipped
    n = labels.max() + 1
    faces = np.bincount(labels, minlength=n)
    negs = np.bincount(labels, neg.astype(np.int64), minlength=n)
    mirrored = negs * 2 > faces
    folds = np.where(mirrored, faces - negs, negs)
    return dict(charts=int(n), mirrored_charts=int(mirrored.sum()), folds=int(folds.sum()),
                charts_with_folds=int((folds > 0).sum()), raw_flipped=int(neg.sum()))
