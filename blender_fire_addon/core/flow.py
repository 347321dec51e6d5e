"""The velocity field, evaluated only at the points that need it (paper §3.3).

v(x, τ, t) = buoyancy(τ) + wind + Σ flow elements (sources, sinks, vortices, vortex particles)
             + Perlin turbulence(x, t)

τ is the "rise time" of the gas at x: how long it has been rising since it left the burning surface.
Buoyancy is an acceleration, so the buoyant speed grows with τ until drag balances it at a terminal speed:
    w(τ) = V · (1 − exp(−a·τ / V))        (a = buoyancy, V = buoyancy_max_speed)
which is a·τ for small τ, as a constant acceleration gives.

Flow elements (Wejchert & Haumann 1991), each with centre c, power P, radius of influence R; d = |x − c|:
- source / sink: radial speed ±P·(1 − d/R) for d < R, zero beyond (linear in the distance);
- vortex with unit axis a, core radius r_c and falloff λ; r = distance from the axis:
  tangential speed P·(r/r_c) inside the core (linear, solid rotation), P·exp(−(r − r_c)/λ) outside it
  (exponential), times fade(d) = clamp((R − d)/(R − r_c), 0, 1). In the vortex's plane d = r, so the profile
  fades linearly to zero at R; off the plane it fades sooner, and it is zero outside the sphere of radius R.
Everything is continuous, so chains never kink at an element's edge.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .noise import PerlinNoise, turbulence
from .settings import FieldSettings

_TINY = 1e-12


def buoyant_speed(rise_time, acceleration: float, max_speed: float):
    """Upward speed of gas that has risen for ``rise_time`` seconds, m/s."""
    rise_time = np.asarray(rise_time, dtype=float)
    return max_speed * -np.expm1(-acceleration * rise_time / max_speed)


def vortex_profile(r, power, radius, core_radius, falloff, distance=None):
    """Tangential vortex speed at distance r from the axis (``distance`` from the centre, default r)."""
    distance = r if distance is None else distance
    shape = np.where(r < core_radius, r / core_radius, np.exp(-(r - core_radius) / falloff))
    fade = np.clip((radius - distance) / np.maximum(radius - core_radius, _TINY), 0.0, 1.0)
    return power * shape * fade


def radial_profile(distance, power, radius):
    """Radial speed of a source (power > 0) or sink (power < 0)."""
    return power * np.maximum(1.0 - distance / radius, 0.0)


@dataclass
class FlowElements:
    """Sources, sinks and vortices as arrays, so user primitives and vortex particles share one evaluation."""

    centres: np.ndarray      # (K, 3)
    axes: np.ndarray         # (K, 3) unit (vortices; ignored by sources and sinks)
    powers: np.ndarray       # (K,) m/s; sinks carry negative power
    radii: np.ndarray        # (K,) radius of influence R
    core_radii: np.ndarray   # (K,) r_c (vortices)
    falloffs: np.ndarray     # (K,) λ (vortices)
    is_vortex: np.ndarray    # (K,) bool

    @classmethod
    def empty(cls) -> FlowElements:
        z = np.zeros(0)
        return cls(np.zeros((0, 3)), np.zeros((0, 3)), z, z, z, z, np.zeros(0, bool))

    @classmethod
    def from_primitives(cls, primitives) -> FlowElements:
        if not primitives:
            return cls.empty()
        return cls(
            np.array([p.position for p in primitives], dtype=float),
            np.array([p.axis for p in primitives], dtype=float),
            np.array([-p.power if p.kind == "SINK" else p.power for p in primitives], dtype=float),
            np.array([p.radius for p in primitives], dtype=float),
            np.array([p.core_radius for p in primitives], dtype=float),
            np.array([p.falloff for p in primitives], dtype=float),
            np.array([p.kind == "VORTEX" for p in primitives], dtype=bool),
        )

    def __len__(self):
        return self.centres.shape[0]

    def concatenate(self, other: FlowElements) -> FlowElements:
        names = ("centres", "axes", "powers", "radii", "core_radii", "falloffs", "is_vortex")
        return FlowElements(*(np.concatenate([getattr(self, n), getattr(other, n)]) for n in names))


def element_velocity(points, elements: FlowElements):
    """Velocity induced by all flow elements at (N, 3) points.

    Only point–element pairs closer than R are evaluated (found with one matrix product); outside R every
    element's velocity is exactly zero, so this equals the sum over all elements.
    """
    points = np.asarray(points, dtype=float)
    n = points.shape[0]
    out = np.zeros((n, 3))
    if n == 0 or len(elements) == 0:
        return out
    c = elements.centres
    k = c.shape[0]
    # |x − c|² < R²  ⟺  2x·c + (R² − |c|²) > |x|²   (flat indices: 2D np.nonzero is much slower)
    score = points @ (2.0 * c.T)
    score += elements.radii * elements.radii - (c * c).sum(axis=1)
    flat = np.flatnonzero(score > (points * points).sum(axis=1)[:, None])
    if flat.size == 0:
        return out
    pi, ei = np.divmod(flat, k)
    # Per-pair work on contiguous (3, m) rows.
    ox, oy, oz = np.take(points.T, pi, axis=1) - np.take(c.T, ei, axis=1)
    ax, ay, az = np.take(elements.axes.T, ei, axis=1)
    d2 = ox * ox
    d2 += oy * oy
    d2 += oz * oz
    d = np.sqrt(d2)
    along = ox * ax
    along += oy * ay
    along += oz * az
    r = np.sqrt(np.maximum(d2 - along * along, 0.0))
    power = np.take(elements.powers, ei)
    radius = np.take(elements.radii, ei)
    vortex = np.take(elements.is_vortex, ei)
    tangential = vortex_profile(r, power, radius, np.take(elements.core_radii, ei),
                                np.take(elements.falloffs, ei), d)
    tangential *= vortex
    tangential /= np.maximum(r, _TINY)
    radial = radial_profile(d, power, radius)
    radial *= ~vortex
    radial /= np.maximum(d, _TINY)
    # v = o·radial + (axis × o)·tangential ; axis × o = axis × (radial part of o). Cross product written out.
    out[:, 0] = np.bincount(pi, weights=ox * radial + (ay * oz - az * oy) * tangential, minlength=n)
    out[:, 1] = np.bincount(pi, weights=oy * radial + (az * ox - ax * oz) * tangential, minlength=n)
    out[:, 2] = np.bincount(pi, weights=oz * radial + (ax * oy - ay * ox) * tangential, minlength=n)
    return out


class VelocityField:
    """The field of one step: settings, time and vortex particles fixed; evaluated at any points."""

    def __init__(self, settings: FieldSettings, noise: PerlinNoise, time: float,
                 vortex_particles: FlowElements | None = None):
        self.settings = settings
        self.noise = noise
        self.time = time
        self.wind = np.asarray(settings.wind, dtype=float)
        self.primitives = FlowElements.from_primitives(settings.primitives)
        self.vortex_particles = vortex_particles if vortex_particles is not None else FlowElements.empty()
        self._all_elements = self.primitives.concatenate(self.vortex_particles)

    def velocity(self, points, rise_time, *, include_vortex_particles: bool = True):
        """Field velocity at (N, 3) points whose gas has risen for ``rise_time`` (N,) seconds."""
        points = np.asarray(points, dtype=float)
        s = self.settings
        v = turbulence(self.noise, points, self.time, s.noise_amplitude, s.noise_scale, s.noise_rate,
                       s.noise_octaves).astype(np.float64)
        v += self.wind
        if s.buoyancy != 0.0:
            v[:, 2] += buoyant_speed(rise_time, s.buoyancy, s.buoyancy_max_speed)
        elements = self._all_elements if include_vortex_particles else self.primitives
        if len(elements):
            v += element_velocity(points, elements)
        return v
