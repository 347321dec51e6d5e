"""Fire sources (paper §3.2): surfaces by area, counts, fuel and propagation maps, volumes, moving sources."""

import numpy as np
import pytest

from blender_fire_addon.core import (
    DEFAULT_GLIMMER_RATE,
    FireSettingsError,
    GlimmerSettings,
    MeshInsideTest,
    Simulation,
    SourceGeometry,
    SurfaceSource,
    VolumeSource,
    shapes,
)
from tests.support.settings import calm_settings, chi_square, chi_square_limit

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


def subtriangle_bins(tri, bary, k):
    """Bin of each point among the k² sub-triangles of its triangle (midpoint-style subdivision)."""
    scaled = bary[:, 1:] * k
    ij = np.minimum(np.floor(scaled).astype(int), k - 1)
    up = (scaled - ij).sum(axis=1) < 1
    return ((tri * k + ij[:, 0]) * k + ij[:, 1]) * 2 + up


def expected_subtriangle_mass(areas, corner_weights, k):
    """∫ of the linear weight over every sub-triangle (area × mean of its corner values, exact for a linear
    function), indexed as subtriangle_bins; 0 for codes that name no sub-triangle."""
    mass = np.zeros(len(areas) * k * k * 2)
    for t, (area, (w0, w1, w2)) in enumerate(zip(areas, corner_weights)):

        def mean_weight(corners, w0=w0, w1=w1, w2=w2):
            return np.mean([w0 + (w1 - w0) * a / k + (w2 - w0) * b / k for a, b in corners])

        for i in range(k):
            for j in range(k - i):
                mass[((t * k + i) * k + j) * 2 + 1] = area / k**2 * mean_weight([(i, j), (i + 1, j), (i, j + 1)])
                if i + j <= k - 2:
                    down = [(i + 1, j), (i, j + 1), (i + 1, j + 1)]
                    mass[((t * k + i) * k + j) * 2] = area / k**2 * mean_weight(down)
    return mass


def test_weighted_surface_sampling_is_exactly_area_times_interpolated_weight():
    """Chi-square over 4² sub-triangles of two triangles with non-binary corner weights. The old sampler chose
    a triangle by area × mean weight, then rejected against its corner maximum: it returned a third fewer
    points than asked and shifted births towards evenly weighted triangles."""
    vertices, tris = two_triangles(3.0)
    weights = np.array([1.0, 0.2, 0.5, 0.3, 0.3, 2.0])
    src = SurfaceSource(vertices, tris, vertex_weights=weights)
    n, k = 60000, 4
    em = src.sample(np.random.default_rng(RNG_SEED), n, 0.0)
    assert len(em) == n
    expected = expected_subtriangle_mass([0.5, 1.5], weights[tris], k)
    bins = expected > 0
    observed = np.bincount(subtriangle_bins(em.anchor_index, em.anchor_coords, k), minlength=expected.size)
    assert observed[~bins].sum() == 0
    expected = n * expected[bins] / expected.sum()
    assert chi_square(observed[bins], expected) < chi_square_limit(bins.sum() - 1)
    # Time-dependent weights with a zero corner: still exactly n, none where the weight is 0 everywhere.
    src.vertex_weights = lambda t: np.array([0.0, 0.0, 0.0, 1.0, t, 0.5])
    em = src.sample(np.random.default_rng(1), 5000, 2.0)
    assert len(em) == 5000 and np.all(em.anchor_index == 1)


def octahedron():
    """|x| + |y| + |z| ≤ 1: faces slanted against every grid axis (the volume sampler's cells are axis-aligned)."""
    vertices = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    tris = [[x, y, z] for x in (0, 1) for y in (2, 3) for z in (4, 5)]
    return vertices, np.array(tris)


def test_volume_sampling_is_uniform_and_returns_as_many_as_asked():
    """Chi-square over L1 shells × octants of an octahedron: P(|x|₁ ≤ ρ) = ρ³, each octant 1/8."""
    src = VolumeSource(*octahedron(), resolution=16)
    n, shells = 80000, 10
    em = src.sample(np.random.default_rng(RNG_SEED), n, 0.0)
    assert len(em) == n
    p = em.positions
    rho = np.abs(p).sum(axis=1)
    assert rho.max() <= 1 + 1e-12
    shell = np.minimum((rho**3 * shells).astype(int), shells - 1)  # equal-volume shells
    octant = (p[:, 0] > 0) * 4 + (p[:, 1] > 0) * 2 + (p[:, 2] > 0)
    observed = np.bincount(shell * 8 + octant, minlength=shells * 8)
    assert chi_square(observed, np.full(shells * 8, n / (shells * 8))) < chi_square_limit(shells * 8 - 1)
    for small in (1, 3, 17):
        assert len(src.sample(np.random.default_rng(small), small, 0.0)) == small


