"""Embers: glowing sparks shed by the flares (detached glimmers), carried by the fire's air, falling as they
cool (beyond the paper; model-notes' "sparse style"). A bake writes them per frame as a point cloud for
Geometry Nodes to instance sparks on.

Births: Poisson, ``rate`` embers per second from the whole fire, at random flares (weighted by the flare's
gas, mass · scale³), at a random particle of its chain, with the air's velocity there plus a random kick
(isotropic, r.m.s. speed ``kick``). No flare, no embers.

Motion: an ember is a heavy particle dragged towards the air it is in, u (the VelocityField at its place):

    dv/dt = (u + w − v) / τ,   dx/dt = v,   w = −fall_speed · up

τ = ``drag_time``; w is its falling speed in still air (gravity balanced by drag: fall_speed = g·τ; ``up`` is
against the scene's gravity, which scales the fall speed: gravity.py). The air an ember feels has the fire's
buoyant rise times exp(−age / cooling_time): a hot ember rides the plume it was born in, a cool one has left
it and falls through air that only the wind and the turbulence move. Each step integrates the equation exactly
for the air frozen over the step (taken at the ember's place, at the step's middle in time; stable for any τ):

    v₁ = (u + w) + (v₀ − u − w)·e,   x₁ = x₀ + (u + w)·dt + (v₀ − u − w)·τ·(1 − e),   e = exp(−dt / τ)

An ember that would enter an obstacle stops at its surface and slides along it (obstacles.constrain_all).

Temperature: T = T_air + (T₀ − T_air)·exp(−age / cooling_time), T₀ drawn from ``temperature``. Embers die at
the end of their life; ``max_count`` caps the live ones (births beyond it are skipped).

Fire size: the settings are those of the reference fire (FireSizeSettings), and embers follow the fire's size
by Froude similarity as the rest of it does (fire_size): in a fire k times larger an ember is born k times
larger (``size``), its speeds (``kick``, ``fall_speed``) are √k times faster and its times (``lifetime``,
``drag_time``, ``cooling_time``) √k times longer, so it flies k times as far; the fire sheds 1/√k times as
many a second (``rate``), so as many a flare's life and as many alive at once. The same fire at another size
sheds the same embers at that size, slowed as the fire is. Each ember keeps the k of its birth (``scale``), as
a glimmer does, so a fire whose size changes never rescales the embers already flying.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .obstacles import constrain_all
from .particle_arrays import ParticleArrays
from .validation import check_number, check_range

AIR_TEMPERATURE = 300.0
"""Kelvin: what embers cool towards."""

_VECTORS = ("position", "velocity")
_SCALARS = ("age", "lifetime", "start_temperature", "size", "rise_time", "scale")
_FIELDS = (*_VECTORS, *_SCALARS)


@dataclass(frozen=True)
class EmberSettings:
    """How many embers the fire sheds and how they fly, for the reference fire (FireSizeSettings: a fire k times
    larger scales them, module docstring). Lengths in metres, times in seconds."""

    rate: float = 0.0
    """Embers per second from the whole fire (0 switches embers off); 1/√k times as many in a fire k times
    the reference."""
    lifetime: tuple = (1.0, 2.5)
    """Range of an ember's life, seconds."""
    kick: float = 0.6
    """R.m.s. speed (m/s) an ember leaves its flare with, relative to the air there, in a random direction."""
    drag_time: float = 0.12
    """Seconds for an ember's speed relative to the air to fall to 1/e (small sparks follow the air closely)."""
    fall_speed: float = 1.0
    """Speed (m/s) an ember falls at in still air: its weight against the air's drag (g · drag_time)."""
    cooling_time: float = 1.5
    """Seconds for an ember's heat above the air's to fall to 1/e; its ride on the plume fades alike (a spark
    glows for about its life, then goes dark)."""
    temperature: tuple = (1300.0, 1600.0)
    """Range of a new ember's temperature, Kelvin."""
    size: tuple = (0.002, 0.005)
    """Range of an ember's radius, metres."""
    max_count: int = 5_000
    """Live ember cap; births beyond it are skipped."""

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "rate", check_number("ember rate", self.rate, low=0, high=1e6))
        set_(self, "lifetime", check_range("ember lifetime", self.lifetime, low=0, high=1e3, low_open=True))
        set_(self, "kick", check_number("ember kick", self.kick, low=0, high=1e3))
        set_(self, "drag_time", check_number("ember drag_time", self.drag_time, low=0, high=1e3, low_open=True))
        set_(self, "fall_speed", check_number("ember fall_speed", self.fall_speed, low=-1e3, high=1e3))
        set_(
            self, "cooling_time", check_number("ember cooling_time", self.cooling_time, low=0, high=1e3, low_open=True)
        )
        set_(self, "temperature", check_range("ember temperature", self.temperature, low=AIR_TEMPERATURE, high=1e4))
        set_(self, "size", check_range("ember size", self.size, low=0, high=1e3, low_open=True))
        set_(self, "max_count", check_number("ember max_count", self.max_count, low=0, high=10_000_000, integer=True))

    @property
    def enabled(self) -> bool:
        return self.rate > 0 and self.max_count > 0


