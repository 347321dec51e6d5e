"""The live preview's controls: a subpanel of the Physics tab's Fire panel, and a toggle in the sidebar."""

import bpy

from ..bake import state as bake_state
from ..preview import live
from .physics import FirePhysicsPanel


def draw_preview_status(layout, domain):
    found = live.status(domain)
    if found is not None:
        text, is_problem = found
        layout.label(text=text, translate=False, icon="ERROR" if is_problem else "INFO")


def draw_preview_toggle(layout, domain):
    """The sidebar's one-line version: the toggle and what the preview holds."""
    preview = domain.fire.domain.preview
    row = layout.row()
    row.enabled = not bake_state.is_baking(domain.name)
    row.prop(preview, "enabled", toggle=True, icon="PLAY")
    if preview.enabled:
        draw_preview_status(layout, domain)


class FIRE_PT_preview(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Live Preview"
    bl_parent_id = "FIRE_PT_fire"
    role = "DOMAIN"

    def draw_header(self, context):
        self.layout.enabled = self.settings_enabled(context)
        self.layout.prop(context.object.fire.domain.preview, "enabled", text="")

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = self.settings_enabled(context)
        domain = context.object
        preview = domain.fire.domain.preview
        col = layout.column()
        col.active = preview.enabled
        col.row().prop(preview, "display", expand=True)
        if preview.display == "VOLUME":
            col.prop(preview, "resolution")
        col.prop(preview, "show_flow")
        col.prop(preview, "cache_limit", text="Cache Memory (MB)")
        if preview.enabled:
            draw_preview_status(layout, domain)


classes = (FIRE_PT_preview,)
