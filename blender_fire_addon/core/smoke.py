"""Smoke: puffs left by the tips of shrinking glimmers, carried by the fire's velocity field, rising less as
they cool, spreading and thinning with age (beyond the paper; model-notes' "sparse style").

A glimmer's chain shrinks from its tip; the particle it loses is where its burnt gas leaves the flame. A
share of those tips become puffs (fewer, heavier puffs carry the same smoke: the amount does not depend on
the share). A puff is a Gaussian blob of smoke mass m and radius σ:

    smoke(x) = m · exp(−|x − p|² / 2σ²) / (2π σ²)^(3/2)                    (∫ smoke dV = m)

σ grows from ``size`` to ``size · (1 + spread)`` over the puff's life. Its smoke shows gradually over the first
quarter of its life (soot is still glowing in the flame, and a fresh puff hidden in the flame would darken it)
and thins into the air over the last half, so ∫ smoke dV follows the fire's soot, not the resolution.

A puff moves with the field at its position, its buoyancy scaled by ``rise · exp(−age / cooling_time)``:
fresh smoke rises with the flames, old smoke drifts with the wind and the turbulence.

Voxelizing is a Gaussian pyramid, cheap however wide the puffs grow: puffs are binned by σ into octaves;
each octave's puffs are deposited trilinearly on a grid whose voxel is that octave's σ, blurred by one
voxel with a binomial filter, and added to the smoke grid by trilinear interpolation. The smoke grid's voxel
is ``resolution_divisor`` fire voxels: smoke is soft, so a coarse grid of its own (a grid of its own in the
VDB file, with its own transform) costs little. Cost follows puffs plus the voxels near them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .grid import TILE, GridSpec
from .particle_arrays import ParticleArrays
from .validation import check_number, check_range

_FIELDS = ("position", "age", "lifetime", "mass", "rise_time")
_BINOMIAL = np.array([1.0, 4.0, 6.0, 4.0, 1.0]) / 16.0
"""The 5-tap binomial filter: a Gaussian of variance 1 (σ = 1 voxel)."""


@dataclass(frozen=True)
class SmokeSettings:
    """How much smoke the fire leaves and how it behaves. Lengths in metres, times in seconds."""

    amount: float = 0.0
    """Smoke per unit of burnt glimmer mass (0 switches smoke off): 1 is a sooty wood fire's dark plume."""
    release_share: float = 0.05
    """Share of shrinking glimmer tips that become puffs (the amount does not depend on it; fewer puffs cost
    less and look coarser)."""
    lifetime: tuple = (2.0, 4.0)
    """Range of a puff's life."""
    rise: float = 0.8
    """Share of the fire's buoyant rise a fresh puff keeps."""
    cooling_time: float = 0.8
    """Seconds for a puff's buoyancy to fall to 1/e: smoke rises less as it cools."""
    size: float = 0.06
    """A fresh puff's radius σ."""
    spread: float = 5.0
    """σ grows to size · (1 + spread) at the end of a puff's life."""
    resolution_divisor: int = 2
    """The smoke grid's voxel, in fire voxels."""
    max_puffs: int = 50_000
    """Live puff cap; releases beyond it are skipped."""
    cutoff: float = 1e-3
    """Smoke below this (per metre of density) is not stored."""

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "amount", check_number("smoke amount", self.amount, low=0, high=1e3))
        set_(
            self, "release_share", check_number("smoke release_share", self.release_share, low=0, high=1, low_open=True)
        )
        set_(self, "lifetime", check_range("smoke lifetime", self.lifetime, low=0, high=1e3, low_open=True))
        set_(self, "rise", check_number("smoke rise", self.rise, low=0, high=10))
        set_(
            self, "cooling_time", check_number("smoke cooling_time", self.cooling_time, low=0, high=1e3, low_open=True)
        )
        set_(self, "size", check_number("smoke size", self.size, low=0, high=1e3, low_open=True))
        set_(self, "spread", check_number("smoke spread", self.spread, low=0, high=100))
        set_(
            self,
            "resolution_divisor",
            check_number("smoke resolution_divisor", self.resolution_divisor, low=1, high=16, integer=True),
        )
        set_(self, "max_puffs", check_number("smoke max_puffs", self.max_puffs, low=0, high=10_000_000, integer=True))
        set_(self, "cutoff", check_number("smoke cutoff", self.cutoff, low=1e-9, high=1.0))

    @property
    def enabled(self) -> bool:
        return self.amount > 0 and self.max_puffs > 0


