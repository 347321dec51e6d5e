"""Meshes with Collision physics are the fire's obstacles (issue 11): baked through Blender and read back from
the VDB files — a plate over a Quick Fire, a log across one, the domain's Obstacle Collection, moving and
deforming obstacles in a resumed bake, the Outdated marker, the live preview, the panel."""

import math

import bpy
import numpy as np
import pytest
from mathutils import Vector

from blender_fire_addon.preview import display as preview_display
from blender_fire_addon.scene.bake_digest import bake_digest
from blender_fire_addon.scene.domains import domain_grid
from blender_fire_addon.scene.obstacles import obstacle_objects
from blender_fire_addon.scene.reader import SceneReader
from tests.support.blender_scenes import (
    add_keyframed_shape_key,
    add_plane,
    bake,
    baked_grids,
    cancel_after,
    frame_path,
    quick_fire,
    same_grids,
    world_density,
)
from tests.support.panel_drawing import draw_all

PLATE_Z, PLATE_SIZE = 0.3, 1.2
FRAMES = (1, 36)


def _collide(obj, **settings):
    obj.modifiers.new("Collision", "COLLISION")
    for name, value in settings.items():
        setattr(obj.collision, name, value)
    return obj


def _fire(cache_dir, frames=FRAMES, resolution=48, seed=2):
    """Quick Fire on a 0.5 m plane (heat written too)."""
    domain = quick_fire(add_plane(0.5), cache_dir=cache_dir, resolution=resolution, frames=frames, seed=seed)
    domain.fire.domain.cache_grids = {"DENSITY", "TEMPERATURE"}
    return domain


def _plate(z=PLATE_Z, **settings):
    return _collide(add_plane(PLATE_SIZE, (0.0, 0.0, z)), **settings)


def _voxels(openvdb, domain, frame, grid="flame"):
    return world_density(openvdb, frame_path(domain, frame), domain, grid)


# --------------------------------------------------------------------------------------------- a plate
def test_a_plate_with_collision_keeps_the_fire_below_it_and_spreads_it_sideways(empty_scene, cache_dir, openvdb):
    spread = {}
    for with_plate in (False, True):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        domain = _fire(cache_dir)
        if with_plate:
            _plate()
        assert bake(domain) == {"FINISHED"}
        voxel = domain_grid(domain).voxel_size
        # The plate is a plane: Collision's outer thickness (0.02 m) makes it a shell round it. Nothing may
        # show from a voxel into that shell upwards, over all of the plate but its rim (two voxels), where
        # flames that went round it rise; the flames come close under it.
        above_bottom = PLATE_Z - 0.02 + voxel
        rim = PLATE_SIZE / 2 - 2 * voxel
        wide = total = 0.0
        for frame in range(12, FRAMES[1] + 1):
            for grid in ("flame", "heat"):
                points, values = _voxels(openvdb, domain, frame, grid)
                over = (np.abs(points[:, 0]) < rim) & (np.abs(points[:, 1]) < rim) & (points[:, 2] > above_bottom)
                if with_plate:
                    assert not over.any(), f"frame {frame}: {grid} in or above the plate {points[over][:5]}"
                elif frame == FRAMES[1]:
                    assert values[over].max() > 0.1  # without it the fire does reach there
            points, values = _voxels(openvdb, domain, frame)
            under = (points[:, 2] > PLATE_Z - 0.1) & (points[:, 2] < PLATE_Z - 0.02)
            radius = np.hypot(points[:, 0], points[:, 1])
            wide += values[under & (radius > 0.3)].sum()  # beyond the burning square (0.25 m from its centre)
            total += values[under].sum()
        spread[with_plate] = wide / total
    assert spread[True] > 1.8 * spread[False]  # measured: 6 % → 16 % of the flame under it


