"""The velocity field, evaluated only at the points that need it (paper §3.3).

v(x, τ, t) = buoyancy(τ) + wind + Σ flow elements (sources, sinks, vortices, vortex particles)
             + Perlin turbulence(x, t) + Blender's force fields (force_fields.py, Drag last)
then deflected near obstacles (obstacles.py).

τ is the "rise time" of the gas at x: how long it has been rising since it left the burning surface.
The fire's own terms (buoyancy, turbulence, vortex particles, puffing rings) have their part along up
multiplied by FieldSettings.rise_stretch (Heskestad's flame heights, fire_size.py); the scene's wind,
primitives and fields are never stretched.
Buoyancy acts along FieldSettings.up, against the scene's gravity (gravity.py scales it to its strength).
Buoyancy is an acceleration, so the buoyant speed grows with τ until drag balances it at a terminal speed:
    w(τ) = sign(a) · V · (1 − exp(−|a|·τ / V))        (a = buoyancy, V = buoyancy_max_speed)
which is a·τ for small τ, as a constant acceleration gives, and odd in a: heavy gas (a < 0) sinks towards
−V exactly as light gas rises towards V (|w| < V for every a and τ).

Flow elements (Wejchert & Haumann 1991), each with centre c, power P, radius of influence R; d = |x − c|:
- source / sink: radial speed ±P·(1 − d/R) for d < R, zero beyond (linear in the distance);
- vortex with unit axis a, core radius r_c and falloff λ; r = distance from the axis:
  tangential speed P·(r/r_c) inside the core (linear, solid rotation), P·exp(−(r − r_c)/λ) outside it
  (exponential), times fade(d) = clamp((R − d)/W, 0, 1) with the fade width W = max(R − r_c, R/4). In the
  vortex's plane d = r, so the profile fades linearly to zero at R; off the plane it fades sooner, and it is
  zero outside the sphere of radius R. The fade starts at the core's edge, or R/4 before R when the core is
  wider than 3R/4: so even a core filling the whole radius (r_c = R) falls continuously to zero at R.
- ring vortex (puffing, core/puffing.py) with centre c, unit axis a, ring radius R_ring: a vortex whose core
  is the circle of radius R_ring round the axis. In the meridional plane through x, with m the offset from
  the nearest point of that circle (s = |m|), the gas turns round the circle: speed P·shape(s)·fade(s) as a
  vortex's (core radius r_c, falloff λ, zero at ``reach`` from the circle), direction t × m / s with t the
  circle's tangent (a × radial). P > 0 is a rising smoke ring: up through the middle, down outside, drawing
  gas in below the ring and throwing it out above it. ``reach`` < R_ring keeps it off the axis.
Everything is continuous, so chains never kink at an element's edge.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .force_fields import ForceFieldSet
from .noise import PerlinNoise, turbulence
from .obstacles import deflect_all
from .settings import FieldSettings

_TINY = 1e-12


def buoyant_speed(rise_time, acceleration: float, max_speed: float):
    """Upward speed of gas that has risen for ``rise_time`` seconds, m/s."""
    rise_time = np.asarray(rise_time, dtype=float)
    return np.copysign(max_speed, acceleration) * -np.expm1(-abs(acceleration) * rise_time / max_speed)


VORTEX_MIN_FADE = 0.25
"""Narrowest fade of a vortex, as a fraction of its radius of influence (see the module docstring)."""


def vortex_fade_width(radius, core_radius):
    """W = max(R − r_c, R · VORTEX_MIN_FADE): the distance over which a vortex fades to zero at R."""
    return np.maximum(np.asarray(radius, float) - core_radius, VORTEX_MIN_FADE * np.asarray(radius, float))


def vortex_profile(r, power, radius, core_radius, falloff, distance=None):
    """Tangential vortex speed at distance r from the axis (``distance`` from the centre, default r)."""
    distance = r if distance is None else distance
    shape = np.where(r < core_radius, r / core_radius, np.exp(-(r - core_radius) / falloff))
    fade = np.clip((radius - distance) / vortex_fade_width(radius, core_radius), 0.0, 1.0)
    return power * shape * fade


def radial_profile(distance, power, radius):
    """Radial speed of a source (power > 0) or sink (power < 0)."""
    return power * np.maximum(1.0 - distance / radius, 0.0)


@dataclass
class FlowElements:
    """Sources, sinks and vortices as arrays, so user primitives and vortex particles share one evaluation."""

    centres: np.ndarray  # (K, 3)
    axes: np.ndarray  # (K, 3) unit (vortices; ignored by sources and sinks)
    powers: np.ndarray  # (K,) m/s; sinks carry negative power
    radii: np.ndarray  # (K,) radius of influence R
    core_radii: np.ndarray  # (K,) r_c (vortices)
    falloffs: np.ndarray  # (K,) λ (vortices)
    is_vortex: np.ndarray  # (K,) bool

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

    def packed(self) -> np.ndarray:
        """Per-element constants as rows of one (18, K) table, so a single gather serves every pair."""
        table = getattr(self, "_packed", None)
        if table is None:
            v = self.is_vortex.astype(float)
            r, rc = self.radii, self.core_radii
            table = np.vstack(
                [
                    self.centres.T,  # 0-2 centre
                    self.axes.T,  # 3-5 axis
                    self.powers * v,  # 6  vortex power
                    self.powers * (1.0 - v),  # 7  source/sink power
                    r,  # 8  R
                    1.0 / r,  # 9  1/R
                    rc,  # 10 r_c
                    1.0 / rc,  # 11 1/r_c
                    1.0 / self.falloffs,  # 12 1/λ
                    1.0 / vortex_fade_width(r, rc),  # 13 1/W (fade width)
                    r * r - np.einsum("ij,ij->i", self.centres, self.centres),  # 14 R² − |c|² (culling)
                    2.0 * self.centres.T,  # 15-17 2c (culling)
                ]
            )
            self._packed = table
        return table


def element_velocity(points, elements: FlowElements):
    """Velocity induced by all flow elements at (N, 3) points.

    Only point–element pairs closer than R are evaluated (found with one matrix product); outside R every
    element's velocity is exactly zero, so this equals the sum over all elements.
    """
    points = np.asarray(points, dtype=float)
    n = points.shape[0]
    out = np.zeros((n, 3))
    k = len(elements)
    if n == 0 or k == 0:
        return out
    table = elements.packed()
    # |x − c|² < R²  ⟺  2x·c + (R² − |c|²) > |x|²   (flat indices: 2D np.nonzero is much slower)
    score = points @ table[15:18]
    score += table[14]
    flat = np.flatnonzero(score > np.einsum("ij,ij->i", points, points)[:, None])
    if flat.size == 0:
        return out
    pi, ei = np.divmod(flat, k)
    e = np.take(table[:14], ei, axis=1)  # (14, m): every constant of every pair
    o = np.take(points.T, pi, axis=1)
    o -= e[0:3]  # (3, m) offsets from the centres
    d2 = np.einsum("ij,ij->j", o, o)
    d = np.sqrt(d2)
    along = np.einsum("ij,ij->j", o, e[3:6])
    r = np.sqrt(np.maximum(d2 - along * along, 0.0))
    # Vortex: P·shape(r)·fade(d)/r, shape = r/r_c in the core, exp(−(r − r_c)/λ) outside.
    shape = np.where(r < e[10], r * e[11], np.exp((e[10] - r) * e[12]))
    fade = np.clip((e[8] - d) * e[13], 0.0, 1.0)
    tangential = e[6] * shape * fade / np.maximum(r, _TINY)
    # Source/sink: P·(1 − d/R)/d along the offset.
    radial = e[7] * np.maximum(1.0 - d * e[9], 0.0) / np.maximum(d, _TINY)
    # v = o·radial + (axis × o)·tangential, the cross product written out.
    ox, oy, oz = o
    ax, ay, az = e[3], e[4], e[5]
    out[:, 0] = np.bincount(pi, weights=ox * radial + (ay * oz - az * oy) * tangential, minlength=n)
    out[:, 1] = np.bincount(pi, weights=oy * radial + (az * ox - ax * oz) * tangential, minlength=n)
    out[:, 2] = np.bincount(pi, weights=oz * radial + (ax * oy - ay * ox) * tangential, minlength=n)
    return out


@dataclass
class RingVortices:
    """Ring vortices as arrays (puffing rings): the flow element kind that pinches a flame."""

    centres: np.ndarray  # (K, 3)
    axes: np.ndarray  # (K, 3) unit
    ring_radii: np.ndarray  # (K,) R_ring
    powers: np.ndarray  # (K,) m/s at the core's edge; > 0 rises (up through the middle)
    core_radii: np.ndarray  # (K,) r_c
    falloffs: np.ndarray  # (K,) λ
    reaches: np.ndarray  # (K,) distance from the core circle where the swirl is zero, < R_ring

    @classmethod
    def empty(cls) -> RingVortices:
        z = np.zeros(0)
        return cls(np.zeros((0, 3)), np.zeros((0, 3)), z, z, z, z, z)

    def __len__(self):
        return self.centres.shape[0]

    def packed(self) -> tuple:
        """Per-ring constants made once for the field's evaluations of a step: (2c (3, K), bound² − |c|² (K,),
        a (6, K) table of R_ring, P, reach, r_c, λ and the fade width W, so one gather serves every pair)."""
        packed = getattr(self, "_packed", None)
        if packed is None:
            c = self.centres
            bound = self.ring_radii + self.reaches
            per_ring = np.vstack(
                [
                    self.ring_radii,
                    self.powers,
                    self.reaches,
                    self.core_radii,
                    self.falloffs,
                    vortex_fade_width(self.reaches, self.core_radii),
                ]
            )
            packed = self._packed = (2.0 * c.T, bound * bound - np.einsum("ij,ij->i", c, c), per_ring)
        return packed


def ring_velocity(points, rings: RingVortices):
    """Velocity induced by all ring vortices at (N, 3) points (zero farther than ``reach`` from a ring's
    core circle; only pairs inside a ring's bounding sphere are evaluated)."""
    points = np.asarray(points, dtype=float)
    n = points.shape[0]
    out = np.zeros((n, 3))
    if n == 0 or len(rings) == 0:
        return out
    twice_centres, culling, per_ring = rings.packed()
    # |x − c|² < bound²  ⟺  2x·c + (bound² − |c|²) > |x|²
    score = points @ twice_centres
    score += culling
    pi, ei = np.nonzero(score > np.einsum("ij,ij->i", points, points)[:, None])
    if pi.size == 0:
        return out
    o = points[pi] - rings.centres[ei]
    axis = rings.axes[ei]
    ring_radius, power, reach, core_radius, falloff, fade_width = np.take(per_ring, ei, axis=1)
    height = np.einsum("ij,ij->i", o, axis)
    radial = o - height[:, None] * axis
    rho = np.sqrt(np.einsum("ij,ij->i", radial, radial))
    unit_radial = radial / np.maximum(rho, _TINY)[:, None]
    d_rho = rho - ring_radius
    s = np.sqrt(d_rho * d_rho + height * height)
    # vortex_profile(s, power, reach, core_radius, falloff) with its fade width made once per ring.
    shape = np.where(s < core_radius, s / core_radius, np.exp(-(s - core_radius) / falloff))
    speed = power * shape * np.clip((reach - s) / fade_width, 0.0, 1.0)
    # t × m with t = a × ê_ρ and m = Δρ ê_ρ + h a:  −Δρ a + h ê_ρ.
    per_s = speed / np.maximum(s, _TINY)
    v = (height * per_s)[:, None] * unit_radial - (d_rho * per_s)[:, None] * axis
    for axis_index in range(3):
        out[:, axis_index] = np.bincount(pi, weights=v[:, axis_index], minlength=n)
    return out


def air_velocity(settings: FieldSettings, points, noise: PerlinNoise) -> np.ndarray:
    """m/s of the air at ``points`` (N, 3): the wind and Blender's force fields, the air that carries and
    disturbs a fire (not its own buoyancy, turbulence or swirls)."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    air = np.broadcast_to(np.asarray(settings.wind, dtype=float), points.shape).copy()
    if settings.force_fields:
        fields = ForceFieldSet(settings.force_fields, settings.field_weights, settings.force_response_time, noise)
        air = fields.velocity(points, air)
    return air


def draught_speed(settings: FieldSettings, fire, noise: PerlinNoise) -> float:
    """m/s of draught across a fire: the speed of the air (``air_velocity``) at its footprint's centre
    (``fire``, a fire_size.Footprint)."""
    return float(np.linalg.norm(air_velocity(settings, [fire.centre], noise)[0]))


class VelocityField:
    """The field of one step: settings, time, vortex particles and puffing rings fixed; evaluated at any
    points."""

    def __init__(
        self,
        settings: FieldSettings,
        noise: PerlinNoise,
        time: float,
        vortex_particles: FlowElements | None = None,
        rings: RingVortices | None = None,
        obstacles=(),
    ):
        self.settings = settings
        self.noise = noise
        self.time = time
        self.wind = np.asarray(settings.wind, dtype=float)
        self.up = np.asarray(settings.up, dtype=float)
        self._up_is_z = settings.up == (0.0, 0.0, 1.0)
        self.primitives = FlowElements.from_primitives(settings.primitives)
        self.vortex_particles = vortex_particles if vortex_particles is not None else FlowElements.empty()
        self._all_elements = self.primitives.concatenate(self.vortex_particles)
        self.rings = rings if rings is not None else RingVortices.empty()
        # Blender's force fields (force_fields.py) and obstacles (obstacles.py) act after the terms above.
        self.force_fields = ForceFieldSet(
            settings.force_fields, settings.field_weights, settings.force_response_time, noise
        )
        self.obstacles = tuple(obstacles)

    def velocity(self, points, rise_time, *, include_vortex_particles: bool = True, buoyancy_scale=None):
        """Field velocity at (N, 3) points whose gas has risen for ``rise_time`` (N,) seconds; ``buoyancy_scale``
        (N,) scales each point's buoyant rise (cooling smoke rises less).

        ``include_vortex_particles=False`` leaves out the vortex particles and the puffing rings: the field
        that carries them."""
        points = np.asarray(points, dtype=float)
        s = self.settings
        v = turbulence(self.noise, points, self.time, s.noise_amplitude, s.noise_scale, s.noise_rate, s.noise_octaves)
        v += self.wind
        if s.buoyancy != 0.0:
            rise = buoyant_speed(rise_time, s.buoyancy, s.buoyancy_max_speed)
            if buoyancy_scale is not None:
                rise = rise * buoyancy_scale
            if self._up_is_z:
                v[:, 2] += rise
            else:  # against the scene's gravity (gravity.py)
                v += rise[:, None] * self.up
        stretch = s.rise_stretch
        if stretch != 1.0:  # the fire's own motion (not the scene's wind, primitives, fields) stretched along up
            if include_vortex_particles:
                if len(self.vortex_particles):
                    v += element_velocity(points, self.vortex_particles)
                if len(self.rings):
                    v += ring_velocity(points, self.rings)
            v -= self.wind
            v += (stretch - 1.0) * (v @ self.up)[:, None] * self.up
            v += self.wind
            if len(self.primitives):
                v += element_velocity(points, self.primitives)
        else:
            elements = self._all_elements if include_vortex_particles else self.primitives
            if len(elements):
                v += element_velocity(points, elements)
            if include_vortex_particles and len(self.rings):
                v += ring_velocity(points, self.rings)
        if len(self.force_fields):
            v = self.force_fields.velocity(points, v)
        if self.obstacles:
            v = deflect_all(self.obstacles, points, v)
            # What each obstacle found at these points, for the simulation's chain steps from them.
            self.obstacle_samples = [o.last_sample for o in self.obstacles]
        return v
