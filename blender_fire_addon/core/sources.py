"""Fire sources (paper §3.2): where and when glimmers are born.

A surface source is any triangle mesh; a volume source is the inside of a closed mesh. Both may move and
deform between steps: the caller updates the geometry before each step with ``set_geometry`` (the same
method for both kinds: new mesh vertices, a new mesh → world transform, or both) and the source derives
the velocity of every point from the change, for the paper's virtual-movement wind.

Attached glimmers keep an *anchor* on their source (a triangle and barycentric coordinates, or a point in
the volume's local space tied to its nearest vertex), so they follow the source wherever it goes.

Where glimmers are born is exact: ``sample(rng, n, time)`` draws ``n`` candidate points distributed as
area × (linearly interpolated) vertex weight on a surface, uniformly inside a volume. Then the fuel decides
how much of what is asked burns: each candidate is born with probability fuel × fuel_strength × burning
(the fuel map's value there, the source's animatable strength, and whether it has ignited and not burnt
out). A fuel of 0.5 everywhere halves the births and the mass, as the paper's "fuel scales the emission
probability" says; the vertex weights only say *where*, never *how many*.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .maps import as_image_map, as_volume_map
from .validation import (
    FireSettingsError,
    MeshError,
    NoInsideError,
    StateError,
    check_mesh,
    check_number,
    check_range,
    state_array,
)
from .vertex_maps import VertexMaps


@dataclass
class Emission:
    """Glimmer (or vortex) births of one step from one source."""

    positions: np.ndarray  # (n, 3) world
    anchor_index: np.ndarray  # (n,) triangle index (surface) or 0 (volume)
    anchor_coords: np.ndarray  # (n, 3) barycentric (surface) or local point (volume)
    fuel: np.ndarray  # (n,) fuel value in [0, 1] where the glimmer was born

    @classmethod
    def empty(cls) -> Emission:
        return cls(np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(0))

    def __len__(self):
        return self.positions.shape[0]

    @classmethod
    def joined(cls, parts) -> Emission:
        """The births of ``parts`` one after another."""
        if not parts:
            return cls.empty()
        if len(parts) == 1:
            return parts[0]
        return cls(*(np.concatenate([getattr(p, name) for p in parts]) for name in _EMISSION_ARRAYS))

    def first(self, n: int) -> Emission:
        """The first ``n`` births."""
        return self if n >= len(self) else Emission(*(getattr(self, name)[:n] for name in _EMISSION_ARRAYS))


_EMISSION_ARRAYS = ("positions", "anchor_index", "anchor_coords", "fuel")

MIN_CANDIDATE_ROUND = 4096
"""Fewest candidates a round of ``sample_at_most`` draws, so a nearly full cap is not filled one at a time."""
MAX_CANDIDATE_ROUNDS = 8
"""Most rounds ``sample_at_most`` draws: a source that burns almost nowhere gives fewer births at the cap
instead of drawing its huge count round after round."""


def sample_at_most(source, rng, candidates: int, limit: int, time) -> Emission:
    """The births of ``candidates`` candidates of ``source.sample``, at most ``limit`` of them: the first
    ``limit`` births, drawn in rounds of at most max(``limit``, MIN_CANDIDATE_ROUND) candidates, so a count
    far past a cap costs the cap's memory and time, never the count's. Each candidate is born on its own, so
    those are distributed as the first ``limit`` of all the candidates' births; a count within the limit is
    one round, ``source.sample(rng, candidates, time)`` itself. After MAX_CANDIDATE_ROUNDS rounds it stops,
    with fewer births than the limit (a source that keeps only a sliver of its candidates)."""
    parts, born, drawn = [], 0, 0
    for _ in range(MAX_CANDIDATE_ROUNDS):
        if drawn >= candidates or born >= limit:
            break
        batch = min(candidates - drawn, max(limit - born, MIN_CANDIDATE_ROUND))
        emission = source.sample(rng, batch, time).first(limit - born)
        drawn += batch
        born += len(emission)
        parts.append(emission)
    return Emission.joined(parts)


@dataclass
class SourceGeometry:
    """Where a source is at one step, the arguments of ``set_geometry`` and ``place`` as one value (the scene's
    hand-over to the engine). ``None`` keeps what the source has.

    ``vertices`` (V, 3) the mesh in its own space (world space for a source never given a transform),
    ``triangles`` (T, 3), ``uvs`` (per vertex (V, 2) or per corner (T, 3, 2), surfaces only), ``transform``
    4×4 mesh → world.
    """

    vertices: np.ndarray | None = None
    triangles: np.ndarray | None = None
    uvs: np.ndarray | None = None
    transform: np.ndarray | None = None

    def arrays(self) -> tuple:
        """The arrays it holds, in a fixed order (for fingerprints)."""
        return tuple(a for a in (self.vertices, self.triangles, self.uvs, self.transform) if a is not None)

    def move(self, source):
        """``source.set_geometry`` with these values: the source goes there during its next step."""
        source.set_geometry(self.vertices, self.triangles, self.uvs, transform=self.transform)

    def put(self, source):
        """``source.place`` with these values: the source is there now, at rest."""
        source.place(self.vertices, self.triangles, self.uvs, transform=self.transform)


DEFAULT_GLIMMER_RATE = 150.0
"""Glimmers born per second per m² of burning surface, for the reference fire (FireSizeSettings): enough for
a continuous sheet of flame on any mesh."""
DEFAULT_VOLUME_GLIMMER_RATE = 300.0
"""Glimmers born per second per m³ inside a volume emitter, for the reference fire."""


def _check_rate(value, name):
    if callable(value):
        return value
    return check_number(name, value, low=0, high=1e12)


def _check_count(value, name):
    if callable(value):
        return value
    if np.ndim(value) == 0:
        return check_range(name, (value, value), low=0, high=1e6, integer=True)
    return check_range(name, value, low=0, high=1e6, integer=True)


class _Ignition:
    """When and how strongly a point burns: from ignition_time + g·propagation_time for g its propagation
    value, for burn_duration seconds (0 = until the end); fuel_strength ∈ [0, 1] multiplies every point's
    fuel (birth probability and mass), like a uniform fuel map laid over the source's own."""

    def __init__(self, propagation_time, ignition_time, burn_duration, fuel_strength=1.0):
        self.propagation_time = check_number("propagation_time", propagation_time, low=0, high=1e6)
        self.ignition_time = check_number("ignition_time", ignition_time, low=-1e6, high=1e6)
        self.burn_duration = check_number("burn_duration", burn_duration, low=0, high=1e6)
        self.fuel_strength = check_number("fuel_strength", fuel_strength, low=0, high=1)

    def burning(self, propagation_values, time):
        start = self.ignition_time + propagation_values * self.propagation_time
        lit = time >= start
        if self.burn_duration > 0:
            lit &= time < start + self.burn_duration
        return lit


