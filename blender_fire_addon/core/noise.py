"""Perlin gradient noise, vectorized over points (Perlin 1985; the improved fade and gradients of 2002).

Turbulence moves through the noise field in time by shifting the Z argument (paper §3.3: "modifying the
y coordinate of noise function argument by a value proportional to simulation time"; Z is up here).
"""

from __future__ import annotations

import numpy as np

_GRADIENTS = np.array(
    [[1, 1, 0], [-1, 1, 0], [1, -1, 0], [-1, -1, 0], [1, 0, 1], [-1, 0, 1], [1, 0, -1], [-1, 0, -1],
     [0, 1, 1], [0, -1, 1], [0, 1, -1], [0, -1, -1], [1, 1, 0], [0, -1, 1], [-1, 1, 0], [0, -1, -1]],
    dtype=np.float64,
)
# Far-apart whole-number lattice offsets make the three components of vector noise uncorrelated; being
# whole numbers, they leave the fractional coordinates (and their fade weights) shared by all channels.
_CHANNEL_OFFSETS = np.array([[0, 0, 0], [71, 13, 37], [29, 91, 53]], dtype=np.int32)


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
        x, y, z = np.broadcast_arrays(np.asarray(x, np.float32), np.asarray(y, np.float32),
                                      np.asarray(z, np.float32))
        shape = x.shape
        return self._channels(x.ravel(), y.ravel(), z.ravel(), _CHANNEL_OFFSETS[:1])[0].reshape(shape)

    def vector(self, points, octaves: int = 1):
        """Three uncorrelated noise channels at (N, 3) points, summed over octaves -> (N, 3) float32."""
        p = np.asarray(points, dtype=np.float32)
        n = p.shape[0]
        if octaves > 1:  # every octave in the same call, to pay numpy's per-call cost once
            p = (p[None] * (2.0 ** np.arange(octaves, dtype=np.float32))[:, None, None]).reshape(-1, 3)
        values = self._channels(p[:, 0], p[:, 1], p[:, 2], _CHANNEL_OFFSETS)     # (3, O·N)
        if octaves > 1:
            weights = 0.5 ** np.arange(octaves, dtype=np.float32)
            values = np.tensordot(values.reshape(3, octaves, n), weights / weights.sum(), axes=([1], [0]))
        return values.T

    def _channels(self, x, y, z, offsets):
        n = x.shape[0]
        if n <= self._CHUNK:
            return self._chunk(x, y, z, offsets)
        out = np.empty((offsets.shape[0], n), np.float32)
        for s in range(0, n, self._CHUNK):
            e = s + self._CHUNK
            out[:, s:e] = self._chunk(x[s:e], y[s:e], z[s:e], offsets)
        return out

    def _chunk(self, x, y, z, offsets):
        """Noise of each lattice offset (C, 3) at n points -> (C, n)."""
        fx, fy, fz = np.floor(x), np.floor(y), np.floor(z)
        ix = (fx.astype(np.int32) + offsets[:, 0:1]) & 255    # (C, n)
        iy = (fy.astype(np.int32) + offsets[:, 1:2]) & 255
        iz = (fz.astype(np.int32) + offsets[:, 2:3]) & 255
        x = x - fx
        y = y - fy
        z = z - fz
        perm = self.perm
        a = perm[np.stack([ix, ix + 1])]              # (2, C, n)       hashes of x
        a += iy
        b = perm[np.stack([a, a + 1], axis=1)]        # (2, 2, C, n)    hashes of x, y
        b += iz
        corner = np.stack([b, b + 1], axis=2)         # (2, 2, 2, C, n) perm index of each lattice corner
        # Gradient · offset from each corner; the offset along an axis is f or f - 1.
        dot = np.take(self._gx, corner)
        dot *= np.stack([x, x - 1])[:, None, None, None, :]
        part = np.take(self._gy, corner)
        part *= np.stack([y, y - 1])[None, :, None, None, :]
        dot += part
        np.take(self._gz, corner, out=part)
        part *= np.stack([z, z - 1])[None, None, :, None, :]
        dot += part
        low = dot[:, :, 0]                            # interpolate along z, then y, then x
        d = dot[:, :, 1] - low
        d *= _fade(z)
        d += low
        low = d[:, 0]
        e = d[:, 1] - low
        e *= _fade(y)
        e += low
        out = e[1] - e[0]
        out *= _fade(x)
        out += e[0]
        return out


def turbulence(noise: PerlinNoise, points, time: float, amplitude: float, scale: float, rate: float,
               octaves: int = 1):
    """Turbulent velocity at (N, 3) points: amplitude · noise(x/scale, y/scale, z/scale − rate·time).

    Moving the Z argument by rate·time makes the pattern travel upward at rate·scale m/s, so eddies
    rise with the flames instead of flickering in place.
    """
    points = np.asarray(points, dtype=float)
    if amplitude == 0.0 or points.shape[0] == 0:
        return np.zeros_like(points)
    args = points / scale
    args[:, 2] -= rate * time
    return amplitude * noise.vector(args, octaves)
