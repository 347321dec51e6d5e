import bpy

from ..properties import FLOW_KIND_ITEMS
from ..scene.domains import context_domain


class FIRE_OT_add_flow_primitive(bpy.types.Operator):
    """Add a source, sink or vortex at the 3D cursor, acting in the active fire domain (vortex axis: local Z)"""

    bl_idname = "fire.add_flow_primitive"
    bl_label = "Add Flow Primitive"
    bl_options = {"REGISTER", "UNDO"}

    kind: bpy.props.EnumProperty(name="Type", items=FLOW_KIND_ITEMS, default="VORTEX")

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def execute(self, context):
        domain = context_domain(context)
        if domain is None:
            self.report({"ERROR"}, "Select a fire domain (or one of its emitters) first, or make one with "
                                   "Quick Fire")
            return {"CANCELLED"}
        label = self.kind.title()
        empty = bpy.data.objects.new(f"Fire {label}", None)
        empty.empty_display_type = "SINGLE_ARROW" if self.kind == "VORTEX" else "SPHERE"
        empty.location = context.scene.cursor.location
        context.collection.objects.link(empty)
        flow = empty.fire.flow
        empty.fire.role = "FLOW"
        flow.kind = self.kind
        flow.domain = domain
        empty.empty_display_size = flow.radius
        for ob in context.selected_objects:
            ob.select_set(False)
        empty.select_set(True)
        context.view_layer.objects.active = empty
        return {"FINISHED"}
