"""Smoke: puffs released by shrinking glimmer tips, carried by the field, voxelized on a grid of their own."""

import math
from dataclasses import replace

import numpy as np
import pytest

from blender_fire_addon.core import (
    FieldSettings,
    FireSettings,
    FireSettingsError,
    GridSpec,
    Simulation,
    SmokeSettings,
    SurfaceSource,
    VortexParticleSettings,
    shapes,
    smoke_grid,
    voxelize_smoke,
)
from blender_fire_addon.core.flow import VelocityField, buoyant_speed
from blender_fire_addon.core.noise import PerlinNoise
from blender_fire_addon.core.smoke import SmokeFrame, SmokePuffs, puff_mass_left, puff_sigma
from tests.support.frames import turned_domain_matrix
from tests.support.references import brute_force_smoke

SMOKY = SmokeSettings(amount=1.0, release_share=0.2)


def _moments(values, grid):
    ijk = np.stack(np.meshgrid(*[np.arange(n) for n in grid.shape], indexing="ij"), axis=-1)
    x = grid.voxel_centres(ijk)
    mass = values.sum()
    centre = (x * values[..., None]).sum(axis=(0, 1, 2)) / mass
    spread = np.sqrt(((x - centre) ** 2 * values[..., None]).sum(axis=(0, 1, 2)) / mass)
    return mass * grid.voxel_volume, centre, spread


@pytest.mark.parametrize("sigma", [0.03, 0.08, 0.13, 0.2, 0.3])
def test_a_puff_keeps_its_smoke_and_about_its_width(sigma):
    grid = GridSpec(0.05, (-1.5, -1.5, -1.5), (1.5, 1.5, 1.5))
    frame = SmokeFrame(np.array([[0.013, -0.02, 0.1]]), np.array([sigma]), np.array([2.0]))
    mass, centre, spread = _moments(voxelize_smoke(frame, grid).to_dense(), grid)
    ref_mass, ref_centre, ref_spread = _moments(brute_force_smoke(frame, grid), grid)
    assert mass == pytest.approx(ref_mass, rel=5e-3) and mass == pytest.approx(2.0, rel=5e-3)
    np.testing.assert_allclose(centre, ref_centre, atol=0.01)
    # Within half an octave of levels, and no narrower than the grid resolves (about a voxel, 0.05 m).
    np.testing.assert_allclose(spread, np.maximum(ref_spread, 0.058), rtol=0.2)


