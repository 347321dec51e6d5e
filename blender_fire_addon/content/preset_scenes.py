"""The preset fires: each builds what its fire needs at the 3D cursor, in a new collection — the burning
meshes (with their fuel and propagation maps, or their motion), flow primitives where the fire needs them,
and a domain around it all with the preset's settings, the fire material and the lights.

A fire is more than its domain settings: a burning ring needs a plane with two images, a moving torch
needs motion. So a preset fire is a small scene, built by ``build_preset_fire``; its domain then loads the
shipped settings preset of the same name (``settings_presets``), which an artist can also load on any
other domain from the Domain panel's preset menu.

Every size here is in metres: the builder turns it into the scene's units, so a candle is 10 cm tall in a
scene modelled in centimetres too.
"""

import math
import os
from collections.abc import Callable
from dataclasses import dataclass

import bmesh
import bpy
from mathutils import Vector

from ..scene import emission_shown
from ..scene.units import SceneUnits
from . import domain as domain_setup
from . import flame_colour, material, settings_presets

MAPS_FOLDER = os.path.join(settings_presets.EXTENSION_ROOT, "maps")
RING_FUEL_MAP = os.path.join(MAPS_FOLDER, "burning_ring_fuel.png")
RING_PROPAGATION_MAP = os.path.join(MAPS_FOLDER, "burning_ring_propagation.png")

CANDLE_SOURCE_RADIUS = 0.002
CANDLE_RATE = 3.0e6
"""The candle's flame source is 2 mm across: 100 cm² would hold a lot of candles."""

CAMPFIRE_RATE = RING_RATE = 150.0
TORCH_RATE = 300.0
TEMPEST_RATE = 400.0
GAS_PORT_RATE = 2.0e5  # per m² of its small ports: a few hundred glimmers a second round the ring
GAS_PORTS, GAS_RING_RADIUS, GAS_JET_SPEED = 12, 0.08, 1.2
"""Glimmers per m² and second of the other fires, for their reference fires (the settings presets)."""

OVERHANG_HEIGHT = 0.42
"""Underside of the rock overhang over a campfire: lower than its flames, which meet it."""
OVERHANG_DEPTH = 0.85
"""How far the overhang juts from the rock face (whose front is 0.55 m behind the fire's centre)."""

TORCH_SWING = 0.8
"""How far the moving torch travels either side of the cursor, metres."""
TORCH_SWING_FRAMES = 36
"""Frames for one crossing; the motion repeats (a Cycles modifier), so any frame range works."""
TORCH_TURN_FRAMES = 4
"""The torch slows and turns over about this many frames either side of each end (its keyframes' handles):
a brisk turn, so it crosses at a steady pace and its flames trail at one length. Eased over the whole
crossing, its flames would lie down and stand up twice a swing, a slow bending that outweighs their puffing."""


