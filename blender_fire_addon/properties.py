"""The scene model: fire settings stored on objects (``Object.fire``), like Mantaflow's fluid settings.
PropertyGroups only; their update callbacks live with what they update (``preview.callbacks``).

``Object.fire.role`` says what an object is to the fire (a domain, an emitter or a flow primitive) and the
matching sub-group holds its settings. Values an artist would animate are animatable, and the bake reads
them at every step's time; values read once per bake (image maps, ignition times, resolution) are not. An
Ignition Empty's Lit and Lit At are animatable too: their keyframes are read over the bake's range as it starts
(``scene.ignition_times``).
"""

import bpy
from bpy.props import (
    BoolProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    IntVectorProperty,
    PointerProperty,
    StringProperty,
)

from . import core, versioning
from .bake.cache_options import (
    PRECISION_COMPACT,
    PRECISION_FULL,
    PRECISION_HALF,
    STATE_EVERY_FRAME,
    STATE_EVERY_N,
    STATE_LAST,
    CacheOptions,
)
from .core import (
    DEFAULT_GLIMMER_RATE,
    DEFAULT_VOLUME_GLIMMER_RATE,
    DensitySettings,
    EmberSettings,
    FieldSettings,
    FireSettings,
    FlowPrimitive,
    GlimmerSettings,
    LightTableSettings,
    PuffSettings,
    SmokeSettings,
    VortexParticleSettings,
)
from .core.artist_controls import CONTROL_RANGE as ARTIST_RANGE
from .preview import callbacks as preview_callbacks
from .scene.domains import is_fire_domain
from .scene.paths import default_cache_directory
from .scene.units import SceneUnits
from .source_properties import FireJetSettings, FirePointSettings, FireVertexMapSettings

# Defaults come from the engine's settings, so the extension and the engine never disagree.
_G, _F, _V = GlimmerSettings(), FieldSettings(), VortexParticleSettings()
_SIZE, _PUFF = core.FireSizeSettings(), PuffSettings()  # core.: a PropertyGroup below has the same name
_D, _L, _S, _E = DensitySettings(), LightTableSettings(), SmokeSettings(), EmberSettings()
_FIRE, _PRIMITIVE = FireSettings(), FlowPrimitive("VORTEX")
_CACHE = CacheOptions()
_ARTIST_MAX = ARTIST_RANGE[1]

LIGHT_STRENGTH = _L.strength
"""Watts per m³ of fire density, balanced against the fire material's brightness (see LightTableSettings)."""
FLAME_DETAIL = 0.9
"""The domains' detail strength (DensitySettings.detail, 0 in the core: the paper's smooth glimmers)."""

# Numbered: a .blend stores an enum's number, which keeps its meaning once files are released.
CACHE_PRECISION_ITEMS = (
    (
        PRECISION_COMPACT,
        "Compact",
        "16-bit floats, the flame's rounded to 3 significant bits: its grid takes about "
        "half the disk of Half's and renders the same, but in close-ups where a voxel "
        "covers several pixels (there, a faint texture in the brightest gas: use Half)",
        0,
    ),
    (PRECISION_HALF, "Half", "16-bit floats (Mantaflow's default)", 1),
    (PRECISION_FULL, "Full", "32-bit floats", 2),
)
CACHE_GRID_ITEMS = (
    ("DENSITY", "Heat", "All of the fire's gas, young and old, as the heat grid (the material does not read it)"),
    (
        "TEMPERATURE",
        "Temperature",
        "Kelvin, for a material that reads it (written anyway while the fire material "
        "reads it: its blue base, as the Candle's, or a Blackbody)",
    ),
    (
        "VELOCITY",
        "Velocity",
        "Metres per second, for motion blur (written anyway while the scene renders with Motion Blur)",
    ),
)
STATE_FILE_ITEMS = (
    (STATE_EVERY_FRAME, "Every Frame", "Every frame keeps its state: a render-farm part can start anywhere"),
    (STATE_EVERY_N, "Every N Frames", "Every Nth frame and the last one keep their state"),
    (STATE_LAST, "Last Frame Only", "Only the newest frame keeps its state: Resume continues from it"),
)

UNIT_ROOM = 1000.0
"""Lengths, speeds and accelerations are stored in scene units (``scene.units``): their hard limits are widened
by this both ways, room for unit scales from 0.001 to 1000 (the engine checks their values in metres)."""

# Read once at the start of a bake: keyframes on them would be ignored, so they are not animatable.
READ_ONCE = set()
# A folder path that may be relative to the .blend ("//").
BLEND_RELATIVE_PATH = {"PATH_SUPPORTS_BLEND_RELATIVE"}

ROLE_ITEMS = (
    ("NONE", "None", "Not part of a fire"),
    ("DOMAIN", "Domain", "A Volume object: the box the fire lives in, its settings and its baked frames"),
    ("EMITTER", "Emitter", "An object that burns (a mesh, curve, text…): glimmers are born on its surface or in it"),
    ("FLOW", "Flow Primitive", "An Empty that pushes the flames: a source, a sink or a vortex (axis: local Z)"),
    ("IGNITION", "Ignition", "An Empty that lights the emitters it touches that spread fire, at its Lit At time"),
)

FLOW_KIND_ITEMS = (
    ("SOURCE", "Source", "Blows gas outwards from its centre"),
    ("SINK", "Sink", "Draws gas in towards its centre"),
    ("VORTEX", "Vortex", "Swirls gas around its local Z axis"),
)


def _poll_domain(_self, obj):
    return is_fire_domain(obj)


def _poll_mesh(_self, obj):
    return obj.type == "MESH"


VORTEX_BIRTH_ITEMS = (
    ("EMITTERS", "Emitters", "On the fire's emitters, where the glimmers are born"),
    ("OBJECT", "Object", "On the surface of a mesh of your choice (e.g. the logs, or a chimney's mouth)"),
    ("COLLECTION", "Collection", "On the surfaces of the meshes in a collection"),
)


# --------------------------------------------------------------------------------------------- domain
class FireGlimmerSettings(bpy.types.PropertyGroup):
    """How glimmers (burning particle chains) are born, grow, shrink and move."""

    length_min: IntProperty(
        name="Chain Length Min",
        default=_G.max_length[0],
        min=1,
        max=64,
        soft_max=16,
        description="Shortest maximum chain length a glimmer can get, in particles",
    )
    length_max: IntProperty(
        name="Max",
        default=_G.max_length[1],
        min=1,
        max=64,
        soft_max=16,
        description="Longest maximum chain length a glimmer can get, in particles",
    )
    interval_min: FloatProperty(
        name="Growth Interval Min",
        default=_G.length_interval[0],
        min=0.001,
        max=60,
        soft_max=0.5,
        unit="TIME_ABSOLUTE",
        precision=3,
        description="Shortest time between two changes of a glimmer's length. "
        "Shorter intervals make a quicker, more nervous fire",
    )
    interval_max: FloatProperty(
        name="Max",
        default=_G.length_interval[1],
        min=0.001,
        max=60,
        soft_max=0.5,
        unit="TIME_ABSOLUTE",
        precision=3,
        description="Longest time between two changes of a glimmer's length",
    )
    attached_fraction: FloatProperty(
        name="Attached",
        default=_G.attached_fraction,
        min=0,
        max=1,
        subtype="FACTOR",
        description="Share of glimmers that stay on the burning surface all their life; the others drift "
        "away as flares once they start to shrink. Too few leave gaps near the surface",
    )
    speed_min: FloatProperty(
        name="Speed Multiplier Min",
        default=_G.speed_multiplier[0],
        min=0,
        max=100,
        soft_max=3,
        description="Smallest random speed multiplier of a glimmer; the spread keeps glimmers from moving in lockstep",
    )
    speed_max: FloatProperty(
        name="Max",
        default=_G.speed_multiplier[1],
        min=0,
        max=100,
        soft_max=3,
        description="Largest random speed multiplier",
    )
    mass_min: FloatProperty(
        name="Mass Min",
        default=_G.mass[0],
        min=0,
        max=1e6,
        soft_max=2,
        description="Smallest glimmer mass; the density a glimmer adds follows its mass",
    )
    mass_max: FloatProperty(
        name="Max", default=_G.mass[1], min=0, max=1e6, soft_max=2, description="Largest glimmer mass"
    )
    base_speed: FloatProperty(
        name="Flare Speed",
        default=_G.base_speed,
        min=0,
        max=100,
        soft_max=3,
        description="How fast detached glimmers (flares) travel with the air",
    )
    chain_step: FloatProperty(
        name="Chain Step",
        default=_G.chain_step,
        min=0.0005,
        max=10,
        soft_max=0.2,
        unit="TIME_ABSOLUTE",
        precision=3,
        description="Time step along a chain: a segment is this long times the gas speed, so longer steps "
        "make taller flames",
    )
    flare_drag_time: FloatProperty(
        name="Flare Drag Time",
        default=_G.flare_drag_time,
        min=0.001,
        max=1000,
        soft_max=2,
        unit="TIME_ABSOLUTE",
        description="How long a flare keeps the motion of the object it left before drifting with the air",
    )


