"""Fire sources (paper §3.2): surfaces by area, counts, fuel and propagation maps, volumes, moving sources."""

import numpy as np
import pytest
from helpers import calm_settings

from blender_fire_addon.core import (
    DEFAULT_GLIMMER_RATE,
    FireSettingsError,
    GlimmerSettings,
    MeshInsideTest,
    Simulation,
    SurfaceSource,
    VolumeSource,
    rate_from_count_per_step,
    shapes,
)

RNG_SEED = 5


def two_triangles(area_ratio=3.0):
    """Two disjoint triangles, the second ``area_ratio`` times larger."""
    s = np.sqrt(area_ratio)
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 0, 0], [5 + s, 0, 0], [5, s, 0]], float)
    return vertices, np.array([[0, 1, 2], [3, 4, 5]])


def test_surface_sampling_is_uniform_by_area():
    src = SurfaceSource(*two_triangles(3.0))
    em = src.sample(np.random.default_rng(RNG_SEED), 40000, 0.0)
    on_big = (em.anchor_index == 1).mean()
    assert abs(on_big - 0.75) < 0.01
    # Uniform inside a triangle: the mean barycentric coordinates are 1/3 each.
    np.testing.assert_allclose(em.anchor_coords.mean(axis=0), 1 / 3, atol=0.01)
    np.testing.assert_allclose(em.positions, src.anchor_positions(em.anchor_index, em.anchor_coords))


def test_vertex_weights_give_a_time_dependent_distribution():
    vertices, tris = shapes.plane((2.0, 1.0), (10, 1))[:2]

    def left_then_right(t):
        return np.where(vertices[:, 0] < 0, 1.0, 0.0) if t < 1 else np.where(vertices[:, 0] > 0, 1.0, 0.0)

    src = SurfaceSource(vertices, tris, vertex_weights=left_then_right)
    rng = np.random.default_rng(0)
    early, late = src.sample(rng, 2000, 0.5), src.sample(rng, 2000, 1.5)
    assert early.positions[:, 0].max() <= 1e-9 and len(early) > 1000
    assert late.positions[:, 0].min() >= -1e-9 and len(late) > 1000


def test_births_per_step_are_the_rate_times_area_times_step():
    src = SurfaceSource(*shapes.plane((2.0, 1.5))[:2], glimmer_rate=300.0)
    assert src.emission_mode == "RATE" and src.glimmer_rate == 300.0 and src.glimmers_per_step is None
    assert src.measure() == pytest.approx(3.0)
    assert src.expected_count(0.0, 0.01) == pytest.approx(300.0 * 3.0 * 0.01)
    # A fire k times the reference holds as many glimmers: k² the area, √k the life, k^−2.5 the rate.
    assert src.expected_count(0.0, 0.01, scale=4.0) == pytest.approx(300.0 * 3.0 * 0.01 / 32)
    src.glimmer_rate = lambda t: 100.0 * t  # a rate may be animated
    assert src.expected_count(2.0, 0.01) == pytest.approx(6.0)


def test_births_in_a_second_do_not_depend_on_the_step_nor_on_where_the_area_is():
    """Poisson counts: a second's births are Poisson(rate · area) however many steps it holds."""
    rng = np.random.default_rng(3)
    small = SurfaceSource(*shapes.plane((1.0, 1.0))[:2], glimmer_rate=10_000.0)
    large = SurfaceSource(*shapes.plane((4.0, 4.0))[:2], glimmer_rate=10_000.0 / 16)  # same glimmers per second
    totals = {}
    for name, src, steps in (("coarse", small, 24), ("fine", small, 96), ("large", large, 48)):
        totals[name] = [sum(src.count_for_step(rng, i / steps, 1.0 / steps) for i in range(steps)) for _ in range(20)]
    for name, counts in totals.items():  # 20 seconds of each: mean 10 000, σ of the mean 22
        assert np.mean(counts) == pytest.approx(10_000, abs=100), name
        assert np.std(counts) == pytest.approx(100, rel=0.5), name  # Poisson: σ = √mean