# --------------------------------------------------------------------------------------------- a log
def test_a_log_across_the_fire_holds_no_flame_and_the_flames_go_round_it(empty_scene, cache_dir, openvdb):
    domain = _fire(cache_dir, frames=(1, 30), resolution=64)
    radius, height, segments = 0.08, 0.2, 32
    bpy.ops.mesh.primitive_cylinder_add(
        vertices=segments, radius=radius, depth=1.0, location=(0, 0, height), rotation=(0, math.pi / 2, 0)
    )
    log = _collide(bpy.context.active_object, thickness_outer=0.01)
    assert bake(domain) == {"FINISHED"}
    voxel = domain_grid(domain).voxel_size
    inscribed = radius * math.cos(math.pi / segments)
    beside = above = 0.0
    for frame in range(15, 31):
        for grid in ("flame", "heat"):
            points, values = _voxels(openvdb, domain, frame, grid)
            axis_distance = np.hypot(points[:, 1], points[:, 2] - height)
            inside = (np.abs(points[:, 0]) < 0.5 - voxel) & (axis_distance < inscribed + 0.01)
            assert not inside.any(), f"frame {frame}: {grid} inside the log at {points[inside][:5]}"
        points, values = _voxels(openvdb, domain, frame)
        middle = np.abs(points[:, 0]) < 0.2
        beside += values[middle & (np.abs(points[:, 2] - height) < 0.03) & (np.abs(points[:, 1]) > radius)].sum()
        above += values[middle & (points[:, 2] > height + radius + 0.05)].sum()
    assert beside > 0 and above > 0  # the flames pass it on both sides and rise on above it
    assert log.name in {ob.name for ob in obstacle_objects(bpy.context.scene, domain)}


# --------------------------------------------------------------------------------------------- which meshes
def test_only_meshes_with_collision_on_and_in_the_obstacle_collection_count(empty_scene, cache_dir, openvdb):
    frames = (1, 24)
    domain = _fire(cache_dir, frames=frames, resolution=32)
    assert bake(domain) == {"FINISHED"}
    free = baked_grids(domain, range(20, 25))

    plate = _plate()
    walls = bpy.data.collections.new("Walls")
    bpy.context.scene.collection.children.link(walls)
    other = _collide(add_plane(0.3, (2.0, 0.0, 0.0)))
    walls.objects.link(other)
    settings = domain.fire.domain
    settings.obstacle_collection = walls  # the plate is not in it: the fire burns as if it were not there
    assert [ob.name for ob in obstacle_objects(bpy.context.scene, domain)] == [other.name]
    assert bake(domain) == {"FINISHED"}
    assert same_grids(baked_grids(domain, range(20, 25)), free)

    settings.obstacle_collection = None
    plate.collision.use = False  # Collision switched off: no obstacle either
    assert plate not in obstacle_objects(bpy.context.scene, domain)
    plate.collision.use = True
    walls.objects.link(plate)
    settings.obstacle_collection = walls
    assert bake(domain) == {"FINISHED"}
    points, _ = _voxels(openvdb, domain, frames[1])
    over = (np.abs(points[:, 0]) < 0.5) & (np.abs(points[:, 1]) < 0.5) & (points[:, 2] > PLATE_Z + 0.05)
    assert not over.any()


def test_collision_settings_become_the_obstacles_settings(empty_scene, cache_dir):
    domain = _fire(cache_dir, resolution=32)
    _plate(thickness_outer=0.05, permeability=0.3, friction_factor=0.25)
    reader = SceneReader(bpy.context.scene, bpy.context.view_layer, domain)
    (obstacle,) = reader.new_obstacles(reader.new_sources())
    s = obstacle.settings
    assert (s.thickness, s.permeability, s.spread) == pytest.approx((0.05, 0.3, 0.75))
    # The band follows the fire's size: 0.4 of a chain segment (chain step × rising speed), here of a fire
    # half the reference's (a 0.5 m plane: the settings scaled by √0.5 each).
    assert s.band == pytest.approx(0.4 * 0.08 * 3.0 * 0.5, rel=1e-3)
    assert not obstacle.closed  # a plane: a shell of the thickness on either side


