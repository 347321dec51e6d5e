"""Fire sources (paper §3.2): where and when glimmers are born.

A surface source is any triangle mesh; a volume source is the inside of a closed mesh. Both may move and
(surface) deform between steps: the caller updates the geometry before each step and the source derives
the velocity of every point from the change, for the paper's virtual-movement wind.

Attached glimmers keep an *anchor* on their source (a triangle and barycentric coordinates, or a point in
the volume's local space), so they follow the surface wherever it goes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .maps import as_image_map, as_volume_map
from .validation import FireSettingsError, check_number, check_range


@dataclass
class Emission:
    """Glimmer (or vortex) births of one step from one source."""

    positions: np.ndarray      # (n, 3) world
    anchor_index: np.ndarray   # (n,) triangle index (surface) or 0 (volume)
    anchor_coords: np.ndarray  # (n, 3) barycentric (surface) or local point (volume)
    fuel: np.ndarray           # (n,) fuel value in [0, 1] where the glimmer was born

    @classmethod
    def empty(cls) -> Emission:
        return cls(np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(0))

    def __len__(self):
        return self.positions.shape[0]


DEFAULT_GLIMMER_RATE = 150.0
"""Glimmers born per second per m² of burning surface, for the reference fire (FireSizeSettings): enough for
a continuous sheet of flame on any mesh."""
DEFAULT_VOLUME_GLIMMER_RATE = 300.0
"""Glimmers born per second per m³ inside a volume emitter, for the reference fire."""


def rate_from_count_per_step(count, time_step, measure, *, dimension=2, scale=1.0):
    """The rate (per second per m², or per m³ with ``dimension`` 3) that gives, on average, ``count``
    births per step (a number or a (min, max) range, as the old *per step* settings) of ``time_step``
    seconds on an emitter of ``measure`` m² (m³), in a fire of size ratio ``scale`` (FireSizeSettings):
    the conversion of files made before rates. The rate form draws a Poisson count of the same mean, so
    a converted fire has the same density, with a little more spread from step to step."""
    mean = float(np.mean(count))
    time_step = check_number("time_step", time_step, low=0, high=1e3, low_open=True)
    measure = check_number("measure", measure, low=0, high=1e12, low_open=True)
    return mean / (time_step * measure) * float(scale) ** (dimension + 0.5)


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
    """When a point burns: from ignition_time + g·propagation_time for g its propagation value, for
    burn_duration seconds (0 = until the end)."""

    def __init__(self, propagation_time, ignition_time, burn_duration):
        self.propagation_time = check_number("propagation_time", propagation_time, low=0, high=1e6)
        self.ignition_time = check_number("ignition_time", ignition_time, low=-1e6, high=1e6)
        self.burn_duration = check_number("burn_duration", burn_duration, low=0, high=1e6)

    def burning(self, propagation_values, time):
        start = self.ignition_time + propagation_values * self.propagation_time
        lit = time >= start
        if self.burn_duration > 0:
            lit &= time < start + self.burn_duration
        return lit


class _EmitterBase:
    rate_dimension = 2  # a surface's rate is per m², a volume's per m³

    def __init__(self, glimmer_rate, glimmers_per_step, default_rate, propagation_time, ignition_time,
                 burn_duration, name):
        self.name = name
        if glimmer_rate is not None and glimmers_per_step is not None:
            raise FireSettingsError(f"{name}: give glimmer_rate or glimmers_per_step (the old per-step count), "
                                    f"not both")
        if glimmers_per_step is not None:
            self.glimmers_per_step = glimmers_per_step
        else:
            self.glimmer_rate = default_rate if glimmer_rate is None else glimmer_rate
        self.ignition = _Ignition(propagation_time, ignition_time, burn_duration)

    def set_ignition(self, propagation_time=None, ignition_time=None, burn_duration=None):
        """Change when the source burns (e.g. animated values, once per step); None keeps a value."""
        old = self.ignition
        self.ignition = _Ignition(old.propagation_time if propagation_time is None else propagation_time,
                                  old.ignition_time if ignition_time is None else ignition_time,
                                  old.burn_duration if burn_duration is None else burn_duration)

    @property
    def emission_mode(self) -> str:
        """RATE: births per second per m² (m³); PER_STEP: the old absolute count per step."""
        return self._emission_mode

    @property
    def glimmer_rate(self):
        """Glimmers per second per m² of burning surface (per m³ of a volume), for the reference fire: a
        number or a function of time. None in PER_STEP mode. Setting it switches to RATE mode."""
        return self._rate if self._emission_mode == "RATE" else None

    @glimmer_rate.setter
    def glimmer_rate(self, value):
        self._rate = _check_rate(value, f"{self.name} glimmer_rate")
        self._emission_mode = "RATE"

    @property
    def glimmers_per_step(self):
        """The old meaning: an absolute (min, max) count per step, or a function of time; None in RATE mode.
        Setting it switches to PER_STEP mode."""
        return self._per_step if self._emission_mode == "PER_STEP" else None

    @glimmers_per_step.setter
    def glimmers_per_step(self, value):
        self._per_step = _check_count(value, f"{self.name} glimmers_per_step")
        self._emission_mode = "PER_STEP"

    def set_emission(self, emission):
        """Set the emission from a plain value: a (min, max) pair is the old count per step, anything else
        a rate (a number, or a function of time)."""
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
        content = {"kind": self.kind, "name": self.name, "emission_mode": self._emission_mode,
                   "emission": plain(emission),
                   "propagation_time": self.ignition.propagation_time, "ignition_time": self.ignition.ignition_time,
                   "burn_duration": self.ignition.burn_duration}
        content.update({f"state/{k}": v for k, v in self.state().items()})
        for name in ("fuel_map", "propagation_map"):
            if getattr(self, name) is not None:
                content.update({f"{name}/{k}": v for k, v in getattr(self, name).describe().items()})
        for name in ("uvs", "vertex_weights"):
            if getattr(self, name, None) is not None:
                content[name] = plain(getattr(self, name))
        return content

    def expected_count(self, time, time_step, scale=1.0) -> float:
        """Mean births of a step of ``time_step`` seconds at ``time`` in RATE mode, before the fuel and
        ignition (``sample`` keeps a candidate with probability fuel × burning): rate · measure · time step
        · scale^−(d + ½), d = 2 for a surface, 3 for a volume (Froude similarity: the same number of glimmers,
        k times larger, live √k times longer)."""
        rate = self._rate(time) if callable(self._rate) else self._rate
        rate = check_number(f"{self.name} glimmer_rate({time:g})", rate, low=0, high=1e12)
        return rate * self.measure() * time_step * float(scale) ** -(self.rate_dimension + 0.5)

    def count_for_step(self, rng, time, time_step, scale=1.0) -> int:
        """Glimmers to try to emit this step (candidates: ``sample`` keeps the burning ones).

        RATE mode: Poisson with mean ``expected_count``, so a frame's births have the same distribution
        however many steps it holds. PER_STEP mode (the old meaning): uniform in the range, or a function of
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


