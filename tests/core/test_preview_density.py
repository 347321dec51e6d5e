"""The live preview's fast density (core/preview_density.py) against the bake's voxelizer on the same grid."""

import numpy as np
import pytest

from blender_fire_addon.core import (
    FireSettings,
    FireSizeSettings,
    GlimmerFrame,
    Simulation,
    SmokeSettings,
    SurfaceSource,
    shapes,
    smoke_grid,
    voxelize_smoke,
)
from blender_fire_addon.core.density import DensitySettings, voxelize
from blender_fire_addon.core.grid import GridSpec
from blender_fire_addon.core.preview_density import dilogarithm, preview_grids, preview_smoke, preview_volume
from tests.support.frames import simulated_sphere_frame

SETTINGS = DensitySettings(thickness=0.1)


@pytest.fixture(scope="module")
def frame():
    frame = simulated_sphere_frame(seed=5, steps=40)
    assert len(frame) > 60 and frame.detached.any()
    return frame


def _grid(resolution, turned=False):
    matrix = np.diag([0.4, 0.4, 0.6, 1.0])
    matrix[2, 3] = 0.3
    if turned:  # a domain turned 30° about z: the grid's own space is not the world's
        c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
        matrix[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ matrix[:3, :3]
    return GridSpec.oriented(matrix, resolution)


def test_dilogarithm_matches_its_series():
    x = np.array([0.0, 0.1, 0.5, 0.9, 0.99])
    k = np.arange(1, 200_000.0)
    np.testing.assert_allclose(dilogarithm(x), (x[:, None] ** k / k**2).sum(axis=1), atol=1e-5)
    assert dilogarithm(1.0) == pytest.approx(np.pi**2 / 6)


@pytest.mark.parametrize(("resolution", "turned"), [(32, False), (48, False), (64, True)])
def test_the_preview_density_is_close_to_the_bakes(frame, resolution, turned):
    grid = _grid(resolution, turned)
    baked, preview = voxelize(frame, grid, SETTINGS), preview_volume(frame, grid, SETTINGS)
    for name in ("density", "flame"):
        a, b = baked.to_dense(name), preview.to_dense(name)
        assert b.sum() == pytest.approx(a.sum(), rel=0.06), name  # the same gas, to a few per cent
        assert np.abs(a - b).mean() < 0.12 * a.mean(), name  # and in the same places
        assert np.abs(a - b).max() < 0.25, name
    assert np.all(preview.flame <= preview.density) and preview.density.max() < 1


def test_the_preview_leaves_out_what_the_bake_leaves_out(frame):
    grid = _grid(48)
    preview = preview_volume(frame, grid, SETTINGS, temperature=True)
    dense = preview.to_dense("density")
    assert np.all((dense == 0) | (dense >= SETTINGS.cutoff))
    # Only tiles holding density, each once, inside the grid.
    assert preview.tile_count > 0 and np.all(preview.density.reshape(preview.tile_count, -1).max(axis=1) > 0)
    assert len({tuple(c) for c in preview.tile_coords}) == preview.tile_count
    t_old, t_young = SETTINGS.temperature_range
    warm = preview.temperature[preview.density > 0]
    assert warm.min() >= t_old - 1e-3 and warm.max() <= t_young + 1e-3
    assert np.all(preview.temperature[preview.density == 0] == 0)


def test_an_empty_frame_and_point_glimmers(frame):
    grid = _grid(32)
    empty = GlimmerFrame(**{k: (v[:0] if isinstance(v, np.ndarray) else v) for k, v in vars(frame).items()})
    assert preview_volume(empty, grid, SETTINGS).tile_count == 0
    grids = preview_grids(empty, grid, SETTINGS)
    assert grids["density"].shape == grid.inside_shape and not grids["density"].any() and not grids["flame"].any()
    points = GlimmerFrame(**{**vars(frame), "lengths": np.ones_like(frame.lengths)})
    baked, preview = voxelize(points, grid, SETTINGS), preview_volume(points, grid, SETTINGS)
    assert preview.density.sum() == pytest.approx(baked.density.sum(), rel=0.1)


def test_the_preview_smoke_is_close_to_the_bakes():
    sim = Simulation(
        FireSettings(seed=3, size=FireSizeSettings(mode="FIXED"), smoke=SmokeSettings(amount=1.0)),
        [SurfaceSource(*shapes.sphere(0.15)[:2], glimmers_per_step=(3, 5))],
    )
    for _ in range(60):
        sim.step()
    puffs = sim.smoke_frame()
    assert len(puffs.masses) > 20
    box = np.diag([0.8, 0.8, 1.5, 1.0])  # room for all of the smoke: at the box's sides each cuts it differently
    box[2, 3] = 1.2
    for resolution in (48, 64):
        grid = smoke_grid(GridSpec.oriented(box, resolution), sim.settings.smoke)
        baked = voxelize_smoke(puffs, grid, sim.settings.smoke).to_dense()
        preview = preview_smoke(puffs, grid, sim.settings.smoke)
        assert preview.shape == baked.shape == grid.shape
        assert preview.sum() == pytest.approx(baked.sum(), rel=0.06)
        assert np.abs(preview - baked).mean() < 0.15 * baked.mean()
        assert np.all((preview == 0) | (preview >= sim.settings.smoke.cutoff))
