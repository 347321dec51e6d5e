"""An Ignition Empty's Lit and Lit At keyframed: the bake lights the fire when the keyframes say (its char
attributes show when), a moved keyframe marks the bake Outdated while scrubbing does not restart the live
preview, and a driver on them is refused with a message."""

import bpy
import numpy as np
import pytest

from blender_fire_addon.content import char
from blender_fire_addon.scene.animation import fcurves_of
from blender_fire_addon.scene.bake_digest import bake_digest
from blender_fire_addon.scene.reader import SceneReader, structure_digest
from tests.blender.test_spreading_fire import add_ignition, spreading, vertical_plate
from tests.support.blender_scenes import quick_fire

FPS = 24


def front(domain):
    reader = SceneReader(bpy.context.scene, bpy.context.view_layer, domain)
    return reader.new_sources()[0].burn.arrival


def keyframe(obj, path, values):
    """Keyframes of ``obj.fire.ignition.<path>``: {frame: value}, linear between them."""
    for frame, value in values.items():
        setattr(obj.fire.ignition, path, value)
        obj.keyframe_insert(f"fire.ignition.{path}", frame=frame)


def ignition_scene(cache_dir, frames=(1, 30)):
    plate = vertical_plate(size=0.5, cuts=8)
    domain = quick_fire(plate, cache_dir=cache_dir, resolution=12, frames=frames)
    spreading(plate, speed=0.2, burn_time=2.0)
    ignition = add_ignition(domain, (0.0, 0.0, 0.0))
    bpy.context.scene.render.fps = FPS
    return plate, domain, ignition


def test_a_keyframed_lit_switch_lights_the_bake_at_its_frame(empty_scene, cache_dir):
    plate, domain, ignition = ignition_scene(cache_dir, frames=(1, 4))
    keyframe(ignition, "use_lit", {1: False, 3: True})
    bpy.context.scene.frame_set(1)  # Lit is off here: the bake reads the keyframes, not the value now
    assert not ignition.fire.ignition.use_lit
    # The simulation starts at frame 0 (time 0): frame 3 is 3 / 24 s in.
    assert front(domain).min() == pytest.approx(3 / FPS, abs=1e-9)
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    times = np.zeros(len(plate.data.vertices), np.float32)
    plate.data.attributes[char.IGNITION_ATTRIBUTE].data.foreach_get("value", times)
    assert times.min() == pytest.approx(3 / FPS, abs=1e-6)  # scene seconds: the bake's char says so too

    # Off all through the bake: it never lights, the plate never catches.
    keyframe(ignition, "use_lit", {3: False})
    assert np.isinf(front(domain)).all()


def test_a_keyframed_lit_at_lights_where_it_meets_the_time(empty_scene, cache_dir):
    _plate, domain, ignition = ignition_scene(cache_dir)
    keyframe(ignition, "lit_time", {1: 10.0, 25: 0.0})
    for curve in fcurves_of(ignition):
        for point in curve.keyframe_points:
            point.interpolation = "LINEAR"
    # Lit At falls as 10 (25 − f) / 24 s while the time is f / 24 s: they meet at f = 250 / 11.
    met = 250 / 11 / FPS
    step = 1 / (FPS * domain.fire.domain.steps_per_frame)
    assert abs(front(domain).min() - met) <= step
    # A still Lit At lights at its own time exactly, between two steps.
    ignition.animation_data_clear()
    ignition.fire.ignition.lit_time = 0.3 + step / 3
    assert front(domain).min() == pytest.approx(0.3 + step / 3, abs=1e-6)  # a float property


def test_a_moved_keyframe_marks_the_bake_outdated_and_scrubbing_keeps_the_preview(empty_scene, cache_dir):
    _plate, domain, ignition = ignition_scene(cache_dir)
    keyframe(ignition, "use_lit", {1: False, 12: True})
    scene = bpy.context.scene
    before = bake_digest(scene, domain)
    structure = structure_digest(scene, domain)
    for frame in (1, 11, 12, 30):  # scrubbing across the keyframes
        scene.frame_set(frame)
        assert bake_digest(scene, domain) == before
        assert structure_digest(scene, domain) == structure
    keyframe(ignition, "use_lit", {12: False, 15: True})
    assert bake_digest(scene, domain) != before
    assert structure_digest(scene, domain) != structure


def test_a_driver_on_lit_at_is_refused_with_a_message(empty_scene, cache_dir):
    _plate, domain, ignition = ignition_scene(cache_dir, frames=(1, 2))
    driver = ignition.driver_add("fire.ignition.lit_time").driver
    driver.expression = "frame / 24"
    with pytest.raises(RuntimeError, match=r'"Fire Ignition" has a driver on Lit or Lit At.*Keyframe them'):
        bpy.ops.fire.bake(domain=domain.name)
