"""Physics properties tab: the fire's panels, laid out like Mantaflow's fluid panels."""

import bpy

from ..bake import disk_usage
from ..bake import state as bake_state
from ..bake.shown import can_resume, missing_grids
from ..content import light_rig, material
from ..core.settings import substeps_for
from ..scene import paths
from ..scene.bake_digest import bake_digest
from ..scene.camera_view import camera_warnings
from ..scene.domains import linked_domain
from ..scene.emission_shown import emitter_now
from ..scene.engine_settings import WEIGHT_NAMES
from ..scene.force_fields import field_objects, ignored_fields, why_ignored
from ..scene.obstacles import has_collision, obstacle_objects
from ..scene.reader import step_seconds
from ..scene.spread import ignition_objects
from ..scene.surfaces import SURFACE_TYPES
from ..scene.units import metres_per_unit
from ..scene.words import iface
from .emitter_sources import draw_flame_colour, draw_vertex_maps
from .presets import FIRE_PT_domain_presets

ROLE_OBJECT_TYPES = {
    "DOMAIN": {"VOLUME"},
    "EMITTER": SURFACE_TYPES | {"POINTCLOUD"},
    "FLOW": {"EMPTY"},
    "IGNITION": {"EMPTY"},
}
"""The object types each fire role takes (Physics › Fire offers an object only its own; a new role goes here)."""
UNBURNABLE_TYPES = {"CURVES"}
"""Types that cannot burn yet (hair curves): their Fire panel says how to make them burn (convert to a mesh)."""
FIRE_OBJECT_TYPES = set().union(*ROLE_OBJECT_TYPES.values()) | UNBURNABLE_TYPES
"""The object types the Fire panel shows for (not cameras, lights, armatures…, as Blender's physics panels)."""
ROLE_ICONS = {"DOMAIN": "VOLUME_DATA", "EMITTER": "MESH_DATA", "FLOW": "FORCE_FORCE", "IGNITION": "LIGHT_SUN"}


class FirePhysicsPanel:
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "physics"

    role = None  # a subclass shows only for objects with this fire role

    @classmethod
    def poll(cls, context):
        ob = context.object
        if ob is None or ob.type not in FIRE_OBJECT_TYPES:
            return False
        return cls.role is None or ob.fire.role == cls.role

    @staticmethod
    def settings_enabled(context) -> bool:
        """False while the object's domain bakes: its settings are greyed out."""
        domain = linked_domain(context.object)
        return not (domain is not None and bake_state.is_baking(domain.name))

    def settings_layout(self, context):
        """The panel's layout for settings: labels beside their values, greyed out while the domain bakes."""
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = self.settings_enabled(context)
        return layout


class DomainSubPanel(FirePhysicsPanel):
    """A closed-by-default sub-panel of a domain's settings (each names its bl_parent_id)."""

    bl_options = {"DEFAULT_CLOSED"}
    role = "DOMAIN"


def draw_substeps_note(layout, domain, scene):
    """Say when the growth intervals are shorter than a step: each step is then simulated in sub-steps."""
    d = domain.fire.domain
    substeps = substeps_for(step_seconds(scene, d.steps_per_frame), d.glimmers.interval_min)
    if substeps > 1:
        layout.label(
            text=iface("Growth is faster than a step: {substeps} sub-steps per step (slower bake)", substeps=substeps),
            icon="INFO",
            translate=False,
        )


def draw_needs(layout, active: bool, text: str):
    """Grey out what follows when the switch it needs is off (``active``), and say which switch that is."""
    layout.active = active
    if not active:
        layout.label(text=text, icon="INFO")


def draw_range(layout, group, low, high, text=None):
    col = layout.column(align=True)
    col.prop(group, low, text=text)
    col.prop(group, high, text="Max")


