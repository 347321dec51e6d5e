import bpy

from .add_flow_primitive import active_domain_or_report, add_fire_empty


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
        domain = active_domain_or_report(self, context)
        if domain is None:
            return {"CANCELLED"}
        empty = add_fire_empty(context, "Fire Ignition", "SPHERE")
        empty.fire.role = "IGNITION"
        ignition = empty.fire.ignition
        ignition.domain = domain
        empty.empty_display_size = ignition.radius
        return {"FINISHED"}