class _Builder:
    """Adds the preset's objects to its collection, placed relative to ``origin`` (in scene units); sizes and
    places are given to it in metres."""

    def __init__(self, context, label, origin):
        self.context = context
        self.units = SceneUnits.of(context.scene)
        self.unit = 1.0 / self.units.metres  # scene units per metre
        self.origin = Vector(origin)
        self.collection = bpy.data.collections.new(label)
        context.collection.children.link(self.collection)
        self.emitters = []

    def mesh(self, name, fill, location=(0, 0, 0), rotation=(0, 0, 0), colour=None, emits=None, parent=None):
        """A mesh object made by ``fill(bm)``; ``emits``: its glimmer rate if it burns (per m² and second, for the
        preset's reference fire: ``domain`` sets this fire's)."""
        bm = bmesh.new()
        bm.loops.layers.uv.new("UVMap")
        fill(bm)
        bmesh.ops.scale(bm, vec=(self.unit,) * 3, verts=bm.verts)
        mesh = bpy.data.meshes.new(name)
        bm.to_mesh(mesh)
        bm.free()
        ob = bpy.data.objects.new(name, mesh)
        self.collection.objects.link(ob)
        ob.location = Vector(location) * self.unit + (self.origin if parent is None else Vector())
        ob.rotation_euler = rotation
        if parent is not None:
            ob.parent = parent
        if colour is not None:
            mesh.materials.append(_surface_material(name, colour))
        if emits is not None:
            self.emitters.append((ob, emits))
        return ob

    def empty(self, name, location, display="PLAIN_AXES", size=0.2):
        ob = bpy.data.objects.new(name, None)
        ob.empty_display_type = display
        ob.empty_display_size = size * self.unit
        ob.location = Vector(location) * self.unit + self.origin
        self.collection.objects.link(ob)
        return ob

    def domain(self, name, centre, half_size, settings_preset):
        """The domain around the emitters, with the shipped settings preset ``settings_preset`` loaded."""
        meshes = [ob for ob, _ in self.emitters]
        domain = domain_setup.new_domain(
            self.context,
            self.collection,
            name,
            Vector(centre) * self.unit + self.origin,
            Vector(half_size) * self.unit,
            meshes,
        )
        settings_presets.load_preset(self.context, domain, settings_presets.shipped_preset_path(settings_preset))
        domain_setup.update_lights(self.context, domain, meshes)  # the preset sets the light table's size
        # The rates for the fire as built (its settings' reference fire scaled to it): as a bake finds its size.
        emission_shown.set_rates_for_size(self.context, domain, self.emitters)
        return domain

    def flow(self, name, domain, kind, location, power, radius, rotation=(0, 0, 0), core_radius=None):
        ob = self.empty(name, location, "SINGLE_ARROW" if kind == "VORTEX" else "SPHERE", radius)
        ob.rotation_euler = rotation
        ob.fire.role = "FLOW"
        flow = ob.fire.flow
        flow.domain, flow.kind = domain, kind
        flow.power, flow.radius = power * self.unit, radius * self.unit  # a speed and a length
        if core_radius is not None:
            flow.core_radius = core_radius * self.unit
        return ob


def _surface_material(name, colour):
    mat = bpy.data.materials.new(name)
    if bpy.app.version < (5, 0, 0):  # 5.x always has nodes and warns when use_nodes is set
        mat.use_nodes = True
    # Built, not taken from the default tree: Blender 4.5 makes that a Principled Volume when the active
    # object is a volume (a fire domain is selected when the artist adds a second preset).
    tree = mat.node_tree
    tree.nodes.clear()
    shader = tree.nodes.new("ShaderNodeBsdfPrincipled")
    shader.inputs["Base Color"].default_value = (*colour, 1.0)
    shader.inputs["Roughness"].default_value = 0.8
    tree.links.new(shader.outputs["BSDF"], tree.nodes.new("ShaderNodeOutputMaterial").inputs["Surface"])
    mat.diffuse_color = (*colour, 1.0)
    return mat


def _cylinder(radius, depth, segments=16, top_radius=None):
    def fill(bm):
        bmesh.ops.create_cone(
            bm,
            cap_ends=True,
            cap_tris=False,
            segments=segments,
            radius1=radius,
            radius2=radius if top_radius is None else top_radius,
            depth=depth,
            calc_uvs=True,
        )

    return fill


def _sphere(radius, segments=12, rings=6):
    def fill(bm):
        bmesh.ops.create_uvsphere(bm, u_segments=segments, v_segments=rings, radius=radius, calc_uvs=True)
        # create_uvsphere orders its faces differently from call to call (its vertices it keeps): sorted, the
        # same preset gives the same emitter triangles, and so the same bake, every time it is added.
        bm.verts.index_update()
        n = len(bm.verts)  # a face's sorted vertex indices as one number (sort keys must be numbers)
        bm.faces.sort(key=lambda face: sum(i * n**k for k, i in enumerate(sorted(v.index for v in face.verts))))
        bm.faces.index_update()

    return fill


def _box(size):
    def fill(bm):
        bmesh.ops.create_cube(bm, size=1.0, calc_uvs=True)
        bmesh.ops.scale(bm, vec=size, verts=bm.verts)

    return fill


