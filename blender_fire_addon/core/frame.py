"""GlimmerFrame: the glimmer state after a step, as plain arrays — all that voxelizing a frame needs.

It is the hand-over between simulating (sequential) and filling the density grid (independent per frame),
so it can be saved, sent to another process, and voxelized there.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


@dataclass
class GlimmerFrame:
    time: float
    step: int
    positions: np.ndarray  # (G, P, 3) float32 chain particles; rows past ``lengths`` repeat the last one
    velocities: np.ndarray  # (G, P, 3) float32 gas velocity at each particle, m/s
    lengths: np.ndarray  # (G,) int32 particles in use, >= 1
    detached: np.ndarray  # (G,) bool: widest at mid-length (detached) or at the base (attached)
    age_fraction: np.ndarray  # (G,) float32 age / lifetime in [0, 1]
    mass: np.ndarray  # (G,) float32
    ident: np.ndarray  # (G,) int64 stable glimmer ids
    scale: np.ndarray  # (G,) float32 fire size at birth over the reference (FireSizeSettings): the
    # glimmer's thickness is DensitySettings.thickness × scale

    def __len__(self):
        return self.lengths.shape[0]

    @property
    def segment_count(self) -> int:
        return int(np.maximum(self.lengths - 1, 0).sum())

    def bounds(self):
        """(min, max) corners of all particles in use, or None for an empty frame."""
        if len(self) == 0:
            return None
        p = self.positions.reshape(-1, 3)
        return p.min(axis=0), p.max(axis=0)

    def save(self, path):
        np.savez(path, **{f.name: np.asarray(getattr(self, f.name)) for f in fields(self)})

    @classmethod
    def load(cls, path) -> GlimmerFrame:
        with np.load(path, allow_pickle=False) as data:
            values = {f.name: data[f.name] for f in fields(cls)}
        values["time"] = float(values["time"])
        values["step"] = int(values["step"])
        return cls(**values)