class FireFieldSettings(bpy.types.PropertyGroup):
    """The velocity field's global parts: buoyancy, wind and turbulence."""

    buoyancy: FloatProperty(
        name="Buoyancy",
        default=_F.buoyancy,
        min=-1000 * UNIT_ROOM,
        max=1000 * UNIT_ROOM,
        soft_min=0,
        soft_max=30,
        unit="ACCELERATION",
        description="Upward acceleration of the hot gas",
    )
    buoyancy_max_speed: FloatProperty(
        name="Rising Speed",
        default=_F.buoyancy_max_speed,
        min=0.001 / UNIT_ROOM,
        max=1000 * UNIT_ROOM,
        soft_max=10,
        unit="VELOCITY",
        description="Terminal rising speed of the gas, where drag balances the lift",
    )
    wind: FloatVectorProperty(
        name="Wind",
        size=3,
        default=_F.wind,
        soft_min=-10,
        soft_max=10,
        subtype="VELOCITY",
        unit="VELOCITY",
        description="Global wind",
    )
    noise_amplitude: FloatProperty(
        name="Turbulence",
        default=_F.noise_amplitude,
        min=0,
        max=1000 * UNIT_ROOM,
        soft_max=5,
        unit="VELOCITY",
        description="Speed of the Perlin turbulence",
    )
    noise_scale: FloatProperty(
        name="Turbulence Size",
        default=_F.noise_scale,
        min=0.001 / UNIT_ROOM,
        max=1e5 * UNIT_ROOM,
        soft_max=5,
        unit="LENGTH",
        description="Size of the turbulent swirls",
    )
    noise_rate: FloatProperty(
        name="Turbulence Rate",
        default=_F.noise_rate,
        min=0,
        max=1000,
        soft_max=10,
        description="How fast the turbulence changes (noise units travelled per second)",
    )
    noise_octaves: IntProperty(
        name="Turbulence Detail",
        default=_F.noise_octaves,
        min=1,
        max=6,
        description="Noise octaves: each adds swirls half the size and strength of the previous",
    )


class FireVortexSettings(bpy.types.PropertyGroup):
    """Short-lived vortices born on the emitters and carried by the flow (the paper's vortex field)."""

    rate: FloatProperty(
        name="Vortices per m² and Second",
        default=_V.rate,
        min=0,
        max=1e9,
        soft_max=20,
        description="Vortices born per second on each square metre of the emitters, for the reference fire "
        "(a larger fire gets larger vortices, and fewer per square metre). 0 switches the vortex "
        "field off",
    )
    strength: FloatProperty(
        name="Strength",
        default=_V.strength,
        min=0,
        max=1e4 * UNIT_ROOM,
        soft_max=10,
        unit="VELOCITY",
        description="Swirl speed at the core edge of a vortex of multiplier 1",
    )
    power_min: FloatProperty(
        name="Power Min",
        default=_V.power_multiplier[0],
        min=0,
        max=1000,
        soft_max=5,
        description="Smallest random power multiplier of a vortex",
    )
    power_max: FloatProperty(
        name="Max",
        default=_V.power_multiplier[1],
        min=0,
        max=1000,
        soft_max=5,
        description="Largest random power multiplier of a vortex",
    )
    radius_min: FloatProperty(
        name="Radius Min",
        default=_V.radius[0],
        min=0.001 / UNIT_ROOM,
        max=1e4 * UNIT_ROOM,
        soft_max=5,
        unit="LENGTH",
        description="Smallest radius of influence of a vortex",
    )
    radius_max: FloatProperty(
        name="Max",
        default=_V.radius[1],
        min=0.001 / UNIT_ROOM,
        max=1e4 * UNIT_ROOM,
        soft_max=5,
        unit="LENGTH",
        description="Largest radius of influence of a vortex",
    )
    lifetime_min: FloatProperty(
        name="Lifetime Min",
        default=_V.lifetime[0],
        min=0.001,
        max=1e4,
        soft_max=5,
        unit="TIME_ABSOLUTE",
        description="Shortest life of a vortex",
    )
    lifetime_max: FloatProperty(
        name="Max",
        default=_V.lifetime[1],
        min=0.001,
        max=1e4,
        soft_max=5,
        unit="TIME_ABSOLUTE",
        description="Longest life of a vortex",
    )
    core_fraction: FloatProperty(
        name="Core",
        default=_V.core_fraction,
        min=0.001,
        max=1,
        subtype="FACTOR",
        description="Core radius as a share of the radius of influence (solid rotation inside it)",
    )
    falloff_fraction: FloatProperty(
        name="Falloff",
        default=_V.falloff_fraction,
        min=0.001,
        max=100,
        soft_max=2,
        description="Length of the swirl's exponential decay outside the core, as a share of the radius",
    )
    wander_rate: FloatProperty(
        name="Wander Rate",
        default=_V.wander_rate,
        min=0,
        max=1000,
        soft_max=10,
        description="How fast a vortex's axis turns and its power varies",
    )
    power_variation: FloatProperty(
        name="Power Variation",
        default=_V.power_variation,
        min=0,
        max=1,
        subtype="FACTOR",
        description="How much a vortex's power varies during its life",
    )
    max_count: IntProperty(
        name="Max Vortices",
        default=_V.max_count,
        min=0,
        max=100000,
        options=READ_ONCE,
        description="Most vortices alive at once; births beyond it are skipped",
    )


SIZE_MODE_ITEMS = (
    (
        "FUEL",
        "Follow the Fuel",
        "The fire's size follows the burning objects' horizontal size: a fire twice as "
        "wide has flames twice as tall that move and puff more slowly",
    ),
    ("FLAME_HEIGHT", "Flame Height", "The fire is sized to the flame height you set"),
    ("FIXED", "As Set", "The settings are taken as they are, whatever the burning objects' size"),
)


