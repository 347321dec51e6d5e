"""The domain's Embers object: a point cloud made by Geometry Nodes from the frame's ``embers_####.csv``.

The object ("<domain> Embers", an empty mesh) is parented to the domain with no offset: the files are in the
domain's space, as its VDB files are (bake/ember_points.py), so the embers fly where the fire burned. Its
Geometry Nodes modifier runs the node group ``Glimmer Embers`` (shared by every domain; each modifier says
its bake folder and frames):

    Scene Time frame ─ floor ─ clamped to First…Last ─ Format String "{folder}/embers_{frame:04}.csv"
        ─ Import CSV ─ Switch (only inside First…Last) ─ Set Position (x, y, z) ─ Store "velocity" (vx, vy, vz)
        ─ Store "ember_temperature" (temperature) ─ Set Point Radius (size) ─ Set Material "Glimmer Ember" ─ output

Every column stays as a point attribute (``age``, ``temperature``, ``size`` …); ``velocity`` (domain units per
second) is what motion blur reads. A material reads the temperature as ``ember_temperature``: Cycles' Attribute
node takes the names of volume grids (``temperature``, ``heat``, ``density``, ``flame``, ``color``) for those
grids only, and finds nothing on points or meshes. To instance sparks, add an Instance on Points after the node group's
nodes (or replace the modifier's group with a copy of one's own): the attributes travel with the points.

The material "Glimmer Ember" glows with the blackbody colour of the ember's temperature (Attribute node),
brighter the hotter ("Ember Brightness" × ((T − 600 K) / 1000 K)², so cool embers go dark), over a dark
diffuse surface, in Cycles and EEVEE.
"""

import bpy

NODE_GROUP_NAME = "Glimmer Embers"
MATERIAL_NAME = "Glimmer Ember"
MODIFIER_NAME = "Glimmer Embers"
BRIGHTNESS_NODE = "Ember Brightness"
FOLDER_INPUT, FIRST_INPUT, LAST_INPUT = "Folder", "First Frame", "Last Frame"
SHADER_TEMPERATURE = "ember_temperature"
"""The temperature's name for materials: Cycles' Attribute node takes ``temperature`` for the volume grid."""
GLOW_START, GLOW_SPAN = 600.0, 1000.0
"""Kelvin where an ember starts to glow, and above that where it glows at the full brightness."""


def _node(tree, kind, location, **settings):
    node = tree.nodes.new(kind)
    node.location = location
    for name, value in settings.items():
        setattr(node, name, value)
    return node


def ember_material():
    material = bpy.data.materials.get(MATERIAL_NAME)
    if material is not None:
        return material
    material = bpy.data.materials.new(MATERIAL_NAME)
    if bpy.app.version < (5, 0, 0):  # 5.x always has nodes and warns when use_nodes is set
        material.use_nodes = True
    tree = material.node_tree
    tree.nodes.clear()
    link = tree.links.new
    attribute = _node(
        tree, "ShaderNodeAttribute", (-800, 0), attribute_type="GEOMETRY", attribute_name=SHADER_TEMPERATURE
    )
    blackbody = _node(tree, "ShaderNodeBlackbody", (-500, 150))
    link(attribute.outputs["Fac"], blackbody.inputs["Temperature"])
    glow = _node(tree, "ShaderNodeMapRange", (-500, -100), clamp=True)
    glow.inputs["From Min"].default_value = GLOW_START
    glow.inputs["From Max"].default_value = GLOW_START + GLOW_SPAN
    link(attribute.outputs["Fac"], glow.inputs["Value"])
    square = _node(tree, "ShaderNodeMath", (-300, -100), operation="POWER")
    square.inputs[1].default_value = 2.0
    link(glow.outputs["Result"], square.inputs[0])
    brightness = _node(
        tree, "ShaderNodeMath", (-100, -100), operation="MULTIPLY", name=BRIGHTNESS_NODE, label=BRIGHTNESS_NODE
    )
    brightness.inputs[1].default_value = 120.0
    link(square.outputs[0], brightness.inputs[0])
    emission = _node(tree, "ShaderNodeEmission", (100, 100))
    link(blackbody.outputs["Color"], emission.inputs["Color"])
    link(brightness.outputs[0], emission.inputs["Strength"])
    surface = _node(tree, "ShaderNodeBsdfDiffuse", (100, -100))
    surface.inputs["Color"].default_value = (0.02, 0.018, 0.016, 1.0)  # ash
    add = _node(tree, "ShaderNodeAddShader", (300, 0))
    link(emission.outputs[0], add.inputs[0])
    link(surface.outputs[0], add.inputs[1])
    output = _node(tree, "ShaderNodeOutputMaterial", (500, 0))
    link(add.outputs[0], output.inputs["Surface"])
    return material


