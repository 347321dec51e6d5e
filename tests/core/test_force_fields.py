"""Blender's force fields as velocity terms (core/force_fields.py), each against its formula written plainly.

The references below work one point at a time, straight from Blender's effector rules as the module
docstring states them (and tests/blender/test_force_field_semantics.py checks against Blender itself).
"""

import math

import numpy as np
import pytest

from blender_fire_addon.core import (
    FieldSettings,
    FieldWeights,
    FireSettings,
    FireSettingsError,
    ForceField,
    ForceFieldSet,
    PerlinNoise,
    Simulation,
    SurfaceSource,
    VelocityField,
    shapes,
)
from blender_fire_addon.core.force_fields import GRAVITATION_CORE_RADIUS, drag_factor, gravitation_core_radius
from tests.support.settings import NO_PUFFING, NO_VORTICES

RNG = np.random.default_rng(21)
NOISE = PerlinNoise(4)


def rotation(ax, ay, az):
    cx, sx, cy, sy, cz, sz = math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay), math.cos(az), math.sin(az)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def matrix(location=(0.3, -0.4, 0.2), angles=(0.5, -0.3, 1.2), scale=1.0):
    m = np.eye(4)
    m[:3, :3] = rotation(*angles) * scale
    m[:3, 3] = location
    return m


def falloff_of(q, use_min, lo, use_max, hi, power):
    if use_max and q > hi:
        return 0.0
    if use_min and q < lo:
        return 1.0
    return (1.0 + q - (lo if use_min else 0.0)) ** -power


def reference_falloff(f: ForceField, x):
    """Blender's effector falloff at one point, written out."""
    m = f.matrix
    o, z = m[:3, 3], m[:3, 2] / np.linalg.norm(m[:3, 2])
    v = x - o
    h = float(v @ z)
    radial = v - h * z
    if f.shape == "POINT":
        offset = v
    elif f.shape == "LINE" or f.kind == "VORTEX":
        offset = radial
    else:
        offset = h * z
    if f.z_direction == "POSITIVE" and h < 0 or f.z_direction == "NEGATIVE" and h > 0:
        return 0.0, offset, v, z, radial
    if f.falloff_type == "SPHERE":
        value = falloff_of(
            np.linalg.norm(offset),
            f.use_min_distance,
            f.distance_min,
            f.use_max_distance,
            f.distance_max,
            f.falloff_power,
        )
    else:
        value = falloff_of(
            abs(h), f.use_min_distance, f.distance_min, f.use_max_distance, f.distance_max, f.falloff_power
        )
        if f.falloff_type == "TUBE":
            q = np.linalg.norm(radial)
        else:
            q = math.degrees(math.acos(max(-1.0, min(1.0, h / np.linalg.norm(v)))))
        value *= falloff_of(q, f.use_radial_min, f.radial_min, f.use_radial_max, f.radial_max, f.radial_falloff)
    return value, offset, v, z, radial


def reference_velocity(f: ForceField, x, weight=1.0, response_time=1.0):
    """The engine's documented velocity of one field at one point (no drag)."""
    falloff, offset, v, z, radial = reference_falloff(f, x)
    falloff *= weight
    time = 1.0 / f.flow if f.flow > 0 else response_time
    s = f.strength * falloff
    if f.kind == "WIND":
        return time * s * z
    if f.kind == "FORCE":
        d = np.linalg.norm(offset)
        if f.use_gravity_falloff:  # Blender's s/d² outside the core ball, s·d/r_c³ inside it
            core = f.distance_min if f.use_min_distance and f.distance_min > 0 else GRAVITATION_CORE_RADIUS
            s = s / d**2 if d >= core else s * d / core**3
        return time * s * offset / d
    if f.kind == "VORTEX" and f.shape == "POINT":
        spin = np.cross(z, offset)
        return time * s * np.linalg.norm(offset) * spin / np.linalg.norm(spin)
    if f.kind == "VORTEX":
        # Steady spiral of u' = ω (z × v) − ω² r − (1 + k) u: Ω = ω/u, λ = (1 + k − u)/2,
        # u⁴ + (4ω² − (1 + k)²) u² − 4ω² = 0.
        omega, damping = s, 1.0 + f.flow * falloff
        b = damping**2 - 4 * omega**2
        u = math.sqrt((b + math.sqrt(b * b + 16 * omega**2)) / 2)
        return omega / u * np.cross(z, v) - (damping - u) / 2 * radial
    raise AssertionError(f.kind)