class FireSizeSettings(bpy.types.PropertyGroup):
    """How big the fire is: the other settings describe a reference fire, scaled to this one (lengths in
    proportion, speeds and times as the square root: Froude similarity)."""

    mode: EnumProperty(name="Fire Size", items=SIZE_MODE_ITEMS, default=_SIZE.mode)
    flame_height: FloatProperty(
        name="Flame Height",
        default=_SIZE.flame_height,
        min=0.001 / UNIT_ROOM,
        max=1e4 * UNIT_ROOM,
        soft_max=20,
        unit="LENGTH",
        description="Mean height of the flames above the burning objects",
    )
    reference_diameter: FloatProperty(
        name="Reference Size",
        default=_SIZE.reference_diameter,
        min=0.0001 / UNIT_ROOM,
        max=1e4 * UNIT_ROOM,
        soft_max=10,
        unit="LENGTH",
        description="Width of the fire the other settings describe",
    )
    reference_flame_height: FloatProperty(
        name="Reference Flame Height",
        default=_SIZE.reference_flame_height,
        min=0.0001 / UNIT_ROOM,
        max=1e4 * UNIT_ROOM,
        soft_max=20,
        unit="LENGTH",
        description="Mean flame height of that reference fire (turns a Flame Height into a size)",
    )
    heat_release: FloatProperty(
        name="Heat Release",
        default=_SIZE.heat_release,
        min=0,
        max=1e5,
        soft_max=2000,
        description="The fuel's heat release per m² of its footprint in kW (wood, pools: 500–1000); its sides "
        "(faces facing sideways) add a fifth of it per m². Following the fuel, the flame height follows "
        "Heskestad's law across sizes: small fires relatively taller, large ones relatively shorter, a solid "
        "taller than a plane. 0: flames in proportion to the fire's width",
    )


class FirePuffSettings(bpy.types.PropertyGroup):
    """Puffing: a ring vortex shed near the fire's base once per period pinches the flame's top off."""

    strength: FloatProperty(
        name="Puffing",
        default=_PUFF.strength,
        min=0,
        max=1e4 * UNIT_ROOM,
        soft_max=10,
        unit="VELOCITY",
        description="Swirl speed of the ring vortices for the reference fire (0: a steady flame, as a candle's)",
    )
    frequency: FloatProperty(
        name="Frequency at 1 m",
        default=_PUFF.frequency,
        min=0.001,
        max=1000,
        soft_max=10,
        description="Puffs per second of a fire 1 m wide; a fire D metres wide puffs this over the square "
        "root of D (real fires: about 1.5)",
    )
    ring_radius: FloatProperty(
        name="Ring Radius",
        default=_PUFF.ring_radius,
        min=0.001,
        max=100,
        soft_max=2,
        description="Radius of a ring as a share of the fire's width",
    )
    core_radius: FloatProperty(
        name="Core",
        default=_PUFF.core_radius,
        min=0.001,
        max=1,
        subtype="FACTOR",
        description="Core radius of a ring's swirl, as a share of its radius",
    )
    falloff: FloatProperty(
        name="Falloff",
        default=_PUFF.falloff,
        min=0.001,
        max=100,
        soft_max=2,
        description="How quickly the swirl decays outside the core, as a share of the radius",
    )
    reach: FloatProperty(
        name="Reach",
        default=_PUFF.reach,
        min=0.001,
        max=1,
        subtype="FACTOR",
        description="Distance from a ring's core where its swirl ends, as a share of its radius",
    )
    birth_height: FloatProperty(
        name="Birth Height",
        default=_PUFF.birth_height,
        min=-100,
        max=100,
        soft_min=0,
        soft_max=1,
        description="Where a ring forms above the fire's lowest point, as a share of the fire's width",
    )
    lifetime: FloatProperty(
        name="Lifetime",
        default=_PUFF.lifetime,
        min=0.001,
        max=100,
        soft_max=4,
        description="A ring's life, in puffing periods",
    )
    jitter: FloatProperty(
        name="Irregularity",
        default=_PUFF.jitter,
        min=0,
        max=0.5,
        subtype="FACTOR",
        description="Random shift of each puff, as a share of the period",
    )
    draught: FloatProperty(
        name="Draught Flicker",
        default=_PUFF.draught,
        min=0,
        max=1000,
        soft_max=10,
        description="Swirl speed added per m/s of draught across the fire (the wind and the force fields), so "
        "a flame steady in still air flickers when disturbed, as a candle does (0: the draught does not matter)",
    )


class FireDensitySettings(bpy.types.PropertyGroup):
    """How a glimmer becomes density in the baked grids (read at every frame's time)."""

    thickness: FloatProperty(
        name="Thickness",
        default=_D.thickness,
        min=0.0001 / UNIT_ROOM,
        max=1000 * UNIT_ROOM,
        soft_max=1,
        unit="LENGTH",
        precision=3,
        description="Width of a glimmer's density tube: the width of a flame tongue",
    )
    narrow_width: FloatProperty(
        name="Narrow End",
        default=_D.narrow_width,
        min=0,
        max=1,
        subtype="FACTOR",
        description="Width at a glimmer's narrow end (its tip; both ends for a flare) as a share of its widest part",
    )
    sigma: FloatProperty(
        name="Softness",
        default=_D.sigma,
        min=0.001,
        max=100,
        soft_max=2,
        description="Gaussian spread of a newborn glimmer, in units of its thickness",
    )
    sigma_growth: FloatProperty(
        name="Spread with Age",
        default=_D.sigma_growth,
        min=0,
        max=100,
        soft_max=4,
        description="How much wider a glimmer gets by the end of its life, so it fades out softly "
        "instead of thinning to a line",
    )
    amplitude: FloatProperty(
        name="Density",
        default=_D.amplitude,
        min=0,
        max=1000,
        soft_max=2,
        description="Peak density of a newborn glimmer of mass 1",
    )
    amplitude_fade: FloatProperty(
        name="Fade with Age",
        default=_D.amplitude_fade,
        min=0,
        max=1,
        subtype="FACTOR",
        description="Share of a glimmer's density lost over its life",
    )
    temperature_old: FloatProperty(
        name="Temperature Old",
        default=_D.temperature_range[0],
        min=0,
        max=1e5,
        soft_min=300,
        soft_max=4000,
        unit="TEMPERATURE",
        description="Temperature written for the oldest gas, for blackbody colour (stored in "
        "Kelvin; shown in the scene's temperature unit)",
    )
    temperature_young: FloatProperty(
        name="Young",
        default=_D.temperature_range[1],
        min=0,
        max=1e5,
        soft_min=300,
        soft_max=4000,
        unit="TEMPERATURE",
        description="Temperature written for the youngest gas",
    )
    age_along_chain: FloatProperty(
        name="Age along Flame",
        default=_D.age_along_chain,
        min=0,
        max=1,
        subtype="FACTOR",
        description="How much older the gas is at a glimmer's tip than at its base (for the flame and "
        "temperature grids): young, hot gas at the flame's base, cooler gas at its tips",
    )
    voxel_filter: FloatProperty(
        name="Voxel Smoothing",
        default=_D.voxel_filter,
        min=0,
        max=10,
        soft_max=2,
        description="Softens glimmers thinner than a voxel (in voxels), so a low resolution shows a softer "
        "version of the same fire instead of flickering; glimmers wider than a few voxels are "
        "left as they are, and the fire's total density is kept. 0 samples the glimmers as they "
        "are",
    )
    detail: FloatProperty(
        name="Detail",
        default=FLAME_DETAIL,
        min=0,
        max=10,
        soft_max=2,
        description="Wrinkles and thin sheets inside each flame tongue, carried with it: the finer the "
        "Resolution, the finer the detail a bake shows (octaves the grid cannot hold are left out). 0: smooth "
        "tongues",
    )