# --------------------------------------------------------------------------------------------- in motion


def test_a_resumed_bake_with_moving_and_deforming_obstacles_equals_one_in_one_go(empty_scene, cache_dir):
    domain = _fire(cache_dir, frames=(1, 14), resolution=32, seed=5)
    plate = _plate(z=0.45)
    plate.location.x = -0.3
    plate.keyframe_insert("location", frame=1)
    plate.location.x = 0.3
    plate.keyframe_insert("location", frame=14)
    # A log that bends: a shape key, keyframed (its evaluated mesh changes every step).
    bpy.ops.mesh.primitive_cylinder_add(
        vertices=16, radius=0.06, depth=0.8, location=(0, 0, 0.2), rotation=(0, math.pi / 2, 0)
    )
    log = _collide(bpy.context.active_object)
    # Local Z runs along the log, local X is world -Z: its ends bend down.
    add_keyframed_shape_key(log, "Bent", lambda co: co + Vector((0.1 * (co.z / 0.4) ** 2, 0.0, 0.0)), frames=(1, 14))

    outcome = cancel_after(domain, 4)
    last = outcome.frames[1]
    assert outcome.cancelled and last < 14
    assert bpy.ops.fire.resume_bake(domain=domain.name) == {"FINISHED"}
    resumed = baked_grids(domain, (last + 1, last + 2, 14))
    assert bake(domain) == {"FINISHED"}
    assert same_grids(baked_grids(domain, (last + 1, last + 2, 14)), resumed)


# --------------------------------------------------------------------------------------------- the workflow
def test_editing_an_obstacle_marks_the_bake_outdated(empty_scene, cache_dir):
    domain = _fire(cache_dir, resolution=16)
    plate = _plate()
    scene = bpy.context.scene
    baked = bake_digest(scene, domain)
    plate.location.z += 0.1
    moved = bake_digest(scene, domain)
    plate.collision.thickness_outer = 0.05
    thicker = bake_digest(scene, domain)
    plate.data.vertices[0].co.z += 0.05
    reshaped = bake_digest(scene, domain)
    plate.collision.use = False
    gone = bake_digest(scene, domain)
    assert len({baked, moved, thicker, reshaped, gone}) == 5
    collection = bpy.data.collections.new("Obstacles")
    domain.fire.domain.obstacle_collection = collection
    assert bake_digest(scene, domain) != gone


def test_the_live_preview_keeps_the_chains_under_the_plate(empty_scene, cache_dir):
    domain = _fire(cache_dir, frames=(1, 30), resolution=16)
    # The fire the 1.2 m plate was sized for: flames in proportion (Froude). The default fuel's (Heskestad's,
    # 1.25 times as tall, its puffing rings 1.5 times as strong) spills round the plate's edge: two chain points
    # above it, 0.69–0.70 m from the axis.
    domain.fire.domain.size.heat_release = 0.0
    _plate()
    scene = bpy.context.scene
    scene.frame_set(1)
    domain.fire.domain.preview.enabled = True
    for frame in range(1, 25):
        scene.frame_set(frame)
    obj = domain.fire.domain.preview.object
    points = preview_display.curve_points(obj)
    assert len(points) > 100 and points[:, 2].max() < PLATE_Z - 0.02
    domain.fire.domain.preview.enabled = False


def test_the_obstacles_panel_names_them(empty_scene, cache_dir):
    domain = _fire(cache_dir, resolution=16)
    labels = draw_all(domain)["labels"]
    assert any("No obstacles" in text for text in labels)
    plate = _plate()
    labels = draw_all(domain)["labels"]
    assert any(text.endswith("Collision physics): 1") for text in labels) and plate.name in labels
    assert any("obstacle to the fire" in text for text in draw_all(plate)["labels"])