def test_the_old_count_per_step_converts_to_a_rate_of_the_same_mean():
    src = SurfaceSource(*shapes.plane((2.0, 1.0))[:2], glimmers_per_step=(12, 20))
    rate = rate_from_count_per_step((12, 20), 1 / 48, src.measure())
    src.glimmer_rate = rate
    assert src.expected_count(0.0, 1 / 48) == pytest.approx(16.0)
    assert rate_from_count_per_step((12, 20), 1 / 48, 2.0, scale=4.0) == pytest.approx(rate * 4 ** 2.5)
    box = VolumeSource(*shapes.box((1.0, 2.0, 0.5))[:2], glimmers_per_step=(4, 4))
    box.glimmer_rate = rate_from_count_per_step(4, 0.01, box.measure(), dimension=3)
    assert box.expected_count(0.0, 0.01) == pytest.approx(4.0)


def test_a_volume_rate_is_per_cubic_metre_of_the_transformed_mesh():
    box = VolumeSource(*shapes.box((1.0, 2.0, 0.5))[:2], glimmer_rate=50.0,
                       transform=np.diag([2.0, 1.0, 3.0, 1.0]))
    assert box.measure() == pytest.approx(1.0 * 2.0 * 0.5 * 6.0)
    assert box.surface_area() == pytest.approx(2 * (2 * 2 + 2 * 1.5 + 2 * 1.5))  # 2×2×1.5 box in the world
    assert box.expected_count(0.0, 0.1, scale=2.0) == pytest.approx(50.0 * 6.0 * 0.1 / 2 ** 3.5)


def test_a_source_has_a_rate_or_a_count_per_step_not_both():
    with pytest.raises(FireSettingsError, match="give glimmer_rate or glimmers_per_step"):
        SurfaceSource(*shapes.plane()[:2], glimmer_rate=10.0, glimmers_per_step=(1, 2))
    src = SurfaceSource(*shapes.plane()[:2])
    assert src.glimmer_rate == DEFAULT_GLIMMER_RATE
    src.set_emission((3, 4))
    assert src.emission_mode == "PER_STEP" and src.glimmers_per_step == (3, 4)
    src.set_emission(7.5)
    assert src.emission_mode == "RATE" and src.glimmer_rate == 7.5
    with pytest.raises(FireSettingsError, match="glimmer_rate must be"):
        src.glimmer_rate = -1.0


def test_the_old_count_per_step_from_a_range_or_a_function_of_time():
    rng = np.random.default_rng(1)
    src = SurfaceSource(*shapes.plane()[:2], glimmers_per_step=(3, 7))
    assert src.emission_mode == "PER_STEP" and src.glimmer_rate is None
    counts = {src.count_for_step(rng, 0.0, 0.01) for _ in range(300)}
    assert counts == {3, 4, 5, 6, 7}
    assert {src.count_for_step(rng, 0.0, 1.0, scale=3.0) for _ in range(300)} == counts  # whatever the step
    src.glimmers_per_step = lambda t: 10 * t
    assert src.count_for_step(rng, 2.0, 0.01) == 20
    mean = np.mean([src.count_for_step(rng, 0.25, 0.01) for _ in range(4000)])
    assert abs(mean - 2.5) < 0.05      # fractional counts are emitted on average


def half_black_fuel():
    fuel = np.ones((4, 8))
    fuel[:, :4] = 0.0     # u < 0.5 is black: never burns
    fuel[:, 6:] = 0.5     # u > 0.75 burns at half
    return fuel


def test_no_glimmer_is_born_on_black_fuel_and_fuel_scales_births_and_mass():
    vertices, tris, uvs = shapes.plane((1.0, 1.0), (16, 16))
    settings = calm_settings(glimmers=GlimmerSettings(mass=(1.0, 1.0)))
    sim = Simulation(settings, [SurfaceSource(vertices, tris, uvs=uvs, fuel_map=half_black_fuel(),
                                              glimmers_per_step=(4000, 4000))])
    sim.step()
    g = sim.glimmers
    u = g.base[:, 0] + 0.5
    assert len(g) > 1000
    assert not np.any(u < 0.5 - 1 / 16)       # bilinear blending reaches half a pixel (1/16) past the edge
    # Pixel centres are at u = (i + 0.5) / 8: fuel is exactly 1 between the centres of pixels 4 and 5,
    # exactly 0.5 past the centre of pixel 6.
    full, half = (u > 0.5625) & (u < 0.6875), u > 0.8125
    np.testing.assert_allclose(g.mass[full], 1.0)
    np.testing.assert_allclose(g.mass[half], 0.5)
    density_ratio = half.sum() / 0.1875 / (full.sum() / 0.125)
    assert abs(density_ratio - 0.5) < 0.08


