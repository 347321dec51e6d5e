"""How much memory one frame of a bake needs, estimated before the bake starts and again from each frame (no bpy).

A frame is made in two phases, one after the other, in one process (a worker of ``bake/pipeline.py``):

* a smoking fire's smoke first (``smoke.voxelize_smoke``): its puffs are deposited and blurred on coarse grids,
  a level of puff sizes at a time, read back a few tiles at a time and summed in float32 on the tiles the puffs
  reach, on the smoke's coarser grid; only the tiles that hold smoke are kept. Smoke spreads past the flames, so
  those tiles are counted as the whole domain (``SMOKE_VOXELIZE_BYTES`` per voxel of the smoke's
  grid, and ``SMOKE_READ_BYTES``);
* then the fire, slab by slab (``density.voxelize_slabs``), each slab going straight into the frame's OpenVDB
  grids, so its memory is those grids — 4 bytes per voxel of every 8³ tile the fire touches for each float
  grid the cache writes, 12 for the velocity vector, and the trees' nodes (float32 in memory, whatever the
  files' precision) — plus one slab's working arrays, which are bounded whatever the grid, plus the smoke's
  kept tiles.

The frame's peak is the larger of the two phases, over what the worker holds before it starts (``FIXED_BYTES``).
Measured with ``bench/bench_memory.py`` (the README's memory table): at resolution 1024 the Tempest's smoke
phase was 3.4 GB when every level of puff sizes was read back whole and held until the sum, and is 0.95 GB now,
against 0.74 GB for its fire phase.

What the fire touches is estimated, not the dense box: at most the tiles of the box the fire can reach from its
emitters (``lights.light_bounds``: the emitters grown by a glimmer's reach and the tallest chain the mean field
straightens), and at most the tiles the capped number of glimmers can cover; both inside the domain.
Turbulence, vortices and flares carry some fire past that box, so the estimate is generous on the rest: every
tile is counted whole, with its OpenVDB node overhead. A fire fills only part of that box (the Tempest and the
Quick Fire sphere 27–34 % of its tiles at 256 to 1024), so the fire phase is over-estimated by about that much
(3–5 times the measured peak): what a frame really fills is known only once its glimmers are there. That
estimate (``frame_bytes``) refuses a bake before it starts. Once a frame's glimmers exist, ``frame_estimate``
counts what it really holds — the tiles its glimmers reach (the tile stage of the density's pairs), at most those
the files' clip keeps, its largest slab's tiles and (glimmer, tile) pairs, the smoke's dense box and the tiles its
puffs reach, and the compiled kernel's runtime — at 1.17–1.43 times the measured peak for those fires at 256 to
1024, never below it
(``bench/bench_memory.py``); the bake's pipeline counts its workers by it.

Beside the frames, a bake holds its obstacles' distance fields (``obstacle_bytes``: a build's peak follows
the mesh's triangles, the field's nodes and the (node, triangle) pairs it measures first) and, in Blender,
its keyframed lights (``light_bytes``).
"""

from __future__ import annotations

import math

import numpy as np

from . import density_compiled
from .density import SLAB_TILES, DensitySettings, reach_on, reached_tiles
from .grid import TILE, TILE_VOXELS, GridSpec
from .mesh_distance import grid_box, seed_pair_count
from .obstacles import ObstacleSettings, field_spacing
from .smoke import smoke_extent, smoke_grid

