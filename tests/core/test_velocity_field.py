"""Each part of the velocity field against its formula (paper §3.3, model-notes §4)."""

import numpy as np
import pytest

from blender_fire_addon.core import (
    FieldSettings,
    FlowElements,
    FlowPrimitive,
    PerlinNoise,
    VelocityField,
    buoyant_speed,
    element_velocity,
    turbulence,
)

RNG = np.random.default_rng(12)


def field(**changes):
    base = {"buoyancy": 0.0, "noise_amplitude": 0.0}
    base.update(changes)
    return VelocityField(FieldSettings(**base), PerlinNoise(0), time=0.0)


def test_buoyancy_accelerates_then_reaches_its_terminal_speed():
    a, v_max = 9.0, 3.0
    tau = np.array([0.0, 1e-4, 0.05, 0.3, 10.0])
    w = buoyant_speed(tau, a, v_max)
    np.testing.assert_allclose(w, v_max * (1 - np.exp(-a * tau / v_max)))
    assert w[0] == 0.0
    np.testing.assert_allclose(w[1], a * tau[1], rtol=1e-3)  # constant acceleration at first
    np.testing.assert_allclose(w[-1], v_max, rtol=1e-9)
    v = field(buoyancy=a, buoyancy_max_speed=v_max).velocity(RNG.random((5, 3)), tau)
    np.testing.assert_allclose(v[:, :2], 0.0)
    np.testing.assert_allclose(v[:, 2], w)


def test_negative_buoyancy_sinks_towards_minus_the_terminal_speed():
    """The form is odd in the acceleration: heavy gas sinks as light gas rises, never faster than V (the old
    V·(1 − exp(−aτ/V)) gave −57 m/s after 1 s at a = −9, V = 3, and −9.8e6 m/s after 5 s)."""
    v_max = 3.0
    tau = np.array([0.0, 1e-4, 0.3, 1.0, 2.0, 5.0, 100.0, 1e6])
    for a in (0.5, 9.0, 1000.0):
        up, down = buoyant_speed(tau, a, v_max), buoyant_speed(tau, -a, v_max)
        np.testing.assert_array_equal(down, -up)
        np.testing.assert_allclose(up, v_max * (1 - np.exp(-a * tau / v_max)), rtol=1e-12)
        assert np.all(np.isfinite(down)) and np.all(np.abs(down) <= v_max)
        np.testing.assert_allclose(down[1], -a * tau[1], rtol=0.02)  # −a·τ at first
    np.testing.assert_allclose(buoyant_speed(1.0, -9.0, v_max), -v_max * (1 - np.exp(-3.0)))
    assert np.all(buoyant_speed(tau, 0.0, v_max) == 0.0)
    v = field(buoyancy=-1000.0, buoyancy_max_speed=v_max).velocity(RNG.random((8, 3)), tau)
    np.testing.assert_allclose(v[:, 2], -v_max * -np.expm1(-1000.0 * tau / v_max))


def test_wind_is_added_everywhere():
    v = field(wind=(1.0, -2.0, 0.5)).velocity(RNG.random((7, 3)) * 10, np.zeros(7))
    np.testing.assert_allclose(v, np.tile([1.0, -2.0, 0.5], (7, 1)))