def _plane(half_size):
    def fill(bm):
        bmesh.ops.create_grid(bm, x_segments=1, y_segments=1, size=half_size, calc_uvs=True)

    return fill


def _map_image(path, name):
    """A shipped map, packed into the .blend (so the file keeps it when the extension moves or updates)."""
    image = bpy.data.images.load(path, check_existing=False)
    image.name = name
    image.colorspace_settings.name = "Non-Color"  # the grey values are data, not colour
    image.pack()
    return image


# --------------------------------------------------------------------------------------------- the fires
def _candle(b: _Builder):
    b.mesh("Candle", _cylinder(0.012, 0.1), location=(0, 0, 0.05), colour=(0.85, 0.8, 0.7))
    b.mesh("Candle Wick", _cylinder(0.0015, 0.012, segments=8), location=(0, 0, 0.106), colour=(0.05, 0.04, 0.03))
    # The flame burns round the wick's tip, not down at the wax: a small invisible emitter there.
    source = b.mesh("Candle Flame Source", _sphere(CANDLE_SOURCE_RADIUS), location=(0, 0, 0.111), emits=CANDLE_RATE)
    source.hide_render = True
    source.display_type = "WIRE"
    domain = b.domain("Candle Fire", (0, 0, 0.13), (0.02, 0.02, 0.032), "Candle")
    # A faint blue cup at the flame's base, round the wick's tip, fading out 6 mm above the source's centre.
    material.set_blue_base(material.domain_material(domain), source, full_below=0.0, none_above=0.006 * b.unit)
    return domain


def _torch_objects(b: _Builder, parent=None):
    b.mesh("Torch Handle", _cylinder(0.02, 0.6), location=(0, 0, 0.3), colour=(0.3, 0.17, 0.08), parent=parent)
    b.mesh(
        "Torch Head",
        _cylinder(0.045, 0.12),
        location=(0, 0, 0.66),
        colour=(0.12, 0.09, 0.06),
        emits=TORCH_RATE,
        parent=parent,
    )


def _torch(b: _Builder):
    _torch_objects(b)
    return b.domain("Torch Fire", (0, 0, 1.0), (0.3, 0.3, 0.45), "Torch")


def _campfire_logs(b: _Builder):
    """Five logs leaning together like a teepee, their feet on a circle of 0.3 m."""
    foot_radius, top_height, log_radius = 0.3, 0.35, 0.05
    for index in range(5):
        angle = 2 * math.pi * index / 5
        foot = Vector((foot_radius * math.cos(angle), foot_radius * math.sin(angle), log_radius))
        top = Vector((0.04 * math.cos(angle), 0.04 * math.sin(angle), top_height))
        axis = top - foot
        rotation = Vector((0, 0, 1)).rotation_difference(axis.normalized()).to_euler()
        b.mesh(
            f"Campfire Log {index + 1}",
            _cylinder(log_radius, axis.length + 0.1, segments=12),
            location=(foot + top) / 2,
            rotation=rotation,
            colour=(0.22, 0.13, 0.07),
            emits=CAMPFIRE_RATE,
        )


def _campfire(b: _Builder):
    _campfire_logs(b)
    return b.domain("Campfire Fire", (0, 0, 0.9), (0.7, 0.7, 0.95), "Campfire")


def _burning_ring(b: _Builder):
    plane = b.mesh("Burning Ring Plane", _plane(1.0), colour=(0.08, 0.07, 0.06), emits=RING_RATE)
    emitter = plane.fire.emitter
    domain = b.domain("Burning Ring Fire", (0, 0, 0.45), (1.1, 1.1, 0.5), "Burning_Ring")
    emitter.fuel_image = _map_image(RING_FUEL_MAP, "Burning Ring Fuel")
    emitter.propagation_image = _map_image(RING_PROPAGATION_MAP, "Burning Ring Propagation")
    emitter.propagation_time = 3.0  # once round the ring in three seconds
    return domain


