"""Perlin gradient noise, vectorized over points (Perlin 1985; the improved fade and gradients of 2002).

Turbulence moves through the noise field in time by shifting the Z argument (paper §3.3: "modifying the
y coordinate of noise function argument by a value proportional to simulation time"; Z is up here).

Each lattice corner picks one of Perlin's 16 gradients by a hash of its three whole coordinates (32-bit, with
the seed), not by Perlin's table of 256: a table repeats the noise every 256 lattice cells, which at the
defaults is every 64 m of set and every 171 s of animation (256 / noise rate). The hash repeats only after
2³² cells along an axis. The gradients, the fade and so the noise's amplitude and spectrum are Perlin's: the
look is that of another permutation, as a reseed gives. The lattice cell is found in double precision, so the
fraction inside it stays exact far from the origin and late in a shot.
"""

from __future__ import annotations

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
_CHANNEL_OFFSETS = np.array([[0, 0, 0], [71, 13, 37], [29, 91, 53], [113, 47, 5]], dtype=np.int64)
# Odd 32-bit multipliers of the corner hash: one per axis (large primes, as in Teschner et al.'s spatial hash),
# then a xor-shift and multiply (from Wellons' "lowbias32") so that the top 4 bits, the gradient's index,
# depend on every bit of the three coordinates.
_AXIS_PRIMES = (np.uint32(0x9E3779B1), np.uint32(0x85EBCA77), np.uint32(0xC2B2AE3D))
_AVALANCHE = np.uint32(0x846CA68B)


def _fade(t):
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


class PerlinNoise:
    """3D Perlin noise in about [-1, 1], with its own seeded permutation table.

    Computed in float32, in chunks that stay in cache: the noise is smooth and only steers the flow.
    """

    _CHUNK = 1536  # points per chunk; arrays of 8 corners × 3 channels × chunk stay in L2

    def __init__(self, seed: int = 0):
        key = np.random.default_rng(np.random.SeedSequence([int(seed), 0x9E37])).integers(0, 2**32, dtype=np.uint64)
        self.key = np.uint32(key)
        """The seed's 32 bits, mixed into every corner's hash."""
        gradients = _GRADIENTS.astype(np.float32)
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

    def vector_of_coordinates(self, coords, octaves: int = 1, channels: int = 3):
        """Like ``vector`` for coordinates given as (3, N) rows; returns (channels, N), up to 4 channels.
        Coordinates in float64 keep their fraction exact far from the origin (see the module docstring)."""
        coords = np.asarray(coords)
        if coords.dtype != np.float64:
            coords = coords.astype(np.float32)
        n = coords.shape[1]
        if octaves > 1:  # every octave in the same call, to pay numpy's per-call cost once
            freq = 2.0 ** np.arange(octaves, dtype=coords.dtype)
            coords = (coords[:, None, :] * freq[None, :, None]).reshape(3, -1)
        values = self._channels(coords, _CHANNEL_OFFSETS[:channels])  # (channels, O·N)
        if octaves > 1:
            weights = 0.5 ** np.arange(octaves, dtype=np.float32)
            values = np.tensordot(values.reshape(channels, octaves, n), weights / weights.sum(), axes=([1], [0]))
        return values

    def _channels(self, coords, offsets):
        n = coords.shape[1]
        if n <= self._CHUNK:
            return self._chunk(coords, offsets)
        out = np.empty((offsets.shape[0], n), np.float32)
        for s in range(0, n, self._CHUNK):
            e = s + self._CHUNK
            out[:, s:e] = self._chunk(coords[:, s:e], offsets)
        return out

    def _chunk(self, coords, offsets):
        """Noise of each lattice offset (C, 3) at the n points of (3, n) coordinates -> (C, n)."""
        cell = np.floor(coords)
        f = (coords - cell).astype(np.float32)
        # Whole coordinates modulo 2³² (two's complement: negative cells hash as well as positive ones).
        lattice = ((cell.astype(np.int64)[:, None, :] + offsets.T[:, :, None]) & 0xFFFFFFFF).astype(np.uint32)
        ix, iy, iz = lattice  # (C, n) each
        hx = np.stack([ix, ix + np.uint32(1)])  # (2, C, n): corners along x
        hx *= _AXIS_PRIMES[0]
        hx ^= self.key
        hy = np.stack([iy, iy + np.uint32(1)])
        hy *= _AXIS_PRIMES[1]
        hz = np.stack([iz, iz + np.uint32(1)])
        hz *= _AXIS_PRIMES[2]
        h = hx[:, None] ^ hy[None, :]  # (2, 2, C, n)
        h = h[:, :, None] ^ hz[None, None, :]  # (2, 2, 2, C, n)
        h ^= h >> np.uint32(15)
        h *= _AVALANCHE
        corner = h >> np.uint32(28)  # (2, 2, 2, C, n) gradient index of each lattice corner, 0–15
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


def turbulence(noise: PerlinNoise, points, time: float, amplitude: float, scale: float, rate: float, octaves: int = 1):
    """Turbulent velocity at (N, 3) points: amplitude · noise(x/scale, y/scale, z/scale − rate·time).

    Moving the Z argument by rate·time makes the pattern travel upward at rate·scale m/s, so eddies
    rise with the flames instead of flickering in place.
    """
    points = np.asarray(points, dtype=float)
    out = np.zeros(points.shape)
    if amplitude == 0.0 or points.shape[0] == 0:
        return out
    coords = points.T * (1.0 / scale)  # float64: exact cells far away and late (module docstring)
    coords[2] -= rate * time
    np.multiply(noise.vector_of_coordinates(coords, octaves).T, amplitude, out=out)
    return out
