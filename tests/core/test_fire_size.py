"""Fire size (Froude similarity): the footprint, the scale factor, scaled settings, and a fire k times larger
being the same fire k times larger and √k times slower."""

import math

import numpy as np
import pytest

from blender_fire_addon.core import (
    FieldSettings,
    FireSettings,
    FireSizeSettings,
    FlowPrimitive,
    Simulation,
    SurfaceSource,
    VolumeSource,
    VortexParticleSettings,
    expected_flame_height,
    footprint,
    scale_factor,
    scaled_settings,
    shapes,
)
from blender_fire_addon.core.density import voxelize
from blender_fire_addon.core.fire_size import RISE_RESPONSE, heskestad_height
from blender_fire_addon.core.grid import GridSpec
from tests.support.plane_fire_tops import median_flame_top


def plane_source(width, depth=None, centre=(0.0, 0.0, 0.0)):
    return SurfaceSource(*shapes.plane((width, width if depth is None else depth), (4, 4), centre)[:2])


def test_footprint_is_the_side_of_a_square_the_diameter_of_a_disc_and_the_mean_of_a_rectangle():
    assert footprint([plane_source(1.0)]).diameter == pytest.approx(1.0)
    assert footprint([plane_source(2.0, 0.5)]).diameter == pytest.approx(1.0)
    disc = SurfaceSource(*shapes.ring(0.0, 0.7, segments=64)[:2])
    assert footprint([disc]).diameter == pytest.approx(1.4 * math.cos(math.pi / 64), rel=1e-5)  # across flats
    fire = footprint([plane_source(1.0, centre=(3.0, -1.0, 0.5)), plane_source(1.0, centre=(3.0, -1.0, 1.5))])
    np.testing.assert_allclose(fire.centre, [3.0, -1.0, 0.5])
    assert fire.lowest == pytest.approx(0.5)


def test_a_vertical_emitter_gets_a_size_from_its_width():
    vertices, triangles, _ = shapes.plane((1.0, 1.0), (2, 2))
    wall = SurfaceSource(vertices[:, [0, 2, 1]], triangles)  # the plane stood up in XZ: no depth at all
    assert footprint([wall]).diameter == pytest.approx(math.sqrt(1.0 * 0.25))


def test_a_volume_source_footprint_follows_its_transform():
    box = VolumeSource(*shapes.box((1.0, 1.0, 1.0))[:2], transform=np.diag([2.0, 2.0, 2.0, 1.0]))
    assert footprint([box]).diameter == pytest.approx(2.0)


def test_scale_factor_follows_the_fuel_a_flame_height_or_nothing():
    fire = footprint([plane_source(3.0)])
    assert scale_factor(FireSizeSettings(reference_diameter=1.5), fire) == pytest.approx(2.0)
    asked = FireSizeSettings(mode="FLAME_HEIGHT", reference_flame_height=1.5, flame_height=6.0)
    assert scale_factor(asked, fire) == pytest.approx(4.0)
    assert scale_factor(FireSizeSettings(mode="FIXED"), fire) == 1.0
    froude = FireSizeSettings(reference_flame_height=1.5, heat_release=0.0)
    assert expected_flame_height(froude, 2.0) == pytest.approx(3.0)


def test_scaled_settings_scale_lengths_by_k_and_speeds_and_times_by_its_root():
    wind, primitive = (1.0, 0.5, 0.0), FlowPrimitive("VORTEX", (0, 0, 1), 2.0, 0.8)
    froude = FireSizeSettings(heat_release=0.0)  # flames in proportion (Heskestad's heights: below)
    s = FireSettings(field=FieldSettings(wind=wind, primitives=(primitive,)), size=froude)
    k = 9.0
    big = scaled_settings(s, k)
    g, f, v, p = s.glimmers, s.field, s.vortices, s.puffing
    assert big.glimmers.chain_step == pytest.approx(3 * g.chain_step)
    assert big.glimmers.length_interval == pytest.approx(tuple(3 * x for x in g.length_interval))
    assert big.glimmers.flare_drag_time == pytest.approx(3 * g.flare_drag_time)
    assert big.field.noise_scale == pytest.approx(9 * f.noise_scale)
    assert big.field.noise_amplitude == pytest.approx(3 * f.noise_amplitude)
    assert big.field.noise_rate == pytest.approx(f.noise_rate / 3)
    assert big.field.buoyancy_max_speed == pytest.approx(3 * f.buoyancy_max_speed)
    assert big.vortices.radius == pytest.approx(tuple(9 * x for x in v.radius))
    assert big.vortices.strength == pytest.approx(3 * v.strength)
    assert big.vortices.lifetime == pytest.approx(tuple(3 * x for x in v.lifetime))
    assert big.vortices.wander_rate == pytest.approx(v.wander_rate / 3)
    assert big.puffing.strength == pytest.approx(3 * p.strength)
    # The scene's own values and the dimensionless ones stay.
    assert big.field.buoyancy == f.buoyancy and big.field.wind == wind and big.field.primitives == (primitive,)
    assert big.time_step == s.time_step and big.glimmers.max_length == g.max_length
    assert big.glimmers.speed_multiplier == g.speed_multiplier and big.puffing.frequency == p.frequency
    assert scaled_settings(s, 1.0) is s