class _EmitterBase:
    rate_dimension = 2  # a surface's rate is per m², a volume's per m³
    fire_size_scales_rate = True
    """RATE mode: True, the rate is the reference fire's, and a fire k times its size gets k^−(d+½) of it
    (``expected_count``); False, the rate is this fire's own, born as set whatever the fire's size (the Blender
    side's emitters: the rate an artist sets is what this fire gets)."""

    def __init__(
        self, glimmer_rate, glimmers_per_step, default_rate, propagation_time, ignition_time, burn_duration, name
    ):
        self.name = name
        if glimmer_rate is not None and glimmers_per_step is not None:
            raise FireSettingsError(f"{name}: give glimmer_rate or glimmers_per_step, not both")
        if glimmers_per_step is not None:
            self.glimmers_per_step = glimmers_per_step
        else:
            self.glimmer_rate = default_rate if glimmer_rate is None else glimmer_rate
        self.ignition = _Ignition(propagation_time, ignition_time, burn_duration)

    def set_ignition(self, propagation_time=None, ignition_time=None, burn_duration=None, fuel_strength=None):
        """Change when and how strongly the source burns, e.g. animated values read before every step; the
        next ``sample`` uses them. None keeps a value."""
        old = self.ignition
        self.ignition = _Ignition(
            old.propagation_time if propagation_time is None else propagation_time,
            old.ignition_time if ignition_time is None else ignition_time,
            old.burn_duration if burn_duration is None else burn_duration,
            old.fuel_strength if fuel_strength is None else fuel_strength,
        )

    def _births(self, rng, fuel, propagation, time):
        """Which candidates are born (probability fuel × fuel_strength × burning) and their fuel (mass scale)."""
        fuel = fuel * self.ignition.fuel_strength
        return rng.random(fuel.shape[0]) < fuel * self.ignition.burning(propagation, time), fuel

    @property
    def emission_mode(self) -> str:
        """RATE: births per second per m² (m³); PER_STEP: a set count per step."""
        return self._emission_mode

    @property
    def glimmer_rate(self):
        """Glimmers per second per m² of burning surface (per m³ of a volume), for the reference fire (this
        fire's own when ``fire_size_scales_rate`` is False): a number or a function of time. None in PER_STEP
        mode. Setting it switches to RATE mode."""
        return self._rate if self._emission_mode == "RATE" else None

    @glimmer_rate.setter
    def glimmer_rate(self, value):
        self._rate = _check_rate(value, f"{self.name} glimmer_rate")
        self._emission_mode = "RATE"

    @property
    def glimmers_per_step(self):
        """A set (min, max) count per step, or a function of time, whatever the step and the source's size (for
        a known number of births; the separate vortex source emits 0); None in RATE mode. Setting it switches
        to PER_STEP mode."""
        return self._per_step if self._emission_mode == "PER_STEP" else None

    @glimmers_per_step.setter
    def glimmers_per_step(self, value):
        self._per_step = _check_count(value, f"{self.name} glimmers_per_step")
        self._emission_mode = "PER_STEP"

    def set_emission(self, emission):
        """Set the emission from a plain value: a (min, max) pair is a count per step, anything else a rate (a
        number, or a function of time)."""
        if isinstance(emission, tuple):
            self.glimmers_per_step = emission
        else:
            self.glimmer_rate = emission

    def describe(self) -> dict:
        """Everything this source emits from, as arrays and plain values: kind, geometry, UVs, maps,
        ignition and counts (for fingerprints of a bake's start; callables appear by name)."""

        def plain(value):
            return getattr(value, "__qualname__", repr(value)) if callable(value) else value

        emission = self._rate if self._emission_mode == "RATE" else self._per_step
        content = {
            "kind": self.kind,
            "name": self.name,
            "emission_mode": self._emission_mode,
            "emission": plain(emission),
            "propagation_time": self.ignition.propagation_time,
            "ignition_time": self.ignition.ignition_time,
            "burn_duration": self.ignition.burn_duration,
            "fuel_strength": self.ignition.fuel_strength,
            "fire_size_scales_rate": self.fire_size_scales_rate,
        }
        content.update({f"state/{k}": v for k, v in self.state().items()})
        for name in ("fuel_map", "propagation_map"):
            if getattr(self, name) is not None:
                content.update({f"{name}/{k}": v for k, v in getattr(self, name).describe().items()})
        if getattr(self, "burn", None) is not None:
            content.update(self.burn.describe())
        for name in ("uvs", "vertex_weights"):
            if getattr(self, name, None) is not None:
                content[name] = plain(getattr(self, name))
        if getattr(self, "vertex_maps", None) is not None:
            content.update({f"vertex_maps/{k}": v for k, v in self.vertex_maps.describe().items()})
        return content

    def expected_count(self, time, time_step, scale=1.0) -> float:
        """Mean births of a step of ``time_step`` seconds at ``time`` in RATE mode, before the fuel and
        ignition (``sample`` keeps a candidate with probability fuel × burning): rate · measure · time step
        · scale^−(d + ½), d = 2 for a surface, 3 for a volume (Froude similarity: the same number of glimmers,
        k times larger, live √k times longer); without the last factor when the rate is this fire's own
        (``fire_size_scales_rate``)."""
        rate = self._rate(time) if callable(self._rate) else self._rate
        rate = check_number(f"{self.name} glimmer_rate({time:g})", rate, low=0, high=1e12)
        count = rate * self.measure() * time_step
        return count * float(scale) ** -(self.rate_dimension + 0.5) if self.fire_size_scales_rate else count

    def count_for_step(self, rng, time, time_step, scale=1.0) -> int:
        """Glimmers to try to emit this step (candidates: ``sample`` keeps the burning ones).

        RATE mode: Poisson with mean ``expected_count``, so a frame's births have the same distribution
        however many steps it holds. PER_STEP mode: uniform in the range, or a function of
        time, whatever the step; a fractional count from a function is emitted with that probability, so a
        slow animated ramp is not stuck at whole numbers.
        """
        if self._emission_mode == "RATE":
            return int(rng.poisson(self.expected_count(time, time_step, scale)))
        value = self._per_step
        if callable(value):
            value = value(time)
            if np.ndim(value) == 0:
                count = check_number(f"{self.name} glimmers_per_step({time:g})", value, low=0, high=1e6)
                whole = int(np.floor(count))
                return whole + int(rng.random() < count - whole)
            value = check_range(f"{self.name} glimmers_per_step({time:g})", value, low=0, high=1e6, integer=True)
        lo, hi = value
        return int(rng.integers(lo, hi + 1))


