"""Perlin gradient noise, vectorized over points (Perlin 1985; the improved fade and gradients of 2002).

Turbulence moves through the noise field in time by shifting the Z argument (paper §3.3: "modifying the
y coordinate of noise function argument by a value proportional to simulation time"; Z is up here).

Perlin's 256-entry table repeats the noise every 256 lattice cells along each axis (every 64 m and every
256 / rate = 170.7 s of the fire's turbulence at the defaults). Given a ``period_centre``, the noise does not
repeat: the lattice is cut into blocks of 256 cells (of the first octave). In the block round the centre
(index 0 along every axis, from 128 cells before it to 128 after) each corner takes its gradient from the
table as before, so every point whose cell lies within it is the periodic noise bit for bit and bakes there read
what they always read (the coordinates stay float32, as before, for that). A corner in
any other block takes one of the same 16 gradients by a 32-bit hash of its whole coordinates and the seed (a
spatial hash with a multiply-xorshift finish), which repeats only after 2³² cells: another realisation with
Perlin's gradients, fade, amplitude and spectrum. A corner's gradient depends only on its own lattice
coordinates, so the noise stays continuous where blocks meet.
"""

from __future__ import annotations

import functools

import numpy as np

_GRADIENTS = np.array(
    [
        [1, 1, 0],
        [-1, 1, 0],
        [1, -1, 0],
        [-1, -1, 0],
        [1, 0, 1],
        [-1, 0, 1],
        [1, 0, -1],
        [-1, 0, -1],
        [0, 1, 1],
        [0, -1, 1],
        [0, 1, -1],
        [0, -1, -1],
        [1, 1, 0],
        [0, -1, 1],
        [-1, 1, 0],
        [0, -1, -1],
    ],
    dtype=np.float64,
)
# Far-apart whole-number lattice offsets make the three components of vector noise uncorrelated; being
# whole numbers, they leave the fractional coordinates (and their fade weights) shared by all channels.
_CHANNEL_OFFSETS = np.array([[0, 0, 0], [71, 13, 37], [29, 91, 53], [113, 47, 5]], dtype=np.int32)

PERIOD_CELLS = 256
"""Lattice cells the permutation table repeats over along each axis; also the length of a block."""
_PERIOD_BITS = 8
# Odd 32-bit multipliers of the corner hash, one per axis (large primes, as in Teschner et al.'s spatial hash),
# then a xor-shift and multiply (Wellons' "lowbias32" finish) so that the top 4 bits, the gradient's index,
# depend on every bit of the three coordinates.
_AXIS_PRIMES = (np.uint32(0x9E3779B1), np.uint32(0x85EBCA77), np.uint32(0xC2B2AE3D))
_AVALANCHE = np.uint32(0x846CA68B)
_TABLE_CORNERS = 16  # where the gradients by perm index start in PerlinNoise's gradient tables
_PERM_XY_ROW = PERIOD_CELLS + 1  # a row of PerlinNoise._perm_xy: y from 0 to 256
# Flat offsets in PerlinNoise._perm_xy of a cell's four (x + i, y + j) corners, as (i, j, 1, 1) for (C, n) rows.
_PERM_XY_CORNERS = np.array([[0, 1], [_PERM_XY_ROW, _PERM_XY_ROW + 1]], dtype=np.int32)[:, :, None, None]


def _fade(t):
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


