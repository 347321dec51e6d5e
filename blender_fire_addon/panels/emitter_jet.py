"""The emitter's Jet sub-panel: the gas's initial velocity (``source_properties.FireJetSettings``)."""

import bpy

from .physics import FirePhysicsPanel


class FIRE_PT_emitter_jet(FirePhysicsPanel, bpy.types.Panel):
    """An emitter's jet: the gas's initial velocity (Mantaflow's Initial Velocity)."""

    bl_label = "Jet"
    bl_parent_id = "FIRE_PT_emitter"
    bl_options = {"DEFAULT_CLOSED"}
    role = "EMITTER"

    def draw(self, context):
        layout = self.settings_layout(context)
        e = context.object.fire.emitter
        jet = e.jet
        row = layout.row()
        row.active = e.emission == "SURFACE"
        row.prop(jet, "normal_speed")
        layout.prop(jet, "motion_factor")
        layout.prop(jet, "velocity")
        layout.prop(jet, "space")


classes = (FIRE_PT_emitter_jet,)