def _fire(k, steps=40):
    """A plane fire k metres wide, stepped √k/48 s at a time: the same fire as k = 1, if similarity holds."""
    settings = FireSettings(
        time_step=math.sqrt(k) / 48,
        seed=3,
        vortices=VortexParticleSettings(rate=40.0),
        size=FireSizeSettings(heat_release=0.0),  # Froude similarity alone
    )
    sim = Simulation(settings, [plane_source(k)])
    for _ in range(steps):
        sim.step()
    return sim


def test_a_fire_four_times_larger_is_the_same_fire_four_times_larger_and_twice_as_slow():
    """With k = 4 every scaling is a power of two, so the similarity is exact in floating point."""
    small, big = _fire(1.0), _fire(4.0)
    assert small.scale == 1.0 and big.scale == 4.0
    a, b = small.frame(), big.frame()
    assert len(a) > 50 and len(small.vortex_particles) > 2 and len(small.puff_rings) == 1
    np.testing.assert_array_equal(b.lengths, a.lengths)
    np.testing.assert_array_equal(b.positions, 4 * a.positions)
    np.testing.assert_array_equal(b.velocities, 2 * a.velocities)
    np.testing.assert_array_equal(b.scale, 4 * a.scale)
    np.testing.assert_array_equal(big.vortex_particles.radius, 4 * small.vortex_particles.radius)
    np.testing.assert_array_equal(big.puff_rings.position, 4 * small.puff_rings.position)
    # Voxelized on a grid four times coarser, it is the same density (glimmers are as thick as their fire).
    fine = voxelize(a, GridSpec.from_resolution((-1, -1, -0.2), (1, 1, 2), 32))
    coarse = voxelize(b, GridSpec.from_resolution((-4, -4, -0.8), (4, 4, 8), 32))
    np.testing.assert_allclose(coarse.to_dense(), fine.to_dense(), atol=1e-6)
    assert fine.total_density() > 0


def test_a_larger_fire_holds_as_many_glimmers_and_a_fixed_size_does_not_scale():
    assert len(_fire(4.0).glimmers) == len(_fire(1.0).glimmers)
    fixed = FireSettings(seed=3, size=FireSizeSettings(mode="FIXED"))
    sim = Simulation(fixed, [plane_source(4.0)])
    sim.step()
    assert sim.scale == 1.0 and sim.effective_settings is fixed


def _turned(angle, axis=2):
    """A 4×4 rotation by ``angle`` radians about world ``axis``, moved off the origin."""
    c, s = math.cos(angle), math.sin(angle)
    i, j = [a for a in range(3) if a != axis]
    m = np.eye(4)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    m[:3, 3] = (0.7, -1.3, 0.2)
    return m