POINTS = RNG.uniform(-2.0, 2.0, (40, 3))

CASES = [
    ForceField("WIND", matrix(), strength=2.0, falloff_power=2.0),
    ForceField("WIND", matrix(), strength=-1.0, flow=0.5, shape="POINT", use_max_distance=True, distance_max=2.0),
    ForceField("FORCE", matrix(), strength=1.5, falloff_power=1.0),
    ForceField(
        "FORCE", matrix(), strength=1.5, shape="PLANE", use_min_distance=True, distance_min=0.4, falloff_power=2.0
    ),
    ForceField(
        "FORCE",
        matrix(),
        strength=1.0,
        shape="LINE",
        falloff_type="TUBE",
        falloff_power=1.0,
        use_radial_max=True,
        radial_max=1.5,
        radial_falloff=2.0,
    ),
    ForceField(
        "FORCE",
        matrix(),
        strength=1.0,
        falloff_type="CONE",
        falloff_power=0.5,
        use_radial_min=True,
        radial_min=20.0,
        use_radial_max=True,
        radial_max=70.0,
        radial_falloff=1.0,
    ),
    ForceField("FORCE", matrix(), strength=1.0, use_gravity_falloff=True, z_direction="POSITIVE"),
    ForceField("FORCE", matrix(), strength=-1.0, use_gravity_falloff=True, use_min_distance=True, distance_min=1.2),
    ForceField("VORTEX", matrix(), strength=1.2, shape="POINT", falloff_power=1.0, z_direction="NEGATIVE"),
    ForceField("VORTEX", matrix(), strength=1.2),
    ForceField("VORTEX", matrix(), strength=0.7, flow=1.5, falloff_type="TUBE", use_radial_max=True, radial_max=1.2),
]


@pytest.mark.parametrize("field", CASES, ids=[f"{f.kind}-{i}" for i, f in enumerate(CASES)])
def test_each_field_velocity_follows_its_formula(field):
    fields = ForceFieldSet([field], FieldWeights(), 0.7, NOISE)
    got = fields.velocity(POINTS, np.zeros_like(POINTS))
    expected = np.array([reference_velocity(field, x, response_time=0.7) for x in POINTS])
    assert np.abs(expected).max() > 0.05
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)


def test_a_plain_wind_of_flow_one_is_a_wind_of_its_strength_along_the_objects_z():
    m = matrix()
    wind = ForceField("WIND", m, strength=5.0)
    assert wind.flow == 1.0 and wind.shape == "PLANE"  # Blender's defaults for a Wind
    got = ForceFieldSet([wind], FieldWeights(), 3.0, NOISE).velocity(POINTS, np.zeros_like(POINTS))
    np.testing.assert_allclose(got, np.tile(5.0 * m[:3, 2], (len(POINTS), 1)), atol=1e-12)


def test_turbulence_is_noise_times_strength_moving_with_the_object_unless_global():
    offset = np.array([0.7, -0.2, 0.4])
    for use_global in (False, True):
        here = ForceField(
            "TURBULENCE", matrix((0, 0, 0), (0, 0, 0)), strength=2.0, size=0.5, use_global_coords=use_global
        )
        there = ForceField(
            "TURBULENCE", matrix(offset, (0, 0, 0)), strength=2.0, size=0.5, use_global_coords=use_global
        )
        a = ForceFieldSet([here], FieldWeights(), 1.0, NOISE).velocity(POINTS, np.zeros_like(POINTS))
        b = ForceFieldSet([there], FieldWeights(), 1.0, NOISE).velocity(POINTS + offset, np.zeros_like(POINTS))
        if use_global:
            assert np.abs(a - b).max() > 0.05  # the pattern stays in the world
        else:
            np.testing.assert_allclose(a, b, atol=1e-5)  # the pattern moves with the object
    samples = RNG.uniform(-20, 20, (4000, 3))
    unit = ForceField("TURBULENCE", strength=1.0, size=0.3)
    v = ForceFieldSet([unit], FieldWeights(), 1.0, NOISE).velocity(samples, np.zeros_like(samples))
    assert 0.12 < np.sqrt((v**2).mean()) < 0.24  # Blender's own: 0.17 (tests/blender)
    big = ForceField("TURBULENCE", strength=3.0, size=0.3)
    v3 = ForceFieldSet([big], FieldWeights(), 1.0, NOISE).velocity(samples, np.zeros_like(samples))
    np.testing.assert_allclose(v3, 3.0 * v, atol=1e-5)


