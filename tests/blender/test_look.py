"""The fire reads as flame in Cycles under Blender's default view (AgX) and under Filmic: each preset fire and
a Quick Fire in Blender's default scene, rendered small, are judged by the hue, saturation and brightness of
their fire's pixels as the view transform shows them (HSV of the displayed sRGB).

Flame colours: red (hue about 0°) through orange to yellow (about 60°), saturated where dim, yellow-white
only where bright. What the old material did wrong, and these tests catch: bright pixels in salmon-pink
(hue under 25° and washed out), burnt-white cores, a floor glow in salmon-white.
"""

import math
import os

import bpy
import numpy as np
import pytest

from blender_fire_addon.content import material, preset_scenes
from tests.support.blender_scenes import bake_frames, frame_path, select_only, world_density
from tests.support.flame_look import (
    assert_reads_as_flame,
    displayed,
    fire_alone,
    flame_report,
    glow_report,
    hsv,
    render_linear,
)
from tools import fire_render

VIEWS = ("AgX", "Filmic")
SIZE, SAMPLES = (96, 72), 8
# (frames baked, resolution): long enough for the fire to stand up, grids small enough to bake in seconds.
# Coarser grids than a glimmer's thickness smooth its peak density away and the fire renders redder.
PRESET_BAKES = {
    "CANDLE": (24, 40),
    "TORCH": (24, 40),
    "CAMPFIRE": (24, 48),
    "BURNING_RING": (30, 80),
    "MOVING_TORCH": (20, 56),
    "TEMPEST": (12, 40),
    "OVERHANG": (24, 48),
    "FIRE_TRAIL": (24, 48),
    "PLANKS": (24, 48),
}


# ------------------------------------------------------------------------------------------- helpers
def _frame_the_fire(scene, camera, domain):
    """Point the camera at the middle of the domain's box, from the front and a little above, the box
    filling the picture (the stage frames from the floor up, where a candle's flame is a few pixels)."""
    from mathutils import Vector

    from blender_fire_addon.scene.domains import domain_bounds

    lo, hi = (Vector(v) for v in domain_bounds(domain))
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    half_fov = math.atan(camera.data.sensor_width / 2 / camera.data.lens)
    distance = max(half.x, half.z * SIZE[0] / SIZE[1]) / math.tan(half_fov) * 1.2 + half.y
    elevation = math.radians(10.0)
    camera.location = centre + Vector((0, -distance * math.cos(elevation), distance * math.sin(elevation)))
    camera.rotation_euler = (math.pi / 2 - elevation, 0, 0)


def _bake(domain, cache_dir, frames, resolution=None):
    bake_frames(domain, cache_dir, frames, resolution)
    bpy.context.scene.frame_set(frames)


BLUE_PRESETS = {"GAS_BURNER"}
"""Presets whose premixed gas burns blue (Flame Colour): not judged by a wood fire's colours here, but by their
blue in test_blue_flames.py."""


# --------------------------------------------------------------------------------------------- tests
@pytest.mark.parametrize("key", [p.key for p in preset_scenes.PRESET_FIRES if p.key not in BLUE_PRESETS])
def test_each_preset_fire_reads_as_flame_and_lights_the_floor_orange(empty_scene, cache_dir, tmp_path, key):
    assert bpy.ops.fire.add_preset_fire(preset=key) == {"FINISHED"}
    domain = bpy.context.active_object
    frames, resolution = PRESET_BAKES[key]
    _bake(domain, cache_dir, frames, resolution)
    scene = empty_scene
    camera = fire_render.stage(scene, domain, width=SIZE[0], height=SIZE[1], samples=SAMPLES)
    scene.cycles.use_adaptive_sampling = False
    full = render_linear(scene, tmp_path / f"{key}_full.exr")  # the stage's view: the floor round the fire
    fire_alone(scene)
    alone_from_stage = render_linear(scene, tmp_path / f"{key}_fire_staged.exr")
    _frame_the_fire(scene, camera, domain)
    alone = render_linear(scene, tmp_path / f"{key}_fire.exr")
    flames, glows = {}, {}
    for view in VIEWS:  # judged once all are rendered, so that a failure leaves every picture in tmp_path
        fire_pixels = displayed(scene, alone, view)
        flames[view] = flame_report(fire_pixels, fire_pixels.max(axis=2) > 0.1)
        # Where the fire is not, what its lights show: the floor (and the wax) round it.
        shown = displayed(scene, full, view)
        not_fire = displayed(scene, alone_from_stage, view).max(axis=2) <= 0.05
        glows[view] = glow_report(shown, not_fire & (shown.max(axis=2) > 0.3))
    if "FIRE_LOOK_REPORT" in os.environ:
        print(key, flames, glows)
    for view in VIEWS:
        assert_reads_as_flame(flames[view], f"{key} under {view}", candle=key == "CANDLE")
        if key == "CANDLE":  # its blue base shows: the bake wrote the temperature grid it reads (16 %; 0 without)
            assert flames[view]["blue"] >= 0.05, f"{key} under {view}: no blue base {flames[view]}"
        # The floor glows orange, not salmon-white (the old lights turned a third of it salmon under AgX);
        # only the hottest spot under a big fire may.
        glow = glows[view]
        assert glow["count"] >= 20, f"{key} under {view}: the fire lights almost nothing"
        assert glow["flame_hue"] >= 0.95 and glow["salmon"] <= 0.1, f"{key} under {view}: glow {glow}"


