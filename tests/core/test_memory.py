"""A frame's memory estimate (core.memory): the tiles the fire can touch, bounded by the domain, the fire's
box and the glimmer cap — and never below what a real frame touches inside that box; an obstacle's, never
below what building its distance field takes."""

import tracemalloc

import numpy as np
import pytest

from blender_fire_addon.core import (
    FireSettings,
    Obstacle,
    ObstacleSettings,
    Simulation,
    SurfaceSource,
    density_compiled,
    memory,
    shapes,
)
from blender_fire_addon.core.density import DensitySettings, voxelize
from blender_fire_addon.core.grid import TILE, TILE_VOXELS, GridSpec
from blender_fire_addon.core.lights import light_bounds


def test_touched_tiles_are_bounded_by_the_domain_the_fire_box_and_the_glimmer_cap():
    grid = GridSpec.from_resolution((-1, -1, -1), (1, 1, 3), 256)
    domain_tiles = int(np.prod([-(-n // TILE) for n in grid.inside_shape]))
    assert memory.touched_tiles(grid) == domain_tiles
    box = (np.array([-0.25, -0.25, -1.0]), np.array([0.25, 0.25, 0.0]))  # 32 × 32 × 64 voxels
    assert memory.touched_tiles(grid, box) == pytest.approx(5 * 5 * 9, abs=0)  # whole tiles, edges included
    capped = memory.touched_tiles(grid, None, max_glimmers=10, density=DensitySettings(), chain_length=0.3)
    assert 0 < capped < domain_tiles
    assert memory.touched_tiles(grid, None, 10_000_000, DensitySettings(), 0.3) == domain_tiles


def test_frame_bytes_follow_the_tiles_with_a_bounded_slab():
    grid = GridSpec.from_resolution((-1, -1, -1), (1, 1, 3), 1024)
    small = memory.frame_bytes(grid, 1_000)
    assert small < memory.FIXED_BYTES + memory.kernel_bytes() + 1_000 * TILE_VOXELS * 200
    big, bigger = memory.frame_bytes(grid, 100_000), memory.frame_bytes(grid, 200_000)
    assert bigger - big == 100_000 * TILE_VOXELS * memory.VDB_BYTES_PER_VOXEL  # past one slab: the grids alone


def test_the_estimate_covers_a_real_frame_whose_fire_stays_in_its_box():
    vertices, triangles, _ = shapes.sphere(0.3)
    fire = FireSettings(seed=2)
    sim = Simulation(fire, [SurfaceSource(vertices, triangles, glimmers_per_step=(10, 14))])
    for _ in range(40):
        sim.step()
    grid = GridSpec.from_resolution((-1.5, -1.5, -1.5), (1.5, 1.5, 3.5), 96)
    density = DensitySettings()
    box = light_bounds(sim.sources[0].world_vertices(), fire, density, grid)
    volume = voxelize(sim.frame(), grid, density)
    estimate = memory.touched_tiles(grid, box, fire.max_glimmers, density, memory.chain_length(fire))
    inside = np.all(
        (volume.tile_coords * TILE * grid.voxel_size + np.asarray(grid.domain_min) >= box[0] - 0.2)
        & (volume.tile_coords * TILE * grid.voxel_size + np.asarray(grid.domain_min) <= box[1]),
        axis=1,
    )
    assert volume.tile_count > 20 and inside.sum() <= estimate < 0.5 * memory.touched_tiles(grid)


def test_a_frame_needs_memory_for_the_grids_it_holds():
    """Float grids take 4 bytes a voxel in memory, the velocity 12, and the trees' nodes 2: a frame of the default
    cache (flame and temperature) needs 10 of the 26 bytes a voxel of a frame with every grid; a smoking fire's
    coarser smoke grid adds 6 bytes for each of its voxels over the whole domain."""
    grid = GridSpec.from_resolution((-1, -1, -1), (1, 1, 3), 1024)
    assert memory.vdb_bytes_per_voxel(("flame", "temperature")) == 10
    assert memory.vdb_bytes_per_voxel(None) == memory.VDB_BYTES_PER_VOXEL == 26
    tiles = 200_000
    default = memory.frame_bytes(grid, tiles, ("flame", "temperature"))
    every = memory.frame_bytes(grid, tiles)
    assert every - default == tiles * TILE_VOXELS * 16
    assert memory.frame_bytes(grid, tiles, ("flame", "temperature", "velocity")) - default == tiles * TILE_VOXELS * 12
    smoky = memory.frame_bytes(grid, tiles, ("flame", "temperature"), smoke_divisor=2)
    assert smoky - default == int(np.prod(grid.inside_shape)) // 8 * 6


def _sheet(quads):
    """A bumpy open sheet 2 m across of quads × quads squares (2·quads² triangles)."""
    x, y = np.meshgrid(np.linspace(-1, 1, quads + 1), np.linspace(-1, 1, quads + 1), indexing="ij")
    vertices = np.stack([x.ravel(), y.ravel(), (0.05 * np.sin(7 * x) * np.cos(5 * y)).ravel()], axis=1)
    corner = (np.arange(quads)[:, None] * (quads + 1) + np.arange(quads)[None, :]).ravel()
    triangles = np.concatenate(
        [
            np.stack([corner, corner + quads + 1, corner + 1], 1),
            np.stack([corner + 1, corner + quads + 1, corner + quads + 2], 1),
        ]
    )
    return vertices, triangles


@pytest.mark.parametrize(
    "mesh, settings",
    [
        (_sheet(100), ObstacleSettings(band=0.1, shadow=0.3)),  # many small triangles
        (shapes.sphere(1.0, 64, 32)[:2], ObstacleSettings(band=0.1, shadow=0.3, resolution=80)),  # closed
        (shapes.box((1.0, 1.0, 1.0))[:2], ObstacleSettings(band=0.1, shadow=0.3, resolution=60)),  # nodes, few faces
    ],
)
def test_an_obstacles_estimate_covers_its_builds_peak_without_doubling_it(mesh, settings):
    vertices, triangles = mesh
    estimate = memory.obstacle_bytes(vertices, triangles, settings=settings)
    tracemalloc.start()
    try:
        Obstacle(vertices, triangles, settings=settings)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak <= estimate <= 2.5 * peak


def test_the_compiled_kernel_s_runtime_is_counted_where_it_runs(monkeypatch):
    """A worker that voxelizes with the compiled kernel holds numba's runtime and the kernels' code beside
    the frame (about 0.1 GB); one forced to numpy does not."""
    grid = GridSpec.from_resolution((-1, -1, -1), (1, 1, 3), 256)
    monkeypatch.setenv(density_compiled.KERNEL_VARIABLE, "numpy")
    assert memory.kernel_bytes() == 0
    numpy_box, numpy_frame = memory.frame_bytes(grid, 1_000), memory.content_bytes(grid, 1_000, 100)
    monkeypatch.setenv(density_compiled.KERNEL_VARIABLE, "compiled")
    if density_compiled.expected_kernel() != "compiled":
        pytest.skip("numba is not installed here")
    assert memory.kernel_bytes() == memory.COMPILED_KERNEL_BYTES > 0
    assert memory.frame_bytes(grid, 1_000) - numpy_box == memory.COMPILED_KERNEL_BYTES
    assert memory.content_bytes(grid, 1_000, 100) - numpy_frame == memory.COMPILED_KERNEL_BYTES  # no pairs given