def _triangle_areas(vertices, triangles):
    a = vertices[triangles[:, 0]]
    return 0.5 * np.linalg.norm(np.cross(vertices[triangles[:, 1]] - a, vertices[triangles[:, 2]] - a), axis=1)


def _barycentric(values, corners, bary):
    """Σ bary_i · values[corner_i] for (n, 3) corner indices and weights."""
    out = values[corners[:, 0]] * bary[:, 0:1]
    out += values[corners[:, 1]] * bary[:, 1:2]
    out += values[corners[:, 2]] * bary[:, 2:3]
    return out


def _check_transform(matrix, name):
    m = np.asarray(matrix, dtype=float)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise FireSettingsError(f"{name} transform must be a finite 4×4 matrix, got shape {m.shape}")
    return m


def _transformed(matrix, points):
    """Points (N, 3) under a 4×4 matrix (column vectors); None is the identity."""
    return points if matrix is None else points @ matrix[:3, :3].T + matrix[:3, 3]


def _check_mesh(vertices, triangles, name):
    v, t = check_mesh(vertices, triangles, name, MeshError)
    if _triangle_areas(v, t).sum() <= 0:
        raise MeshError(f"{name} has no area: every triangle is degenerate")
    return v, t


class SurfaceSource(_EmitterBase):
    """Glimmers born on a triangle mesh, uniformly by area (times optional per-vertex weights).

    ``uvs``: per-vertex (V, 2) or per-corner (T, 3, 2); needed by the fuel and propagation maps.
    ``fuel_map``: how much a point burns, in [0, 1]; scales birth probability and mass (black never burns).
    ``propagation_map``: a point of value g ignites at ``ignition_time + g · propagation_time``.
    ``vertex_weights``: (V,) array or a function of time returning one: a time-dependent distribution.

    The mesh is given in world space, or in its own space with a mesh → world ``transform`` (``place`` or
    ``set_geometry``), so a rigidly moving mesh needs only a new matrix per step.
    """

    kind = "SURFACE"

    def __init__(
        self,
        vertices,
        triangles,
        *,
        uvs=None,
        fuel_map=None,
        propagation_map=None,
        propagation_time=0.0,
        ignition_time=0.0,
        burn_duration=0.0,
        glimmer_rate=None,
        glimmers_per_step=None,
        vertex_weights=None,
        name="surface source",
    ):
        super().__init__(
            glimmer_rate, glimmers_per_step, DEFAULT_GLIMMER_RATE, propagation_time, ignition_time, burn_duration, name
        )
        self.vertices, self.triangles = _check_mesh(vertices, triangles, name)
        self.uvs = self._corner_uvs(uvs)
        self.fuel_map = as_image_map(fuel_map, f"{name} fuel map")
        self.propagation_map = as_image_map(propagation_map, f"{name} propagation map")
        if (self.fuel_map is not None or self.propagation_map is not None) and self.uvs is None:
            raise FireSettingsError(f"{name}: a fuel or propagation map needs UV coordinates")
        self.vertex_weights = vertex_weights
        self.vertex_maps = None  # per-vertex fuel and propagation (set_vertex_maps)
        self.vertex_velocities = np.zeros_like(self.vertices)
        self._pending = None
        self.topology_changed = False
        self._areas = _triangle_areas(self.vertices, self.triangles)
        self._mesh_vertices, self._mesh_transform = self.vertices, None  # as given; None: already world

    def _corner_uvs(self, uvs):
        if uvs is None:
            return None
        uv = np.asarray(uvs, dtype=float)
        if uv.shape == (self.vertices.shape[0], 2):
            uv = uv[self.triangles]
        if uv.shape != (self.triangles.shape[0], 3, 2) or not np.all(np.isfinite(uv)):
            raise FireSettingsError(
                f"{self.name} uvs must be (V, 2) per vertex or (T, 3, 2) per corner, got shape {uv.shape}"
            )
        return uv

    def set_geometry(self, vertices=None, triangles=None, uvs=None, *, transform=None):
        """The source's geometry for the next step; the same method for every source kind.

        ``vertices`` (V, 3): the mesh in its own space, which ``transform`` (4×4, mesh → world) maps to the
        world; ``triangles`` and ``uvs`` when the topology changes. None keeps what the source has, so a
        deforming mesh passes new vertices, a rigidly moving one just a new transform (a source given no
        transform ever has its mesh in world space). Same topology: points move and get velocities; new
        topology: anchors are void, so the simulation lets this source's attached glimmers go.
        """
        self._pending = (vertices, triangles, uvs, transform)

    burn = None
    """A ``spread.SurfaceBurn`` (when each vertex caught, how long it burns) when the fire spreads over this
    surface by itself: it then says where and how strongly it burns instead of the burn duration."""

    def set_burn(self, burn):
        """Let the fire spread over this surface by itself (a ``spread.SurfaceBurn`` for its vertices), or not
        (None)."""
        if burn is not None and len(burn.arrival) != len(self.vertices):
            raise FireSettingsError(
                f"{self.name}: {len(burn.arrival)} arrival times for a mesh of {len(self.vertices)} vertices"
            )
        self.burn = burn

    def set_maps(self, fuel_map, propagation_map):
        """New fuel and propagation maps (None: none), e.g. the frame of an image sequence; the next ``sample``
        reads them (the paper's time-dependent base distribution)."""
        fuel = as_image_map(fuel_map, f"{self.name} fuel map")
        propagation = as_image_map(propagation_map, f"{self.name} propagation map")
        if (fuel is not None or propagation is not None) and self.uvs is None:
            raise FireSettingsError(f"{self.name}: a fuel or propagation map needs UV coordinates")
        self.fuel_map, self.propagation_map = fuel, propagation

    def set_vertex_maps(self, fuel=None, propagation=None):
        """Per-vertex fuel and propagation values (None: none), e.g. a vertex group's weights read with each
        step's mesh (core.vertex_maps); the next ``sample`` lays them over the image maps."""
        maps = VertexMaps(fuel, propagation, self.name)
        self.vertex_maps = None if maps.empty else maps

    def geometry(self) -> SourceGeometry:
        """Where the source is now: its world mesh."""
        return SourceGeometry(self.vertices, self.triangles, self.uvs)

    def place(self, vertices=None, triangles=None, uvs=None, *, transform=None):
        """Put the source at this geometry now, at rest (no velocity): for starting a simulation anywhere,
        unlike ``set_geometry``, which moves it there during the next step."""
        self._adopt(vertices, triangles, transform)
        self.vertex_velocities = np.zeros_like(self.vertices)
        if uvs is not None:
            self.uvs = self._corner_uvs(uvs)
        self._pending = None

    def _adopt(self, vertices, triangles, transform):
        """Take a new mesh and/or transform (None keeps the current one); return the old world vertices."""
        mesh = self._mesh_vertices if vertices is None else vertices
        matrix = self._mesh_transform if transform is None else _check_transform(transform, self.name)
        mesh, new_t = _check_mesh(mesh, self.triangles if triangles is None else triangles, self.name)
        old = self.vertices
        self._mesh_vertices, self._mesh_transform = mesh, matrix
        self.vertices, self.triangles = _transformed(matrix, mesh), new_t
        self._areas = _triangle_areas(self.vertices, new_t)
        return old

    def begin_step(self, dt):
        self.topology_changed = False
        if self._pending is None:
            self.vertex_velocities = np.zeros_like(self.vertices)
            return
        vertices, triangles, uvs, transform = self._pending
        self._pending = None
        old_t = self.triangles
        old_v = self._adopt(vertices, triangles, transform)
        if old_v.shape == self.vertices.shape and np.array_equal(old_t, self.triangles):
            self.vertex_velocities = (self.vertices - old_v) / dt
        else:
            self.vertex_velocities = np.zeros_like(self.vertices)
            self.topology_changed = True
        if uvs is not None or self.topology_changed:
            self.uvs = self._corner_uvs(uvs)
            if (self.fuel_map is not None or self.propagation_map is not None) and self.uvs is None:
                raise FireSettingsError(f"{self.name}: a fuel or propagation map needs UV coordinates")

    def world_vertices(self):
        """The mesh's vertices in world space now (V, 3)."""
        return self.vertices

    def _weights(self, time):
        w = self.vertex_weights
        if w is None:
            return None
        w = np.asarray(w(time) if callable(w) else w, dtype=float).reshape(-1)
        if w.shape[0] != self.vertices.shape[0] or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise FireSettingsError(f"{self.name} vertex_weights must be {self.vertices.shape[0]} finite values >= 0")
        return w

    def total_area(self):
        return float(self._areas.sum())

    def measure(self) -> float:
        """What the glimmer rate is per: the surface's area, m²."""
        return self.total_area()

    def surface_area(self) -> float:
        """Area, m² (what the vortex-particle rate is per)."""
        return self.total_area()

    def sample(self, rng, n, time):
        """``n`` candidate points with density ∝ area × the vertex weights interpolated linearly over each
        triangle (uniform by area without weights), each born with probability fuel × fuel_strength ×
        burning (see the module docstring)."""
        if n <= 0:
            return Emission.empty()
        weights = self._weights(time)
        corner_w = None if weights is None else weights[self.triangles]
        # The integral of a linear weight over a triangle is its area × the mean of its corner values.
        mass = self._areas if corner_w is None else self._areas * corner_w.mean(axis=1)
        cdf = np.cumsum(mass)
        if not cdf[-1] > 0:
            return Emission.empty()
        tri = np.minimum(np.searchsorted(cdf, rng.random(n) * cdf[-1], side="right"), len(cdf) - 1)
        if corner_w is None:
            r1 = np.sqrt(rng.random(n))
            r2 = rng.random(n)
            bary = np.stack([1.0 - r1, r1 * (1.0 - r2), r1 * r2], axis=1)
        else:
            bary = _linear_density_barycentric(rng, corner_w[tri])
        fuel = np.ones(n)
        propagation = np.zeros(n)
        if self.uvs is not None and (self.fuel_map is not None or self.propagation_map is not None):
            uv = np.einsum("ij,ijk->ik", bary, self.uvs[tri])
            if self.fuel_map is not None:
                fuel = np.clip(self.fuel_map.sample(uv), 0.0, 1.0)
            if self.propagation_map is not None:
                propagation = self.propagation_map.sample(uv)
        if self.vertex_maps is not None:
            self.vertex_maps.check(len(self.vertices))
            fuel, propagation = self.vertex_maps.apply(self.triangles[tri], bary, fuel, propagation)
        if self.burn is None:
            keep, fuel = self._births(rng, fuel, propagation, time)
        else:  # a fire that spreads by itself: each point burns from when the front reached it
            if len(self.burn.arrival) != len(self.vertices):
                raise FireSettingsError(
                    f"{self.name} changed its vertices during the bake: a fire spreading over it needs the same "
                    f"mesh throughout (deform it, do not remesh it)"
                )
            level = self.burn.level(self.triangles[tri], bary, fuel, self.ignition, propagation, time)
            fuel = fuel * self.ignition.fuel_strength
            keep = rng.random(n) < fuel * level
        tri, bary = tri[keep], bary[keep]
        return Emission(self.anchor_positions(tri, bary), tri.astype(np.int64), bary, fuel[keep])

    def anchor_positions(self, tri, bary):
        return _barycentric(self.vertices, self.triangles[tri], bary)

    def anchor_velocities(self, tri, bary):
        return _barycentric(self.vertex_velocities, self.triangles[tri], bary)

    def state(self) -> dict:
        out = {"vertices": self.vertices, "triangles": self.triangles, "vertex_velocities": self.vertex_velocities}
        if self._mesh_transform is not None:
            out.update(mesh_vertices=self._mesh_vertices, mesh_transform=self._mesh_transform)
        return out

    def checked_state(self, state: dict, prefix: str = "") -> dict:
        """``state`` (keys after ``prefix``) checked: a mesh whose triangles index its vertices. Raises StateError."""
        sizes = {}
        out = {
            "vertices": state_array(state, f"{prefix}vertices", np.float64, ("V", 3), sizes),
            "triangles": state_array(state, f"{prefix}triangles", np.int64, ("T", 3), sizes),
            "vertex_velocities": state_array(state, f"{prefix}vertex_velocities", np.float64, ("V", 3), sizes),
        }
        triangles = out["triangles"]
        if len(triangles) == 0 or triangles.min() < 0 or triangles.max() >= len(out["vertices"]):
            raise StateError(f"{prefix}triangles in the saved state do not index its {len(out['vertices'])} vertices")
        if f"{prefix}mesh_transform" in state:  # a mesh given in its own space, with its transform
            out["mesh_vertices"] = state_array(state, f"{prefix}mesh_vertices", np.float64, ("V", 3), sizes)
            out["mesh_transform"] = state_array(state, f"{prefix}mesh_transform", np.float64, (4, 4), sizes)
        return out

    def anchor_limit(self, checked: dict) -> int:
        """How many anchor indices a checked state allows: one per triangle."""
        return len(checked["triangles"])

    def set_state(self, checked: dict):
        self.triangles, self.vertices = checked["triangles"], checked["vertices"]
        self.vertex_velocities = checked["vertex_velocities"]
        self._areas = _triangle_areas(self.vertices, self.triangles)
        if "mesh_transform" in checked:
            self._mesh_vertices, self._mesh_transform = checked["mesh_vertices"], checked["mesh_transform"]
        else:
            self._mesh_vertices, self._mesh_transform = self.vertices, None

    def restore(self, state: dict):
        self.set_state(self.checked_state(state))