class FireSmokeSettings(bpy.types.PropertyGroup):
    """Smoke left by the flames: puffs from the glimmers' tips, carried by the same air (read at every step)."""

    amount: FloatProperty(
        name="Smoke",
        default=_S.amount,
        min=0,
        max=1000,
        soft_max=3,
        description="How much smoke the burnt glimmers leave (0: none). 1 is a sooty wood fire's dark plume",
    )
    lifetime_min: FloatProperty(
        name="Lifetime Min",
        default=_S.lifetime[0],
        min=0.01,
        max=1000,
        soft_max=10,
        unit="TIME_ABSOLUTE",
        description="Shortest life of a smoke puff",
    )
    lifetime_max: FloatProperty(
        name="Max",
        default=_S.lifetime[1],
        min=0.01,
        max=1000,
        soft_max=10,
        unit="TIME_ABSOLUTE",
        description="Longest life of a smoke puff",
    )
    rise: FloatProperty(
        name="Rise",
        default=_S.rise,
        min=0,
        max=10,
        soft_max=1.5,
        subtype="FACTOR",
        description="How much of the fire's buoyant rise fresh smoke keeps",
    )
    cooling_time: FloatProperty(
        name="Cooling Time",
        default=_S.cooling_time,
        min=0.001,
        max=1000,
        soft_max=5,
        unit="TIME_ABSOLUTE",
        description="How fast smoke cools and stops rising (its rise falls to a third in this time)",
    )
    size: FloatProperty(
        name="Puff Size",
        default=_S.size,
        min=0.0001 / UNIT_ROOM,
        max=1000 * UNIT_ROOM,
        soft_max=1,
        unit="LENGTH",
        description="Radius of a fresh smoke puff",
    )
    spread: FloatProperty(
        name="Spread",
        default=_S.spread,
        min=0,
        max=100,
        soft_max=10,
        description="How much wider a puff grows by the end of its life",
    )
    release_share: FloatProperty(
        name="Puffs",
        default=_S.release_share,
        min=0.001,
        max=1,
        subtype="FACTOR",
        description="Share of the flame tips that become puffs: fewer puffs bake faster and look coarser; the "
        "amount of smoke stays the same",
    )
    resolution_divisor: IntProperty(
        name="Coarser by",
        default=_S.resolution_divisor,
        min=1,
        max=16,
        options=READ_ONCE,
        description="The smoke's voxels, in fire voxels: smoke is soft, so a coarser grid of its own costs less",
    )


class FireEmberSettings(bpy.types.PropertyGroup):
    """Embers shed by the flares: sparks carried by the fire's air, falling as they cool, written per frame as a
    point cloud (embers_####.csv) that the domain's Embers object shows (read at every step). For the reference
    fire, as the other settings (Fire Size): a fire k times larger sheds embers k times larger, √k times faster
    and longer-lived, 1/√k times as many a second."""

    rate: FloatProperty(
        name="Embers",
        default=_E.rate,
        min=0,
        max=1e6,
        soft_max=50,
        description="Embers the whole fire sheds per second, from its flares, for the reference fire: a fire k "
        "times larger (Fire Size) sheds 1/√k as many a second, as many in a flame's life (0: none)",
    )
    lifetime_min: FloatProperty(
        name="Lifetime Min",
        default=_E.lifetime[0],
        min=0.01,
        max=1000,
        soft_max=10,
        unit="TIME_ABSOLUTE",
        description="Shortest life of an ember",
    )
    lifetime_max: FloatProperty(
        name="Max",
        default=_E.lifetime[1],
        min=0.01,
        max=1000,
        soft_max=10,
        unit="TIME_ABSOLUTE",
        description="Longest life of an ember",
    )
    kick: FloatProperty(
        name="Kick",
        default=_E.kick,
        min=0,
        max=1000 * UNIT_ROOM,
        soft_max=5,
        unit="VELOCITY",
        description="Speed an ember leaves its flame with, in a random direction, besides the air's",
    )
    drag_time: FloatProperty(
        name="Drag Time",
        default=_E.drag_time,
        min=0.001,
        max=1000,
        soft_max=1,
        unit="TIME_ABSOLUTE",
        description="How closely an ember follows the air: its own speed fades to a third in this time",
    )
    fall_speed: FloatProperty(
        name="Fall Speed",
        default=_E.fall_speed,
        min=-1000 * UNIT_ROOM,
        max=1000 * UNIT_ROOM,
        soft_min=0,
        soft_max=5,
        unit="VELOCITY",
        description="How fast an ember falls through still air (its weight against the air's drag). Hot embers "
        "ride the rising flames first, then fall as they cool",
    )
    cooling_time: FloatProperty(
        name="Cooling Time",
        default=_E.cooling_time,
        min=0.001,
        max=1000,
        soft_max=5,
        unit="TIME_ABSOLUTE",
        description="How fast an ember cools (its heat above the air's falls to a third in this time) and "
        "leaves the rising flames",
    )
    temperature_min: FloatProperty(
        name="Temperature Min",
        default=_E.temperature[0],
        min=300,
        max=10000,
        soft_min=800,
        soft_max=2000,
        description="Coolest new ember, Kelvin (the material glows with its blackbody colour)",
    )
    temperature_max: FloatProperty(
        name="Max",
        default=_E.temperature[1],
        min=300,
        max=10000,
        soft_min=800,
        soft_max=2000,
        description="Hottest new ember, Kelvin",
    )
    size_min: FloatProperty(
        name="Size Min",
        default=_E.size[0],
        min=1e-6 / UNIT_ROOM,
        max=1000 * UNIT_ROOM,
        soft_max=0.05,
        unit="LENGTH",
        precision=4,
        description="Smallest ember's radius, for the reference fire (k times larger in a fire "
        "k times larger: Fire Size)",
    )
    size_max: FloatProperty(
        name="Max",
        default=_E.size[1],
        min=1e-6 / UNIT_ROOM,
        max=1000 * UNIT_ROOM,
        soft_max=0.05,
        unit="LENGTH",
        precision=4,
        description="Largest ember's radius",
    )
    max_count: IntProperty(
        name="Max Embers",
        default=_E.max_count,
        min=0,
        max=10_000_000,
        soft_max=100_000,
        options=READ_ONCE,
        description="Most embers alive at once; embers beyond it are not shed",
    )


class FireLightSettings(bpy.types.PropertyGroup):
    """The table of point lights that lets the fire light the set (read at every frame's time).

    The lights' colour is the blackbody colour of the fire's temperature in their cell.
    """

    cells: IntVectorProperty(
        name="Lights",
        size=3,
        default=_L.cells,
        min=1,
        max=64,
        soft_max=6,
        subtype="XYZ",
        options=READ_ONCE,
        description="Lights along each axis of the box around the fire; each light shines with the fire in its "
        "cell. Few lights render fast, more give finer light",
    )
    strength: FloatProperty(
        name="Strength",
        default=LIGHT_STRENGTH,
        min=0,
        max=1e6,
        soft_max=10,
        description="How brightly the fire lights the set, as a multiple of its own glow: at 1 each light sheds "
        "60 W per square metre of flame sheet in its cell, as bright as the fire material looks",
    )
    light_emitters: BoolProperty(
        name="Light the Emitters",
        default=False,
        options=READ_ONCE,
        description="Let the fire's lights shine on the burning objects too (off: they light the rest of the "
        "set; a light a few centimetres from a burning surface would turn it white)",
    )
    jitter: FloatProperty(
        name="Flicker Motion",
        default=_L.jitter,
        min=0,
        max=0.5,
        subtype="FACTOR",
        description="How far each light stirs around its cell's centre from frame to frame, as a share of the cell",
    )


