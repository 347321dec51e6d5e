"""The smoke is read back only on the tiles its puffs reach (``core.smoke._summed_tiles``): the same volume, bit for
bit, as reading every level back on its whole box and summing on a dense grid (the reference below, the sum
``voxelize_smoke`` made before)."""

import numpy as np
import pytest

from blender_fire_addon.core import GridSpec, SmokeSettings, smoke_grid, voxelize_smoke
from blender_fire_addon.core import smoke as smoke_module
from blender_fire_addon.core.grid import TILE
from blender_fire_addon.core.smoke import SmokeFrame, smoke_extent
from tests.support.frames import turned_domain_matrix


def _dense_reference(frame, grid, settings):
    """Every level read back on its whole box (``_read_on_lattice``) and summed on a dense float32 box."""
    live = np.flatnonzero((frame.masses > 0) & np.all(np.isfinite(frame.positions), axis=1))
    positions, masses, parts = smoke_module._level_parts(frame, grid, live)
    h, dmin = grid.voxel_size, np.asarray(grid.domain_min)
    tile_lo = np.min([p[4] for p in parts], axis=0) // TILE
    tile_hi = -(-np.max([p[5] for p in parts], axis=0) // TILE)
    counts = tuple(int(v) for v in tile_hi - tile_lo)
    dense = np.zeros(tuple(c * TILE for c in counts), np.float32)
    start = tile_lo * TILE
    for rows, cell, origin, shape, a, b in parts:
        coarse = smoke_module._deposit(positions[rows], masses[rows], origin, cell, shape) / cell**3
        for axis in range(3):
            coarse = smoke_module._blur(coarse, axis)
        coarse = np.pad(coarse, 2)
        axes = [dmin[k] + (np.arange(a[k], b[k]) + 0.5) * h for k in range(3)]
        values = smoke_module._read_on_lattice(coarse, origin - 2 * cell, cell, axes)
        dense[tuple(slice(a[k] - start[k], b[k] - start[k]) for k in range(3))] += values
    blocks = dense.reshape(counts[0], TILE, counts[1], TILE, counts[2], TILE).transpose(0, 2, 4, 1, 3, 5)
    blocks = blocks.reshape(*counts, TILE, TILE, TILE)
    keep = blocks.max(axis=(3, 4, 5)) >= settings.cutoff
    tiles = blocks[keep]
    tiles[tiles < settings.cutoff] = 0.0
    return np.argwhere(keep) + tile_lo, tiles


def _turned_grid(resolution):
    box_to_world = turned_domain_matrix()
    return GridSpec.oriented(box_to_world, resolution)


@pytest.mark.parametrize("case", ["plume", "edges", "turned", "wide"])
def test_reading_back_only_the_reached_tiles_gives_the_dense_sum_bit_for_bit(case):
    rng = np.random.default_rng({"plume": 1, "edges": 2, "turned": 3, "wide": 4}[case])
    settings = SmokeSettings(resolution_divisor=1 if case == "wide" else 2)
    count = 300
    if case == "turned":
        fire_grid = _turned_grid(96)
        positions = np.array([0.3, -0.2, 1.5]) + rng.normal(0, 0.3, (count, 3))
    else:
        fire_grid = GridSpec.from_resolution((-1, -1, 0), (1, 1, 2), 160)
        spread = {"plume": 0.2, "edges": 0.8, "wide": 0.5}[case]
        positions = np.array([0.0, 0.0, 1.0]) + rng.normal(0, spread, (count, 3))  # "edges": many past the box
    sigmas = rng.uniform(0.01, 0.5, count)  # every level, from below a voxel to a third of the domain
    masses = rng.uniform(0.0, 1.0, count)
    masses[::17] = 0.0  # some puffs have faded
    frame = SmokeFrame(positions, sigmas, masses)
    grid = smoke_grid(fire_grid, settings)
    volume = voxelize_smoke(frame, grid, settings)
    coords, tiles = _dense_reference(frame, grid, settings)
    assert volume.tile_count > 0
    np.testing.assert_array_equal(volume.tile_coords, coords)
    assert volume.density.dtype == np.float32
    assert np.array_equal(volume.density, tiles)  # bit for bit, not within a tolerance
    summed, bound = smoke_extent(frame, grid)
    assert volume.tile_count <= bound and summed == bound * TILE**3
