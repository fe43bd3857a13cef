# SPDX-License-Identifier: GPL-3.0-or-later
"""UV checker material and headless Cycles (CPU) preview renders.

The checker is Blender's own generated image (UV Grid or Color Grid). It is added as a NEW material
slot at the end of the object's slots; the faces' previous material indices are kept in the FACE
attribute ``arappp_checker_prev_material`` and put back by *Remove Checker*, so the user's materials
and their assignment are never changed.

Renders happen in a temporary scene that links the objects, has its own camera, sun and world, and is
deleted afterwards: the user's scene, camera and render settings are left alone. The shading in the
render is a view-layer material override (checker, or a distortion colour attribute), so a render does
not need the checker slot either.
"""

import math

import bpy

from . import distortion

CHECKER_MAT = "ARAP++ Checker"
STASH_ATTR = "arappp_checker_prev_material"
PATTERN_ITEMS = (
    ('UV_GRID', "UV Grid", "Blender's generated UV grid"),
    ('COLOR_GRID', "Color Grid", "Blender's generated colour grid with letters and numbers"),
)


def checker_image(pattern='UV_GRID', size=1024):
    name = "ARAP++ {} {}".format("UV Grid" if pattern == 'UV_GRID' else "Color Grid", size)
    img = bpy.data.images.get(name)
    if img is None:
        img = bpy.data.images.new(name, size, size, alpha=False)
        img.generated_type = pattern  # not a keyword of images.new in Blender 5.0
    return img


def checker_material(pattern='UV_GRID', size=1024, tiles=1.0, name=CHECKER_MAT):
    """A material showing the generated checker through the render-active UV map, repeated ``tiles`` times."""
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    if hasattr(mat, "use_nodes") and not mat.use_nodes:  # always on (and deprecated) in Blender 5.0
        mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    bsdf = nodes.new("ShaderNodeBsdfPrincipled")
    bsdf.inputs["Roughness"].default_value = 0.8
    tex = nodes.new("ShaderNodeTexImage")
    tex.image = checker_image(pattern, size)
    coords = nodes.new("ShaderNodeTexCoord")
    mapping = nodes.new("ShaderNodeMapping")
    mapping.inputs["Scale"].default_value = (tiles, tiles, 1.0)
    links.new(coords.outputs["UV"], mapping.inputs["Vector"])
    links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
    links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    nodes.active = tex  # the image the Unwrap's Correct Aspect looks up
    return mat


def attribute_material(attr_name):
    """Emission of a colour attribute: flat, lighting-independent colours for the distortion view."""
    name = "ARAP++ " + attr_name
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    if hasattr(mat, "use_nodes") and not mat.use_nodes:
        mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    emit = nodes.new("ShaderNodeEmission")
    attr = nodes.new("ShaderNodeAttribute")
    attr.attribute_type = 'GEOMETRY'
    attr.attribute_name = attr_name
    links.new(attr.outputs["Color"], emit.inputs["Color"])
    links.new(emit.outputs["Emission"], out.inputs["Surface"])
    return mat


def apply_checker(ob, material):
    """Put ``material`` on every face of ``ob`` through a new slot; the old indices are stashed."""
    me = ob.data
    if me.attributes.get(STASH_ATTR) is None:
        n = len(me.polygons)
        old = [0] * n
        me.polygons.foreach_get("material_index", old)
        stash = me.attributes.new(STASH_ATTR, 'INT', 'FACE')
        stash.data.foreach_set("value", old)
    slot = next((i for i, m in enumerate(me.materials) if m is material), None)
    if slot is None:
        me.materials.append(material)
        slot = len(me.materials) - 1
    me.polygons.foreach_set("material_index", [slot] * len(me.polygons))
    me.update()
    return slot


def remove_checker(ob, material_name=CHECKER_MAT):
    """Undo ``apply_checker``: restore the stashed indices and drop the checker slot."""
    me = ob.data
    stash = me.attributes.get(STASH_ATTR)
    if stash is None:
        return False
    old = [0] * len(me.polygons)
    stash.data.foreach_get("value", old)
    me.attributes.remove(stash)
    slots = [i for i, m in enumerate(me.materials) if m is not None and m.name == material_name]
    for i in reversed(slots):
        me.materials.pop(index=i)
    me.polygons.foreach_set("material_index", old)
    me.update()
    return True


def _bounds(objects):
    from mathutils import Vector
    pts = [ob.matrix_world @ Vector(c) for ob in objects for c in ob.bound_box]
    lo = Vector((min(p.x for p in pts), min(p.y for p in pts), min(p.z for p in pts)))
    hi = Vector((max(p.x for p in pts), max(p.y for p in pts), max(p.z for p in pts)))
    center = (lo + hi) / 2
    return center, max((p - center).length for p in pts) or 1.0


