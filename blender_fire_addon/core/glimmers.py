"""Glimmers: dynamic particle chains, as a structure of arrays (paper §3.1).

A glimmer's length follows its *change count* c (length changes so far, one per interval):
length = min(c + 1, 2·max − 1 − c): 1, 2, … max, max − 1, … 1, then it dies when c reaches 2·max − 1.
It starts to shrink at c = max; a glimmer that is not of the attached-for-life type detaches then.
"""

from __future__ import annotations

import numpy as np

from .validation import StateError, state_array

# Per-glimmer arrays and their dtypes; the chain arrays are (N, P, 3) with P the chain capacity.
SCALAR_FIELDS = {
    "ident": np.int64,  # unique id, stable across steps (for previews and tests)
    "change_count": np.int32,  # length changes so far
    "max_length": np.int32,  # particles at full length
    "interval": np.float64,  # seconds between length changes
    "timer": np.float64,  # seconds until the next length change
    "age": np.float64,
    "attached_for_life": bool,  # the glimmer's type
    "detached": bool,  # has left the surface
    "speed_multiplier": np.float64,
    "mass": np.float64,
    "source": np.int32,  # index of the source it was born at
    "anchor_index": np.int64,  # triangle on a surface source
    "rise_time": np.float64,  # seconds the base has been rising (0 while attached)
    "scale": np.float64,  # size of the fire at the glimmer's birth, as a multiple of the reference
}
VECTOR_FIELDS = ("anchor_coords", "base", "frame_velocity", "jet_velocity")  # jet_velocity: core.jets
CHAIN_FIELDS = ("chain", "chain_velocity")


class Glimmers:
    """All live glimmers. Rows are kept sorted by current length, longest first, so each chain-tracing
    level works on a contiguous prefix instead of a masked copy."""

    def __init__(self, capacity_particles: int = 8):
        self.capacity = int(capacity_particles)
        for name, dtype in SCALAR_FIELDS.items():
            setattr(self, name, np.zeros(0, dtype=dtype))
        for name in VECTOR_FIELDS:
            setattr(self, name, np.zeros((0, 3)))
        for name in CHAIN_FIELDS:
            setattr(self, name, np.zeros((0, self.capacity, 3)))

    def __len__(self):
        return self.age.shape[0]

    @property
    def length(self):
        c = self.change_count
        return np.minimum(c + 1, 2 * self.max_length - 1 - c)

    @property
    def lifetime(self):
        """Total life, seconds: 2·max − 1 length changes, one per interval."""
        return (2 * self.max_length - 1) * self.interval

    @property
    def age_fraction(self):
        return np.clip(self.age / self.lifetime, 0.0, 1.0)

    def ensure_capacity(self, particles: int):
        if particles <= self.capacity:
            return
        for name in CHAIN_FIELDS:
            old = getattr(self, name)
            new = np.repeat(old[:, -1:, :], particles, axis=1) if len(old) else np.zeros((0, particles, 3))
            new[:, : self.capacity] = old
            setattr(self, name, new)
        self.capacity = particles

    def advance_lifecycle(self, dt):
        """Age every glimmer by dt and apply the length changes that fall inside the step."""
        self.age += dt
        self.timer -= dt
        # Intervals passed, with a tolerance so that a change due exactly at the step's end is not
        # postponed by rounding (0.01 - 0.03 is not exactly -0.02).
        passed = -self.timer / self.interval + 1e-9
        changes = np.where(passed >= 0, np.floor(passed) + 1, 0).astype(np.int32)
        self.timer += changes * self.interval
        self.change_count += changes

    def dead(self):
        return self.change_count >= 2 * self.max_length - 1

    def starting_to_shrink(self):
        return (~self.attached_for_life) & (~self.detached) & (self.change_count >= self.max_length)

    def append_and_compact(self, new: dict, keep: np.ndarray):
        """Add newborn rows, drop rows where ``keep`` is False, and re-sort by length (longest first)."""
        for name in (*SCALAR_FIELDS, *VECTOR_FIELDS, *CHAIN_FIELDS):
            setattr(self, name, np.concatenate([getattr(self, name), new[name]]))
        keep = np.concatenate([keep, np.ones(len(new["age"]), dtype=bool)])
        rows = np.flatnonzero(keep)
        order = rows[np.argsort(-self.length[rows], kind="stable")]
        for name in (*SCALAR_FIELDS, *VECTOR_FIELDS, *CHAIN_FIELDS):
            setattr(self, name, getattr(self, name)[order])

    def keep_rows(self, keep: np.ndarray):
        """Drop the rows where ``keep`` is False (the order, longest first, is kept)."""
        for name in (*SCALAR_FIELDS, *VECTOR_FIELDS, *CHAIN_FIELDS):
            setattr(self, name, getattr(self, name)[keep])

    def finite_rows(self) -> np.ndarray:
        """(N,) True where every particle, velocity and base of the glimmer is a finite number."""
        return (
            np.isfinite(self.chain).all(axis=(1, 2))
            & np.isfinite(self.chain_velocity).all(axis=(1, 2))
            & np.isfinite(self.base).all(axis=1)
            & np.isfinite(self.frame_velocity).all(axis=1)
        )

    def state(self) -> dict:
        out = {name: getattr(self, name) for name in (*SCALAR_FIELDS, *VECTOR_FIELDS, *CHAIN_FIELDS)}
        out["capacity"] = np.array(self.capacity)
        return out

    @staticmethod
    def checked_state(state: dict, prefix: str = "") -> dict:
        """``state`` (as ``state()`` wrote it, keys after ``prefix``) checked and converted, ready for
        ``set_state``: every array present, of one glimmer count and the saved chain capacity. Raises StateError."""
        sizes = {}
        capacity = int(state_array(state, f"{prefix}capacity", np.int64, (), sizes))
        if capacity < 1:
            raise StateError(f"{prefix}capacity in the saved state is {capacity}, expected at least 1")
        sizes["P"] = capacity
        out = {"capacity": capacity}
        for name, dtype in SCALAR_FIELDS.items():
            out[name] = state_array(state, f"{prefix}{name}", dtype, ("N",), sizes)
        for name in VECTOR_FIELDS:
            out[name] = state_array(state, f"{prefix}{name}", np.float64, ("N", 3), sizes)
        for name in CHAIN_FIELDS:
            out[name] = state_array(state, f"{prefix}{name}", np.float64, ("N", "P", 3), sizes)
        if np.any(out["max_length"] < 1) or np.any(out["max_length"] > capacity) or np.any(out["change_count"] < 0):
            raise StateError(f"{prefix}max_length or change_count in the saved state is out of range")
        if np.any(out["interval"] <= 0):
            raise StateError(f"{prefix}interval in the saved state is not positive everywhere")
        return out

    def set_state(self, checked: dict):
        """Take a state from ``checked_state`` (it cannot fail)."""
        for name, value in checked.items():
            setattr(self, name, value)

    def restore(self, state: dict):
        self.set_state(self.checked_state(state))
