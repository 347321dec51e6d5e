import bpy

from ..scene.domains import context_domain
from ..scene.words import report


class FIRE_OT_add_ignition(bpy.types.Operator):
    """Add a fire ignition at the 3D cursor: an Empty that lights the spreading emitters of the active fire domain
    it touches, at its Lit At time (put it on an emitter with Spread on)"""

    bl_idname = "fire.add_ignition"
    bl_label = "Add Fire Ignition"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def execute(self, context):
        domain = context_domain(context)
        if domain is None:
            self.report(
                {"ERROR"}, report("Select a fire domain (or one of its emitters) first, or make one with Quick Fire")
            )
            return {"CANCELLED"}
        empty = bpy.data.objects.new("Fire Ignition", None)
        empty.empty_display_type = "SPHERE"
        empty.location = context.scene.cursor.location
        context.collection.objects.link(empty)
        empty.fire.role = "IGNITION"
        ignition = empty.fire.ignition
        ignition.domain = domain
        empty.empty_display_size = ignition.radius
        for ob in context.selected_objects:
            ob.select_set(False)
        empty.select_set(True)
        context.view_layer.objects.active = empty
        return {"FINISHED"}