GRID_VALUE_BYTES = {"density": 4, "flame": 4, "temperature": 4, "velocity": 12}
"""Bytes per voxel of each grid of a frame (``grid.GRID_NAMES``) in memory."""
VDB_NODE_BYTES_PER_VOXEL = 2
"""Leaf masks and tree nodes of a frame's grids, per voxel of a touched tile (measured: 25.2 B per voxel of a
512³ Tempest frame with all four grids, 24 B of them values)."""
VDB_BYTES_PER_VOXEL = sum(GRID_VALUE_BYTES.values()) + VDB_NODE_BYTES_PER_VOXEL
"""Bytes per voxel of a touched tile when every grid is written."""
SLAB_BYTES_PER_VOXEL = 112
"""Bytes per voxel of one slab while it is made: six float32 sums (24 B), the finished tiles (24 B), the
(glimmer, brick) pairs, and copies on the way into OpenVDB. Measured with ``bench/bench_memory.py`` (the fire
phase's peak less what the process held before, the smoke's kept tiles and the flame grid, over the largest
slab's filled tiles): 85 and 111 bytes per voxel for the Tempest at 256 and 512 (it was 80)."""
FIXED_BYTES = 128 * 2**20
"""What a frame's process holds before the frame's work: Python, numpy, OpenVDB and this package, and the frame's
glimmers, state and light table (measured: 66–71 MB resident in a worker-like process holding a Tempest
frame's task, ``bench/bench_memory.py``; the rest is room for bigger fires' glimmers)."""
COMPILED_KERNEL_BYTES = 112 * 2**20
"""What a process holds beside those once the compiled density kernel is loaded (core/density_compiled.py:
numba, llvmlite and the kernels' machine code; a bake's worker loads it as it starts). Measured: 106 MB resident
over a process holding numpy and the core, loading the kernel from numba's cache."""


def kernel_bytes() -> int:
    """``COMPILED_KERNEL_BYTES`` where the compiled density kernel runs, else 0 (``density_compiled.
    expected_kernel``: known without importing numba)."""
    return COMPILED_KERNEL_BYTES if density_compiled.expected_kernel() == "compiled" else 0


SMOKE_VOXELIZE_BYTES = 9
"""Peak bytes of voxelizing a frame's smoke per voxel of the smoke's grid over the whole domain: the sum over
the tiles the puffs reach (4), the kept tiles (at most 4) and their mask (1). ``voxelize_smoke`` no longer sums
into a dense box over the levels' boxes (that and its copy in tile order were 14 bytes a voxel, measured at 9 by
``bench/bench_memory.py`` at resolution 1024); ``tests/core/test_frame_memory_phases.py`` checks these with
tracemalloc on smoke that fills the domain with puffs of every size."""
SMOKE_READ_BYTES = 8 * 2**20
"""Beside those, the smoke's read-back a box of tiles at a time (``smoke.READ_VOXELS`` voxels of float64
temporaries, at most about 56 bytes each: 7 MB) and its levels' coarse grids (a few MB: their cells are at least a
puff's σ)."""