@pytest.mark.parametrize("kind,sign", [("SOURCE", 1.0), ("SINK", -1.0)])
def test_source_and_sink_speed_is_linear_in_distance_and_zero_beyond_the_radius(kind, sign):
    centre = np.array([0.5, -0.2, 1.0])
    prim = FlowPrimitive(kind, position=centre, power=2.0, radius=1.5)
    directions = RNG.normal(size=(6, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    distances = np.array([0.1, 0.5, 1.0, 1.49, 1.6, 3.0])
    points = centre + directions * distances[:, None]
    v = field(primitives=(prim,)).velocity(points, np.zeros(6))
    expected_speed = sign * 2.0 * np.clip(1 - distances / 1.5, 0, None)
    np.testing.assert_allclose(v, directions * expected_speed[:, None], atol=1e-12)


def vortex_case():
    axis = np.array([1.0, 1.0, 0.5])
    axis /= np.linalg.norm(axis)
    return FlowPrimitive(
        "VORTEX", position=(0.2, 0.1, -0.3), power=1.5, radius=2.0, axis=axis, core_radius=0.4, falloff=0.6
    ), axis


def in_plane_points(prim, axis, radii):
    u = np.cross(axis, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    return np.asarray(prim.position) + np.outer(radii, u), u


def test_vortex_is_solid_rotation_in_its_core_and_exponential_outside_faded_to_zero_at_the_radius():
    prim, axis = vortex_case()
    radii = np.array([0.05, 0.2, 0.39, 0.41, 0.8, 1.5, 1.99, 2.5])
    points, u = in_plane_points(prim, axis, radii)
    v = field(primitives=(prim,)).velocity(points, np.zeros(len(radii)))
    tangent = np.cross(axis, u)
    speed = v @ tangent
    expected = np.where(
        radii < 0.4, 1.5 * radii / 0.4, 1.5 * np.exp(-(radii - 0.4) / 0.6) * np.clip((2.0 - radii) / (2.0 - 0.4), 0, 1)
    )
    np.testing.assert_allclose(speed, expected, atol=1e-12)
    np.testing.assert_allclose(v - np.outer(speed, tangent), 0.0, atol=1e-12)  # purely tangential


def test_vortex_speed_is_continuous_at_the_core_edge_and_the_radius():
    prim, axis = vortex_case()
    eps = 1e-7
    radii = np.array([0.4 - eps, 0.4 + eps, 2.0 - eps, 2.0 + eps])
    points, u = in_plane_points(prim, axis, radii)
    speed = np.linalg.norm(field(primitives=(prim,)).velocity(points, np.zeros(4)), axis=1)
    assert abs(speed[0] - speed[1]) < 1e-5
    assert speed[2] < 1e-5 and speed[3] == 0.0


@pytest.mark.parametrize("core_fraction", [0.05, 0.3, 0.75, 0.8, 0.95, 1.0])
def test_vortex_speed_is_continuous_for_every_core_fraction(core_fraction):
    """A core filling (nearly) the whole radius still falls to zero continuously at R: no speed jump from P
    to 0 (the fade is at least R/4 wide)."""
    radius, power, falloff = 2.0, 1.5, 0.6
    core = core_fraction * radius
    prim = FlowPrimitive(
        "VORTEX",
        position=(0.2, 0.1, -0.3),
        power=power,
        radius=radius,
        axis=(1.0, 1.0, 0.5),
        core_radius=core,
        falloff=falloff,
    )
    axis = np.asarray(prim.axis)
    step = radius * 1e-4
    radii = np.arange(0.0, 1.2 * radius, step)
    points, u = in_plane_points(prim, axis, radii)
    speed = field(primitives=(prim,)).velocity(points, np.zeros(len(radii))) @ np.cross(axis, u)
    width = max(radius - core, radius / 4)
    expected = (
        power
        * np.where(radii < core, radii / core, np.exp(-(radii - core) / falloff))
        * np.clip((radius - radii) / width, 0, 1)
    )
    np.testing.assert_allclose(speed, expected, atol=1e-12)
    # Lipschitz: the profile's slope is at most P·(1/r_c + 1/λ) + P/W, so neighbours differ by at most that × step.
    slope = power * (1 / core + 1 / falloff + 1 / width)
    assert np.abs(np.diff(speed)).max() <= slope * step * (1 + 1e-9)
    assert speed[radii > radius * (1 + 1e-9)].max() == 0.0 and speed.max() > 0.1 * power


def test_vortex_fades_off_its_plane_and_vanishes_outside_its_sphere():
    prim, axis = vortex_case()
    points, u = in_plane_points(prim, axis, np.full(3, 0.8))
    points = points + np.outer([0.0, 0.6, 1.9], axis)
    speed = np.linalg.norm(field(primitives=(prim,)).velocity(points, np.zeros(3)), axis=1)
    assert speed[0] > speed[1] > 0.0
    assert speed[2] == 0.0  # distance sqrt(0.8² + 1.9²) > 2


def dense_reference(points, prims):
    """Every point against every primitive, straight from the formulas (no culling)."""
    from blender_fire_addon.core import radial_profile, vortex_profile

    total = np.zeros_like(points)
    for p in prims:
        o = points - np.asarray(p.position)
        d = np.linalg.norm(o, axis=1)
        if p.kind == "VORTEX":
            axis = np.asarray(p.axis)
            along = o @ axis
            radial = o - np.outer(along, axis)
            r = np.linalg.norm(radial, axis=1)
            speed = vortex_profile(r, p.power, p.radius, p.core_radius, p.falloff, d)
            total += np.cross(axis, radial) / np.maximum(r, 1e-300)[:, None] * speed[:, None]
        else:
            power = p.power if p.kind == "SOURCE" else -p.power
            total += o / np.maximum(d, 1e-300)[:, None] * radial_profile(d, power, p.radius)[:, None]
    return total


def test_culled_evaluation_equals_the_sum_over_every_element():
    prims = [
        FlowPrimitive(
            kind,
            position=RNG.uniform(-1, 1, 3),
            power=RNG.uniform(0.5, 2),
            radius=RNG.uniform(0.5, 1),
            axis=RNG.normal(size=3),
            core_radius=0.1,
            falloff=0.2,
        )
        for kind in ("SOURCE", "SINK", "VORTEX", "VORTEX", "SOURCE")
    ]
    points = RNG.uniform(-1.5, 1.5, (400, 3))
    culled = element_velocity(points, FlowElements.from_primitives(prims))
    np.testing.assert_allclose(culled, dense_reference(points, prims), atol=1e-12)
    assert np.count_nonzero(np.linalg.norm(culled, axis=1)) > 50


def test_noise_is_continuous_bounded_and_seeded():
    noise = PerlinNoise(3)
    x = np.linspace(0, 20, 200001)
    values = noise(x, 0.37, 1.91)
    assert np.abs(np.diff(values)).max() < 5e-4  # step 1e-4: no jumps
    assert values.min() > -1.05 and values.max() < 1.05
    assert values.std() > 0.1
    assert np.array_equal(noise(x, 0.37, 1.91), PerlinNoise(3)(x, 0.37, 1.91))
    assert not np.allclose(values, PerlinNoise(4)(x, 0.37, 1.91))
    np.testing.assert_allclose(noise(np.arange(5.0), np.arange(5.0), np.arange(5.0)), 0.0, atol=1e-7)  # lattice


def test_vector_noise_channels_are_uncorrelated():
    v = PerlinNoise(1).vector(RNG.uniform(0, 30, (20000, 3)))
    corr = np.corrcoef(v.T)
    assert np.all(np.abs(corr[np.triu_indices(3, 1)]) < 0.1)


def test_turbulence_moves_upward_through_the_noise_field_in_time():
    noise = PerlinNoise(5)
    points = RNG.uniform(-1, 1, (50, 3))
    scale, rate, dt = 0.3, 2.0, 0.1
    now = turbulence(noise, points, 0.0, 1.0, scale, rate)
    later_above = turbulence(noise, points + [0, 0, rate * scale * dt], dt, 1.0, scale, rate)
    np.testing.assert_allclose(later_above, now, atol=1e-5)
    later_same_place = turbulence(noise, points, dt, 1.0, scale, rate)
    assert np.abs(later_same_place - now).max() > 1e-2
    np.testing.assert_allclose(turbulence(noise, points, 0.0, 2.5, scale, rate), 2.5 * now, rtol=1e-6)


def test_turbulence_is_part_of_the_field():
    settings = FieldSettings(buoyancy=0.0, noise_amplitude=0.7, noise_scale=0.2, noise_rate=1.0)
    noise = PerlinNoise(0)
    points = RNG.uniform(-1, 1, (20, 3))
    v = VelocityField(settings, noise, time=0.4).velocity(points, np.zeros(20))
    np.testing.assert_allclose(v, turbulence(noise, points, 0.4, 0.7, 0.2, 1.0), atol=1e-6)
