"""Char on the surfaces a spreading fire burnt: what the bake writes on each spreading emitter's mesh, and the
shipped node groups that show it.

The bake writes two point attributes (``write_char``): ``fire_ignition_time``, the scene time in seconds
(frame / fps, as Geometry Nodes' Scene Time counts it) when the flame front reached the vertex (NEVER where
it never does), and ``fire_burn_time``, how long it burns. A Geometry Nodes modifier, "Fire Char" (the group
``CHAR_GEOMETRY_GROUP``), turns them into ``fire_burnt`` at the frame shown:

    burnt = clamp((scene time − fire_ignition_time) / fire_burn_time, 0, 1)    0 unburnt … 1 burnt out,

so it follows the timeline at render time and in the viewport, with no keyframes and no driver (Scene Time
is a Geometry Nodes node in 4.5 and 5.2; shaders have none). The shader group ``CHAR_SHADER_GROUP`` reads
``fire_burnt``: its Color is the surface's own colour blackening to char as the point burns (black from
half its burn time), its Emission the glow of the front (strongest just after the point caught, dying as it
burns out). The emitter's material gets it between its colour and its
Principled BSDF (``add_char_to_material``), or a material of its own when it has none.
"""

import bpy
import numpy as np

IGNITION_ATTRIBUTE = "fire_ignition_time"
BURN_ATTRIBUTE = "fire_burn_time"
BURNT_ATTRIBUTE = "fire_burnt"
CHAR_GEOMETRY_GROUP = "Fire Char"
CHAR_SHADER_GROUP = "Fire Char Surface"
CHAR_MODIFIER = "Fire Char"
CHAR_NODE = "Fire Char"
NEVER = 1e9
"""Scene seconds written for a vertex the front never reaches (a finite number a shader can subtract)."""
CHAR_COLOUR = (0.015, 0.012, 0.01, 1.0)
GLOW_COLOUR = (1.0, 0.22, 0.03, 1.0)
GLOW_STRENGTH = 6.0


def write_char(obj, arrival, burn_time: float, seconds_before_start: float) -> bool:
    """Write the char attributes on ``obj``'s mesh for the front's ``arrival`` (simulation seconds per
    evaluated vertex) and give it the "Fire Char" modifier. False (nothing written) when the evaluated mesh
    has other vertices than the mesh itself (a modifier adds or removes some)."""
    mesh = obj.data
    if len(mesh.vertices) != len(arrival):
        return False
    times = np.where(np.isfinite(arrival), np.asarray(arrival, float) + seconds_before_start, NEVER)
    for name, values in ((IGNITION_ATTRIBUTE, times), (BURN_ATTRIBUTE, np.full(len(times), float(burn_time)))):
        attribute = mesh.attributes.get(name)
        if attribute is None or attribute.domain != "POINT" or attribute.data_type != "FLOAT":
            if attribute is not None:
                mesh.attributes.remove(attribute)
            attribute = mesh.attributes.new(name, "FLOAT", "POINT")
        attribute.data.foreach_set("value", values.astype(np.float32))
    mesh.update()
    modifier = obj.modifiers.get(CHAR_MODIFIER)
    if modifier is None:
        modifier = obj.modifiers.new(CHAR_MODIFIER, "NODES")
    modifier.node_group = char_geometry_group()
    return True


def _socket(tree, name, in_out, socket_type):
    return tree.interface.new_socket(name, in_out=in_out, socket_type=socket_type)


def char_geometry_group():
    """The Geometry Nodes group that stores ``fire_burnt`` at the frame shown (made once per file)."""
    group = bpy.data.node_groups.get(CHAR_GEOMETRY_GROUP)
    if group is not None and group.bl_idname == "GeometryNodeTree":
        return group
    group = bpy.data.node_groups.new(CHAR_GEOMETRY_GROUP, "GeometryNodeTree")
    _socket(group, "Geometry", "INPUT", "NodeSocketGeometry")
    _socket(group, "Geometry", "OUTPUT", "NodeSocketGeometry")
    nodes, links = group.nodes, group.links
    given, out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    time = nodes.new("GeometryNodeInputSceneTime")
    ignite = nodes.new("GeometryNodeInputNamedAttribute")
    ignite.data_type = "FLOAT"
    ignite.inputs["Name"].default_value = IGNITION_ATTRIBUTE
    burn = nodes.new("GeometryNodeInputNamedAttribute")
    burn.data_type = "FLOAT"
    burn.inputs["Name"].default_value = BURN_ATTRIBUTE
    since = nodes.new("ShaderNodeMath")
    since.operation = "SUBTRACT"
    share = nodes.new("ShaderNodeMath")
    share.operation = "DIVIDE"
    share.use_clamp = True
    store = nodes.new("GeometryNodeStoreNamedAttribute")
    store.data_type = "FLOAT"
    store.domain = "POINT"
    store.inputs["Name"].default_value = BURNT_ATTRIBUTE
    links.new(time.outputs["Seconds"], since.inputs[0])
    links.new(ignite.outputs["Attribute"], since.inputs[1])
    links.new(since.outputs[0], share.inputs[0])
    links.new(burn.outputs["Attribute"], share.inputs[1])
    links.new(given.outputs[0], store.inputs["Geometry"])
    links.new(share.outputs[0], _value_input(store))
    links.new(store.outputs["Geometry"], out.inputs[0])
    for x, node in enumerate((given, time, ignite, since, share, store, out)):
        node.location = (200 * x, 0)
    return group


