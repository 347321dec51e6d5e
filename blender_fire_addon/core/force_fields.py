"""Blender's force fields (Wind, Force, Vortex, Turbulence, Drag) as terms of the fire's velocity field.

Each ``ForceField`` holds the values of one object's ``field`` settings at one step and its world matrix,
so keyframes hold: the caller builds new ones every step. The geometry and falloff follow Blender's
effectors (BKE_effect.h / effect.cc), checked against Blender's own particles (tests/blender):

* o = the object's origin, z = its unit local Z axis; for a point x: v = x − o, h = v·z (height above the
  object's XY plane), r = |v − h z| (distance from its Z axis).
* shape: POINT measures from o (offset v); LINE from the Z axis (offset v − h z); PLANE from the XY plane
  (offset h z) — except a Vortex (POINT or PLANE only), whose PLANE shape measures from the axis. d = |offset|.
* falloff: with ff(q) = 0 if use_max and q > max, 1 if use_min and q < min, else (1 + q − min·use_min)^−power:
  SPHERE ff(d); TUBE ff(|h|)·ff_radial(r); CONE ff(|h|)·ff_radial(angle between v and z, degrees).
  z_direction POSITIVE (NEGATIVE) keeps only h ≥ 0 (h ≤ 0). The engine's per-type weights multiply it
  (Mantaflow's Field Weights: f = weight_all · weight_type · falloff).
* forces per unit mass: Wind s·f·z; Force s·f·offset/d (times d⁻² with Gravitation, softened: see below); Vortex
  of POINT shape s·f·d·unit(z × v); Turbulence s·f·noise(p / size) with p = x (Global) or v + z (the object's
  frame), three octaves of noise in [−1, 1] per axis; Drag −f·(linear_drag·|u| + quadratic_drag)·u for gas
  velocity u (so Blender's "linear" coefficient multiplies the speed squared and its "quadratic" one the speed:
  that is what Blender's particles do, measured in tests/blender; both are clamped to 2, as Blender does).

From force to velocity. The fire's field is a velocity field (chains are traced along it), Blender's fields
are forces. A steady force F acting on the air against a drag of rate 1/T drives it to the velocity T·F,
and Blender has its own name for that drag, ``flow`` ("convert effector force into air flow velocity"):
a field's velocity is T·F with T = 1/flow when flow > 0, else the engine's ``force_response_time``
(1 s by default). A default Wind (flow 1) of strength 5 is thus a 5 m/s wind, the speed Blender's
particles reach in it. Blender's Vortex of PLANE shape already is a velocity law: its force drives a
particle to orbit the axis at ω = s·f rad/s (tangential speed ω r; its centripetal term keeps the orbit
circular), and ``inflow`` (k = flow·f) makes it spiral inwards, slower; the engine uses the velocity of that
steady orbit (vortex_orbit_velocity; measured against Blender's particles in tests/blender). Drag scales the
gas velocity u₀ from every other term to the speed s where the gas, pulled towards u₀ at rate 1/T
(T = force_response_time: Blender gives Drag no flow), is held by the drag: T·(A s² + B s) = |u₀| − s
(A, B the drag's speed² and speed coefficients times f). ``flow`` must be ≥ 0 here: a negative one would
accelerate the air without bound.

Bounded near the centre. Every kind but one is bounded by its strength where it acts (Wind, Force, Turbulence:
|s|·T per axis; a Vortex by |s|·T·d or its orbit ω·r, zero on its axis; Drag only slows). Blender's Gravitation
is not: s/d² grows without end towards the centre (Blender sets it to 0 only within 1e-7), and a chain traced
in explicit Euler steps through such an attractor is flung kilometres away. So here Gravitation is the field
of a uniform ball of radius r_c instead of a point, s·d/r_c³ inside it (zero at the centre, continuous at
r_c) and exactly Blender's s/d² outside: r_c is the field's Min Distance when that is on (and not 0), else
GRAVITATION_CORE_RADIUS; the field's speed is then at most |s|·T/r_c². (Measured: strength −5 at 0.6 m above
a 1 m fire, a point attractor flung gas at 5.7·10³ m/s, 440 m off within 2 s; with the 0.5 m ball, at most
21.5 m/s and 2 m.)

Not modelled: Blender's per-evaluation strength ``noise`` (white noise would make chains jagged), the
SURFACE and POINTS shapes, absorption by collision objects, texture, magnetic, harmonic, charge,
Lennard-Jones, boid, guide and fluid-flow fields.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .noise import PerlinNoise
from .validation import FireSettingsError, check_choice, check_number

FORCE_FIELD_KINDS = ("WIND", "FORCE", "VORTEX", "TURBULENCE", "DRAG")
FIELD_SHAPES = ("POINT", "LINE", "PLANE")
FALLOFF_TYPES = ("SPHERE", "TUBE", "CONE")
Z_DIRECTIONS = ("BOTH", "POSITIVE", "NEGATIVE")
TURBULENCE_OCTAVES = 3  # Blender's turbulence field: octaves 0, 1, 2 (amplitudes 1, ½, ¼, normalised)
DRAG_CLAMP = 2.0  # Blender clamps both drag coefficients to 2
GRAVITATION_CORE_RADIUS = 0.5
"""Metres: a Gravitation Force is the field of a ball of this radius (or of its Min Distance) inside it (module
docstring): the chains' Euler steps through it stay short, instead of flinging the gas away from a point."""
_IDENTITY = ((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))
_TINY = 1e-12
_NOISE_OFFSET = np.array([101.37, -57.13, 211.71])


