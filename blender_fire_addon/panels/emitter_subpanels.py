"""The emitter's sub-panels for the Blender ways of making fire: Points (particles, point clouds, vertices) and
Jet (the gas's initial velocity); their settings are ``source_properties``'."""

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


class FIRE_PT_emitter_points(FirePhysicsPanel, bpy.types.Panel):
    """Which points burn, and how big their balls of fire are."""

    bl_label = "Points"
    bl_parent_id = "FIRE_PT_emitter"
    role = "EMITTER"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and context.object.fire.emitter.emission in {"PARTICLES", "POINTS"}

    def draw(self, context):
        layout = self.settings_layout(context)
        ob = context.object
        points = ob.fire.emitter.points
        if ob.fire.emitter.emission == "PARTICLES":
            layout.prop_search(points, "particle_system", ob, "particle_systems")
        else:
            layout.prop(points, "radius")
        layout.prop(points, "size_scale")
        if ob.fire.emitter.emission == "POINTS":  # point attributes: each point's fuel and ignition
            maps = ob.fire.emitter.vertex_maps
            for kind in ("fuel", "propagation"):
                col = layout.column(align=True)
                col.prop(maps, f"{kind}_from")
                if getattr(maps, f"{kind}_from") != "NONE":
                    col.prop(maps, f"{kind}_name", text="Attribute")
            if maps.propagation_from != "NONE":
                layout.prop(ob.fire.emitter, "propagation_time")


classes = (FIRE_PT_emitter_points, FIRE_PT_emitter_jet)
