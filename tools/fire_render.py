"""Render set-up shared by the demo and the README's pictures: a floor under a baked fire, a camera
framing its domain, a dark world, Cycles on the CPU; frames rendered to PNG and gathered into a GIF.

Runs inside bpy (the bpy module or Blender) with the extension registered.
"""

import math
import pathlib

import bpy
from mathutils import Matrix, Vector

from tools.images import read_png, write_gif

LENS_MM = 50.0
SENSOR_MM = 36.0


def preset_fire(key, frames, cache, resolution=None):
    """A factory-empty scene with the preset fire ``key`` as Add > Fire builds it, set to bake frames 1–``frames``
    into the folder ``cache`` (at ``resolution``, or the preset's). Returns its domain."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return add_preset_fire(key, frames, cache, resolution)


def add_preset_fire(key, frames, cache, resolution=None):
    """The preset fire ``key`` added to the scene as Add > Fire builds it, set as ``preset_fire`` sets it."""
    if bpy.ops.fire.add_preset_fire(preset=key) != {"FINISHED"}:
        raise RuntimeError(f"Add > Fire could not add the {key} preset")
    domain = bpy.context.active_object
    settings = domain.fire.domain
    settings.cache_directory = str(cache)
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = 1, frames
    if resolution is not None:
        settings.resolution = resolution
    return domain


def _world_bounds(objects):
    corners = [ob.matrix_world @ Vector(c) for ob in objects for c in ob.bound_box]
    lo = Vector(tuple(min(c[a] for c in corners) for a in range(3)))
    hi = Vector(tuple(max(c[a] for c in corners) for a in range(3)))
    return lo, hi


def stage(scene, domain, *, width=480, height=360, samples=32, elevation_degrees=15.0, zoom=1.0):
    """Floor, camera, world and Cycles settings for rendering ``domain``'s fire. Returns the camera."""
    from blender_fire_addon.content.stage import grey_material
    from blender_fire_addon.scene.domains import domain_bounds

    box_lo, box_hi = (Vector(v) for v in domain_bounds(domain))  # the box, not the baked grid's bounds
    props = [ob for ob in scene.objects if ob.type == "MESH"]  # the fire's burning objects and their props
    floor_z = (_world_bounds(props)[0].z if props else box_lo.z) - 0.001 * (box_hi - box_lo).length
    size = (box_hi - box_lo).length * 100  # reaches the horizon

    floor_mesh = bpy.data.meshes.new("Stage Floor")
    floor_mesh.from_pydata([(-size, -size, 0), (size, -size, 0), (size, size, 0), (-size, size, 0)], [], [(0, 1, 2, 3)])
    floor = bpy.data.objects.new("Stage Floor", floor_mesh)
    centre = (box_lo + box_hi) / 2
    floor.location = (centre.x, centre.y, floor_z)
    floor_mesh.materials.append(grey_material("Stage Floor", 0.35))
    scene.collection.objects.link(floor)

    # The camera looks at the middle of the fire's box (from the floor up) from the front (-Y), a little
    # above, far enough for the box to fill most of the picture.
    target = Vector((centre.x, centre.y, (floor_z + box_hi.z) / 2))
    half_width = (box_hi.x - box_lo.x) / 2
    half_height = (box_hi.z - floor_z) / 2
    aspect = width / height
    half_fov = math.atan(SENSOR_MM / 2 / LENS_MM)  # horizontal (the sensor fits the width)
    distance = max(half_width, half_height * aspect) / math.tan(half_fov) * 1.15 / zoom
    elevation = math.radians(elevation_degrees)
    camera_data = bpy.data.cameras.new("Stage Camera")
    camera_data.lens = LENS_MM
    camera_data.sensor_width = SENSOR_MM
    camera = bpy.data.objects.new("Stage Camera", camera_data)
    camera.location = target + Vector((0, -distance * math.cos(elevation), distance * math.sin(elevation)))
    camera.rotation_euler = (math.pi / 2 - elevation, 0, 0)
    camera_data.clip_start = min(camera_data.clip_start, distance / 100)  # a candle a tenth of its size, too
    scene.collection.objects.link(camera)
    scene.camera = camera

    dark_world(scene, strength=1.0)

    use_cycles_on_cpu(scene, samples=samples, width=width, height=height, adaptive_sampling=True)
    scene.render.image_settings.file_format = "PNG"
    return camera


