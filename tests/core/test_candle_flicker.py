"""A candle that flickers when disturbed (PuffSettings.draught): in a draught of 0.2–0.5 m/s its flame's height
pulses with a spectral peak in 6–15 Hz (real candles: about 10 Hz), measured at 60 fps; in still air it stays as
steady as it was. The settings are the Candle preset's (tools/make_presets.py), its source the preset's."""

import numpy as np
import pytest

from blender_fire_addon.core import (
    FieldSettings,
    FireSettings,
    FireSizeSettings,
    GlimmerSettings,
    PuffSettings,
    Simulation,
    SurfaceSource,
    VortexParticleSettings,
    shapes,
)
from blender_fire_addon.core.density import DensitySettings, voxelize
from blender_fire_addon.core.grid import GridSpec
from blender_fire_addon.core.metrics import flame_top
from tools.make_presets import RECIPES

FPS = 60
CANDLE = RECIPES["Candle"]


def candle_heights(wind, seconds=2.5, draught=CANDLE["puffing.draught"]):
    """(flame heights above the source per frame at 60 fps after 0.5 s, the simulation) of the Candle preset's
    fire in a wind of ``wind`` m/s along X."""
    settings = FireSettings(
        seed=1,
        time_step=1.0 / (2 * FPS),
        glimmers=GlimmerSettings(
            max_length=(CANDLE["glimmers.length_min"], CANDLE["glimmers.length_max"]),
            attached_fraction=CANDLE["glimmers.attached_fraction"],
            speed_multiplier=(CANDLE["glimmers.speed_min"], CANDLE["glimmers.speed_max"]),
            base_speed=CANDLE["glimmers.base_speed"],
            chain_step=CANDLE["glimmers.chain_step"],
        ),
        field=FieldSettings(
            buoyancy=CANDLE["field.buoyancy"],
            buoyancy_max_speed=CANDLE["field.buoyancy_max_speed"],
            noise_amplitude=CANDLE["field.noise_amplitude"],
            noise_scale=CANDLE["field.noise_scale"],
            noise_rate=CANDLE["field.noise_rate"],
            wind=(wind, 0.0, 0.0),
        ),
        vortices=VortexParticleSettings(rate=0.0),
        size=FireSizeSettings(
            reference_diameter=CANDLE["size.reference_diameter"],
            reference_flame_height=CANDLE["size.reference_flame_height"],
            heat_release=CANDLE["size.heat_release"],
        ),
        puffing=PuffSettings(
            strength=CANDLE["puffing.strength"],
            draught=draught,
            frequency=CANDLE["puffing.frequency"],
            ring_radius=CANDLE["puffing.ring_radius"],
            birth_height=CANDLE["puffing.birth_height"],
        ),
    )
    vertices, triangles = shapes.sphere(0.002)[:2]  # the preset's flame source round the wick's tip
    sim = Simulation(settings, [SurfaceSource(vertices, triangles, glimmer_rate=3.0e6)])
    grid = GridSpec.from_resolution((-0.03, -0.03, -0.005), (0.03, 0.03, 0.06), CANDLE["resolution"])
    density = DensitySettings(
        thickness=CANDLE["density.thickness"],
        sigma_growth=CANDLE["density.sigma_growth"],
        narrow_width=CANDLE["density.narrow_width"],
        age_along_chain=CANDLE["density.age_along_chain"],
    )
    heights = []
    for frame in range(int(seconds * FPS)):
        sim.step()
        sim.step()
        if frame >= FPS // 2:
            heights.append(flame_top(voxelize(sim.frame(), grid, density)))
    return np.array(heights), sim


def flicker(heights):
    """(strongest frequency in 1–30 Hz, share of that band's power in 6–15 Hz) of the heights' spectrum."""
    x = (heights - heights.mean()) * np.hanning(heights.size)
    power = np.abs(np.fft.rfft(x)) ** 2
    freq = np.fft.rfftfreq(heights.size, 1.0 / FPS)
    band = (freq >= 1.0) & (freq <= 30.0)
    flickering = (freq >= 6.0) & (freq <= 15.0)
    return float(freq[band][np.argmax(power[band])]), float(power[flickering].sum() / power[band].sum())


@pytest.mark.parametrize("draught", [0.2, 0.3, 0.5])
def test_a_disturbed_candle_flickers_at_about_ten_hertz(draught):
    """Measured: peaks at 10 Hz, 62 %, 95 % and 75 % of the power in 6–15 Hz at 0.2, 0.3 and 0.5 m/s (without
    the draught's puffing the flame only leaned and steadied: std/mean 0.03, the peak near 2 Hz)."""
    heights, _ = candle_heights(draught)
    peak, share = flicker(heights)
    assert 6.0 <= peak <= 15.0 and share > 0.5, (peak, share)
    assert heights.std() / heights.mean() > 0.05


def test_in_still_air_the_candle_stays_as_steady_as_it_was():
    """No draught, no rings: the same flame as without the draught setting, with no 6–15 Hz flicker."""
    heights, sim = candle_heights(0.0)
    unmoved, _ = candle_heights(0.0, draught=0.0)
    np.testing.assert_array_equal(heights, unmoved)
    assert len(sim.puff_rings) == 0
    peak, share = flicker(heights)
    assert not (6.0 <= peak <= 15.0 and share > 0.5), (peak, share)
