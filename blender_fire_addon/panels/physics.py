"""Physics properties tab: the fire's panels, laid out like Mantaflow's fluid panels."""

import bpy

from .. import bake_session, light_sync, material
from ..domain_lookup import linked_domain
from ..scene_export import uses_rates
from ..settings_presets import FIRE_PT_domain_presets


class FirePhysicsPanel:
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "physics"

    role = None  # a subclass shows only for objects with this fire role

    @classmethod
    def poll(cls, context):
        ob = context.object
        if ob is None:
            return False
        return cls.role is None or ob.fire.role == cls.role

    @staticmethod
    def settings_enabled(context) -> bool:
        """False while the object's domain bakes: its settings are greyed out."""
        return not bake_session.is_baking(linked_domain(context.object))


def draw_range(layout, group, low, high, text=None):
    col = layout.column(align=True)
    col.prop(group, low, text=text)
    col.prop(group, high, text="Max")


class FIRE_PT_fire(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Fire"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        ob = context.object
        layout.enabled = self.settings_enabled(context)
        layout.prop(ob.fire, "role")
        role = ob.fire.role
        wanted = {"DOMAIN": {"VOLUME"}, "EMITTER": {"MESH"}, "FLOW": None}.get(role)
        if wanted and ob.type not in wanted:
            box = layout.box()
            box.alert = True
            box.label(text={"DOMAIN": "A fire domain must be a Volume object (use Quick Fire)",
                            "EMITTER": "Only mesh objects can burn"}[role], icon="ERROR")


# --------------------------------------------------------------------------------------------- domain
class FIRE_PT_domain(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Domain"
    bl_parent_id = "FIRE_PT_fire"
    role = "DOMAIN"

    def draw_header_preset(self, _context):
        FIRE_PT_domain_presets.draw_panel_header(self.layout)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = self.settings_enabled(context)
        d = context.object.fire.domain
        layout.prop(d, "resolution")
        col = layout.column()
        col.prop(d, "use_scene_frame_range")
        sub = col.column(align=True)
        sub.active = not d.use_scene_frame_range
        sub.prop(d, "frame_start", text="Frame Start")
        sub.prop(d, "frame_end", text="End")
        layout.prop(d, "steps_per_frame")
        layout.prop(d, "seed")
        layout.prop(d, "max_glimmers")
        layout.prop(d, "show_domain_box")


class FIRE_PT_domain_size(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Fire Size"
    bl_parent_id = "FIRE_PT_domain"
    role = "DOMAIN"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = self.settings_enabled(context)
        d = context.object.fire.domain
        if not uses_rates(d):
            layout.label(text="Made before fire sizes: the settings are taken as they are", icon="INFO")
            return
        size = d.size
        layout.prop(size, "mode")
        sub = layout.column()
        sub.active = size.mode == "FLAME_HEIGHT"
        sub.prop(size, "flame_height")
        col = layout.column(align=True)
        col.prop(size, "reference_diameter")
        col.prop(size, "reference_flame_height", text="Flame Height")
        p = d.puffing
        col = layout.column(align=True)
        col.prop(p, "strength")
        col.prop(p, "frequency")
        col.prop(p, "jitter")


class FIRE_PT_domain_puffing(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Puffing Rings"
    bl_parent_id = "FIRE_PT_domain_size"
    bl_options = {"DEFAULT_CLOSED"}
    role = "DOMAIN"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and uses_rates(context.object.fire.domain)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = self.settings_enabled(context)
        p = context.object.fire.domain.puffing
        for name in ("ring_radius", "core_radius", "falloff", "reach", "birth_height", "lifetime"):
            layout.prop(p, name)


class FIRE_PT_domain_glimmers(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Glimmers"
    bl_parent_id = "FIRE_PT_domain"
    bl_options = {"DEFAULT_CLOSED"}
    role = "DOMAIN"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = self.settings_enabled(context)
        g = context.object.fire.domain.glimmers
        draw_range(layout, g, "length_min", "length_max")
        draw_range(layout, g, "interval_min", "interval_max")
        layout.prop(g, "attached_fraction")
        draw_range(layout, g, "speed_min", "speed_max")
        draw_range(layout, g, "mass_min", "mass_max")
        layout.prop(g, "base_speed")
        layout.prop(g, "chain_step")
        layout.prop(g, "flare_drag_time")


class FIRE_PT_domain_field(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Flow"
    bl_parent_id = "FIRE_PT_domain"
    role = "DOMAIN"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = self.settings_enabled(context)
        f = context.object.fire.domain.field
        layout.prop(f, "buoyancy")
        layout.prop(f, "buoyancy_max_speed")
        layout.prop(f, "wind")
        col = layout.column(align=True)
        col.prop(f, "noise_amplitude")
        col.prop(f, "noise_scale", text="Size")
        col.prop(f, "noise_rate", text="Rate")
        col.prop(f, "noise_octaves", text="Detail")


class FIRE_PT_domain_vortices(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Vortex Particles"
    bl_parent_id = "FIRE_PT_domain"
    bl_options = {"DEFAULT_CLOSED"}
    role = "DOMAIN"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = self.settings_enabled(context)
        d = context.object.fire.domain
        v = d.vortices
        if uses_rates(d):
            layout.prop(v, "rate")
        else:  # a file made before rates keeps its count per step
            draw_range(layout, v, "per_step_min", "per_step_max")
        layout.prop(v, "strength")
        draw_range(layout, v, "power_min", "power_max")
        draw_range(layout, v, "radius_min", "radius_max")
        draw_range(layout, v, "lifetime_min", "lifetime_max")
        layout.prop(v, "core_fraction")
        layout.prop(v, "falloff_fraction")
        layout.prop(v, "wander_rate")
        layout.prop(v, "power_variation")
        layout.prop(v, "max_count")


class FIRE_PT_domain_density(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Density"
    bl_parent_id = "FIRE_PT_domain"
    bl_options = {"DEFAULT_CLOSED"}
    role = "DOMAIN"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = self.settings_enabled(context)
        d = context.object.fire.domain.density
        layout.prop(d, "thickness")
        layout.prop(d, "narrow_width")
        layout.prop(d, "sigma")
        layout.prop(d, "sigma_growth")
        layout.prop(d, "amplitude")
        layout.prop(d, "amplitude_fade")
        draw_range(layout, d, "temperature_old", "temperature_young")
        layout.prop(d, "age_along_chain")
        layout.prop(d, "voxel_filter")


class FIRE_PT_bake(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Bake"
    bl_parent_id = "FIRE_PT_fire"
    role = "DOMAIN"

    def draw(self, context):
        draw_bake_controls(self.layout, context.object)


def draw_bake_controls(layout, domain):
    """Cache folder, bake/free buttons and progress (also drawn in the viewport sidebar)."""
    layout.use_property_split = True
    d = domain.fire.domain
    baking = bake_session.is_baking(domain)
    col = layout.column()
    col.enabled = not baking
    col.prop(d, "cache_directory", text="Cache Folder")
    session = bake_session.active_session()
    if baking and session is not None:
        layout.progress(factor=session.progress, text=session.status_text().split(" — ")[0])
        layout.label(text="Press Esc to cancel", icon="INFO")
        return
    row = layout.row(align=True)
    row.operator("fire.bake", text="Bake", icon="RENDER_ANIMATION").domain = domain.name
    row.operator("fire.free_bake", text="Free", icon="TRASH").domain = domain.name
    row.operator("fire.load_bake", text="", icon="FILEBROWSER").domain = domain.name
    if d.has_bake:
        layout.label(text=f"Baked frames {d.baked_frame_start}–{d.baked_frame_end}", icon="CHECKMARK")


class FIRE_PT_look(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Look"
    bl_parent_id = "FIRE_PT_fire"
    role = "DOMAIN"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        domain = context.object
        mat = material.domain_material(domain)
        nodes = material.look_nodes(mat)
        if not nodes:
            layout.label(text="The domain has no fire material", icon="INFO")
            layout.operator("fire.add_material", icon="MATERIAL")
            return
        if material.COLOUR_NODE in nodes:
            layout.template_color_ramp(nodes[material.COLOUR_NODE], "color_ramp", expand=True)
        col = layout.column(align=True)
        if material.THRESHOLD_NODE in nodes:
            threshold = nodes[material.THRESHOLD_NODE]
            col.prop(threshold.inputs["From Min"], "default_value", text="Threshold")
            col.prop(threshold.inputs["From Max"], "default_value", text="Full Colour at")
        if material.BRIGHTNESS_NODE in nodes:
            layout.prop(nodes[material.BRIGHTNESS_NODE].inputs[1], "default_value", text="Brightness")
        if material.DENSITY_NODE in nodes:
            layout.prop(nodes[material.DENSITY_NODE].inputs[1], "default_value", text="Opacity")
        if material.VOLUME_NODE in nodes:
            volume = nodes[material.VOLUME_NODE]
            layout.prop(volume.inputs["Color"], "default_value", text="Scatter Colour")
            layout.prop(volume.inputs["Blackbody Intensity"], "default_value", text="Blackbody")


def draw_light_settings(layout, lights):
    layout.prop(lights, "cells")
    layout.prop(lights, "power")
    layout.prop(lights, "jitter")
    layout.prop(lights, "light_emitters")


class FIRE_PT_lights(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Lights"
    bl_parent_id = "FIRE_PT_fire"
    role = "DOMAIN"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = self.settings_enabled(context)
        domain = context.object
        lights = domain.fire.domain.lights
        draw_light_settings(layout, lights)
        collection = light_sync.light_collection(domain)
        if collection is None:
            layout.label(text="The lights are made when the fire is baked", icon="INFO")
        else:
            layout.label(text=f"{len(collection.objects)} lights in \"{collection.name}\"", icon="LIGHT_POINT")


# --------------------------------------------------------------------------------------------- emitter
class FIRE_PT_emitter(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Emitter"
    bl_parent_id = "FIRE_PT_fire"
    role = "EMITTER"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = self.settings_enabled(context)
        e = context.object.fire.emitter
        layout.prop(e, "domain")
        layout.prop(e, "emission")
        if e.domain is not None and not uses_rates(e.domain.fire.domain):  # made before rates
            draw_range(layout, e, "glimmers_min", "glimmers_max")
        else:
            layout.prop(e, "volume_glimmer_rate" if e.emission == "VOLUME" else "glimmer_rate")
        col = layout.column(align=True)
        col.prop(e, "ignition_time")
        col.prop(e, "burn_duration")


class FIRE_PT_emitter_maps(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Fuel and Propagation"
    bl_parent_id = "FIRE_PT_emitter"
    role = "EMITTER"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = self.settings_enabled(context)
        ob = context.object
        e = ob.fire.emitter
        if e.emission == "SURFACE":
            layout.template_ID(e, "fuel_image", open="image.open", text="Fuel Map")
            layout.template_ID(e, "propagation_image", open="image.open", text="Propagation Map")
            if ob.type == "MESH":
                layout.prop_search(e, "uv_map", ob.data, "uv_layers", text="UV Map")
            col = layout.column()
            col.active = e.propagation_image is not None
            col.prop(e, "propagation_time")
        else:
            layout.template_ID(e, "fuel_texture", new="texture.new", text="Fuel Texture")
            layout.prop(e, "propagation_mode")
            if e.propagation_mode == "GRADIENT":
                layout.prop(e, "propagation_axis")
            elif e.propagation_mode == "TEXTURE":
                layout.template_ID(e, "propagation_texture", new="texture.new", text="Texture")
            col = layout.column()
            col.active = e.propagation_mode != "NONE"
            col.prop(e, "propagation_time")


# ------------------------------------------------------------------------------------------ flow primitive
class FIRE_PT_flow(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Flow Primitive"
    bl_parent_id = "FIRE_PT_fire"
    role = "FLOW"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = self.settings_enabled(context)
        f = context.object.fire.flow
        layout.prop(f, "domain")
        layout.prop(f, "kind")
        layout.prop(f, "power")
        layout.prop(f, "radius")
        if f.kind == "VORTEX":
            layout.prop(f, "core_radius")
            layout.prop(f, "falloff")


classes = (
    FIRE_PT_fire,
    FIRE_PT_domain,
    FIRE_PT_domain_size,
    FIRE_PT_domain_puffing,
    FIRE_PT_domain_glimmers,
    FIRE_PT_domain_field,
    FIRE_PT_domain_vortices,
    FIRE_PT_domain_density,
    FIRE_PT_bake,
    FIRE_PT_look,
    FIRE_PT_lights,
    FIRE_PT_emitter,
    FIRE_PT_emitter_maps,
    FIRE_PT_flow,
)