def test_ignition_follows_the_propagation_map():
    vertices, tris, uvs = shapes.plane((1.0, 1.0), (16, 16))
    propagation = np.tile(np.linspace(0, 1, 32), (4, 1))     # black at u = 0 burns first
    src = SurfaceSource(vertices, tris, uvs=uvs, propagation_map=propagation, propagation_time=2.0,
                        glimmers_per_step=(3000, 3000))
    rng = np.random.default_rng(0)
    fronts = []
    for t in (0.2, 0.8, 1.4, 2.0):
        u = src.sample(rng, 3000, t).positions[:, 0] + 0.5
        fronts.append(u.max())
        assert u.max() <= t / 2.0 + 0.05       # nothing past the ignition front g = t / T
    assert fronts == sorted(fronts) and fronts[0] < 0.2 and fronts[-1] > 0.9


def test_burn_duration_makes_a_moving_front_like_the_burning_ring():
    vertices, tris, uvs = shapes.ring(0.05, 0.5, 64, 8)
    radius = np.hypot(*np.meshgrid(np.linspace(-1, 1, 64), np.linspace(-1, 1, 64)))
    src = SurfaceSource(vertices, tris, uvs=uvs, propagation_map=np.clip(radius, 0, 1), propagation_time=1.0,
                        burn_duration=0.2, glimmers_per_step=(4000, 4000))
    rng = np.random.default_rng(2)
    for t in (0.3, 0.6):
        r = np.linalg.norm(src.sample(rng, 4000, t).positions[:, :2], axis=1)
        # The burning band is where t - 0.2 < g <= t, with g = 2r (the map spans the ring's square).
        assert r.min() > (t - 0.2) / 2 - 0.03 and r.max() < t / 2 + 0.03


def test_ignition_can_change_between_steps():
    src = SurfaceSource(*shapes.plane()[:2], ignition_time=1.0, glimmers_per_step=(50, 50))
    rng = np.random.default_rng(0)
    assert len(src.sample(rng, 50, 0.5)) == 0
    src.set_ignition(ignition_time=0.25)          # an animated ignition time moved earlier
    assert len(src.sample(rng, 50, 0.5)) == 50
    src.set_ignition(burn_duration=0.1)
    assert len(src.sample(rng, 50, 0.5)) == 0     # burnt out at 0.35 s
    assert src.ignition.ignition_time == 0.25
    with pytest.raises(ValueError, match="burn_duration"):
        src.set_ignition(burn_duration=-1)


def test_maps_need_uvs():
    with pytest.raises(ValueError, match="UV"):
        SurfaceSource(*shapes.plane()[:2], fuel_map=np.ones((2, 2)))


def test_volume_samples_stay_inside_the_mesh():
    vertices, tris, _ = shapes.sphere(0.5, 24, 12)
    src = VolumeSource(vertices, tris, glimmers_per_step=(500, 500))
    em = src.sample(np.random.default_rng(3), 5000, 0.0)
    r = np.linalg.norm(em.positions, axis=1)
    assert len(em) == 5000
    # The polygonal sphere's faces are at least cos(π/24)·cos(π/12)·0.5 from the centre.
    assert r.max() <= 0.5 + 1e-9
    assert np.quantile(r, 0.5) > 0.5 * 0.5 ** (1 / 3) - 0.03   # uniform in volume: median radius ≈ 0.397


def test_inside_test_is_exact_for_a_box():
    vertices, tris, _ = shapes.box((1.0, 2.0, 0.5))
    test = MeshInsideTest(vertices, tris)
    points = np.random.default_rng(0).uniform(-1.2, 1.2, (20000, 3))
    expected = (np.abs(points[:, 0]) < 0.5) & (np.abs(points[:, 1]) < 1.0) & (np.abs(points[:, 2]) < 0.25)
    assert np.array_equal(test(points), expected)


def test_volume_fuel_and_propagation_maps_in_3d():
    vertices, tris, _ = shapes.box((1.0, 1.0, 1.0))
    fuel = np.ones((4, 4, 4))
    fuel[:2] = 0.0  # x < 0 never burns
    src = VolumeSource(vertices, tris, fuel_map=fuel, glimmers_per_step=(2000, 2000),
                       propagation_map=lambda p: p[:, 2] + 0.5, propagation_time=1.0)  # a gradient up Z
    rng = np.random.default_rng(4)
    em = src.sample(rng, 4000, 0.5)
    assert em.positions[:, 0].min() > -0.13          # trilinear blending reaches half a voxel (1/8)
    assert em.positions[:, 2].max() <= 0.0 + 1e-9     # only the lower half has ignited at t = 0.5
    assert len(src.sample(rng, 4000, 1.0)) > len(em)


