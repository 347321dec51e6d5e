"""Embers: sparks shed by the flares, dragged towards the air, falling as they cool, stopped by obstacles."""

import numpy as np
import pytest

from blender_fire_addon.core import (
    EmberSettings,
    FieldSettings,
    FireSettings,
    FireSettingsError,
    Obstacle,
    ObstacleSettings,
    Simulation,
    SurfaceSource,
    VortexParticleSettings,
    shapes,
)
from blender_fire_addon.core.embers import AIR_TEMPERATURE, EmberFrame, Embers, ember_temperature
from blender_fire_addon.core.flow import VelocityField, buoyant_speed
from blender_fire_addon.core.noise import PerlinNoise
from blender_fire_addon.core.validation import StateError

SPARKY = EmberSettings(rate=40.0, lifetime=(50.0, 50.0), max_count=100_000)


def _burning_plane(embers, seed=5):
    vertices, triangles, _ = shapes.plane((0.5, 0.5))
    settings = FireSettings(seed=seed, embers=embers, vortices=VortexParticleSettings(per_step=(1, 2)))
    return Simulation(settings, [SurfaceSource(vertices, triangles, glimmers_per_step=(15, 20))])


def _one_ember(position, velocity, rise_time=0.0):
    embers = Embers()
    chains = np.asarray(position, float).reshape(1, 1, 3)
    settings = EmberSettings(rate=1.0, kick=0.0, lifetime=(100.0, 100.0))
    embers.shed(np.random.default_rng(0), 1, chains, np.asarray(velocity, float).reshape(1, 1, 3), np.array([1]),
                np.array([rise_time]), 0.0, np.ones(1), settings)
    return embers


def test_births_follow_the_rate_once_there_are_flares():
    sim = _burning_plane(SPARKY)
    for _ in range(48):  # one second: the flares are there
        sim.step()
    before = len(sim.embers)
    steps = 96
    for _ in range(steps):
        sim.step()
    born = len(sim.embers) - before  # nothing dies within the 50 s lives
    expected = SPARKY.rate * steps * sim.settings.time_step
    assert abs(born - expected) < 4 * np.sqrt(expected)  # Poisson: 4 σ


def test_embers_leave_the_flames_as_they_were_and_off_costs_nothing():
    sparky, clean = _burning_plane(SPARKY), _burning_plane(EmberSettings())
    rng_state = clean.ember_rng.bit_generator.state
    for _ in range(60):
        sparky.step()
        clean.step()
    np.testing.assert_array_equal(sparky.glimmers.chain, clean.glimmers.chain)  # embers have their own generator
    assert len(clean.embers) == 0 and len(sparky.embers) > 20
    assert clean.ember_rng.bit_generator.state == rng_state  # off: no draws, no work
    assert len(clean.ember_frame()) == 0


def test_embers_are_born_on_the_flares_with_the_air_speed_and_a_kick():
    sim = _burning_plane(EmberSettings(rate=200.0, kick=0.0, lifetime=(50, 50)))
    for _ in range(49):
        sim.step()
    g = sim.glimmers
    newest = sim.embers.age == 0
    assert newest.sum() > 0
    flares = g.detached & (g.length > 0)
    points = np.concatenate([g.chain[i, :g.length[i]] for i in np.flatnonzero(flares)])
    for p in sim.embers.position[newest]:
        assert np.min(np.linalg.norm(points - p, axis=1)) < 1e-12  # on a flare's particle
    kicked = Embers()
    kicked.shed(np.random.default_rng(1), 20_000, np.zeros((1, 1, 3)), np.ones((1, 1, 3)), np.array([1]),
                np.zeros(1), 0.0, np.ones(1), EmberSettings(rate=1, kick=0.6, max_count=50_000))
    speed = np.sqrt(np.mean(np.sum((kicked.velocity - 1.0) ** 2, axis=1)))
    assert speed == pytest.approx(0.6, rel=0.02)


def test_motion_matches_a_brute_force_integration_of_the_drag_equation():
    field_settings = FieldSettings(buoyancy=9.0, buoyancy_max_speed=3.0, noise_amplitude=0.0, wind=(0.5, 0.0, 0.0))
    field = VelocityField(field_settings, PerlinNoise(0), 0.0)
    s = EmberSettings(rate=1.0, drag_time=0.1, fall_speed=1.2, cooling_time=0.4, lifetime=(100, 100))
    embers = _one_ember((0, 0, 0), (0, 1.0, 3.0), rise_time=0.2)
    dt, steps = 1 / 48, 72
    for _ in range(steps):
        embers.advance(dt, field, s)
    # The same equation by explicit Euler in steps 400 times shorter, the air updated at every one.
    x, v, age, rise = np.zeros(3), np.array([0.0, 1.0, 3.0]), 0.0, 0.2
    h = dt / 400
    for _ in range(steps * 400):
        u = np.array([0.5, 0.0, buoyant_speed(rise, 9.0, 3.0) * np.exp(-age / s.cooling_time) - s.fall_speed])
        x = x + h * v
        v = v + h * (u - v) / s.drag_time
        age += h
        rise += h
    np.testing.assert_allclose(embers.position[0], x, atol=0.003)  # over 1.5 s and about 2 m
    np.testing.assert_allclose(embers.velocity[0], v, atol=0.01)
    assert embers.position[0, 2] < 1.0 and embers.velocity[0, 2] < -1.0  # it rose with the plume, then fell


