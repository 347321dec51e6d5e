"""Puffing: a fire sheds a ring vortex near its base once per period (PuffSettings).

Real buoyant fires pulse: a toroidal vortex forms at the flame's edge near the base, rises with the plume,
draws the flame in below it (the neck) and throws it out above it (the bulge), and pinches the top off once
per period, at f ≈ 1.5/√D Hz for a fire D metres across (Cetegen & Ahmed 1993). Here the simulation sheds
one ``RingVortices`` element per period at the fire's footprint, lets it rise with the plume (wind plus
the buoyant speed of gas as old as the ring) and fades its strength in and out over its life (the vortex
particles' envelope), so the upper flame's density has one clear spectral peak at f.
"""

from __future__ import annotations

import math

import numpy as np

from .fire_size import Footprint
from .flow import RingVortices
from .particle_arrays import ParticleArrays
from .settings import PuffSettings
from .validation import StateError
from .vortex_particles import envelope

_FIELDS = ("position", "age", "lifetime", "ring_radius", "power")


def puff_frequency(settings: PuffSettings, diameter: float) -> float:
    """Hz of a fire ``diameter`` metres across."""
    return settings.frequency / math.sqrt(diameter)


class PuffRings(ParticleArrays):
    """Live puffing rings as arrays (position, age, lifetime, ring_radius, power), and the time of the next
    shedding."""

    FIELDS = _FIELDS
    VECTORS = ("position",)

    def __init__(self):
        super().__init__()
        self.next_shedding = math.nan  # NaN: not started (the first ring forms at the first step)

    def advance(self, dt, velocities):
        """Age by dt, move with the given velocities (K, 3), drop the expired."""
        self.age += dt
        self.position += dt * velocities
        self.keep(self.age < self.lifetime - 1e-9)

    def shed(self, rng, time: float, settings: PuffSettings, fire: Footprint, diameter: float, up=(0.0, 0.0, 1.0)):
        """Shed the rings due by ``time`` (one per period, each shifted by the jitter) at ``fire``'s
        footprint, for a fire ``diameter`` across (the scaled settings' size), ``birth_height`` × D above it
        along ``up`` (against gravity). No strength: none, and the clock restarts when puffing comes back."""
        if settings.strength == 0:
            self.next_shedding = math.nan
            return
        period = 1.0 / puff_frequency(settings, diameter)
        if math.isnan(self.next_shedding):
            self.next_shedding = time
        births = []
        while self.next_shedding <= time + 1e-9:
            births.append(time - self.next_shedding)
            self.next_shedding += period * (1.0 + settings.jitter * rng.uniform(-1.0, 1.0))
        if not births:
            return
        n = len(births)
        centre = fire.centre + settings.birth_height * diameter * np.asarray(up, float)
        new = {
            "position": np.repeat(centre[None, :], n, axis=0),
            "age": np.asarray(births, float),
            "lifetime": np.full(n, settings.lifetime * period),
            "ring_radius": np.full(n, settings.ring_radius * diameter),
            "power": np.full(n, settings.strength),
        }
        self.append(new)

    def elements(self, settings: PuffSettings, up=(0.0, 0.0, 1.0)) -> RingVortices:
        """The ring vortices now: axes along ``up`` (against gravity), strength faded in and out over each
        ring's life."""
        n = len(self)
        if n == 0:
            return RingVortices.empty()
        r = self.ring_radius
        return RingVortices(
            self.position.copy(),
            np.tile(np.asarray(up, float), (n, 1)),
            r.copy(),
            self.power * envelope(self.age / self.lifetime),
            r * settings.core_radius,
            r * settings.falloff,
            r * settings.reach,
        )

    def state(self) -> dict:
        return {**super().state(), "next_shedding": np.array(self.next_shedding)}

    @classmethod
    def checked_state(cls, state: dict, prefix: str = "") -> dict:
        """``state`` (keys after ``prefix``) checked: every array present, of one ring count, and the next
        shedding time (NaN: not started). Raises StateError."""
        checked = super().checked_state(state, prefix)
        key = f"{prefix}next_shedding"
        if key not in state:
            raise StateError(f"the saved state has no {key}")
        try:
            checked["next_shedding"] = float(np.asarray(state[key]))
        except (TypeError, ValueError) as exc:
            raise StateError(f"{key} in the saved state is not a number: {exc}") from None
        return checked

    def set_state(self, checked: dict):
        super().set_state(checked)
        self.next_shedding = checked["next_shedding"]