@functools.lru_cache(maxsize=16)
def _block_bounds(octaves: int, period_centre: tuple) -> tuple:
    """(start, last) (3, O, 1) int32 of block 0 along each axis and octave: both corners of a cell x are in it
    when start ≤ x < last. The same for every call of a bake, so made once."""
    shift = np.arange(octaves, dtype=np.int32)
    centre = np.round(np.asarray(period_centre, dtype=np.float64)).astype(np.int32)[:, None]
    start = (centre - PERIOD_CELLS // 2) << shift  # (3, O)
    length = np.int32(PERIOD_CELLS) << shift
    # Both corners in block 0: start ≤ cell and cell + 1 < start + length, i.e. start ≤ x < start + length − 1.
    start, last = start[:, :, None], (start + length - 1)[:, :, None]
    start.flags.writeable = last.flags.writeable = False
    return start, last


def _blocks_beyond_0(coords, octaves, period_centre):
    """(start (3, O·N), bits (O·N,)) of each point's block 0 for ``_chunk``; None when every corner is in it.

    Octave o's lattice has 2^o times the cells, so its blocks are 2^o times as long and span the same metres.
    """
    start, last = _block_bounds(octaves, tuple(period_centre))
    by_octave = coords.reshape(3, octaves, -1)
    inside = (by_octave >= start) & (by_octave < last)
    if inside.all():
        return None
    n = by_octave.shape[2]
    return np.repeat(start[:, :, 0], n, axis=1), np.repeat(_PERIOD_BITS + np.arange(octaves, dtype=np.int32), n)


def _block_of_corners(cell, blocks):
    """Block index (3, 2, n) of the two corners along each axis of the (3, n) int32 cells."""
    start, bits = blocks
    return (np.stack([cell, cell + 1], axis=1) - start[:, None, :]) >> bits


class PerlinNoise:
    """3D Perlin noise in about [-1, 1], with its own seeded permutation table.

    Computed in float32, in chunks that stay in cache: the noise is smooth and only steers the flow.
    """

    _CHUNK = 1536  # points per chunk; arrays of 8 corners × 3 channels × chunk stay in L2

    def __init__(self, seed: int = 0):
        perm = np.random.default_rng(np.random.SeedSequence([int(seed), 0x9E37])).permutation(256)
        self.perm = np.concatenate([perm, perm, perm[:2]]).astype(np.int32)
        # perm[perm[x] + y] for x, y in 0 … 256, flat (row x at x · 257): the table's hash of a corner's x and y
        # in one gather, the same integers as the two gathers it stands for.
        cells = np.arange(PERIOD_CELLS + 1)
        self._perm_xy = self.perm[self.perm[cells][:, None] + cells[None, :]].ravel()
        key = np.random.default_rng(np.random.SeedSequence([int(seed), 0x7F4A])).integers(0, 2**32, dtype=np.uint64)
        self._key = np.uint32(key)  # the seed's 32 bits in the hash of corners beyond block 0
        # Gradient tables indexed by a corner: the 16 gradients themselves (hashed corners), then by perm index
        # from _TABLE_CORNERS on (table corners).
        gradients = np.concatenate([_GRADIENTS, _GRADIENTS[self.perm & 15]]).astype(np.float32)
        self._gx, self._gy, self._gz = (np.ascontiguousarray(gradients[:, i]) for i in range(3))

    def __call__(self, x, y, z):
        """Noise at points given as three broadcastable arrays; returns their broadcast shape (float32)."""
        x, y, z = np.broadcast_arrays(np.asarray(x, np.float32), np.asarray(y, np.float32), np.asarray(z, np.float32))
        shape = x.shape
        coords = np.stack([x.ravel(), y.ravel(), z.ravel()])
        return self._channels(coords, _CHANNEL_OFFSETS[:1])[0].reshape(shape)

    def vector(self, points, octaves: int = 1):
        """Three uncorrelated noise channels at (N, 3) points, summed over octaves -> (N, 3) float32."""
        return self.vector_of_coordinates(np.asarray(points, dtype=np.float32).T, octaves).T

    def vector_of_coordinates(self, coords, octaves: int = 1, channels: int = 3, period_centre=None):
        """Like ``vector`` for coordinates given as (3, N) rows; returns (channels, N), up to 4 channels.

        ``period_centre`` (3 lattice coordinates): no repeat, and the table's own noise within 128 cells of it
        (module docstring); None keeps the table's repeat every 256 cells.
        """
        coords = np.asarray(coords, dtype=np.float32)
        n = coords.shape[1]
        if octaves > 1:  # every octave in the same call, to pay numpy's per-call cost once
            freq = 2.0 ** np.arange(octaves, dtype=np.float32)
            coords = (coords[:, None, :] * freq[None, :, None]).reshape(3, -1)
        blocks = None if period_centre is None else _blocks_beyond_0(coords, octaves, period_centre)
        values = self._channels(coords, _CHANNEL_OFFSETS[:channels], blocks)  # (channels, O·N)
        if octaves > 1:
            weights = 0.5 ** np.arange(octaves, dtype=np.float32)
            values = np.tensordot(values.reshape(channels, octaves, n), weights / weights.sum(), axes=([1], [0]))
        return values

    def _channels(self, coords, offsets, blocks=None):
        n = coords.shape[1]
        if n <= self._CHUNK:
            return self._chunk(coords, offsets, blocks)
        out = np.empty((offsets.shape[0], n), np.float32)
        for s in range(0, n, self._CHUNK):
            e = s + self._CHUNK
            part = None if blocks is None else (blocks[0][:, s:e], blocks[1][s:e])
            out[:, s:e] = self._chunk(coords[:, s:e], offsets, part)
        return out

    def _chunk(self, coords, offsets, blocks=None):
        """Noise of each lattice offset (C, 3) at the n points of (3, n) coordinates -> (C, n).

        ``blocks``: (start (3, n), bits (n,)) of each point's block 0, or None for the table's repeat.
        """
        cell = np.floor(coords)
        f = coords - cell
        cell = cell.astype(np.int32)
        corner = None
        if blocks is not None:
            block = _block_of_corners(cell, blocks) != 0  # (3, 2, n)
            if block.any():
                beyond = block[0][:, None, None] | block[1][None, :, None] | block[2][None, None, :]  # (2, 2, 2, n)
                corner = self._hashed_corners(cell, offsets)
                if not beyond.all():
                    corner = np.where(beyond[:, :, :, None], corner, self._table_corners(cell, offsets))
        if corner is None:  # every corner in block 0, or the repeating noise
            corner = self._table_corners(cell, offsets)
        # Gradient · offset from each corner; along each axis the offset is f (corner 0) or f − 1 (corner 1).
        offset = np.stack([f, f - 1.0])  # (2, 3, n)
        dot = np.take(self._gx, corner)
        dot *= offset[:, 0, None, None, None, :]
        part = np.take(self._gy, corner)
        part *= offset[None, :, 1, None, None, :]
        dot += part
        np.take(self._gz, corner, out=part)
        part *= offset[None, None, :, 2, None, :]
        dot += part
        u, v, w = _fade(f)
        low = dot[:, :, 0]  # interpolate along z, then y, then x
        d = dot[:, :, 1] - low
        d *= w
        d += low
        low = d[:, 0]
        e = d[:, 1] - low
        e *= v
        e += low
        out = e[1] - e[0]
        out *= u
        out += e[0]
        return out

    def _table_corners(self, cell, offsets):
        """Gradient-table index (2, 2, 2, C, n) of each corner: _TABLE_CORNERS + the table's perm[perm[x] + y] + z."""
        lattice = (cell[:, None, :] + offsets.T[:, :, None]) & 255  # (3, C, n)
        ix, iy, iz = lattice
        row = ix * _PERM_XY_ROW
        row += iy
        b = np.take(self._perm_xy, row + _PERM_XY_CORNERS)  # (2, 2, C, n): perm[perm[x + i] + y + j]
        b += iz + _TABLE_CORNERS
        return np.stack([b, b + 1], axis=2)  # (2, 2, 2, C, n)

    def _hashed_corners(self, cell, offsets):
        """Gradient-table index (2, 2, 2, C, n) of each corner from a hash of its whole coordinates and the seed."""
        # Coordinates modulo 2³² (two's complement: negative cells hash as well as positive ones).
        lattice = (cell[:, None, :] + offsets.T[:, :, None]).astype(np.uint32)  # (3, C, n)
        one, fifteen = np.uint32(1), np.uint32(15)
        hx, hy, hz = (np.stack([i, i + one]) * prime for i, prime in zip(lattice, _AXIS_PRIMES))  # (2, C, n)
        hx ^= self._key
        hz ^= hz >> fifteen
        # x and y mixed fully on the 4 columns, z joined with one more multiply on the 8 corners (the fewest
        # passes over the biggest arrays); the top 4 bits pick one of the 16 gradients.
        h = hx[:, None] ^ hy[None, :]  # (2, 2, C, n)
        h ^= h >> fifteen
        h *= _AVALANCHE
        h = h[:, :, None] ^ hz[None, None, :]  # (2, 2, 2, C, n)
        h *= _AVALANCHE
        h >>= np.uint32(28)
        return h.view(np.int32)


_ORIGIN = (0, 0, 0)


def turbulence(noise: PerlinNoise, points, time: float, amplitude: float, scale: float, rate: float, octaves: int = 1):
    """Turbulent velocity at (N, 3) points: amplitude · noise(x/scale, y/scale, z/scale − rate·time).

    Moving the Z argument by rate·time makes the pattern travel upward at rate·scale m/s, so eddies
    rise with the flames instead of flickering in place. It does not repeat: within 128 cells (128·scale
    metres and 128 / rate seconds) of the origin and time 0 it is the table's noise, beyond that other blocks'.
    """
    points = np.asarray(points, dtype=float)
    out = np.zeros(points.shape)
    if amplitude == 0.0 or points.shape[0] == 0:
        return out
    coords = points.T * np.float32(1.0 / scale)
    coords = coords.astype(np.float32)
    coords[2] -= np.float32(rate * time)
    np.multiply(noise.vector_of_coordinates(coords, octaves, period_centre=_ORIGIN).T, amplitude, out=out)
    return out