def _moving_torch(b: _Builder):
    mover = b.empty("Torch Motion", (0, 0, 0), "ARROWS", 0.3)
    _torch_objects(b, parent=mover)
    _swing(mover, TORCH_SWING * b.unit)
    return b.domain("Moving Torch Fire", (0, 0, 1.0), (TORCH_SWING + 0.5, 0.45, 0.45), "Moving_Torch")


def _swing(ob, swing):
    """Keyframe ``ob`` to cross from -swing to +swing (scene units) and back along X, over and over, at a
    steady pace with brisk turns (TORCH_TURN_FRAMES)."""
    x = ob.location.x
    for frame, offset in ((1, -swing), (1 + TORCH_SWING_FRAMES, swing), (1 + 2 * TORCH_SWING_FRAMES, -swing)):
        ob.location.x = x + offset
        ob.keyframe_insert("location", index=0, frame=frame)
    ob.location.x = x - swing
    fcurve = ob.animation_data.action.fcurve_ensure_for_datablock(ob, "location", index=0)
    for key in fcurve.keyframe_points:  # flat handles, short: still at each end, then straight across
        frame, value = key.co
        key.handle_left_type = key.handle_right_type = "FREE"
        key.handle_left = (frame - TORCH_TURN_FRAMES, value)
        key.handle_right = (frame + TORCH_TURN_FRAMES, value)
    fcurve.update()
    fcurve.modifiers.new("CYCLES")


def _overhang(b: _Builder):
    """A campfire under a stone overhang jutting from a rock face: rock face and overhang are obstacles (Collision
    physics), so the flames meet the rock, spread under it and curl out round its edge instead of rising
    through the stone."""
    _campfire_logs(b)
    stone = (0.3, 0.28, 0.25)
    face = b.mesh("Rock Face", _box((2.6, 0.3, 1.6)), location=(0, 0.7, 0.8), colour=stone)
    # The ledge reaches over the back two thirds of the fire: the flames under it spread along it and curl
    # out round its front edge, beside those that rise freely in front of it.
    ledge = b.mesh(
        "Rock Overhang",
        _box((2.0, OVERHANG_DEPTH, 0.14)),
        location=(0, 0.55 - OVERHANG_DEPTH / 2, OVERHANG_HEIGHT + 0.07),
        colour=stone,
    )
    for ob in (face, ledge):  # obstacles: Blender's Collision physics, which the fire reads
        ob.modifiers.new("Collision", "COLLISION")
        # Blender's default thickness (2 cm) at any unit scale, as far as Blender allows (at most 1 unit)
        ob.collision.thickness_outer = min(0.02 * b.unit, 1.0)
    # The box holds the flames that curl out over the ledge's edge; of its two rows of lights the lower hangs
    # under the rock, the upper in front of and above it.
    domain = b.domain("Overhang Fire", (0, -0.1, 0.7), (1.0, 0.65, 0.7), "Overhang")
    # Only its own rock acts on its fire (not every Collision mesh of the scene).
    domain.fire.domain.obstacle_collection = b.collection
    return domain


def _tempest(b: _Builder):
    b.mesh(
        "Bonfire Pile",
        _cylinder(1.2, 0.6, segments=24, top_radius=0.15),
        location=(0, 0, 0.3),
        colour=(0.1, 0.07, 0.05),
        emits=TEMPEST_RATE,
    )
    # The box reaches 4.2 m downwind (+X), 3.2 m (+Y) and 6.6 m up from the pile's centre: its flames reach 4.1,
    # 3.0 and 6.5 m (density > 0.1 over 4 s, measured in a larger box); the old, smaller box cut them off.
    domain = b.domain("Tempest Fire", (1.3, 0.5, 3.3), (2.9, 2.7, 3.3), "Tempest")
    # Two big slow vortices stir the fire on top of its turbulence and the vortex particles.
    b.flow(
        "Tempest Vortex Low",
        domain,
        "VORTEX",
        (0.3, 0.2, 1.2),
        power=2.0,
        radius=1.4,
        rotation=(math.radians(20), 0, 0),
        core_radius=0.4,
    )
    b.flow(
        "Tempest Vortex High",
        domain,
        "VORTEX",
        (0.9, -0.3, 2.6),
        power=2.5,
        radius=1.6,
        rotation=(0, math.radians(-30), 0),
        core_radius=0.5,
    )
    return domain


