"""How bright the fire's lights are against the light its volume visibly sheds, per preset fire.

    .venv/bin/python -m tools.fire_light_balance [KEY:FRAMES,...]     (default: every preset, and the cube)

Run from the repository root.

Each fire is baked, then its volume alone (black world, every mesh and light hidden) is rendered
orthographically from the six axis directions. Σ red radiance × pixel area of a view is the fire's radiant
intensity towards it (W/sr in Cycles' units: a point light of P W sheds P / 4π per steradian), so
4π × the six views' mean is the power the volume sheds. The light table's power (red channel: the lights'
blackbody colours peak at 1 in red) is printed beside it, and their ratio.
"""

import math
import os
import sys
import tempfile

os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp())

import bpy  # noqa: E402
import numpy as np  # noqa: E402
from mathutils import Vector  # noqa: E402

from tools.blender_script import add_on_registered  # noqa: E402

VIEW_PIXELS = 96
VIEWS = (  # (direction from the fire to the camera, camera rotation)
    ((0, 0, 1), (0, 0, 0)),
    ((0, 0, -1), (math.pi, 0, 0)),
    ((0, -1, 0), (math.pi / 2, 0, 0)),
    ((0, 1, 0), (math.pi / 2, 0, math.pi)),
    ((1, 0, 0), (math.pi / 2, 0, math.pi / 2)),
    ((-1, 0, 0), (math.pi / 2, 0, -math.pi / 2)),
)
DEFAULT_FIRES = "CAMPFIRE:48,CANDLE:36,TORCH:36,BURNING_RING:54,TEMPEST:48,CUBE:48"


def shed_power(scene, domain):
    """W the domain's volume sheds (module docstring); hides the rest of the scene."""
    from blender_fire_addon.scene.domains import domain_bounds

    for ob in scene.objects:
        if ob.type in {"MESH", "LIGHT"} and ob != domain:
            ob.hide_render = True
    world = scene.world or bpy.data.worlds.new("Black")
    scene.world = world
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.render.engine = "CYCLES"
    scene.cycles.samples, scene.cycles.use_denoising = 16, False
    scene.render.resolution_x = scene.render.resolution_y = VIEW_PIXELS
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "OPEN_EXR"
    lo, hi = (Vector(v) for v in domain_bounds(domain))
    centre, size = (lo + hi) / 2, max(hi - lo) * 1.05
    camera = bpy.data.objects.new("Balance Camera", bpy.data.cameras.new("Balance Camera"))
    scene.collection.objects.link(camera)
    camera.data.type, camera.data.ortho_scale, camera.data.clip_end = "ORTHO", size, 1000.0
    scene.camera = camera
    intensities = []
    for direction, rotation in VIEWS:
        camera.location = centre + Vector(direction) * size * 3
        camera.rotation_euler = rotation
        scene.render.filepath = os.path.join(tempfile.mkdtemp(), "view.exr")
        bpy.ops.render.render(write_still=True)
        image = bpy.data.images.load(scene.render.filepath)
        pixels = np.array(image.pixels[:], np.float64).reshape(-1, 4)
        bpy.data.images.remove(image)
        intensities.append(pixels[:, 0].sum() * (size / VIEW_PIXELS) ** 2)
    return 4 * math.pi * float(np.mean(intensities))


def bake_fire(key, frames):
    if key == "CUBE":
        bpy.ops.wm.read_factory_settings()
        cube = bpy.context.scene.objects["Cube"]
        for ob in bpy.context.scene.objects:
            ob.select_set(ob == cube)
        bpy.context.view_layer.objects.active = cube
        bpy.ops.fire.quick_fire()
    else:
        bpy.ops.wm.read_factory_settings(use_empty=True)
        bpy.ops.fire.add_preset_fire(preset=key)
    domain = bpy.context.active_object
    settings = domain.fire.domain
    settings.cache_directory = tempfile.mkdtemp()
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = 1, frames
    bpy.ops.fire.bake(domain=domain.name)
    bpy.context.scene.frame_set(frames)
    return domain


def main(fires):
    from blender_fire_addon.bake import folder as bake_folder
    from blender_fire_addon.scene import paths

    for item in fires.split(","):
        key, frames = item.split(":")
        domain = bake_fire(key, int(frames))
        folder = paths.absolute_path(domain.fire.domain.bake_directory)
        table = bake_folder.read_npz(bake_folder.lights_file(folder, int(frames)))
        lights = float((table["powers"] * table["colours"][:, 0]).sum())
        shed = shed_power(bpy.context.scene, domain)
        print(
            f"{key:13s} lights {lights:9.3f} W   volume sheds {shed:9.3f} W   lights / volume {lights / shed:5.1f}",
            flush=True,
        )


if __name__ == "__main__":
    with add_on_registered():
        main(sys.argv[1] if len(sys.argv) > 1 else DEFAULT_FIRES)
