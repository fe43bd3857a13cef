# SPDX-License-Identifier: GPL-3.0-or-later

import time

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty
from bpy.types import AddonPreferences, Operator

from . import unwrap_core

# The add-on's own package ("bl_ext.<repo>.arap_pp_uv" when installed as an extension).
ADDON_ID = __package__

WEIGHT_ITEMS = (
    ('mean_value', "Mean Value", "Floater's mean-value weights (the paper's choice)"),
    ('cotan', "Cotangent", "Cotangent weights; may be negative on obtuse meshes"),
    ('shape_preserving', "Shape Preserving", "Floater's shape-preserving weights"),
    ('intrinsic', "Intrinsic", "Half conformal, half authalic (Desbrun et al.)"),
    ('uniform', "Uniform", "Tutte's uniform weights"),
)
FITTING_ITEMS = (
    ('isometric', "Isometric", "Local fit is a rotation: preserve lengths"),
    ('conformal', "Conformal", "Local fit is a similarity: preserve angles"),
    ('authalic', "Authalic", "Local fit has unit determinant: preserve areas"),
)
START_ITEMS = (
    ('auto', "Auto", "LSCM when it does not fold and has less area distortion than the paper's start; "
                     "nearly flat islands then converge at once"),
    ('shape_preserving', "Shape-Preserving", "The paper's start: Floater's map with the boundary on a circle"),
    ('lscm', "LSCM", "Least squares conformal map (may fold on hard meshes)"),
)
HOLE_ITEMS = (
    ('virtual_nodes', "Virtual Nodes", "Fill each hole with a virtual node while solving"),
    ('lscm_init', "LSCM Start", "Start from a conformal (LSCM) map, then iterate"),
)

# Options shared by the operator and the add-on preferences (whose values are the defaults).
OPTION_NAMES = (
    "weights", "fitting", "initial_map", "iterations", "tolerance", "use_stretch", "stretch_theta",
    "holes", "auto_cut", "auto_seams", "chart_l2_bound", "chart_area_bound", "no_flip", "pack_islands",
    "margin", "pack_shape", "correct_aspect",
)


def _option_props():
    return dict(
        weights=EnumProperty(name="Weights", items=WEIGHT_ITEMS, default='mean_value',
                             description="Convex-combination weights of the global phase"),
        fitting=EnumProperty(name="Fitting", items=FITTING_ITEMS, default='isometric',
                             description="Family of the per-triangle fitting matrix"),
        initial_map=EnumProperty(name="Start", items=START_ITEMS, default='auto',
                                 description="Initial map the local/global iterations start from"),
        iterations=IntProperty(name="Iterations", default=5, min=1, soft_max=50, max=1000,
                               description="Maximum local/global iterations"),
        tolerance=FloatProperty(name="Tolerance", default=1e-3, min=0.0, soft_max=0.1, precision=4,
                                description="Stop when angle and area distortion change less than this"),
        use_stretch=BoolProperty(name="Stretch Operator", default=False,
                                 description="Weigh vertices by their local stretch (reduces area distortion)"),
        stretch_theta=FloatProperty(name="Stretch θ", default=1.0, soft_min=-4.0, soft_max=4.0,
                                    description="Exponent of the stretch operator"),
        holes=EnumProperty(name="Holes", items=HOLE_ITEMS, default='virtual_nodes',
                           description="How islands with several boundary loops are flattened"),
        auto_cut=BoolProperty(name="Auto-Cut", default=False,
                              description="Cut closed islands open instead of skipping them"),
        auto_seams=BoolProperty(
            name="Auto Seams", default=False,
            description="Cut closed islands, and islands that would stretch too much, into charts that each stay "
                        "within the bounds, flip-free and overlap-free; the cuts are marked as seams"),
        chart_l2_bound=FloatProperty(
            name="Max Stretch", default=1.1, min=1.0, soft_max=2.0, precision=3,
            description="Auto Seams: largest L2 stretch of a chart (1 is no stretch)"),
        chart_area_bound=FloatProperty(
            name="Max Area Distortion", default=0.05, min=0.0, soft_max=0.5, precision=3,
            description="Auto Seams: largest area distortion of a chart (0 keeps every face's area share)"),
        no_flip=BoolProperty(name="No Flip", default=True,
                             description="Guarantee no flipped faces"),
        pack_islands=BoolProperty(name="Pack Islands", default=True,
                                  description="Pack the unwrapped islands into the UV tile"),
        margin=FloatProperty(name="Margin", default=0.001, min=0.0, max=1.0, precision=3,
                             description="Space between packed islands"),
        pack_shape=EnumProperty(
            name="Pack Shape", default='AABB',
            items=(('AABB', "Bounding Box", "Pack island bounding boxes (fast)"),
                   ('CONVEX', "Convex Hull", "Pack convex hulls (tighter, slower)"),
                   ('CONCAVE', "Exact Shape", "Pack the exact island outlines (tightest, slowest)")),
            description="Shape used for packing (bpy.ops.uv.pack_islands shape_method)"),
        correct_aspect=BoolProperty(name="Correct Aspect", default=True,
                                    description="Map UVs taking the image aspect ratio into account"),
    )