def _set(obj, name, value):
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class ForceField:
    """One Blender force field at one step: its ``object.field`` values and ``matrix_world``.

    ``shape`` and ``flow`` default to Blender's defaults for the kind (PLANE for Wind and Vortex, else
    POINT; flow 1 for Wind, else 0). The names are Blender's (``inflow`` is Blender's name for a Vortex's
    flow). Lengths in metres, strengths in Blender's units (m/s² per unit mass).
    """

    kind: str
    transform: tuple = _IDENTITY
    """4×4 object → world matrix (rows), as Blender's ``matrix_world``."""
    strength: float = 1.0
    shape: str | None = None
    flow: float | None = None
    falloff_type: str = "SPHERE"
    falloff_power: float = 0.0
    use_min_distance: bool = False
    distance_min: float = 0.0
    use_max_distance: bool = False
    distance_max: float = 0.0
    use_radial_min: bool = False
    radial_min: float = 0.0
    use_radial_max: bool = False
    radial_max: float = 0.0
    radial_falloff: float = 0.0
    z_direction: str = "BOTH"
    use_gravity_falloff: bool = False
    """Force: strength times 1/distance² (Blender's Gravitation)."""
    size: float = 0.0
    """Turbulence: size of the noise features, metres (0 means 1, as in Blender)."""
    use_global_coords: bool = False
    """Turbulence: noise in world coordinates instead of moving with the object."""
    linear_drag: float = 1.0
    """Drag: Blender's Linear (which its particles apply times the speed squared)."""
    quadratic_drag: float = 1.0
    """Drag: Blender's Quadratic (applied times the speed)."""

    def __post_init__(self):
        check_choice("force field kind", self.kind, FORCE_FIELD_KINDS)
        name = f"{self.kind.lower()} field"
        _set(self, "transform", _check_matrix(f"{name} transform", self.transform))
        shape = self.shape if self.shape is not None else ("PLANE" if self.kind in ("WIND", "VORTEX") else "POINT")
        _set(
            self,
            "shape",
            check_choice(f"{name} shape", shape, ("POINT", "PLANE") if self.kind == "VORTEX" else FIELD_SHAPES),
        )
        flow = self.flow if self.flow is not None else (1.0 if self.kind == "WIND" else 0.0)
        _set(self, "flow", check_number(f"{name} flow", flow, low=0, high=1e6))
        _set(self, "strength", check_number(f"{name} strength", self.strength, low=-1e6, high=1e6))
        check_choice(f"{name} falloff_type", self.falloff_type, FALLOFF_TYPES)
        check_choice(f"{name} z_direction", self.z_direction, Z_DIRECTIONS)
        for attr, high in (
            ("falloff_power", 10),
            ("radial_falloff", 10),
            ("distance_min", 1e6),
            ("distance_max", 1e6),
            ("radial_min", 1e6),
            ("radial_max", 1e6),
            ("size", 1e6),
        ):
            _set(self, attr, check_number(f"{name} {attr}", getattr(self, attr), low=0, high=high))
        # Blender stores Linear drag in the strength, so any field may carry a negative one; a Drag only
        # ever slows the gas (negative coefficients act as none).
        for attr in ("linear_drag", "quadratic_drag"):
            _set(self, attr, check_number(f"{name} {attr}", getattr(self, attr), low=-1e6, high=1e6))
        for attr in (
            "use_min_distance",
            "use_max_distance",
            "use_radial_min",
            "use_radial_max",
            "use_gravity_falloff",
            "use_global_coords",
        ):
            _set(self, attr, bool(getattr(self, attr)))

    @property
    def matrix(self) -> np.ndarray:
        return np.array(self.transform, dtype=float)


def _check_matrix(name, value):
    try:
        m = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise FireSettingsError(f"{name} must be a 4×4 matrix of finite numbers, got {value!r}") from None
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise FireSettingsError(f"{name} must be a 4×4 matrix of finite numbers, got shape {m.shape}")
    return tuple(tuple(float(v) for v in row) for row in m)


