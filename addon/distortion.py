# SPDX-License-Identifier: GPL-3.0-or-later
"""Per-face distortion of a UV map, stored on the mesh so it can be seen in the viewport and renders.

Values (FACE-domain FLOAT attributes, one per polygon):

- ``arappp_area_distortion`` = log((A_uv / ΣA_uv) / (A_3d / ΣA_3d)): 0 is ideal, < 0 compressed in UV
  (the texture looks stretched on the surface), > 0 enlarged in UV. Dividing by the whole mesh's total
  ratio makes the value independent of the UV scale (packing, texel density).
- ``arappp_angle_distortion`` = log(σ1 / σ2) of the 3D -> UV Jacobian, area-weighted over the face's
  triangles: 0 for a conformal (angle-preserving) face, log 2 when one direction is stretched twice as
  much as the other.

Colours (CORNER-domain FLOAT_COLOR colour attributes; every corner of a face has the face's colour, so
faces are flat-coloured). Blender lists only POINT and CORNER attributes as colour attributes, so this
domain is the one the Solid viewport's *Attribute* colour mode, Vertex Paint and the Color Attribute node
show; Cycles and EEVEE render it with the Attribute node too:

- ``arappp_area_color``: blue (0.23, 0.30, 0.75) = compressed by 2x or more, white = ideal,
  red (0.71, 0.02, 0.15) = enlarged by 2x or more; linear in the log value, clamped at ±log 2.
- ``arappp_angle_color``: white = conformal, red = σ1/σ2 >= 2; linear in log(σ1/σ2), clamped at log 2.

The colours above are display (sRGB) values; they are stored converted to linear so that a render with
the Standard view transform shows exactly them. Degenerate or flipped faces (zero or negative UV area)
get the clamp value DEGENERATE_LOG (a finite stand-in for ±infinity) and are counted separately.
"""

import math

import numpy as np

AREA_ATTR = "arappp_area_distortion"
ANGLE_ATTR = "arappp_angle_distortion"
AREA_COLOR = "arappp_area_color"
ANGLE_COLOR = "arappp_angle_color"
CLAMP = math.log(2.0)
# Finite stand-in for log(0) / log(inf), so attribute values stay finite for renders and statistics.
DEGENERATE_LOG = 20.0

BLUE = np.array([0.23, 0.30, 0.75])
WHITE = np.array([1.0, 1.0, 1.0])
RED = np.array([0.71, 0.02, 0.15])


def mesh_triangles(me, uv_name=None):
    """Blender's triangulation of an object-mode mesh as arrays.

    Returns (co (V,3), tri_verts (T,3), tri_uv (T,3,2), tri_poly (T,)) of the named UV map (active by default).
    """
    me.calc_loop_triangles()
    n = len(me.loop_triangles)
    tri_verts = np.empty(n * 3, dtype=np.int64)
    me.loop_triangles.foreach_get("vertices", tri_verts)
    tri_loops = np.empty(n * 3, dtype=np.int64)
    me.loop_triangles.foreach_get("loops", tri_loops)
    tri_poly = np.empty(n, dtype=np.int64)
    me.loop_triangles.foreach_get("polygon_index", tri_poly)
    co = np.empty(len(me.vertices) * 3)
    me.vertices.foreach_get("co", co)
    uvl = me.uv_layers[uv_name] if uv_name else me.uv_layers.active
    if uvl is None:
        raise ValueError("mesh {!r} has no UV map".format(me.name))
    uv = np.empty(len(me.loops) * 2)
    uvl.data.foreach_get("uv", uv)
    tri_uv = uv.reshape(-1, 2)[tri_loops].reshape(n, 3, 2)
    return co.reshape(-1, 3), tri_verts.reshape(n, 3), tri_uv, tri_poly


