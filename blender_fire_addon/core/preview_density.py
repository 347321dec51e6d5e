"""A fast approximation of the fire's density for the live preview's volume (no bpy): ``preview_grids`` (and
``preview_volume``, the same in tiles), and of its smoke: ``preview_smoke``.

The bake's voxelizer (``density.voxelize``) takes each voxel's distance to every glimmer chain it can reach;
exact, but at a preview's coarse grid most of its time is bookkeeping (Campfire at 48 voxels across: 40 ms,
more than a frame of playback may take). Here each chain is drawn as a row of Gaussian blobs instead:

* points every ``SPACING`` voxels along the chain, each carrying the chain's density over its length, and
  one more blob's length past each end (√(2π)/2 spreads: the mass of the bake's round end caps);
* splatted trilinearly, per spread level (spreads a factor 2^(2/3) apart; a blob between two levels shares its
  mass between them so that the mixture has the blob's variance), into a dense block over that level's blobs,
  each block blurred once with a separable Gaussian (three stacks of small matrix products; the wide levels at
  half the resolution, interpolated back);
* what is summed is each glimmer's optical depth −ln(1 − d), as the bake sums it, with the amplitude that
  gives the same depth integrated across the chain: Li₂(A) for a peak A (∫ −ln(1 − A e^(−r²/2σ²)) d²r =
  2πσ² Li₂(A)); density and flame are 1 − exp(−Σ).

The width profile, age, fire size, the grid's prefilter (``DensitySettings.voxel_filter``) and the youth along
the chain are the bake's. What differs: a chain's bends and joints are blurred rather than exact, the profile
across a chain is a mixture of two Gaussians near a level's edge, there is no velocity grid, and obstacles do
not shadow the density. The smoke's puffs are Gaussian blobs already: they go through the same levels onto the
smoke's grid (the bake deposits each puff level on a lattice of its own and reads it back). tests/core/
test_preview_density.py bounds the difference to the bake's grids.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .density import DensitySettings, filtered_spread2, glimmer_parameters, peak_kept
from .frame import GlimmerFrame
from .grid import TILE, GridSpec, SparseVolume
from .smoke import SmokeFrame, SmokeSettings

SPACING = 0.5
"""Voxels between the blobs along a chain: below the smallest spread (half a voxel with the prefilter), so
the row sums to a smooth tube."""
LEVEL_RATIO = 2.0 ** (2 / 3)
"""Spread of one blur level over the one below it (√2 is a little closer to the bake and slower, 2 faster and
further off: tests/core/test_preview_density.py)."""
KERNEL_REACH = 3.5
"""Blur kernels are cut off this many spreads from their centre (e^(−3.5²/2) ≈ 0.2 %)."""
HALF_RESOLUTION_FROM = 1.8
"""Levels at least this wide (voxels) are splatted and blurred at half the resolution and interpolated back: an
eighth of the voxels. The half-resolution splat and the interpolation add about 1.15 voxels of spread of their
own, tent-shaped: from 1.8 on that changes the profile little (from 1.2 on, the mean difference to the bake per
voxel grows from 7 to 9 %)."""
_CAP = math.sqrt(2.0 * math.pi) / 2.0
"""Spreads a chain is extended past each end: a round cap's mass is a tube of that length's."""
_TRILINEAR_VARIANCE = 1.0 / 6.0
"""Variance (voxels²) a trilinear splat adds on average, taken off the blur's."""
_DILOG_X = np.linspace(0.0, 1.0, 2049)
_DILOG_TERMS = np.arange(1, 4000, dtype=np.float64)
_DILOG_Y = np.append((_DILOG_X[:-1, None] ** _DILOG_TERMS / _DILOG_TERMS**2).sum(axis=1), np.pi**2 / 6)
"""Li₂ tabulated on [0, 1] (its series, the terms kept reach 1e-6 below x = 0.999; Li₂(1) = π²/6)."""


def dilogarithm(values) -> np.ndarray:
    """Li₂(x) = Σ xᵏ/k² for x in [0, 1], interpolated from a table (to about 1e-4)."""
    return np.interp(np.asarray(values, np.float64), _DILOG_X, _DILOG_Y)