@dataclass(frozen=True)
class FieldWeights:
    """How much each kind of force field acts on the fire (Mantaflow's Field Weights panel)."""

    all: float = 1.0
    wind: float = 1.0
    force: float = 1.0
    vortex: float = 1.0
    turbulence: float = 1.0
    drag: float = 1.0

    def __post_init__(self):
        for attr in ("all", "wind", "force", "vortex", "turbulence", "drag"):
            _set(self, attr, check_number(f"field weight {attr}", getattr(self, attr), low=-200, high=200))

    def of(self, kind: str) -> float:
        return self.all * getattr(self, kind.lower())


def _falloff(q, use_min, lo, use_max, hi, power):
    """Blender's falloff of a distance-like q: 0 beyond max, 1 inside min, else (1 + q − min)^−power."""
    out = np.power(1.0 + q - (lo if use_min else 0.0), -power) if power != 0 else np.ones_like(q)
    if use_min:
        out = np.where(q < lo, 1.0, out)
    if use_max:
        out = np.where(q > hi, 0.0, out)
    return out


class _Evaluated:
    """One field's geometry at a set of points (the quantities every kind's formula uses)."""

    def __init__(self, field: ForceField, points):
        m = field.matrix
        self.origin = m[:3, 3]
        z = m[:3, 2]
        norm = float(np.linalg.norm(z))
        self.z = z / norm if norm > _TINY else np.array([0.0, 0.0, 1.0])
        self.v = points - self.origin
        self.height = self.v @ self.z
        self.radial = self.v - self.height[:, None] * self.z
        if field.shape == "POINT":
            self.offset = self.v
        elif field.shape == "LINE" or field.kind == "VORTEX":  # a PLANE vortex spins about its axis
            self.offset = self.radial
        else:
            self.offset = self.height[:, None] * self.z
        self.distance = np.sqrt(np.einsum("ij,ij->i", self.offset, self.offset))


def field_falloff(field: ForceField, geometry: _Evaluated):
    """Blender's falloff of one field at the points (weights not included)."""
    f = field
    if f.falloff_type == "SPHERE":
        out = _falloff(
            geometry.distance, f.use_min_distance, f.distance_min, f.use_max_distance, f.distance_max, f.falloff_power
        )
    else:
        along = np.abs(geometry.height)
        out = _falloff(along, f.use_min_distance, f.distance_min, f.use_max_distance, f.distance_max, f.falloff_power)
        if f.falloff_type == "TUBE":
            radial = np.sqrt(np.einsum("ij,ij->i", geometry.radial, geometry.radial))
        else:
            length = np.sqrt(np.einsum("ij,ij->i", geometry.v, geometry.v))
            cosine = np.divide(geometry.height, length, out=np.ones_like(length), where=length > _TINY)
            radial = np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))
        out = out * _falloff(radial, f.use_radial_min, f.radial_min, f.use_radial_max, f.radial_max, f.radial_falloff)
    if f.z_direction == "POSITIVE":
        out = np.where(geometry.height < 0, 0.0, out)
    elif f.z_direction == "NEGATIVE":
        out = np.where(geometry.height > 0, 0.0, out)
    return out


def _unit(vectors):
    norm = np.sqrt(np.einsum("ij,ij->i", vectors, vectors))
    return vectors / np.maximum(norm, _TINY)[:, None], norm


def field_force(field: ForceField, geometry: _Evaluated, falloff, noise: PerlinNoise | None = None):
    """Blender's force per unit mass (N, 3) of a Wind, Force, POINT Vortex or Turbulence field."""
    s = field.strength * falloff
    if field.kind == "WIND":
        return s[:, None] * geometry.z
    if field.kind == "FORCE":
        unit, d = _unit(geometry.offset)
        if field.use_gravity_falloff:  # s/d² outside the core ball, s·d/r_c³ inside (module docstring)
            s = s * d / np.maximum(d, gravitation_core_radius(field)) ** 3
        return s[:, None] * unit
    if field.kind == "VORTEX":
        unit, _ = _unit(np.cross(geometry.z, geometry.offset))
        return (s * geometry.distance)[:, None] * unit
    if field.kind == "TURBULENCE":
        coords = geometry.v + geometry.origin if field.use_global_coords else geometry.v + geometry.z
        size = field.size if field.size > 0 else 1.0
        # Read far from where the fire's own turbulence reads the same noise, so the two do not correlate; no
        # repeat every 256 sizes, and the table's own noise within 128 of them of the field (noise.py).
        values = noise.vector_of_coordinates(
            (coords / size + _NOISE_OFFSET).T, TURBULENCE_OCTAVES, period_centre=_NOISE_OFFSET
        ).T
        return s[:, None] * values
    raise FireSettingsError(f"{field.kind} fields have no force of this form")