def test_drag_scales_the_gas_velocity_to_its_steady_speed():
    base = RNG.normal(size=(40, 3)) * 2.0
    drag = ForceField("DRAG", matrix(), linear_drag=0.6, quadratic_drag=0.3, falloff_power=1.0)
    got = ForceFieldSet([drag], FieldWeights(), 0.5, NOISE).velocity(POINTS, base)
    for x, u0, u in zip(POINTS, base, got):
        f = reference_falloff(drag, x)[0]
        s0, s = np.linalg.norm(u0), np.linalg.norm(u)
        # Pulled to u0 at rate 1/T, held by deceleration f·(linear·s² + quadratic·s) (Blender's convention).
        assert (s0 - s) / 0.5 == pytest.approx(f * (0.6 * s * s + 0.3 * s), rel=1e-9, abs=1e-12)
        np.testing.assert_allclose(np.cross(u, u0), 0.0, atol=1e-12)  # direction kept
    np.testing.assert_allclose(drag_factor(np.array([2.0]), 0.0, 1.0, 1.0), 0.5)  # linear only: 1/(1 + T·B)
    clamped = ForceField("DRAG", linear_drag=50.0, quadratic_drag=0.0)
    two = ForceField("DRAG", linear_drag=2.0, quadratic_drag=0.0)
    a = ForceFieldSet([clamped], FieldWeights(), 1.0, NOISE).velocity(POINTS, base)
    b = ForceFieldSet([two], FieldWeights(), 1.0, NOISE).velocity(POINTS, base)
    np.testing.assert_allclose(a, b)  # Blender clamps drag coefficients to 2


def test_weights_scale_each_kind_like_mantaflows_field_weights():
    wind = ForceField("WIND", matrix(), strength=2.0, falloff_power=1.0)
    force = ForceField("FORCE", matrix(), strength=1.0, falloff_power=1.0)
    weights = FieldWeights(all=0.5, wind=3.0, force=-2.0)
    got = ForceFieldSet([wind, force], weights, 1.0, NOISE).velocity(POINTS, np.zeros_like(POINTS))
    expected = np.array([reference_velocity(wind, x, 1.5) + reference_velocity(force, x, -1.0) for x in POINTS])
    np.testing.assert_allclose(got, expected, atol=1e-12)
    off = ForceFieldSet([wind], FieldWeights(wind=0.0), 1.0, NOISE)
    np.testing.assert_array_equal(off.velocity(POINTS, np.ones_like(POINTS)), np.ones_like(POINTS))


def test_velocity_field_adds_the_force_fields_to_its_other_terms():
    wind = ForceField("WIND", matrix(), strength=1.5, falloff_power=1.0)
    plain = FieldSettings(wind=(0.3, 0.0, 0.0))
    with_field = FieldSettings(wind=(0.3, 0.0, 0.0), force_fields=(wind,), force_response_time=2.0)
    tau = RNG.uniform(0, 0.5, len(POINTS))
    a = VelocityField(plain, NOISE, 0.4).velocity(POINTS, tau)
    b = VelocityField(with_field, NOISE, 0.4).velocity(POINTS, tau)
    expected = np.array([reference_velocity(wind, x, response_time=2.0) for x in POINTS])
    np.testing.assert_allclose(b - a, expected, atol=1e-9)  # flow 1 (a Wind's default): response time unused


@pytest.mark.parametrize(
    "changes,message",
    [
        (dict(kind="GRAVITY"), "force field kind"),
        (dict(kind="VORTEX", shape="LINE"), "vortex field shape"),
        (dict(kind="WIND", transform=np.eye(3)), "wind field transform"),
        (dict(kind="FORCE", flow=-1.0), "force field flow"),
        (dict(kind="FORCE", falloff_power=11.0), "falloff_power"),
        (dict(kind="FORCE", falloff_type="BOX"), "falloff_type"),
        (dict(kind="FORCE", strength=float("nan")), "force field strength"),
    ],
)
def test_bad_force_field_values_name_the_parameter(changes, message):
    with pytest.raises(FireSettingsError, match=message):
        ForceField(**changes)