def test_quick_fire_on_the_default_cube_reads_as_flame_in_the_default_scene(addon, cache_dir, tmp_path):
    """Blender's start-up scene (grey world, 1000 W point light, the cube): the fire is not washed out."""
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    scene = bpy.context.scene
    cube = bpy.data.objects["Cube"]
    select_only(cube)
    assert bpy.ops.fire.quick_fire() == {"FINISHED"}
    domain = bpy.context.active_object
    _bake(domain, cache_dir, 16, resolution=40)  # Quick Fire's own emission: glimmers per m² and second
    fire_render.use_cycles_on_cpu(scene, samples=SAMPLES, width=SIZE[0], height=SIZE[1], adaptive_sampling=False)
    with_fire = render_linear(scene, tmp_path / "cube_fire.exr")
    domain.hide_render = True
    without = render_linear(scene, tmp_path / "cube.exr")
    for view in VIEWS:
        shown, plain = displayed(scene, with_fire, view), displayed(scene, without, view)
        fire = np.abs(shown - plain).max(axis=2) > 0.15  # where the fire changes the picture
        assert fire.mean() >= 0.01, f"under {view}: the fire covers {fire.mean():.1%} of the picture"
        hue, saturation, value = (a[fire] for a in hsv(shown))
        assert np.mean((hue >= -10) & (hue <= 65)) >= 0.95, f"under {view}: fire hue {np.median(hue):.0f}°"
        assert np.median(saturation) >= 0.6, f"under {view}: washed out, saturation {np.median(saturation):.2f}"
        assert np.mean((saturation < 0.15) & (value > 0.9)) <= 0.03, f"under {view}: burnt white"


def test_quick_fire_on_the_default_cube_rises_a_cube_height_above_it(addon, cache_dir, openvdb):
    """Issue 10: on the default cube (2 m) the flames rise at least one cube height above its top, as
    Mantaflow's Quick Smoke Fire does and as a fire that size would (Heskestad: flames 1.5 times its width).
    The flame's top in a frame: where its visible flame (twice the density at which the material's ramp starts)
    ends, the 99.5th percentile of its heights; the median over the second second. Measured: 2.94 m above with
    the default fuel (Heat Release 500, issue 27), 2.08 m in proportion to its width (Heat Release 0)."""
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    cube = bpy.data.objects["Cube"]
    select_only(cube)
    assert bpy.ops.fire.quick_fire() == {"FINISHED"}
    domain = bpy.context.active_object
    assert domain.fire.domain.resolution == 64  # Quick Fire's own
    # The flame's values as the engine made them: Compact rounds them in steps of a quarter octave (0.0078 near
    # the threshold below, which so reads as 0.043), a change no render shows but a threshold on values does.
    domain.fire.domain.cache_precision = "HALF"
    _bake(domain, cache_dir, 48, resolution=64)
    visible = 2 * material.FLAME_RANGE[0]
    tops = []
    for frame in range(24, 49):
        points, values = world_density(openvdb, frame_path(domain, frame), domain, "flame")
        tops.append(np.percentile(points[values > visible, 2], 99.5))
    cube_top, cube_height = 1.0, 2.0
    assert np.median(tops) - cube_top >= cube_height, f"flames {np.median(tops) - cube_top:.2f} m above the cube"
