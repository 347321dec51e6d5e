"""A source's rate counted for this fire (``fire_size_scales_rate`` False, as the Blender side's emitters are):
born as set whatever the fire's size, where a reference fire's rate is scaled by k^−(d+½)."""

import json

import pytest

from blender_fire_addon.core import Simulation, SurfaceSource, VolumeSource, shapes
from tests.support.settings import calm_settings


@pytest.mark.parametrize("kind", ["surface", "volume"])
def test_a_rate_for_this_fire_is_not_scaled_by_the_fires_size(kind):
    if kind == "surface":
        source, d = SurfaceSource(*shapes.plane((0.5, 0.5))[:2], glimmer_rate=400.0), 2
    else:
        source, d = VolumeSource(*shapes.box((0.5, 0.5, 0.5))[:2], glimmer_rate=400.0), 3
    k = 0.5
    reference = source.expected_count(0.0, 0.1, k)
    assert reference == pytest.approx(400.0 * source.measure() * 0.1 * k ** -(d + 0.5))
    source.fire_size_scales_rate = False
    assert source.expected_count(0.0, 0.1, k) == pytest.approx(400.0 * source.measure() * 0.1)
    assert source.describe()["fire_size_scales_rate"] is False


def test_a_small_fire_births_its_own_rate():
    """A 0.5 m plane under the default settings (a fire half its 1 m reference): it births 800 a second per m²
    of it, 200 a second in all, when its rate is its own; 2^2.5 times as many when the rate is the reference's."""
    births = {}
    for own in (True, False):
        source = SurfaceSource(*shapes.plane((0.5, 0.5))[:2], glimmer_rate=800.0)
        source.fire_size_scales_rate = not own
        settings = calm_settings(seed=4).replace(size={"mode": "FUEL"})  # k from the plane: 0.5 m over 1 m
        sim = Simulation(settings, [source])
        steps = 60
        for _ in range(steps):
            sim.step()
        born = json.loads(str(sim.state_dict()["meta"]))["next_ident"]  # every glimmer born gets the next ident
        births[own] = born / (steps * settings.time_step)
        assert sim.scale == pytest.approx(0.5)
    assert births[True] == pytest.approx(200.0, rel=0.12)
    assert births[False] == pytest.approx(200.0 * 2**2.5, rel=0.12)