def test_many_puffs_add_up_and_stay_sparse():
    rng = np.random.default_rng(3)
    frame = SmokeFrame(
        rng.uniform(-0.3, 0.3, (400, 3)) + (0, 0, 1.0), rng.uniform(0.04, 0.3, 400), rng.uniform(0.1, 1.0, 400)
    )
    grid = GridSpec(0.1, (-2, -2, 0), (2, 2, 4))
    volume = voxelize_smoke(frame, grid)
    assert volume.total() == pytest.approx(frame.total(), rel=1e-3)
    dense = brute_force_smoke(frame, grid)
    smoke = volume.to_dense()
    assert np.corrcoef(smoke.ravel(), dense.ravel())[0, 1] > 0.97
    assert volume.tile_count < 0.5 * np.prod(-(-np.asarray(grid.shape) // 8))  # the empty box is not stored


def test_puffs_land_where_they_are_in_a_placed_and_turned_domain():
    """A domain away from the origin and turned (as every preset's is: centred above its fire): the smoke grid
    is placed as the fire's, and each puff lands at its world position (against the brute-force Gaussians
    at the voxels' world centres)."""
    box_to_world = turned_domain_matrix()
    fire_grid = GridSpec.oriented(box_to_world, 40)
    grid = smoke_grid(fire_grid, SmokeSettings(resolution_divisor=2))
    assert grid.grid_to_world == fire_grid.grid_to_world
    rng = np.random.default_rng(4)
    high = np.array([0.3, -0.2, 1.75])  # 0.55 m above the domain's centre: outside a box centred at the origin
    frame = SmokeFrame(high + rng.uniform(-0.15, 0.15, (60, 3)), rng.uniform(0.05, 0.12, 60), rng.uniform(0.5, 1, 60))
    volume = voxelize_smoke(frame, grid)
    assert volume.total() == pytest.approx(frame.total(), rel=1e-3)
    smoke, dense = volume.to_dense(), brute_force_smoke(frame, grid)
    assert np.corrcoef(smoke.ravel(), dense.ravel())[0, 1] > 0.85  # puffs narrower than its 0.12 m voxels
    ijk = np.stack(np.meshgrid(*[np.arange(n) for n in grid.shape], indexing="ij"), axis=-1)
    centre = (grid.voxel_centres(ijk) * smoke[..., None]).sum(axis=(0, 1, 2)) / smoke.sum()
    np.testing.assert_allclose(centre, (frame.positions * frame.masses[:, None]).sum(0) / frame.masses.sum(), atol=0.02)


def test_puffs_spread_and_thin_with_age():
    s = SmokeSettings(amount=1, size=0.05, spread=4)
    assert puff_sigma(np.array([0.0, 1.0]), s) == pytest.approx([0.05, 0.25])
    assert puff_mass_left(np.array([0.0, 0.125, 0.25, 0.5, 0.75, 1.0])) == pytest.approx([0, 0.5, 1, 1, 0.5, 0])


def test_cooling_smoke_rises_less():
    field = VelocityField(FieldSettings(buoyancy=9.0, buoyancy_max_speed=3.0, noise_amplitude=0.0), PerlinNoise(0), 0.0)
    puffs = SmokePuffs()
    settings = SmokeSettings(amount=1, release_share=1.0, lifetime=(10, 10), rise=0.5, cooling_time=0.5)
    puffs.release(np.random.default_rng(0), np.zeros((2, 3)), np.ones(2), np.array([0.4, 0.4]), settings)
    puffs.age[1] = 1.0
    start = puffs.position.copy()
    puffs.advance(0.01, field, settings)
    rise = (puffs.position - start)[:, 2] / 0.01
    expected = 0.5 * buoyant_speed(np.array([0.4, 0.4]), 9.0, 3.0) * np.exp(-np.array([0.0, 1.0]) / 0.5)
    np.testing.assert_allclose(rise, expected, rtol=1e-9)


def _burning_plane(smoke):
    vertices, triangles, _ = shapes.plane((0.5, 0.5))
    settings = FireSettings(seed=5, smoke=smoke, vortices=VortexParticleSettings(per_step=(1, 2)))
    return Simulation(settings, [SurfaceSource(vertices, triangles, glimmers_per_step=(15, 20))])


def test_smoke_rises_from_the_flame_tips_and_leaves_the_flames_as_they_were():
    smoky, clean = _burning_plane(SMOKY), _burning_plane(SmokeSettings())
    for _ in range(96):
        smoky.step()
        clean.step()
    np.testing.assert_array_equal(smoky.glimmers.chain, clean.glimmers.chain)  # smoke has its own generator
    assert len(clean.smoke) == 0 and len(smoky.smoke) > 100
    tops = smoky.glimmers.chain[..., 2].max(axis=1)
    assert np.median(smoky.smoke.position[:, 2]) > np.median(tops)  # above the flames, not under them
    frame = smoky.smoke_frame()
    volume = voxelize_smoke(frame, smoke_grid(GridSpec(0.05, (-2, -2, -0.5), (2, 2, 5)), SMOKY))
    assert volume.grid.voxel_size == pytest.approx(0.1)
    assert volume.total() == pytest.approx(frame.total(), rel=0.05)  # a little may have left the box


def test_a_bigger_fire_makes_wider_puffs():
    """Puffs are as wide as the fire's size says (FireSizeSettings): a 2 m plane's k times the reference
    puff size, the puffs of the same fire at the reference size 1×."""
    frames = {}
    for side in (0.5, 2.0):
        vertices, triangles, _ = shapes.plane((side, side))
        sim = Simulation(FireSettings(seed=5, smoke=SMOKY), [SurfaceSource(vertices, triangles)])
        for _ in range(48):
            sim.step()
        frame = sim.smoke_frame()
        assert len(frame) > 20
        expected = puff_sigma(sim.smoke.age_fraction, replace(SMOKY, size=SMOKY.size * sim.scale))
        np.testing.assert_allclose(frame.sigmas, expected, rtol=1e-12)
        frames[side] = (sim.scale, np.median(frame.sigmas))
    (k_small, small), (k_big, big) = frames[0.5], frames[2.0]
    assert k_big / k_small > 2.5 and big / small > 2.0


def test_smoke_survives_saving_and_loading():
    sim = _burning_plane(SMOKY)
    for _ in range(40):
        sim.step()
    state = {k: np.array(v) for k, v in sim.state_dict().items()}
    copy = _burning_plane(SMOKY)
    copy.load_state_dict(state)
    for _ in range(10):
        sim.step()
        copy.step()
    np.testing.assert_array_equal(sim.smoke.position, copy.smoke.position)


def test_bad_smoke_settings_name_themselves():
    with pytest.raises(FireSettingsError, match="smoke release_share"):
        SmokeSettings(release_share=0.0)
    with pytest.raises(FireSettingsError, match="smoke lifetime"):
        SmokeSettings(lifetime=(3, 1))
    assert not SmokeSettings().enabled and math.isclose(SMOKY.amount, 1.0)