def dark_world(scene, *, strength):
    """A dark night blue world (made when the scene has none), so that the fire lights the set; ``strength``: its
    Background strength."""
    if scene.world is None:
        scene.world = bpy.data.worlds.new("Stage World")
    if bpy.app.version < (5, 0, 0):
        scene.world.use_nodes = True
    background = scene.world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (0.02, 0.025, 0.04, 1.0)
    background.inputs["Strength"].default_value = strength


def use_cycles_on_cpu(scene, *, samples, width, height, adaptive_sampling):
    """Render ``scene`` in Cycles on the CPU, ``samples`` per pixel without denoising, ``width`` × ``height``."""
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_adaptive_sampling = adaptive_sampling
    scene.cycles.use_denoising = False  # the bpy module may lack OpenImageDenoise; noise is honest anyway
    if hasattr(scene.cycles, "volume_biased"):  # Blender 5.x: without it every volume render costs seconds more
        scene.cycles.volume_biased = True
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100


def turn_camera(camera, domain, azimuth_degrees):
    """Swing the stage's camera round the vertical through the domain's centre (0: from -Y, 90: from +X)."""
    from blender_fire_addon.scene.domains import domain_bounds

    lo, hi = (Vector(v) for v in domain_bounds(domain))
    pivot = Vector(((lo.x + hi.x) / 2, (lo.y + hi.y) / 2, 0.0))
    turn = Matrix.Rotation(math.radians(azimuth_degrees), 3, "Z")
    camera.location = pivot + turn @ (camera.location - pivot)
    camera.rotation_euler.z += math.radians(azimuth_degrees)


EEVEE_ENGINE = "BLENDER_EEVEE" if bpy.app.version >= (5, 0, 0) else "BLENDER_EEVEE_NEXT"
"""EEVEE's engine id: 5.x calls it BLENDER_EEVEE again; 4.2–4.5 (EEVEE Next) BLENDER_EEVEE_NEXT."""


EEVEE_FROXELS_ACROSS = 48
"""Volume tiles across the picture EEVEE needs at least for a fire that fills some of it."""


def use_eevee(scene, domain, *, samples=8, volume_steps=128):
    """Render with EEVEE instead: its volumes are froxels (screen tiles × depth slices), so a small picture
    needs small tiles (the default 8 pixels blur a 96-pixel picture's fire into a block: tiles as large as
    leave EEVEE_FROXELS_ACROSS across it, at most Blender's 8) and its slices spread only over the fire's
    depth from the camera, not the default 0.1–100 units."""
    from blender_fire_addon.scene.domains import domain_bounds

    scene.render.engine = EEVEE_ENGINE
    eevee = scene.eevee
    eevee.taa_render_samples = samples
    width = scene.render.resolution_x * scene.render.resolution_percentage / 100
    eevee.volumetric_tile_size = next(
        t for t in ("8", "4", "2", "1") if width / int(t) >= EEVEE_FROXELS_ACROSS or t == "1"
    )
    eevee.volumetric_samples = volume_steps
    bpy.context.view_layer.update()  # the camera's world matrix, when it was just placed
    lo, hi = (Vector(v) for v in domain_bounds(domain))
    distance = ((lo + hi) / 2 - scene.camera.matrix_world.translation).length
    reach = (hi - lo).length / 2
    eevee.volumetric_start = max(distance - reach, distance / 100)
    eevee.volumetric_end = distance + reach


def render_frame(scene, frame, path):
    """Render ``frame`` to ``path`` (PNG)."""
    scene.frame_set(frame)
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return pathlib.Path(path)


def write_preview_gif(png_paths, gif_path, fps=12, scale=1):
    """Gather rendered PNGs into a looping GIF (``scale``: keep every n-th pixel, for a smaller file)."""
    frames = [read_png(p)[::scale, ::scale] for p in png_paths]
    write_gif(gif_path, frames, fps=fps)
    return pathlib.Path(gif_path)