def test_a_cold_ember_in_still_air_falls_at_its_fall_speed_and_cools_to_the_air():
    field = VelocityField(FieldSettings(buoyancy=0.0, noise_amplitude=0.0), PerlinNoise(0), 0.0)
    s = EmberSettings(rate=1.0, fall_speed=0.8, drag_time=0.05)
    embers = _one_ember((0, 0, 5), (0, 0, 0))
    for _ in range(48):
        embers.advance(1 / 48, field, s)
    np.testing.assert_allclose(embers.velocity[0], (0, 0, -0.8), atol=1e-6)
    t0 = np.array([1500.0, 1500.0])
    assert ember_temperature(np.array([0.0, 0.8]), t0, 0.8) == pytest.approx(
        [1500.0, AIR_TEMPERATURE + 1200.0 / np.e])


def test_embers_die_at_the_end_of_their_life():
    field = VelocityField(FieldSettings(noise_amplitude=0.0), PerlinNoise(0), 0.0)
    embers = Embers()
    s = EmberSettings(rate=1.0, lifetime=(0.1, 0.3))
    embers.shed(np.random.default_rng(2), 500, np.zeros((1, 1, 3)), np.zeros((1, 1, 3)), np.array([1]),
                np.zeros(1), 0.0, np.ones(1), s)
    lifetimes = embers.lifetime.copy()
    for step in range(1, 13):
        embers.advance(0.025, field, s)
        assert len(embers) == np.count_nonzero(lifetimes > step * 0.025 + 1e-12)


def test_a_falling_ember_stops_on_an_obstacle_and_slides():
    box = Obstacle(*shapes.box((2.0, 2.0, 1.0), (0.0, 0.0, -0.5))[:2], settings=ObstacleSettings(thickness=0.0))
    field = VelocityField(FieldSettings(buoyancy=0.0, noise_amplitude=0.0, wind=(0.5, 0.0, 0.0)), PerlinNoise(0),
                          0.0, obstacles=[box])
    s = EmberSettings(rate=1.0, fall_speed=2.0, drag_time=0.05, lifetime=(100, 100))
    embers = _one_ember((0, 0, 0.3), (0, 0, 0))
    for _ in range(48):
        embers.advance(1 / 48, field, s, [box])
    assert embers.position[0, 2] > -0.02  # on the box's top, not in it
    assert embers.position[0, 0] > 0.05  # the wind slides it along


def test_embers_survive_saving_and_loading_and_bad_states_are_refused(tmp_path):
    sim = _burning_plane(SPARKY)
    for _ in range(50):
        sim.step()
    path = tmp_path / "state.npz"
    sim.save(path)
    copy = _burning_plane(SPARKY)
    copy.load(path)
    for _ in range(20):
        sim.step()
        copy.step()
    assert len(sim.embers) > 0
    for name, value in sim.embers.state().items():
        np.testing.assert_array_equal(value, copy.embers.state()[name])
    frame, copied = sim.ember_frame(), copy.ember_frame()
    np.testing.assert_array_equal(frame.temperatures, copied.temperatures)
    state = sim.state_dict()
    fresh = _burning_plane(SPARKY)
    with pytest.raises(StateError, match="embers/velocity"):
        fresh.load_state_dict({**state, "embers/velocity": state["embers/velocity"][:-1]})
    with pytest.raises(StateError, match="embers/size"):
        fresh.load_state_dict({**state, "embers/size": np.full(len(state["embers/size"]), np.nan)})
    assert len(fresh.embers) == 0 and fresh.step_index == 0  # refused: nothing changed
    old = {k: v for k, v in state.items() if not k.startswith("embers/")}  # a state saved before embers
    fresh.load_state_dict(old)
    assert len(fresh.embers) == 0 and fresh.step_index == sim.step_index


def test_an_ember_frame_holds_every_ember():
    sim = _burning_plane(SPARKY)
    for _ in range(60):
        sim.step()
    frame = sim.ember_frame()
    assert isinstance(frame, EmberFrame) and len(frame) == len(sim.embers)
    assert np.all((frame.temperatures > AIR_TEMPERATURE) & (frame.temperatures <= 1600.0))
    assert frame.positions.shape == frame.velocities.shape == (len(frame), 3)


def test_bad_ember_settings_name_themselves():
    with pytest.raises(FireSettingsError, match="ember rate"):
        EmberSettings(rate=-1.0)
    with pytest.raises(FireSettingsError, match="ember lifetime"):
        EmberSettings(lifetime=(3, 1))
    with pytest.raises(FireSettingsError, match="ember temperature"):
        EmberSettings(temperature=(100.0, 1500.0))
    with pytest.raises(FireSettingsError, match="ember drag_time"):
        EmberSettings(drag_time=0.0)
    assert not EmberSettings().enabled and SPARKY.enabled