def ember_temperature(age, start_temperature, cooling_time):
    """Kelvin of embers ``age`` seconds old that were born at ``start_temperature`` and cool over ``cooling_time``
    seconds (one for all, or one each)."""
    return AIR_TEMPERATURE + (np.asarray(start_temperature) - AIR_TEMPERATURE) * np.exp(-np.asarray(age) / cooling_time)


class Embers(ParticleArrays):
    """Live embers as arrays: position, velocity, age, lifetime, start_temperature, size, rise_time (seconds
    the ember's gas has been rising: the field's buoyancy τ) and scale (k of the fire at its birth)."""

    FIELDS = _FIELDS
    VECTORS = _VECTORS

    def time_scale(self) -> np.ndarray:
        """√k of each ember: its times' and speeds' factor over the reference fire's."""
        return np.sqrt(self.scale)

    def birth_count(self, rng, dt, settings: EmberSettings, scale: float = 1.0) -> int:
        """Embers born in a step of ``dt`` seconds of a fire ``scale`` times the reference, before the cap."""
        return int(rng.poisson(settings.rate * dt / np.sqrt(scale)))

    def shed(
        self,
        rng,
        count,
        chains,
        chain_velocities,
        lengths,
        rise_times,
        chain_step,
        weights,
        settings: EmberSettings,
        scale: float = 1.0,
    ):
        """``count`` embers from the flares whose chains are ``chains`` (F, C, 3) with the air's ``chain_velocities``
        (F, C, 3) there, ``lengths`` (F,) particles long, their bases' gas ``rise_times`` (F,) old, particles
        ``chain_step`` seconds apart, and with gas ``weights`` (F,), in a fire ``scale`` times the reference."""
        flares = len(weights)
        count = min(int(count), max(settings.max_count - len(self), 0))
        if count <= 0 or flares == 0 or not np.any(np.asarray(weights) > 0):
            return
        time_scale = np.sqrt(scale)
        p = np.asarray(weights, float) / float(np.sum(weights))
        rows = rng.choice(flares, size=count, p=p)
        along = np.minimum((rng.random(count) * np.maximum(lengths[rows], 1)).astype(np.int64), chains.shape[1] - 1)
        kick = rng.normal(0.0, settings.kick * time_scale / np.sqrt(3.0), (count, 3))
        new = {
            "position": np.asarray(chains[rows, along], float),
            "velocity": np.asarray(chain_velocities[rows, along], float) + kick,
            "age": np.zeros(count),
            "lifetime": rng.uniform(*settings.lifetime, count) * time_scale,
            "start_temperature": rng.uniform(*settings.temperature, count),
            "size": rng.uniform(*settings.size, count) * scale,
            "rise_time": np.asarray(rise_times, float)[rows] + (along + 1) * chain_step,
            "scale": np.full(count, float(scale)),
        }
        self.append(new)

    def advance(self, dt, field, settings: EmberSettings, obstacles=()):
        """Move the embers through ``field`` (a VelocityField) by the drag equation; age; drop the dead. Each
        ember's drag time, fall speed and cooling time are the settings' at the k of its birth."""
        if len(self) == 0:
            return
        time_scale = self.time_scale()
        drag_time = settings.drag_time * time_scale
        # The air where the ember is, as old as it is half-way through the step (the plume's rise changes fast
        # while the ember is young: this keeps the step's error second order in time).
        half = 0.5 * dt
        buoyancy = np.exp(-(self.age + half) / (settings.cooling_time * time_scale))
        air = field.velocity(
            self.position, self.rise_time + half, include_vortex_particles=True, buoyancy_scale=buoyancy
        )
        air -= (settings.fall_speed * time_scale)[:, None] * field.up  # falling along the scene's gravity
        decay = np.exp(-dt / drag_time)
        slip = self.velocity - air
        moved = self.position + air * dt + slip * (drag_time * (1.0 - decay))[:, None]
        self.velocity = air + slip * decay[:, None]
        if obstacles:
            stopped = constrain_all(obstacles, self.position, moved)
            hit = np.any(stopped != moved, axis=1)
            self.velocity[hit] = (stopped[hit] - self.position[hit]) / dt  # sliding along the surface
            moved = stopped
        self.position = moved
        self.age += dt
        self.rise_time += dt
        alive = (
            (self.age < self.lifetime)
            & np.all(np.isfinite(self.position), axis=1)
            & np.all(np.isfinite(self.velocity), axis=1)
        )
        self.keep(alive)


@dataclass
class EmberFrame:
    """The embers of one frame, as the files hold them (metres, m/s, seconds, Kelvin; world space)."""

    positions: np.ndarray  # (N, 3)
    velocities: np.ndarray  # (N, 3)
    ages: np.ndarray  # (N,)
    temperatures: np.ndarray  # (N,)
    sizes: np.ndarray  # (N,) radius

    def __len__(self):
        return self.positions.shape[0]

    @classmethod
    def of(cls, embers: Embers, settings: EmberSettings) -> EmberFrame:
        return cls(
            embers.position.copy(),
            embers.velocity.copy(),
            embers.age.copy(),
            ember_temperature(embers.age, embers.start_temperature, settings.cooling_time * embers.time_scale()),
            embers.size.copy(),
        )

    @classmethod
    def empty(cls) -> EmberFrame:
        return cls(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0), np.zeros(0))
