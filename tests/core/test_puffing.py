"""Puffing: the ring vortex element against a brute-force geometric construction, the rings' shedding and
rise, and the spectrum of the upper flame: one clear peak at 1.5/√D for fires of 0.25, 1 and 4 m, which the
same fires with puffing off do not show."""

import math

import numpy as np
import pytest

from blender_fire_addon.core import (
    FireSettings,
    Footprint,
    PuffRings,
    PuffSettings,
    RingVortices,
    Simulation,
    SurfaceSource,
    VelocityField,
    buoyant_speed,
    expected_flame_height,
    puff_frequency,
    ring_velocity,
    shapes,
    vortex_profile,
)
from blender_fire_addon.core.density import voxelize
from blender_fire_addon.core.grid import GridSpec
from blender_fire_addon.core.metrics import band_amplitude, density_above, flame_top, spectral_peak
from blender_fire_addon.core.noise import PerlinNoise
from tests.support.settings import CALM_FIELD


def one_ring(centre=(0.2, -0.1, 0.5), axis=(0.0, 0.0, 1.0), radius=0.6, power=2.0, core=0.2, falloff=0.15, reach=0.5):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return RingVortices(
        np.array([centre], float),
        axis[None, :],
        np.array([radius]),
        np.array([power]),
        np.array([core]),
        np.array([falloff]),
        np.array([reach]),
    )


def brute_force_ring(points, ring, angles=20000):
    """Each point: the nearest of many points on the ring's core circle, the offset m from it and the
    circle's tangent t there; v = P·shape(s)·fade(s) · (t × m)/s."""
    c, a, big_r = ring.centres[0], ring.axes[0], ring.ring_radii[0]
    u = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(a, u)
    theta = np.linspace(0, 2 * np.pi, angles, endpoint=False)
    circle = c + big_r * (np.cos(theta)[:, None] * u + np.sin(theta)[:, None] * w)
    tangent = -np.sin(theta)[:, None] * u + np.cos(theta)[:, None] * w
    out = np.zeros((len(points), 3))
    for i, x in enumerate(points):  # reference: a loop on purpose
        n = np.argmin(((circle - x) ** 2).sum(axis=1))
        m = x - circle[n]
        s = np.linalg.norm(m)
        speed = vortex_profile(s, ring.powers[0], ring.reaches[0], ring.core_radii[0], ring.falloffs[0])
        out[i] = speed * np.cross(tangent[n], m) / max(s, 1e-12)
    return out


def test_ring_velocity_matches_a_brute_force_construction():
    ring = one_ring(axis=(0.3, -0.2, 1.0))
    points = np.random.default_rng(4).uniform(-1.2, 1.2, (1000, 3)) + ring.centres[0]
    fast = ring_velocity(points, ring)
    assert np.count_nonzero(np.abs(fast).sum(axis=1)) > 150
    np.testing.assert_allclose(fast, brute_force_ring(points, ring), atol=2e-3)


def test_a_ring_rises_through_its_middle_draws_in_below_and_throws_out_above():
    ring = one_ring(centre=(0.0, 0.0, 0.0))
    inner, outer = [[0.45, 0.0, 0.0]], [[0.75, 0.0, 0.0]]
    below, above = [[0.6, 0.0, -0.1]], [[0.6, 0.0, 0.1]]
    assert ring_velocity(inner, ring)[0, 2] > 0.5 and ring_velocity(outer, ring)[0, 2] < -0.5
    assert ring_velocity(below, ring)[0, 0] < -0.5 and ring_velocity(above, ring)[0, 0] > 0.5
    # Zero on the axis and beyond the reach; continuous across the core's edge and the reach.
    assert np.all(ring_velocity([[0.0, 0.0, 0.0], [0.0, 0.0, 0.3], [1.2, 0.0, 0.0]], ring) == 0.0)
    s = np.linspace(0.0, 0.6, 6001)
    track = ring_velocity(np.stack([0.6 - s, np.zeros_like(s), np.zeros_like(s)], axis=-1), ring)
    assert np.abs(np.diff(track[:, 2])).max() < 2e-3


def test_the_velocity_field_adds_the_rings_but_not_to_the_field_that_carries_them():
    ring = one_ring()
    field = VelocityField(CALM_FIELD, PerlinNoise(0), 0.0, rings=ring)
    points = np.array([[0.65, -0.1, 0.5], [0.2, 0.3, 0.6]])
    np.testing.assert_allclose(field.velocity(points, np.zeros(2)), ring_velocity(points, ring))
    np.testing.assert_array_equal(field.velocity(points, np.zeros(2), include_vortex_particles=False), 0.0)