def puff_sigma(age_fraction, settings: SmokeSettings):
    return settings.size * (1.0 + settings.spread * np.clip(age_fraction, 0.0, 1.0))


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def puff_mass_left(age_fraction):
    """Share of a puff's smoke that shows: growing smoothly over the first quarter of its life (cooling out of
    the flame), all of it until half its life, then fading smoothly (thinning into the air)."""
    a = np.asarray(age_fraction, float)
    return _smoothstep(a * 4.0) * (1.0 - _smoothstep((a - 0.5) * 2.0))


class SmokePuffs(ParticleArrays):
    """Live puffs as arrays: position, age, lifetime, mass (smoke mass at release, m · m³ of density) and
    rise_time (seconds the puff's gas has been rising: buoyancy's τ)."""

    FIELDS = _FIELDS
    VECTORS = ("position",)

    @property
    def age_fraction(self):
        return np.clip(self.age / np.maximum(self.lifetime, 1e-12), 0.0, 1.0)

    def release(self, rng, positions, masses, rise_times, settings: SmokeSettings):
        """Each candidate tip becomes a puff with probability ``release_share``, carrying 1/share of its mass."""
        if not settings.enabled or len(positions) == 0:
            return
        keep = np.flatnonzero(rng.random(len(positions)) < settings.release_share)
        keep = keep[: max(settings.max_puffs - len(self), 0)]
        if keep.size == 0:
            return
        new = {
            "position": np.asarray(positions, float)[keep],
            "age": np.zeros(keep.size),
            "lifetime": rng.uniform(*settings.lifetime, keep.size),
            "mass": np.asarray(masses, float)[keep] * (settings.amount / settings.release_share),
            "rise_time": np.asarray(rise_times, float)[keep],
        }
        self.append(new)

    def advance(self, dt, field, settings: SmokeSettings):
        """Move the puffs with ``field`` (a VelocityField), buoyancy fading as they cool; age; drop the dead."""
        if len(self) == 0:
            return
        buoyancy = settings.rise * np.exp(-self.age / settings.cooling_time)
        velocity = field.velocity(self.position, self.rise_time, include_vortex_particles=True, buoyancy_scale=buoyancy)
        self.position += dt * velocity
        self.age += dt
        self.rise_time += dt
        alive = (self.age < self.lifetime) & np.all(np.isfinite(self.position), axis=1)
        self.keep(alive)


@dataclass
class SmokeFrame:
    """The puffs of one frame, as voxelizing needs them."""

    positions: np.ndarray  # (N, 3)
    sigmas: np.ndarray  # (N,) metres
    masses: np.ndarray  # (N,) smoke mass now

    def __len__(self):
        return self.positions.shape[0]

    @classmethod
    def of(cls, puffs: SmokePuffs, settings: SmokeSettings) -> SmokeFrame:
        a = puffs.age_fraction
        return cls(puffs.position.astype(np.float64), puff_sigma(a, settings), puffs.mass * puff_mass_left(a))

    def total(self) -> float:
        return float(self.masses.sum())


