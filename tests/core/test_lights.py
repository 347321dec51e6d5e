"""The light table (paper §3.4): power follows density, colour follows temperature, jitter is small and
repeatable per frame."""

import numpy as np
import pytest

from blender_fire_addon.core import FireSettingsError, GlimmerFrame
from blender_fire_addon.core.density import DensitySettings, GridSpec, voxelize
from blender_fire_addon.core.lights import LightTableSettings, blackbody_rgb, light_table
from tests.core.frame_builders import make_frame, vertical_chain

GRID = GridSpec(0.01, (-0.5, -0.5, -0.1), (0.5, 0.5, 0.8))
THIN = DensitySettings(thickness=0.06)
"""Glimmers thin enough to stay apart and inside GRID."""


def fire(chains, **kwargs):
    return voxelize(make_frame(chains, **kwargs), GRID, THIN)


def test_total_power_is_proportional_to_total_density():
    s = LightTableSettings(cells=(2, 2, 3), watts_per_cubic_metre=30_000)
    one = fire([vertical_chain(-0.2, 0, 0)])
    two = fire([vertical_chain(-0.2, 0, 0), vertical_chain(0.2, 0.1, 0.1)])
    for volume in (one, two):
        table = light_table(volume, s, frame=1)
        assert table.total_power == pytest.approx(30_000 * volume.total_density(), rel=1e-5)
    assert light_table(two, s).total_power == pytest.approx(2 * light_table(one, s).total_power, rel=1e-3)


def test_power_does_not_depend_on_the_resolution():
    frame = make_frame([vertical_chain(0, 0, 0), vertical_chain(0.05, 0, 0.1)])
    coarse = light_table(voxelize(frame, GridSpec(0.01, (-0.3, -0.3, -0.1), (0.3, 0.3, 0.7))))
    fine = light_table(voxelize(frame, GridSpec(0.005, (-0.3, -0.3, -0.1), (0.3, 0.3, 0.7))))
    assert coarse.total_power == pytest.approx(fine.total_power, rel=0.02)


def test_no_glimmers_means_no_light():
    frame = make_frame([vertical_chain()])
    empty = GlimmerFrame(**{k: (v[:0] if isinstance(v, np.ndarray) else v) for k, v in vars(frame).items()})
    table = light_table(voxelize(empty, GRID), LightTableSettings(cells=(2, 2, 3)), frame=5)
    assert len(table) == 12
    assert np.all(table.powers == 0) and np.all(table.colours == 0)
    assert np.all(np.isfinite(table.positions))
    dead = voxelize(make_frame([vertical_chain()], ages=[1.0]), GRID, DensitySettings(amplitude_fade=1.0))
    assert light_table(dead).total_power == 0


def test_each_light_gets_the_density_of_its_own_cell():
    left = fire([vertical_chain(-0.3, 0, 0.1, 0.2)])
    box = ((-0.5, -0.5, -0.1), (0.5, 0.5, 0.8))
    table = light_table(left, LightTableSettings(cells=(2, 1, 1), jitter=0), bounds=box)
    assert table.powers[0] > 0 and table.powers[1] == 0
    np.testing.assert_allclose(table.positions, [[-0.25, 0, 0.35], [0.25, 0, 0.35]], atol=1e-6)


def test_lights_sit_near_their_cell_centres_and_stir_repeatably_per_frame():
    volume = fire([vertical_chain(-0.2, -0.1, 0), vertical_chain(0.2, 0.1, 0.1)])
    s = LightTableSettings(cells=(2, 2, 3), jitter=0.1, seed=4)
    still = light_table(volume, LightTableSettings(cells=(2, 2, 3), jitter=0.0), frame=3)
    lo, hi = still.bounds
    cell = (hi - lo) / np.array([2, 2, 3])
    a, again, b = (light_table(volume, s, frame=f) for f in (3, 3, 4))
    np.testing.assert_array_equal(a.positions, again.positions)
    assert not np.allclose(a.positions, b.positions)
    for table in (a, b):
        offset = np.abs(table.positions - still.positions)
        assert np.all(offset <= 0.1 * cell + 1e-6)
        assert offset.max() > 0.02 * cell.min()
    other_seed = light_table(volume, LightTableSettings(cells=(2, 2, 3), jitter=0.1, seed=5), frame=3)
    assert not np.allclose(a.positions, other_seed.positions)
    negative = light_table(volume, s, frame=-7)  # frames before 0 stir too, differently from frame 7
    assert not np.allclose(negative.positions, light_table(volume, s, frame=7).positions)


def test_one_light_at_the_centre_carries_all_the_power():
    volume = fire([vertical_chain(-0.2, 0, 0), vertical_chain(0.2, 0.1, 0.1)])
    table = light_table(volume, LightTableSettings(cells=(1, 1, 1), jitter=0))
    lo, hi = volume.world_bounds()
    np.testing.assert_allclose(table.positions[0], (lo + hi) / 2, atol=1e-6)
    watts = LightTableSettings().watts_per_cubic_metre
    assert table.total_power == pytest.approx(watts * volume.total_density(), rel=1e-5)


def test_colour_follows_the_mean_temperature():
    young = light_table(fire([vertical_chain()], ages=[0.0]), LightTableSettings(cells=(1, 1, 1)))
    old = light_table(fire([vertical_chain()], ages=[0.8]), LightTableSettings(cells=(1, 1, 1)))
    assert young.temperatures[0] > old.temperatures[0]
    assert young.colours[0, 1] / young.colours[0, 0] > old.colours[0, 1] / old.colours[0, 0]  # yellower
    np.testing.assert_allclose(young.colours[0], blackbody_rgb(young.temperatures[0]), rtol=1e-5)


def test_blackbody_ramp():
    rgb = blackbody_rgb([0.0, 800.0, 1500.0, 2500.0, 6500.0])
    np.testing.assert_array_equal(rgb[0], 0)
    assert np.all(rgb[1:].max(axis=1) == pytest.approx(1.0))
    green_over_red = rgb[1:, 1] / rgb[1:, 0]
    assert np.all(np.diff(green_over_red) > 0)  # cooler is redder
    assert rgb[1, 0] == 1 and rgb[1, 2] < 1e-3  # 800 K: deep red
    np.testing.assert_allclose(rgb[4], 1.0, atol=0.1)  # 6500 K: close to white
    assert blackbody_rgb(np.full((2, 3), 1200.0)).shape == (2, 3, 3)


@pytest.mark.parametrize("kwargs, words", [
    ({"cells": (0, 1, 1)}, ["cells x", "[1, 64]"]),
    ({"cells": (2, 2)}, ["cells"]),
    ({"cells": (1, 1.5, 1)}, ["cells y", "whole"]),
    ({"jitter": 0.9}, ["jitter", "[0, 0.5]"]),
    ({"watts_per_cubic_metre": -1}, ["watts_per_cubic_metre"]),
    ({"seed": -1}, ["seed"]),
])
def test_settings_name_the_bad_parameter(kwargs, words):
    with pytest.raises(FireSettingsError) as error:
        LightTableSettings(**kwargs)
    for word in words:
        assert word in str(error.value)


def test_bad_bounds_are_rejected():
    with pytest.raises(FireSettingsError, match="bounds"):
        light_table(fire([vertical_chain()]), bounds=((0, 0, 0), (-1, 1, 1)))
