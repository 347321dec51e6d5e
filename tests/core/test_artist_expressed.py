"""A fire made with the paper's parameters, expressed through the artist's controls (core/artist_controls:
controls_for, paper_settings): the factors read its character, and with the paper-level remainder they give the
engine the same settings."""

import pytest

from blender_fire_addon.core import DensitySettings, FireSettings
from blender_fire_addon.core.artist_controls import controls_for, density_settings, fire_settings, paper_settings
from tests.support.settings import assert_same_settings

DEFAULT, DEFAULT_DENSITY = FireSettings(), DensitySettings()

CANDLE_LIKE = DEFAULT.replace(
    glimmers={"chain_step": 0.016, "speed_multiplier": (0.9, 1.1), "attached_fraction": 1.0},
    field={"noise_amplitude": 0.03, "noise_rate": 1.0},
    vortices={"rate": 0.0},
    puffing={"strength": 0.0},
)
CANDLE_DENSITY = DensitySettings(age_along_chain=0.8, temperature_range=(1450.0, 2150.0))
STORM_LIKE = DEFAULT.replace(
    glimmers={"speed_multiplier": (1.0, 1.8), "attached_fraction": 0.2, "length_interval": (0.02, 0.04)},
    field={"noise_amplitude": 2.5, "noise_rate": 3.0},
    vortices={"rate": 6.0, "strength": 2.0},
)


@pytest.mark.parametrize("settings, density", [(CANDLE_LIKE, CANDLE_DENSITY), (STORM_LIKE, DEFAULT_DENSITY)])
def test_the_controls_and_the_remainder_give_the_engine_the_same_settings(settings, density):
    controls = controls_for(settings, density, DEFAULT, DEFAULT_DENSITY)
    assert not controls.neutral
    paper, paper_density = paper_settings(settings, density, controls)
    assert_same_settings(fire_settings(paper, controls), settings)
    assert_same_settings(density_settings(paper_density, controls), density)


def test_the_factors_read_the_fires_character():
    candle = controls_for(CANDLE_LIKE, CANDLE_DENSITY, DEFAULT, DEFAULT_DENSITY)
    assert candle.flame_height == pytest.approx(0.2)  # its chain step is a fifth of the default's
    # As calm as its speed range lets the remainder say (0.1 of its middle): the turbulence alone reads 0.03.
    assert candle.wildness == pytest.approx(0.1)
    assert candle.temperature == pytest.approx(2150 / 2000, abs=0.006)  # hotter at its core (three digits)
    assert candle.flicker_speed == 1.0 and candle.flame_density == 1.0
    storm = controls_for(STORM_LIKE, DEFAULT_DENSITY, DEFAULT, DEFAULT_DENSITY)
    wild = (2.5 * 2.0 / DEFAULT.vortices.strength) ** (1 / 3)  # turbulence, vortices, puffing (as the default)
    assert storm.wildness == pytest.approx(wild, abs=1e-3) and storm.wildness > 1.5
    flicker = (0.03 * 0.05 / (0.02 * 0.04)) ** 0.5  # the default's intervals over its own
    assert storm.flicker_speed == pytest.approx(flicker, abs=1e-3)
    assert storm.flame_density * storm.flicker_speed == pytest.approx(1.0)  # as many births as before
    assert controls_for(DEFAULT, DEFAULT_DENSITY, DEFAULT, DEFAULT_DENSITY).neutral
