"""The Candle preset flickers when disturbed (Puffing › Draught Flicker): baked at 60 fps in a domain wind of
0.3 m/s, its flame's height pulses with a spectral peak in 6–15 Hz (real candles: about 10 Hz); in still air
the same bake has no such peak (core test: tests/core/test_candle_flicker.py)."""

import bpy
import numpy as np
import pytest

from tests.support.blender_scenes import frame_path, world_density

pytestmark = pytest.mark.slow  # two bakes of 90 frames

FPS = 60
FRAMES = 90


def _heights(openvdb, cache_dir, wind):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = FPS
    assert bpy.ops.fire.add_preset_fire(preset="CANDLE") == {"FINISHED"}
    domain = bpy.context.active_object
    settings = domain.fire.domain
    settings.field.wind = (wind, 0.0, 0.0)
    settings.cache_directory = str(cache_dir / f"wind_{wind}")
    settings.cache_precision = "HALF"
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = 1, FRAMES
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    heights = []
    for frame in range(FPS // 2, FRAMES + 1):
        points, values = world_density(openvdb, frame_path(domain, frame), domain, "flame")
        heights.append(points[values > 0.1, 2].max())
    return np.array(heights)


def _flicker(heights):
    x = (heights - heights.mean()) * np.hanning(heights.size)
    power = np.abs(np.fft.rfft(x)) ** 2
    freq = np.fft.rfftfreq(heights.size, 1.0 / FPS)
    band = (freq >= 1.0) & (freq <= 30.0)
    return float(freq[band][np.argmax(power[band])]), float(power[(freq >= 6) & (freq <= 15)].sum() / power[band].sum())


def test_the_candle_flickers_in_a_draught_and_not_in_still_air(empty_scene, cache_dir, openvdb):
    peak, share = _flicker(_heights(openvdb, cache_dir, 0.3))
    assert 6.0 <= peak <= 15.0 and share > 0.5, (peak, share)
    still_peak, still_share = _flicker(_heights(openvdb, cache_dir, 0.0))
    assert not (6.0 <= still_peak <= 15.0 and still_share > 0.5), (still_peak, still_share)