@dataclass
class SmokeVolume:
    """The smoke grid, stored in 8³ tiles like the fire's (``tile_coords``, ``density[n, i, j, k]``)."""

    grid: GridSpec
    tile_coords: np.ndarray  # (T, 3) int64
    density: np.ndarray  # (T, 8, 8, 8) float32, smoke density (extinction per metre, before the material's scale)

    @property
    def tile_count(self) -> int:
        return self.tile_coords.shape[0]

    def total(self) -> float:
        """∫ smoke dV (compare with SmokeFrame.total)."""
        return float(self.density.sum(dtype=np.float64)) * self.grid.voxel_volume

    def to_dense(self) -> np.ndarray:
        shape = self.grid.shape
        padded = tuple(-(-n // TILE) * TILE for n in shape)
        out = np.zeros(padded, np.float32)
        for n, (ti, tj, tk) in enumerate(self.tile_coords * TILE):  # test helper
            out[ti : ti + TILE, tj : tj + TILE, tk : tk + TILE] = self.density[n]
        return out[: shape[0], : shape[1], : shape[2]]


def smoke_grid(fire_grid: GridSpec, settings: SmokeSettings) -> GridSpec:
    """The smoke's grid: the fire's box, placed as the fire's is (``grid_to_world``), voxels
    ``resolution_divisor`` times larger."""
    return GridSpec(
        fire_grid.voxel_size * settings.resolution_divisor,
        fire_grid.domain_min,
        fire_grid.domain_max,
        fire_grid.grid_to_world,
    )


def _blur(values, axis):
    """One pass of the binomial filter along ``axis`` (zero outside)."""
    pad = [(0, 0)] * values.ndim
    pad[axis] = (2, 2)
    padded = np.pad(values, pad)
    n = values.shape[axis]
    out = np.zeros_like(values)
    for k, weight in enumerate(_BINOMIAL):  # five taps
        out += weight * np.take(padded, np.arange(k, k + n), axis=axis)
    return out


def _deposit(points, weights, origin, voxel, shape):
    """Trilinear deposit of weights at points onto a dense grid (cell centres at origin + (ijk + ½)·voxel)."""
    u = (points - origin) / voxel - 0.5
    base = np.floor(u).astype(np.int64)
    frac = u - base
    size = int(np.prod(shape))
    grid = np.zeros(size)
    for corner in range(8):  # the eight corners of each point's cell
        offset = np.array([(corner >> 2) & 1, (corner >> 1) & 1, corner & 1])
        idx = base + offset
        ok = np.all((idx >= 0) & (idx < np.asarray(shape)), axis=1)
        w = weights[ok] * np.prod(np.where(offset, frac[ok], 1.0 - frac[ok]), axis=1)
        grid += np.bincount(np.ravel_multi_index(tuple(idx[ok].T), shape), weights=w, minlength=size)
    return grid.reshape(shape)


def _interpolate_axis(values, origin, cell, coords, axis):
    """Linear interpolation of ``values`` (cells centred at origin + (i + ½)·cell, zero outside) along ``axis``
    at the coordinates ``coords``: two gathers."""
    u = (np.asarray(coords) - origin) / cell - 0.5
    base = np.floor(u).astype(np.int64)
    frac = (u - base).reshape([-1 if k == axis else 1 for k in range(3)])
    padded = np.pad(values, [(1, 1) if k == axis else (0, 0) for k in range(3)])  # zero beyond both ends
    count = values.shape[axis]
    low = np.take(padded, np.clip(base, -1, count) + 1, axis=axis)
    high = np.take(padded, np.clip(base + 1, -1, count) + 1, axis=axis)
    return low * (1.0 - frac) + high * frac


def _read_on_lattice(values, origin, cell, axes):
    """Trilinear interpolation of a dense grid (cells centred at origin + (i + ½)·cell, zero outside) at every
    point of the lattice ``axes`` (x, y, z coordinates): linear along one axis at a time, two gathers each."""
    out = values
    for a in range(3):
        out = _interpolate_axis(out, origin[a], cell, axes[a], a)
    return out


# The level grid's cell, in units of the σ it renders: the trilinear deposit and the trilinear read each add a
# tent of variance cell²/6, the binomial filter cell², so a puff comes out with σ² = (4/3)·cell².
_CELL_PER_SIGMA = 1.0 / math.sqrt(4.0 / 3.0)
_LEVELS_PER_OCTAVE = 2
READ_VOXELS = 1 << 17
"""Voxels of the smoke's grid a level is read back on at a time, a box of whole tiles (at least one tile row
along z): its float64 temporaries, about 56 bytes a voxel at most, stay near 7 MB however big the grid
(``core.memory.SMOKE_READ_BYTES``)."""


def _level_parts(frame: SmokeFrame, grid: GridSpec, live):
    """The live puffs' positions in the grid's space, their masses, and per level of puff sizes (a handful):
    (rows, cell, the level grid's origin and shape, the grid's voxels [a, b) it is read back on)."""
    # Puffs are in the world; the grid's box in its own space (a domain placed and turned as the artist put it).
    positions, sigmas, masses = grid.to_grid(frame.positions[live]), frame.sigmas[live], frame.masses[live]
    h = grid.voxel_size
    dmin, n = np.asarray(grid.domain_min), np.asarray(grid.shape)
    dmax = dmin + n * h
    cells = np.maximum(sigmas * _CELL_PER_SIGMA, h)
    levels = np.floor(np.log2(cells / h) * _LEVELS_PER_OCTAVE + 0.5).astype(np.int64)
    # Each level's box first (cheap), then the levels one at a time, each added to the sum as it is read back a
    # box of tiles at a time (READ_VOXELS): the float64 read-back of a whole level (about 40 bytes a voxel) is
    # never held, however many levels (core.memory.SMOKE_VOXELIZE_BYTES). The sum is the same, bit for bit:
    # the same values added in the same order.
    parts = []
    for level in np.unique(levels):  # a handful of levels
        rows = np.flatnonzero(levels == level)
        cell = h * 2.0 ** (int(level) / _LEVELS_PER_OCTAVE)
        reach = 4.0 * cell
        lo = np.maximum(positions[rows].min(axis=0) - reach, dmin)
        hi = np.minimum(positions[rows].max(axis=0) + reach, dmax)
        if np.any(hi <= lo):
            continue
        origin = lo
        shape = tuple(int(v) for v in np.maximum(np.ceil((hi - lo) / cell), 1))
        # Read back on the grid's voxels inside the level's box (widened by the blur's reach).
        box_lo, box_hi = origin - 2 * cell, origin + (np.asarray(shape) + 2) * cell
        a = np.clip(np.floor((box_lo - dmin) / h).astype(np.int64), 0, n)
        b = np.clip(np.ceil((box_hi - dmin) / h).astype(np.int64), 0, n)
        if np.any(b <= a):
            continue
        parts.append((rows, cell, origin, shape, a, b))
    return positions, masses, parts


def smoke_extent(frame: SmokeFrame, grid: GridSpec) -> tuple[int, int]:
    """What voxelizing ``frame`` on ``grid`` will hold, known before it is done (cheap: no level is deposited):
    (voxels of the sum ``voxelize_smoke`` allocates — the tiles some puff's support meets —, and those tiles,
    at most the tiles it keeps). A puff reaches 4 cells of its level (the deposit's cell, the blur's 2, the
    read-back's 1) and no farther, so the second is an upper bound (``core.memory``)."""
    live = np.flatnonzero((frame.masses > 0) & np.all(np.isfinite(frame.positions), axis=1))
    if live.size == 0:
        return 0, 0
    positions, _, parts = _level_parts(frame, grid, live)
    if not parts:
        return 0, 0
    union = _summed_tiles(positions, parts, grid)[2]
    return union.shape[0] * TILE**3, union.shape[0]


def voxelize_smoke(frame: SmokeFrame, grid: GridSpec, settings: SmokeSettings | None = None) -> SmokeVolume:
    """The smoke density of ``frame`` on ``grid`` (``smoke_grid`` gives the smoke's own coarse grid).

    ∫ smoke dV is kept (but for what leaves the grid); each puff's σ comes out within 19 % (half an octave
    of levels), and never below the level grid's resolution (about the grid's voxel)."""
    s = settings or SmokeSettings()
    empty = SmokeVolume(grid, np.zeros((0, 3), np.int64), np.zeros((0, TILE, TILE, TILE), np.float32))
    live = np.flatnonzero((frame.masses > 0) & np.all(np.isfinite(frame.positions), axis=1))
    if live.size == 0:
        return empty
    positions, masses, parts = _level_parts(frame, grid, live)
    if not parts:
        return empty
    h = grid.voxel_size
    dmin = np.asarray(grid.domain_min)
    tile_lo, level_tiles, union, slot = _summed_tiles(positions, parts, grid)
    sums = np.zeros((union.shape[0], TILE, TILE, TILE), np.float32)
    start = tile_lo * TILE
    for (rows, cell, origin, shape, a, b), tiles in zip(parts, level_tiles):
        coarse = _deposit(positions[rows], masses[rows], origin, cell, shape) / cell**3  # mass → density
        for axis in range(3):
            coarse = _blur(coarse, axis)
        coarse = np.pad(coarse, 2)
        _add_level(sums, slot, tiles, coarse, origin - 2 * cell, cell, a, b, start, dmin, h)
        del coarse
    peaks = sums.max(axis=(1, 2, 3))
    keep = np.flatnonzero(peaks >= s.cutoff)
    kept = sums[keep]
    kept[kept < s.cutoff] = 0.0
    coords = union[keep] + tile_lo
    return SmokeVolume(grid, coords.astype(np.int64), kept)


def _summed_tiles(positions, parts, grid: GridSpec):
    """Where ``voxelize_smoke`` sums the levels: each level is read back only on the tiles its puffs reach (4 of
    its cells, one voxel more for rounding), not on its whole box: a puff's share is exactly zero farther out,
    and adding zero changes no sum. The sum is held in those tiles alone (their union over the levels), in tile
    order: no dense box. (the box's first tile, each level's tiles relative to it, the union's, and each tile's
    place in the union, -1 where none)."""
    tile_lo = np.min([p[4] for p in parts], axis=0) // TILE
    tile_hi = -(-np.max([p[5] for p in parts], axis=0) // TILE)
    counts = tuple(int(v) for v in tile_hi - tile_lo)
    level_tiles = [_reached_tiles(positions[p[0]], 4.0 * p[1], p[4], p[5], grid, tile_lo, counts) for p in parts]
    reached = np.zeros(counts, bool)
    for tiles in level_tiles:
        reached[tuple(tiles.T)] = True
    union = np.argwhere(reached)  # (U, 3), in tile order (C order of the box's tiles)
    slot = np.full(counts, -1, np.int64)
    slot[tuple(union.T)] = np.arange(union.shape[0])
    return tile_lo, level_tiles, union, slot


def _reached_tiles(positions, reach, a, b, grid: GridSpec, tile_lo, counts):
    """The tiles (relative to ``tile_lo``, (M, 3), in tile order) that some of ``positions`` reaches within
    ``reach`` and that meet the voxels [a, b) a level is read back on: a difference array over the box's tiles,
    summed along each axis (no loop over the puffs)."""
    h, dmin = grid.voxel_size, np.asarray(grid.domain_min)
    lo = np.floor((positions - reach - dmin) / h).astype(np.int64) - 1
    hi = np.floor((positions + reach - dmin) / h).astype(np.int64) + 1
    lo = np.maximum(lo, a) // TILE - tile_lo
    hi = np.minimum(hi, b - 1) // TILE - tile_lo
    inside = np.all(hi >= lo, axis=1)
    covered = _box_union(lo[inside], hi[inside], counts)
    return np.argwhere(covered)


def _box_union(lo, hi, counts):
    """Which cells of a (counts) lattice lie in the union of the boxes [lo, hi] (inclusive, (N, 3)): a
    difference array, summed along each axis (no loop over the boxes)."""
    counts = tuple(int(c) for c in counts)
    marks = np.zeros(tuple(c + 1 for c in counts), np.int32)
    for corner in range(8):
        side = [(corner >> 2) & 1, (corner >> 1) & 1, corner & 1]
        index = tuple(np.where(side[a], hi[:, a] + 1, lo[:, a]) for a in range(3))
        np.add.at(marks, index, -1 if sum(side) % 2 else 1)
    return marks.cumsum(0).cumsum(1).cumsum(2)[: counts[0], : counts[1], : counts[2]] > 0


def _add_level(sums, slot, tiles, coarse, origin, cell, a, b, start, dmin, h):
    """Add one level (``coarse``, cells centred at origin + (i + ½)·cell) read back trilinearly on ``tiles``
    (relative tile coordinates, tile order) to ``sums`` (the union's tiles, ``slot`` their places), one x-row of
    tiles at a time. Each voxel's value is the dense read-back's, bit for bit: interpolated along x, then y on
    the row's voxels (as ``_read_on_lattice``), then along z gathered per tile with the same weights. Voxels
    outside [a, b) get exactly zero (the dense read never reached them)."""
    z = np.arange(a[2], b[2])
    u = (dmin[2] + (z + 0.5) * h - origin[2]) / cell - 0.5
    base = np.floor(u).astype(np.int64)
    frac = u - base
    count = coarse.shape[2]
    # Per voxel of the box's z range (relative to start): its two z cells in the row's padded array and weights.
    nz = sums.shape[3] * (slot.shape[2])
    z_low, z_high = np.zeros(nz, np.int64), np.zeros(nz, np.int64)
    w_low, w_high = np.zeros(nz), np.zeros(nz)
    at = z - start[2]
    z_low[at] = np.clip(base, -1, count) + 1
    z_high[at] = np.clip(base + 1, -1, count) + 1
    w_low[at], w_high[at] = 1.0 - frac, frac
    row_starts = np.flatnonzero(np.r_[True, tiles[1:, 0] != tiles[:-1, 0]])
    for first, last in zip(row_starts, np.r_[row_starts[1:], len(tiles)]):
        _add_row(
            sums, slot, tiles[first:last], coarse, origin, cell, a, b, start, dmin, h, z_low, z_high, w_low, w_high
        )


def _add_row(sums, slot, row, coarse, origin, cell, a, b, start, dmin, h, z_low, z_high, w_low, w_high):
    """``_add_level`` on one x-row of tiles, a few y-rows of tiles at a time (READ_VOXELS)."""
    z_tiles = int(row[:, 2].max() - row[:, 2].min() + 1)
    y_rows = max(1, READ_VOXELS // (TILE * TILE * z_tiles * TILE))
    y_first = row[:, 1].min()
    chunk = (row[:, 1] - y_first) // y_rows
    cuts = np.flatnonzero(np.r_[True, chunk[1:] != chunk[:-1], True])
    if cuts.size > 2:  # rows are in tile order (y, then z): each chunk of y-rows is a run
        for first, last in zip(cuts[:-1], cuts[1:]):
            _add_row(
                sums, slot, row[first:last], coarse, origin, cell, a, b, start, dmin, h, z_low, z_high, w_low, w_high
            )
        return
    count = coarse.shape[2]
    x0 = int(row[0, 0]) * TILE + int(start[0])
    y0 = int(row[:, 1].min()) * TILE + int(start[1])
    y1 = int(row[:, 1].max() + 1) * TILE + int(start[1])
    xs = np.arange(max(x0, a[0]), min(x0 + TILE, b[0]))
    ys = np.arange(max(y0, a[1]), min(y1, b[1]))
    if xs.size == 0 or ys.size == 0:
        return
    part = _interpolate_axis(coarse, origin[0], cell, dmin[0] + (xs + 0.5) * h, 0)
    part = _interpolate_axis(part, origin[1], cell, dmin[1] + (ys + 0.5) * h, 1)
    # The row's box of tiles, zero outside [a, b) (the dense read never reached there), its z axis the
    # level's padded by one zero cell each end, as _interpolate_axis pads it.
    z0, z1 = int(row[:, 2].min()) * TILE, int(row[:, 2].max() + 1) * TILE
    padded = np.zeros((TILE, y1 - y0, count + 2))
    padded[xs[0] - x0 : xs[-1] - x0 + 1, ys[0] - y0 : ys[-1] - y0 + 1, 1:-1] = part
    low = np.take(padded, z_low[z0:z1], axis=2)
    high = np.take(padded, z_high[z0:z1], axis=2)
    values = low * w_low[z0:z1] + high * w_high[z0:z1]
    blocks = values.reshape(TILE, -1, TILE, (z1 - z0) // TILE, TILE).transpose(1, 3, 0, 2, 4)
    ty = row[:, 1] - (y0 - int(start[1])) // TILE
    tz = row[:, 2] - z0 // TILE
    values = blocks[ty, tz]
    place = slot[tuple(row.T)]
    sums[place] += values