def test_rings_are_shed_once_per_period_at_the_fire_and_rise_with_the_plume():
    settings = PuffSettings(jitter=0.0, lifetime=2.5, birth_height=0.2)
    fire = Footprint(centre=np.array([1.0, 2.0, 0.5]), lowest=0.5, diameter=4.0)
    period = 1.0 / puff_frequency(settings, 4.0)
    assert period == pytest.approx(2.0 / 1.5)
    rings, rng, dt = PuffRings(), np.random.default_rng(0), 0.01
    births = []
    for step in range(1, 601):
        t = step * dt
        if len(rings):
            rise = np.zeros((len(rings), 3))
            rise[:, 2] = buoyant_speed(rings.age, 9.0, 3.0)
            rings.advance(dt, rise)
        before = len(rings)
        rings.shed(rng, t, settings, fire, 4.0)
        if len(rings) > before:
            births.append(t)
    np.testing.assert_allclose(np.diff(births), period, atol=dt)
    assert len(rings) == sum(6.0 - b < 2.5 * period for b in births)  # each lives 2.5 periods
    elements = rings.elements(settings)
    np.testing.assert_allclose(elements.ring_radii, settings.ring_radius * 4.0)
    np.testing.assert_allclose(elements.centres[:, :2], [[1.0, 2.0]] * len(rings))
    # The youngest ring rose as gas of its age does: ∫ w dτ, w the buoyant speed (Euler sums, to the step).
    age = rings.age[-1]
    tau = np.arange(1, int(round(age / dt)) + 1) * dt
    risen = float(buoyant_speed(tau - dt, 9.0, 3.0).sum() * dt)
    assert elements.centres[-1, 2] == pytest.approx(0.5 + 0.2 * 4.0 + risen, abs=0.02)
    settings_off = PuffSettings(strength=0.0)
    rings.shed(rng, 7.0, settings_off, fire, 4.0)
    assert math.isnan(rings.next_shedding)


def upper_flame_series(side, periods=12, resolution=24, seed=1, puffing=True):
    """The upper flame's density (above half the median flame top) per frame at 24 fps, after two periods of
    settling, of the default fire on a ``side`` m plane (``puffing`` False: with puffing off); and its puffing
    frequency."""
    settings = FireSettings(seed=seed)
    if not puffing:
        settings = settings.replace(puffing={"strength": 0.0})
    sim = Simulation(settings, [SurfaceSource(*shapes.plane((side, side), (4, 4))[:2])])
    f = puff_frequency(settings.puffing, side)
    flames = expected_flame_height(settings.size, side)  # the default fuel's (Heskestad's) height, not 1.5 × side
    grid = GridSpec.from_resolution(
        (-side / 2 - 0.6 * flames, -side / 2 - 0.6 * flames, -0.1 * flames),
        (side / 2 + 0.6 * flames, side / 2 + 0.6 * flames, 1.6 * flames),
        resolution,
    )
    frames = int(round((periods + 2) / f * 24))
    settle = int(round(2 / f * 24))
    volumes = []
    for frame in range(frames):
        sim.step()
        sim.step()
        if frame >= settle:
            volumes.append(voxelize(sim.frame(), grid))
    top = np.nanmedian([flame_top(v) for v in volumes])
    return np.array([density_above(v, 0.5 * top) for v in volumes]), f, top


PULSE = 0.25
"""Least rms pulse of the upper flame within ±25 % of f, over its mean. Measured (seed 1, 24 voxels): 0.39,
0.45 and 0.35 at 0.25, 1 and 4 m with puffing; 0.11, 0.12 and 0.10 with puffing off, whose start-up ringing
still put a peak near 1.5 Hz at 1 m, enough for the peak and share alone (share 0.44–0.5)."""


def puffs_at(series, f):
    """Whether ``series`` (24 fps) puffs at ``f``: its strongest 0.3–6 Hz bin within ±25 % of f, most of that
    band's power near f, and a pulse there of at least PULSE of its mean."""
    peak, share = spectral_peak(series, 24.0, f)
    return abs(peak - f) <= 0.25 * f and share > 0.5 and band_amplitude(series, 24.0, f) >= PULSE


@pytest.mark.parametrize("side", [0.25, 1.0, 4.0])
def test_the_upper_flame_puffs_at_one_and_a_half_over_root_d(side):
    series, f, top = upper_flame_series(side)
    # Flames 1–2 fire widths tall at 1 m (Heskestad: 1.5–2.4 m); at other sizes the same share of the default
    # fuel's height (Heskestad's: 2.3 widths at 0.25 m, 0.9 at 4 m), 1/1.5 to 2.2/1.5 of it.
    flames = expected_flame_height(FireSettings().size, side)
    assert flames / 1.5 < top < flames * 2.2 / 1.5
    peak, share = spectral_peak(series, 24.0, f)
    assert abs(peak - f) <= 0.25 * f
    assert share > 0.5  # most of the 0.3–6 Hz power within ±25 % of f
    assert band_amplitude(series, 24.0, f) >= PULSE
    assert puffs_at(series, f)


@pytest.mark.parametrize("side", [0.25, 1.0, 4.0])
def test_with_puffing_off_the_test_above_fails(side):
    """The puffing test can fail: the same fires with puffing off do not pass it at any size."""
    series, f, _ = upper_flame_series(side, puffing=False)
    assert not puffs_at(series, f)
