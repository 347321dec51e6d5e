"""Point sources: fire born on a set of points — a particle system's particles, a point cloud's points, a
mesh's vertices — each a small burning ball (paper §3.2's source, made of many small ones).

The points are handed over every step (``set_points``: positions, velocities, radii and which are alive, in
world metres), all of them, alive or not, in a fixed order where the points keep their identity (a particle
system's particles), so glimmers anchored on a point follow it. A glimmer is born on the surface of an alive
point's ball, chosen by the ball's area (the rate is per m², as on any surface), and carries the point's velocity
(``anchor_velocities``): a moving particle trails fire as a moving mesh does, and its flares keep its motion for
the flare drag time. When a point stops being alive (a particle dies), the glimmers on it let go and burn out
(``dead_anchors``); when the number of points changes (a point cloud whose points have no lasting identity),
every anchor is void (``topology_changed``). Points handed without velocities get them from how far they moved
since the step before, when their number stays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .sources import DEFAULT_GLIMMER_RATE, Emission, SourceGeometry, _EmitterBase
from .validation import FireSettingsError, StateError, state_array


def _points(name, values, count, width, label):
    array = np.asarray(values, dtype=np.float64)
    if width:
        array = array.reshape(-1, width)
    else:
        array = array.reshape(-1)
    if array.shape[0] != count or not np.all(np.isfinite(array)):
        raise FireSettingsError(f"{name} {label} must be {count} finite values, got shape {array.shape}")
    return array


@dataclass
class PointGeometry(SourceGeometry):
    """Where a point source's points are at one step (the scene's hand-over, as ``SourceGeometry`` is a mesh's):
    ``vertices`` (P, 3) world positions; ``velocities`` (P, 3) or None (from their motion); ``radii`` (P,);
    ``alive`` (P,) bool."""

    velocities: np.ndarray | None = None
    radii: np.ndarray | None = None
    alive: np.ndarray | None = None
    fuel: np.ndarray | None = None  # (P,) how much each point burns, or None (all of it)
    propagation: np.ndarray | None = None  # (P,) when each point ignites (× the propagation time), or None

    def arrays(self) -> tuple:
        named = (self.vertices, self.velocities, self.radii, self.alive, self.fuel, self.propagation)
        return tuple(a for a in named if a is not None)

    def move(self, source):
        source.set_points(self.vertices, self.velocities, self.radii, self.alive)
        source.set_point_maps(self.fuel, self.propagation)

    def put(self, source):
        source.place_points(self.vertices, self.velocities, self.radii, self.alive)
        source.set_point_maps(self.fuel, self.propagation)


class PointSource(_EmitterBase):
    """Glimmers born on small balls round points (see the module docstring). Rates are per m² of the alive
    balls' surface (4πr² each)."""

    kind = "POINTS"

    def __init__(
        self,
        positions,
        radii,
        *,
        alive=None,
        velocities=None,
        propagation_time=0.0,
        ignition_time=0.0,
        burn_duration=0.0,
        glimmer_rate=None,
        glimmers_per_step=None,
        name="point source",
    ):
        super().__init__(
            glimmer_rate, glimmers_per_step, DEFAULT_GLIMMER_RATE, propagation_time, ignition_time, burn_duration, name
        )
        self.fuel_map = self.propagation_map = None  # points carry no image maps (describe() asks)
        self.point_fuel = self.point_propagation = None  # per point (set_point_maps)
        self._pending = None
        self.topology_changed = False
        self._adopt(positions, velocities, radii, alive)
        self.lost = np.zeros(len(self.positions), bool)
        self.velocities = np.zeros_like(self.positions) if self.given_velocities is None else self.given_velocities

    # ------------------------------------------------------------------ geometry
    def _adopt(self, positions, velocities, radii, alive):
        positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
        count = len(positions)
        if not np.all(np.isfinite(positions)):
            raise FireSettingsError(f"{self.name} positions must be finite")
        self.positions = positions
        self.given_velocities = None if velocities is None else _points(self.name, velocities, count, 3, "velocities")
        self.radii = np.maximum(_points(self.name, radii, count, 0, "radii"), 0.0)
        self.alive = np.ones(count, bool) if alive is None else np.asarray(alive, bool).reshape(-1)
        if self.alive.shape[0] != count:
            raise FireSettingsError(f"{self.name} alive must be {count} values, got {self.alive.shape[0]}")
        self._areas = np.where(self.alive, 4.0 * np.pi * self.radii**2, 0.0)

    def set_points(self, positions, velocities=None, radii=None, alive=None):
        """The points for the next step (all of them, in their lasting order); ``radii`` None keeps the radii
        (the same number of points only), ``alive`` None: all alive, ``velocities`` None: from their motion."""
        self._pending = (positions, velocities, radii, alive)

    def set_geometry(self, vertices=None, triangles=None, uvs=None, *, transform=None):
        """New positions only (the same method as the mesh sources'; see ``set_points`` for the rest)."""
        if triangles is not None or uvs is not None or transform is not None:
            raise FireSettingsError(f"{self.name}: a point source has positions only")
        if vertices is not None:
            self._pending = (vertices, None, None, None if self._pending is None else self._pending[3])

    def place_points(self, positions, velocities=None, radii=None, alive=None):
        """The points are here now, at rest but for their given velocities."""
        radii = self.radii if radii is None else radii
        self._adopt(positions, velocities, radii, alive)
        self.velocities = np.zeros_like(self.positions) if velocities is None else self.given_velocities
        self.lost = np.zeros(len(self.positions), bool)
        self._pending = None

    def place(self, vertices=None, triangles=None, uvs=None, *, transform=None):
        if vertices is not None:
            self.place_points(vertices, None, None, self.alive if len(vertices) == len(self.alive) else None)

    def geometry(self) -> PointGeometry:
        return PointGeometry(self.positions, velocities=self.given_velocities, radii=self.radii, alive=self.alive)

    def begin_step(self, dt):
        self.topology_changed = False
        self.lost = np.zeros(len(self.positions), bool)
        if self._pending is None:
            self.velocities = np.zeros_like(self.positions) if self.given_velocities is None else self.velocities
            return
        positions, velocities, radii, alive = self._pending
        self._pending = None
        old_positions, old_alive = self.positions, self.alive
        same = np.asarray(positions).size == old_positions.size
        if radii is None:
            if not same:
                raise FireSettingsError(f"{self.name}: new points need their radii")
            radii = self.radii
        if alive is None and same:
            alive = self.alive
        self._adopt(positions, velocities, radii, alive)
        if not same:
            self.topology_changed = True
            self.velocities = np.zeros_like(self.positions) if self.given_velocities is None else self.given_velocities
            self.lost = np.zeros(len(self.positions), bool)
            return
        self.lost = old_alive & ~self.alive
        if self.given_velocities is not None:
            self.velocities = self.given_velocities
        else:
            self.velocities = (self.positions - old_positions) / dt

    def set_point_maps(self, fuel=None, propagation=None):
        """Per-point fuel in [0, 1] (how much each burns: birth probability and mass) and propagation values
        (each ignites at ignition_time + value × propagation_time), e.g. point attributes; None: none. Read
        with the points they belong to (their number is checked when they are sampled)."""
        self.point_fuel = None if fuel is None else np.clip(_points(self.name, fuel, len(fuel), 0, "fuel"), 0, 1)
        self.point_propagation = (
            None if propagation is None else _points(self.name, propagation, len(propagation), 0, "propagation")
        )

    def _point_values(self, values, label, point, default):
        if values is None:
            return default
        if len(values) != len(self.positions):
            raise FireSettingsError(f"{self.name} has {len(values)} {label} values for {len(self.positions)} points")
        return values[point]

    def dead_anchors(self, index) -> np.ndarray:
        """Which anchors (point indices) are on a point that stopped being alive this step."""
        index = np.asarray(index, np.int64)
        return self.lost[index] | ~self.alive[index]

    def world_vertices(self):
        """Opposite corners of the alive points' balls' boxes (of all the points' when none is alive), world
        metres: the fire's footprint is their extent, at least a ball across."""
        rows = self.alive if self.alive.any() else slice(None)
        centres, radii = self.positions[rows], self.radii[rows, None]
        return np.concatenate([centres - radii, centres + radii])

    def measure(self) -> float:
        """The alive balls' surface, m² (what the rate is per)."""
        return float(self._areas.sum())

    def surface_area(self) -> float:
        return self.measure()

    # ------------------------------------------------------------------ sampling
    def sample(self, rng, n, time):
        """``n`` candidates on the alive balls' surfaces, by area; each born with probability its point's fuel ×
        fuel_strength × burning (its point's propagation value delaying the ignition)."""
        if n <= 0 or not self._areas.sum() > 0:
            return Emission.empty()
        cdf = np.cumsum(self._areas)
        point = np.minimum(np.searchsorted(cdf, rng.random(n) * cdf[-1], side="right"), len(cdf) - 1)
        direction = rng.standard_normal((n, 3))
        direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-12)
        offset = direction * self.radii[point, None]
        fuel = self._point_values(self.point_fuel, "fuel", point, np.ones(n))
        propagation = self._point_values(self.point_propagation, "propagation", point, np.zeros(n))
        keep, fuel = self._births(rng, fuel, propagation, time)
        point, offset = point[keep], offset[keep]
        return Emission(self.positions[point] + offset, point.astype(np.int64), offset, fuel[keep])

    def anchor_positions(self, index, coords):
        return self.positions[index] + coords

    def anchor_velocities(self, index, coords):
        return self.velocities[index]

    def describe(self) -> dict:
        """As every source's (``_EmitterBase.describe``), but of the alive points only: where a particle is
        before its birth or after its death is not part of the fire (Blender may place it anew)."""
        content = super().describe()
        alive = self.alive
        for name in ("positions", "velocities", "radii"):
            content[f"state/{name}"] = getattr(self, name)[alive]
        content["state/alive"] = np.flatnonzero(alive)
        for name in ("point_fuel", "point_propagation"):
            values = getattr(self, name)
            if values is not None and len(values) == len(alive):
                content[name] = values[alive]
        return content

    # ------------------------------------------------------------------ state
    def state(self) -> dict:
        return {
            "positions": self.positions,
            "velocities": self.velocities,
            "radii": self.radii,
            "alive": self.alive.astype(np.int8),
        }

    def checked_state(self, state: dict, prefix: str = "") -> dict:
        sizes = {}
        return {
            "positions": state_array(state, f"{prefix}positions", np.float64, ("P", 3), sizes),
            "velocities": state_array(state, f"{prefix}velocities", np.float64, ("P", 3), sizes),
            "radii": state_array(state, f"{prefix}radii", np.float64, ("P",), sizes),
            "alive": state_array(state, f"{prefix}alive", np.int8, ("P",), sizes),
        }

    def anchor_limit(self, checked: dict) -> int:
        """One anchor index per point."""
        return len(checked["positions"])

    def set_state(self, checked: dict):
        self._adopt(checked["positions"], None, checked["radii"], checked["alive"].astype(bool))
        self.velocities = checked["velocities"]
        self.lost = np.zeros(len(self.positions), bool)
        self._pending = None

    def restore(self, state: dict):
        try:
            self.set_state(self.checked_state(state))
        except FireSettingsError as exc:
            raise StateError(str(exc)) from None
