"""The fire rises against the scene's gravity (Scene › Gravity), in the live preview and the bake alike:
off, nothing rises; turned, the fire turns with it (core/gravity.py, scene/engine_settings.scene_gravity)."""

import bpy
import numpy as np
import pytest

from blender_fire_addon.preview import display as preview_display
from blender_fire_addon.scene.reader import SceneReader
from tests.support.blender_scenes import add_plane, bake, density_centroid, frame_path, quick_fire

FRAMES = (1, 8)


@pytest.fixture
def plane_fire(empty_scene, cache_dir):
    """A 0.6 m burning plane at the origin and its Quick Fire domain (16 voxels, frames 1–8)."""
    plane = add_plane(size=0.6)
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=16, frames=FRAMES, seed=2)
    return domain


def _reader(domain):
    return SceneReader(bpy.context.scene, bpy.context.view_layer, domain)


def test_the_engine_reads_the_scenes_gravity(plane_fire):
    scene = bpy.context.scene
    field = _reader(plane_fire).fire_settings().field
    np.testing.assert_allclose(field.gravity, (0.0, 0.0, -9.81), rtol=1e-6)
    scene.gravity = (4.0, 0.0, -3.0)
    field = _reader(plane_fire).fire_settings().field
    np.testing.assert_allclose(field.gravity, (4.0, 0.0, -3.0), rtol=1e-6)
    np.testing.assert_allclose(field.up, (-0.8, 0.0, 0.6), rtol=1e-6)
    scene.gravity = (0.0, 0.0, -9.81)
    scene.unit_settings.scale_length = 0.01  # modelled in centimetres: Blender's default still means the Earth's
    np.testing.assert_allclose(_reader(plane_fire).fire_settings().field.gravity, (0.0, 0.0, -9.81), rtol=1e-6)
    scene.use_gravity = False
    assert _reader(plane_fire).fire_settings().field.gravity == (0.0, 0.0, 0.0)


def _preview_heights(domain, frame):
    domain.fire.domain.preview.enabled = True
    bpy.context.scene.frame_set(frame)
    points = preview_display.curve_points(domain.fire.domain.preview.object)
    domain.fire.domain.preview.enabled = False
    return np.asarray(points)[:, 2]


def test_with_the_scenes_gravity_off_the_preview_and_the_bake_do_not_rise(plane_fire, openvdb):
    scene = bpy.context.scene
    rising = _preview_heights(plane_fire, FRAMES[1])
    assert bake(plane_fire) == {"FINISHED"}
    risen = density_centroid(openvdb, frame_path(plane_fire, FRAMES[1]), plane_fire)[2]
    scene.use_gravity = False
    scene.frame_set(1)
    still = _preview_heights(plane_fire, FRAMES[1])
    assert bake(plane_fire) == {"FINISHED"}
    stayed = density_centroid(openvdb, frame_path(plane_fire, FRAMES[1]), plane_fire)[2]
    assert rising.mean() > 0.15 and abs(still.mean()) < 0.3 * rising.mean()
    assert risen > 0.06 and stayed < 0.3 * risen, (risen, stayed)