def test_a_wall_thinner_than_a_sampling_cell_still_burns_uniformly():
    """A hollow box (walls 1 cm, the sampler's cells 3 cm: no cell centre is inside): exactly n points, all in
    the walls, spread over the six walls by their volumes (the old sampler said the mesh had no inside)."""
    outer, tris, _ = shapes.box((1.0, 1.0, 1.0))
    inner = outer * 0.98
    src = VolumeSource(np.concatenate([outer, inner]), np.concatenate([tris, tris[:, ::-1] + len(outer)]))
    n = 30000
    p = src.sample(np.random.default_rng(2), n, 0.0).positions
    assert len(p) == n
    depth = 0.5 - np.abs(p).max(axis=1)  # distance inside the outer face
    assert depth.min() >= -1e-12 and depth.max() <= 0.01 + 1e-12
    wall = np.argmax(np.abs(p), axis=1) * 2 + (p[np.arange(n), np.argmax(np.abs(p), axis=1)] > 0)
    assert chi_square(np.bincount(wall, minlength=6), np.full(6, n / 6)) < chi_square_limit(5)


def test_fuel_decides_how_many_of_the_asked_points_burn():
    """The fuel (map × fuel_strength) is a birth probability and a mass scale: n asked, Binomial(n, fuel) born."""
    vertices, tris, uvs = shapes.plane((1.0, 1.0), (4, 4))
    n = 20000
    for src in (
        SurfaceSource(vertices, tris, uvs=uvs, fuel_map=np.full((2, 2), 0.5)),
        VolumeSource(*shapes.box()[:2], fuel_map=np.full((2, 2, 2), 0.5)),
    ):
        full = src.sample(np.random.default_rng(0), n, 0.0)
        assert abs(len(full) - n * 0.5) < 4 * np.sqrt(n * 0.25)
        np.testing.assert_allclose(full.fuel, 0.5)
        src.set_ignition(fuel_strength=0.4)  # e.g. an animated strength, read before a step
        weak = src.sample(np.random.default_rng(0), n, 0.0)
        assert abs(len(weak) - n * 0.2) < 4 * np.sqrt(n * 0.16)
        np.testing.assert_allclose(weak.fuel, 0.2)
        src.set_ignition(fuel_strength=0.0)
        assert len(src.sample(np.random.default_rng(0), n, 0.0)) == 0
    with pytest.raises(ValueError, match="fuel_strength"):
        src.set_ignition(fuel_strength=1.5)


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


def test_a_volume_rate_is_per_cubic_metre_of_the_transformed_mesh():
    box = VolumeSource(*shapes.box((1.0, 2.0, 0.5))[:2], glimmer_rate=50.0, transform=np.diag([2.0, 1.0, 3.0, 1.0]))
    assert box.measure() == pytest.approx(1.0 * 2.0 * 0.5 * 6.0)
    assert box.surface_area() == pytest.approx(2 * (2 * 2 + 2 * 1.5 + 2 * 1.5))  # 2×2×1.5 box in the world
    assert box.expected_count(0.0, 0.1, scale=2.0) == pytest.approx(50.0 * 6.0 * 0.1 / 2**3.5)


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


def test_a_count_per_step_from_a_range_or_a_function_of_time():
    rng = np.random.default_rng(1)
    src = SurfaceSource(*shapes.plane()[:2], glimmers_per_step=(3, 7))
    assert src.emission_mode == "PER_STEP" and src.glimmer_rate is None
    counts = {src.count_for_step(rng, 0.0, 0.01) for _ in range(300)}
    assert counts == {3, 4, 5, 6, 7}
    assert {src.count_for_step(rng, 0.0, 1.0, scale=3.0) for _ in range(300)} == counts  # whatever the step
    src.glimmers_per_step = lambda t: 10 * t
    assert src.count_for_step(rng, 2.0, 0.01) == 20
    mean = np.mean([src.count_for_step(rng, 0.25, 0.01) for _ in range(4000)])
    assert abs(mean - 2.5) < 0.05  # fractional counts are emitted on average