def touched_tiles(
    grid: GridSpec,
    fire_box=None,
    max_glimmers: int | None = None,
    density: DensitySettings | None = None,
    chain_length: float | None = None,
) -> int:
    """Tiles of 8³ voxels the fire can touch: those of the domain, at most those of ``fire_box`` ((min, max)
    in the grid's space), at most ``max_glimmers`` times the tiles one glimmer can cover (a capsule of its
    reach around a chain ``chain_length`` metres long)."""
    inside = np.asarray(grid.inside_shape, np.int64)
    tiles = int(np.prod(-(-inside // TILE)))
    if fire_box is not None:
        lo = np.asarray(fire_box[0], np.float64) - np.asarray(grid.domain_min)
        hi = np.asarray(fire_box[1], np.float64) - np.asarray(grid.domain_min)
        first = np.clip(np.floor(lo / grid.voxel_size) // TILE, 0, None)
        last = np.minimum(np.ceil(hi / grid.voxel_size) // TILE, -(-inside // TILE) - 1)
        tiles = min(tiles, int(np.prod(np.maximum(last - first + 1, 0))))
    if max_glimmers is not None and density is not None and chain_length is not None:
        tile_m = TILE * grid.voxel_size
        radius = reach_on(density, grid.voxel_size) + tile_m * math.sqrt(3.0)  # whole tiles around the capsule
        capsule = math.pi * radius**2 * chain_length + 4.0 / 3.0 * math.pi * radius**3
        tiles = min(tiles, int(max_glimmers * math.ceil(capsule / tile_m**3)))
    return tiles


OBSTACLE_TRIANGLE_BYTES = 1200
"""Peak bytes of a distance field's build per triangle of its mesh (its per-triangle constants, the test for
a closed mesh)."""
OBSTACLE_NODE_BYTES = 40
"""Peak bytes of a build per node of the field (distances, closest triangles, the inside test's counts)."""
OBSTACLE_PAIR_BYTES = 200
"""Peak bytes of a build per (node, triangle) pair it measures first (their indices, points, distances).
The three measured with tracemalloc on sheets, spheres and boxes of 12 to 10⁶ triangles and up to 1.8·10⁷
nodes: the estimate is 1.0 to 2.0 times the peak (a 10⁶-triangle sheet: 3.2 GB estimated, 2.2 GB measured
by the process's peak)."""


def obstacle_bytes(vertices, triangles, transform=None, settings: ObstacleSettings | None = None, deforming=False):
    """Peak bytes of building the distance field of an obstacle (``core.obstacles.Obstacle``'s arguments:
    local ``vertices`` (V, 3), ``triangles`` (T, 3), a 4×4 ``transform``); a deforming one is rebuilt every
    step, and its density shadow reaches farther: that longer field is counted."""
    settings = settings or ObstacleSettings()
    v = np.asarray(vertices, np.float64)
    t = np.asarray(triangles, np.int64)
    if transform is not None:
        m = np.asarray(transform, np.float64)
        v = v @ m[:3, :3].T + m[:3, 3]
    spacing = field_spacing(settings, v, deforming)
    origin, shape = grid_box(v, spacing, settings.reach, 2 * spacing if deforming else 0.0)
    nodes = math.prod(shape)
    pairs = seed_pair_count(v, t, origin, shape, spacing)
    return int(len(t) * OBSTACLE_TRIANGLE_BYTES + nodes * OBSTACLE_NODE_BYTES + pairs * OBSTACLE_PAIR_BYTES)


LIGHT_BYTES = 22_000
"""Memory of one keyframed light in Blender (object, light data, two actions, seven F-curves), measured."""
LIGHT_FRAME_BYTES = 500
"""Memory of one light's seven keyframes at one frame in Blender, measured."""


def light_bytes(light_count: int, frames: int) -> int:
    """Estimated memory of ``light_count`` lights keyframed over ``frames`` frames."""
    return int(light_count) * (LIGHT_BYTES + int(frames) * LIGHT_FRAME_BYTES)


def vdb_bytes_per_voxel(grids=None) -> int:
    """Bytes per voxel of a touched tile for a frame that writes ``grids`` (names of ``GRID_VALUE_BYTES``;
    None: every grid)."""
    names = GRID_VALUE_BYTES if grids is None else set(grids)
    return sum(GRID_VALUE_BYTES[name] for name in names) + VDB_NODE_BYTES_PER_VOXEL


def frame_bytes(grid: GridSpec, tiles: int, grids=None, smoke_divisor: int | None = None) -> int:
    """Peak bytes of one frame's work when the fire touches ``tiles`` tiles of ``grid`` and its files hold
    ``grids`` (None: every grid); a smoking fire's smoke grid (voxels ``smoke_divisor`` times the fire's) is
    counted over the whole domain, as smoke spreads past the flames' tiles: the larger of voxelizing the smoke
    and of making the fire's grids beside the smoke's (module docstring), with what the process holds first."""
    inside = np.asarray(grid.inside_shape, np.int64)
    cross_section = int(-(-inside[1] // TILE) * -(-inside[2] // TILE))
    slab_tiles = min(tiles, max(1, SLAB_TILES // cross_section) * cross_section)
    smoke_voxels = 0 if smoke_divisor is None else int(np.prod(inside)) // smoke_divisor**3
    smoke_phase = 0 if smoke_divisor is None else smoke_voxels * SMOKE_VOXELIZE_BYTES + SMOKE_READ_BYTES
    fire_phase = (
        tiles * TILE_VOXELS * vdb_bytes_per_voxel(grids)
        + slab_tiles * TILE_VOXELS * SLAB_BYTES_PER_VOXEL
        + smoke_voxels * (GRID_VALUE_BYTES["density"] + VDB_NODE_BYTES_PER_VOXEL)
    )
    return int(max(smoke_phase, fire_phase) + FIXED_BYTES + kernel_bytes())


PROCESS_BYTES = 80 * 2**20
"""What a worker process holds before a frame, the frame's task aside: Python, numpy, OpenVDB and this package
(measured: 66–87 MB resident with a Tempest frame's task of 0.6 MB, ``bench/bench_memory.py``)."""
GRID_NODE_BYTES = 1
"""Per voxel of a written tile and per grid, an OpenVDB leaf's mask and its share of the tree's nodes (measured:
a float grid of 60,000 leaves scattered over a 1024³ box takes 4.81 bytes a voxel, 4 of them values)."""
SLAB_VOXEL_BYTES = 48
"""Bytes per voxel of the tiles a slab's glimmers reach, while the slab is voxelized (numpy: the six float32
sums, the finished grids, the evaluation's chunks) and, with ``SLAB_PAIR_BYTES``, the pairs. Measured with
tracemalloc (``tests/core/test_frame_content_memory.py``): 56–62 bytes a voxel in all at 7–21 glimmers a
tile, where the pairs' share is small."""
SLAB_PAIR_BYTES = 960
"""Bytes per (glimmer, tile) pair of a slab's tile stage (``density.reached_tiles``): the tile's bricks' pairs
(up to 8, each with its run of segments, sorted and gathered) and the evaluation's share. Measured with
tracemalloc: 1,000 bytes a pair where 286 glimmers share a tile and every brick is kept."""
SLAB_PAIR_BYTES_COMPILED = 450
"""``SLAB_PAIR_BYTES`` where the compiled density kernel runs (core/density_compiled.py): its planner makes each
brick's pair in place, with none of numpy's broadcast temporaries. Measured with tracemalloc (tests/core/
test_frame_content_memory.py): 207 bytes a pair over the tiles' term where 286 glimmers share a tile (numpy:
700), 420 on the diagonal fire, where this term also carries what the tiles' term leaves out (numpy the same)."""


def slab_pair_bytes() -> int:
    """Bytes per (glimmer, tile) pair for the density kernel this environment voxelizes with
    (``density_compiled.expected_kernel``: known without importing numba)."""
    return SLAB_PAIR_BYTES_COMPILED if density_compiled.expected_kernel() == "compiled" else SLAB_PAIR_BYTES


SLAB_WRITE_BYTES = 28
"""Bytes per voxel of a slab's reached tiles while its grids go into OpenVDB (the clipped copies of the kept
tiles, the flame's rounding, the arrays handed to OpenVDB): the rest of a worker's peak over what tracemalloc
sees, from ``bench/bench_memory.py`` (the Tempest and the Quick Fire sphere at 256 to 1024)."""
SMOKE_DENSE_BYTES = 4
"""Bytes per voxel of the sum ``smoke.voxelize_smoke`` allocates over the tiles its puffs reach
(``smoke.smoke_extent``'s first figure): float32. Its tiles' maxima (0.5 bytes a voxel) are less than the
kept tiles' margin (``SMOKE_KEPT_BYTES``)."""
SMOKE_KEPT_BYTES = 5
"""Bytes per voxel of the smoke's kept tiles while they are cut from the sum: the float32 tiles (4) and the
mask that zeroes what is below the cutoff (1)."""


def content_bytes(
    grid: GridSpec,
    tiles: int,
    slab_tiles: int,
    slab_pairs: int = 0,
    grids=None,
    smoke_dense: int = 0,
    smoke_tiles: int = 0,
    task_bytes: int = 0,
    smoking: bool = False,
) -> int:
    """Peak bytes of one frame whose content is known: its files' grids hold at most ``tiles`` tiles of ``grid``
    (``grids``: their names, None: every grid); its largest slab's glimmers reach ``slab_tiles`` tiles in
    ``slab_pairs`` (glimmer, tile) pairs; a smoking fire's smoke sums ``smoke_dense`` voxels of the smoke's grid
    and keeps at most ``smoke_tiles`` of its tiles; its task (as a worker is sent it, pickled) is ``task_bytes``
    long. The two phases of the module docstring, each counted from what it allocates, over what the process
    holds first (the task twice: its message and its arrays)."""
    names = list(GRID_VALUE_BYTES) if grids is None else list(grids)
    per_voxel = sum(GRID_VALUE_BYTES[name] for name in names) + GRID_NODE_BYTES * len(names)
    kept = smoke_tiles * TILE_VOXELS
    smoke_phase = 0
    if smoking:
        smoke_phase = smoke_dense * SMOKE_DENSE_BYTES + kept * SMOKE_KEPT_BYTES + SMOKE_READ_BYTES
    fire_phase = (
        tiles * TILE_VOXELS * per_voxel
        + slab_tiles * TILE_VOXELS * (SLAB_VOXEL_BYTES + SLAB_WRITE_BYTES)
        + slab_pairs * slab_pair_bytes()
        + kept * (GRID_VALUE_BYTES["density"] + GRID_NODE_BYTES)
    )
    return int(max(smoke_phase, fire_phase) + PROCESS_BYTES + kernel_bytes() + 2 * task_bytes)


def frame_content(glimmers, grid: GridSpec, density=None, clip: float = 0.0, smoke=None, smoke_settings=None) -> dict:
    """What one frame will hold, from its glimmers and smoke (cheap: the tile stage of the density's pairs and
    the smoke's puff boxes, no voxel evaluated; ``density.reached_tiles``, ``smoke.smoke_extent``):
    ``content_bytes``' keyword arguments but ``grids`` and ``task_bytes``. ``clip``: the files' ``clip``
    (``CacheOptions``): the tiles it empties are not written."""
    per_slab = reached_tiles(glimmers, grid, density, clip)
    slab = per_slab[:, 0] * TILE_VOXELS * (SLAB_VOXEL_BYTES + SLAB_WRITE_BYTES) + per_slab[:, 1] * slab_pair_bytes()
    largest = int(np.argmax(slab)) if len(slab) else 0
    content = {
        "tiles": int(per_slab[:, 2].sum() if clip > 0 else per_slab[:, 0].sum()),
        "slab_tiles": int(per_slab[largest, 0]) if len(slab) else 0,
        "slab_pairs": int(per_slab[largest, 1]) if len(slab) else 0,
        "smoking": smoke is not None,
    }
    if smoke is not None:
        content["smoke_dense"], content["smoke_tiles"] = smoke_extent(smoke, smoke_grid(grid, smoke_settings))
    return content


def frame_estimate(
    glimmers,
    grid: GridSpec,
    density=None,
    grids=None,
    clip: float = 0.0,
    smoke=None,
    smoke_settings=None,
    task_bytes: int = 0,
) -> int:
    """Peak bytes of making and writing one frame, from what it really holds (``frame_content``): within 1.5
    times the measured peak for the Tempest and the Quick Fire sphere at 256 to 1024, where ``frame_bytes``
    (the box the fire can reach, for refusing a bake before it starts) is 3 to 5 times it. Known only once the
    frame's glimmers exist."""
    content = frame_content(glimmers, grid, density, clip, smoke, smoke_settings)
    return content_bytes(grid, grids=grids, task_bytes=task_bytes, **content)


def chain_length(fire) -> float:
    """Metres of the longest chain the fire's mean field can straighten (``FireSettings``): its longest
    glimmer at the fastest speed multiplier, each segment a chain step of wind and top rising speed."""
    g, f = fire.glimmers, fire.field
    speed = float(np.linalg.norm(f.wind)) + float(f.buoyancy_max_speed)
    return float(g.chain_step * g.speed_multiplier[1] * (g.max_length[1] - 1) * speed)


def available_bytes():
    """Memory the bake may still use, or None when the system does not say."""
    import os

    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None
