"""Point sources (core.point_sources): fire on particles and points, each a small burning ball that carries its
velocity into the flames; a dead point's fire goes out."""

import numpy as np
import pytest

from blender_fire_addon.core import FireSettingsError, PointGeometry, PointSource, Simulation
from tests.support.settings import calm_settings


def cloud(count=50, seed=0, radius=0.05):
    rng = np.random.default_rng(seed)
    return rng.uniform(-0.5, 0.5, (count, 3)), np.full(count, radius)


def test_glimmers_are_born_on_the_alive_points_balls_by_area():
    positions, radii = cloud(40)
    radii[:20] = 0.1  # four times the area of the others
    alive = np.ones(40, bool)
    alive[30:] = False
    src = PointSource(positions, radii, alive=alive)
    emission = src.sample(np.random.default_rng(1), 20000, 0.0)
    point = emission.anchor_index
    assert point.max() < 30
    distance = np.linalg.norm(emission.positions - positions[point], axis=1)
    np.testing.assert_allclose(distance, radii[point], rtol=1e-9)
    share = np.count_nonzero(point < 20) / len(point)
    assert abs(share - 20 * 4 / (20 * 4 + 10)) < 0.01
    assert src.measure() == pytest.approx(4 * np.pi * (20 * 0.01 + 10 * 0.0025))


def test_moving_points_carry_their_velocity_and_trail_fire():
    positions, radii = cloud(30, radius=0.04)
    velocity = np.tile([2.0, 0.0, 0.0], (30, 1))
    src = PointSource(positions, radii, velocities=velocity, glimmer_rate=2000.0)
    sim = Simulation(calm_settings(), [src])
    for step in range(30):
        src.set_points(positions + velocity * 0.01 * (step + 1), velocity, radii)
        sim.step()
    g = sim.glimmers
    attached = ~g.detached & (g.length >= 3)
    assert attached.any()
    np.testing.assert_allclose(g.frame_velocity[attached], np.tile([2.0, 0.0, 0.0], (attached.sum(), 1)), atol=1e-9)
    # The chains trail behind the points (−x), the paper's virtual wind, as a moving mesh's do.
    assert np.all(g.chain[attached, 2, 0] < g.chain[attached, 0, 0])
    np.testing.assert_allclose(g.base[attached], src.positions[g.anchor_index[attached]] + g.anchor_coords[attached])


def test_velocities_from_the_motion_when_none_are_given():
    positions, radii = cloud(10)
    src = PointSource(positions, radii)
    src.set_points(positions + [0.0, 0.03, 0.0], None, radii)
    src.begin_step(0.01)
    np.testing.assert_allclose(src.velocities, np.tile([0.0, 3.0, 0.0], (10, 1)))


def test_a_dead_points_fire_goes_out():
    positions, radii = cloud(20)
    src = PointSource(positions, radii, glimmer_rate=3000.0)
    sim = Simulation(calm_settings(), [src])
    for _ in range(20):
        sim.step()
    g = sim.glimmers
    on_first = (g.source == 0) & (g.anchor_index < 10) & ~g.detached
    assert on_first.any()
    alive = np.ones(20, bool)
    alive[:10] = False  # half the particles die
    src.set_points(positions, None, radii, alive)
    sim.step()
    g = sim.glimmers
    assert not np.any(~g.detached & (g.anchor_index < 10))  # their glimmers let go …
    for _ in range(150):
        sim.step()
    g = sim.glimmers
    born_on_dead = np.isin(g.anchor_index, np.arange(10)) & (g.age > 0.02)
    assert not born_on_dead.any()  # … and burn out; nothing new is born there
    assert len(g) > 0  # the living half burns on


def test_a_point_cloud_whose_count_changes_lets_its_glimmers_go():
    positions, radii = cloud(20)
    src = PointSource(positions, radii, glimmer_rate=3000.0)
    sim = Simulation(calm_settings(), [src])
    for _ in range(10):
        sim.step()
    fewer, fewer_radii = cloud(15, seed=3)
    PointGeometry(fewer, radii=fewer_radii, alive=np.ones(15, bool)).move(src)
    sim.step()
    assert src.topology_changed
    g = sim.glimmers
    assert np.all(g.detached | (g.age <= sim.settings.time_step + 1e-12))  # only newborns are attached
    assert g.anchor_index[~g.detached].max() < 15


def test_a_saved_point_source_resumes_bit_for_bit():
    positions, radii = cloud(25)

    def run(sim, src, steps, start):
        for step in range(start, start + steps):
            src.set_points(positions + [0.01 * step, 0.0, 0.0], None, radii)
            sim.step()

    a_src = PointSource(positions, radii, glimmer_rate=2000.0)
    a = Simulation(calm_settings(), [a_src])
    run(a, a_src, 20, 0)
    b_src = PointSource(positions, radii, glimmer_rate=2000.0)
    b = Simulation(calm_settings(), [b_src])
    run(b, b_src, 10, 0)
    state = b.state_dict()
    c_src = PointSource(positions, radii, glimmer_rate=2000.0)
    c = Simulation(calm_settings(), [c_src])
    c.load_state_dict(state)
    run(c, c_src, 10, 10)
    np.testing.assert_array_equal(a.glimmers.chain, c.glimmers.chain)


def test_bad_points_are_refused():
    positions, radii = cloud(5)
    with pytest.raises(FireSettingsError, match="radii must be 5 finite values"):
        PointSource(positions, np.ones(4))
    with pytest.raises(FireSettingsError, match="finite"):
        PointSource(np.full((5, 3), np.nan), radii)


def test_points_carry_their_fuel_and_ignition():
    positions, radii = cloud(20)
    src = PointSource(positions, radii, propagation_time=1.0)
    fuel = np.zeros(20)
    fuel[:10] = 1.0
    propagation = np.where(np.arange(20) < 5, 0.0, 2.0)  # the first five at once, the rest after 2 s
    src.set_point_maps(fuel, propagation)
    early = src.sample(np.random.default_rng(0), 5000, 0.5)
    assert set(np.unique(early.anchor_index)) <= set(range(5))
    late = src.sample(np.random.default_rng(1), 5000, 2.5)
    assert set(np.unique(late.anchor_index)) == set(range(10))  # the unfuelled half never burns
    src.set_point_maps(np.ones(3))
    with pytest.raises(FireSettingsError, match="3 fuel values for 20 points"):
        src.sample(np.random.default_rng(2), 10, 0.0)
