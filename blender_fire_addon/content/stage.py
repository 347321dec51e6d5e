"""A dark set for a fire: a night-blue world and a grey floor under it (Add › Fire's **Stage** option).

A fire is judged in a dark set: Blender's default grey world is as bright as a cloudy sky and washes a candle's
or a torch's glow out. The stage is what the README's pictures are rendered in (``tools/fire_render``): a dark
blue world and a matt grey floor at the fire's feet, reaching far enough to make a horizon.
"""

import bpy

WORLD_NAME = "Fire Stage World"
WORLD_COLOUR = (0.02, 0.025, 0.04, 1.0)
WORLD_STRENGTH = 0.5
FLOOR_NAME = "Fire Stage Floor"
FLOOR_GREY = 0.35
FLOOR_REACH = 50.0
"""The floor's half width, in fire box diagonals: far enough that its edge is lost in the dark."""


def dark_world(scene):
    """The scene's world made the stage's dark one (a world of its own, so other scenes keep theirs)."""
    world = bpy.data.worlds.get(WORLD_NAME) or bpy.data.worlds.new(WORLD_NAME)
    if bpy.app.version < (5, 0, 0):
        world.use_nodes = True
    tree = world.node_tree
    background = next((n for n in tree.nodes if n.type == "BACKGROUND"), None)
    if background is None:
        background = tree.nodes.new("ShaderNodeBackground")
        output = next((n for n in tree.nodes if n.type == "OUTPUT_WORLD"), None) or tree.nodes.new(
            "ShaderNodeOutputWorld"
        )
        tree.links.new(background.outputs["Background"], output.inputs["Surface"])
    background.inputs["Color"].default_value = WORLD_COLOUR
    background.inputs["Strength"].default_value = WORLD_STRENGTH
    scene.world = world
    return world


def grey_material(name, value):
    """A new matte grey material ``name`` of grey ``value`` (the stage's floor, and the dev tools' stages)."""
    mat = bpy.data.materials.new(name)
    if bpy.app.version < (5, 0, 0):
        mat.use_nodes = True
    tree = mat.node_tree  # built, not the default tree: Blender 4.5 makes that a volume for a volume's material
    tree.nodes.clear()
    shader = tree.nodes.new("ShaderNodeBsdfPrincipled")
    shader.inputs["Base Color"].default_value = (value, value, value, 1.0)
    shader.inputs["Roughness"].default_value = 0.9
    tree.links.new(shader.outputs["BSDF"], tree.nodes.new("ShaderNodeOutputMaterial").inputs["Surface"])
    return mat


def _floor_material():
    return bpy.data.materials.get(FLOOR_NAME) or grey_material(FLOOR_NAME, FLOOR_GREY)


def add_floor(collection, lo, hi):
    """A grey floor just under the box lo … hi (world, scene units), centred under it, in ``collection``."""
    reach = FLOOR_REACH * (hi - lo).length
    mesh = bpy.data.meshes.new(FLOOR_NAME)
    mesh.from_pydata(
        [(-reach, -reach, 0), (reach, -reach, 0), (reach, reach, 0), (-reach, reach, 0)], [], [(0, 1, 2, 3)]
    )
    mesh.materials.append(_floor_material())
    floor = bpy.data.objects.new(FLOOR_NAME, mesh)
    floor.location = ((lo.x + hi.x) / 2, (lo.y + hi.y) / 2, lo.z - 1e-3 * (hi - lo).length)
    collection.objects.link(floor)
    return floor