def face_distortion(me, uv_name=None):
    """(area, angle, degenerate) per polygon: the log values described in the module docstring.

    The per-triangle areas and singular values are the core's (``arappp.face_distortion``, the terms of
    the figures ``arappp.distortion`` reports); only their per-polygon logs and colours are made here.
    """
    import arappp
    co, tv, tuv, tpoly = mesh_triangles(me, uv_name)
    n_poly = len(me.polygons)
    if len(tv) == 0:
        z = np.zeros(n_poly)
        return z, z.copy(), np.zeros(n_poly, dtype=bool)
    fd = arappp.face_distortion(co, tv, tuv)
    area3, area_uv = fd.area_3d, fd.uv_area
    # σ1/σ2 of the UV-to-surface map is that of the surface-to-UV map: the face's anisotropy.
    with np.errstate(divide="ignore", invalid="ignore"):
        tri_angle = np.log(fd.sigma[:, 0] / fd.sigma[:, 1])
    tri_angle = np.where(np.isfinite(tri_angle), tri_angle, DEGENERATE_LOG)
    poly3 = np.bincount(tpoly, weights=area3, minlength=n_poly)
    poly_uv = np.bincount(tpoly, weights=area_uv, minlength=n_poly)
    # Flipped triangles count with their absolute area in the normalisation, as Blender's packer sees them.
    total3 = area3.sum()
    total_uv = np.abs(area_uv).sum()
    tri_bad = fd.flipped | fd.degenerate
    degenerate = np.bincount(tpoly, weights=tri_bad.astype(float), minlength=n_poly) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        area = np.log((poly_uv / total_uv) / (poly3 / total3))
        angle = np.bincount(tpoly, weights=tri_angle * area3, minlength=n_poly) / poly3
    area = np.where(degenerate | ~np.isfinite(area), -DEGENERATE_LOG, area)
    angle = np.where(np.isfinite(angle), angle, DEGENERATE_LOG)
    angle = np.where(degenerate, DEGENERATE_LOG, angle)
    return np.clip(area, -DEGENERATE_LOG, DEGENERATE_LOG), np.clip(angle, 0.0, DEGENERATE_LOG), degenerate


def srgb_to_linear(c):
    c = np.asarray(c, dtype=float)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def area_colors(values, linear=True):
    """The area scale's colours: linear for Blender's attributes, display (sRGB) with ``linear=False``."""
    t = np.clip(np.asarray(values) / CLAMP, -1.0, 1.0)[:, None]
    rgb = np.where(t < 0, WHITE + (BLUE - WHITE) * (-t), WHITE + (RED - WHITE) * t)
    return srgb_to_linear(rgb) if linear else rgb


def angle_colors(values, linear=True):
    t = np.clip(np.asarray(values) / CLAMP, 0.0, 1.0)[:, None]
    rgb = WHITE + (RED - WHITE) * t
    return srgb_to_linear(rgb) if linear else rgb


def _set_attr(me, name, kind, domain, flat):
    attr = me.attributes.get(name)
    if attr is not None and (attr.domain != domain or attr.data_type != kind):
        me.attributes.remove(attr)
        attr = None
    if attr is None:
        if kind == 'FLOAT_COLOR':
            attr = me.color_attributes.new(name, kind, domain)
        else:
            attr = me.attributes.new(name, kind, domain)
    attr.data.foreach_set("color" if kind == 'FLOAT_COLOR' else "value", flat)
    return attr


def loop_faces(me):
    """Polygon index of every face corner."""
    totals = np.empty(len(me.polygons), dtype=np.int64)
    me.polygons.foreach_get("loop_total", totals)
    return np.repeat(np.arange(len(me.polygons)), totals)


def stats(values):
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return dict(min=None, median=None, max=None)
    return dict(min=float(v.min()), median=float(np.median(v)), max=float(v.max()))


def write_distortion(me, uv_name=None):
    """Compute and store the four attributes on an object-mode mesh; returns the statistics."""
    area, angle, degenerate = face_distortion(me, uv_name)
    n = len(me.polygons)
    _set_attr(me, AREA_ATTR, 'FLOAT', 'FACE', area.astype(np.float32))
    _set_attr(me, ANGLE_ATTR, 'FLOAT', 'FACE', angle.astype(np.float32))
    lf = loop_faces(me)  # polygons store their loops in order, so this matches the corner layout
    ones = np.ones((len(lf), 1))
    for name, rgb in ((AREA_COLOR, area_colors(area)), (ANGLE_COLOR, angle_colors(angle))):
        _set_attr(me, name, 'FLOAT_COLOR', 'CORNER', np.hstack([rgb[lf], ones]).astype(np.float32).ravel())
    me.update()
    return dict(faces=n, degenerate=int(degenerate.sum()), area=stats(area[~degenerate]),
                angle=stats(angle[~degenerate]))


def format_report(name, st):
    def f(d):
        if d["min"] is None:
            return "-"
        return "min {:+.3f} / median {:+.3f} / max {:+.3f}".format(d["min"], d["median"], d["max"])
    text = "ARAP++ distortion of \"{}\": log area {}; log angle {}".format(name, f(st["area"]), f(st["angle"]))
    if st["degenerate"]:
        text += "; {} degenerate or flipped faces".format(st["degenerate"])
    return text
