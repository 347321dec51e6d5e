"""The domain's fire material: the paper's look as an editable node tree (Cycles, and EEVEE where it can).

    flame grid ─── Map Range "Fire Threshold" (crisp contours) ─┬─ Color Ramp "Fire Colour" ─ emission colour
                                                                ├─ × "Fire Brightness" ─ emission strength
                                                                └─ × "Fire Density" ─ density (absorbs, scatters)
    temperature grid (Kelvin) ─ Principled Volume's Temperature Attribute (blackbody, off by default)

Red where the fire is thin, orange to yellow where it is dense; nothing below the threshold. Principled
Volume's emission is not scaled by density, so the strength comes from the thresholded density itself.
Scattering is isotropic (anisotropy 0). Artists edit the ramp and the named nodes; the panel shows them.
"""

import bpy

MATERIAL_NAME = "Fire"
THRESHOLD_NODE = "Fire Threshold"
COLOUR_NODE = "Fire Colour"
BRIGHTNESS_NODE = "Fire Brightness"
DENSITY_NODE = "Fire Density"
VOLUME_NODE = "Fire Volume"

# Colour ramp stops: (position, RGBA). Deep red at the threshold, yellow where the fire is densest.
COLOUR_STOPS = (
    (0.0, (0.35, 0.015, 0.0, 1.0)),
    (0.3, (1.0, 0.12, 0.01, 1.0)),
    (0.65, (1.0, 0.42, 0.04, 1.0)),
    (1.0, (1.0, 0.82, 0.32, 1.0)),
)


def _grid_location(x, y):
    return (x * 220.0, y * -180.0)


def new_fire_material(name: str = MATERIAL_NAME):
    """A new material with the fire node tree."""
    mat = bpy.data.materials.new(name)
    if bpy.app.version < (5, 0, 0):  # 5.x always has nodes and warns when use_nodes is set
        mat.use_nodes = True
    tree = mat.node_tree
    nodes, links = tree.nodes, tree.links
    nodes.clear()

    density = nodes.new("ShaderNodeAttribute")
    density.name = density.label = "Density Grid"
    density.attribute_name = "flame"  # the fire (the file's "density" is smoke, as in Blender's caches)
    density.location = _grid_location(0, 0)

    threshold = nodes.new("ShaderNodeMapRange")
    threshold.name = threshold.label = THRESHOLD_NODE
    threshold.clamp = True
    threshold.inputs["From Min"].default_value = 0.04
    threshold.inputs["From Max"].default_value = 0.6
    threshold.location = _grid_location(1, 0)

    ramp = nodes.new("ShaderNodeValToRGB")
    ramp.name = ramp.label = COLOUR_NODE
    ramp.location = _grid_location(2, -0.6)
    elements = ramp.color_ramp.elements
    while len(elements) > 1:
        elements.remove(elements[-1])
    elements[0].position, elements[0].color = COLOUR_STOPS[0]
    for position, colour in COLOUR_STOPS[1:]:
        elements.new(position).color = colour
    ramp.color_ramp.interpolation = "LINEAR"

    brightness = nodes.new("ShaderNodeMath")
    brightness.name = brightness.label = BRIGHTNESS_NODE
    brightness.operation = "MULTIPLY"
    # Under AgX (Blender's default view) a brighter core burns out to white instead of orange-yellow.
    brightness.inputs[1].default_value = 15.0
    brightness.location = _grid_location(2, 0.6)

    opacity = nodes.new("ShaderNodeMath")
    opacity.name = opacity.label = DENSITY_NODE
    opacity.operation = "MULTIPLY"
    opacity.inputs[1].default_value = 6.0
    opacity.location = _grid_location(2, 1.4)

    volume = nodes.new("ShaderNodeVolumePrincipled")
    volume.name = VOLUME_NODE
    volume.location = _grid_location(3.2, 0)
    volume.inputs["Density Attribute"].default_value = ""  # density comes through the threshold instead
    volume.inputs["Color"].default_value = (1.0, 0.45, 0.12, 1.0)
    volume.inputs["Absorption Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    volume.inputs["Anisotropy"].default_value = 0.0
    volume.inputs["Temperature Attribute"].default_value = "temperature"
    volume.inputs["Temperature"].default_value = 1.0  # Kelvin come from the grid (Cycles multiplies the two)
    volume.inputs["Blackbody Intensity"].default_value = 0.0

    output = nodes.new("ShaderNodeOutputMaterial")
    output.location = _grid_location(4.4, 0)

    links.new(density.outputs["Fac"], threshold.inputs["Value"])
    links.new(threshold.outputs["Result"], ramp.inputs["Fac"])
    links.new(threshold.outputs["Result"], brightness.inputs[0])
    links.new(threshold.outputs["Result"], opacity.inputs[0])
    links.new(ramp.outputs["Color"], volume.inputs["Emission Color"])
    links.new(brightness.outputs["Value"], volume.inputs["Emission Strength"])
    links.new(opacity.outputs["Value"], volume.inputs["Density"])
    links.new(volume.outputs["Volume"], output.inputs["Volume"])
    return mat


def domain_material(domain_obj):
    """The domain's first material, or None."""
    materials = domain_obj.data.materials
    return next((m for m in materials if m is not None), None)


def ensure_fire_material(domain_obj):
    """Give the domain a fire material unless it already has a material."""
    mat = domain_material(domain_obj)
    if mat is None:
        mat = new_fire_material(MATERIAL_NAME)
        domain_obj.data.materials.append(mat)
    return mat


def look_nodes(mat) -> dict:
    """The named nodes of a fire material that are still there (artists may have removed some)."""
    if mat is None or mat.node_tree is None:
        return {}
    nodes = mat.node_tree.nodes
    names = (THRESHOLD_NODE, COLOUR_NODE, BRIGHTNESS_NODE, DENSITY_NODE, VOLUME_NODE)
    return {name: nodes[name] for name in names if name in nodes}
