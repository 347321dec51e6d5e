"""Short-lived particles of one kind as a structure of arrays (smoke puffs, embers, puffing rings): one float
array per attribute, a row per particle, so every operation on them is vectorized. Subclasses name their
attributes; this holds what they share: births appended, deaths dropped, and the saved state, checked whole
on restore (a damaged state raises StateError, never a particle of the wrong shape)."""

from __future__ import annotations

import numpy as np

from .validation import state_array


class ParticleArrays:
    FIELDS: tuple = ()
    """The per-particle arrays, float64, in a fixed order (the saved state's too)."""
    VECTORS: tuple = ()
    """Those of FIELDS with three components a particle; the others hold one."""

    def __init__(self):
        for name in self.FIELDS:
            setattr(self, name, np.zeros((0, 3) if name in self.VECTORS else 0))

    def __len__(self):
        return getattr(self, self.FIELDS[0]).shape[0]

    def append(self, new: dict):
        """New particles: ``new`` holds a row per particle for every field."""
        for name in self.FIELDS:
            setattr(self, name, np.concatenate([getattr(self, name), new[name]]))

    def keep(self, alive):
        """Only the particles where ``alive`` (a mask or indices) stay."""
        for name in self.FIELDS:
            setattr(self, name, getattr(self, name)[alive])

    def state(self) -> dict:
        return {name: getattr(self, name) for name in self.FIELDS}

    @classmethod
    def checked_state(cls, state: dict, prefix: str = "") -> dict:
        """``state`` (keys after ``prefix``) checked: every array present, all of one particle count. Raises
        StateError."""
        sizes = {}
        return {
            name: state_array(state, f"{prefix}{name}", np.float64, ("N", 3) if name in cls.VECTORS else ("N",), sizes)
            for name in cls.FIELDS
        }

    def set_state(self, checked: dict):
        for name in self.FIELDS:
            setattr(self, name, checked[name])

    def restore(self, state: dict):
        self.set_state(self.checked_state(state))
