"""The paper's time-dependent pieces, read at every step: image-sequence maps, animated ignition and fuel, a
separate vortex source, deforming volume emitters, a domain that moves or is turned."""

import os

import bpy
import numpy as np
import pytest
from mathutils import Vector

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.scene import paths
from tests.support.blender_scenes import (
    add_keyframed_shape_key,
    add_plane,
    add_sphere,
    bake,
    frame_path,
    quick_fire,
    read_grid,
    world_density,
)


def _low_density_x(openvdb, domain, frame, height=0.25):
    points, values = world_density(openvdb, frame_path(domain, frame), domain)
    low = points[:, 2] < height
    return (points[low, 0] * values[low]).sum() / values[low].sum()


def _stripe_sequence(folder, frames, columns=16):
    """PNG files stripe_0001.png …: a white vertical stripe a quarter of the image wide, moving left to right."""
    for index in range(frames):
        centre = (index + 0.5) / frames
        u = (np.arange(columns) + 0.5) / columns
        row = (np.abs(u - centre) < 0.125).astype(np.float32)
        rgba = np.ones((8, columns, 4), np.float32)
        rgba[:, :, :3] = row[None, :, None]
        image = bpy.data.images.new(f"stripe {index}", columns, 8, alpha=True)
        image.pixels.foreach_set(rgba.ravel())
        image.filepath_raw = os.path.join(folder, f"stripe_{index + 1:04d}.png")
        image.file_format = "PNG"
        image.save()
        bpy.data.images.remove(image)
    image = bpy.data.images.load(os.path.join(folder, "stripe_0001.png"))
    image.source = "SEQUENCE"
    image.colorspace_settings.name = "Non-Color"
    return image


def test_an_image_sequence_fuel_map_moves_the_fire_across_a_plane(empty_scene, cache_dir, openvdb, tmp_path):
    plane = add_plane(size=2.0)
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=32, frames=(1, 12))
    e = plane.fire.emitter
    e.fuel_image = _stripe_sequence(str(tmp_path), 12)  # the stripe crosses the plane in 12 images
    e.map_frame_start = 1
    bake(domain)
    xs = [_low_density_x(openvdb, domain, f) for f in (4, 8, 12)]
    # The flames follow the stripe, about half a second behind (a glimmer lives that long).
    assert xs[0] < -0.2 and xs[0] < xs[1] < xs[2] and xs[2] - xs[0] > 0.5
    e.map_frame_start = -20  # the sequence has run out by frame 1: its last image holds
    bake(domain)
    assert _low_density_x(openvdb, domain, 6) > 0.6


def test_a_movie_map_says_what_to_do_instead(empty_scene, cache_dir, tmp_path):
    plane = add_plane(size=2.0)
    domain = quick_fire(plane, cache_dir=cache_dir)
    image = _stripe_sequence(str(tmp_path), 2)
    image.source = "MOVIE"
    plane.fire.emitter.fuel_image = image
    with pytest.raises(RuntimeError, match="is a movie.*render it to an image sequence"):
        bake(domain)


def test_keyframed_fuel_strength_lets_the_fire_start_and_die_down(empty_scene, cache_dir, openvdb):
    sphere = add_sphere()
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=24, frames=(1, 12))
    e = sphere.fire.emitter
    e.fuel_strength = 0.0
    e.keyframe_insert("fuel_strength", frame=4)
    e.fuel_strength = 1.0
    e.keyframe_insert("fuel_strength", frame=5)
    e.keyframe_insert("ignition_time", frame=1)  # an animated ignition time is read per step too
    bake(domain)
    assert read_grid(openvdb, frame_path(domain, 3))[0] is None  # nothing burns before frame 4
    assert read_grid(openvdb, frame_path(domain, 8))[0].sum() > 1.0


