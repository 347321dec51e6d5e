"""The 3D viewport's sidebar tab "Fire": quick set-up and baking without leaving the viewport."""

import bpy

from ..scene.domains import linked_domain
from .physics import draw_bake_controls
from .preview import draw_preview_toggle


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
        for kind, icon in (("SOURCE", "EMPTY_SINGLE_ARROW"), ("SINK", "PIVOT_CURSOR"), ("VORTEX", "FORCE_VORTEX")):
            row.operator("fire.add_flow_primitive", text=kind.title(), icon=icon).kind = kind
        ob = context.object
        if ob is None:
            return
        layout.label(text=f"{ob.name}: {ob.fire.bl_rna.properties['role'].enum_items[ob.fire.role].name}")
        domain = linked_domain(ob)
        if domain is None:
            return
        box = layout.box()
        box.label(text=f"Domain \"{domain.name}\"", icon="OUTLINER_DATA_VOLUME")
        draw_bake_controls(box, domain)
        draw_preview_toggle(box, domain)


classes = (FIRE_PT_sidebar,)
