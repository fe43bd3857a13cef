# SPDX-License-Identifier: GPL-3.0-or-later
"""The operator's options: their names, their defaults and the ``arappp.unwrap`` keywords they become.

No bpy here, so the batch tool's driver (which only dispatches files to Blender workers) takes its flags'
defaults from the very function the operator's properties take theirs from.
"""

# Options of the core call that the operator exposes, under the operator's names, and the
# add-on's own (placement and packing). ``default_settings`` gives their values.
CORE_OPTIONS = ("weights", "fitting", "initial_map", "iterations", "tolerance", "use_stretch", "stretch_theta",
                "holes", "auto_cut", "auto_seams", "chart_l2_bound", "chart_area_bound", "no_flip")
ADDON_OPTIONS = ("pack_islands", "margin", "pack_shape", "correct_aspect", "seams_from_uv")


def default_settings():
    """Every option's default. The core's come from ``arappp.unwrap_defaults()`` (the one place they
    are written); the add-on's own are placement and packing."""
    out = dict(pack_islands=True, margin=0.001, pack_shape='AABB', correct_aspect=True, seams_from_uv=False)
    try:
        import arappp
    except ImportError:
        return out
    d = arappp.unwrap_defaults()
    theta = d["stretch_theta"]
    out.update(weights=d["weights"], fitting=d["fitting"], initial_map=d["initial_map"],
               iterations=d["max_iterations"], tolerance=d["tolerance"], use_stretch=theta is not None,
               # The exponent shown while the stretch operator is off: the paper's θ = 1.
               stretch_theta=1.0 if theta is None else theta, holes=d["holes"], auto_cut=d["auto_cut"],
               auto_seams=d["auto_seams"], chart_l2_bound=d["chart_l2_bound"],
               chart_area_bound=d["chart_area_bound"], no_flip=d["no_flip"])
    return out


def solver_options(settings):
    """The ``arappp.unwrap`` keywords of the operator's settings."""
    s = settings
    return dict(
        weights=s["weights"], fitting=s["fitting"], initial_map=s["initial_map"], max_iterations=s["iterations"],
        tolerance=s["tolerance"], stretch_theta=s["stretch_theta"] if s["use_stretch"] else None, holes=s["holes"],
        auto_cut=s["auto_cut"], no_flip=s["no_flip"],
        **(dict(auto_seams=True, chart_l2_bound=s["chart_l2_bound"], chart_area_bound=s["chart_area_bound"])
           if s["auto_seams"] else {}),
    )