def _weight(name, what):
    return FloatProperty(
        name=name,
        default=1.0,
        min=-200,
        max=200,
        soft_min=0,
        soft_max=1,
        description=f"How much {what} act on the fire (animatable)",
    )


class FireFieldWeights(bpy.types.PropertyGroup):
    """How much Blender's force fields act on the fire, per kind and in all (Mantaflow's Field Weights)."""

    all: _weight("All", "all force fields")
    wind: _weight("Wind", "Wind fields")
    force: _weight("Force", "Force fields")
    vortex: _weight("Vortex", "Vortex fields")
    turbulence: _weight("Turbulence", "Turbulence fields")
    drag: _weight("Drag", "Drag fields")


class FirePreviewSettings(bpy.types.PropertyGroup):
    """The live preview: the glimmer chains in the viewport while scrubbing, before any bake."""

    enabled: BoolProperty(
        name="Live Preview",
        default=False,
        options=set(),
        update=preview_callbacks.preview_toggled,
        description="Show the glimmer chains in the viewport, simulated as you scrub or play (an approximation "
        "of the bake: the scene is read once per frame)",
    )
    show_flow: BoolProperty(
        name="Show Flow",
        default=False,
        options=set(),
        update=preview_callbacks.preview_display_changed,
        description="Also show flow lines around the flow primitives: the path the gas takes from there",
    )
    display: EnumProperty(
        name="Show",
        items=(
            ("CHAINS", "Chains", "The glimmer chains (and smoke puffs) as curves: the fastest"),
            (
                "VOLUME",
                "Volume",
                "The fire as a volume with the domain's material at the Preview Resolution, so Material "
                "Preview and Rendered modes show it about as the bake will look, only coarser",
            ),
        ),
        default="CHAINS",
        options=set(),
        update=preview_callbacks.preview_display_changed,
        description="What the preview shows while you scrub or play",
    )
    resolution: IntProperty(
        name="Preview Resolution",
        default=48,
        min=8,
        max=256,
        soft_max=128,
        options=set(),
        update=preview_callbacks.preview_display_changed,
        description="Voxels along the longest side of the domain box for the volume preview (its own, coarser "
        "than the bake's: 48-64 keeps up with playback)",
    )
    cache_limit: IntProperty(
        name="Cache Memory",
        default=256,
        min=1,
        max=1_000_000,
        soft_max=4096,
        options=set(),
        update=preview_callbacks.preview_cache_limit_changed,
        description="Megabytes of simulation states the preview keeps, so going back re-simulates from the "
        "nearest earlier one; beyond it, states are dropped evenly over the timeline",
    )
    object: PointerProperty(
        name="Preview Object",
        type=bpy.types.Object,
        options=set(),
        description="The Curves object showing the glimmer chains",
    )
    smoke_object: PointerProperty(
        name="Smoke Preview Object",
        type=bpy.types.Object,
        options=set(),
        description="The Curves object showing the smoke puffs (a stroke each)",
    )
    embers_object: PointerProperty(
        name="Ember Preview Object",
        type=bpy.types.Object,
        options=set(),
        description="The Curves object showing the embers (a streak each)",
    )
    flow_object: PointerProperty(
        name="Flow Preview Object",
        type=bpy.types.Object,
        options=set(),
        description="The Curves object showing the flow lines",
    )
    volume_object: PointerProperty(
        name="Volume Preview Object",
        type=bpy.types.Object,
        options=set(),
        description="The Volume object showing the fire at the Preview Resolution (made for the session: its "
        "files are temporary)",
    )


class FireArtistControls(bpy.types.PropertyGroup):
    """The artist's controls at the top of the domain's panel: factors on the paper's parameters, neutral at 1
    (the mapping: core/artist_controls.py). Animatable."""

    flame_height: FloatProperty(
        name="Flame Height",
        default=1.0,
        min=0.01,
        max=_ARTIST_MAX,
        soft_min=0.25,
        soft_max=3.0,
        description="Taller or shorter flame tongues: a factor on the glimmers' Chain Step (Advanced › Glimmers). "
        "With Fire Size › Flame Height, the flames are this times the height asked there",
    )
    wildness: FloatProperty(
        name="Wildness",
        default=1.0,
        min=0.0,
        max=_ARTIST_MAX,
        soft_max=3.0,
        description="A calm or a wild fire: a factor on the turbulence, the vortex particles and the puffing, "
        "and more flares and more varied glimmer speeds (0: still air of the fire's own making)",
    )
    flame_density: FloatProperty(
        name="Flame Density",
        default=1.0,
        min=0.0,
        max=_ARTIST_MAX,
        soft_max=3.0,
        description="A thin or a full fire: a factor on every emitter's glimmers per second (more tongues, a "
        "slower bake)",
    )
    temperature: FloatProperty(
        name="Temperature",
        default=1.0,
        min=0.0,
        max=_ARTIST_MAX,
        soft_min=0.5,
        soft_max=2.0,
        description="A cooler, redder or a hotter, yellower fire: its young gas is denser and stays young "
        "further up the flame, so more of it climbs the colour ramp; the kelvins for Blackbody and Blue Base "
        "scale too",
    )
    flicker_speed: FloatProperty(
        name="Flicker Speed",
        default=1.0,
        min=0.05,
        max=_ARTIST_MAX,
        soft_min=0.25,
        soft_max=4.0,
        description="A lazy or a nervous fire: a factor on how fast the glimmers grow and shrink, the "
        "turbulence changes and the fire puffs",
    )


