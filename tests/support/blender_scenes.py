"""Scene builders and read-back helpers shared by the Blender tests."""

import math

import bpy
import numpy as np

from tools import fire_render


def add_sphere(radius=0.5, location=(0.0, 0.0, 0.0), subdivisions=2):
    bpy.ops.mesh.primitive_ico_sphere_add(radius=radius, location=location, subdivisions=subdivisions)
    return bpy.context.active_object


def add_plane(size=1.0, location=(0.0, 0.0, 0.0)):
    bpy.ops.mesh.primitive_plane_add(size=size, location=location)
    return bpy.context.active_object


def add_keyframed_shape_key(obj, name, shifted, frames):
    """A shape key ``name`` on mesh ``obj`` moving each vertex from where it rests to ``shifted(rest)`` (a
    Vector of the mesh's local coordinates → where it goes), its value keyframed from 0 at ``frames[0]`` to 1 at
    ``frames[1]``: a mesh that deforms while the object stays put."""
    if obj.data.shape_keys is None:
        obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name=name)
    for point, vertex in zip(key.data, obj.data.vertices):
        point.co = shifted(vertex.co.copy())
    for frame, value in zip(frames, (0.0, 1.0)):
        key.value = value
        key.keyframe_insert("value", frame=frame)
    return key


def select_only(*objects):
    for ob in bpy.context.selected_objects:
        ob.select_set(False)
    for ob in objects:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = objects[0] if objects else None


def quick_fire(*emitters, cache_dir, resolution=24, frames=(1, 6), seed=0):
    """Quick Fire on ``emitters``; returns the new domain, set to bake into ``cache_dir``."""
    select_only(*emitters)
    assert bpy.ops.fire.quick_fire() == {"FINISHED"}
    domain = bpy.context.active_object
    settings = domain.fire.domain
    settings.cache_directory = str(cache_dir)
    settings.resolution = resolution
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = frames
    settings.seed = seed
    return domain


def moving_sphere_fire(cache_dir, seed=3):
    """A factory-fresh scene: Quick Fire on a sphere moving over frames 1–6, at 24, its bake writing every kind of
    file (each frame's state, smoke, embers): what tests comparing two ways of writing the same bake use."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sphere = add_sphere(radius=0.4)
    sphere.location = (0.0, 0.0, 0.0)
    sphere.keyframe_insert("location", frame=1)
    sphere.location = (0.5, 0.0, 0.2)
    sphere.keyframe_insert("location", frame=6)
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=24, frames=(1, 6), seed=seed)
    domain.fire.domain.state_files = "EVERY_FRAME"  # every frame's state compared
    domain.fire.domain.smoke.amount = 1.0  # the smoke grid too
    domain.fire.domain.embers.rate = 400.0  # and the ember files
    return domain


def bake(domain):
    return bpy.ops.fire.bake(domain=domain.name)


def bake_frames(domain, cache_dir, frames, resolution=None, cache_grids=None):
    """Bake ``domain``'s frames 1 to ``frames`` into ``cache_dir`` (at ``resolution`` and writing only
    ``cache_grids``, where given), asserting that the bake finished."""
    settings = domain.fire.domain
    settings.cache_directory = str(cache_dir)
    if cache_grids is not None:
        settings.cache_grids = cache_grids
    if resolution is not None:
        settings.resolution = resolution
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = 1, frames
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}


def frame_path(domain, frame):
    from blender_fire_addon.bake import folder as bake_folder
    from blender_fire_addon.scene import paths

    return bake_folder.frame_file(paths.absolute_path(domain.fire.domain.bake_directory), frame)


def evaluated_grids(domain, frame):
    bpy.context.scene.frame_set(frame)
    evaluated = domain.evaluated_get(bpy.context.evaluated_depsgraph_get())
    return evaluated.data.grids


def read_grid(openvdb, path, name="flame"):
    """(values (nx, ny, nz), index → object-local 4×4 affine) of a grid's active bounding box, or
    (None, None) when the grid has no active voxel."""
    grid = openvdb.read(path, name)
    if grid.activeVoxelCount() == 0:
        return None, None
    lo, hi = grid.evalActiveVoxelBoundingBox()
    values = np.zeros(tuple(h - l + 1 for l, h in zip(lo, hi)), np.float32)
    grid.copyToArray(values, ijk=lo)
    origin = np.array(grid.transform.indexToWorld(lo))
    affine = np.eye(4)
    for axis in range(3):
        step = list(lo)
        step[axis] += 1
        affine[:3, axis] = np.array(grid.transform.indexToWorld(tuple(step))) - origin
    affine[:3, 3] = origin
    del grid
    return values, affine


def world_density(openvdb, path, domain, name="flame"):
    """(world positions (N, 3), values (N,)) of the frame's voxels where grid ``name`` is not 0: by default the
    young, glowing gas (``flame``); ``heat`` is all of the fire's gas (when the cache options write it)."""
    values, affine = read_grid(openvdb, path, name)
    if values is None:
        return np.zeros((0, 3)), np.zeros(0)
    index = np.argwhere(values > 0)
    local = index @ affine[:3, :3].T + affine[:3, 3]
    m = np.array(domain.matrix_world)
    return local @ m[:3, :3].T + m[:3, 3], values[values > 0]