PLANK_COUNT = 3
PLANK_WIDTH = 0.22
PLANK_HEIGHT = 0.6
PLANK_GAP = 0.07
"""Three planks standing in a row a hand's breadth apart: the fire climbs the first from its lit corner, creeps
across it, jumps the gap to the next (its Jump Distance is wider than the gap) and burns out behind."""
PLANK_SPREAD_SPEED = 0.15
"""m/s sideways (a dry, thin board: a plank crossed in about 1.5 s, up it 20 times faster)."""
PLANK_BURN_TIME = 1.5


def _subdivided_box(size, cuts):
    """A box of ``size`` whose faces are grids of about ``cuts`` squares along its longest side: a flame
    front needs vertices to run over."""

    def fill(bm):
        bmesh.ops.create_cube(bm, size=1.0, calc_uvs=True)
        bmesh.ops.scale(bm, vec=size, verts=bm.verts)
        bmesh.ops.subdivide_edges(bm, edges=bm.edges[:], cuts=cuts, use_grid_fill=True)

    return fill


def _planks(b: _Builder):
    thickness = 0.02
    pitch = PLANK_WIDTH + PLANK_GAP
    planks = [
        b.mesh(
            f"Plank {index + 1}",
            _subdivided_box((PLANK_WIDTH, thickness, PLANK_HEIGHT), 16),
            location=(index * pitch, 0, PLANK_HEIGHT / 2),
            colour=(0.45, 0.3, 0.17),
            emits=CAMPFIRE_RATE,
        )
        for index in range(PLANK_COUNT)
    ]
    middle = (PLANK_COUNT - 1) * pitch / 2
    domain = b.domain("Planks Fire", (middle, 0, 0.75), (middle + 0.45, 0.4, 0.75), "Campfire")
    for plank in planks:
        spread = plank.fire.emitter.spread
        spread.use_spread = True
        spread.speed = PLANK_SPREAD_SPEED * b.unit  # a speed
        spread.burn_time = PLANK_BURN_TIME
        spread.jump_distance = 2 * PLANK_GAP * b.unit  # a length
    # Lit at the first plank's outer bottom corner, on its front.
    match = b.empty("Planks Ignition", (-PLANK_WIDTH / 2, -thickness / 2, 0.02), "SPHERE", 0.05)
    match.fire.role = "IGNITION"
    match.fire.ignition.domain = domain
    match.fire.ignition.radius = 0.05 * b.unit
    return domain


@dataclass(frozen=True)
class PresetFire:
    key: str
    label: str
    description: str
    build: Callable


TRAIL_RATE = 300.0  # per m² of the particles' balls
TRAIL_FRAMES = 48  # the source crosses 1.8 m in two seconds


def _fire_trail(b: _Builder):
    """A source flying across 1.8 m at 1 m above the ground, shedding burning debris: its particles sink and
    trail fire behind it, and each one's fire goes out as it dies (Emit From: Particles)."""
    source = b.mesh("Trail Source", _sphere(0.04), location=(-0.9, 0, 1.0), colour=(0.1, 0.07, 0.05), emits=TRAIL_RATE)
    for frame, x in ((1, -0.9), (TRAIL_FRAMES, 0.9)):
        source.location.x = (x * b.unit) + b.origin.x
        source.keyframe_insert("location", index=0, frame=frame)
    source.modifiers.new("Burning Debris", "PARTICLE_SYSTEM")
    debris = source.particle_systems[0].settings
    debris.name = "Burning Debris"
    debris.count, debris.frame_start, debris.frame_end = 300, 1, TRAIL_FRAMES
    debris.lifetime, debris.lifetime_random = 14, 0.5
    debris.normal_factor, debris.object_align_factor[2] = 0.4 * b.unit, 0.0
    debris.particle_size, debris.size_random = 0.025 * b.unit, 0.5
    debris.effector_weights.gravity = 0.1  # light debris, held up by the air: it sinks, it does not drop
    domain = b.domain("Fire Trail Fire", (0, 0, 0.8), (1.35, 0.45, 0.8), "Fire_Trail")
    source.fire.emitter.emission = "PARTICLES"
    return domain