def _value_input(store):
    """Store Named Attribute's value socket for its float type (one socket per type in older Blenders)."""
    for socket in store.inputs:
        if socket.name == "Value" and socket.enabled and socket.type == "VALUE":
            return socket
    return store.inputs["Value"]


def char_shader_group():
    """The shader group: Color (the surface's, blackening as it burns) and Emission (the front's glow) from
    ``fire_burnt`` (made once per file)."""
    group = bpy.data.node_groups.get(CHAR_SHADER_GROUP)
    if group is not None and group.bl_idname == "ShaderNodeTree":
        return group
    group = bpy.data.node_groups.new(CHAR_SHADER_GROUP, "ShaderNodeTree")
    base = _socket(group, "Color", "INPUT", "NodeSocketColor")
    base.default_value = (0.45, 0.3, 0.18, 1.0)
    _socket(group, "Color", "OUTPUT", "NodeSocketColor")
    _socket(group, "Emission", "OUTPUT", "NodeSocketColor")
    _socket(group, "Burnt", "OUTPUT", "NodeSocketFloat")
    nodes, links = group.nodes, group.links
    given, out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    burnt = nodes.new("ShaderNodeAttribute")
    burnt.attribute_type = "GEOMETRY"
    burnt.attribute_name = BURNT_ATTRIBUTE

    def math(operation, a, b, clamp=False):
        node = nodes.new("ShaderNodeMath")
        node.operation = operation
        node.use_clamp = clamp
        for index, value in enumerate((a, b)):
            if isinstance(value, float):
                node.inputs[index].default_value = value
            else:
                links.new(value, node.inputs[index])
        return node.outputs[0]

    b = burnt.outputs["Fac"]
    charred = math("MULTIPLY", b, 2.0, clamp=True)  # black from half the burn time
    mix = nodes.new("ShaderNodeMix")
    mix.data_type = "RGBA"
    factor, first, second, mixed = _colour_mix_sockets(mix)
    links.new(charred, factor)
    links.new(given.outputs["Color"], first)
    second.default_value = CHAR_COLOUR
    # The glow: up within the first tenth of the burn, then (1 − burnt)² down to nothing.
    rising = math("MULTIPLY", b, 10.0, clamp=True)
    left = math("SUBTRACT", 1.0, b, clamp=True)
    fading = math("MULTIPLY", left, left)
    glow = math("MULTIPLY", math("MULTIPLY", rising, fading), GLOW_STRENGTH)
    emission = nodes.new("ShaderNodeMix")
    emission.data_type = "RGBA"
    emission.blend_type = "MULTIPLY"
    factor, first, second, glowing = _colour_mix_sockets(emission)
    factor.default_value = 1.0
    first.default_value = GLOW_COLOUR
    scale = nodes.new("ShaderNodeCombineXYZ")
    for axis in range(3):
        links.new(glow, scale.inputs[axis])
    links.new(scale.outputs[0], second)
    links.new(mixed, out.inputs["Color"])
    links.new(glowing, out.inputs["Emission"])
    links.new(b, out.inputs["Burnt"])
    return group


def _colour_mix_sockets(node):
    """A colour Mix node's Factor, A, B and Result sockets (it has one of each per data type)."""
    factor = next(x for x in node.inputs if x.name == "Factor" and x.type == "VALUE")
    a, b = (next(x for x in node.inputs if x.name == name and x.type == "RGBA") for name in ("A", "B"))
    result = next(x for x in node.outputs if x.type == "RGBA")
    return factor, a, b, result


def write_bake_char(emitter_objects, sources, seconds_before_start: float) -> list:
    """Char attributes, modifier and material on every emitter whose source spreads fire (``sources`` in the
    emitters' order); the names of those whose mesh has other vertices than the evaluated one (no char)."""
    skipped = []
    for obj, source in zip(emitter_objects, sources):
        burn = getattr(source, "burn", None)
        if burn is None:
            continue
        if write_char(obj, burn.arrival, burn.burn_time, seconds_before_start):
            add_char_to_material(obj)
        else:
            skipped.append(obj.name)
    return skipped


def add_char_to_material(obj):
    """Put the char group on ``obj``'s first material, between its Principled BSDF's Base Color (what fed it,
    or its value) and the BSDF, its Emission into Emission Color (strength 1); a material of its own, made
    here, when it has none. Returns the material."""
    material = obj.active_material
    if material is None:
        material = bpy.data.materials.new(f"{obj.name} Char")
        obj.data.materials.append(material)
    if bpy.app.version < (5, 0, 0):  # always on from 5.0
        material.use_nodes = True
    tree = material.node_tree
    if CHAR_NODE in tree.nodes:
        return material
    bsdf = next((n for n in tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled"), None)
    if bsdf is None:
        return material
    node = tree.nodes.new("ShaderNodeGroup")
    node.name = node.label = CHAR_NODE
    node.node_tree = char_shader_group()
    node.location = (bsdf.location.x - 250, bsdf.location.y)
    base = bsdf.inputs["Base Color"]
    if base.is_linked:
        tree.links.new(base.links[0].from_socket, node.inputs["Color"])
    else:
        node.inputs["Color"].default_value = base.default_value
    tree.links.new(node.outputs["Color"], base)
    tree.links.new(node.outputs["Emission"], bsdf.inputs["Emission Color"])
    bsdf.inputs["Emission Strength"].default_value = 1.0
    return material