def half_black_fuel():
    fuel = np.ones((4, 8))
    fuel[:, :4] = 0.0  # u < 0.5 is black: never burns
    fuel[:, 6:] = 0.5  # u > 0.75 burns at half
    return fuel


def test_no_glimmer_is_born_on_black_fuel_and_fuel_scales_births_and_mass():
    vertices, tris, uvs = shapes.plane((1.0, 1.0), (16, 16))
    settings = calm_settings(glimmers=GlimmerSettings(mass=(1.0, 1.0)))
    sim = Simulation(
        settings, [SurfaceSource(vertices, tris, uvs=uvs, fuel_map=half_black_fuel(), glimmers_per_step=(4000, 4000))]
    )
    sim.step()
    g = sim.glimmers
    u = g.base[:, 0] + 0.5
    assert len(g) > 1000
    assert not np.any(u < 0.5 - 1 / 16)  # bilinear blending reaches half a pixel (1/16) past the edge
    # Pixel centres are at u = (i + 0.5) / 8: fuel is exactly 1 between the centres of pixels 4 and 5,
    # exactly 0.5 past the centre of pixel 6.
    full, half = (u > 0.5625) & (u < 0.6875), u > 0.8125
    np.testing.assert_allclose(g.mass[full], 1.0)
    np.testing.assert_allclose(g.mass[half], 0.5)
    density_ratio = half.sum() / 0.1875 / (full.sum() / 0.125)
    assert abs(density_ratio - 0.5) < 0.08


def test_ignition_follows_the_propagation_map():
    vertices, tris, uvs = shapes.plane((1.0, 1.0), (16, 16))
    propagation = np.tile(np.linspace(0, 1, 32), (4, 1))  # black at u = 0 burns first
    src = SurfaceSource(
        vertices, tris, uvs=uvs, propagation_map=propagation, propagation_time=2.0, glimmers_per_step=(3000, 3000)
    )
    rng = np.random.default_rng(0)
    fronts = []
    for t in (0.2, 0.8, 1.4, 2.0):
        u = src.sample(rng, 3000, t).positions[:, 0] + 0.5
        fronts.append(u.max())
        assert u.max() <= t / 2.0 + 0.05  # nothing past the ignition front g = t / T
    assert fronts == sorted(fronts) and fronts[0] < 0.2 and fronts[-1] > 0.9


def test_burn_duration_makes_a_moving_front_like_the_burning_ring():
    vertices, tris, uvs = shapes.ring(0.05, 0.5, 64, 8)
    radius = np.hypot(*np.meshgrid(np.linspace(-1, 1, 64), np.linspace(-1, 1, 64)))
    src = SurfaceSource(
        vertices,
        tris,
        uvs=uvs,
        propagation_map=np.clip(radius, 0, 1),
        propagation_time=1.0,
        burn_duration=0.2,
        glimmers_per_step=(4000, 4000),
    )
    rng = np.random.default_rng(2)
    for t in (0.3, 0.6):
        r = np.linalg.norm(src.sample(rng, 4000, t).positions[:, :2], axis=1)
        # The burning band is where t - 0.2 < g <= t, with g = 2r (the map spans the ring's square).
        assert r.min() > (t - 0.2) / 2 - 0.03 and r.max() < t / 2 + 0.03


def test_ignition_can_change_between_steps():
    src = SurfaceSource(*shapes.plane()[:2], ignition_time=1.0, glimmers_per_step=(50, 50))
    rng = np.random.default_rng(0)
    assert len(src.sample(rng, 50, 0.5)) == 0
    src.set_ignition(ignition_time=0.25)  # an animated ignition time moved earlier
    assert len(src.sample(rng, 50, 0.5)) == 50
    src.set_ignition(burn_duration=0.1)
    assert len(src.sample(rng, 50, 0.5)) == 0  # burnt out at 0.35 s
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
    assert np.quantile(r, 0.5) > 0.5 * 0.5 ** (1 / 3) - 0.03  # uniform in volume: median radius ≈ 0.397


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
    src = VolumeSource(
        vertices,
        tris,
        fuel_map=fuel,
        glimmers_per_step=(2000, 2000),
        propagation_map=lambda p: p[:, 2] + 0.5,
        propagation_time=1.0,
    )  # a gradient up Z
    rng = np.random.default_rng(4)
    em = src.sample(rng, 4000, 0.5)
    assert em.positions[:, 0].min() > -0.13  # trilinear blending reaches half a voxel (1/8)
    assert em.positions[:, 2].max() <= 0.0 + 1e-9  # only the lower half has ignited at t = 0.5
    assert len(src.sample(rng, 4000, 1.0)) > len(em)