class FIRE_PT_fire(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Fire"

    def draw(self, context):
        layout = self.layout
        ob = context.object
        layout.enabled = self.settings_enabled(context)
        draw_role_buttons(layout, ob)
        if has_collision(ob):
            layout.label(text="An obstacle to the fire (its Collision physics)", icon="MOD_PHYSICS")
        if ob.field is not None and ob.field.type != "NONE":
            reason = why_ignored(ob)
            if reason is None:
                layout.label(text="This force field acts on the fire", icon="FORCE_WIND")
            else:
                layout.label(text=iface("Ignored by the fire: {reason}", reason=reason), translate=False, icon="INFO")


def role_types(ob, role):
    """The object types ``role`` takes on ``ob``: a point cloud burns only as points (Emit From: Points)."""
    kinds = ROLE_OBJECT_TYPES.get(role, {ob.type})
    if role == "EMITTER" and ob.fire.emitter.emission != "POINTS":
        kinds = kinds - {"POINTCLOUD"}
    return kinds


def draw_role_buttons(layout, ob):
    """As Blender's physics buttons: the role this object's type can take, a button that turns it on, and once
    on, its name with an X that turns it off (the Fire Type set back to None)."""
    role = ob.fire.role
    if role != "NONE":
        row = layout.row(align=True)
        row.label(text=ob.fire.bl_rna.properties["role"].enum_items[role].name, icon=ROLE_ICONS.get(role, "NONE"))
        row.prop_enum(ob.fire, "role", "NONE", text="", icon="X")
        if ob.type not in role_types(ob, role):
            box = layout.box()
            box.alert = True
            box.label(
                text={
                    "DOMAIN": "A fire domain must be a Volume object (use Quick Fire)",
                    "EMITTER": "Only meshes, curves, text, surfaces, metaballs (and points) burn",
                    "FLOW": "A flow primitive must be an Empty",
                    "IGNITION": "An ignition must be an Empty",
                }.get(role, "This object cannot take this role"),
                icon="ERROR",
            )
        return
    roles = [r for r, kinds in ROLE_OBJECT_TYPES.items() if ob.type in kinds]
    if not roles:
        layout.label(
            text=iface(
                "A {kind} object cannot burn: convert it to a mesh (Object › Convert › Mesh)",
                kind=ob.type.replace("_", " ").title(),
            ),
            translate=False,
            icon="INFO",
        )
        return
    for r in roles:
        layout.prop_enum(ob.fire, "role", r, icon=ROLE_ICONS.get(r, "NONE"))
    layout.label(text="A Volume is a fire's domain, a mesh burns, an Empty pushes the flames", icon="INFO")


# --------------------------------------------------------------------------------------------- domain
class FIRE_PT_domain(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Domain"
    bl_parent_id = "FIRE_PT_fire"
    role = "DOMAIN"

    def draw_header_preset(self, _context):
        FIRE_PT_domain_presets.draw_panel_header(self.layout)

    def draw(self, context):
        layout = self.settings_layout(context)
        d = context.object.fire.domain
        draw_camera_warnings(layout, context.scene, context.object)
        draw_artist_controls(layout, d)
        layout.separator()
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


def draw_camera_warnings(layout, scene, domain):
    """Say when the scene's camera cannot see the fire (too small, cut by its Clip Start: scene.camera_view)."""
    warnings = camera_warnings(scene, domain, words=iface)
    if warnings:
        box = layout.box()
        box.alert = True
        for text in warnings:
            box.label(text=text, translate=False, icon="CAMERA_DATA")


def draw_artist_controls(layout, d):
    """The artist's controls (factors on the paper's parameters under Advanced: core/artist_controls.py)."""
    a = d.artist
    col = layout.column(align=True)
    col.prop(a, "flame_height")
    col.prop(a, "wildness")
    col.prop(a, "flame_density")
    col = layout.column(align=True)
    col.prop(d.smoke, "amount", text="Smoke")
    col.prop(a, "temperature")
    col.prop(a, "flicker_speed")


class FIRE_PT_domain_advanced(DomainSubPanel, bpy.types.Panel):
    """The paper's parameters, which the artist's controls of the Domain panel multiply."""

    bl_label = "Advanced"
    bl_parent_id = "FIRE_PT_fire"

    def draw(self, _context):
        self.layout.label(text="The model's own parameters: the Domain panel's controls multiply them", icon="INFO")


class FIRE_PT_domain_size(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Fire Size"
    bl_parent_id = "FIRE_PT_domain_advanced"
    role = "DOMAIN"

    def draw(self, context):
        layout = self.settings_layout(context)
        d = context.object.fire.domain
        size = d.size
        layout.prop(size, "mode")
        sub = layout.column()
        sub.active = size.mode == "FLAME_HEIGHT"
        sub.prop(size, "flame_height", text="Asked Height")
        col = layout.column(align=True)
        col.prop(size, "reference_diameter")
        col.prop(size, "reference_flame_height", text="Reference Height")
        layout.prop(size, "heat_release")
        p = d.puffing
        col = layout.column(align=True)
        col.prop(p, "strength")
        col.prop(p, "frequency")
        col.prop(p, "jitter")
        col.prop(p, "draught")


class FIRE_PT_domain_puffing(DomainSubPanel, bpy.types.Panel):
    bl_label = "Puffing Rings"
    bl_parent_id = "FIRE_PT_domain_advanced"

    def draw(self, context):
        layout = self.settings_layout(context)
        p = context.object.fire.domain.puffing
        for name in ("ring_radius", "core_radius", "falloff", "reach", "birth_height", "lifetime"):
            layout.prop(p, name)


class FIRE_PT_domain_glimmers(DomainSubPanel, bpy.types.Panel):
    bl_label = "Glimmers"
    bl_parent_id = "FIRE_PT_domain_advanced"

    def draw(self, context):
        layout = self.settings_layout(context)
        g = context.object.fire.domain.glimmers
        draw_range(layout, g, "length_min", "length_max")
        draw_range(layout, g, "interval_min", "interval_max")
        layout.prop(g, "attached_fraction")
        draw_range(layout, g, "speed_min", "speed_max")
        draw_range(layout, g, "mass_min", "mass_max")
        layout.prop(g, "base_speed")
        layout.prop(g, "chain_step")
        layout.prop(g, "flare_drag_time")
        draw_substeps_note(layout, context.object, context.scene)


class FIRE_PT_domain_field(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Flow"
    bl_parent_id = "FIRE_PT_domain_advanced"
    role = "DOMAIN"

    def draw(self, context):
        layout = self.settings_layout(context)
        f = context.object.fire.domain.field
        layout.prop(f, "buoyancy")
        layout.prop(f, "buoyancy_max_speed")
        layout.prop(f, "wind")
        col = layout.column(align=True)
        col.prop(f, "noise_amplitude")
        col.prop(f, "noise_scale", text="Size")
        col.prop(f, "noise_rate", text="Rate")
        col.prop(f, "noise_octaves", text="Detail")


class FIRE_PT_domain_vortices(DomainSubPanel, bpy.types.Panel):
    bl_label = "Vortex Particles"
    bl_parent_id = "FIRE_PT_domain_advanced"

    def draw(self, context):
        layout = self.settings_layout(context)
        d = context.object.fire.domain
        v = d.vortices
        layout.prop(v, "rate")
        layout.prop(v, "strength")
        draw_range(layout, v, "power_min", "power_max")
        draw_range(layout, v, "radius_min", "radius_max")
        draw_range(layout, v, "lifetime_min", "lifetime_max")
        layout.prop(v, "core_fraction")
        layout.prop(v, "falloff_fraction")
        layout.prop(v, "wander_rate")
        layout.prop(v, "power_variation")
        layout.prop(v, "max_count")
        layout.prop(d, "vortex_born_from", text="Born From")
        if d.vortex_born_from == "OBJECT":
            layout.prop(d, "vortex_source_object", text="Object")
        elif d.vortex_born_from == "COLLECTION":
            layout.prop(d, "vortex_source_collection", text="Collection")


MAX_LISTED = 8
"""Objects a panel names before it says how many more there are."""


def draw_object_names(layout, objects, icon):
    col = layout.column(align=True)
    for obj in objects[:MAX_LISTED]:
        col.label(text=obj.name, icon=icon, translate=False)
    if len(objects) > MAX_LISTED:
        col.label(text=iface("… and {count} more", count=len(objects) - MAX_LISTED), translate=False)


class FIRE_PT_domain_obstacles(DomainSubPanel, bpy.types.Panel):
    bl_label = "Obstacles"
    bl_parent_id = "FIRE_PT_domain"

    def draw(self, context):
        layout = self.settings_layout(context)
        domain = context.object
        layout.prop(domain.fire.domain, "obstacle_collection", text="Collection")
        found = obstacle_objects(context.scene, domain)
        if not found:
            layout.label(text="No obstacles: give meshes Collision physics (Physics tab › Collision)", icon="INFO")
            return
        layout.label(
            text=iface("Obstacles (meshes with Collision physics): {count}", count=len(found)), translate=False
        )
        draw_object_names(layout, found, "MESH_DATA")


class FIRE_PT_domain_field_weights(DomainSubPanel, bpy.types.Panel):
    bl_label = "Field Weights"
    bl_parent_id = "FIRE_PT_domain"

    def draw(self, context):
        layout = self.settings_layout(context)
        domain = context.object
        d = domain.fire.domain
        layout.prop(d, "effector_collection")
        col = layout.column(align=True)
        for name in WEIGHT_NAMES:
            col.prop(d.field_weights, name)
        acting = field_objects(context.scene, domain)
        if acting:
            layout.label(text=iface("Force fields acting on the fire: {count}", count=len(acting)), translate=False)
            draw_object_names(layout, acting, "FORCE_FORCE")
        ignored = ignored_fields(context.scene, domain)
        if ignored:
            box = layout.box()
            for obj, reason in ignored[:MAX_LISTED]:
                box.label(
                    text=iface('"{name}" is ignored: {reason}', name=obj.name, reason=reason),
                    translate=False,
                    icon="INFO",
                )


class FIRE_PT_domain_density(DomainSubPanel, bpy.types.Panel):
    bl_label = "Density"
    bl_parent_id = "FIRE_PT_domain_advanced"

    def draw(self, context):
        layout = self.settings_layout(context)
        d = context.object.fire.domain.density
        layout.prop(d, "thickness")
        layout.prop(d, "narrow_width")
        layout.prop(d, "sigma")
        layout.prop(d, "sigma_growth")
        layout.prop(d, "amplitude")
        layout.prop(d, "amplitude_fade")
        col = layout.column()
        reads = material.reads_temperature(material.domain_material(context.object))
        draw_needs(col, reads, "Temperature Old / Young need Blackbody or a Blue Base (Look)")
        draw_range(col, d, "temperature_old", "temperature_young")
        layout.prop(d, "age_along_chain")
        layout.prop(d, "voxel_filter")
        layout.prop(d, "detail")


class FIRE_PT_domain_smoke(DomainSubPanel, bpy.types.Panel):
    bl_label = "Smoke"
    bl_parent_id = "FIRE_PT_domain_advanced"

    def draw(self, context):
        layout = self.settings_layout(context)
        sm = context.object.fire.domain.smoke
        col = layout.column()
        draw_needs(col, sm.amount > 0, "These shape the smoke: raise Smoke (Domain panel) first")
        draw_range(col, sm, "lifetime_min", "lifetime_max")
        col.prop(sm, "rise")
        col.prop(sm, "cooling_time")
        col.prop(sm, "size")
        col.prop(sm, "spread")
        col.prop(sm, "release_share")
        col.prop(sm, "resolution_divisor")


class FIRE_PT_domain_embers(DomainSubPanel, bpy.types.Panel):
    bl_label = "Embers"
    bl_parent_id = "FIRE_PT_domain"

    def draw(self, context):
        layout = self.settings_layout(context)
        domain = context.object.fire.domain
        em = domain.embers
        layout.prop(em, "rate", text="Embers per Second")
        col = layout.column()
        draw_needs(col, em.rate > 0, "These shape the embers: raise Embers per Second first")
        draw_range(col, em, "lifetime_min", "lifetime_max")
        col.prop(em, "kick")
        col.prop(em, "drag_time")
        col.prop(em, "fall_speed")
        col.prop(em, "cooling_time")
        draw_range(col, em, "temperature_min", "temperature_max")
        draw_range(col, em, "size_min", "size_max")
        col.prop(em, "max_count")
        if domain.embers_object is not None:
            layout.prop(domain, "embers_object", text="Shown by")


class FIRE_PT_bake(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Bake"
    bl_parent_id = "FIRE_PT_fire"
    role = "DOMAIN"

    def draw(self, context):
        draw_bake_controls(self.layout, context.object, context.scene)


def draw_baked_size(layout, d, scene):
    """The unit scale the shown bake was made at, when it is not the scene's, and the size it is shown at when it
    is not its files' (bake/baked_size.py)."""
    baked, now = d.baked_metres_per_unit, metres_per_unit(scene)
    other_units = baked > 0 and abs(baked - now) > 1e-9 * baked
    if not other_units and d.baked_shown_scale == 1.0:
        return
    box = layout.box()
    if other_units:
        box.label(
            text=iface("Baked at a unit scale of {baked} (this scene's: {now})", baked=f"{baked:g}", now=f"{now:g}"),
            translate=False,
            icon="INFO",
        )
    if d.baked_shown_scale != 1.0:
        box.label(
            text=iface(
                "Shown {scale}× its files' size: the size in metres it burned at", scale=f"{d.baked_shown_scale:.4g}"
            ),
            translate=False,
            icon="INFO",
        )


def draw_bake_controls(layout, domain, scene):
    """Cache folder, bake/resume/free buttons, progress, and what is baked: its frames, whether the scene has
    changed since (outdated), where it is and its size on disk (also drawn in the viewport sidebar)."""
    layout.use_property_split = True
    d = domain.fire.domain
    baking = bake_state.is_baking(domain.name)
    col = layout.column()
    col.enabled = not baking
    col.prop(d, "cache_directory", text="Cache Folder")
    bake = bake_state.current()
    if baking and bake is not None:
        layout.progress(factor=bake.progress, text=bake.progress_text())
        layout.label(text="Press Esc to cancel", icon="INFO")
        return
    missing = missing_grids(scene, domain)
    outdated = bool(missing) or (d.has_bake and bool(d.baked_digest) and d.baked_digest != bake_digest(scene, domain))
    row = layout.row(align=True)
    row.operator("fire.bake", text="Bake", icon="RENDER_ANIMATION").domain = domain.name
    if d.has_bake and not outdated and can_resume(scene, domain):
        row.operator("fire.resume_bake", text="Resume", icon="PLAY").domain = domain.name
    row.operator("fire.free_bake", text="Free", icon="TRASH").domain = domain.name
    row.operator("fire.load_bake", text="", icon="FILEBROWSER").domain = domain.name
    if not d.has_bake:
        if not bpy.data.filepath and paths.cache_directory_setting(domain).startswith("//"):
            layout.label(
                text="The file is not saved: a bake goes into a temporary folder until you save it", icon="INFO"
            )
        return
    folder = paths.absolute_path(d.bake_directory)
    size = disk_usage.folder_bytes(folder)
    frames = d.baked_frame_end - d.baked_frame_start + 1
    layout.label(
        text=iface(
            "Baked frames {first}–{last}: {size} on disk ({per_frame} a frame)",
            first=d.baked_frame_start,
            last=d.baked_frame_end,
            size=disk_usage.megabytes(size),
            per_frame=disk_usage.megabytes(size // max(frames, 1)),
        ),
        translate=False,
        icon="CHECKMARK",
    )
    draw_baked_size(layout, d, scene)
    if outdated:
        box = layout.box()
        box.alert = True
        if missing:
            box.label(
                text=iface(
                    "Outdated: the scene reads grids this bake lacks ({grids}). Bake again", grids=", ".join(missing)
                ),
                translate=False,
                icon="ERROR",
            )
        else:
            box.label(
                text="Outdated: settings or objects changed since this bake. Bake again to see them", icon="ERROR"
            )
    if paths.is_temporary(folder):
        box = layout.box()
        box.label(
            text=iface("In a temporary folder until the file is saved: {folder}", folder=folder),
            translate=False,
            icon="FILE_FOLDER",
        )


class FIRE_PT_bake_cache(DomainSubPanel, bpy.types.Panel):
    bl_label = "Cache"
    bl_parent_id = "FIRE_PT_bake"

    def draw(self, context):
        layout = self.settings_layout(context)
        d = context.object.fire.domain
        layout.prop(d, "cache_precision", expand=True)
        col = layout.column(heading="Grids", align=True)
        col.label(text="Flame (always)")
        col.prop(d, "cache_grids", expand=True)
        if context.scene.render.use_motion_blur and "VELOCITY" not in d.cache_grids:
            col.label(text="Velocity too: the scene renders Motion Blur", icon="INFO")
        if "TEMPERATURE" not in d.cache_grids and material.reads_temperature(material.domain_material(context.object)):
            col.label(text="Temperature too: the domain's material reads it", icon="INFO")
        layout.prop(d, "cache_clip")
        layout.prop(d, "state_files")
        sub = layout.column()
        sub.active = d.state_files == "EVERY_N"
        sub.prop(d, "state_interval", text="Frames")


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
            draw_flame_colour(layout, domain, mat)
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
        if material.BLUE_BASE_NODE in nodes and material.BLUE_HEIGHT_NODE in nodes:
            col = layout.column(align=True)
            base = nodes[material.BLUE_BASE_NODE]
            col.prop(base, "object", text="Blue Base")
            sub = col.column(align=True)
            draw_needs(sub, base.object is not None, "Blue needs a Blue Base object (e.g. a candle's wick)")
            sub.prop(nodes[material.BLUE_HEIGHT_NODE].inputs["To Max"], "default_value", text="Blue")
        if material.VOLUME_NODE in nodes:
            volume = nodes[material.VOLUME_NODE]
            layout.prop(volume.inputs["Color"], "default_value", text="Scatter Colour")
            layout.prop(volume.inputs["Blackbody Intensity"], "default_value", text="Blackbody")
        if material.SMOKE_VOLUME_NODE in nodes and material.SMOKE_DENSITY_NODE in nodes:
            col = layout.column(align=True)
            col.prop(nodes[material.SMOKE_VOLUME_NODE].inputs["Color"], "default_value", text="Smoke Colour")
            col.prop(nodes[material.SMOKE_DENSITY_NODE].inputs[1], "default_value", text="Smoke Density")
        elif domain.fire.domain.smoke.amount > 0:
            layout.label(text="This material shows no smoke: make a New Fire Material", icon="INFO")


def draw_light_settings(layout, settings):
    layout.prop(settings, "cells")
    layout.prop(settings, "strength")
    layout.prop(settings, "jitter")
    layout.prop(settings, "light_emitters")


class FIRE_PT_lights(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Lights"
    bl_parent_id = "FIRE_PT_fire"
    role = "DOMAIN"

    def draw(self, context):
        layout = self.settings_layout(context)
        domain = context.object
        draw_light_settings(layout, domain.fire.domain.lights)
        collection = light_rig.light_collection(domain)
        if collection is None:
            layout.label(text="The lights are made when the fire is baked", icon="INFO")
        else:
            layout.label(
                text=iface(
                    '{count} lights in "{collection}"', count=len(collection.objects), collection=collection.name
                ),
                translate=False,
                icon="LIGHT_POINT",
            )


# --------------------------------------------------------------------------------------------- emitter
class FIRE_PT_emitter(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Emitter"
    bl_parent_id = "FIRE_PT_fire"
    role = "EMITTER"

    def draw(self, context):
        layout = self.settings_layout(context)
        e = context.object.fire.emitter
        layout.prop(e, "domain")
        layout.prop(e, "emission")
        row = layout.row(align=True)
        row.prop(e, "volume_glimmer_rate" if e.emission == "VOLUME" else "glimmer_rate")
        row.operator("fire.rate_for_size", text="", icon="FILE_REFRESH")
        draw_emission_now(layout, context.scene, context.object)
        layout.prop(e, "fuel_strength")
        col = layout.column(align=True)
        col.prop(e, "ignition_time")
        col.prop(e, "burn_duration")


def draw_emission_now(layout, scene, emitter):
    """What the emitter's rate, this fire's own, makes with the domain's Flame Density and its Fuel Strength
    (scene.emission_shown)."""
    now = emitter_now(scene, emitter)
    if now is None:
        return
    total, rate = now
    e = emitter.fire.emitter
    volume = e.emission == "VOLUME"
    col = layout.column(align=True)
    if abs(rate - (e.volume_glimmer_rate if volume else e.glimmer_rate)) > 1e-6 * max(rate, 1.0):
        per = "m³" if volume else "m²"
        text = iface("With Flame Density and Fuel Strength: {rate} per {per} and second", rate=f"{rate:.4g}", per=per)
        col.label(text=text, translate=False, icon="INFO")
    if total is not None:
        col.label(
            text=iface("About {total} glimmers a second while it all burns", total=f"{total:.4g}"),
            translate=False,
            icon="INFO",
        )


class FIRE_PT_emitter_maps(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Fuel and Propagation"
    bl_parent_id = "FIRE_PT_emitter"
    role = "EMITTER"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and context.object.fire.emitter.emission in {"SURFACE", "VOLUME"}

    def draw(self, context):
        layout = self.settings_layout(context)
        ob = context.object
        e = ob.fire.emitter
        if e.emission == "SURFACE":
            layout.template_ID(e, "fuel_image", open="image.open", text="Fuel Map")
            layout.template_ID(e, "propagation_image", open="image.open", text="Propagation Map")
            if ob.type == "MESH":
                layout.prop_search(e, "uv_map", ob.data, "uv_layers", text="UV Map")
            draw_vertex_maps(layout, ob, e)
            if any(image is not None and image.source == "SEQUENCE" for image in (e.fuel_image, e.propagation_image)):
                col = layout.column(align=True)
                col.prop(e, "map_frame_start")
                col.prop(e, "map_cyclic")
            col = layout.column()
            col.active = e.propagation_image is not None or e.vertex_maps.propagation_from != "NONE"
            col.prop(e, "propagation_time")
        else:
            draw_map_texture(layout, e, "fuel_texture", "FUEL", "Fuel Texture")
            layout.prop(e, "propagation_mode")
            if e.propagation_mode == "GRADIENT":
                layout.prop(e, "propagation_axis")
            elif e.propagation_mode == "TEXTURE":
                draw_map_texture(layout, e, "propagation_texture", "PROPAGATION", "Texture")
            col = layout.column()
            col.active = e.propagation_mode != "NONE"
            col.prop(e, "propagation_time")
            layout.prop(e, "show_map")


class FIRE_PT_emitter_spread(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Spread"
    bl_parent_id = "FIRE_PT_emitter"
    bl_options = {"DEFAULT_CLOSED"}
    role = "EMITTER"

    def draw_header(self, context):
        self.layout.enabled = self.settings_enabled(context)
        self.layout.prop(context.object.fire.emitter.spread, "use_spread", text="")

    def draw(self, context):
        layout = self.settings_layout(context)
        e = context.object.fire.emitter
        s = e.spread
        layout.active = s.use_spread
        if e.emission == "VOLUME":
            layout.label(text="Fire spreads over surfaces: set Emit From to Surface", icon="ERROR")
        layout.prop(s, "speed")
        layout.prop(s, "upward_factor")
        layout.prop(s, "burn_time")
        layout.prop(s, "jump_distance")
        layout.prop(s, "max_speedup")
        row = layout.row()
        row.active = s.max_speedup > 1
        row.prop(s, "growth_length")
        layout.prop_search(s, "ignite_group", context.object, "vertex_groups")
        if s.use_spread and not s.ignite_group and not ignition_objects(context.scene, e.domain):
            layout.label(text="Add › Fire › Fire Ignition lights it, or another emitter's flames", icon="INFO")


_TEXTURE_BASE = {prop.identifier for prop in bpy.types.Texture.bl_rna.properties}


def draw_map_texture(layout, emitter, name, target, text):
    """A volume emitter's 3D map texture, edited right here: its type and that type's settings; its button
    shows it in the Texture properties too (pinned: that tab lists only the textures of Blender's own users)."""
    texture = getattr(emitter, name)
    if texture is None:
        row = layout.row(align=True)
        row.prop(emitter, name, text=text)
        row.operator("fire.new_map_texture", text="New", icon="ADD").target = target
        return
    row = layout.row(align=True)
    row.template_ID(emitter, name, text=text)
    row.operator("fire.edit_map_texture", text="", icon="TEXTURE").target = target
    box = layout.box()
    box.use_property_split = True
    box.prop(texture, "type")
    if texture.type in {"IMAGE", "NONE"}:
        box.label(text="Choose a procedural type: Blender evaluates it in 3D inside the emitter", icon="ERROR")
        return
    for prop in texture.bl_rna.properties:
        if prop.identifier not in _TEXTURE_BASE and not prop.is_readonly and prop.type != "POINTER":
            box.prop(texture, prop.identifier)
    col = box.column(align=True)
    col.prop(texture, "intensity")
    col.prop(texture, "contrast")


# ------------------------------------------------------------------------------------------ flow primitive
class FIRE_PT_flow(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Flow Primitive"
    bl_parent_id = "FIRE_PT_fire"
    role = "FLOW"

    def draw(self, context):
        layout = self.settings_layout(context)
        f = context.object.fire.flow
        layout.prop(f, "domain")
        layout.prop(f, "kind")
        layout.prop(f, "power")
        layout.prop(f, "radius")
        if f.kind == "VORTEX":
            layout.prop(f, "core_radius")
            layout.prop(f, "falloff")


# ------------------------------------------------------------------------------------------ ignition
class FIRE_PT_ignition(FirePhysicsPanel, bpy.types.Panel):
    bl_label = "Ignition"
    bl_parent_id = "FIRE_PT_fire"
    role = "IGNITION"

    def draw(self, context):
        layout = self.settings_layout(context)
        i = context.object.fire.ignition
        layout.prop(i, "domain")
        layout.prop(i, "use_lit")
        layout.prop(i, "lit_time")
        layout.prop(i, "radius")


classes = (
    FIRE_PT_fire,
    FIRE_PT_domain,
    FIRE_PT_domain_obstacles,
    FIRE_PT_domain_field_weights,
    FIRE_PT_domain_embers,
    FIRE_PT_bake,
    FIRE_PT_bake_cache,
    FIRE_PT_look,
    FIRE_PT_lights,
    FIRE_PT_domain_advanced,  # the paper's parameters, closed: the Domain panel's controls multiply them
    FIRE_PT_domain_size,
    FIRE_PT_domain_puffing,
    FIRE_PT_domain_glimmers,
    FIRE_PT_domain_field,
    FIRE_PT_domain_vortices,
    FIRE_PT_domain_density,
    FIRE_PT_domain_smoke,
    FIRE_PT_emitter,
    FIRE_PT_emitter_maps,
    FIRE_PT_emitter_spread,
    FIRE_PT_flow,
    FIRE_PT_ignition,
)
