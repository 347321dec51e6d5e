"""The 3D viewport's sidebar tab "Fire": quick set-up and baking without leaving the viewport."""

import bpy

from ..scene.domains import linked_domain
from ..scene.words import iface
from .physics import draw_bake_controls
from .preview import draw_preview_toggle

FLOW_PRIMITIVE_BUTTONS = (
    ("SOURCE", "Source", "EMPTY_SINGLE_ARROW"),
    ("SINK", "Sink", "PIVOT_CURSOR"),
    ("VORTEX", "Vortex", "FORCE_VORTEX"),
)


class FIRE_PT_sidebar(bpy.types.Panel):
    bl_label = "Fire"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Fire"

    def draw(self, context):
        layout = self.layout
        col = layout.column(align=True)
        col.operator("fire.quick_fire", icon="FORCE_FORCE")
        col.operator_menu_enum("fire.add_preset_fire", "preset", text="Add Preset Fire", icon="PRESET")
        row = col.row(align=True)
        for kind, text, icon in FLOW_PRIMITIVE_BUTTONS:
            row.operator("fire.add_flow_primitive", text=text, icon=icon).kind = kind
        ob = context.object
        if ob is None:
            return
        role = ob.fire.bl_rna.properties["role"].enum_items[ob.fire.role].name
        layout.label(text=iface("{object}: {role}", object=ob.name, role=iface(role)), translate=False)
        domain = linked_domain(ob)
        if domain is None:
            return
        box = layout.box()
        box.label(text=iface('Domain "{domain}"', domain=domain.name), translate=False, icon="OUTLINER_DATA_VOLUME")
        draw_bake_controls(box, domain, context.scene)
        draw_preview_toggle(box, domain)


classes = (FIRE_PT_sidebar,)