def test_bad_weights_and_settings_name_the_parameter():
    with pytest.raises(FireSettingsError, match="field weight wind"):
        FieldWeights(wind=500.0)
    with pytest.raises(FireSettingsError, match="force_fields must hold ForceField"):
        FieldSettings(force_fields=("WIND",))
    with pytest.raises(FireSettingsError, match="force_response_time"):
        FieldSettings(force_response_time=0.0)
    with pytest.raises(FireSettingsError, match="field_weights must be a FieldWeights"):
        FieldSettings(field_weights={"all": 1.0})


def _field_speed_bound(field: ForceField, points):
    """The most speed ``field`` (response time 1) may add at each point: its strength where it acts, times the
    distance for a vortex, |s|/r_c² for Gravitation (the module docstring's bounds)."""
    s = abs(field.strength)
    distance_from_centre = np.linalg.norm(points - field.matrix[:3, 3], axis=1)
    if field.kind == "FORCE" and field.use_gravity_falloff:
        return np.full(len(points), s / gravitation_core_radius(field) ** 2)
    if field.kind == "VORTEX":
        return s * distance_from_centre
    if field.kind == "TURBULENCE":
        return np.full(len(points), s * math.sqrt(3.0))
    if field.kind == "DRAG":
        return np.zeros(len(points))
    return np.full(len(points), s)


NEAR_A_FIRE = [
    ForceField("FORCE", matrix((0, 0, 0.6), (0, 0, 0)), strength=-5.0, use_gravity_falloff=True),
    ForceField("FORCE", matrix((0, 0, 0.6), (0, 0, 0)), strength=5.0, use_gravity_falloff=True),
    ForceField(
        "FORCE",
        matrix((0, 0, 0.6), (0, 0, 0)),
        strength=-2.0,
        use_gravity_falloff=True,
        use_min_distance=True,
        distance_min=0.3,
    ),
    ForceField("FORCE", matrix((0, 0, 0.6), (0, 0, 0)), strength=-5.0),
    ForceField("WIND", matrix((0, 0, 0.6), (0.3, 0, 0)), strength=-5.0, shape="POINT", falloff_power=2.0),
    ForceField("VORTEX", matrix((0, 0, 0.6), (0, 0, 0)), strength=-5.0),
    ForceField("VORTEX", matrix((0, 0, 0.6), (0, 0, 0)), strength=5.0, shape="POINT"),
    ForceField("TURBULENCE", matrix((0, 0, 0.6), (0, 0, 0)), strength=5.0, size=0.3),
    ForceField("DRAG", matrix((0, 0, 0.6), (0, 0, 0)), linear_drag=2.0, quadratic_drag=2.0),
]


@pytest.mark.parametrize("field", NEAR_A_FIRE, ids=[f"{f.kind}-{i}" for i, f in enumerate(NEAR_A_FIRE)])
def test_no_particle_outruns_a_field_near_its_centre(field):
    """Each kind 0.6 m above a 1 m fire, strength ±5 (the reported case: a Gravitation Force of −5 flung gas at
    1.7·10⁵ m/s, 14 km away): every particle's speed stays within the fire's own (rising speed, noise) plus the
    field's bound at that particle, and every particle within a few metres of the fire."""
    settings = FireSettings(
        seed=2, field=FieldSettings(force_fields=(field,)), vortices=NO_VORTICES, puffing=NO_PUFFING
    )
    sim = Simulation(settings, [SurfaceSource(*shapes.plane((1.0, 1.0), (4, 4))[:2], glimmer_rate=400.0)])
    fire_speed = settings.field.buoyancy_max_speed + math.sqrt(3.0) * settings.field.noise_amplitude
    for step in range(96):
        sim.step()
        g = sim.glimmers
        points = g.chain[: len(g)].reshape(-1, 3)
        speeds = np.linalg.norm(g.chain_velocity[: len(g)].reshape(-1, 3), axis=1)
        assert np.all(speeds <= fire_speed + _field_speed_bound(field, points) + 1e-6), step
        assert np.abs(points).max() < 4.0, step
    assert len(sim.glimmers) > 50
