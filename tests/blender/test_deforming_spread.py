"""A spreading emitter that deforms while it bakes: a strip lit at one end, its far half folded up to stand by
a keyframed shape key, has its front made again once folded; the bake's char says its standing half climbs
at the upward speed (half a second up its 1 m), where flat it would have crept 10 s."""

import bpy
import numpy as np
import pytest

from blender_fire_addon.content import char
from tests.blender.test_spreading_fire import add_ignition, spreading
from tests.support.blender_scenes import quick_fire


def strip_with_a_fold():
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=40, y_subdivisions=4, size=1.0)
    strip = bpy.context.active_object
    strip.scale = (2.0, 0.2, 1.0)  # 2 m along x, lying on the floor
    bpy.ops.object.transform_apply(scale=True)
    strip.shape_key_add(name="Basis")
    fold = strip.shape_key_add(name="Folded")
    for point in fold.data:
        if point.co.x > 1e-6:  # the far half stands up: x → 0, z → x
            point.co.z, point.co.x = point.co.x, 0.0
    fold.value = 0.0
    fold.keyframe_insert("value", frame=2)
    fold.value = 1.0
    fold.keyframe_insert("value", frame=3)
    return strip


def test_a_strip_folded_while_it_bakes_climbs_its_standing_half(empty_scene, cache_dir):
    strip = strip_with_a_fold()
    domain = quick_fire(strip, cache_dir=cache_dir, resolution=12, frames=(1, 5))
    spreading(strip, speed=0.1, burn_time=30.0, upward_factor=20.0)
    add_ignition(domain, (-1.0, 0.0, 0.0))
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    times = np.zeros(len(strip.data.vertices), np.float32)
    strip.data.attributes[char.IGNITION_ATTRIBUTE].data.foreach_get("value", times)
    rest = np.array([v.co for v in strip.data.vertices])
    fold, top = np.abs(rest[:, 0]) < 1e-6, np.abs(rest[:, 0] - 1.0) < 1e-6
    assert times[fold].max() == pytest.approx(10.0, rel=0.1)  # 1 m of flat creep to the fold
    assert times[top].max() - times[fold].max() == pytest.approx(1.0 / (0.1 * 20.0), rel=0.15)
