"""Puffing in baked VDBs: Quick Fire on planes of 0.25, 1 and 4 m and the preset fires, baked with
``bpy.ops.fire.bake``; the upper flame's density (above half the median flame top) has one clear spectral
peak at the puffing frequency f/√D, and the candle stays steady."""

import bpy
import numpy as np
import pytest
from mathutils import Vector

from blender_fire_addon.core import bounds_diameter, scale_factor
from blender_fire_addon.core.fire_size import Footprint
from blender_fire_addon.core.metrics import spectral_peak
from blender_fire_addon.scene import domains, engine_settings
from tests.support.blender_scenes import add_plane, frame_path, quick_fire, world_density

FPS = 24
PERIODS, SETTLE_PERIODS = 8, 2
RESOLUTION = 24  # coarse: the test is about the flame's motion, and the density summed over the upper flame

pytestmark = pytest.mark.slow  # about a minute: 8 puffing periods of every fire


def _emitter_bounds(domain):
    corners = [
        ob.matrix_world @ Vector(c) for ob in domains.emitters_of(bpy.context.scene, domain) for c in ob.bound_box
    ]
    return np.array([[min(c[a] for c in corners) for a in range(3)], [max(c[a] for c in corners) for a in range(3)]])


def _puff_frequency(domain):
    """f/√D of the domain's fire: D the size the scaled settings describe (the fuel's, following the fuel)."""
    lo, hi = _emitter_bounds(domain)
    settings = engine_settings.fire_settings(domain.fire.domain, 0.01, [])
    k = scale_factor(settings.size, Footprint(np.zeros(3), 0.0, bounds_diameter(lo, hi)))
    return settings.puffing.frequency / np.sqrt(k * settings.size.reference_diameter)


def _bake_for(domain, seconds, cache_dir):
    settings = domain.fire.domain
    settings.cache_directory = str(cache_dir)
    settings.cache_grids = {"DENSITY"}  # the heat grid: all of the fire's gas, where the flames are
    settings.resolution = RESOLUTION
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = 1, int(round(seconds * FPS))
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    return settings.frame_end


def _upper_flame(domain, openvdb, first, last):
    """Per frame, Σ density above half the median flame top (density > 0.1), and that top."""
    frames = [world_density(openvdb, frame_path(domain, f), domain, "heat") for f in range(first, last + 1)]
    tops = [points[values > 0.1, 2].max() for points, values in frames if (values > 0.1).any()]
    base = _emitter_bounds(domain)[0, 2]
    half = (base + float(np.median(tops))) / 2
    return np.array([values[points[:, 2] > half].sum() for points, values in frames])


def _spectrum(domain, cache_dir, openvdb, f):
    last = _bake_for(domain, (PERIODS + SETTLE_PERIODS) / f, cache_dir)
    series = _upper_flame(domain, openvdb, int(round(SETTLE_PERIODS / f * FPS)) + 1, last)
    return spectral_peak(series, FPS, f), series


@pytest.mark.parametrize("side", [0.25, 1.0, 4.0])
def test_quick_fire_on_a_plane_puffs_at_one_and_a_half_over_root_d(empty_scene, cache_dir, openvdb, side):
    domain = quick_fire(add_plane(size=side), cache_dir=cache_dir, resolution=RESOLUTION, seed=2)
    f = _puff_frequency(domain)
    assert f == pytest.approx(1.5 / np.sqrt(side))
    (peak, share), _ = _spectrum(domain, cache_dir, openvdb, f)
    print(f"plane {side} m: f {f:.2f} Hz, peak {peak:.2f} Hz, {share:.0%} of the power within ±25 %")
    assert abs(peak - f) <= 0.25 * f and share > 0.5  # most of the 0.3–6 Hz power within ±25 % of f


# Every preset that puffs (the Candle is steady, below; the Burning Ring is a line of fire running round a ring,
# not a pool, and sheds no rings).
@pytest.mark.parametrize("key", ["CAMPFIRE", "TEMPEST", "TORCH", "MOVING_TORCH", "OVERHANG"])
def test_a_preset_fire_puffs_at_its_frequency(empty_scene, cache_dir, openvdb, key):
    assert bpy.ops.fire.add_preset_fire(preset=key) == {"FINISHED"}
    domain = bpy.context.active_object
    f = _puff_frequency(domain)
    (peak, share), _ = _spectrum(domain, cache_dir, openvdb, f)
    print(f"{key}: f {f:.2f} Hz, peak {peak:.2f} Hz, {share:.0%} of the power within ±25 %")
    assert abs(peak - f) <= 0.25 * f and share > 0.5


def test_the_candle_stays_steady(empty_scene, cache_dir, openvdb):
    """No puffing: the flame's height (the top of density > 0.1 above the wick's tip) varies by a few per cent
    from frame to frame, a gentle flicker."""
    assert bpy.ops.fire.add_preset_fire(preset="CANDLE") == {"FINISHED"}
    domain = bpy.context.active_object
    assert domain.fire.domain.puffing.strength == 0.0
    last = _bake_for(domain, 3.0, cache_dir)
    base = _emitter_bounds(domain)[0, 2]
    heights = []
    for frame in range(FPS + 1, last + 1):
        points, values = world_density(openvdb, frame_path(domain, frame), domain, "heat")
        heights.append(points[values > 0.1, 2].max() - base)
    heights = np.array(heights)
    assert 0.025 < heights.mean() < 0.05 and heights.std() < 0.15 * heights.mean()