def _attribute(tree, name, location):
    node = _node(tree, "GeometryNodeInputNamedAttribute", location, data_type="FLOAT")
    node.inputs["Name"].default_value = name
    return node


def _xyz(tree, names, location):
    combine = _node(tree, "ShaderNodeCombineXYZ", location)
    for i, name in enumerate(names):
        tree.links.new(
            _attribute(tree, name, (location[0] - 200, location[1] + 120 - 120 * i)).outputs["Attribute"],
            combine.inputs[i],
        )
    return combine


def geometry_node_group(name, inputs, add_nodes):
    """The file's Geometry Nodes group ``name``, else a new one: a Geometry input, then ``inputs`` (each
    (name, socket type, {socket attribute: value})), a Geometry output, and the nodes ``add_nodes(tree)`` adds."""
    tree = bpy.data.node_groups.get(name)
    if tree is not None:
        return tree
    tree = bpy.data.node_groups.new(name, "GeometryNodeTree")
    face = tree.interface
    face.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    for input_name, socket_type, values in inputs:
        socket = face.new_socket(input_name, in_out="INPUT", socket_type=socket_type)
        for attribute, value in values.items():
            setattr(socket, attribute, value)
    face.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    add_nodes(tree)
    return tree


def ember_node_group():
    return geometry_node_group(
        NODE_GROUP_NAME,
        (
            (FOLDER_INPUT, "NodeSocketString", {}),
            (FIRST_INPUT, "NodeSocketInt", {"default_value": 1}),
            (LAST_INPUT, "NodeSocketInt", {"default_value": 1}),
        ),
        _add_ember_nodes,
    )


def _add_ember_nodes(tree):
    link = tree.links.new
    group_in = _node(tree, "NodeGroupInput", (-1400, 0))
    time = _node(tree, "GeometryNodeInputSceneTime", (-1400, 300))
    frame = _node(tree, "ShaderNodeMath", (-1200, 300), operation="FLOOR")  # subframes (motion blur) read the frame
    link(time.outputs["Frame"], frame.inputs[0])
    low = _node(tree, "ShaderNodeMath", (-1000, 300), operation="MAXIMUM")
    link(frame.outputs[0], low.inputs[0])
    link(group_in.outputs[FIRST_INPUT], low.inputs[1])
    clamped = _node(tree, "ShaderNodeMath", (-800, 300), operation="MINIMUM")
    link(low.outputs[0], clamped.inputs[0])
    link(group_in.outputs[LAST_INPUT], clamped.inputs[1])
    inside = _node(tree, "FunctionNodeCompare", (-800, 500), data_type="FLOAT", operation="EQUAL")
    inside.inputs["Epsilon"].default_value = 0.0
    link(frame.outputs[0], inside.inputs["A"])
    link(clamped.outputs[0], inside.inputs["B"])
    path = _node(tree, "FunctionNodeFormatString", (-600, 200))
    path.format_items.new("STRING", "folder")
    path.format_items.new("FLOAT", "frame")
    path.inputs["Format"].default_value = "{folder}/embers_{frame:04}.csv"
    link(group_in.outputs[FOLDER_INPUT], path.inputs["folder"])
    link(clamped.outputs[0], path.inputs["frame"])
    read = _node(tree, "GeometryNodeImportCSV", (-400, 200))
    link(path.outputs["String"], read.inputs["Path"])
    shown = _node(tree, "GeometryNodeSwitch", (-200, 200), input_type="GEOMETRY")
    link(inside.outputs["Result"], shown.inputs["Switch"])
    link(read.outputs[0], shown.inputs["True"])
    place = _node(tree, "GeometryNodeSetPosition", (200, 200))
    link(shown.outputs[0], place.inputs["Geometry"])
    link(_xyz(tree, ("x", "y", "z"), (0, -100)).outputs[0], place.inputs["Position"])
    velocity = _node(tree, "GeometryNodeStoreNamedAttribute", (400, 200), data_type="FLOAT_VECTOR", domain="POINT")
    velocity.inputs["Name"].default_value = "velocity"
    link(place.outputs[0], velocity.inputs["Geometry"])
    link(_xyz(tree, ("vx", "vy", "vz"), (200, -300)).outputs[0], velocity.inputs["Value"])
    # Cycles reads the volume grid names (temperature, heat, density, flame …) only from volumes: the material
    # reads the temperature under a name of its own.
    glow = _node(tree, "GeometryNodeStoreNamedAttribute", (600, 0), data_type="FLOAT", domain="POINT")
    glow.inputs["Name"].default_value = SHADER_TEMPERATURE
    link(velocity.outputs[0], glow.inputs["Geometry"])
    link(_attribute(tree, "temperature", (400, -250)).outputs["Attribute"], glow.inputs["Value"])
    radius = _node(tree, "GeometryNodeSetPointRadius", (800, 200))
    link(glow.outputs[0], radius.inputs["Points"])
    link(_attribute(tree, "size", (600, -100)).outputs["Attribute"], radius.inputs["Radius"])
    material = _node(tree, "GeometryNodeSetMaterial", (1000, 200))
    material.inputs["Material"].default_value = ember_material()
    link(radius.outputs[0], material.inputs["Geometry"])
    group_out = _node(tree, "NodeGroupOutput", (1200, 200))
    link(material.outputs[0], group_out.inputs[0])


