"""Scaling a fire scales it: a preset fire's collection scaled by 10 or by 0.1 (its emitters, domain and flow
primitives together), its emitters' rates set for the new size (Rate for This Size: an emitter's rate is this
fire's own, and stays as set when it is scaled), makes the same fire 10 or 0.1 times the size. Following the
Fuel (every preset), the
bake sizes the fire by its emitters' footprint (Froude similarity, ``core.fire_size``): flame height, width
and glimmer thickness follow the scale, speeds and times its square root, so a fire 10 times larger develops
√10 times slower and is compared at the same time in its own terms. The fire material and the lights' size
follow the baked fire's size (``baked_fire_scale``), and a flow primitive's reach follows its Empty's scale."""

import math

import bpy
import numpy as np
import pytest
from mathutils import Matrix, Vector

from blender_fire_addon.core import DEFAULT_GLIMMER_RATE
from blender_fire_addon.scene import domains
from blender_fire_addon.scene.reader import SceneReader
from tests.support.blender_scenes import bake_frames, frame_path, render, world_density
from tools import fire_render
from tools.make_presets import CAMPFIRE_SIZE

pytestmark = pytest.mark.slow  # three bakes of the campfire, the largest over 114 frames

FRAMES_AT_SIZE = 36  # the campfire at its own size: 1.5 s, its fire stood up and puffing
RESOLUTION = 32


def _scale_collection(collection, factor):
    """Scale every top-level object of ``collection`` by ``factor`` about the world origin (as S with the
    pivot at the 3D cursor does)."""
    scale = Matrix.Diagonal((factor, factor, factor, 1.0))
    for ob in collection.objects:
        if ob.parent is None:
            ob.matrix_world = scale @ ob.matrix_world
    bpy.context.view_layer.update()


def _measure(domain, openvdb, frames, factor):
    """Mean over the last 12 frames, divided by the scale: flame height above the emitters, width (5–95 %),
    and the lights' watts over factor² (a flame sheet's area)."""
    scene = bpy.context.scene
    corners = [ob.matrix_world @ Vector(c) for ob in domains.emitters_of(scene, domain) for c in ob.bound_box]
    base = min(c.z for c in corners)
    lights = [ob for ob in domain.fire.domain.light_collection.objects if ob.type == "LIGHT"]
    heights, widths, watts = [], [], []
    for frame in range(frames - 11, frames + 1):
        points, values = world_density(openvdb, frame_path(domain, frame), domain, "heat")
        points = points[values > 0.1]
        heights.append(points[:, 2].max() - base)
        widths.append(np.percentile(points[:, 0], 95) - np.percentile(points[:, 0], 5))
        scene.frame_set(frame)
        watts.append(sum(ob.data.energy for ob in lights))
    return np.mean(heights) / factor, np.mean(widths) / factor, np.mean(watts) / factor**2


def _campfire_scaled(factor, cache_dir, openvdb, tmp_path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    assert bpy.ops.fire.add_preset_fire(preset="CAMPFIRE") == {"FINISHED"}
    domain = bpy.context.active_object
    _scale_collection(domain.users_collection[0], factor)
    for emitter in domains.emitters_of(scene, domain):
        assert emitter.fire.emitter.glimmer_rate == pytest.approx(DEFAULT_GLIMMER_RATE * CAMPFIRE_SIZE**-2.5, rel=5e-3)
        bpy.context.view_layer.objects.active = emitter
        assert bpy.ops.fire.rate_for_size() == {"FINISHED"}  # the Campfire's rate is the default's
    bpy.context.view_layer.objects.active = domain
    frames = max(12, round(FRAMES_AT_SIZE * math.sqrt(factor)))  # the same time in the fire's own terms
    bake_frames(domain, cache_dir, frames, RESOLUTION, cache_grids={"DENSITY"})
    settings = domain.fire.domain
    height, width, watts = _measure(domain, openvdb, frames, factor)
    light = next(ob for ob in settings.light_collection.objects if ob.type == "LIGHT")
    fire_render.stage(scene, domain, width=64, height=48, samples=16)
    scene.cycles.use_adaptive_sampling = False
    scene.view_settings.view_transform = "Standard"
    pixels = render(scene, tmp_path / f"campfire_x{factor}.png")
    return {
        "height": height,
        "width": width,
        "watts": watts,
        "fire scale": settings.baked_fire_scale,
        "light radius": light.data.shadow_soft_size,
        "pixels": pixels,
    }


def test_a_campfire_scaled_by_10_or_0_1_is_the_same_fire_at_its_size(empty_scene, cache_dir, openvdb, tmp_path):
    found = {}
    for factor in (1.0, 10.0, 0.1):
        folder = cache_dir / f"x{factor}"
        folder.mkdir()
        found[factor] = _campfire_scaled(factor, folder, openvdb, tmp_path)
        r = found[factor]
        print(
            f"×{factor}: per ×: flames {r['height']:.3f} m, width {r['width']:.3f} m, lights {r['watts']:.1f} W; "
            f"fire scale {r['fire scale']:.3f}, mean pixel {r['pixels'].mean():.4f}"
        )
    at_size = found[1.0]
    for factor in (10.0, 0.1):
        r = found[factor]
        assert r["height"] == pytest.approx(at_size["height"], rel=0.15), factor
        assert r["width"] == pytest.approx(at_size["width"], rel=0.15), factor
        assert r["watts"] == pytest.approx(at_size["watts"], rel=0.25), factor  # flame sheet ∝ size²
        # Its glimmers are `factor` times thicker (the material divides by that), its lights that much softer.
        assert r["fire scale"] == pytest.approx(at_size["fire scale"] * factor, rel=1e-4)
        assert r["light radius"] == pytest.approx(at_size["light radius"] * factor, rel=1e-4)
        # The picture the stage frames to the fire's box is the same: as bright, as much bright flame.
        shown, reference = r["pixels"].mean(axis=2), at_size["pixels"].mean(axis=2)
        assert shown.mean() == pytest.approx(reference.mean(), rel=0.15), factor
        assert np.mean(shown > 0.5) == pytest.approx(np.mean(reference > 0.5), abs=0.04), factor


def test_a_flow_primitive_reaches_as_far_as_its_empty_is_scaled(empty_scene):
    assert bpy.ops.fire.add_preset_fire(preset="TEMPEST") == {"FINISHED"}
    domain = bpy.context.active_object
    reader = SceneReader(empty_scene, bpy.context.view_layer, domain)
    before = reader.fire_settings().field.primitives
    _scale_collection(domain.users_collection[0], 10.0)
    after = SceneReader(empty_scene, bpy.context.view_layer, domain).fire_settings().field.primitives
    for a, b in zip(before, after):
        assert (b.radius, b.core_radius, b.falloff) == pytest.approx(
            (10 * a.radius, 10 * a.core_radius, 10 * a.falloff)
        )
        np.testing.assert_allclose(b.position, 10 * np.array(a.position), rtol=1e-6)
        assert b.power == pytest.approx(a.power)  # a speed: the scene's own, as the wind
