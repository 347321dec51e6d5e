import bpy
from mathutils import Vector

from ..content import preset_scenes, stage
from ..scene.camera_view import camera_warnings
from ..scene.words import iface, report

DARK_SET_PRESETS = {"CANDLE", "TORCH", "MOVING_TORCH"}
"""Small fires whose glow Blender's default grey world washes out: adding one without the Stage says so."""


class FIRE_OT_add_preset_fire(bpy.types.Operator):
    """Add a ready-made fire at the 3D cursor: its burning objects, maps or motion, and a domain with the
    preset's settings, material and lights"""

    bl_idname = "fire.add_preset_fire"
    bl_label = "Add Preset Fire"
    bl_options = {"REGISTER", "UNDO"}

    preset: bpy.props.EnumProperty(name="Preset", items=preset_scenes.PRESET_ITEMS, default="CAMPFIRE")
    stage: bpy.props.BoolProperty(
        name="Stage",
        default=False,
        description="Set the fire in a dark set: the scene's world made a dark night blue, and a grey floor "
        "under the fire (Blender's default grey world washes a small fire's glow out)",
    )

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def execute(self, context):
        domain = preset_scenes.build_preset_fire(context, self.preset, context.scene.cursor.location)
        if self.stage:
            _set_stage(context, domain)
        for ob in context.selected_objects:
            ob.select_set(False)
        domain.select_set(True)
        context.view_layer.objects.active = domain
        label = preset_scenes.preset_fire(self.preset).label
        self.report(
            {"INFO"}, report('Added the {preset} fire: bake "{domain}"', preset=iface(label), domain=domain.name)
        )
        if self.preset in DARK_SET_PRESETS and not self.stage:
            self.report(
                {"INFO"},
                report(
                    "The {preset} is made to be seen in a dark set: tick Stage (Adjust Last Operation) for a dark "
                    "world and a floor",
                    preset=iface(label),
                ),
            )
        for warning in camera_warnings(context.scene, domain):
            self.report({"WARNING"}, warning)
        return {"FINISHED"}


def _set_stage(context, domain):
    """A dark world for the scene, and a floor under the preset's objects, in the preset's collection."""
    collection = domain.users_collection[0]
    meshes = [ob for ob in collection.objects if ob.type == "MESH"] or [domain]
    corners = [ob.matrix_world @ Vector(c) for ob in meshes for c in ob.bound_box]
    lo = Vector([min(c[a] for c in corners) for a in range(3)])
    hi = Vector([max(c[a] for c in corners) for a in range(3)])
    stage.add_floor(collection, lo, hi)
    stage.dark_world(context.scene)