class FireDomainSettings(bpy.types.PropertyGroup):
    """The fire domain: its box, its simulation settings, its cache and its baked frames."""

    resolution: IntProperty(
        name="Resolution",
        default=64,
        min=4,
        max=4096,
        soft_min=16,
        soft_max=512,
        options=READ_ONCE,
        description="Voxels along the longest side of the domain box",
    )
    use_scene_frame_range: BoolProperty(
        name="Scene Frame Range",
        default=True,
        options=READ_ONCE,
        description="Bake the scene's frame range; switch off to choose a range for the fire",
    )
    frame_start: IntProperty(
        name="Start", default=1, min=0, max=1048574, options=READ_ONCE, description="First frame of the bake"
    )
    frame_end: IntProperty(
        name="End", default=48, min=0, max=1048574, options=READ_ONCE, description="Last frame of the bake"
    )
    steps_per_frame: IntProperty(
        name="Steps per Frame",
        default=2,
        min=1,
        max=64,
        soft_max=8,
        options=READ_ONCE,
        description="Simulation steps per frame: more steps give smoother motion and cost more",
    )
    seed: IntProperty(
        name="Seed",
        default=0,
        min=0,
        options=READ_ONCE,
        description="Random seed: the same scene and seed always give the same fire",
    )
    max_glimmers: IntProperty(
        name="Max Glimmers",
        default=_FIRE.max_glimmers,
        min=0,
        max=10000000,
        soft_max=500000,
        options=READ_ONCE,
        description="Most glimmers alive at once; births beyond it are skipped (keeps memory bounded)",
    )

    # Where vortex particles are born: scene objects, so not part of the settings presets (domain.vortices).
    vortex_born_from: EnumProperty(
        name="Vortices Born From",
        items=VORTEX_BIRTH_ITEMS,
        default="EMITTERS",
        options=READ_ONCE,
        description="Where the vortex particles are born",
    )
    vortex_source_object: PointerProperty(
        name="Vortex Source",
        type=bpy.types.Object,
        poll=_poll_mesh,
        options=READ_ONCE,
        description="The mesh on whose surface vortex particles are born",
    )
    vortex_source_collection: PointerProperty(
        name="Vortex Collection",
        type=bpy.types.Collection,
        options=READ_ONCE,
        description="The collection whose meshes' surfaces vortex particles are born on",
    )

    # Which of the scene's objects act on the fire: scene objects, so not part of the settings presets.
    obstacle_collection: PointerProperty(
        name="Obstacle Collection",
        type=bpy.types.Collection,
        options=READ_ONCE,
        description="Only meshes with Collision physics in this collection are obstacles to the fire (empty: "
        "every mesh with Collision in the scene)",
    )
    effector_collection: PointerProperty(
        name="Effector Collection",
        type=bpy.types.Collection,
        options=READ_ONCE,
        description="Only force fields in this collection act on the fire (empty: every force field in the "
        "scene). Wind, Force, Vortex, Turbulence and Drag fields of Point, Line or Plane shape act",
    )
    field_weights: PointerProperty(type=FireFieldWeights)

    artist: PointerProperty(type=FireArtistControls)
    glimmers: PointerProperty(type=FireGlimmerSettings)
    field: PointerProperty(type=FireFieldSettings)
    vortices: PointerProperty(type=FireVortexSettings)
    size: PointerProperty(type=FireSizeSettings)
    puffing: PointerProperty(type=FirePuffSettings)
    density: PointerProperty(type=FireDensitySettings)
    smoke: PointerProperty(type=FireSmokeSettings)
    embers: PointerProperty(type=FireEmberSettings)
    lights: PointerProperty(type=FireLightSettings)
    preview: PointerProperty(type=FirePreviewSettings)

    cache_directory: StringProperty(
        name="Cache Folder",
        subtype="DIR_PATH",
        default="",
        options=BLEND_RELATIVE_PATH,
        description="Folder for the baked frames; each bake goes into a new bake_NNNN folder inside it. "
        "A path starting with // is relative to the saved .blend file",
    )
    light_collection: PointerProperty(
        name="Light Collection",
        type=bpy.types.Collection,
        options=READ_ONCE,
        description="The collection of point lights the bake keyframes (made by Quick Fire or the first bake)",
    )
    light_linking_collection: PointerProperty(
        name="Light Linking",
        type=bpy.types.Collection,
        options=READ_ONCE,
        description="Holds the domain, so the fire's lights light the set but not the fire itself",
    )
    embers_object: PointerProperty(
        name="Embers Object",
        type=bpy.types.Object,
        options=READ_ONCE,
        description="The point cloud object showing the baked embers (made by the bake; its Geometry Nodes read "
        "the frame's embers_####.csv)",
    )
    show_domain_box: BoolProperty(
        name="Show Domain Box", default=True, description="Draw the domain's box in the viewport"
    )

    # What the bake writes (bake.cache_options): read once when the bake starts.
    cache_precision: EnumProperty(
        name="Precision",
        items=CACHE_PRECISION_ITEMS,
        default=PRECISION_COMPACT,
        options=READ_ONCE,
        description="Bits per value in the frame files",
    )
    cache_grids: EnumProperty(
        name="Grids",
        items=CACHE_GRID_ITEMS,
        default=set(),
        options={"ENUM_FLAG"},
        description="Grids written besides the flame (young, glowing gas, which the material reads) and the smoke "
        "(the density grid, when the fire smokes)",
    )
    cache_clip: FloatProperty(
        name="Clip",
        default=_CACHE.clip,
        min=0,
        max=0.99,
        soft_max=0.1,
        precision=4,
        step=0.1,
        options=READ_ONCE,
        description="Voxels whose density is below this are left out of the frame files (empty space): smaller "
        "files. The default, 0.02, is where the fire material's colour starts; above it the fire's faint "
        "edges go",
    )
    state_files: EnumProperty(
        name="State Files",
        items=STATE_FILE_ITEMS,
        default=_CACHE.state_mode,
        options=READ_ONCE,
        description="Which frames keep the simulation's state on disk (Resume and render-farm parts continue from one)",
    )
    state_interval: IntProperty(
        name="Every",
        default=_CACHE.state_interval,
        min=1,
        max=100000,
        soft_max=100,
        options=READ_ONCE,
        description="Frames between two state files",
    )

    # Written by the bake; shown in the panel.
    bake_directory: StringProperty(
        name="Baked Frames",
        subtype="DIR_PATH",
        default="",
        options=BLEND_RELATIVE_PATH,
        description="Folder of the bake the domain shows",
    )
    baked_frame_start: IntProperty(name="Baked Start", default=0, options=READ_ONCE)
    baked_frame_end: IntProperty(name="Baked End", default=-1, options=READ_ONCE)
    baked_fire_scale: FloatProperty(
        name="Baked Fire Scale",
        default=1.0,
        min=1e-9,
        options={"HIDDEN"},
        description="How many times the reference fire the shown bake's fire is (Fire Size): its glimmers are "
        "that many times thicker, which the fire material and the lights' size follow",
    )
    baked_metres_per_unit: FloatProperty(
        name="Baked Unit Scale",
        default=0.0,
        min=0.0,
        options={"HIDDEN"},
        description="The scene's unit scale (metres per unit) the shown bake was made at (0: no bake shown)",
    )
    baked_shown_scale: FloatProperty(
        name="Shown Scale",
        default=1.0,
        min=1e-9,
        options={"HIDDEN"},
        description="How many times its files' size the shown bake is drawn, so that it keeps the size in metres "
        "it burned at (1 unless it was baked at another unit scale or on a domain of another size)",
    )
    baked_digest: StringProperty(
        name="Baked Settings",
        default="",
        options={"HIDDEN"},
        description="Digest of what the shown bake read from the scene (scene.bake_digest): when the scene's "
        "differs, the bake is outdated",
    )
    baked_grids: StringProperty(
        name="Baked Grids",
        default="",
        options={"HIDDEN"},
        description="The grids of the shown bake's last frame file, by their names in the file, comma-separated: "
        "when the scene reads one the bake lacks, the bake is outdated",
    )
    bake_identity: StringProperty(
        name="Bake Identity",
        default="",
        options={"HIDDEN"},
        description="Written into the domain's bake folders (bake.json), so they stay its own when it is renamed",
    )
    last_bake_number: IntProperty(
        name="Last Bake Number",
        default=0,
        min=0,
        options=READ_ONCE,
        description="Number of the newest bake folder: a new bake never reuses a folder name, because "
        "Blender caches volume files by path",
    )

    def frame_range(self, scene):
        if self.use_scene_frame_range:
            return scene.frame_start, scene.frame_end
        return self.frame_start, self.frame_end

    @property
    def has_bake(self) -> bool:
        return bool(self.bake_directory) and self.baked_frame_end >= self.baked_frame_start


# --------------------------------------------------------------------------------------------- emitter
EMISSION_ITEMS = (
    ("SURFACE", "Surface", "Glimmers are born on the mesh's surface"),
    ("VOLUME", "Volume", "Glimmers are born inside the closed mesh"),
    ("PARTICLES", "Particles", "Glimmers are born on the alive particles of the object's particle system"),
    (
        "POINTS",
        "Points",
        "Glimmers are born on the evaluated points: a point cloud's (Geometry Nodes), or the vertices",
    ),
)