def test_volume_source_needs_an_inside():
    vertices, tris, _ = shapes.plane()
    with pytest.raises(ValueError, match="no inside"):
        VolumeSource(vertices, tris)


def test_moving_surface_drags_attached_glimmers_and_blows_their_chains_back():
    """The paper's virtual movement: the chain is traced in the source's frame, with wind − v_source."""
    vertices, tris, _ = shapes.plane((0.2, 0.2), (1, 1))
    glimmers = GlimmerSettings(
        attached_fraction=1.0,
        max_length=(5, 5),
        length_interval=(0.05, 0.05),
        speed_multiplier=(1.0, 1.0),
        chain_step=0.02,
    )
    src = SurfaceSource(vertices, tris, glimmers_per_step=(20, 20))
    sim = Simulation(calm_settings(wind=(0, 0, 1.0), glimmers=glimmers, time_step=0.01), [src])
    velocity = np.array([2.0, 0.0, 0.0])
    for step in range(1, 30):
        src.set_geometry(vertices + velocity * 0.01 * step)
        sim.step()
    g = sim.glimmers
    np.testing.assert_allclose(g.frame_velocity, np.tile(velocity, (len(g), 1)), atol=1e-9)
    # Bases ride on the moved plane.
    assert np.all(np.abs(g.base[:, 0] - 2.0 * 0.29) <= 0.1 + 1e-9)  # 29 steps of 0.01 s at 2 m/s
    steps = np.diff(g.chain[g.length == 5], axis=1)
    np.testing.assert_allclose(
        steps, np.broadcast_to(0.02 * (np.array([0, 0, 1.0]) - velocity), steps.shape), atol=1e-12
    )


def test_moving_volume_source_carries_its_glimmers():
    vertices, tris, _ = shapes.box((0.2, 0.2, 0.2))
    src = VolumeSource(vertices, tris, glimmers_per_step=(50, 50))
    sim = Simulation(calm_settings(glimmers=GlimmerSettings(attached_fraction=1.0)), [src])
    for step in range(1, 6):
        m = np.eye(4)
        m[:3, 3] = (0.0, 0.0, 0.1 * step)
        src.set_geometry(transform=m)
        sim.step()
    g = sim.glimmers
    assert np.all(np.abs(g.base[:, 2] - 0.5) <= 0.1 + 1e-9)
    np.testing.assert_allclose(g.frame_velocity[:, 2], 10.0, rtol=1e-9)


def rigid_motion(step):
    """A 4×4 mesh → world matrix: turning about Z and rising, a little more each step."""
    angle = 0.1 * step
    m = np.eye(4)
    m[:2, :2] = [[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]]
    m[:3, 3] = (0.3, 0.0, 0.05 * step)
    return m


def test_one_geometry_method_for_both_kinds_a_transform_or_new_vertices():
    """set_geometry(transform=...) moves a surface exactly as passing its world vertices does; a SourceGeometry
    (the scene's hand-over) moves and places a volume as the keywords do."""
    vertices, tris, _ = shapes.plane((0.4, 0.4), (2, 2))
    glimmers = GlimmerSettings(attached_fraction=1.0)

    def run(update):
        src = SurfaceSource(vertices, tris, glimmers_per_step=(20, 20))
        sim = Simulation(calm_settings(glimmers=glimmers), [src])
        for step in range(1, 8):
            update(src, step)
            sim.step()
        return sim.glimmers

    by_matrix = run(lambda src, step: src.set_geometry(transform=rigid_motion(step)))
    by_vertices = run(
        lambda src, step: src.set_geometry(vertices @ rigid_motion(step)[:3, :3].T + rigid_motion(step)[:3, 3])
    )
    np.testing.assert_allclose(by_matrix.base, by_vertices.base, atol=1e-12)
    np.testing.assert_allclose(by_matrix.frame_velocity, by_vertices.frame_velocity, atol=1e-9)

    box, box_tris, _ = shapes.box((0.2, 0.2, 0.2))
    old, new = (VolumeSource(box, box_tris, glimmers_per_step=(30, 30)) for _ in range(2))
    SourceGeometry(transform=rigid_motion(1)).put(old)
    new.place(transform=rigid_motion(1))
    sims = [Simulation(calm_settings(glimmers=glimmers), [src]) for src in (old, new)]
    for step in range(2, 6):
        SourceGeometry(transform=rigid_motion(step)).move(old)
        new.set_geometry(transform=rigid_motion(step))
        for sim in sims:
            sim.step()
    np.testing.assert_array_equal(sims[0].glimmers.base, sims[1].glimmers.base)
    with pytest.raises(ValueError, match="no UVs"):
        new.set_geometry(uvs=np.zeros((8, 2)))


