"""Flares lighting other emitters (core/flare_ignition.py): a flare within a spreading surface's Jump
Distance lights it at its nearest point, sooner the nearer; not its own surface, not beyond the reach; in a
simulation the flares of a burner light a plate above it that its flames cannot reach, and a resumed
simulation catches exactly as the uninterrupted one."""

from types import SimpleNamespace

import numpy as np
import pytest

from blender_fire_addon.core import FireSettings, FireSizeSettings, Simulation, SpreadSettings, SurfaceSource, shapes
from blender_fire_addon.core.flame_jump import JUMP_DELAY, SpreadingFire, SpreadingSurface
from blender_fire_addon.core.live_spread import LiveSpread

SPEED = 0.1


def burner_and_plate(jump_distance=0.1, plate_height=0.5):
    """A 30 cm burner on the floor, burning from the start (it does not spread), and a 60 cm plate above it
    that spreads, its flames (5 cm) far short of it: only flares can light the plate."""
    bv, bt, _ = shapes.plane((0.3, 0.3), (6, 6))
    pv, pt, _ = shapes.plane((0.6, 0.6), (12, 12), centre=(0.0, 0.0, plate_height))
    burner, plate = SurfaceSource(bv, bt, name="burner"), SurfaceSource(pv, pt, name="plate")
    surfaces = [
        SpreadingSurface("burner", bv, bt, spreads=False, flame_height=0.05),
        SpreadingSurface(
            "plate",
            pv,
            pt,
            settings=SpreadSettings(SPEED),
            burn_time=5.0,
            jump_distance=jump_distance,
            flame_height=0.05,
        ),
    ]
    fire = SpreadingFire(surfaces, [])
    flares = LiveSpread(fire, [burner, plate])
    flares.attach()
    return burner, plate, flares


def flares_at(points, source):
    points = np.asarray(points, float)
    n = len(points)
    return SimpleNamespace(
        detached=np.ones(n, bool), length=np.full(n, 3), source=np.full(n, source, np.int32), base=points
    )


def test_a_flare_lights_a_surface_at_its_nearest_point_sooner_the_nearer():
    burner, plate, flares = burner_and_plate()
    assert np.isinf(plate.burn.arrival).all()
    # 4 cm under the plate's point (0.1, 0.05): it catches there 0.4 × JUMP_DELAY s from now (2 s).
    flares.step(flares_at([(0.1, 0.05, 0.46)], source=0), [burner, plate], 2.0)
    arrival = plate.burn.arrival
    distance = np.linalg.norm(plate.vertices - (0.1, 0.05, 0.5), axis=1)
    lit = 2.0 + JUMP_DELAY * 0.4
    assert arrival.min() == pytest.approx(lit + 0.0, abs=1e-9)  # (0.1, 0.05) is a vertex of the 5 cm grid
    assert arrival[np.argmin(distance)] == pytest.approx(lit)
    # The front spreads from there at its speed (a floor: the same every way; a 5 cm grid is that coarse).
    far = distance > 0.1
    np.testing.assert_allclose(arrival[far], lit + distance[far] / SPEED, rtol=0.08)
    assert flares.catches == 1


def test_no_catch_beyond_the_reach_from_its_own_flares_or_without_a_reach():
    burner, plate, flares = burner_and_plate()
    flares.step(flares_at([(0.0, 0.0, 0.39), (0.9, 0.0, 0.5)], source=0), [burner, plate], 1.0)  # 11 cm off
    flares.step(flares_at([(0.0, 0.0, 0.48)], source=1), [burner, plate], 1.0)  # the plate's own flare
    assert np.isinf(plate.burn.arrival).all() and flares.catches == 0
    burner, plate, flares = burner_and_plate(jump_distance=0.0)
    flares.step(flares_at([(0.0, 0.0, 0.49)], source=0), [burner, plate], 1.0)
    assert np.isinf(plate.burn.arrival).all()


FROUDE = FireSizeSettings(heat_release=0.0)
"""The burner's flames in proportion to its size, as the test's plate was placed above them (the default fuel's
Heskestad heights stretch the small burner's rise, and its flares reach the plate before the state is saved)."""


def run(sim, steps):
    for _ in range(steps):
        sim.step()


def test_a_burners_flares_light_a_plate_above_its_flames_and_a_resume_catches_the_same():
    burner, plate, flares = burner_and_plate()
    sim = Simulation(FireSettings(seed=1, time_step=1 / 48, size=FROUDE), [burner, plate])
    assert sim.live_spread is flares
    run(sim, 40)
    saved = {k: np.array(v, copy=True) for k, v in sim.state_dict().items()}  # as a bake's file holds it
    run(sim, 56)
    assert flares.catches > 0 and np.isfinite(plate.burn.arrival).all()  # lit by a flare, spread all over
    assert plate.burn.arrival.min() > 40 / 48  # none before the flares rose to it

    burner2, plate2, flares2 = burner_and_plate()
    resumed = Simulation(FireSettings(seed=1, time_step=1 / 48, size=FROUDE), [burner2, plate2])
    resumed.load_state_dict(saved)
    run(resumed, 56)
    np.testing.assert_array_equal(plate2.burn.arrival, plate.burn.arrival)
    np.testing.assert_array_equal(resumed.glimmers.base, sim.glimmers.base)
    assert flares2.catches == flares.catches

    # Without a reach the flares light nothing: the plate never burns.
    burner3, plate3, _ = burner_and_plate(jump_distance=0.0)
    alone = Simulation(FireSettings(seed=1, time_step=1 / 48, size=FROUDE), [burner3, plate3])
    run(alone, 96)
    assert np.isinf(plate3.burn.arrival).all()


def flames_on(burner, tip_height, count=40):
    """Attached glimmers on the burner's middle triangles, their tips ``tip_height`` over their bases."""
    rows = np.arange(count) % len(burner.triangles)
    base = burner.vertices[burner.triangles[rows]].mean(axis=1)
    chain = np.repeat(base[:, None, :], 4, axis=1)
    chain[:, :, 2] += np.linspace(0.0, tip_height, 4)
    return SimpleNamespace(
        detached=np.zeros(count, bool),
        length=np.full(count, 4),
        source=np.zeros(count, np.int32),
        base=base,
        chain=chain,
        anchor_index=rows,
    )


def test_flames_standing_taller_than_expected_reach_higher():
    burner, plate, live = burner_and_plate(plate_height=0.3)  # 30 cm over the burner, its flames 5 cm expected
    live.step(flames_on(burner, 0.2), [burner, plate], 1.0)  # 20 cm flames: still short of it
    assert np.isinf(plate.burn.arrival).all()
    live.step(flames_on(burner, 0.45), [burner, plate], 2.0)  # 45 cm: they lick it
    arrival = plate.burn.arrival
    assert np.isfinite(arrival).all() and arrival.min() >= 2.0  # from now, not from when the burner caught
    assert live.catches == 0  # no flare: the flames' own reach
    np.testing.assert_array_equal(live.fire.surfaces[0].flame_heights.max(), 0.45)
