import bpy
from mathutils import Vector

from ..content import domain as domain_setup
from ..core import FireSizeSettings, bounds_diameter, expected_flame_height, wall_area
from ..scene.camera_view import camera_warnings
from ..scene.domains import moving_sweep
from ..scene.sources import merged_surface
from ..scene.surfaces import evaluated_face_count
from ..scene.units import SceneUnits
from ..scene.words import report

ROOM_ABOVE, ROOM_ROUND, ROOM_BELOW = 1.6, 0.6, 0.1
"""Room left in the domain above, round and below the emitters, in expected mean flame heights: the flames'
tips reach higher than the mean, and they sway. In proportion to the fire, so the domain's resolution gives
a fire of any size as many voxels (a fixed 1 m margin, as Quick Smoke's, would leave a small fire a few
voxels and a large one no room)."""


def _world_bounds(objects):
    lo = Vector((float("inf"),) * 3)
    hi = -lo
    for obj in objects:
        for corner in obj.bound_box:
            co = obj.matrix_world @ Vector(corner)
            lo = Vector(map(min, lo, co))
            hi = Vector(map(max, hi, co))
    return lo, hi


def _sweep_bounds(context, meshes):
    """(lo, hi) of where the meshes that may move go over the scene's frame range; None when none moves. The
    scene's frame is set back as it was."""
    scene = context.scene
    frame, subframe = scene.frame_current, scene.frame_subframe
    try:
        points = moving_sweep(scene, context.view_layer, meshes, scene.frame_start, scene.frame_end)
    finally:
        scene.frame_set(frame, subframe=subframe)
    if len(points) == 0:
        return None
    return Vector(points.min(axis=0)), Vector(points.max(axis=0))


class FIRE_OT_quick_fire(bpy.types.Operator):
    """Set the selected meshes on fire: a fire domain around them, with its material and lights, ready to bake
    (like Quick Smoke)"""

    bl_idname = "fire.quick_fire"
    bl_label = "Quick Fire"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def execute(self, context):
        selected = list(context.selected_objects)
        # Anything that evaluates to faces burns: meshes, bevelled or extruded curves, text, Geometry Nodes output.
        depsgraph = context.evaluated_depsgraph_get()
        meshes = [ob for ob in selected if evaluated_face_count(ob, depsgraph) > 0]
        skipped = [ob for ob in selected if ob not in meshes]
        if not meshes:
            if len(skipped) == 1:
                self.report(
                    {"ERROR"}, report('Nothing to set on fire: "{name}" has no faces to burn', name=skipped[0].name)
                )
            elif skipped:
                self.report(
                    {"ERROR"},
                    report(
                        "Nothing to set on fire: {names} have no faces to burn",
                        names=", ".join(f'"{ob.name}"' for ob in skipped[:4]),
                    ),
                )
            else:
                self.report(
                    {"ERROR"}, report("Select at least one object with faces (a mesh, curve or text) to set on fire")
                )
            return {"CANCELLED"}

        lo, hi = _world_bounds(meshes)
        # The box the flames of a fire this size need, round the emitters (the fire's size in metres, the box in
        # scene units).
        units = SceneUnits.of(context.scene)
        diameter = bounds_diameter(units.to_metres(lo), units.to_metres(hi))
        # Round where they go, too, for those that move (keyframed, parented, deformed) over the scene's frames:
        # a torch carried across the set keeps its fire inside the box. The fire's size stays what it is now.
        moved = _sweep_bounds(context, meshes)
        if moved is not None:
            lo, hi = Vector(map(min, lo, moved[0])), Vector(map(max, hi, moved[1]))
        # A solid burns on its sides too (a new domain's Heat Release counts them: FireSizeSettings).
        surface = merged_surface(meshes, depsgraph, units)
        walls = wall_area(*surface) if surface is not None else 0.0
        flames = units.length_to_scene(expected_flame_height(FireSizeSettings(), diameter, walls))
        bottom, top = lo.z - ROOM_BELOW * flames, hi.z + ROOM_ABOVE * flames
        centre = Vector(((lo.x + hi.x) / 2, (lo.y + hi.y) / 2, (bottom + top) / 2))
        half = Vector(
            ((hi.x - lo.x) / 2 + ROOM_ROUND * flames, (hi.y - lo.y) / 2 + ROOM_ROUND * flames, (top - bottom) / 2)
        )
        domain = domain_setup.new_domain(
            context, context.collection, "Fire", location=centre, scale=half, emitters=meshes
        )

        for ob in selected:
            ob.select_set(False)
        domain.select_set(True)
        context.view_layer.objects.active = domain
        if moved is not None:
            scene = context.scene
            self.report(
                {"INFO"},
                report(
                    "The fire's box spans where the moving meshes go over frames {first}–{last}",
                    first=scene.frame_start,
                    last=scene.frame_end,
                ),
            )
        if skipped:
            names = ", ".join(f'"{ob.name}"' for ob in skipped[:4]) + (" …" if len(skipped) > 4 else "")
            self.report({"WARNING"}, report("Only objects with faces can burn; skipped {names}", names=names))
        for warning in camera_warnings(context.scene, domain):
            self.report({"WARNING"}, warning)
        return {"FINISHED"}
