import bpy

from ..content import preset_scenes
from ..scene.words import iface, report


class FIRE_OT_add_preset_fire(bpy.types.Operator):
    """Add a ready-made fire at the 3D cursor: its burning objects, maps or motion, and a domain with the
    preset's settings, material and lights"""

    bl_idname = "fire.add_preset_fire"
    bl_label = "Add Preset Fire"
    bl_options = {"REGISTER", "UNDO"}

    preset: bpy.props.EnumProperty(name="Preset", items=preset_scenes.PRESET_ITEMS, default="CAMPFIRE")

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def execute(self, context):
        domain = preset_scenes.build_preset_fire(context, self.preset, context.scene.cursor.location)
        for ob in context.selected_objects:
            ob.select_set(False)
        domain.select_set(True)
        context.view_layer.objects.active = domain
        label = preset_scenes.preset_fire(self.preset).label
        self.report(
            {"INFO"}, report('Added the {preset} fire: bake "{domain}"', preset=iface(label), domain=domain.name)
        )
        return {"FINISHED"}