def _input_id(tree, name):
    return next(
        item.identifier
        for item in tree.interface.items_tree
        if item.item_type == "SOCKET" and item.in_out == "INPUT" and item.name == name
    )


def set_input(modifier, name: str, value):
    """Set the Geometry Nodes modifier's input ``name`` (5.x keeps inputs under ``properties.inputs``, 4.x as the
    modifier's ID properties)."""
    identifier = _input_id(modifier.node_group, name)
    properties = getattr(modifier, "properties", None)
    if properties is not None and hasattr(properties, "inputs"):
        getattr(properties.inputs, identifier).value = value
    else:
        modifier[identifier] = value


def input_value(modifier, name: str):
    identifier = _input_id(modifier.node_group, name)
    properties = getattr(modifier, "properties", None)
    if properties is not None and hasattr(properties, "inputs"):
        return getattr(properties.inputs, identifier).value
    return modifier[identifier]


def _folder_input(stored_folder: str) -> str:
    return stored_folder.rstrip("/\\") or stored_folder


def show_embers(scene, domain, stored_folder: str, first: int, last: int):
    """Make (or update) the domain's Embers object to play the bake's ember files ``first`` … ``last`` in
    ``stored_folder`` (as the .blend keeps it: "//" paths are read relative to it)."""
    settings = domain.fire.domain
    obj = settings.embers_object
    if obj is None:
        obj = bpy.data.objects.new(f"{domain.name} Embers", bpy.data.meshes.new(f"{domain.name} Embers"))
        obj.parent = domain
        obj.matrix_parent_inverse.identity()
        settings.embers_object = obj
    shown = {scene.collection, *scene.collection.children_recursive}
    if not any(c in shown for c in obj.users_collection):  # new, or unlinked since: in the domain's collection
        # in the scene (not its light-linking collection, which no scene shows)
        next((c for c in domain.users_collection if c in shown), scene.collection).objects.link(obj)
    modifier = obj.modifiers.get(MODIFIER_NAME)
    if modifier is None:
        modifier = obj.modifiers.new(MODIFIER_NAME, "NODES")
        modifier.node_group = ember_node_group()
    tree = modifier.node_group
    if tree is not None and all(
        any(i.name == n for i in tree.interface.items_tree) for n in (FOLDER_INPUT, FIRST_INPUT, LAST_INPUT)
    ):
        set_input(modifier, FOLDER_INPUT, _folder_input(stored_folder))
        set_input(modifier, FIRST_INPUT, int(first))
        set_input(modifier, LAST_INPUT, int(last))
    obj.update_tag()
    return obj


def set_folder(domain, stored_folder: str):
    """The bake moved (a temporary bake saved beside its .blend): point the Embers object at its new folder."""
    obj = domain.fire.domain.embers_object
    modifier = obj.modifiers.get(MODIFIER_NAME) if obj is not None else None
    tree = modifier.node_group if modifier is not None else None
    if tree is not None and any(i.name == FOLDER_INPUT for i in tree.interface.items_tree):
        set_input(modifier, FOLDER_INPUT, _folder_input(stored_folder))
        obj.update_tag()


def remove_embers(domain):
    """The shown bake has no embers: its Embers object goes (with its mesh)."""
    settings = domain.fire.domain
    obj = settings.embers_object
    if obj is None:
        return
    settings.embers_object = None
    mesh = obj.data
    bpy.data.objects.remove(obj, do_unlink=True)
    if mesh is not None and mesh.users == 0:
        bpy.data.meshes.remove(mesh)
