"""A particle system of short-lived vortices (paper §3.3): compelling vortex-like turbulence.

Each vortex is born at a fire source with a random radius, power multiplier and lifetime; it is carried
by the rest of the field; its power and axis wander by noise during its life, and its power fades in and
out smoothly (envelope sin²(π·age/lifetime): zero, with zero slope, at birth and death).
"""

from __future__ import annotations

import numpy as np

from .flow import FlowElements
from .noise import PerlinNoise
from .settings import VortexParticleSettings
from .validation import state_array

_FIELDS = ("position", "age", "lifetime", "radius", "power_multiplier", "phase")
_VECTORS = ("position", "phase")


def envelope(age_fraction):
    """Smooth fade in and out over a vortex's life."""
    a = np.clip(age_fraction, 0.0, 1.0)
    return np.sin(np.pi * a) ** 2


class VortexParticles:
    """Live vortex particles as arrays (structure of arrays)."""

    def __init__(self):
        self.position = np.zeros((0, 3))
        self.age = np.zeros(0)
        self.lifetime = np.zeros(0)
        self.radius = np.zeros(0)
        self.power_multiplier = np.zeros(0)
        self.phase = np.zeros((0, 3))  # where in the noise field this vortex's wandering is read

    def __len__(self):
        return self.age.shape[0]

    def advance(self, dt, velocities):
        """Age by dt, move with the given field velocities (N, 3), drop the expired."""
        self.age += dt
        self.position += dt * velocities
        self._keep(self.age < self.lifetime - 1e-9)  # tolerance: ten steps of 0.01 s make 0.1 s

    def drop_non_finite(self) -> int:
        """Drop the vortices whose position is NaN or infinite; return how many went."""
        finite = np.isfinite(self.position).all(axis=1)
        dropped = int(finite.size - np.count_nonzero(finite))
        if dropped:
            self._keep(finite)
        return dropped

    def _keep(self, mask):
        for name in _FIELDS:
            setattr(self, name, getattr(self, name)[mask])

    def emit(self, rng, positions, settings: VortexParticleSettings):
        n = min(positions.shape[0], max(settings.max_count - len(self), 0))
        if n == 0:
            return
        new = {
            "position": positions[:n],
            "age": np.zeros(n),
            "lifetime": rng.uniform(*settings.lifetime, n),
            "radius": rng.uniform(*settings.radius, n),
            "power_multiplier": rng.uniform(*settings.power_multiplier, n),
            "phase": rng.uniform(0.0, 256.0, (n, 3)),
        }
        for name in _FIELDS:
            setattr(self, name, np.concatenate([getattr(self, name), new[name]]))

    def flow_elements(self, settings: VortexParticleSettings, noise: PerlinNoise) -> FlowElements:
        """The vortices these particles induce now: noise-driven axes and powers, faded by the envelope."""
        n = len(self)
        if n == 0:
            return FlowElements.empty()
        wander = self.phase.T.astype(np.float32)
        wander[2] += self.age * settings.wander_rate
        # One noise call: three channels turn the axis, a fourth varies the power.
        noise_values = noise.vector_of_coordinates(wander, channels=4)
        axes = noise_values[:3].T.astype(float)
        norm = np.linalg.norm(axes, axis=1)
        axes = np.where(norm[:, None] > 1e-6, axes / np.maximum(norm, 1e-6)[:, None], np.array([0.0, 0.0, 1.0]))
        variation = 1.0 + settings.power_variation * noise_values[3]
        power = settings.strength * self.power_multiplier * variation * envelope(self.age / self.lifetime)
        return FlowElements(
            self.position.copy(),
            axes,
            power,
            self.radius.copy(),
            self.radius * settings.core_fraction,
            self.radius * settings.falloff_fraction,
            np.ones(n, dtype=bool),
        )

    def state(self) -> dict:
        return {name: getattr(self, name) for name in _FIELDS}

    @staticmethod
    def checked_state(state: dict, prefix: str = "") -> dict:
        """``state`` (keys after ``prefix``) checked: every array present, of one particle count. Raises StateError."""
        sizes = {}
        return {
            name: state_array(state, f"{prefix}{name}", np.float64, ("M", 3) if name in _VECTORS else ("M",), sizes)
            for name in _FIELDS
        }

    def set_state(self, checked: dict):
        for name, value in checked.items():
            setattr(self, name, value)

    def restore(self, state: dict):
        self.set_state(self.checked_state(state))
