"""What a frame's write path leaves out to save time stays out of the result (issue 29): a volume made without
its velocity grid has the other grids bit for bit, the smoke's kept tiles, gathered from its dense sum, are the
tiles of the whole box put in tile order and then chosen, and the light table's sums, taken a whole tile at a
time where a tile lies in one cell, are those of every voxel summed into its cell."""

import numpy as np

from blender_fire_addon.core import (
    DensitySettings,
    FireSettings,
    GridSpec,
    Simulation,
    SmokeSettings,
    SurfaceSource,
    shapes,
    smoke_grid,
    voxelize,
    voxelize_slabs,
    voxelize_smoke,
)
from blender_fire_addon.core.grid import TILE, SparseVolume
from blender_fire_addon.core.lights import LightSums, LightTableSettings
from blender_fire_addon.core.smoke import SmokeFrame


def _fire_frame(steps=30):
    vertices, triangles, _ = shapes.sphere(0.3)
    sim = Simulation(FireSettings(seed=5), [SurfaceSource(vertices, triangles, glimmers_per_step=(6, 8))])
    for _ in range(steps):
        sim.step()
    return sim.frame()


def test_a_volume_without_velocity_has_the_other_grids_bit_for_bit():
    frame = _fire_frame()
    grid = GridSpec(0.03, (-0.8, -0.8, -0.3), (0.8, 0.8, 2.2))
    settings = DensitySettings()
    full = list(voxelize_slabs(frame, grid, settings))
    lean = list(voxelize_slabs(frame, grid, settings, velocity=False))
    assert len(full) == len(lean) > 0
    for a, b in zip(full, lean):
        assert b.velocity is None and a.velocity is not None
        for name in ("tile_coords", "density", "flame", "temperature"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
        assert b.nbytes == a.nbytes - a.velocity.nbytes
    joined = SparseVolume.concatenate(grid, lean)
    assert joined.velocity is None
    whole = voxelize(frame, grid, settings)
    assert np.array_equal(joined.density, whole.density) and np.array_equal(joined.flame, whole.flame)


def _smoke_tiles_of_the_whole_box(frame, grid, settings):
    """voxelize_smoke's tiles as it chose them before: every tile of the dense sum put in tile order, then the
    kept ones picked (the dense sum rebuilt from the tiles of a volume with the lowest cutoff: what it drops is below
    the real cutoff, so it would go anyway)."""
    everything = voxelize_smoke(frame, grid, SmokeSettings(amount=1.0, cutoff=1e-9))
    lo = everything.tile_coords.min(axis=0)
    counts = everything.tile_coords.max(axis=0) - lo + 1
    dense = np.zeros(tuple(int(c) * TILE for c in counts), np.float32)
    for (i, j, k), values in zip((everything.tile_coords - lo) * TILE, everything.density):
        dense[i : i + TILE, j : j + TILE, k : k + TILE] = values
    tiles = dense.reshape(counts[0], TILE, counts[1], TILE, counts[2], TILE).transpose(0, 2, 4, 1, 3, 5)
    tiles = tiles.reshape(-1, TILE, TILE, TILE)
    keep = np.flatnonzero(tiles.max(axis=(1, 2, 3)) >= settings.cutoff)
    tiles = np.ascontiguousarray(tiles[keep])
    tiles[tiles < settings.cutoff] = 0.0
    return np.stack(np.unravel_index(keep, tuple(counts)), axis=-1) + lo, tiles


def test_the_smokes_kept_tiles_are_those_of_the_whole_box_in_tile_order():
    rng = np.random.default_rng(11)
    frame = SmokeFrame(
        rng.uniform(-0.4, 0.4, (300, 3)) + (0, 0, 1.2), rng.uniform(0.03, 0.3, 300), rng.uniform(0.05, 1.0, 300)
    )
    settings = SmokeSettings(amount=1.0)
    grid = smoke_grid(GridSpec(0.04, (-1.2, -1.1, 0.0), (1.3, 1.2, 3.0)), settings)
    volume = voxelize_smoke(frame, grid, settings)
    coords, tiles = _smoke_tiles_of_the_whole_box(frame, grid, settings)
    assert 0 < volume.tile_count < np.prod(-(-np.asarray(grid.shape) // TILE))
    assert np.array_equal(volume.tile_coords, coords)
    assert np.array_equal(volume.density, tiles)
    assert volume.density.flags.c_contiguous and volume.tile_coords.dtype == np.int64


def _voxel_cells(volume, sums: LightSums):
    """(T, 512) the cell of each voxel of ``volume``'s tiles in the light table of ``sums``, from its centre."""
    grid = volume.grid
    ijk = np.stack(np.meshgrid(*[np.arange(TILE)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    voxels = volume.tile_coords[:, None, :] * TILE + ijk[None]
    centres = np.asarray(grid.domain_min) + (voxels + 0.5) * grid.voxel_size
    cell = np.clip(np.floor((centres - sums.lo) / sums.cell_size), 0, np.asarray(sums.settings.cells) - 1).astype(int)
    return np.ravel_multi_index(tuple(np.moveaxis(cell, -1, 0)), sums.settings.cells)


def _voxel_by_voxel(volume, sums: LightSums):
    """(mass, glowing, heat) of ``volume`` summed voxel by voxel into the cells of ``sums`` (the reference)."""
    index, count = _voxel_cells(volume, sums).reshape(-1), sums.settings.light_count
    d, f, t = (getattr(volume, name).reshape(-1) for name in ("density", "flame", "temperature"))
    return [np.bincount(index, w.astype(np.float64), count) * volume.grid.voxel_volume for w in (d, f, d * t)]


def test_the_light_sums_by_whole_tiles_are_those_of_every_voxel():
    frame = _fire_frame()
    grid = GridSpec(0.015, (-0.8, -0.8, -0.3), (0.8, 0.8, 2.2))
    volume = voxelize(frame, grid, DensitySettings())
    settings = LightTableSettings(cells=(3, 4, 5))  # cells of odd sizes: many tiles straddle two or more
    bounds = (np.array([-0.5, -0.45, 0.0]), np.array([0.55, 0.5, 1.9]))
    sums = LightSums(grid, settings, bounds=bounds, flame_thickness=0.05)
    for piece in voxelize_slabs(frame, grid, DensitySettings()):
        sums.add(piece)
    cells = _voxel_cells(volume, sums)
    straddle = cells.min(axis=1) != cells.max(axis=1)
    assert 0 < np.count_nonzero(straddle) < volume.tile_count  # both kinds of tile are summed
    for name, expected in zip(("mass", "glowing", "heat"), _voxel_by_voxel(volume, sums)):
        assert np.count_nonzero(expected) > settings.light_count // 2
        np.testing.assert_allclose(getattr(sums, name), expected, rtol=1e-12, atol=0, err_msg=name)
    # A piece of straddling tiles only, one of tiles in one cell only, and an empty one.
    for tiles in (straddle, ~straddle, np.zeros_like(straddle)):
        names = ("tile_coords", "density", "flame", "temperature", "velocity")
        piece = SparseVolume(grid, *(getattr(volume, name)[tiles] for name in names))
        alone = LightSums(grid, settings, bounds=bounds, flame_thickness=0.05).add(piece)
        for name, expected in zip(("mass", "glowing", "heat"), _voxel_by_voxel(piece, alone)):
            assert getattr(alone, name).dtype == np.float64
            np.testing.assert_allclose(getattr(alone, name), expected, rtol=1e-12, atol=0, err_msg=name)