PROPAGATION_3D_ITEMS = (
    ("NONE", "None", "Everything ignites at the ignition time"),
    ("GRADIENT", "Gradient", "Fire spreads along one of the object's local axes"),
    ("TEXTURE", "Texture", "A 3D texture says when each point ignites (black first)"),
)

AXIS_ITEMS = (
    ("POS_X", "+X", "Spreads from the object's -X side to its +X side"),
    ("POS_Y", "+Y", "Spreads from -Y to +Y"),
    ("POS_Z", "+Z", "Spreads from the bottom up"),
    ("NEG_X", "-X", "Spreads from +X to -X"),
    ("NEG_Y", "-Y", "Spreads from +Y to -Y"),
    ("NEG_Z", "-Z", "Spreads from the top down"),
)


SHOW_MAP_ITEMS = (
    ("NONE", "None", "Draw no map"),
    ("FUEL", "Fuel", "The fuel map: brighter points burn more, none where nothing burns"),
    ("PROPAGATION", "Propagation", "The propagation map: yellow ignites first, dark red last"),
)


# ------------------------------------------------------------------------------- fire that spreads
class FireSpreadSettings(bpy.types.PropertyGroup):
    """An emitter the fire spreads over by itself, from ignitions and from other emitters' flames (read once
    per bake: the flame front is computed when the bake starts)."""

    use_spread: BoolProperty(
        name="Spread",
        default=False,
        options=READ_ONCE,
        description="The fire spreads over this emitter by itself, from the Ignition Empties on it and from "
        "the flames of other emitters, and each point burns out after its Burn Time (instead of the "
        "Burn Duration). Its propagation map still delays it",
    )
    speed: FloatProperty(
        name="Spread Speed",
        default=core.spread.DEFAULT_SPREAD_SPEED,
        min=0,
        max=1e3 * UNIT_ROOM,
        soft_max=1,
        precision=3,
        unit="VELOCITY",
        options=READ_ONCE,
        description="How fast the flame front creeps sideways and over a floor (the fuel's: thin paper and "
        "cloth are fast, thick wood slow); up a wall it runs Upward Factor times faster, down slowest",
    )
    upward_factor: FloatProperty(
        name="Upward Factor",
        default=core.spread.DEFAULT_UPWARD_FACTOR,
        min=1,
        max=100,
        options=READ_ONCE,
        description="How many times faster the front climbs straight up a vertical surface than it creeps "
        "sideways (the flames heat the fuel above them: 10 to 100 in real fires)",
    )
    burn_time: FloatProperty(
        name="Burn Time",
        default=core.spread.DEFAULT_BURN_TIME,
        min=0.01,
        max=1e6,
        soft_max=60,
        unit="TIME_ABSOLUTE",
        options=READ_ONCE,
        description="How long a point burns once the front reaches it (times its fuel map's value): its "
        "flames grow, hold and die down, leaving char",
    )
    jump_distance: FloatProperty(
        name="Jump Distance",
        default=core.spread.DEFAULT_JUMP_DISTANCE,
        min=0,
        max=1e3 * UNIT_ROOM,
        soft_max=2,
        unit="LENGTH",
        options=READ_ONCE,
        description="How far to the side another emitter's flames reach this one to set it alight (above "
        "a burning point they reach as high as its flames). 0: it catches only from its ignitions",
    )
    max_speedup: FloatProperty(
        name="Max Speed-Up",
        default=1.0,
        min=1,
        max=100,
        soft_max=10,
        options=READ_ONCE,
        description="How many times faster the front may run as its flames grow: its speed rises with the "
        "distance it has run (doubled after the Growth Length) up to this many times the Spread Speed. "
        "1: it keeps its speed",
    )
    growth_length: FloatProperty(
        name="Growth Length",
        default=core.spread.DEFAULT_GROWTH_LENGTH,
        min=1e-4,
        max=1e3 * UNIT_ROOM,
        soft_max=2,
        unit="LENGTH",
        options=READ_ONCE,
        description="How far the front runs from where it caught before its speed has doubled (with Max "
        "Speed-Up above 1): short, a fire that takes hold at once; long, one that creeps a while first",
    )
    ignite_group: StringProperty(
        name="Ignite Group",
        default="",
        options=READ_ONCE,
        description="A vertex group whose vertices (weight 0.5 or more) catch at the emitter's Ignition Time, "
        "where the fire starts beside the Ignition Empties on it (empty: none)",
    )


def _show_ignition_radius(self, _context):
    obj = self.id_data
    if isinstance(obj, bpy.types.Object) and obj.type == "EMPTY":
        obj.empty_display_size = max(self.radius, 1e-3)


class FireIgnitionSettings(bpy.types.PropertyGroup):
    """An Empty that lights the spreading emitters it touches."""

    domain: PointerProperty(
        name="Domain",
        type=bpy.types.Object,
        poll=_poll_domain,
        options=READ_ONCE,
        description="The fire domain whose emitters this ignition lights",
    )
    lit_time: FloatProperty(
        name="Lit At",
        default=0.0,
        min=-1e6,
        max=1e6,
        soft_min=0,
        soft_max=30,
        unit="TIME_ABSOLUTE",
        description="When it lights the emitters it touches, in seconds from the bake's start (keyframable: "
        "it lights at the first moment the bake's time has reached Lit At while Lit is on)",
    )
    use_lit: BoolProperty(
        name="Lit",
        default=True,
        description="It lights the emitters it touches once the time reaches Lit At (keyframe it off, then on at "
        "the frame the fire should start; off all through the bake: it never lights)",
    )
    radius: FloatProperty(
        name="Radius",
        default=0.05,
        min=0,
        max=1e3 * UNIT_ROOM,
        soft_max=1,
        unit="LENGTH",
        update=_show_ignition_radius,
        options=READ_ONCE,
        description="It lights every spreading emitter's surface within this distance of its centre",
    )


