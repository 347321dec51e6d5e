"""A frame's memory from what it really holds (issue 29, ``core.memory.frame_content``): the tiles its glimmers
reach (the tile stage of the density's pairs), not the box the fire can reach. Pinned against tracemalloc's peak
of voxelizing a frame whose fire fills a small part of its box, and its bounds checked against what the frame
really fills (the clip's tiles, the smoke's tiles)."""

import tracemalloc

import numpy as np
from support.frames import make_frame

from blender_fire_addon.core import DensitySettings, density_compiled, memory, voxelize, voxelize_slabs
from blender_fire_addon.core.density import reach_on, reached_tiles
from blender_fire_addon.core.grid import TILE_VOXELS, GridSpec
from blender_fire_addon.core.smoke import (
    SmokeFrame,
    SmokeSettings,
    puff_sigma,
    smoke_extent,
    smoke_grid,
    voxelize_smoke,
)


def _diagonal_fire(count=80, particles=6):
    """Short chains along the diagonal of the unit box, about 20 to a tile: the fire reaches a thin tube of
    the box that holds it."""
    rng = np.random.default_rng(1)
    chains = []
    for t in np.linspace(0.05, 0.9, count):
        base = np.array([t, t, 0.1 + 0.8 * t]) + rng.normal(0, 0.01, 3)
        chains.append(base + np.linspace(0, 0.08, particles)[:, None] * np.array([0.3, 0.3, 1.0]))
    return make_frame(chains)


def _voxelizing_peak(frame, grid, settings):
    """tracemalloc's peak of voxelizing the frame slab by slab while its flame values are kept (what the file's
    flame grid holds), and the tiles filled."""
    density_compiled.slab_kernel()  # the compiled kernel's loading (once per process) is not the frame's memory
    tracemalloc.start()
    try:
        kept = []
        for piece in voxelize_slabs(frame, grid, settings):
            kept.append(piece.flame.copy())
            del piece
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return peak, sum(k.shape[0] for k in kept)


def test_the_frame_estimate_follows_the_tiles_the_fire_fills_not_its_box():
    grid = GridSpec(1.0 / 192, (0, 0, 0), (1, 1, 1))
    settings = DensitySettings()
    frame = _diagonal_fire()
    content = memory.frame_content(frame, grid, settings)
    peak, filled = _voxelizing_peak(frame, grid, settings)
    assert filled <= content["tiles"] <= 1.3 * filled  # the tiles the glimmers reach, about those filled
    # The part of the estimate numpy allocates: the flame grid's values and the slab's voxelizing.
    voxelizing = (
        content["tiles"] * TILE_VOXELS * memory.GRID_VALUE_BYTES["flame"]
        + content["slab_tiles"] * TILE_VOXELS * memory.SLAB_VOXEL_BYTES
        + content["slab_pairs"] * memory.slab_pair_bytes()
    )
    assert peak <= voxelizing <= 1.5 * peak
    # The whole frame: the process, and OpenVDB's share on top (not seen by tracemalloc).
    estimate = memory.frame_estimate(frame, grid, settings, ("flame",))
    assert estimate == memory.content_bytes(grid, grids=("flame",), **content)
    assert estimate - memory.PROCESS_BYTES >= voxelizing
    # The box the fire can reach (its chains grown by a glimmer's reach) holds about 3 times the tiles: the bake's
    # up-front estimate, from that box, is far more than the frame needs.
    lo, hi = frame.bounds()
    reach = reach_on(settings, grid.voxel_size)
    box_tiles = memory.touched_tiles(grid, (np.asarray(lo) - reach, np.asarray(hi) + reach))
    assert box_tiles > 2.5 * filled
    assert memory.frame_bytes(grid, box_tiles, ("flame",)) - memory.FIXED_BYTES > 2 * voxelizing > 2 * peak


def test_overlapping_glimmers_are_counted_by_their_pairs():
    """Many glimmers on the same tiles: the slab's pairs, not its tiles, make the peak (the pairs' term)."""
    grid = GridSpec(1.0 / 192, (0, 0, 0), (1, 1, 1))
    settings = DensitySettings()
    rng = np.random.default_rng(2)
    chains = [
        rng.uniform(0.3, 0.6, 3) + np.linspace(0, 0.15, 6)[:, None] * np.array([0.2, 0.1, 1.0]) for _ in range(320)
    ]
    frame = make_frame(chains)
    content = memory.frame_content(frame, grid, settings)
    peak, _ = _voxelizing_peak(frame, grid, settings)
    voxelizing = (
        content["tiles"] * TILE_VOXELS * memory.GRID_VALUE_BYTES["flame"]
        + content["slab_tiles"] * TILE_VOXELS * memory.SLAB_VOXEL_BYTES
        + content["slab_pairs"] * memory.slab_pair_bytes()
    )
    assert content["slab_pairs"] > 50 * content["slab_tiles"]  # crowded tiles
    assert peak <= voxelizing <= 1.5 * peak
    tiles_alone = content["slab_tiles"] * TILE_VOXELS * memory.SLAB_VOXEL_BYTES
    if density_compiled.expected_kernel() == "numpy":
        assert tiles_alone < 0.5 * peak  # tiles alone: far under
    else:  # the compiled kernel's pairs take a third of numpy's (memory.SLAB_PAIR_BYTES_COMPILED): still short
        assert tiles_alone < 0.6 * peak


def test_the_clipped_tiles_bound_the_tiles_a_file_keeps():
    """With a clip, only the tiles whose density can reach it are written: the bound (the sum of each glimmer's
    Gaussian at its nearest distance) is never below the tiles the density really keeps."""
    grid = GridSpec(1.0 / 128, (0, 0, 0), (1, 1, 1))
    for settings in (DensitySettings(), DensitySettings(detail=0.0)):
        frame = _diagonal_fire(count=120)
        counts = reached_tiles(frame, grid, settings, clip=0.02)
        volume = voxelize(frame, grid, settings)
        kept = int(np.count_nonzero(volume.density.reshape(volume.tile_count, -1).max(axis=1) >= 0.02))
        assert kept <= counts[:, 2].sum() <= counts[:, 0].sum()
        assert counts[:, 2].sum() < 0.95 * counts[:, 0].sum()  # the clip's bound keeps fewer than reached
        assert volume.tile_count <= counts[:, 0].sum()


def test_the_smoke_extent_bounds_what_voxelizing_the_smoke_holds():
    grid = GridSpec.from_resolution((-2, -2, -1), (2, 2, 3), 512)
    settings = SmokeSettings()
    rng = np.random.default_rng(4)
    count = 300
    positions = rng.normal((0, 0, 1), 0.15, (count, 3))  # a plume in the middle: a small part of the domain
    frame = SmokeFrame(positions, puff_sigma(rng.uniform(0, 0.5, count), settings), np.ones(count))
    coarse = smoke_grid(grid, settings)
    dense, tiles = smoke_extent(frame, coarse)
    volume = voxelize_smoke(frame, coarse, settings)
    all_tiles = int(np.prod([-(-n // 8) for n in coarse.shape]))
    assert volume.tile_count <= tiles < 0.5 * all_tiles
    assert dense <= all_tiles * TILE_VOXELS
    tracemalloc.start()
    try:
        voxelize_smoke(frame, coarse, settings)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    estimate = dense * memory.SMOKE_DENSE_BYTES + tiles * TILE_VOXELS * memory.SMOKE_KEPT_BYTES
    # The read-back's temporaries are counted at their most (SMOKE_READ_BYTES: whole x-planes of a big box).
    assert peak <= estimate + memory.SMOKE_READ_BYTES <= 2 * peak