def render_preview(objects, filepath, resolution=256, samples=16, material=None,
                   view=(0.45, -1.0, 0.35), background=0.18, denoise=False):
    """Render ``objects`` with Cycles on the CPU into a PNG at ``filepath``; returns the path.

    ``material`` overrides every object's materials (None keeps them). ``view`` points from the
    objects' centre to the camera (the default looks at Blender's front, -Y, from a little right and above).
    ``denoise`` runs OpenImageDenoise when this Blender build has it (few samples, clean picture).
    """
    from mathutils import Vector
    objects = [ob for ob in objects if ob is not None]
    if not objects:
        raise ValueError("nothing to render")
    scene = bpy.data.scenes.new("ARAP++ Preview")
    made = []
    try:
        for ob in objects:
            scene.collection.objects.link(ob)
        center, radius = _bounds(objects)
        cam_data = bpy.data.cameras.new("ARAP++ Preview Camera")
        cam_data.lens = 50.0
        cam_data.sensor_width = 36.0
        half_fov = math.atan(0.5 * cam_data.sensor_width / cam_data.lens)
        direction = Vector(view).normalized()
        # The bounding box's sphere is loose around most shapes; 0.8 of its fitting distance frames tighter.
        dist = 0.8 * radius / math.sin(half_fov)
        cam_data.clip_start = max(1e-4, (dist - 2 * radius) * 0.5)
        cam_data.clip_end = dist + 4 * radius
        cam = bpy.data.objects.new("ARAP++ Preview Camera", cam_data)
        cam.location = center + direction * dist
        cam.rotation_euler = (-direction).to_track_quat('-Z', 'Y').to_euler()
        scene.collection.objects.link(cam)
        scene.camera = cam
        sun_data = bpy.data.lights.new("ARAP++ Preview Sun", 'SUN')
        sun_data.energy = 3.0
        sun = bpy.data.objects.new("ARAP++ Preview Sun", sun_data)
        sun.rotation_euler = (-(direction + Vector((-0.6, 0.0, 0.8)))).to_track_quat('-Z', 'Y').to_euler()
        scene.collection.objects.link(sun)
        world = bpy.data.worlds.new("ARAP++ Preview World")
        world.color = (background,) * 3
        if getattr(world, "node_tree", None) is None and hasattr(world, "use_nodes"):
            world.use_nodes = True
        bg = world.node_tree.nodes.get("Background") if world.node_tree else None
        if bg is not None:
            bg.inputs["Color"].default_value = (background, background, background, 1.0)
            bg.inputs["Strength"].default_value = 1.0
        scene.world = world
        made = [(bpy.data.objects, cam), (bpy.data.cameras, cam_data), (bpy.data.objects, sun),
                (bpy.data.lights, sun_data), (bpy.data.worlds, world)]

        scene.render.engine = 'CYCLES'
        scene.cycles.device = 'CPU'  # headless machines have no GPU; CPU always works
        scene.cycles.samples = samples
        # Off by default: deterministic and cheap. On, it lets a large render get by with few samples.
        scene.cycles.use_denoising = bool(denoise) and denoise_available()
        if scene.cycles.use_denoising:
            scene.cycles.denoiser = 'OPENIMAGEDENOISE'
            scene.cycles.denoising_input_passes = 'RGB_ALBEDO_NORMAL'  # keeps the checker's edges sharp
        scene.cycles.use_adaptive_sampling = False
        scene.cycles.max_bounces = 2
        scene.render.resolution_x = scene.render.resolution_y = int(resolution)
        scene.render.resolution_percentage = 100
        scene.render.film_transparent = False
        scene.render.image_settings.file_format = 'PNG'
        scene.render.image_settings.color_mode = 'RGB'
        # Standard, not AgX/Filmic: the distortion colours must come out as documented.
        scene.view_settings.view_transform = 'Standard'
        scene.view_settings.look = 'None'
        scene.render.filepath = str(filepath)
        view_layer = scene.view_layers[0]
        view_layer.material_override = material
        with bpy.context.temp_override(scene=scene, view_layer=view_layer):
            bpy.ops.render.render(write_still=True, scene=scene.name, layer=view_layer.name)
    finally:
        bpy.data.scenes.remove(scene)
        for coll, block in made:
            coll.remove(block)
    return str(filepath)


def denoise_available():
    """Whether Cycles in this build has OpenImageDenoise (the bpy wheels for x86-64 Linux do)."""
    try:
        import _cycles
    except ImportError:
        return False
    return bool(getattr(_cycles, "with_openimagedenoise", False))


def render_distortion(objects, filepath, which="area", **kw):
    """Render the area or angle distortion colours (computed from the active UV map when missing)."""
    name = distortion.AREA_COLOR if which == "area" else distortion.ANGLE_COLOR
    for ob in objects:
        if ob.data.attributes.get(name) is None:
            distortion.write_distortion(ob.data)
    return render_preview(objects, filepath, material=attribute_material(name), **kw)


def side_by_side(paths, out_path, titles=None, suptitle=None):
    """Put PNGs next to each other: with titles through matplotlib when it is there, else raw pixels."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import matplotlib.image as mpimg
    except ImportError:
        return _concat_pixels(paths, out_path)
    fig, axes = plt.subplots(1, len(paths), figsize=(3.2 * len(paths), 3.5), dpi=100)
    for ax, p, t in zip(list(axes) if len(paths) > 1 else [axes], paths, titles or [None] * len(paths)):
        ax.imshow(mpimg.imread(p))
        ax.set_axis_off()
        if t:
            ax.set_title(t, fontsize=9)
    if suptitle:
        fig.suptitle(suptitle, fontsize=10)
    fig.tight_layout()
    fig.savefig(str(out_path))
    plt.close(fig)
    return str(out_path)


def _concat_pixels(paths, out_path):
    import numpy as np
    imgs = []
    for p in paths:
        im = bpy.data.images.load(str(p))
        px = np.empty(im.size[0] * im.size[1] * 4, dtype=np.float32)
        im.pixels.foreach_get(px)
        imgs.append(px.reshape(im.size[1], im.size[0], 4))
        bpy.data.images.remove(im)
    h = max(i.shape[0] for i in imgs)
    row = np.concatenate([np.pad(i, ((0, h - i.shape[0]), (0, 0), (0, 0))) for i in imgs], axis=1)
    out = bpy.data.images.new("ARAP++ side by side", row.shape[1], row.shape[0])
    out.pixels.foreach_set(row.ravel())
    out.filepath_raw = str(out_path)
    out.file_format = 'PNG'
    out.save()
    bpy.data.images.remove(out)
    return str(out_path)
