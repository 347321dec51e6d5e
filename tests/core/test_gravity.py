"""The fire rises against the scene's gravity (core/gravity.py): its direction turns the fire, its strength
scales the buoyancy (as a ratio to 9.81), and with gravity off nothing rises or puffs."""

import math

import numpy as np
import pytest

from blender_fire_addon.core import (
    FieldSettings,
    FireSettings,
    PerlinNoise,
    Simulation,
    SurfaceSource,
    VelocityField,
    VortexParticleSettings,
    buoyant_speed,
    shapes,
    under_gravity,
)

STILL = dict(noise_amplitude=0.0)


def _rotation_y(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def test_buoyancy_pushes_against_gravity_in_proportion_to_its_strength():
    points = np.random.default_rng(0).uniform(-1, 1, (30, 3))
    tau = np.linspace(0.0, 1.0, 30)
    standard = VelocityField(FieldSettings(**STILL), PerlinNoise(0), 0.0).velocity(points, tau)
    np.testing.assert_allclose(standard[:, :2], 0.0)
    np.testing.assert_allclose(standard[:, 2], buoyant_speed(tau, 9.0, 3.0))
    sideways = FieldSettings(gravity=(9.81, 0.0, 0.0), **STILL)  # gravity along +X: the fire rises along −X
    v = VelocityField(sideways, PerlinNoise(0), 0.0).velocity(points, tau)
    np.testing.assert_allclose(v, standard[:, [2, 1, 0]] * [-1.0, 1.0, 1.0], atol=1e-12)
    moon = FireSettings(field=FieldSettings(gravity=(0.0, 0.0, -1.62)))
    scaled = under_gravity(moon)
    r = 1.62 / 9.81
    assert scaled.field.buoyancy == pytest.approx(9.0 * r)
    assert scaled.field.buoyancy_max_speed == pytest.approx(3.0 * math.sqrt(r))
    assert scaled.glimmers.chain_step == pytest.approx(0.08 / math.sqrt(r))  # a chain reaches as high
    assert scaled.puffing.frequency == pytest.approx(1.5 * math.sqrt(r))
    assert under_gravity(FireSettings()) is FireSettings() or under_gravity(FireSettings()) == FireSettings()


def _fire(gravity, turn):
    """A 1 m fire (no noise, no vortex particles: those do not turn with the scene) on a plane turned by
    ``turn`` about Y, under ``gravity``; 1.5 s of it."""
    settings = FireSettings(
        seed=4, field=FieldSettings(gravity=gravity, **STILL), vortices=VortexParticleSettings(rate=0.0)
    )
    vertices, triangles, _ = shapes.plane((1.0, 1.0), (4, 4))
    sim = Simulation(settings, [SurfaceSource(vertices @ _rotation_y(turn).T, triangles)])
    for _ in range(72):
        sim.step()
    return sim


def test_a_scene_turned_with_its_gravity_turns_the_fire_with_it():
    """The same fire with the scene (plane and gravity) turned 90° about Y is the first fire turned: flames,
    puffing rings and all."""
    upright = _fire((0.0, 0.0, -9.81), 0.0)
    turn = math.pi / 2
    turned = _fire(tuple(_rotation_y(turn) @ [0.0, 0.0, -9.81]), turn)
    a, b = upright.glimmers, turned.glimmers
    assert len(a) == len(b) > 50
    np.testing.assert_allclose(b.chain[: len(b)], a.chain[: len(a)] @ _rotation_y(turn).T, atol=1e-6)
    assert len(upright.puff_rings) > 0
    np.testing.assert_allclose(turned.puff_rings.position, upright.puff_rings.position @ _rotation_y(turn).T, atol=1e-6)
    assert np.ptp(b.chain[: len(b), :, 0]) > 0.5  # it burns along +X now


def test_with_gravity_off_nothing_rises_or_puffs():
    sim = _fire((0.0, 0.0, 0.0), 0.0)
    g = sim.glimmers
    assert len(g) > 50
    np.testing.assert_allclose(g.chain[: len(g), :, 2], 0.0, atol=1e-12)  # still air: the flames stay put
    assert len(sim.puff_rings) == 0
    weak = _fire((0.0, 0.0, -2.0), 0.0)
    strong = _fire((0.0, 0.0, -9.81), 0.0)
    tops = [np.percentile(s.glimmers.chain[: len(s.glimmers), :, 2], 95) for s in (weak, strong)]
    assert 0.3 * tops[1] < tops[0] < 1.5 * tops[1]  # weaker gravity: a slower fire, flames of about its height
