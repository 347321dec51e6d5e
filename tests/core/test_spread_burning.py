"""A surface the fire spreads over (core/spread.SurfaceBurn on a SurfaceSource): each point burns from when
the front reached it, grows, holds and dies down over its burn time (scaled by its fuel)."""

import numpy as np
import pytest

from blender_fire_addon.core import (
    FireSettingsError,
    SpreadSettings,
    SurfaceBurn,
    SurfaceSource,
    arrival_times,
    burn_level,
    shapes,
)


def test_burn_level_grows_holds_and_dies_down_smoothly():
    since = np.linspace(-1.0, 5.0, 6001)
    level = burn_level(since, 4.0)
    assert level[since <= 0].max() == 0.0 and level[since >= 4.0].max() == 0.0
    assert level[(since > 0.6) & (since < 2.4)].min() == 1.0  # holds after 15 %, until the last 40 %
    rising = level[(since > 0) & (since < 0.6)]
    falling = level[(since > 2.4) & (since < 4.0)]
    assert np.all(np.diff(rising) >= 0) and np.all(np.diff(falling) <= 0)
    assert np.abs(np.diff(level)).max() < 0.01  # no jump anywhere: never switched on or off
    assert burn_level(1.0, 0.0) == 0.0  # no fuel, no burning


def births_across(source, x, time, n=200000, half_width=0.01):
    """Births in the strip of the plate within ``half_width`` of ``x``."""
    emission = source.sample(np.random.default_rng(3), n, time)
    return int((np.abs(emission.positions[:, 0] - x) < half_width).sum())


def test_a_point_burns_from_when_the_front_reaches_it_for_its_burn_time():
    vertices, triangles, uvs = shapes.plane((2.0, 0.4), (80, 16))
    arrival = arrival_times(vertices, triangles, [((-1.0, 0.0, 0.0), 0.0, 0.0)], SpreadSettings(0.5))
    source = SurfaceSource(vertices, triangles)
    source.set_burn(SurfaceBurn(arrival, burn_time=1.0))
    # The front reaches x = 0.5 at 1.5/0.5 = 3 s (the strip's edges 0.02 s before and after).
    counts = [births_across(source, 0.5, t) for t in (2.95, 3.07, 3.3, 3.5, 3.9, 4.05)]
    assert counts[0] == 0  # not yet
    assert 0 < counts[1] < counts[2]  # growing
    assert counts[2] == pytest.approx(counts[3], rel=0.25)  # holding
    assert 0 < counts[4] < counts[3] * 0.6  # dying down
    assert counts[5] == 0  # burnt out
    # Behind the front, where it burnt out, nothing; ahead of it nothing yet: only a band burns.
    emission = source.sample(np.random.default_rng(4), 40000, 3.0)
    x = emission.positions[:, 0]
    assert x.min() > -0.02 and x.max() < 0.52  # caught 1 … 0 s ago: 1 … 1.5 m from the lit end (x = −1)


def test_fuel_scales_the_burn_time_and_the_ignition_time_still_holds():
    vertices, triangles, uvs = shapes.plane((1.0, 1.0), (10, 10))
    arrival = np.zeros(len(vertices))
    fuel = np.ones((4, 4))
    fuel[:, :2] = 0.5  # half fuel on the left half (u < 0.5)
    source = SurfaceSource(vertices, triangles, uvs=uvs, fuel_map=fuel, ignition_time=1.0)
    source.set_burn(SurfaceBurn(arrival, burn_time=2.0))
    assert len(source.sample(np.random.default_rng(1), 1000, 0.5)) == 0  # before its own ignition time
    late = source.sample(np.random.default_rng(1), 20000, 1.0 + 1.5)  # past the half-fuel points' 1 s
    assert late.positions[:, 0].min() > -0.05
    with pytest.raises(FireSettingsError, match="arrival times"):
        source.set_burn(SurfaceBurn(np.zeros(3), burn_time=1.0))
    described = source.describe()
    assert described["spread/burn_time"] == 2.0 and "spread/arrival" in described