def test_volume_source_needs_an_inside():
    vertices, tris, _ = shapes.plane()
    with pytest.raises(ValueError, match="no inside"):
        VolumeSource(vertices, tris)


def test_moving_surface_drags_attached_glimmers_and_blows_their_chains_back():
    """The paper's virtual movement: the chain is traced in the source's frame, with wind − v_source."""
    vertices, tris, _ = shapes.plane((0.2, 0.2), (1, 1))
    glimmers = GlimmerSettings(attached_fraction=1.0, max_length=(5, 5), length_interval=(0.05, 0.05),
                               speed_multiplier=(1.0, 1.0), chain_step=0.02)
    src = SurfaceSource(vertices, tris, glimmers_per_step=(20, 20))
    sim = Simulation(calm_settings(wind=(0, 0, 1.0), glimmers=glimmers, time_step=0.01), [src])
    velocity = np.array([2.0, 0.0, 0.0])
    for step in range(1, 30):
        src.set_geometry(vertices + velocity * 0.01 * step)
        sim.step()
    g = sim.glimmers
    np.testing.assert_allclose(g.frame_velocity, np.tile(velocity, (len(g), 1)), atol=1e-9)
    # Bases ride on the moved plane.
    assert np.all(np.abs(g.base[:, 0] - 2.0 * 0.29) <= 0.1 + 1e-9)   # 29 steps of 0.01 s at 2 m/s
    steps = np.diff(g.chain[g.length == 5], axis=1)
    np.testing.assert_allclose(steps, np.broadcast_to(0.02 * (np.array([0, 0, 1.0]) - velocity), steps.shape),
                               atol=1e-12)


def test_moving_volume_source_carries_its_glimmers():
    vertices, tris, _ = shapes.box((0.2, 0.2, 0.2))
    src = VolumeSource(vertices, tris, glimmers_per_step=(50, 50))
    sim = Simulation(calm_settings(glimmers=GlimmerSettings(attached_fraction=1.0)), [src])
    for step in range(1, 6):
        m = np.eye(4)
        m[:3, 3] = (0.0, 0.0, 0.1 * step)
        src.set_transform(m)
        sim.step()
    g = sim.glimmers
    assert np.all(np.abs(g.base[:, 2] - 0.5) <= 0.1 + 1e-9)
    np.testing.assert_allclose(g.frame_velocity[:, 2], 10.0, rtol=1e-9)


def test_a_topology_change_lets_attached_glimmers_go():
    vertices, tris, _ = shapes.plane((0.2, 0.2), (2, 2))
    src = SurfaceSource(vertices, tris, glimmers_per_step=(10, 10))
    sim = Simulation(calm_settings(glimmers=GlimmerSettings(attached_fraction=1.0)), [src])
    sim.step()
    src.set_geometry(*shapes.plane((0.2, 0.2), (3, 3))[:2])
    sim.step()
    g = sim.glimmers
    born_before = g.ident < 10
    assert g.detached[born_before].all() and not g.detached[~born_before].any()


def test_describe_tells_sources_apart_by_what_they_emit_from():
    vertices, tris, uvs = shapes.plane((1.0, 1.0), (4, 4))
    fuel = np.ones((4, 4))
    a = SurfaceSource(vertices, tris, uvs=uvs, fuel_map=fuel).describe()
    same = SurfaceSource(vertices, tris, uvs=uvs, fuel_map=fuel).describe()
    fuel[0, 0] = 0.5
    other_map = SurfaceSource(vertices, tris, uvs=uvs, fuel_map=fuel).describe()
    later = SurfaceSource(vertices, tris, uvs=uvs, fuel_map=np.ones((4, 4)), ignition_time=1.0).describe()

    def equal(x, y):
        return x.keys() == y.keys() and all(np.array_equal(x[k], y[k]) for k in x)

    assert equal(a, same) and not equal(a, other_map) and not equal(a, later)
    box = VolumeSource(*shapes.box()[:2], propagation_map=lambda p: p[:, 2]).describe()
    assert box["kind"] == "VOLUME" and "propagation_map/function" in box
