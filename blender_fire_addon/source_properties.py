"""An emitter's settings for the Blender ways of shaping a fire besides its images and textures: fuel and
propagation from a vertex group or a mesh attribute (weight paint, Vertex Weight modifiers, Geometry Nodes),
and its jet (initial velocity, as Mantaflow's flow objects have). Hooked into the emitter's settings
(``properties.FireEmitterSettings``) by one PointerProperty each."""

import bpy
from bpy.props import EnumProperty, FloatProperty, FloatVectorProperty, StringProperty

READ_ONCE = set()  # read once when a bake starts: not animatable (the values they name are read every step)

VERTEX_MAP_ITEMS = (
    ("NONE", "None", "Not from the mesh", 0),
    (
        "VERTEX_GROUP",
        "Vertex Group",
        "The weights of a vertex group (weight paint; Vertex Weight modifiers animate them)",
        1,
    ),
    (
        "ATTRIBUTE",
        "Attribute",
        "A float, integer, boolean or colour attribute of the evaluated mesh (a colour by its luminance), "
        "e.g. one Geometry Nodes stores",
        2,
    ),
)


class FireVertexMapSettings(bpy.types.PropertyGroup):
    """A surface emitter's fuel and propagation read from its evaluated mesh at every step."""

    fuel_from: EnumProperty(
        name="Fuel From",
        items=VERTEX_MAP_ITEMS,
        default="NONE",
        options=READ_ONCE,
        description="Where on the mesh it burns, beside the fuel map: 0 never burns, 1 burns fully",
    )
    fuel_name: StringProperty(
        name="Fuel Weights",
        default="",
        options=READ_ONCE,
        description="The vertex group or attribute whose values are the fuel",
    )
    propagation_from: EnumProperty(
        name="Propagation From",
        items=VERTEX_MAP_ITEMS,
        default="NONE",
        options=READ_ONCE,
        description="When each point ignites, beside the propagation map: 0 at the ignition time, 1 after the "
        "propagation time",
    )
    propagation_name: StringProperty(
        name="Propagation Weights",
        default="",
        options=READ_ONCE,
        description="The vertex group or attribute whose values delay the ignition",
    )


JET_SPACE_ITEMS = (
    ("OBJECT", "Object", "The vector turns with the emitter (its local axes)", 0),
    ("WORLD", "World", "The vector is along the world's axes, however the emitter turns", 1),
)


class FireJetSettings(bpy.types.PropertyGroup):
    """Gas leaving the emitter with a velocity of its own, then following the air (core.jets); animatable."""

    normal_speed: FloatProperty(
        name="Along Normal",
        default=0.0,
        soft_min=-20,
        soft_max=20,
        min=-1e4,
        max=1e4,
        unit="VELOCITY",
        description="Speed the gas leaves the surface at along its normal (negative: into it); a surface "
        "emitter only. Mantaflow's Initial Velocity Normal",
    )
    motion_factor: FloatProperty(
        name="Emitter Motion",
        default=0.0,
        soft_min=-2,
        soft_max=2,
        min=-100,
        max=100,
        description="Share of the emitter's own velocity the gas leaves with (1: thrown along with it, so its "
        "flames trail less). Mantaflow's Initial Velocity Source",
    )
    velocity: FloatVectorProperty(
        name="Velocity",
        size=3,
        default=(0.0, 0.0, 0.0),
        soft_min=-20,
        soft_max=20,
        min=-1e4,
        max=1e4,
        subtype="VELOCITY",
        unit="VELOCITY",
        description="A velocity every point of the emitter gives its gas, in the emitter's or the world's axes",
    )
    space: EnumProperty(
        name="Space",
        items=JET_SPACE_ITEMS,
        default="OBJECT",
        options=READ_ONCE,
        description="Whose axes the velocity is along",
    )


class FirePointSettings(bpy.types.PropertyGroup):
    """An emitter whose fire is born on points: its particle system's alive particles, or its evaluated points
    (a point cloud's, e.g. Geometry Nodes', or a mesh's vertices), each a small burning ball."""

    particle_system: StringProperty(
        name="Particle System",
        default="",
        options=READ_ONCE,
        description="The emitter particle system whose alive particles burn (empty: the object's first)",
    )
    size_scale: FloatProperty(
        name="Size Scale",
        default=1.0,
        min=0.0,
        max=1e4,
        soft_max=10,
        description="Each point's burning ball is its size (a particle's Size, a point's radius) times this",
    )
    radius: FloatProperty(
        name="Point Radius",
        default=0.05,
        min=0.0,
        max=1e5,
        soft_max=1,
        unit="LENGTH",
        description="Radius of the burning ball round points that have no radius of their own (a mesh's "
        "vertices), before the Size Scale",
    )


classes = (FireVertexMapSettings, FireJetSettings, FirePointSettings)