def test_vortices_are_born_on_the_chosen_object(empty_scene, cache_dir):
    sphere = add_sphere(location=(0.0, 0.0, 0.0))
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=16, frames=(1, 6))
    settings = domain.fire.domain
    settings.vortices.rate = 3000.0  # per m² of the board (0.16 m²) and second: about 10 a step
    settings.vortices.lifetime_min, settings.vortices.lifetime_max = 5.0, 5.0
    bpy.ops.mesh.primitive_plane_add(size=0.4, location=(1.0, 0.0, 1.5))
    board = bpy.context.active_object
    settings.vortex_born_from = "OBJECT"
    settings.vortex_source_object = board
    bake(domain)
    folder = paths.absolute_path(settings.bake_directory)
    state = bake_folder.read_npz(bake_folder.state_file(folder, 6))
    born = state["vortices/position"]
    assert len(born) > 10
    # Carried by the field since birth (up to 0.25 s), but born on the board, far from the sphere.
    assert np.all(np.linalg.norm(born[:, :2] - (1.0, 0.0), axis=1) < 0.6)
    settings.vortex_source_object = None
    with pytest.raises(RuntimeError, match="none is chosen"):
        bake(domain)


def test_a_deforming_volume_emitter_burns_where_its_mesh_is(empty_scene, cache_dir, openvdb):
    bpy.ops.mesh.primitive_cube_add(size=0.6)
    cube = bpy.context.active_object
    add_keyframed_shape_key(cube, "Up", lambda co: co + Vector((0.0, 0.0, 1.0)), frames=(1, 2))
    domain = quick_fire(cube, cache_dir=cache_dir, resolution=32, frames=(1, 10))
    cube.fire.emitter.emission = "VOLUME"
    bake(domain)
    points, values = world_density(openvdb, frame_path(domain, 10), domain)
    # The mesh rose by 1 m at frame 2: its fire burns from z = 0.7 up, none where the cube first was.
    assert values[points[:, 2] < 0.6].sum() < 0.02 * values.sum()


def test_a_domain_carried_with_its_torch_keeps_the_fire_on_the_torch(empty_scene, cache_dir, openvdb):
    sphere = add_sphere(radius=0.3)
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=24, frames=(1, 12))
    bpy.ops.object.empty_add(location=(0.0, 0.0, 0.0))
    carrier = bpy.context.active_object
    for ob in (sphere, domain):
        ob.parent = carrier
    carrier.keyframe_insert("location", frame=1)
    carrier.location.x = 2.0
    carrier.keyframe_insert("location", frame=12)
    for fcurve in carrier.animation_data.action.fcurves if hasattr(carrier.animation_data.action, "fcurves") else ():
        for key in fcurve.keyframe_points:
            key.interpolation = "LINEAR"
    bake(domain)
    transforms = []
    for frame in (6, 12):
        bpy.context.scene.frame_set(frame)
        values, affine = read_grid(openvdb, frame_path(domain, frame))
        transforms.append(affine)
        points, weights = world_density(openvdb, frame_path(domain, frame), domain)
        # Where the fire burns (its densest gas, over half its peak): the flames' tails trail behind a torch
        # carried at 4 m/s, as real ones do, and how much of that trail the box holds depends on the box.
        core = weights > 0.5 * weights.max()
        centre = (points[core] * weights[core, None]).sum(axis=0) / weights[core].sum()
        emitter_x = sphere.matrix_world.translation.x
        # Measured 0.10–0.37 m behind it (bpy 5.2 and 4.5); a fire left where it started would be over 1.5 m
        # behind at frame 12.
        assert abs(centre[0] - emitter_x) < 0.45, (frame, centre, emitter_x)
    # Each frame is written in the domain's own space: the same index → object transform however it moved.
    np.testing.assert_allclose(transforms[0][:3, :3], transforms[1][:3, :3], atol=1e-9)


def test_a_rotated_scaled_domain_holds_fire_only_inside_its_box(empty_scene, cache_dir, openvdb):
    plane = add_plane(size=1.0)
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=32, frames=(1, 10))
    domain.rotation_euler = (0.3, 0.0, 0.7)
    domain.scale = (0.5, 1.2, 1.0)
    bake(domain)
    bpy.context.scene.frame_set(10)
    points, values = world_density(openvdb, frame_path(domain, 10), domain)
    local = (np.linalg.inv(np.array(domain.matrix_world)) @ np.c_[points, np.ones(len(points))].T).T[:, :3]
    voxel = max(domain.dimensions) / 32
    slack = voxel / np.array(domain.scale)  # a voxel centre is inside; its corners may stick out by half a voxel
    assert np.all(np.abs(local) <= 1.0 + slack)
    assert values.sum() > 1.0