def density_centroid(openvdb, path, domain):
    points, values = world_density(openvdb, path, domain)
    return (points * values[:, None]).sum(axis=0) / values.sum()


def total_density(openvdb, path):
    values, _ = read_grid(openvdb, path)
    return 0.0 if values is None else float(values.sum())


def set_up_render(scene, size=64, samples=16):
    """Cycles on the CPU, black world, a floor under the fire and a camera looking at it."""
    bpy.ops.mesh.primitive_plane_add(size=10.0, location=(0.0, 0.0, -0.55))
    floor = bpy.context.active_object
    floor.name = "Floor"
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (0.0, -5.0, 1.0)
    camera.rotation_euler = (math.radians(84), 0.0, 0.0)
    scene.camera = camera
    if scene.world is None:
        scene.world = bpy.data.worlds.new("World")
    if bpy.app.version < (5, 0, 0):
        scene.world.use_nodes = True
    scene.world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    fire_render.use_cycles_on_cpu(scene, samples=samples, width=size, height=size, adaptive_sampling=False)
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "PNG"
    return floor, camera


def render(scene, path):
    """Render the current frame to ``path``; the pixels as (rows, columns, RGB), row 0 at the bottom."""
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(str(path), check_existing=False)
    width, height = image.size
    pixels = np.empty(width * height * 4, np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    return pixels.reshape(height, width, 4)[:, :, :3]


def project(scene, camera, point):
    """Pixel (column, row from the bottom) of a world point in the render."""
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector

    co = world_to_camera_view(scene, camera, Vector(point))
    return int(co.x * scene.render.resolution_x), int(co.y * scene.render.resolution_y)


def new_image(name, pixels):
    """A float image from a (rows, columns) greyscale array, row 0 at the bottom."""
    rows, columns = pixels.shape
    image = bpy.data.images.new(name, columns, rows, float_buffer=True)
    rgba = np.ones((rows, columns, 4), np.float32)
    rgba[:, :, :3] = pixels[:, :, None]
    image.pixels.foreach_set(rgba.ravel())
    return image


def vdb_contents(openvdb, path):
    """Everything a frame file holds, comparable with ==: per grid its name, class, transform, metadata and
    active voxels; and the file's metadata."""
    grids, file_metadata = openvdb.readAll(str(path))
    contents = {"file": dict(file_metadata)}
    for grid in grids:
        lo, hi = grid.evalActiveVoxelBoundingBox()
        shape = tuple(h - l + 1 for l, h in zip(lo, hi)) if grid.activeVoxelCount() else (0, 0, 0)
        values = np.zeros(shape + ((3,) if "vec3" in grid.valueTypeName else ()), np.float32)
        if grid.activeVoxelCount():
            grid.copyToArray(values, ijk=lo)
        contents[grid.name] = {
            "class": grid.gridClass,
            "active": grid.activeVoxelCount(),
            "box": (tuple(lo), tuple(hi)),
            "transform": [tuple(grid.transform.indexToWorld(p)) for p in ((0, 0, 0), (1, 2, 3))],
            "metadata": {k: v for k, v in grid.metadata.items() if not k.startswith("file_")},
            "values": values.tobytes(),
        }
    del grids
    return contents


def same_npz(a, b):
    from blender_fire_addon.bake import folder as bake_folder

    da, db = bake_folder.read_npz(a), bake_folder.read_npz(b)
    return da.keys() == db.keys() and all(np.array_equal(da[k], db[k]) for k in da)


def baked_grids(domain, frames):
    """{frame: {grid name: (origin, values)}} of the domain's baked frames, as the bake wrote them."""
    from blender_fire_addon.bake import folder as bake_folder
    from blender_fire_addon.bake import vdb_io
    from blender_fire_addon.scene import paths

    folder = paths.absolute_path(domain.fire.domain.bake_directory)
    out = {}
    for frame in frames:
        grids = vdb_io.read_frame(bake_folder.frame_file(folder, frame)).grids
        out[frame] = {name: (grid.origin.tolist(), grid.values) for name, grid in grids.items()}
    return out


def same_grids(a, b):
    """Whether two baked_grids hold the same frames, grids, origins and values, bit for bit."""
    return a.keys() == b.keys() and all(
        a[f].keys() == b[f].keys()
        and all(a[f][n][0] == b[f][n][0] and np.array_equal(a[f][n][1], b[f][n][1]) for n in a[f])
        for f in a
    )


def cancel_after(domain, frames):
    """Bake until ``frames`` frames are written, cancel as Esc does, and return the session's outcome."""
    from blender_fire_addon.bake.session import BakeSession

    session = BakeSession.start(bpy.context, domain)
    while session.frames_done < frames:
        session.gather(time_budget=0.0)
        session.job.wait(0.01)
        assert session.job.error is None
    session.cancel()
    return session.finish()
