"""Perlin gradient noise, vectorized over points (Perlin 1985; the improved fade and gradients of 2002).

Turbulence moves through the noise field in time by shifting the Z argument (paper §3.3: "modifying the
y coordinate of noise function argument by a value proportional to simulation time"; Z is up here).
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
_CHANNEL_OFFSETS = np.array([[0, 0, 0], [71, 13, 37], [29, 91, 53], [113, 47, 5]], dtype=np.int32)


def _fade(t):
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


class PerlinNoise:
    """3D Perlin noise in about [-1, 1], with its own seeded permutation table.

    Computed in float32, in chunks that stay in cache: the noise is smooth and only steers the flow.
    """

    _CHUNK = 1536  # points per chunk; arrays of 8 corners × 3 channels × chunk stay in L2

    def __init__(self, seed: int = 0):
        perm = np.random.default_rng(np.random.SeedSequence([int(seed), 0x9E37])).permutation(256)
        self.perm = np.concatenate([perm, perm, perm[:2]]).astype(np.int32)
        gradients = _GRADIENTS[self.perm & 15].astype(np.float32)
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
        """Like ``vector`` for coordinates given as (3, N) rows; returns (channels, N), up to 4 channels."""
        coords = np.asarray(coords, dtype=np.float32)
        n = coords.shape[1]
        if octaves > 1:  # every octave in the same call, to pay numpy's per-call cost once
            freq = 2.0 ** np.arange(octaves, dtype=np.float32)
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
        f = coords - cell
        lattice = (cell.astype(np.int32)[:, None, :] + offsets.T[:, :, None]) & 255  # (3, C, n)
        ix, iy, iz = lattice
        perm = self.perm
        a = perm[np.stack([ix, ix + 1])]  # (2, C, n)       hashes of x
        a += iy
        b = perm[np.stack([a, a + 1], axis=1)]  # (2, 2, C, n)    hashes of x, y
        b += iz
        corner = np.stack([b, b + 1], axis=2)  # (2, 2, 2, C, n) perm index of each lattice corner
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
    coords = points.T * np.float32(1.0 / scale)
    coords = coords.astype(np.float32)
    coords[2] -= np.float32(rate * time)
    np.multiply(noise.vector_of_coordinates(coords, octaves).T, amplitude, out=out)
    return out