def test_turning_an_emitter_about_the_up_axis_leaves_the_fire_size():
    """A 1 × 0.2 m plane turned about Z: D = √(1 · 0.25) (its depth counts as a quarter of its length) at every
    angle (the world-axis box made it 0.5 → 0.85 m at 45°, flames 0.61 → 1.08 m), and one D at every angle for a
    star of logs, the Campfire's shape."""
    vertices, triangles, _ = shapes.plane((1.0, 0.2), (8, 2))
    logs = [shapes.box((1.0, 0.12, 0.12), (0.0, 0.0, 0.06)) for _ in range(5)]
    star_vertices = np.concatenate(
        [(log[0] - [0.3, 0.0, 0.0]) @ _turned(2 * math.pi * i / 5)[:3, :3].T for i, log in enumerate(logs)]
    )
    star_triangles = np.concatenate([log[1] + 8 * i for i, log in enumerate(logs)])
    for verts, tris, expected in ((vertices, triangles, 0.5), (star_vertices, star_triangles, None)):
        sizes = []
        for angle in np.radians(np.arange(0.0, 181.0, 7.5)):
            source = SurfaceSource(verts, tris)
            source.place(transform=_turned(angle))
            sizes.append(footprint([source]).diameter)
        np.testing.assert_allclose(sizes, sizes[0], rtol=1e-6)
        if expected is not None:
            assert sizes[0] == pytest.approx(expected, rel=1e-6)


def test_the_fire_size_stays_as_the_emitter_spins_and_moves_and_follows_its_shape():
    """Over a bake of an emitter that spins about Z and travels, k does not change (it was recomputed from the
    world-axis box every step, so it pulsed twice a turn); scaled ×2, the same emitter makes a fire twice as
    large."""
    vertices, triangles, _ = shapes.plane((1.0, 0.2), (8, 2))
    source = SurfaceSource(vertices, triangles)
    source.place(transform=_turned(0.0))
    sim = Simulation(FireSettings(seed=1), [source])
    scales = []
    for step in range(48):
        m = _turned(step * 0.2)
        m[:3, 3] += (0.05 * step, 0.0, 0.0)
        source.set_geometry(transform=m)
        sim.step()
        scales.append(sim.scale)
    np.testing.assert_allclose(scales, 0.5, rtol=1e-6)
    larger = _turned(0.3)
    larger[:3, :3] *= 2.0
    source.set_geometry(transform=larger)
    sim.step()
    assert sim.scale == pytest.approx(1.0, rel=1e-6)


def test_heskestads_flame_height_and_the_stretch_that_follows_it():
    """L = 0.235 Q^(2/5) − 1.02 D, written out at the fire-facts figures: a 1 m pool at 500 kW/m² has flames
    about 1.5 m tall; at 750 kW/m² (wood-like) L/D is 3.0 at 0.25 m, 2.0 at 1 m and 1.3 at 4 m."""
    assert heskestad_height(1.0, 500.0) == pytest.approx(1.54, abs=0.01)
    for d, ratio in ((0.25, 3.0), (1.0, 2.0), (4.0, 1.3)):
        assert heskestad_height(d, 750.0) / d == pytest.approx(ratio, abs=0.06)
    size = FireSizeSettings(heat_release=500.0)  # 1 m reference
    for k in (0.25, 4.0):
        expected = heskestad_height(k, 500.0) / heskestad_height(1.0, 500.0)
        assert expected_flame_height(size, k) == pytest.approx(1.5 * expected)
        scaled = scaled_settings(FireSettings(size=size), k)
        assert scaled.field.rise_stretch == pytest.approx((expected / k) ** (1.0 / RISE_RESPONSE))
        assert scaled.field.buoyancy_max_speed == pytest.approx(3.0 * math.sqrt(k))
    assert expected_flame_height(FireSizeSettings(heat_release=0.0), 4.0) == pytest.approx(6.0)  # 0: Froude
    asked = FireSizeSettings(mode="FLAME_HEIGHT", flame_height=3.0)
    assert scaled_settings(FireSettings(size=asked), 2.0).field.rise_stretch == 1.0  # the asked height is kept


def _mean_top(side):
    """Median flame top of the default fire burning a fuel of 500 kW/m² on a ``side`` m plane."""
    settings = FireSettings(seed=5, size=FireSizeSettings(heat_release=500.0))
    return median_flame_top(settings, side, heskestad_height(side, 500.0))


def test_flame_heights_follow_heskestad_across_sizes():
    """Fires of 0.25, 1 and 4 m of a 500 kW/m² fuel: their flame tops relative to the 1 m fire's follow
    Heskestad's L(D)/L(1 m) (0.38 and 2.40 at 500 kW/m²) within 15 %, not D (0.25 and 4: Froude alone)."""
    one = _mean_top(1.0)
    for side in (0.25, 4.0):
        expected = heskestad_height(side, 500.0) / heskestad_height(1.0, 500.0)
        assert _mean_top(side) / one == pytest.approx(expected, rel=0.15), side