def addon_preferences(context):
    addon = context.preferences.addons.get(ADDON_ID)
    return addon.preferences if addon is not None else None


def _image_aspect(context, ob):
    """(aspx, aspy) of the image the UVs are for, as Blender's Unwrap looks it up."""
    image = None
    space = context.space_data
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


class UV_OT_arappp_unwrap(Operator):
    """Unwrap the selected faces with ARAP++, islands split by seams and by the edge of the selection"""
    bl_idname = "uv.arappp_unwrap"
    bl_label = "ARAP++"
    bl_options = {'REGISTER', 'UNDO'}

    # Not a preference: whether the current UVs hold the seams is a property of the asset at hand.
    __annotations__ = dict(
        _option_props(),
        seams_from_uv=BoolProperty(
            name="Seams from UV Islands", default=False,
            description="First mark seams where the active UV map is split (UV > Seams from Islands), "
                        "so an asset whose seams live only in its UVs keeps its islands"),
    )

    @classmethod
    def poll(cls, context):
        return context.mode == 'EDIT_MESH'

    def _apply_preference_defaults(self, context):
        prefs = addon_preferences(context)
        if prefs is None:
            return
        for name in OPTION_NAMES:
            if not self.properties.is_property_set(name):
                setattr(self, name, getattr(prefs, name))

    def solver_options(self):
        return dict(
            weights=self.weights,
            fitting=self.fitting,
            initial_map=self.initial_map,
            max_iterations=self.iterations,
            tolerance=self.tolerance,
            stretch_theta=self.stretch_theta if self.use_stretch else None,
            holes=self.holes,
            auto_cut=self.auto_cut,
            no_flip=self.no_flip,
            **(dict(auto_seams=True, chart_l2_bound=self.chart_l2_bound, chart_area_bound=self.chart_area_bound)
               if self.auto_seams else {}),
        )

    def draw(self, _context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        col = layout.column()
        col.prop(self, "seams_from_uv")
        col.prop(self, "weights")
        col.prop(self, "fitting")
        col.prop(self, "initial_map")
        col.prop(self, "iterations")
        col.prop(self, "tolerance")
        col.prop(self, "use_stretch")
        sub = col.column()
        sub.active = self.use_stretch
        sub.prop(self, "stretch_theta")
        col.prop(self, "holes")
        col.prop(self, "auto_cut")
        col.prop(self, "auto_seams")
        sub = col.column()
        sub.active = self.auto_seams
        sub.prop(self, "chart_l2_bound")
        sub.prop(self, "chart_area_bound")
        col.prop(self, "no_flip")
        col.prop(self, "pack_islands")
        sub = col.column()
        sub.active = self.pack_islands
        sub.prop(self, "margin")
        sub.prop(self, "pack_shape")
        col.prop(self, "correct_aspect")

    def invoke(self, context, _event):
        return self.execute(context)

    def execute(self, context):
        import bmesh
        try:
            import arappp
        except ImportError as ex:
            self.report({'ERROR'}, "ARAP++: the arappp solver is not installed ({})".format(ex))
            return {'CANCELLED'}

        self._apply_preference_defaults(context)
        prefs = addon_preferences(context)
        show_summary = True if prefs is None else prefs.show_distortion_summary
        t_start = time.perf_counter()
        global last_summary
        if self.seams_from_uv:
            problem = self._seams_from_uv(context)
            if problem:
                last_summary = None
                self.report({'ERROR'}, "ARAP++: " + problem + "; nothing was changed")
                return {'CANCELLED'}

        # Gather every mesh once (objects sharing a mesh come through once).
        work = []
        for ob in context.objects_in_mode_unique_data:
            if ob.type != 'MESH':
                continue
            bm = bmesh.from_edit_mesh(ob.data)
            mesh = unwrap_core.read_mesh(ob, bm)
            if not mesh.n_selected:
                continue
            work.append((ob, bm, mesh, unwrap_core.collect_islands(mesh, ob.name)))

        if not work:
            self.report({'ERROR'}, "ARAP++: no selected faces")
            return {'CANCELLED'}

        options = self.solver_options()
        # Progress counts faces, so one huge island does not sit at the same mark as a tiny one.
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
        ob = island = None
        try:
            for ob, bm, mesh, islands in work:
                island = None
                uv_layer = bm.loops.layers.uv.active
                if uv_layer is None:
                    uv_layer = bm.loops.layers.uv.new("UVMap")
                    added.append((ob, bm, uv_layer))
                unwrap_core.mesh_triangles(bm, mesh)
                aspx, aspy = _image_aspect(context, ob) if self.correct_aspect else (1.0, 1.0)
                ok = []
                for island in islands:
                    unwrap_core.unwrap_island(arappp, island, mesh, options)
                    if island.error is None:
                        if not island.has_pins and aspx != aspy:
                            if aspx > aspy:
                                unwrap_core.transform_island(island, aspy / aspx, 1.0, (0.0, 0.0))
                            else:
                                unwrap_core.transform_island(island, 1.0, aspx / aspy, (0.0, 0.0))
                        ok.append(island)
                    else:
                        failed.append((ob, bm, uv_layer, island))
                    done += len(island.faces)
                    wm.progress_update(done)
                written.append((ob, bm, uv_layer, mesh, ok))
        except Exception as ex:
            last_summary = None
            where = ("{} of \"{}\"".format(island.describe(), ob.name) if island is not None
                     else "\"{}\"".format(ob.name) if ob is not None else "set-up")
            self.report({'ERROR'}, "ARAP++: unexpected error in {}: {}: {}; no UVs were changed".format(
                where, type(ex).__name__, ex))
            for ob, bm, uv_layer in added:
                bm.loops.layers.uv.remove(uv_layer)
                bmesh.update_edit_mesh(ob.data, loop_triangles=False, destructive=False)
            return {'CANCELLED'}
        finally:
            wm.progress_end()

        self._place_islands([isl for *_, ok in written for isl in ok])
        # The UVs each mesh holds after the write, for the report; None where it must re-read them.
        wrote = []
        for ob, bm, uv_layer, mesh, ok in written:
            wrote.append(unwrap_core.write_uvs(ok, bm, uv_layer, mesh) if ok else None)
            # Auto Seams' cuts become the mesh's seams, for the artist to see, edit and re-unwrap.
            unwrap_core.mark_seams(bm, [e for isl in ok for e in isl.chart_seams])
            bmesh.update_edit_mesh(ob.data, loop_triangles=False, destructive=False)

        if self.pack_islands and any(ok for *_, ok in written):
            self._pack(context, written, failed)
            # Packing moves, turns and scales islands in float32; a sliver's sign could change.
            wrote = [None] * len(written)

        self._report(written, failed, time.perf_counter() - t_start, show_summary, options, wrote)
        return {'FINISHED'}

    def _seams_from_uv(self, context):
        """Mark seams along the active UV map's island boundaries with Blender's own operator.

        Returns what stops it (a mesh with selected faces but no UV map), or None when done.
        """
        import bmesh
        obs = [ob for ob in context.objects_in_mode_unique_data if ob.type == 'MESH' and ob.data.total_face_sel]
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

    def _place_islands(self, islands):
        """Bring unpinned islands into the unit tile at one common scale.

        Pinned islands stay where their pins put them. Relative island sizes are kept so that texel
        density is uniform; packing (when enabled) then arranges them.
        """
        free = [isl for isl in islands if not isl.has_pins]
        if not free:
            return
        extent = 0.0
        for isl in free:
            lo, hi = unwrap_core.island_bounds(isl)
            extent = max(extent, float((hi - lo).max()))
        scale = 1.0 / extent if extent > 0.0 else 1.0
        for isl in free:
            unwrap_core.transform_island(isl, scale, scale, (0.0, 0.0))

    def _pack(self, context, written, failed):
        """Pack the new islands only: failed islands keep their old UVs, pinned ones stay put."""
        import bmesh
        sync = context.scene.tool_settings.use_uv_select_sync
        hidden = []
        for ob, bm, uv_layer, island in failed:
            for f in unwrap_core.bm_faces(bm, island.faces):
                # Hidden faces are invisible to the packer, so old UVs cannot move.
                hidden.append((bm, f, [(l, l.uv_select_vert, l.uv_select_edge) for l in f.loops]
                               if hasattr(f, "uv_select") else None))
                f.hide_set(True)
        if not sync:
            # Without sync selection the packer reads UV selection: select what was unwrapped.
            for ob, bm, uv_layer, mesh, ok in written:
                unwrap_core.select_uvs(bm, uv_layer, ok, mesh, _set_uv_selected)
        for ob, *_ in written:
            bmesh.update_edit_mesh(ob.data, loop_triangles=False, destructive=False)
        try:
            bpy.ops.uv.pack_islands(margin=self.margin, shape_method=self.pack_shape, pin=True, pin_method='LOCKED')
        except RuntimeError as ex:
            # The unwrap itself is done and valid; an unpackable context should not throw it away.
            self.report({'WARNING'}, "ARAP++: islands not packed: {}".format(ex))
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

    def _report(self, written, failed, seconds, show_summary, options, wrote):
        n_ok = 0
        n_faces = 0
        n_tris = 0
        flipped = 0
        weighted = {}
        finite = True
        for (ob, bm, uv_layer, mesh, ok), uv in zip(written, wrote):
            # What is in the mesh now, after packing: the counts describe the UVs the user gets.
            if ok and uv is None:
                uv = unwrap_core.read_uvs(ob, bm, uv_layer)
            for island in ok:
                n_ok += 1
                n_faces += len(island.faces)
                n_tris += island.tri_count
                flipped += unwrap_core.count_flipped(island, uv)
                finite = finite and unwrap_core.uvs_finite(island, uv, mesh)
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
        # Kept for scripts (the batch tool, tests) that want numbers rather than the status text.
        global last_summary
        last_summary = dict(
            islands=n_ok, faces=n_faces, triangles=n_tris, seconds=seconds, flipped=flipped,
            overlapping=len(overlapping), charts=sum(isl.charts for *_, ok in written for isl in ok),
            finite=finite, failed=[(ob.name, len(isl.faces), isl.error) for ob, _bm, _uvl, isl in failed],
            # Blender face indices of the failed islands, per object: the batch tool measures and
            # reports the other faces only.
            failed_faces=_failed_faces(failed),
            duplicates=duplicates, pin_flips=pin_flips,
            options=dict(options, pack_islands=self.pack_islands, margin=self.margin,
                         pack_shape=self.pack_shape, correct_aspect=self.correct_aspect),
            **{k: (v[0] / v[1] if v[1] else None) for k, v in weighted.items()},
        )
        self.report({'INFO'}, ", ".join(parts))
        for note in notes:
            self.report({'WARNING'}, note)
        # A panic in the core is a bug to report, not a property of the mesh: always an ERROR, never
        # cut off by the limit (and from a script bpy.ops then raises, so batch runs notice it).
        for ob, _bm, _uvl, island in failed:
            if island.internal_error:
                self.report({'ERROR'}, "ARAP++: solver error, kept old UVs of {} on \"{}\": {}".format(
                    island.describe(), ob.name, island.error))
        for ob, island in overlapping[:10]:
            self.report({'WARNING'}, "ARAP++: {} on \"{}\" overlaps itself ({} crossing{} of its UV boundary); "
                        "add seams there or use Auto Seams".format(island.describe(), ob.name, island.overlaps,
                                                                    "" if island.overlaps == 1 else "s"))
        limit = 10
        plain = [(ob, island) for ob, _bm, _uvl, island in failed if not island.internal_error]
        for ob, island in plain[:limit]:
            self.report({'WARNING'}, "ARAP++: kept old UVs of {} on \"{}\": {}".format(
                island.describe(), ob.name, island.error))
        if len(plain) > limit:
            self.report({'WARNING'}, "ARAP++: {} more islands not unwrapped".format(len(plain) - limit))


# Summary of the most recent run in this session; see ``_report``.
last_summary = None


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


class ARAPPP_AddonPreferences(AddonPreferences):
    bl_idname = ADDON_ID

    __annotations__ = dict(
        _option_props(),
        show_distortion_summary=BoolProperty(
            name="Show Distortion Summary", default=True,
            description="Include angle and area distortion in the status line after unwrapping"),
    )

    def draw(self, _context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "show_distortion_summary")
        layout.label(text="Default options:")
        col = layout.column()
        for name in OPTION_NAMES:
            col.prop(self, name)


def menu_func(self, _context):
    layout = self.layout
    layout.separator()
    # The menu's own draw leaves EXEC_REGION_WIN behind; invoke so preferences and redo apply.
    layout.operator_context = 'INVOKE_REGION_WIN'
    layout.operator(UV_OT_arappp_unwrap.bl_idname, text="ARAP++")


classes = (
    UV_OT_arappp_unwrap,
    ARAPPP_AddonPreferences,
)