def _check_mesh(vertices, triangles, name):
    v = np.asarray(vertices, dtype=float)
    t = np.asarray(triangles)
    if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] == 0:
        raise FireSettingsError(f"{name} vertices must be a non-empty (N, 3) array, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise FireSettingsError(f"{name} vertices hold NaN or infinite coordinates")
    if t.ndim != 2 or t.shape[1] != 3 or t.shape[0] == 0:
        raise FireSettingsError(f"{name} must have at least one triangle ((T, 3) indices), got shape {t.shape}")
    if not np.issubdtype(t.dtype, np.integer):
        raise FireSettingsError(f"{name} triangles must be integer vertex indices")
    if t.min() < 0 or t.max() >= v.shape[0]:
        raise FireSettingsError(f"{name} triangle indices must be in [0, {v.shape[0] - 1}]")
    t = t.astype(np.int64)
    if _triangle_areas(v, t).sum() <= 0:
        raise FireSettingsError(f"{name} has no area: every triangle is degenerate")
    return v, t


class SurfaceSource(_EmitterBase):
    """Glimmers born on a triangle mesh, uniformly by area (times optional per-vertex weights).

    ``uvs``: per-vertex (V, 2) or per-corner (T, 3, 2); needed by the fuel and propagation maps.
    ``fuel_map``: how much a point burns, in [0, 1]; scales birth probability and mass (black never burns).
    ``propagation_map``: a point of value g ignites at ``ignition_time + g · propagation_time``.
    ``vertex_weights``: (V,) array or a function of time returning one: a time-dependent distribution.
    """

    kind = "SURFACE"

    def __init__(self, vertices, triangles, *, uvs=None, fuel_map=None, propagation_map=None,
                 propagation_time=0.0, ignition_time=0.0, burn_duration=0.0, glimmer_rate=None,
                 glimmers_per_step=None, vertex_weights=None, name="surface source"):
        super().__init__(glimmer_rate, glimmers_per_step, DEFAULT_GLIMMER_RATE, propagation_time, ignition_time,
                         burn_duration, name)
        self.vertices, self.triangles = _check_mesh(vertices, triangles, name)
        self.uvs = self._corner_uvs(uvs)
        self.fuel_map = as_image_map(fuel_map, f"{name} fuel map")
        self.propagation_map = as_image_map(propagation_map, f"{name} propagation map")
        if (self.fuel_map is not None or self.propagation_map is not None) and self.uvs is None:
            raise FireSettingsError(f"{name}: a fuel or propagation map needs UV coordinates")
        self.vertex_weights = vertex_weights
        self.vertex_velocities = np.zeros_like(self.vertices)
        self._pending = None
        self.topology_changed = False
        self._areas = _triangle_areas(self.vertices, self.triangles)

    def _corner_uvs(self, uvs):
        if uvs is None:
            return None
        uv = np.asarray(uvs, dtype=float)
        if uv.shape == (self.vertices.shape[0], 2):
            uv = uv[self.triangles]
        if uv.shape != (self.triangles.shape[0], 3, 2) or not np.all(np.isfinite(uv)):
            raise FireSettingsError(f"{self.name} uvs must be (V, 2) per vertex or (T, 3, 2) per corner, "
                                    f"got shape {uv.shape}")
        return uv

    def set_geometry(self, vertices, triangles=None, uvs=None):
        """New geometry for the next step. Same topology: points move and get velocities; new topology:
        anchors are void, so the simulation lets this source's attached glimmers go."""
        self._pending = (vertices, triangles, uvs)

    def place(self, vertices, triangles=None, uvs=None):
        """Put the source at this geometry now, at rest (no velocity): for starting a simulation anywhere,
        unlike ``set_geometry``, which moves it there during the next step."""
        new_v, new_t = _check_mesh(vertices, self.triangles if triangles is None else triangles, self.name)
        self.vertices, self.triangles = new_v, new_t
        self.vertex_velocities = np.zeros_like(new_v)
        self._areas = _triangle_areas(new_v, new_t)
        if uvs is not None:
            self.uvs = self._corner_uvs(uvs)
        self._pending = None

    def begin_step(self, dt):
        self.topology_changed = False
        if self._pending is None:
            self.vertex_velocities = np.zeros_like(self.vertices)
            return
        vertices, triangles, uvs = self._pending
        self._pending = None
        new_v, new_t = _check_mesh(vertices, self.triangles if triangles is None else triangles, self.name)
        if new_v.shape == self.vertices.shape and np.array_equal(new_t, self.triangles):
            self.vertex_velocities = (new_v - self.vertices) / dt
        else:
            self.vertex_velocities = np.zeros_like(new_v)
            self.topology_changed = True
        self.vertices, self.triangles = new_v, new_t
        self._areas = _triangle_areas(new_v, new_t)
        if uvs is not None or self.topology_changed:
            self.uvs = self._corner_uvs(uvs)
            if (self.fuel_map is not None or self.propagation_map is not None) and self.uvs is None:
                raise FireSettingsError(f"{self.name}: a fuel or propagation map needs UV coordinates")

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

    def world_points(self) -> np.ndarray:
        """The source's vertices in world space now (for the fire's footprint)."""
        return self.vertices

    def sample(self, rng, n, time):
        """n candidate points, uniform by (weighted) area, then kept with probability fuel × burning."""
        if n <= 0:
            return Emission.empty()
        areas = self._areas
        weights = self._weights(time)
        tri_w = areas if weights is None else areas * weights[self.triangles].mean(axis=1)
        cdf = np.cumsum(tri_w)
        if cdf[-1] <= 0:
            return Emission.empty()
        tri = np.minimum(np.searchsorted(cdf, rng.random(n) * cdf[-1], side="right"), len(cdf) - 1)
        r1 = np.sqrt(rng.random(n))
        r2 = rng.random(n)
        bary = np.stack([1.0 - r1, r1 * (1.0 - r2), r1 * r2], axis=1)
        keep_draw = rng.random(n)
        accept = np.ones(n)
        if weights is not None:  # within a triangle: linear weight, by rejection against its corner maximum
            corner_w = weights[self.triangles[tri]]
            accept *= np.einsum("ij,ij->i", corner_w, bary) / np.maximum(corner_w.max(axis=1), 1e-30)
        fuel = np.ones(n)
        if self.uvs is not None and (self.fuel_map is not None or self.propagation_map is not None):
            uv = np.einsum("ij,ijk->ik", bary, self.uvs[tri])
            if self.fuel_map is not None:
                fuel = np.clip(self.fuel_map.sample(uv), 0.0, 1.0)
            if self.propagation_map is not None:
                accept *= self.ignition.burning(self.propagation_map.sample(uv), time)
            else:
                accept *= self.ignition.burning(np.zeros(n), time)
        else:
            accept *= self.ignition.burning(np.zeros(n), time)
        keep = keep_draw < accept * fuel
        tri, bary = tri[keep], bary[keep]
        return Emission(self.anchor_positions(tri, bary), tri.astype(np.int64), bary, fuel[keep])

    def anchor_positions(self, tri, bary):
        return _barycentric(self.vertices, self.triangles[tri], bary)

    def anchor_velocities(self, tri, bary):
        return _barycentric(self.vertex_velocities, self.triangles[tri], bary)

    def state(self) -> dict:
        return {"vertices": self.vertices, "triangles": self.triangles, "vertex_velocities": self.vertex_velocities}

    def restore(self, state: dict):
        self.triangles = np.asarray(state["triangles"], dtype=np.int64)
        self.vertices = np.asarray(state["vertices"], dtype=float)
        self.vertex_velocities = np.asarray(state["vertex_velocities"], dtype=float)
        self._areas = _triangle_areas(self.vertices, self.triangles)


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
        xy = p[:, :2] + self._nudge
        b = self._bin(xy)
        key = b[:, 0] * self.bins + b[:, 1]
        start, stop = self._bin_start[key], self._bin_start[key + 1]
        count = stop - start
        pair_p = np.repeat(np.arange(idx.size), count)
        pair_t = self._bin_tris[np.repeat(start, count) + np.arange(count.sum())
                                - np.repeat(np.cumsum(count) - count, count)]
        tri = self.vertices[self.triangles[pair_t]]          # (m, 3, 3)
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
        hit &= z > p[pair_p, 2]
        crossings = np.bincount(pair_p[hit], minlength=idx.size)
        inside[idx] = (crossings % 2) == 1
        return inside


class VolumeSource(_EmitterBase):
    """Glimmers born inside a closed mesh, with 3D fuel and propagation maps over its local bounds.

    ``vertices``/``triangles`` are in the source's local space; ``transform`` (4×4, local → world) may
    change every step (``set_transform``). Maps are arrays over the local bounding box, or callables of
    (N, 3) local points (e.g. a gradient, the paper's Figure 3).
    """

    kind = "VOLUME"

    def __init__(self, vertices, triangles, *, transform=None, fuel_map=None, propagation_map=None,
                 propagation_time=0.0, ignition_time=0.0, burn_duration=0.0, glimmer_rate=None,
                 glimmers_per_step=None, resolution=32, name="volume source"):
        super().__init__(glimmer_rate, glimmers_per_step, DEFAULT_VOLUME_GLIMMER_RATE, propagation_time,
                         ignition_time, burn_duration, name)
        self.local_vertices, self.triangles = _check_mesh(vertices, triangles, name)
        resolution = check_number(f"{name} resolution", resolution, low=2, high=256, integer=True)
        self.inside = MeshInsideTest(self.local_vertices, self.triangles)
        lo, hi = self.inside.lo, self.inside.hi
        self.box_min, self.box_max = lo, hi
        self.fuel_map = as_volume_map(fuel_map, lo, hi, f"{name} fuel map")
        self.propagation_map = as_volume_map(propagation_map, lo, hi, f"{name} propagation map")
        self.transform = self._check_transform(np.eye(4) if transform is None else transform)
        self._previous_transform = self.transform
        self._pending_transform = None
        self.topology_changed = False
        # Cells of a coarse grid that may hold inside points (inside centres, dilated by one cell).
        size = np.maximum(hi - lo, 1e-9)
        self.cell = float(size.max() / resolution)
        dims = np.maximum(np.ceil(size / self.cell).astype(int), 1)
        grid = np.stack(np.meshgrid(*[np.arange(d) for d in dims], indexing="ij"), axis=-1).reshape(-1, 3)
        centres = lo + (grid + 0.5) * self.cell
        inside = self.inside(centres).reshape(tuple(dims))
        if not inside.any():
            raise FireSettingsError(f"{name} has no inside: is the mesh closed, with some thickness?")
        dilated = inside.copy()
        for axis in range(3):
            for shift in (1, -1):
                rolled = np.roll(inside, shift, axis=axis)
                edge = [slice(None)] * 3
                edge[axis] = 0 if shift == 1 else -1
                rolled[tuple(edge)] = False
                dilated |= rolled
        self._cells = np.argwhere(dilated).astype(float)
        self._inside_fraction = max(inside.sum() / dilated.sum(), 0.05)

    rate_dimension = 3

    def world_points(self) -> np.ndarray:
        """The mesh's vertices in world space now (for the fire's footprint)."""
        return self.anchor_positions(None, self.local_vertices)

    def measure(self) -> float:
        """What the glimmer rate is per: the enclosed volume in world space, m³ (divergence theorem)."""
        v = self.local_vertices[self.triangles]
        local = abs(float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum())) / 6.0
        return local * abs(float(np.linalg.det(self.transform[:3, :3])))

    def surface_area(self) -> float:
        """The closed mesh's area in world space, m² (what the vortex-particle rate is per)."""
        return float(_triangle_areas(self.world_points(), self.triangles).sum())

    @staticmethod
    def _check_transform(m):
        m = np.asarray(m, dtype=float)
        if m.shape != (4, 4) or not np.all(np.isfinite(m)):
            raise FireSettingsError(f"volume source transform must be a finite 4×4 matrix, got shape {m.shape}")
        return m

    def set_transform(self, matrix):
        self._pending_transform = self._check_transform(matrix)

    def place(self, matrix):
        """Put the source at this transform now, at rest (see SurfaceSource.place)."""
        self.transform = self._previous_transform = self._check_transform(matrix)
        self._pending_transform = None
        self._velocity_matrix = np.zeros((4, 4))

    def begin_step(self, dt):
        self._previous_transform = self.transform
        if self._pending_transform is not None:
            self.transform = self._pending_transform
            self._pending_transform = None
        self._velocity_matrix = (self.transform - self._previous_transform) / dt

    def sample(self, rng, n, time):
        if n <= 0:
            return Emission.empty()
        m = int(np.ceil(n / self._inside_fraction * 1.25)) + 4
        cells = self._cells[rng.integers(0, len(self._cells), m)]
        local = self.box_min + (cells + rng.random((m, 3))) * self.cell
        keep_draw = rng.random(m)
        inside = np.flatnonzero(self.inside(local))[:n]
        local, keep_draw = local[inside], keep_draw[inside]
        fuel = np.ones(len(local)) if self.fuel_map is None else np.clip(self.fuel_map.sample(local), 0, 1)
        prop = np.zeros(len(local)) if self.propagation_map is None else self.propagation_map.sample(local)
        keep = keep_draw < fuel * self.ignition.burning(prop, time)
        local = local[keep]
        return Emission(self.anchor_positions(None, local), np.zeros(len(local), np.int64), local, fuel[keep])

    def anchor_positions(self, _index, local):
        return local @ self.transform[:3, :3].T + self.transform[:3, 3]

    def anchor_velocities(self, _index, local):
        vm = getattr(self, "_velocity_matrix", np.zeros((4, 4)))
        return local @ vm[:3, :3].T + vm[:3, 3]

    def state(self) -> dict:
        return {"transform": self.transform}

    def restore(self, state: dict):
        self.transform = self._check_transform(state["transform"])
