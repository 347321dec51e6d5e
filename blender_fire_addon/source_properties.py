"""An emitter's settings for the Blender ways of shaping a fire besides its images and textures: fuel and
propagation from a vertex group or a mesh attribute (weight paint, Vertex Weight modifiers, Geometry Nodes).
Hooked into the emitter's settings (``properties.FireEmitterSettings``) by one PointerProperty each."""

import bpy
from bpy.props import EnumProperty, StringProperty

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


classes = (FireVertexMapSettings,)
