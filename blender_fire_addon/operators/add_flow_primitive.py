import bpy

from ..properties import FLOW_KIND_ITEMS
from ..scene.domains import context_domain
from ..scene.words import report

DESCRIPTIONS = {
    "SOURCE": "Add a fire source at the 3D cursor: an Empty that blows the gas of the active fire domain outwards",
    "SINK": "Add a fire sink at the 3D cursor: an Empty that draws the gas of the active fire domain in",
    "VORTEX": "Add a fire vortex at the 3D cursor: an Empty that swirls the gas of the active fire domain "
    "around its local Z axis",
}
NAMES = {"SOURCE": "Fire Source", "SINK": "Fire Sink", "VORTEX": "Fire Vortex"}


def active_domain_or_report(operator, context):
    """The fire domain the new Empty acts in (the active one, or the active emitter's); None after telling the
    artist how to get one."""
    domain = context_domain(context)
    if domain is None:
        operator.report(
            {"ERROR"}, report("Select a fire domain (or one of its emitters) first, or make one with Quick Fire")
        )
    return domain


def add_fire_empty(context, name: str, display_type: str):
    """A new Empty ``name`` at the 3D cursor in the active collection, selected and active alone (a flow
    primitive's or an ignition's object, its role still to set)."""
    empty = bpy.data.objects.new(name, None)
    empty.empty_display_type = display_type
    empty.location = context.scene.cursor.location
    context.collection.objects.link(empty)
    for ob in context.selected_objects:
        ob.select_set(False)
    empty.select_set(True)
    context.view_layer.objects.active = empty
    return empty


class FIRE_OT_add_flow_primitive(bpy.types.Operator):
    """Add a fire source, sink or vortex at the 3D cursor, acting in the active fire domain (vortex axis: local
    Z)"""

    bl_idname = "fire.add_flow_primitive"
    bl_label = "Add Fire Flow Primitive"
    bl_options = {"REGISTER", "UNDO"}

    kind: bpy.props.EnumProperty(name="Type", items=FLOW_KIND_ITEMS, default="VORTEX")

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    @classmethod
    def description(cls, _context, properties):
        return bpy.app.translations.pgettext_tip(DESCRIPTIONS[properties.kind])

    def execute(self, context):
        domain = active_domain_or_report(self, context)
        if domain is None:
            return {"CANCELLED"}
        empty = add_fire_empty(context, NAMES[self.kind], "SINGLE_ARROW" if self.kind == "VORTEX" else "SPHERE")
        flow = empty.fire.flow
        empty.fire.role = "FLOW"
        flow.kind = self.kind
        flow.domain = domain
        empty.empty_display_size = flow.radius
        return {"FINISHED"}