def _samples(frame: GlimmerFrame, grid: GridSpec, s: DensitySettings):
    """The blobs of every glimmer: positions (N, 3) in voxel units (voxel i's centre at i), spreads (N,) in
    voxels, and per blob its optical-depth mass for density and for flame, and the flame's youth weight."""
    h = grid.voxel_size
    # The amplitude with the bake's prefilter share (density.filtered_share at peak_kept, the same μ below).
    amplitude, sigma_m, n_segments, point, alpha, beta, _ = glimmer_parameters(frame, s, s.voxel_filter * h)
    sigma = sigma_m / h
    kept = peak_kept(sigma, s.voxel_filter)
    lengths = np.asarray(frame.lengths, np.int64)
    youth = 1.0 - np.clip(np.asarray(frame.age_fraction, np.float64), 0.0, 1.0)

    positions = np.asarray(frame.positions, np.float64)
    g_count, p_count = positions.shape[:2]
    voxel = (grid.to_grid(positions.reshape(-1, 3)) - np.asarray(grid.domain_min)) / h - 0.5
    voxel = voxel.reshape(g_count, p_count, 3)
    live = (amplitude >= s.cutoff) & (lengths >= 1)

    # Lines: each segment k of a chain, and a cap before particle 0 and after the last, as (glimmer, start,
    # vector, s at start, s at end) rows; a point glimmer is one blob of its own.
    segs = max(p_count - 1, 1)
    k = np.arange(segs)
    in_use = (k[None, :] < (lengths - 1)[:, None]) & live[:, None] & ~point[:, None]
    g_rows, k_rows = np.nonzero(in_use)
    start = voxel[g_rows, k_rows]
    vector = voxel[g_rows, k_rows + 1] - start
    s0 = k_rows / n_segments[g_rows]
    s1 = (k_rows + 1) / n_segments[g_rows]
    chains = np.flatnonzero(live & ~point)
    first_dir = voxel[chains, 1] - voxel[chains, 0]
    last = lengths[chains] - 1
    last_dir = voxel[chains, last] - voxel[chains, last - 1]
    caps = []
    for direction, origin, s_end, sign in (
        (first_dir, voxel[chains, 0], 0.0, -1.0),
        (last_dir, voxel[chains, last], 1.0, 1.0),
    ):
        norm = np.linalg.norm(direction, axis=1)
        spread = np.sqrt(
            filtered_spread2((sigma[chains] * _width(s_end, alpha[chains], beta[chains], s)) ** 2, s.voxel_filter**2)
        )
        unit = np.where(norm[:, None] > 1e-9, direction / np.maximum(norm, 1e-9)[:, None], 0.0)
        length = np.where(norm > 1e-9, _CAP * spread, 0.0)
        caps.append((chains, origin, sign * unit * length[:, None], np.full(len(chains), s_end)))
    lines = [(g_rows, start, vector, s0, s1)] + [(g, o, v, e, e) for g, o, v, e in caps]
    g_all = np.concatenate([line[0] for line in lines])
    start_all = np.concatenate([line[1] for line in lines])
    vector_all = np.concatenate([line[2] for line in lines])
    s0_all = np.concatenate([line[3] for line in lines])
    s1_all = np.concatenate([line[4] for line in lines])

    length = np.linalg.norm(vector_all, axis=1)
    counts = np.where(length > 0, np.ceil(length / SPACING), 0).astype(np.int64)
    row = np.repeat(np.arange(len(counts)), counts)
    offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    t = (offsets + 0.5) / np.maximum(counts[row], 1)
    g = g_all[row]
    pos = start_all[row] + t[:, None] * vector_all[row]
    along = s0_all[row] + t * (s1_all[row] - s0_all[row])
    step = length[row] / np.maximum(counts[row], 1)  # voxels of chain each blob stands for
    x = (sigma[g] * _width(along, alpha[g], beta[g], s)) ** 2
    spread2 = filtered_spread2(x, s.voxel_filter**2)
    # The bake's filtered peak: the glimmer's density kept in all (density.filtered_share, peak_kept).
    peak = amplitude[g] * (kept[g] + (1.0 - kept[g]) * x / spread2)
    blob_youth = youth[g] * (1.0 - s.age_along_chain * along)
    cross = 2.0 * np.pi * spread2 * step  # a blob's share of a tube of unit depth
    mass_density = dilogarithm(peak) * cross
    mass_flame = dilogarithm(peak * blob_youth) * cross

    points = np.flatnonzero(live & point)
    if len(points):
        spread2_p = filtered_spread2(sigma[points] ** 2, s.voxel_filter**2)
        peak_p = amplitude[points] * (kept[points] + (1.0 - kept[points]) * sigma[points] ** 2 / spread2_p)
        volume = (2.0 * np.pi * spread2_p) ** 1.5
        pos = np.concatenate([pos, voxel[points, 0]])
        spread2 = np.concatenate([spread2, spread2_p])
        mass_density = np.concatenate([mass_density, dilogarithm(peak_p) * volume])
        mass_flame = np.concatenate([mass_flame, dilogarithm(peak_p * youth[points]) * volume])
        blob_youth = np.concatenate([blob_youth, youth[points]])
    return pos, np.sqrt(spread2), mass_density, mass_flame, mass_density * blob_youth