def _gas_burner(b: _Builder):
    """A gas stove's burner: a dark cap with a ring of small ports, each blowing premixed gas outward and up
    (its Jet, along the port's normals), burning blue (Flame Colour: Premixed Gas)."""
    b.mesh(
        "Burner Cap",
        _cylinder(GAS_RING_RADIUS + 0.01, 0.03, segments=32),
        location=(0, 0, 0.015),
        colour=(0.05, 0.05, 0.055),
    )
    ports = []
    for index in range(GAS_PORTS):
        angle = 2 * math.pi * index / GAS_PORTS
        location = (GAS_RING_RADIUS * math.cos(angle), GAS_RING_RADIUS * math.sin(angle), 0.031)
        port = b.mesh(
            f"Burner Port {index + 1:02d}", _cylinder(0.005, 0.002, segments=8), location=location, emits=GAS_PORT_RATE
        )
        port.hide_render = True  # the gas, not the port, is seen
        ports.append(port)
    domain = b.domain("Gas Burner Fire", (0, 0, 0.07), (0.14, 0.14, 0.06), "Gas_Burner")
    for port in ports:
        port.fire.emitter.jet.normal_speed = GAS_JET_SPEED * b.unit
    flame_colour.set_flame_colour(material.domain_material(domain), "PREMIXED")
    return domain


PRESET_FIRES = (
    PresetFire("CANDLE", "Candle", "A candle's small, calm flame (10 cm candle)", _candle),
    PresetFire("TORCH", "Torch", "A hand torch's flame (0.7 m torch)", _torch),
    PresetFire("CAMPFIRE", "Campfire", "Five logs burning together (0.6 m wide)", _campfire),
    PresetFire(
        "BURNING_RING",
        "Burning Ring",
        "A 2 m plane whose fuel map is a ring and whose propagation map lights it at one point: the fire "
        "runs round the ring (the paper's Figure 2)",
        _burning_ring,
    ),
    PresetFire(
        "MOVING_TORCH",
        "Moving Torch",
        "A torch swinging to and fro: the flames trail behind it and throw flares (the paper's Figure 4)",
        _moving_torch,
    ),
    PresetFire(
        "TEMPEST",
        "Tempest",
        "A large, wind-blown bonfire: tall flames, many flares, strong turbulence and two big vortices",
        _tempest,
    ),
    PresetFire(
        "OVERHANG",
        "Rock Overhang",
        "A campfire under a stone overhang (obstacles: Collision physics): its flames meet the rock, "
        "spread under it and curl out round its edge",
        _overhang,
    ),
    PresetFire(
        "FIRE_TRAIL",
        "Fire Trail",
        "A burning source flying across the set, shedding burning debris: its fire trails, falls and burns out "
        "(particles as emitters)",
        _fire_trail,
    ),
    PresetFire(
        "GAS_BURNER",
        "Gas Burner",
        "A gas stove's ring of small blue jets: premixed gas blown out of its ports, burning in short cones",
        _gas_burner,
    ),
    PresetFire(
        "PLANKS",
        "Row of Planks",
        "Three planks standing in a row, lit at one corner: the fire climbs, creeps across, jumps to the next "
        "plank, burns out behind and leaves char (Spread)",
        _planks,
    ),
)
PRESET_ITEMS = tuple((p.key, p.label, p.description) for p in PRESET_FIRES)


def preset_fire(key: str) -> PresetFire:
    return next(p for p in PRESET_FIRES if p.key == key)


def build_preset_fire(context, key: str, origin=(0.0, 0.0, 0.0)):
    """Build the preset fire ``key`` at ``origin``; returns its domain (ready to bake once the .blend is saved,
    or once its cache folder is absolute)."""
    preset = preset_fire(key)
    builder = _Builder(context, preset.label, origin)
    return preset.build(builder)