class FireEmitterSettings(bpy.types.PropertyGroup):
    """A burning mesh: where, how much and when glimmers are born."""

    domain: PointerProperty(
        name="Domain",
        type=bpy.types.Object,
        poll=_poll_domain,
        options=READ_ONCE,
        description="The fire domain this emitter feeds",
    )
    emission: EnumProperty(name="Emit From", items=EMISSION_ITEMS, default="SURFACE", options=READ_ONCE)
    glimmer_rate: FloatProperty(
        name="Glimmers per m² and Second",
        default=DEFAULT_GLIMMER_RATE,
        min=0,
        max=1e12,
        soft_max=5000,
        description="Glimmers born each second on each square metre of this emitter's burning surface, in this "
        "fire as it is (times the domain's Flame Density). Quick Fire and Add › Fire set it for the fire's size; "
        "it stays as set when the emitter is scaled (a larger fire has larger glimmers: Match Fire Size sets "
        "the rate that keeps the look). Animate it to grow or starve the fire",
    )
    volume_glimmer_rate: FloatProperty(
        name="Glimmers per m³ and Second",
        default=DEFAULT_VOLUME_GLIMMER_RATE,
        min=0,
        max=1e12,
        soft_max=10000,
        description="Glimmers born each second in each cubic metre inside the mesh, in this fire as it is "
        "(times the domain's Flame Density)",
    )

    fuel_image: PointerProperty(
        name="Fuel Map",
        type=bpy.types.Image,
        options=READ_ONCE,
        description="Greyscale image through the UV map: how much each point burns (black never burns). An "
        "image sequence is read frame by frame",
    )
    propagation_image: PointerProperty(
        name="Propagation Map",
        type=bpy.types.Image,
        options=READ_ONCE,
        description="Greyscale image through the UV map: when each point ignites (black first, white "
        "after the propagation time). An image sequence is read frame by frame",
    )
    map_frame_start: IntProperty(
        name="Sequence Start",
        default=1,
        min=-1048574,
        max=1048574,
        options=READ_ONCE,
        description="Scene frame that shows the first image of a fuel or propagation image sequence",
    )
    map_cyclic: BoolProperty(
        name="Cyclic",
        default=False,
        options=READ_ONCE,
        description="Repeat an image sequence after its last image (off: hold the last image)",
    )
    uv_map: StringProperty(
        name="UV Map",
        default="",
        options=READ_ONCE,
        description="UV map the images are read through (empty: the active one)",
    )

    fuel_texture: PointerProperty(
        name="Fuel Texture",
        type=bpy.types.Texture,
        options=READ_ONCE,
        description="3D texture over the object's bounds: how much each point inside burns (none: all of it)",
    )
    propagation_mode: EnumProperty(name="Propagation", items=PROPAGATION_3D_ITEMS, default="NONE", options=READ_ONCE)
    propagation_texture: PointerProperty(
        name="Propagation Texture",
        type=bpy.types.Texture,
        options=READ_ONCE,
        description="3D texture over the object's bounds: when each point ignites (black first)",
    )
    propagation_axis: EnumProperty(name="Direction", items=AXIS_ITEMS, default="POS_Z", options=READ_ONCE)
    show_map: EnumProperty(
        name="Show in Viewport",
        items=SHOW_MAP_ITEMS,
        default="NONE",
        options=set(),
        description="Draw a 3D map in the viewport while the emitter is selected, as points over its bounds, "
        "sampled as the bake samples it",
    )

    propagation_time: FloatProperty(
        name="Propagation Time",
        default=2.0,
        min=0,
        max=1e6,
        soft_max=30,
        unit="TIME_ABSOLUTE",
        description="Time the fire takes to spread from black to white in the propagation map",
    )
    ignition_time: FloatProperty(
        name="Ignition Time",
        default=0.0,
        min=-1e6,
        max=1e6,
        soft_min=0,
        soft_max=30,
        unit="TIME_ABSOLUTE",
        description="When the first (black) points ignite, from the bake's start",
    )
    burn_duration: FloatProperty(
        name="Burn Duration",
        default=0.0,
        min=0,
        max=1e6,
        soft_max=30,
        unit="TIME_ABSOLUTE",
        description="How long a point burns once lit (0: until the end)",
    )
    fuel_strength: FloatProperty(
        name="Fuel Strength",
        default=1.0,
        min=0,
        max=1,
        subtype="FACTOR",
        description="How strongly the whole emitter burns (a fuel map laid evenly over it): animate it to let "
        "the fire die down or flare up",
    )
    vertex_maps: PointerProperty(type=FireVertexMapSettings, name="Fuel and Propagation from the Mesh")
    jet: PointerProperty(type=FireJetSettings, name="Jet")
    points: PointerProperty(type=FirePointSettings, name="Points")
    spread: PointerProperty(type=FireSpreadSettings)


# ------------------------------------------------------------------------------------------ flow primitive
def _show_radius(self, context):
    obj = self.id_data
    if isinstance(obj, bpy.types.Object) and obj.type == "EMPTY":
        obj.empty_display_size = self.radius


class FireFlowSettings(bpy.types.PropertyGroup):
    """A source, sink or vortex placed with an Empty (vortex axis: the Empty's local Z)."""

    domain: PointerProperty(
        name="Domain",
        type=bpy.types.Object,
        poll=_poll_domain,
        options=READ_ONCE,
        description="The fire domain this primitive acts in",
    )
    kind: EnumProperty(name="Type", items=FLOW_KIND_ITEMS, default="VORTEX", options=READ_ONCE)
    power: FloatProperty(
        name="Power",
        default=_PRIMITIVE.power,
        min=0,
        max=1e4 * UNIT_ROOM,
        soft_max=10,
        unit="VELOCITY",
        description="Gas speed at the centre (source, sink) or at the core's edge (vortex)",
    )
    radius: FloatProperty(
        name="Radius",
        default=_PRIMITIVE.radius,
        min=0.001 / UNIT_ROOM,
        max=1e5 * UNIT_ROOM,
        soft_max=10,
        unit="LENGTH",
        update=_show_radius,
        description="Radius of influence: no effect beyond it",
    )
    core_radius: FloatProperty(
        name="Core Radius",
        default=_PRIMITIVE.core_radius,
        min=0.001 / UNIT_ROOM,
        max=1e5 * UNIT_ROOM,
        soft_max=5,
        unit="LENGTH",
        description="Vortex: the gas turns as a solid inside this radius (must be smaller than the radius)",
    )
    falloff: FloatProperty(
        name="Falloff",
        default=_PRIMITIVE.falloff,
        min=0.001 / UNIT_ROOM,
        max=1e5 * UNIT_ROOM,
        soft_max=5,
        unit="LENGTH",
        description="Vortex: how quickly the swirl decays outside the core",
    )


# --------------------------------------------------------------------------------------------- object
def _role_changed(self, context):
    obj = self.id_data
    if self.role != "NONE" and not self.is_property_set("defaults_version"):
        self.defaults_version = versioning.DEFAULTS_VERSION  # made now: today's defaults (see versioning)
    if self.role == "DOMAIN":
        if not self.domain.cache_directory:
            self.domain.cache_directory = default_cache_directory(obj.name)
    if self.role in {"DOMAIN", "FLOW"} and not self.defaults_in_scene_units:
        # The defaults are the engine's, in metres: the object's first role gets them in the scene's units.
        SceneUnits.of(context.scene).group_to_scene(self.domain if self.role == "DOMAIN" else self.flow)
        self.defaults_in_scene_units = True


class FireObjectSettings(bpy.types.PropertyGroup):
    role: EnumProperty(
        name="Fire Type",
        items=ROLE_ITEMS,
        default="NONE",
        update=_role_changed,
        options=READ_ONCE,
        description="What this object is to the fire",
    )
    domain: PointerProperty(type=FireDomainSettings)
    emitter: PointerProperty(type=FireEmitterSettings)
    flow: PointerProperty(type=FireFlowSettings)
    ignition: PointerProperty(type=FireIgnitionSettings)
    defaults_in_scene_units: BoolProperty(
        name="Defaults in Scene Units",
        default=False,
        options={"HIDDEN"},
        description="The domain's or flow primitive's default lengths and speeds were turned into the scene's "
        "units when it got its role",
    )
    defaults_version: IntProperty(
        name="Defaults Version",
        default=0,
        min=0,
        options={"HIDDEN"},
        description="The add-on's defaults this object was made with (0: before versions were kept); a file "
        "loaded gives an older object its old defaults back where it never set them",
    )


classes = (
    FireGlimmerSettings,
    FireFieldSettings,
    FireVortexSettings,
    FireSizeSettings,
    FirePuffSettings,
    FireDensitySettings,
    FireSmokeSettings,
    FireEmberSettings,
    FireLightSettings,
    FireFieldWeights,
    FirePreviewSettings,
    FireArtistControls,
    FireDomainSettings,
    FireVertexMapSettings,
    FireJetSettings,
    FirePointSettings,
    FireSpreadSettings,
    FireIgnitionSettings,
    FireEmitterSettings,
    FireFlowSettings,
    FireObjectSettings,
)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Object.fire = PointerProperty(type=FireObjectSettings, name="Fire")


def unregister():
    del bpy.types.Object.fire
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
