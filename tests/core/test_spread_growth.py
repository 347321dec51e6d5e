"""A front that speeds up as its flames grow (core/spread_growth.py): v(d) = v₀ · min(1 + d / L, S), so the
time to run d is (L / s) ln(1 + d / L) until the cap, then d / (S·s) more; on a floor every way alike, up a
wall on the clock of its fastest (upward) part; every seed starts small on its own clock."""

import numpy as np
import pytest

from blender_fire_addon.core import FireSettingsError, SpreadSettings, SurfaceFront, shapes
from blender_fire_addon.core.spread_growth import FrontGrowth

SPEED, CAP, LENGTH = 0.1, 4.0, 0.1


def expected(d, fastest=SPEED):
    """Seconds for the front to run ``d`` m where it runs at ``fastest`` m/s at the set speed."""
    d = np.asarray(d, float)
    capped_at = (CAP - 1.0) * LENGTH
    growing = LENGTH / fastest * np.log1p(np.minimum(d, capped_at) / LENGTH)
    return growing + np.maximum(d - capped_at, 0.0) / (CAP * fastest)


def grown(**extra):
    return SpreadSettings(SPEED, max_speedup=CAP, growth_length=LENGTH, **extra)


def test_the_speed_grows_with_the_distance_run_up_to_its_cap():
    growth = FrontGrowth(CAP, LENGTH, SPEED)
    d = np.linspace(0.0, 1.0, 20001)
    t = growth.elapsed(d / SPEED)
    speed = np.diff(d) / np.diff(t)
    np.testing.assert_allclose(speed, SPEED * np.minimum(1.0 + d[:-1] / LENGTH, CAP), rtol=1e-3)
    assert speed[0] == pytest.approx(SPEED, rel=1e-3) and speed[-1] == pytest.approx(CAP * SPEED, rel=1e-6)
    assert FrontGrowth.of(SpreadSettings(SPEED), SPEED) is None  # Max Speed-Up 1: the speed as set


def test_a_floor_lit_at_its_centre_follows_the_growth_formula_every_way():
    vertices, triangles, _ = shapes.plane((2.0, 2.0), (120, 120))
    front = SurfaceFront(vertices, triangles, grown())
    front.ignite((0.0, 0.0, 0.0), 0.0)
    arrival = front.spread()
    r = np.linalg.norm(vertices[:, :2], axis=1)
    inside = (r > 0.3) & (r < 0.95)
    np.testing.assert_allclose(arrival[inside], expected(r[inside]), rtol=0.04)
    # Faster than the steady front everywhere past the start, and at most the cap's times faster.
    steady = SurfaceFront(vertices, triangles, SpreadSettings(SPEED))
    steady.ignite((0.0, 0.0, 0.0), 0.0)
    base = steady.spread()
    assert np.all(arrival[inside] < base[inside]) and np.all(arrival[inside] > base[inside] / CAP)
    np.testing.assert_array_equal(front.base, base)  # the same field at the set speeds beneath


def test_up_a_wall_the_front_grows_on_its_upward_clock():
    vertices, triangles, _ = shapes.plane((1.0, 1.0), (60, 60))
    wall = vertices[:, [0, 2, 1]] + [0.0, 0.0, 0.5]  # standing, its bottom edge at z = 0
    front = SurfaceFront(wall, triangles, grown(upward_factor=20.0))
    front.ignite((0.0, 0.0, 0.0), 0.0)
    arrival = front.spread()
    up = (np.abs(wall[:, 0]) < 1e-9) & (wall[:, 2] > 0.2)
    np.testing.assert_allclose(arrival[up], expected(wall[up, 2], fastest=20 * SPEED), rtol=0.03)
    # Sideways the same clock: 0.3 m sideways takes as long as 6 m up would.
    side = (np.abs(wall[:, 2]) < 1e-9) & (np.abs(np.abs(wall[:, 0]) - 0.3) < 1e-9)
    np.testing.assert_allclose(arrival[side], expected(0.3 * 20, fastest=20 * SPEED), rtol=0.03)


def test_a_later_seed_starts_small_on_its_own_clock_and_a_resumed_front_continues_the_same():
    vertices, triangles, _ = shapes.plane((4.0, 1.0), (160, 40))
    front = SurfaceFront(vertices, triangles, grown())
    front.ignite((-2.0, 0.0, 0.0), 0.0)
    front.spread()
    saved = front.state()
    front.ignite((2.0, 0.0, 0.0), 5.0)  # the far end, later
    arrival = front.spread()
    d = np.linalg.norm(vertices[:, :2] - (2.0, 0.0), axis=1)
    near = (d > 0.2) & (d < 0.45)
    np.testing.assert_allclose(arrival[near], 5.0 + expected(d[near]), rtol=0.04)
    resumed = SurfaceFront(vertices, triangles, grown())
    resumed.set_state(saved)
    resumed.ignite((2.0, 0.0, 0.0), 5.0)
    np.testing.assert_array_equal(resumed.spread(), arrival)


def test_bad_growth_settings_are_refused():
    with pytest.raises(FireSettingsError, match="max_speedup"):
        SpreadSettings(SPEED, max_speedup=0.5)
    with pytest.raises(FireSettingsError, match="growth_length"):
        SpreadSettings(SPEED, max_speedup=2.0, growth_length=0.0)