def _width(along, alpha, beta, s: DensitySettings):
    """The bake's width profile w = 1 − (1 − narrow_width)·|α s − β|."""
    return 1.0 - (1.0 - s.narrow_width) * np.abs(alpha * along - beta)


@functools.lru_cache(maxsize=512)
def _kernel(n: int, spread: float) -> np.ndarray:
    """(n, n) Gaussian blur along one axis (a banded matrix, each column summing to 1 away from the ends). Cached:
    the levels' spreads repeat from frame to frame, and so do most blocks' sizes (read only)."""
    sigma = math.sqrt(max(spread * spread - _TRILINEAR_VARIANCE, 0.04))
    reach = int(math.ceil(KERNEL_REACH * sigma))
    taps = np.exp(-0.5 * (np.arange(-reach, reach + 1) / sigma) ** 2)
    taps /= taps.sum()
    offset = np.arange(n)[:, None] - np.arange(n)[None, :]
    matrix = np.where(np.abs(offset) <= reach, taps[np.clip(offset + reach, 0, 2 * reach)], 0.0).astype(np.float32)
    matrix.flags.writeable = False
    return matrix


@functools.lru_cache(maxsize=512)
def _upsampling_kernel(n: int, m: int, spread: float) -> np.ndarray:
    """(n, m) blur on a grid of half the resolution (``m`` voxels of two, voxel j centred at full voxel 2j − ½) and
    back up to ``n`` full voxels by linear interpolation: together a Gaussian of ``spread`` full voxels, less the
    half-resolution splat's own spread. Read only."""
    # The splat and the interpolation each add 4/6 voxel² (a tent two voxels wide); the blur makes up the rest.
    blur = _kernel(m, math.sqrt(max(spread * spread - 4.0 / 6.0, 0.0)) / 2.0)
    u = (np.arange(n) + 0.5) / 2.0
    low = np.floor(u).astype(np.int64)
    up = np.zeros((n, m), np.float32)
    up[np.arange(n), low] = 1.0 - (u - low)
    up[np.arange(n), low + 1] = u - low
    matrix = np.ascontiguousarray((up @ blur) / np.float32(2.0))  # half voxels hold two voxels' worth per axis
    matrix.flags.writeable = False
    return matrix


def _splat(channels, pos, shape):
    """Trilinear splat of (C, N) ``channels`` at voxel positions ``pos`` (N, 3, each at least 0 and below
    ``shape`` − 1) into a (C, *shape) grid."""
    base = np.floor(pos)
    frac = pos - base
    base = base.astype(np.int64)
    w = np.stack([1.0 - frac, frac])  # (2, N, 3): per axis, the lower and the upper voxel's weight
    weight = (w[:, None, None, :, 0] * w[None, :, None, :, 1] * w[None, None, :, :, 2]).reshape(8, -1)
    corner = (np.arange(2)[:, None, None] * shape[1] + np.arange(2)[None, :, None]) * shape[2]
    corner = (corner + np.arange(2)[None, None, :]).reshape(8, 1)
    bins = ((base[:, 0] * shape[1] + base[:, 1]) * shape[2] + base[:, 2] + corner).ravel()  # (8·N,)
    size = int(np.prod(shape))
    out = np.empty((len(channels), size), np.float32)
    for c, values in enumerate(channels):
        out[c] = np.bincount(bins, (weight * values).ravel(), minlength=size)
    return out.reshape(len(channels), *shape)


