"""A frame's memory estimate in its two phases (issue 29, core.memory.frame_bytes): voxelizing a smoking fire's
smoke, then the fire's grids beside the smoke's. The smoke's bytes per voxel are pinned against the measured
peak of voxelizing smoke that fills the domain with puffs of every size (every level of ``voxelize_smoke``)."""

import tracemalloc

import numpy as np

from blender_fire_addon.core import memory
from blender_fire_addon.core.grid import TILE_VOXELS, GridSpec
from blender_fire_addon.core.smoke import SmokeFrame, SmokeSettings, puff_sigma, smoke_grid, voxelize_smoke


def _domain_filling_smoke(grid, settings, count=4000):
    """Puffs of every age (so of every σ, hence every level) spread over the whole domain."""
    rng = np.random.default_rng(3)
    positions = rng.uniform(grid.domain_min, grid.domain_max, (count, 3))
    return SmokeFrame(positions, puff_sigma(rng.uniform(0, 1, count), settings), np.ones(count))


def test_the_smoke_phase_covers_voxelizing_smoke_that_fills_the_domain_without_doubling_it():
    grid = GridSpec.from_resolution((-1, -1, -1), (1, 1, 2), 384)
    settings = SmokeSettings()
    frame = _domain_filling_smoke(grid, settings)
    tracemalloc.start()
    try:
        volume = voxelize_smoke(frame, smoke_grid(grid, settings), settings)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert volume.tile_count > 0.8 * np.prod([-(-n // 8) for n in smoke_grid(grid, settings).shape])  # it fills
    # The smoke phase alone (one tile of fire: the fire phase is nothing beside it).
    estimate = memory.frame_bytes(grid, 1, ("flame",), settings.resolution_divisor) - memory.FIXED_BYTES
    estimate -= memory.kernel_bytes()
    assert peak <= estimate <= 2 * peak


def test_a_frame_needs_the_larger_of_its_smoke_and_its_fire():
    grid = GridSpec.from_resolution((-1, -1, -1), (1, 1, 2), 384)
    smoke_voxels = int(np.prod(grid.inside_shape)) // 2**3
    small_fire = memory.frame_bytes(grid, 10, ("flame",), 2)
    held = memory.FIXED_BYTES + memory.kernel_bytes()
    assert small_fire == held + smoke_voxels * memory.SMOKE_VOXELIZE_BYTES + memory.SMOKE_READ_BYTES
    tiles = 400_000
    big_fire = memory.frame_bytes(grid, tiles, ("flame",), 2)
    without_smoke = memory.frame_bytes(grid, tiles, ("flame",))
    assert big_fire - without_smoke == smoke_voxels * 6  # the fire's phase, beside the smoke's kept grid
    assert big_fire > small_fire and without_smoke - held > tiles * TILE_VOXELS * 6
