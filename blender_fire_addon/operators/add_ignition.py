import bpy

from ..scene.domains import context_domain
from ..scene.words import report
from .add_flow_primitive import add_fire_empty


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
        empty = add_fire_empty(context, "Fire Ignition", "SPHERE")
        empty.fire.role = "IGNITION"
        ignition = empty.fire.ignition
        ignition.domain = domain
        empty.empty_display_size = ignition.radius
        return {"FINISHED"}
