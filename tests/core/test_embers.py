"""Embers: sparks shed by the flares, dragged towards the air, falling as they cool, stopped by obstacles."""

import numpy as np
import pytest

from blender_fire_addon.core import (
    EmberSettings,
    FieldSettings,
    FireSettings,
    FireSettingsError,
    FireSizeSettings,
    Obstacle,
    ObstacleSettings,
    Simulation,
    SurfaceSource,
    VortexParticleSettings,
    scaled_settings,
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
    embers.shed(
        np.random.default_rng(0),
        1,
        chains,
        np.asarray(velocity, float).reshape(1, 1, 3),
        np.array([1]),
        np.array([rise_time]),
        0.0,
        np.ones(1),
        settings,
    )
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
    points = np.concatenate([g.chain[i, : g.length[i]] for i in np.flatnonzero(flares)])
    for p in sim.embers.position[newest]:
        assert np.min(np.linalg.norm(points - p, axis=1)) < 1e-12  # on a flare's particle
    kicked = Embers()
    kicked.shed(
        np.random.default_rng(1),
        20_000,
        np.zeros((1, 1, 3)),
        np.ones((1, 1, 3)),
        np.array([1]),
        np.zeros(1),
        0.0,
        np.ones(1),
        EmberSettings(rate=1, kick=0.6, max_count=50_000),
    )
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
    assert ember_temperature(np.array([0.0, 0.8]), t0, 0.8) == pytest.approx([1500.0, AIR_TEMPERATURE + 1200.0 / np.e])


def test_embers_die_at_the_end_of_their_life():
    field = VelocityField(FieldSettings(noise_amplitude=0.0), PerlinNoise(0), 0.0)
    embers = Embers()
    s = EmberSettings(rate=1.0, lifetime=(0.1, 0.3))
    embers.shed(
        np.random.default_rng(2),
        500,
        np.zeros((1, 1, 3)),
        np.zeros((1, 1, 3)),
        np.array([1]),
        np.zeros(1),
        0.0,
        np.ones(1),
        s,
    )
    lifetimes = embers.lifetime.copy()
    for step in range(1, 13):
        embers.advance(0.025, field, s)
        assert len(embers) == np.count_nonzero(lifetimes > step * 0.025 + 1e-12)


def test_a_falling_ember_stops_on_an_obstacle_and_slides():
    box = Obstacle(*shapes.box((2.0, 2.0, 1.0), (0.0, 0.0, -0.5))[:2], settings=ObstacleSettings(thickness=0.0))
    field = VelocityField(
        FieldSettings(buoyancy=0.0, noise_amplitude=0.0, wind=(0.5, 0.0, 0.0)), PerlinNoise(0), 0.0, obstacles=[box]
    )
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
    with pytest.raises(StateError, match="the saved state has no embers/"):
        fresh.load_state_dict({k: v for k, v in state.items() if not k.startswith("embers/")})
    assert len(fresh.embers) == 0 and fresh.step_index == 0  # refused: nothing changed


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


# ---------------------------------------------------------------------------------------------- fire size
def _shed_and_fly(k, settings, steps=60, seed=11):
    """Embers shed from a fixed set of flares of a fire k times the reference (lengths × k, speeds and times ×
    √k: Froude similarity) and flown through that fire's air (fire_size.scaled_settings) in steps √k longer."""
    root = np.sqrt(k)
    rng = np.random.default_rng(3)
    chains = rng.normal(0.0, 0.2, (6, 5, 3)) + [0.0, 0.0, 0.5]
    air = rng.normal(0.0, 0.5, (6, 5, 3)) + [0.0, 0.0, 1.5]
    fire = FireSettings(
        field=FieldSettings(
            buoyancy=9.0,
            buoyancy_max_speed=3.0,
            noise_amplitude=1.2,
            noise_scale=0.3,
            noise_rate=1.5,
            wind=(0.0, 0.0, 0.0),
        ),
        size=FireSizeSettings(heat_release=0.0),  # Froude similarity alone (no Heskestad heights)
    )
    field_settings = scaled_settings(fire, k).field
    noise = PerlinNoise(4)
    embers = Embers()
    embers.shed(
        np.random.default_rng(seed),
        400,
        chains * k,
        air * root,
        np.full(6, 5),
        np.full(6, 0.1) * root,
        0.02 * root,
        np.linspace(1.0, 2.0, 6),
        settings,
        scale=k,
    )
    dt = root / 48
    frames = []
    for step in range(steps):
        embers.advance(dt, VelocityField(field_settings, noise, step * dt), settings)
        frames.append(EmberFrame.of(embers, settings))
    return embers, frames


def test_a_fire_k_times_larger_sheds_and_flies_the_same_embers_k_times_larger():
    settings = EmberSettings(
        rate=1.0,
        kick=0.8,
        drag_time=0.1,
        fall_speed=1.1,
        cooling_time=0.6,
        lifetime=(0.4, 1.4),
        size=(0.002, 0.005),
        max_count=1000,
    )
    reference, reference_frames = _shed_and_fly(1.0, settings)
    assert 20 < len(reference) < 400  # some have died, some fly on
    for k in (4.0, 0.25):
        root = np.sqrt(k)
        embers, frames = _shed_and_fly(k, settings)
        assert len(embers) == len(reference), k  # the same embers die at the same step in their own time
        np.testing.assert_allclose(embers.position, reference.position * k, rtol=1e-4, atol=1e-5 * k)
        np.testing.assert_allclose(embers.velocity, reference.velocity * root, rtol=1e-4, atol=1e-5 * root)
        np.testing.assert_allclose(embers.size, reference.size * k, rtol=1e-12)
        np.testing.assert_allclose(embers.lifetime, reference.lifetime * root, rtol=1e-12)
        np.testing.assert_allclose(embers.age, reference.age * root, rtol=1e-12)
        assert np.all(embers.scale == k)
        for frame, seen in zip(frames[::10], reference_frames[::10]):  # as hot at the same age in its own time
            np.testing.assert_allclose(frame.temperatures, seen.temperatures, rtol=1e-9)
            np.testing.assert_allclose(frame.sizes, seen.sizes * k, rtol=1e-12)


def test_a_fire_k_times_larger_sheds_one_over_root_k_as_many_a_second():
    rng = np.random.default_rng(8)
    settings = EmberSettings(rate=30.0)
    steps, dt = 20_000, 1 / 48
    for k in (1.0, 4.0, 0.25):
        born = sum(Embers().birth_count(rng, dt, settings, k) for _ in range(steps))
        expected = settings.rate / np.sqrt(k) * dt * steps
        assert abs(born - expected) < 4 * np.sqrt(expected), k  # Poisson: 4 σ


def test_an_ember_keeps_the_size_of_the_fire_that_shed_it():
    """Embers born in a fire of k = 4 and of k = 1 fly side by side in still air: each falls, follows the air and
    cools at its own k (fall speed and times × √k), however the fire's size changes after."""
    field = VelocityField(FieldSettings(buoyancy=0.0, noise_amplitude=0.0), PerlinNoise(0), 0.0)
    s = EmberSettings(
        rate=1.0, kick=0.0, fall_speed=0.8, drag_time=0.05, cooling_time=0.5, lifetime=(50, 50), size=(0.003, 0.003)
    )
    embers = Embers()
    for k in (4.0, 1.0):
        embers.shed(
            np.random.default_rng(0),
            1,
            np.zeros((1, 1, 3)) + [0, 0, 5],
            np.zeros((1, 1, 3)),
            np.array([1]),
            np.zeros(1),
            0.0,
            np.ones(1),
            s,
            scale=k,
        )
    assert embers.size == pytest.approx([0.012, 0.003]) and embers.lifetime == pytest.approx([100.0, 50.0])
    dt, steps = 1 / 48, 3
    for _ in range(steps):
        embers.advance(dt, field, s)
    # dv/dt = (−w − v) / τ from rest: v(t) = −w·(1 − exp(−t/τ)), w = fall_speed·√k, τ = drag_time·√k.
    t = steps * dt
    for row, root in enumerate((2.0, 1.0)):
        expected = -s.fall_speed * root * (1 - np.exp(-t / (s.drag_time * root)))
        assert embers.velocity[row, 2] == pytest.approx(expected, rel=1e-9)
    for _ in range(45):
        embers.advance(dt, field, s)
    np.testing.assert_allclose(embers.velocity[:, 2], [-1.6, -0.8], rtol=1e-4)  # its own fall speed
    frame = EmberFrame.of(embers, s)
    age = embers.age[0]
    assert frame.temperatures == pytest.approx(ember_temperature(age, embers.start_temperature, np.array([1.0, 0.5])))


def test_a_simulation_sheds_embers_at_its_fire_size():
    """Following the fuel (FireSizeSettings), a plane twice the reference's size sheds embers twice as large,
    born at the fire's k."""
    for side, k in ((1.0, 1.0), (2.0, 2.0)):
        vertices, triangles, _ = shapes.plane((side, side))
        settings = FireSettings(
            seed=5,
            embers=EmberSettings(rate=400.0, lifetime=(50, 50), size=(0.002, 0.005)),
            vortices=VortexParticleSettings(per_step=(1, 2)),
            size=FireSizeSettings(mode="FUEL", reference_diameter=1.0),
        )
        sim = Simulation(settings, [SurfaceSource(vertices, triangles, glimmers_per_step=(15, 20))])
        for _ in range(72):
            sim.step()
        assert sim.scale == pytest.approx(k)
        assert len(sim.embers) > 50
        np.testing.assert_allclose(sim.embers.scale, k)
        assert np.all((sim.embers.size >= 0.002 * k) & (sim.embers.size <= 0.005 * k))
        assert sim.embers.size.max() > 0.0045 * k and sim.embers.size.min() < 0.0025 * k
        np.testing.assert_array_equal(sim.ember_frame().sizes, sim.embers.size)


def test_a_state_without_the_embers_scale_or_with_one_of_another_length_is_refused():
    sim = _burning_plane(SPARKY)
    for _ in range(55):
        sim.step()
    state = sim.state_dict()
    assert len(sim.embers) > 0
    copy = _burning_plane(SPARKY)
    with pytest.raises(StateError, match="the saved state has no embers/scale"):
        copy.load_state_dict({k: v for k, v in state.items() if k != "embers/scale"})
    with pytest.raises(StateError, match="embers/scale"):
        copy.load_state_dict({**state, "embers/scale": np.ones(len(sim.embers) + 1)})
    assert len(copy.embers) == 0 and copy.step_index == 0  # refused: nothing changed
