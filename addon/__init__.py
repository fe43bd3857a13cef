# SPDX-License-Identifier: GPL-3.0-or-later
"""ARAP++ UV: UV > Unwrap > ARAP++ in the UV editor and the 3D viewport."""

import bpy

from . import apps, operators
# For scripts: the operator's run as a function that returns its summary (see unwrap.unwrap_objects).
from .unwrap import default_settings, unwrap_objects  # noqa: F401


def _menus():
    # Since Blender 4.4 the 3D viewport's UV menu draws IMAGE_MT_uvs_unwrap, so one entry serves both.
    menus = [bpy.types.IMAGE_MT_uvs_unwrap]
    if bpy.app.version < (4, 4, 0):
        menus.append(bpy.types.VIEW3D_MT_uv_map)
    return menus


def register():
    for cls in operators.classes:
        bpy.utils.register_class(cls)
    for menu in _menus():
        menu.append(operators.menu_func)
    apps.register()  # checker preview, distortion colours, remeshing (Object > ARAP++ UV)


def unregister():
    apps.unregister()
    for menu in _menus():
        menu.remove(operators.menu_func)
    for cls in reversed(operators.classes):
        bpy.utils.unregister_class(cls)