def _blur_level(channels, pos, sigma: float, sums):
    """Splat the blobs ``pos`` (N, 3) of one spread level, carrying (C, N) ``channels``, over their box grown by
    the kernel's reach (and within that reach of the grid), blur it, and add what falls inside the grid to
    ``sums`` (C, *inside_shape)."""
    inside = np.asarray(sums.shape[1:])
    margin = int(math.ceil(KERNEL_REACH * sigma)) + 1
    lo = np.maximum(np.floor(pos.min(axis=0)).astype(np.int64) - margin, -margin)
    hi = np.minimum(np.floor(pos.max(axis=0)).astype(np.int64) + margin + 2, inside + margin)
    near = np.all((pos >= lo) & (pos < hi - 1), axis=1)  # farther out, no tail reaches back in
    if np.any(hi <= lo) or not near.any():
        return
    shape = tuple(int(v) for v in hi - lo)
    if sigma >= HALF_RESOLUTION_FROM:  # splat and blur at half the resolution, then interpolate back up
        half = tuple(n // 2 + 2 for n in shape)
        block = _splat(channels[:, near], (pos[near] - lo + 0.5) / 2.0, half)
        matrices = [_upsampling_kernel(n, m, sigma) for n, m in zip(shape, half)]
    else:
        block = _splat(channels[:, near], pos[near] - lo, shape)
        matrices = [_kernel(n, sigma) for n in shape]
    # Separable blur: along z, y, then x, each as a stack of small matrix products (one large product would
    # let a threaded BLAS fight the other core's work: 50× slower on a busy machine).
    block = block @ matrices[2].T
    block = matrices[1] @ block
    block = (matrices[0] @ block.transpose(0, 2, 1, 3)).transpose(0, 2, 1, 3)
    a, b = np.maximum(lo, 0), np.minimum(hi, inside)  # the grid's voxels the block covers
    if np.any(b <= a):
        return
    sums[:, a[0] : b[0], a[1] : b[1], a[2] : b[2]] += block[
        :, a[0] - lo[0] : b[0] - lo[0], a[1] - lo[1] : b[1] - lo[1], a[2] - lo[2] : b[2] - lo[2]
    ]


def _blob_sums(pos, spread, channels, shape, floor: float = 0.0):
    """(C, *shape) sums of Gaussian blobs at voxel positions ``pos`` (N, 3; voxel i's centre at i) with spreads
    ``spread`` (N,) in voxels, carrying (C, N) ``channels`` (each blob's total in a channel): per spread level,
    splatted and blurred. The levels start at ``floor`` when no blob is narrower (the same levels frame after
    frame, so their blur matrices are reused), else at the narrowest blob."""
    sums = np.zeros((len(channels), *(int(v) for v in shape)), np.float32)
    if len(pos) == 0:
        return sums
    smallest = float(spread.min())
    base = floor if 0 < floor <= smallest else smallest
    level_f = np.log(spread / base) / math.log(LEVEL_RATIO)
    level = np.floor(level_f).astype(np.int64)
    # The share of its mass a blob gives the level above: the mixture's variance is the blob's.
    share = (LEVEL_RATIO ** (2 * (level_f - level)) - 1.0) / (LEVEL_RATIO**2 - 1.0)
    for lv in range(int(level.min()), int(level.max()) + 2):
        lower, upper = np.flatnonzero(level == lv), np.flatnonzero((level == lv - 1) & (share > 0))
        rows = np.concatenate([lower, upper])
        if len(rows):
            weight = np.concatenate([1.0 - share[lower], share[upper]])
            _blur_level(channels[:, rows] * weight, pos[rows], base * LEVEL_RATIO**lv, sums)
    return sums


SMOKE_FLOOR = math.sqrt(4.0 / 3.0)
"""Narrowest smoke puff on its grid, in voxels: the bake's smoke is never narrower (core/smoke.py: a puff's cell
is at least a voxel, blurred by a binomial of one cell and read back trilinearly)."""


def preview_smoke(frame: SmokeFrame, grid: GridSpec, settings: SmokeSettings | None = None) -> np.ndarray:
    """The smoke's density (``core.smoke.voxelize_smoke``'s, approximated as the fire's is) as a dense float32
    array of ``grid.shape`` (the smoke's own grid, ``smoke_grid``); below the settings' cutoff it is 0."""
    s = settings or SmokeSettings()
    live = np.flatnonzero((frame.masses > 0) & np.all(np.isfinite(frame.positions), axis=1))
    h = grid.voxel_size
    pos = (grid.to_grid(frame.positions[live]) - np.asarray(grid.domain_min)) / h - 0.5
    spread = np.maximum(np.asarray(frame.sigmas, np.float64)[live] / h, SMOKE_FLOOR)
    mass = np.asarray(frame.masses, np.float64)[live] / h**3  # mass → density per voxel
    density = _blob_sums(pos, spread, mass[None], grid.shape, SMOKE_FLOOR)[0]
    density[density < s.cutoff] = 0.0
    return density


def preview_volume(
    frame: GlimmerFrame, grid: GridSpec, settings: DensitySettings | None = None, *, temperature: bool = False
) -> SparseVolume:
    """``preview_grids`` stored in tiles, as ``density.voxelize`` stores its grids (velocity all zeros)."""
    if len(frame) == 0:
        return SparseVolume.empty(grid)
    return _tiled(grid, preview_grids(frame, grid, settings, temperature=temperature))


def preview_grids(
    frame: GlimmerFrame, grid: GridSpec, settings: DensitySettings | None = None, *, temperature: bool = False
) -> dict:
    """The frame's ``density`` and ``flame`` on ``grid`` (and, with ``temperature``, its ``temperature``) as dense
    float32 arrays of ``grid.inside_shape``: an approximation of ``density.voxelize`` made for coarse grids (see
    the module's docstring), without velocity. Voxels whose density is below the settings' cutoff are 0, as in
    the bake."""
    s = settings or DensitySettings()
    inside = np.asarray(grid.inside_shape)
    pos, spread, mass_density, mass_flame, mass_youth = _samples(frame, grid, s)
    channels = np.stack([mass_density, mass_flame] + ([mass_youth] if temperature else []))
    sums = _blob_sums(pos, spread, channels, inside, s.voxel_filter)
    np.maximum(sums, 0.0, out=sums)
    density = -np.expm1(-sums[0])
    flame = np.minimum(-np.expm1(-sums[1]), density)
    empty = density < s.cutoff
    density[empty] = 0.0
    flame[empty] = 0.0
    grids = {"density": density, "flame": flame}
    if temperature:
        t_old, t_young = s.temperature_range
        with np.errstate(divide="ignore", invalid="ignore"):
            mean_youth = np.clip(np.where(empty, 0.0, sums[2] / sums[0]), 0.0, 1.0)
        grids["temperature"] = np.where(empty, 0.0, t_old + (t_young - t_old) * mean_youth).astype(np.float32)
    return grids


def _tiled(grid: GridSpec, grids: dict) -> SparseVolume:
    """Dense (inside_shape) grids → a SparseVolume of the tiles holding any density."""
    shape = np.asarray(grids["density"].shape)
    tiles = -(-shape // TILE)
    padded = tuple(int(v) for v in tiles * TILE)

    def as_tiles(values):
        full = np.zeros(padded, np.float32)
        full[: shape[0], : shape[1], : shape[2]] = values
        t = full.reshape(tiles[0], TILE, tiles[1], TILE, tiles[2], TILE).transpose(0, 2, 4, 1, 3, 5)
        return t.reshape(-1, TILE, TILE, TILE)

    density = as_tiles(grids["density"])
    kept = np.flatnonzero(density.reshape(len(density), -1).max(axis=1) > 0)
    coords = np.stack(np.unravel_index(kept, tuple(int(v) for v in tiles)), axis=1).astype(np.int64)
    flame = as_tiles(grids["flame"])[kept]
    temperature = as_tiles(grids["temperature"])[kept] if "temperature" in grids else np.zeros_like(flame)
    return SparseVolume(
        grid,
        coords,
        np.ascontiguousarray(density[kept]),
        np.ascontiguousarray(flame),
        np.ascontiguousarray(temperature),
        np.zeros((len(kept), TILE, TILE, TILE, 3), np.float32),
    )