def test_a_deforming_volume_source_births_follow_the_mesh_and_anchors_follow_their_vertex():
    box, tris, _ = shapes.box((0.2, 0.2, 0.2))
    src = VolumeSource(box, tris, glimmers_per_step=(40, 40))
    sim = Simulation(calm_settings(glimmers=GlimmerSettings(attached_fraction=1.0, length_interval=(1.0, 1.0))), [src])
    sim.step()
    born_at_rest = sim.glimmers.base.copy()
    stretch = np.array([3.0, 1.0, 1.0])  # the mesh deforms: stretched along x, moved up
    lift = np.array([0.0, 0.0, 0.5])
    src.set_geometry(box * stretch + lift)
    sim.step()
    g = sim.glimmers
    first = g.ident < 40
    # Anchors of the first births moved with their nearest vertex... (no deformation before: vertex 0, so
    # exactly with vertex 0's displacement) ...
    shift = (box[0] * stretch + lift) - box[0]
    np.testing.assert_allclose(g.base[first], born_at_rest[np.argsort(np.argsort(g.ident[first]))] + shift, atol=1e-12)
    np.testing.assert_allclose(g.frame_velocity[first], np.tile(shift / 0.01, (40, 1)), atol=1e-9)
    # ... and the new births fill the stretched box.
    new = g.base[~first]
    assert np.all(np.abs(new[:, 0]) <= 0.3 + 1e-9) and np.abs(new[:, 0]).max() > 0.15
    assert np.all(np.abs(new[:, 2] - 0.5) <= 0.1 + 1e-9)
    # Once deforming, anchors tie to the nearest vertex: a second deformation that moves only the vertices
    # with x > 0 moves only the glimmers nearest to them.
    moved = box * stretch + lift
    far_side = moved[:, 0] > 0
    moved[far_side, 2] += 0.2
    before = dict(zip(g.ident, g.base.copy()))
    src.set_geometry(moved)
    sim.step()
    g = sim.glimmers
    second = (g.ident >= 40) & (g.ident < 80)
    dz = np.array([b[2] - before[i][2] for i, b in zip(g.ident[second], g.base[second])])
    np.testing.assert_allclose(dz, np.where(g.base[second, 0] > 0, 0.2, 0.0), atol=1e-12)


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


def test_the_inside_of_grid_centres_by_columns_equals_the_point_test():
    vertices, tris, _ = shapes.sphere(0.5, 24, 12)
    test = MeshInsideTest(vertices, tris)
    origin, cell, dims = np.array([-0.53, -0.51, -0.55]), 0.037, (29, 28, 30)
    grid = np.stack(np.meshgrid(*[np.arange(d) for d in dims], indexing="ij"), axis=-1).reshape(-1, 3)
    by_point = test(origin + (grid + 0.5) * cell).reshape(dims)
    assert by_point.sum() > 5000
    np.testing.assert_array_equal(test.grid_centres_inside(origin, cell, dims), by_point)


def test_new_maps_move_where_a_surface_burns():
    """A fuel map changed between steps (an image sequence's next frame) moves the births with it."""
    vertices, tris, uvs = shapes.plane((1.0, 1.0), (1, 1))
    left = np.zeros((4, 4, 1))
    left[:, :2] = 1.0  # columns u < 0.5 burn
    src = SurfaceSource(vertices, tris, uvs=uvs, fuel_map=left, glimmers_per_step=(400, 400))
    rng = np.random.default_rng(RNG_SEED)
    # (Bilinear between pixel centres: the map fades out between u = 3/8 and 5/8, x = -1/8 … 1/8.)
    assert np.all(src.sample(rng, 400, 0.0).positions[:, 0] < 0.125)
    src.set_maps(left[:, ::-1], None)  # now u > 0.5
    assert np.all(src.sample(rng, 400, 0.0).positions[:, 0] > -0.125)
    src.set_maps(None, None)
    assert len(src.sample(rng, 400, 0.0)) == 400