def gravitation_core_radius(field: ForceField) -> float:
    """r_c of a Gravitation Force: its Min Distance when on (and not 0), else GRAVITATION_CORE_RADIUS."""
    return field.distance_min if field.use_min_distance and field.distance_min > 0 else GRAVITATION_CORE_RADIUS


def vortex_orbit_velocity(geometry: _Evaluated, omega, inflow):
    """Velocity of Blender's PLANE Vortex: the steady orbit of its force law (module docstring).

    Blender's force per unit mass is ω (z × v) − ω² r⃗ − (1 + k) u for gas velocity u, with ω = s·f and
    inflow k = flow·f (r⃗ the offset from the axis). A gas element settles on the spiral r ∝ exp(−λt),
    angle rate Ω, with Ω = ω / u and λ = (1 + k − u) / 2, where u² = U solves U² + (4ω² − (1 + k)²) U − 4ω² = 0:
    tangential speed Ω r, radial −λ r. Without inflow (k = 0) u = 1: a circular orbit at ω (no drift).
    """
    damping = 1.0 + inflow
    b = damping * damping - 4.0 * omega * omega
    u = np.sqrt(0.5 * (b + np.sqrt(b * b + 16.0 * omega * omega)))
    spin = omega / u
    drift = 0.5 * (damping - u)
    return spin[:, None] * np.cross(geometry.z, geometry.v) - drift[:, None] * geometry.radial


def drag_factor(speed, speed2_coefficient, speed_coefficient, response_time: float):
    """|u| / |u₀| of gas pulled towards u₀ (speed ``speed``) at rate 1/T and held by a drag of
    deceleration A·s² + B·s: the root of T·A s² + (1 + T·B) s − |u₀| = 0, over |u₀|."""
    a = response_time * speed2_coefficient
    b = 1.0 + response_time * speed_coefficient
    return 2.0 / (b + np.sqrt(b * b + 4.0 * a * speed))


class ForceFieldSet:
    """The force fields of one step, evaluated at any points (VelocityField adds them to its other terms)."""

    def __init__(self, fields, weights: FieldWeights, response_time: float, noise: PerlinNoise):
        self.fields = tuple(fields)
        self.weights = weights
        self.response_time = response_time
        self.noise = noise
        self.movers = tuple(f for f in self.fields if f.kind != "DRAG" and weights.of(f.kind) != 0)
        self.drags = tuple(f for f in self.fields if f.kind == "DRAG" and weights.of("DRAG") != 0)
        # A field whose falloff is 1 everywhere and whose force does not depend on the place (a plain Wind)
        # is one constant velocity.
        self.constant = np.zeros(3)
        varying = []
        for f in self.movers:
            if (
                f.kind == "WIND"
                and f.falloff_type == "SPHERE"
                and f.falloff_power == 0
                and not (f.use_max_distance or f.use_min_distance)
                and f.z_direction == "BOTH"
            ):
                geometry_z = f.matrix[:3, 2]
                norm = float(np.linalg.norm(geometry_z))
                z = geometry_z / norm if norm > _TINY else np.array([0.0, 0.0, 1.0])
                self.constant += self._time(f) * weights.of(f.kind) * f.strength * z
            else:
                varying.append(f)
        self.varying = tuple(varying)

    def __len__(self):
        return len(self.fields)

    def _time(self, field: ForceField) -> float:
        return 1.0 / field.flow if field.flow > 0 else self.response_time

    def velocity(self, points, base):
        """``base`` (N, 3), the gas velocity from every other term, plus the fields' velocities, then drag."""
        points = np.asarray(points, dtype=float)
        v = base + self.constant if self.constant.any() else base
        for f in self.varying:
            geometry = _Evaluated(f, points)
            falloff = self.weights.of(f.kind) * field_falloff(f, geometry)
            if f.kind == "VORTEX" and f.shape != "POINT":
                v = v + vortex_orbit_velocity(geometry, f.strength * falloff, f.flow * falloff)
            else:
                v = v + self._time(f) * field_force(f, geometry, falloff, self.noise)
        if self.drags:
            speed2_coefficient = np.zeros(points.shape[0])
            speed_coefficient = np.zeros(points.shape[0])
            w = self.weights.of("DRAG")
            for f in self.drags:
                falloff = w * field_falloff(f, _Evaluated(f, points))
                speed2_coefficient += falloff * min(f.linear_drag, DRAG_CLAMP)
                speed_coefficient += falloff * min(f.quadratic_drag, DRAG_CLAMP)
            # A negative weight would make drag push: it only ever slows the gas.
            np.maximum(speed2_coefficient, 0.0, out=speed2_coefficient)
            np.maximum(speed_coefficient, 0.0, out=speed_coefficient)
            speed = np.sqrt(np.einsum("ij,ij->i", v, v))
            v = v * drag_factor(speed, speed2_coefficient, speed_coefficient, self.response_time)[:, None]
        return v