def _linear_density_barycentric(rng, corner_weights):
    """Barycentric points (n, 3), each in its triangle with density ∝ Σᵢ wᵢ bᵢ for its corner weights (n, 3).

    A linear density is the mixture, with weights wᵢ, of the densities ∝ bᵢ; the density ∝ bᵢ is the
    Dirichlet(2, 1, 1) distribution with the 2 at corner i, drawn as (E₀ + E₁, E₂, E₃)/ΣE from four
    standard exponentials (the 2 at the chosen corner). Exact, with no rejection.
    """
    n = corner_weights.shape[0]
    cum = np.cumsum(corner_weights, axis=1)
    pick = rng.random(n) * cum[:, 2]
    corner = np.minimum((pick[:, None] >= cum).sum(axis=1), 2)
    e = rng.standard_exponential((n, 4))
    bary = e[:, 1:].copy()
    bary[np.arange(n), corner] += e[:, 0]
    bary /= e.sum(axis=1, keepdims=True)
    return bary


class MeshInsideTest:
    """Exact point-in-closed-mesh test: parity of +Z ray crossings, with triangles binned by XY."""

    def __init__(self, vertices, triangles, bins=32):
        self.vertices = vertices
        self.triangles = triangles
        self.lo = vertices.min(axis=0)
        self.hi = vertices.max(axis=0)
        size = np.maximum(self.hi - self.lo, 1e-9)
        # A fixed, irrational-looking nudge keeps rays off shared edges and vertices.
        self._nudge = np.array([1.2345e-7, 2.7183e-7]) * size[:2]
        self.bins = bins
        self._cell = size[:2] / bins
        tri_xy = vertices[triangles][:, :, :2]
        b_lo = self._bin(tri_xy.min(axis=1))
        b_hi = self._bin(tri_xy.max(axis=1))
        nx = b_hi[:, 0] - b_lo[:, 0] + 1
        ny = b_hi[:, 1] - b_lo[:, 1] + 1
        count = nx * ny
        tri_id = np.repeat(np.arange(len(triangles)), count)
        k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        bx = b_lo[tri_id, 0] + k % nx[tri_id]
        by = b_lo[tri_id, 1] + k // nx[tri_id]
        key = bx * bins + by
        order = np.argsort(key, kind="stable")
        self._bin_tris = tri_id[order]
        self._bin_start = np.searchsorted(key[order], np.arange(bins * bins + 1))

    def _bin(self, xy):
        return np.clip(((xy - self.lo[:2]) / self._cell).astype(np.int64), 0, self.bins - 1)

    def __call__(self, points):
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        n = points.shape[0]
        inside = np.zeros(n, dtype=bool)
        in_box = np.all((points >= self.lo) & (points <= self.hi), axis=1)
        idx = np.flatnonzero(in_box)
        if idx.size == 0:
            return inside
        p = points[idx]
        line, z = self._vertical_hits(p[:, :2] + self._nudge)
        above = z > p[line, 2]
        crossings = np.bincount(line[above], minlength=idx.size)
        inside[idx] = (crossings % 2) == 1
        return inside

    def grid_centres_inside(self, origin, cell, dims):
        """Which centres of a regular grid (``origin`` corner, cubic ``cell``, ``dims`` cells) are inside, as a
        bool array of shape ``dims``: the same parity test as for points, but one ray per column of cells
        instead of one per cell (what makes re-reading a deforming mesh every step affordable)."""
        nx, ny, nz = (int(d) for d in dims)
        xs = origin[0] + (np.arange(nx) + 0.5) * cell
        ys = origin[1] + (np.arange(ny) + 0.5) * cell
        columns = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
        line, z = self._vertical_hits(columns + self._nudge)
        # A crossing at height z is above the centres k with (k + 0.5)·cell < z − origin_z: k ≤ last.
        last = np.clip(np.ceil((z - origin[2]) / cell - 0.5).astype(np.int64) - 1, -1, nz - 1)
        per_level = np.bincount(line * (nz + 1) + last + 1, minlength=columns.shape[0] * (nz + 1))
        above = np.cumsum(per_level.reshape(-1, nz + 1)[:, ::-1], axis=1)[:, ::-1][:, 1:]  # crossings above k
        return (above % 2 == 1).reshape(nx, ny, nz)

    def _vertical_hits(self, xy):
        """Every crossing of the vertical lines through (n, 2) points with the mesh: (line index, z)."""
        b = self._bin(xy)
        key = b[:, 0] * self.bins + b[:, 1]
        start, stop = self._bin_start[key], self._bin_start[key + 1]
        count = stop - start
        pair_p = np.repeat(np.arange(xy.shape[0]), count)
        pair_t = self._bin_tris[
            np.repeat(start, count) + np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        ]
        tri = self.vertices[self.triangles[pair_t]]  # (m, 3, 3)
        q = xy[pair_p]
        a, b_, c = tri[:, 0], tri[:, 1], tri[:, 2]
        e1 = b_[:, :2] - a[:, :2]
        e2 = c[:, :2] - a[:, :2]
        d = q - a[:, :2]
        det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        ok = np.abs(det) > 1e-30
        safe = np.where(ok, det, 1.0)
        u = (d[:, 0] * e2[:, 1] - d[:, 1] * e2[:, 0]) / safe
        v = (e1[:, 0] * d[:, 1] - e1[:, 1] * d[:, 0]) / safe
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1)
        z = a[:, 2] + u * (b_[:, 2] - a[:, 2]) + v * (c[:, 2] - a[:, 2])
        return pair_p[hit], z[hit]


