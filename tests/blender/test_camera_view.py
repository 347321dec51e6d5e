"""Small fires in the default scene: a warning when the active camera cannot see the fire (a few pixels on screen,
or cut by the camera's Clip Start), and the Stage option that sets a preset fire in a dark set."""

import math

import bpy
import pytest
from mathutils import Vector

from blender_fire_addon.content import stage
from blender_fire_addon.scene.camera_view import SMALLEST_PIXELS, camera_warnings, fire_box
from tests.support.panel_drawing import draw_each


def _default_camera(scene):
    """Blender's default scene camera: 50 mm, at (7.36, -6.93, 4.96) looking at the origin, 1920 × 1080."""
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (7.3589, -6.9258, 4.9583)
    camera.rotation_euler = (math.radians(63.6), 0.0, math.radians(46.7))
    scene.camera = camera
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 1920, 1080, 100
    bpy.context.view_layer.update()
    return camera


def _candle(scene):
    assert bpy.ops.fire.add_preset_fire(preset="CANDLE") == {"FINISHED"}
    return bpy.context.active_object


def _look_at(camera, target: Vector, distance: float):
    camera.location = target + Vector((0.0, -distance, 0.0))
    camera.rotation_euler = (math.radians(90.0), 0.0, 0.0)
    bpy.context.view_layer.update()


def test_the_candle_seen_from_the_default_camera_is_too_small_and_says_so(empty_scene):
    scene = bpy.context.scene
    _default_camera(scene)
    domain = _candle(scene)
    warnings = camera_warnings(scene, domain)
    assert len(warnings) == 1 and "pixels across" in warnings[0], warnings
    pixels = int(warnings[0].split("about ")[1].split(" ")[0])
    assert 0 < pixels < SMALLEST_PIXELS
    labels = draw_each(domain)["FIRE_PT_domain"]["labels"]
    assert any("pixels across" in text for text in labels)


def test_a_camera_whose_clip_start_cuts_the_candle_says_so_and_a_good_framing_says_nothing(empty_scene):
    scene = bpy.context.scene
    camera = _default_camera(scene)
    domain = _candle(scene)
    lo, hi = fire_box(scene, domain)
    flame = (lo + hi) / 2
    _look_at(camera, flame, 0.1)  # 10 cm from the flame: its front is nearer than the 0.1 m Clip Start
    warnings = camera_warnings(scene, domain)
    assert any("Clip Start (0.1 m)" in w for w in warnings), warnings
    camera.data.clip_start = 0.01
    _look_at(camera, flame, 0.4)
    assert camera_warnings(scene, domain) == []
    assert not any("pixels" in t for t in draw_each(domain)["FIRE_PT_domain"].get("labels", []))


def test_the_stage_option_adds_a_dark_world_and_a_floor_under_the_fire(empty_scene):
    scene = bpy.context.scene
    assert bpy.ops.fire.add_preset_fire(preset="CANDLE", stage=True) == {"FINISHED"}
    domain = bpy.context.active_object
    world = scene.world
    assert world is not None and world.name == stage.WORLD_NAME
    background = next(n for n in world.node_tree.nodes if n.type == "BACKGROUND")
    assert max(background.inputs["Color"].default_value[:3]) * background.inputs["Strength"].default_value < 0.05
    floor = bpy.data.objects[stage.FLOOR_NAME]
    assert floor.users_collection[0] == domain.users_collection[0]
    candle = bpy.data.objects["Candle"]
    lowest = min((candle.matrix_world @ Vector(c)).z for c in candle.bound_box)
    assert floor.location.z == pytest.approx(lowest, abs=1e-3) and floor.location.z < lowest
    assert floor.dimensions.x > 10 * domain.dimensions.x


def test_without_the_stage_the_world_stays_as_it_was(empty_scene):
    scene = bpy.context.scene
    before = scene.world
    _candle(scene)
    assert scene.world == before and stage.FLOOR_NAME not in bpy.data.objects
