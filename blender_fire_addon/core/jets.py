"""Jets: gas that leaves an emitter with a velocity of its own (Mantaflow's Initial Velocity) — along the
surface's normal, a share of the emitter's own motion, and a set vector — then follows the air.

Each glimmer carries its jet (``Glimmers.jet_velocity``, world m/s): an attached glimmer's is its anchor's,
read again every step (a turning emitter turns its jet, an animated speed changes it); a flare keeps the jet it
left with, fading over the flare drag time as it forgets the emitter's motion. Along a chain the gas of age a
moves at the air's velocity plus jet · exp(−a / flare drag time), so a jet pointed sideways carries the flames
sideways at its speed near the surface, and buoyancy turns them upward once it has faded: a jet pointing down
still burns upward at its end.

A jet's speeds are the artist's, in metres per second, not scaled with the fire's size (a gas burner's jet is
as fast whatever the ring's size); the fade time is the flare drag time, which is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .validation import FireSettingsError, check_number

MAX_JET_SPEED = 1e4
"""m/s: a jet faster than this is a mistake (a blowtorch's gas leaves at tens of m/s)."""


@dataclass(frozen=True)
class Jet:
    """An emitter's jet: ``normal_speed`` m/s along the surface normal (surfaces only), ``motion_factor`` times
    the emitter's own velocity where the glimmer is born, and ``velocity`` (3,) m/s in world space."""

    normal_speed: float = 0.0
    motion_factor: float = 0.0
    velocity: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        check_number("jet normal_speed", self.normal_speed, low=-MAX_JET_SPEED, high=MAX_JET_SPEED)
        check_number("jet motion_factor", self.motion_factor, low=-100, high=100)
        velocity = tuple(float(v) for v in np.asarray(self.velocity, dtype=float).reshape(-1))
        if len(velocity) != 3:
            raise FireSettingsError(f"a jet's velocity needs 3 components, got {len(velocity)}")
        for v in velocity:
            check_number("jet velocity", v, low=-MAX_JET_SPEED, high=MAX_JET_SPEED)
        object.__setattr__(self, "velocity", velocity)

    @property
    def still(self) -> bool:
        """True when it adds nothing."""
        return self.normal_speed == 0 and self.motion_factor == 0 and not any(self.velocity)


def set_jet(source, jet: Jet | None):
    """Give ``source`` its jet (None or a still jet: none). A volume has no surface normal to blow along."""
    if jet is not None and not isinstance(jet, Jet):
        raise FireSettingsError(f"{source.name}: a jet must be a Jet, got {type(jet).__name__}")
    if jet is not None and jet.normal_speed != 0 and source.kind == "VOLUME":
        raise FireSettingsError(f"{source.name}: a volume source has no surface normal for a jet to follow")
    source.jet = None if jet is None or jet.still else jet


def source_jet(source) -> Jet | None:
    return getattr(source, "jet", None)


def triangle_normals(source, triangles) -> np.ndarray:
    """Unit normals (n, 3) of a surface source's ``triangles`` in world space, by their corners' winding (as
    Blender's face normals)."""
    corners = source.vertices[source.triangles[triangles]]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)


def jet_velocities(source, index, coords) -> np.ndarray:
    """(n, 3) the jet's velocity at anchors (``index``, ``coords``) of ``source`` now; zeros without a jet. A point
    source's normal is outward from each point."""
    out = np.zeros((len(index), 3))
    jet = source_jet(source)
    if jet is None or len(index) == 0:
        return out
    out += np.asarray(jet.velocity)
    if jet.normal_speed and source.kind == "POINTS":  # a point's ball: outward from its centre
        length = np.linalg.norm(coords, axis=1, keepdims=True)
        out += jet.normal_speed * np.divide(coords, length, out=np.zeros_like(coords), where=length > 0)
    elif jet.normal_speed:
        out += jet.normal_speed * triangle_normals(source, index)
    if jet.motion_factor:
        out += jet.motion_factor * source.anchor_velocities(index, coords)
    return out


def refresh_attached(glimmers, sources, attached):
    """The jets of the ``attached`` glimmers (a mask) from their sources now, in place."""
    for i, src in enumerate(sources):
        if source_jet(src) is None:
            continue
        rows = np.flatnonzero(attached & (glimmers.source == i))
        if rows.size:
            glimmers.jet_velocity[rows] = jet_velocities(src, glimmers.anchor_index[rows], glimmers.anchor_coords[rows])


def fade(age, decay_time: float):
    """exp(−age / decay_time): the share of a jet left after ``age`` seconds."""
    return np.exp(-np.asarray(age, dtype=float) / decay_time)