class VolumeSource(_EmitterBase):
    """Glimmers born inside a closed mesh, with 3D fuel and propagation maps over its local bounds.

    ``vertices``/``triangles`` are in the source's local space; ``transform`` (4×4, local → world). Both may
    change every step (``set_geometry``: a new transform, a deformed mesh, or a new mesh). Maps are arrays
    over the first mesh's local bounding box, or callables of (N, 3) local points (e.g. a gradient, the
    paper's Figure 3); they stay fixed in local space while the mesh deforms through them.

    An attached glimmer is anchored at its local birth point, tied to the mesh's nearest vertex once the
    mesh deforms: it moves with the transform and with that vertex's displacement (a rigid mesh never
    pays for the nearest-vertex search).
    """

    kind = "VOLUME"

    def __init__(
        self,
        vertices,
        triangles,
        *,
        transform=None,
        fuel_map=None,
        propagation_map=None,
        propagation_time=0.0,
        ignition_time=0.0,
        burn_duration=0.0,
        glimmer_rate=None,
        glimmers_per_step=None,
        resolution=32,
        name="volume source",
    ):
        super().__init__(
            glimmer_rate,
            glimmers_per_step,
            DEFAULT_VOLUME_GLIMMER_RATE,
            propagation_time,
            ignition_time,
            burn_duration,
            name,
        )
        self.resolution = check_number(f"{name} resolution", resolution, low=2, high=256, integer=True)
        self._build(*_check_mesh(vertices, triangles, name))
        self.rest_vertices = self.local_vertices  # anchors measure vertex displacements from here
        self.deforms = False
        lo, hi = self.inside.lo, self.inside.hi
        self.box_min, self.box_max = lo, hi
        self.fuel_map = as_volume_map(fuel_map, lo, hi, f"{name} fuel map")
        self.propagation_map = as_volume_map(propagation_map, lo, hi, f"{name} propagation map")
        self.transform = _check_transform(np.eye(4) if transform is None else transform, name)
        self._previous_transform = self.transform
        self._previous_vertices = self.local_vertices
        self._dt = None
        self._pending = None
        self.topology_changed = False

    def _build(self, local_vertices, triangles):
        """The inside test, and the cells of a coarse grid that may hold inside points: cells whose centre is
        inside, and every cell a triangle's bounding box overlaps. A cell no triangle crosses is all inside
        or all outside, so together they hold every inside point: sampling them uniformly, then keeping the
        inside points, is uniform over the inside."""
        self.local_vertices, self.triangles = local_vertices, triangles
        self.inside = MeshInsideTest(local_vertices, triangles)
        lo, hi = self.inside.lo, self.inside.hi
        size = np.maximum(hi - lo, 1e-9)
        self.cell = float(size.max() / self.resolution)
        dims = np.maximum(np.ceil(size / self.cell).astype(np.int64), 1)
        inside = self.inside.grid_centres_inside(lo, self.cell, dims)
        corners = local_vertices[triangles]
        first = np.clip(np.floor((corners.min(axis=1) - lo) / self.cell).astype(np.int64), 0, dims - 1)
        last = np.clip(np.floor((corners.max(axis=1) - lo) / self.cell).astype(np.int64), 0, dims - 1)
        span = last - first + 1
        count = span.prod(axis=1)
        tri = np.repeat(np.arange(len(triangles)), count)
        k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        sx, sy = span[tri, 0], span[tri, 1]
        crossed = np.zeros(tuple(dims), bool)
        crossed[first[tri, 0] + k % sx, first[tri, 1] + (k // sx) % sy, first[tri, 2] + k // (sx * sy)] = True
        self._cell_origin = lo
        self._cells = np.argwhere(inside | crossed).astype(float)
        # Share of candidate points that are inside, to size the draws (the sampling loop makes up any
        # shortfall): about the inside cells plus half the cells the surface crosses. A mesh without an
        # inside cell centre (a wall thinner than a cell, or no inside at all) is probed with random points,
        # from a generator of its own so the simulation's random sequence is untouched.
        crossing_only = np.count_nonzero(crossed & ~inside)
        self._inside_fraction = max((inside.sum() + 0.5 * crossing_only) / len(self._cells), 0.05)
        if not inside.any():
            probe = np.random.default_rng(0)
            cells = self._cells[probe.integers(0, len(self._cells), _PROBE_POINTS)]
            found = int(self.inside(lo + (cells + probe.random((_PROBE_POINTS, 3))) * self.cell).sum())
            if found == 0:
                raise NoInsideError(f"{self.name} has no inside: is the mesh closed, with some thickness?")
            self._inside_fraction = found / _PROBE_POINTS

    # ------------------------------------------------------------------ geometry
    def set_geometry(self, vertices=None, triangles=None, uvs=None, *, transform=None):
        """The source's geometry for the next step; the same method for every source kind (see
        SurfaceSource.set_geometry). ``vertices`` (V, 3) in local space: a deformed mesh (same vertex count
        and triangles) or a new one; ``transform`` (4×4, local → world). None keeps what the source has.
        A volume has no UVs."""
        if uvs is not None:
            raise FireSettingsError(f"{self.name}: a volume source has no UVs (its maps are 3D)")
        matrix = None if transform is None else _check_transform(transform, self.name)
        self._pending = (vertices, triangles, matrix)

    rate_dimension = 3

    def measure(self) -> float:
        """What the glimmer rate is per: the enclosed volume in world space, m³ (divergence theorem)."""
        v = self.local_vertices[self.triangles]
        local = abs(float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum())) / 6.0
        return local * abs(float(np.linalg.det(self.transform[:3, :3])))

    def surface_area(self) -> float:
        """The closed mesh's area in world space, m² (what the vortex-particle rate is per)."""
        return float(_triangle_areas(self.world_vertices(), self.triangles).sum())

    def geometry(self) -> SourceGeometry:
        """Where the source is now: its local mesh and its transform."""
        return SourceGeometry(self.local_vertices, self.triangles, None, self.transform)

    def place(self, vertices=None, triangles=None, uvs=None, *, transform=None):
        """Put the source at this geometry now, at rest (see SurfaceSource.place)."""
        if uvs is not None:
            raise FireSettingsError(f"{self.name}: a volume source has no UVs (its maps are 3D)")
        if transform is not None:
            self.transform = _check_transform(transform, self.name)
        if vertices is not None or triangles is not None:
            self._adopt_mesh(vertices, triangles)
        self._previous_transform = self.transform
        self._previous_vertices = self.local_vertices
        self._dt = None
        self._pending = None

    def _adopt_mesh(self, vertices, triangles):
        """A new local mesh; True when its topology changed (vertex count or triangles)."""
        mesh, tris = _check_mesh(
            self.local_vertices if vertices is None else vertices,
            self.triangles if triangles is None else triangles,
            self.name,
        )
        changed = mesh.shape != self.rest_vertices.shape or not np.array_equal(tris, self.triangles)
        if np.array_equal(mesh, self.local_vertices) and not changed:
            return False
        self._build(mesh, tris)
        if changed:
            self.rest_vertices, self.deforms = mesh, False
        else:
            self.deforms = self.deforms or not np.array_equal(mesh, self.rest_vertices)
        return changed

    def begin_step(self, dt):
        self._previous_transform = self.transform
        self._previous_vertices = self.local_vertices
        self._dt = dt
        self.topology_changed = False
        if self._pending is None:
            return
        vertices, triangles, matrix = self._pending
        self._pending = None
        if matrix is not None:
            self.transform = matrix
        if vertices is not None or triangles is not None:
            self.topology_changed = self._adopt_mesh(vertices, triangles)
            if self.topology_changed:  # no vertex correspondence: nothing moves "with" the old mesh
                self._previous_vertices = self.local_vertices

    def world_vertices(self):
        """The mesh's vertices in world space now (V, 3)."""
        return _transformed(self.transform, self.local_vertices)

    # ------------------------------------------------------------------ sampling
    def sample(self, rng, n, time):
        """``n`` candidate points uniform inside the mesh, each born with probability fuel × fuel_strength ×
        burning (see the module docstring)."""
        if n <= 0:
            return Emission.empty()
        parts, found = [], 0
        for _ in range(_MAX_VOLUME_ROUNDS):
            m = min(int(np.ceil((n - found) / self._inside_fraction * 1.1)) + 4, 1 << 20)
            cells = self._cells[rng.integers(0, len(self._cells), m)]
            local = self._cell_origin + (cells + rng.random((m, 3))) * self.cell
            local = local[self.inside(local)][: n - found]
            parts.append(local)
            found += len(local)
            if found == n:
                break
        else:
            raise FireSettingsError(
                f"{self.name}: found only {found} of {n} points inside the mesh in "
                f"{_MAX_VOLUME_ROUNDS} tries; is it closed, with some thickness?"
            )
        local = np.concatenate(parts)
        fuel = np.ones(n) if self.fuel_map is None else np.clip(self.fuel_map.sample(local), 0, 1)
        prop = np.zeros(n) if self.propagation_map is None else self.propagation_map.sample(local)
        keep, fuel = self._births(rng, fuel, prop, time)
        local = local[keep]
        vertex = self._nearest_vertices(local) if self.deforms else np.zeros(len(local), np.int64)
        coords = local - (self.local_vertices[vertex] - self.rest_vertices[vertex])
        return Emission(_transformed(self.transform, local), vertex, coords, fuel[keep])

    def _nearest_vertices(self, local, chunk=1 << 22):
        """Index of the nearest mesh vertex to each local point (brute force in chunks of ``chunk`` pairs)."""
        v = self.local_vertices
        out = np.empty(len(local), np.int64)
        rows = max(1, chunk // len(v))
        v2 = np.einsum("ij,ij->i", v, v)
        for start in range(0, len(local), rows):  # chunks of points, each against every vertex at once
            p = local[start : start + rows]
            out[start : start + rows] = np.argmin(v2[None, :] - 2.0 * p @ v.T, axis=1)
        return out

    # ------------------------------------------------------------------ anchors
    def _anchor_local(self, vertices, index, coords):
        return coords + (vertices[index] - self.rest_vertices[index])

    def anchor_positions(self, index, coords):
        """World position of anchors: the local birth point, moved by its vertex's displacement since rest."""
        return _transformed(self.transform, self._anchor_local(self.local_vertices, index, coords))

    def anchor_velocities(self, index, coords):
        if self._dt is None:
            return np.zeros((len(coords), 3))
        previous = _transformed(self._previous_transform, self._anchor_local(self._previous_vertices, index, coords))
        return (self.anchor_positions(index, coords) - previous) / self._dt

    def state(self) -> dict:
        out = {"transform": self.transform, "local_vertices": self.local_vertices, "triangles": self.triangles}
        if self.deforms:
            out["rest_vertices"] = self.rest_vertices
        return out

    def checked_state(self, state: dict, prefix: str = "") -> dict:
        """``state`` (keys after ``prefix``) checked: a finite 4×4 transform and, when saved, the (deformed) local
        mesh and its rest shape. Raises StateError."""
        checked = {"transform": state_array(state, f"{prefix}transform", np.float64, (4, 4), {})}
        if f"{prefix}local_vertices" in state:
            sizes = {}
            checked["local_vertices"] = state_array(state, f"{prefix}local_vertices", np.float64, ("V", 3), sizes)
            checked["triangles"] = state_array(state, f"{prefix}triangles", np.int64, ("T", 3), sizes)
            if checked["triangles"].size and (
                checked["triangles"].min() < 0 or checked["triangles"].max() >= sizes["V"]
            ):
                raise StateError(f"{prefix}triangles in the saved state name vertices the mesh does not have")
            if f"{prefix}rest_vertices" in state:
                checked["rest_vertices"] = state_array(state, f"{prefix}rest_vertices", np.float64, ("V", 3), sizes)
        return checked

    def set_state(self, checked: dict):
        self.transform = checked["transform"]
        if "local_vertices" in checked:
            mesh, tris = checked["local_vertices"], checked["triangles"]
            if (
                mesh.shape != self.local_vertices.shape
                or not np.array_equal(tris, self.triangles)
                or not np.array_equal(mesh, self.local_vertices)
            ):
                self._build(mesh, tris)
            rest = checked.get("rest_vertices")
            self.rest_vertices = mesh if rest is None else rest
            self.deforms = rest is not None
        self._previous_transform, self._previous_vertices, self._dt = self.transform, self.local_vertices, None

    def anchor_limit(self, checked: dict) -> int:
        """How many anchor indices a checked state allows: glimmers born inside a volume keep their nearest
        vertex (of a deforming mesh; 0 otherwise)."""
        return len(checked.get("local_vertices", self.local_vertices))

    def restore(self, state: dict):
        self.set_state(self.checked_state(state))


_MAX_VOLUME_ROUNDS = 1000
_PROBE_POINTS = 4096
