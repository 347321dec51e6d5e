"""Obstacles: meshes the burning gas flows around and cannot fill (issue 11).

An obstacle is a triangle mesh with a signed distance field φ (mesh_distance.py) on a small grid around it:
φ < 0 inside, φ > 0 outside, |∇φ| = 1 near the surface, where the outward normal is n = ∇φ. The surface the
gas meets is φ = thickness: a closed mesh grows by ``thickness``; an open mesh (a plane as a ceiling, a
one-sided wall) has no inside, so it becomes a shell ``thickness`` thick on each side.

Three mechanisms keep the gas out, one per place the fire is made:

1. **The velocity field** (VelocityField, every evaluation): within ``band`` of the surface the gas loses
   its velocity into the obstacle, smoothly: with u_n the surface's own normal speed (moving obstacles push
   the gas), v_n = v·n − u_n and w(φ) = 1 − smoothstep(φ / band) (1 at the surface, 0 at the band's edge),

       blocked = (1 − permeability) · w · max(−v_n, 0),      v ← v + blocked · n + spread term,

   so at the surface the relative normal velocity is max(v_n, 0): none into the obstacle. The spread term
   turns the blocked speed along the surface so the gas keeps its speed (|v_t| becomes
   √(|v_t|² + spread · blocked²)): flames meeting a ceiling run along it instead of stalling. It turns it
   along d = v_t + blocked · e_t: the flow's own tangential part, and the tangential part of the escape
   direction e away from where the gas has been pressing on the surface (ImpactPressure, from the chains
   of the step before), so a plume hitting a ceiling spreads out from where it hits even in still air.
   Where d vanishes (the centre of an impact met head on) the gas stagnates, as a real flow does; the term
   fades smoothly to zero there (d / √(|d|² + (0.05|v|)²)).
2. **The chains** (Simulation, every step): a chain segment or a detached base that would end inside, or
   pass through, the obstacle (a thin plate can be thinner than one chain step) stops where it meets the
   surface, found by sphere tracing along the step with φ, and slides along it for the rest of the step
   (its component into the obstacle removed); a particle left inside is pushed out along n. Particles stay
   ``standoff`` outside the surface.
3. **The density** (voxelize, every frame): glimmers are Gaussians around the chains, so a glimmer just
   under a plate would paint density inside the plate and above it. ``ObstacleShadow`` drops a glimmer's
   contribution to a voxel x from its closest chain point c when x is inside the obstacle (φ(x) below a
   quarter voxel) or the surface lies between them: c behind the tangent plane at x's closest surface
   point, (c − x)·n(x) + φ(x) < −½ voxel. That is exact for pairs closer together than x is to the surface
   (the ball of radius φ(x) around x holds no surface), and it reaches as far as a glimmer does when the
   field is exact that far (ObstacleSettings.shadow).

A static obstacle's field is built once. A moving one keeps its field and moves it (rigid motion: the field
is sampled in the obstacle's frame, and the surface velocity comes from the motion). A deforming one (new
vertices, or a transform that scales or shears) rebuilds it each step, reaching only as far as the velocity
and the chains need (thickness + band) and starting from the previous step's closest triangles; the density
shadow builds the longer field it needs once per voxelized frame. Its surface's normal speed comes from the
change of φ: u_n = −∂φ/∂t.

Which obstacles act is the caller's choice: the engine takes meshes and transforms as plain arrays
(Simulation(..., obstacles=[...]) and voxelize(..., obstacles=[...]) with the same Obstacle objects).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mesh_distance import MeshDistanceField, TrilinearGrid, check_mesh
from .validation import FireSettingsError, StateError, check_number, state_array

_TINY = 1e-12


@dataclass(frozen=True)
class ObstacleSettings:
    """How one obstacle acts on the fire. Lengths in metres."""

    thickness: float = 0.02
    """Added around the surface (Blender's Collision Thickness Outer): a closed mesh grows by it; an open one
    (a plane, a wall) becomes a shell this thick on each side."""
    permeability: float = 0.0
    """Share of the gas velocity into the obstacle that passes anyway (Blender's Collision Permeability):
    0 is solid. Chains and density are kept out whatever it is."""
    band: float = 0.1
    """Distance from the surface over which the velocity into the obstacle fades out. About one chain
    segment (chain_step × rising speed, 0.15 m by default) lets chains bend before they reach the surface."""
    spread: float = 1.0
    """Share of the blocked speed turned along the surface: 1 keeps the gas's speed (flames run along a
    ceiling), 0 only removes the speed into the obstacle (the gas piles up against it)."""
    standoff: float = 0.01
    """Chain particles are kept at least this far outside the surface."""
    shadow: float = 0.25
    """How far from the surface the distance field is exact (beyond the thickness), for the density shadow
    test: at least as far as a frame's glimmers reach (about 0.21 m for the default density settings;
    voxelize says so when a frame's glimmers reach farther)."""
    spacing: float = 0.0
    """Node spacing of the distance grid; 0 picks the mesh's longest side / ``resolution``, at most band / 2
    (band / 2 for a deforming obstacle, whose field is rebuilt every step)."""
    resolution: int = 40
    """Nodes along the mesh's longest side when ``spacing`` is 0."""

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "thickness", check_number("obstacle thickness", self.thickness, low=0, high=100))
        set_(self, "permeability", check_number("obstacle permeability", self.permeability, low=0, high=1))
        set_(self, "band", check_number("obstacle band", self.band, low=0, high=100, low_open=True))
        set_(self, "spread", check_number("obstacle spread", self.spread, low=0, high=1))
        set_(self, "standoff", check_number("obstacle standoff", self.standoff, low=0, high=self.band))
        set_(self, "shadow", check_number("obstacle shadow", self.shadow, low=0, high=100))
        set_(self, "spacing", check_number("obstacle spacing", self.spacing, low=0, high=100))
        set_(self, "resolution", check_number("obstacle resolution", self.resolution, low=4, high=512, integer=True))

    @property
    def reach(self) -> float:
        """Distance from the mesh's own surface within which the field must be exact."""
        return self.thickness + max(self.band, self.shadow)


@dataclass
class SurfaceSample:
    """φ and n of one obstacle at the rows ``rows`` of ``count`` points (the rows inside its box)."""

    count: int
    rows: np.ndarray
    phi: np.ndarray
    normal: np.ndarray
    far: float
    """φ of every point outside ``rows`` is at least this."""

    def lookup(self, rows):
        """φ (a lower bound outside the sampled rows) and n at the given rows."""
        phi = np.full(self.count, self.far)
        phi[self.rows] = self.phi
        normal = np.zeros((self.count, 3))
        normal[self.rows] = self.normal
        return phi[rows], normal[rows]


def field_spacing(settings: ObstacleSettings, world_vertices, deforming: bool = False) -> float:
    """Node spacing of the distance field of an obstacle whose mesh is at ``world_vertices`` (see
    ObstacleSettings.spacing)."""
    if settings.spacing > 0:
        return settings.spacing
    if deforming:  # rebuilt every step: as coarse as still resolves the band
        return settings.band / 2
    longest = float(np.ptp(world_vertices, axis=0).max())
    return min(max(longest, settings.band) / settings.resolution, settings.band / 2)


def _check_transform(matrix, name):
    m = np.asarray(matrix, dtype=float)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise FireSettingsError(f"{name} transform must be a finite 4×4 matrix, got shape {m.shape}")
    if abs(np.linalg.det(m[:3, :3])) < 1e-12:
        raise FireSettingsError(f"{name} transform is singular (a zero scale flattens the obstacle)")
    return m


def _is_rigid(matrix, tolerance=1e-6) -> bool:
    r = matrix[:3, :3]
    return bool(np.allclose(r @ r.T, np.eye(3), atol=tolerance) and np.linalg.det(r) > 0)


def _smooth_weight(phi, band):
    """1 at and inside the surface (φ ≤ 0), 0 from φ ≥ band on, smoothstep between."""
    s = np.minimum(np.maximum(phi * (1.0 / band), 0.0), 1.0)
    return 1.0 - s * s * (3.0 - 2.0 * s)


class ImpactPressure:
    """Where the gas has lately been pressing against an obstacle: P, peak 1, on a coarse grid over the
    obstacle's field (its frame). The blocked speeds of the chains' last step are splatted onto the grid,
    smoothed (σ ≈ 3 field spacings) and normalised; the gas pressed against a surface escapes away from
    where P is high, along e = −∇P · σ / (P + 0.05), at most unit length (zero at the impact's centre, where
    a real flow stagnates, pointing outward around it). It is what turns a plume hitting a ceiling into a
    ceiling jet that spreads from where the plume hits, whatever the turbulence.
    """

    _PASSES = 4  # [1, 2, 1] / 4 smoothing passes per axis: variance ½ cell² each

    def __init__(self, field: MeshDistanceField):
        self.spacing = 2.0 * field.spacing
        self.origin = field.origin.copy()
        extent = (np.asarray(field.shape) - 1) * field.spacing
        self.shape = tuple(int(n) for n in np.ceil(extent / self.spacing).astype(np.int64) + 1)
        self.scale = self.spacing * np.sqrt(0.5 * self._PASSES)
        self.pressure = np.zeros(self.shape)
        self.impacts = np.zeros(self.shape)
        self.active = False
        self._grid = TrilinearGrid(self.pressure, self.origin, self.spacing)

    def fits(self, field: MeshDistanceField) -> bool:
        return (
            np.allclose(self.origin, field.origin)
            and self.spacing == 2.0 * field.spacing
            and np.all(
                self.origin + (np.asarray(self.shape) - 1) * self.spacing
                >= field.origin + (np.asarray(field.shape) - 1) * field.spacing - 1e-9
            )
        )

    def deposit(self, local_points, blocked):
        ijk = np.rint((local_points - self.origin) / self.spacing).astype(np.int64)
        np.clip(ijk, 0, np.asarray(self.shape) - 1, out=ijk)
        np.add.at(self.impacts, tuple(ijk.T), blocked)

    def update(self):
        """The last step's impacts become the pressure of the next."""
        if not self.impacts.any():
            if self.active:
                self.pressure = np.zeros(self.shape)
                self.active = False
                self._grid = TrilinearGrid(self.pressure, self.origin, self.spacing)
            return
        # Smooth only the block the impacts spread into (PASSES cells around them): the rest stays zero.
        hit = np.nonzero(self.impacts)
        block = tuple(slice(max(int(c.min()) - self._PASSES, 0), int(c.max()) + self._PASSES + 1) for c in hit)
        p = self.impacts[block]
        for axis in range(3):
            lo = tuple(slice(None, -1) if a == axis else slice(None) for a in range(3))
            hi = tuple(slice(1, None) if a == axis else slice(None) for a in range(3))
            for _ in range(self._PASSES):
                q = 0.5 * p
                q[hi] += 0.25 * p[lo]
                q[lo] += 0.25 * p[hi]
                p = q
        self.pressure = np.zeros(self.shape)
        self.pressure[block] = p / p.max()
        self.active = True
        self.impacts = np.zeros(self.shape)
        self._grid = TrilinearGrid(self.pressure, self.origin, self.spacing)

    def escape(self, local_points):
        """(N, 3) escape directions e in the field's frame (see the class docstring)."""
        value, gradient = self._grid.sample(local_points)
        e = gradient * (-self.scale / (value + 0.05))[:, None]
        length = np.sqrt(np.einsum("ij,ij->i", e, e))
        return e / np.maximum(length, 1.0)[:, None]

    def state(self) -> dict:
        return {"pressure": self.pressure, "impacts": self.impacts}

    def restore(self, state: dict):
        if tuple(np.shape(state["pressure"])) == self.shape:
            self.pressure = np.array(state["pressure"], dtype=float)
            self.impacts = np.array(state["impacts"], dtype=float)
            self.active = bool(self.pressure.max() > 0)
            self._grid = TrilinearGrid(self.pressure, self.origin, self.spacing)


class Obstacle:
    """A mesh the gas flows around (see the module docstring).

    ``vertices`` (V, 3) are in the obstacle's local space and ``transform`` (4×4, local → world) places it,
    like a Blender object's mesh and matrix_world. Per step, before ``Simulation.step``:
    ``set_transform(matrix)`` moves it (a rigid motion keeps the field; scaling rebuilds it) and
    ``set_geometry(vertices)`` deforms it (rebuilds the field). ``place`` puts it somewhere at rest.
    """

    def __init__(
        self, vertices, triangles, *, transform=None, settings: ObstacleSettings | None = None, name: str = "obstacle"
    ):
        self.name = name
        self.settings = settings or ObstacleSettings()
        if not isinstance(self.settings, ObstacleSettings):
            raise FireSettingsError(f"{name} settings must be ObstacleSettings, got {type(self.settings).__name__}")
        self.local_vertices, self.triangles = check_mesh(vertices, triangles, name)
        self.transform = _check_transform(np.eye(4) if transform is None else transform, name)
        self._pending_transform = None
        self._pending_vertices = None
        self.rebuilds = 0
        self.recording = False
        """While True (the simulation's chain tracing), deflect records where the gas meets the surface."""
        self.deforming = False
        self.pressure = None
        self._build()
        self._rest()
        self._set_motion()

    # ------------------------------------------------------------------ geometry
    def _world_vertices(self):
        return self.local_vertices @ self.transform[:3, :3].T + self.transform[:3, 3]

    def _spacing(self, world, deforming=False):
        return field_spacing(self.settings, world, deforming)

    def _build(self, deforming: bool = False):
        """A new field of the mesh as it is now in world space; the field's frame is the world now.

        A deforming obstacle's field (rebuilt every step) reaches only as far as the velocity needs
        (thickness + band), has a little room to move in, and starts from the previous step's closest
        triangles; the density shadow, needed once a frame, builds its longer reach on demand
        (shadow_sample).
        """
        world = self._world_vertices()
        s = self.settings
        spacing = self._spacing(world, deforming)
        previous = self.field if deforming and self.deforming else None
        if previous is not None and abs(previous.spacing - spacing) < 1e-12 * max(spacing, 1.0):
            self.field = previous.deformed(world, self.triangles)
        elif deforming:
            self.field = MeshDistanceField(
                world, self.triangles, spacing, s.thickness + s.band + spacing, name=self.name, margin=2 * spacing
            )
        else:
            self.field = MeshDistanceField(world, self.triangles, spacing, s.reach, name=self.name)
        self.deforming = deforming
        self._field_built(world, self.transform)
        self.rebuilds += 1

    def _field_built(self, world_vertices, transform):
        if self.pressure is None or not self.pressure.fits(self.field):
            self.pressure = ImpactPressure(self.field)
        self._field_vertices = world_vertices  # the mesh in the field's frame
        self._field_transform = transform  # transform the field was built at
        self._shadow_field = None

    def _rest(self):
        """No motion during the last step (surface velocity zero)."""
        self._motion = np.eye(4)  # world ← field frame, rigid
        self._motion_inverse = np.eye(4)
        self._velocity_matrix = np.zeros((4, 4))  # world velocity of a world point: A·[x, 1]
        self._previous_field = None  # (field, motion inverse) before a rebuild, for ∂φ/∂t
        self._dt = 1.0

    def _set_motion(self):
        motion = self.transform @ np.linalg.inv(self._field_transform)
        self._motion = motion
        self._motion_inverse = np.linalg.inv(motion)
        f = self.field
        lo, hi = f.origin, f.origin + (np.asarray(f.shape) - 1) * f.spacing
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        world = corners @ motion[:3, :3].T + motion[:3, 3]
        self._bounds = (world.min(axis=0), world.max(axis=0))
        self._moved = not np.allclose(motion, np.eye(4), rtol=0, atol=1e-12)
        mesh = self._field_vertices @ motion[:3, :3].T + motion[:3, 3]
        self._mesh_bounds = (mesh.min(axis=0), mesh.max(axis=0))

    @property
    def closed(self) -> bool:
        """Whether the mesh has an inside (else it is a shell of the thickness around the surface)."""
        return self.field.closed

    def set_transform(self, matrix):
        """The obstacle's transform for the next step (it moves there during the step)."""
        self._pending_transform = _check_transform(matrix, self.name)

    def set_geometry(self, vertices, triangles=None):
        """New local vertices (and optionally triangles) for the next step: the field is rebuilt."""
        v, t = check_mesh(vertices, self.triangles if triangles is None else triangles, self.name)
        self._pending_vertices = (v, t)

    def place(self, transform=None, vertices=None, triangles=None):
        """Put the obstacle here now, at rest (for starting a simulation part-way through a shot)."""
        if vertices is not None or triangles is not None:
            self.local_vertices, self.triangles = check_mesh(
                self.local_vertices if vertices is None else vertices,
                self.triangles if triangles is None else triangles,
                self.name,
            )
            rebuild = True
        else:
            rebuild = False
        if transform is not None:
            self.transform = _check_transform(transform, self.name)
        self._pending_transform = self._pending_vertices = None
        if rebuild or self.deforming or not _is_rigid(self.transform @ np.linalg.inv(self._field_transform)):
            self._build()
        self._rest()
        self._set_motion()

    def set_settings(self, settings: ObstacleSettings):
        """New settings (e.g. animated); the field is rebuilt only when its spacing or reach must change."""
        if not isinstance(settings, ObstacleSettings):
            raise FireSettingsError(f"{self.name} settings must be ObstacleSettings, got {type(settings).__name__}")
        self.settings = settings
        self._shadow_field = None  # its reach may have changed
        world = self._world_vertices()
        spacing = self._spacing(world, self.deforming)
        needed = settings.thickness + settings.band + spacing if self.deforming else settings.reach
        if needed > self.field.exact_radius + 1e-12 or abs(spacing - self.field.spacing) > 1e-12 * spacing:
            self._build(self.deforming)
            self._rest()
            self._set_motion()

    def begin_step(self, dt: float):
        """Apply the pending motion or deformation; derive the surface velocity over the step of dt seconds."""
        self.pressure.update()
        previous_motion_inverse = self._motion_inverse
        old_field = self.field
        self._rest()
        self._dt = dt
        moved = self._pending_transform is not None
        deformed = self._pending_vertices is not None
        if not (moved or deformed):
            self._set_motion()
            return
        if deformed:
            self.local_vertices, self.triangles = self._pending_vertices
        if moved:
            self.transform = self._pending_transform
        self._pending_transform = self._pending_vertices = None
        if deformed or not _is_rigid(self.transform @ np.linalg.inv(self._field_transform)):
            self._build(deforming=True)
            self._set_motion()
            self._previous_field = (old_field, previous_motion_inverse)
        else:
            self._set_motion()
            # A field-frame point y is at M_old·y before and M_new·y after: velocity (M_new − M_old)·M_new⁻¹·x.
            old_motion = np.linalg.inv(previous_motion_inverse)
            self._velocity_matrix = (self._motion - old_motion) @ self._motion_inverse / dt

    # ------------------------------------------------------------------ queries
    def world_bounds(self):
        """(lo, hi) world box outside which the obstacle does nothing (its field's grid, moved)."""
        return self._bounds

    def _to_field(self, points):
        p = np.asarray(points, dtype=float)
        if self._moved:
            mi = self._motion_inverse
            return p @ mi[:3, :3].T + mi[:3, 3]
        return p

    def sample(self, points):
        """Distance to the surface φ (N,) (the thickness taken off: negative inside), unit outward normal
        (N, 3) (zero where φ is beyond the field's reach) and the surface's normal speed (N,) at world points."""
        p = np.asarray(points, dtype=float)
        local = self._to_field(p)
        raw, gradient = self.field.sample(local)
        if self._moved:
            gradient = gradient @ self._motion[:3, :3].T
        norm = np.sqrt(np.einsum("ij,ij->i", gradient, gradient))
        normal = gradient / np.maximum(norm, 1e-6)[:, None]
        normal[norm < 1e-6] = 0.0
        speed = self._normal_speed(p, local, raw, normal)
        return raw - self.settings.thickness, normal, speed

    def shadow_sample(self, points):
        """φ (N,) and n (N, 3) at world points from a field exact out to the density shadow's reach."""
        if self._shadow_field is None:
            if self.field.exact_radius >= self.settings.reach - 1e-12:
                self._shadow_field = self.field
            else:
                self._shadow_field = MeshDistanceField(
                    self._field_vertices, self.triangles, self.field.spacing, self.settings.reach, name=self.name
                )
        raw, gradient = self._shadow_field.sample(self._to_field(points))
        if self._moved:
            gradient = gradient @ self._motion[:3, :3].T
        norm = np.sqrt(np.einsum("ij,ij->i", gradient, gradient))
        normal = gradient / np.maximum(norm, 1e-6)[:, None]
        normal[norm < 1e-6] = 0.0
        return raw - self.settings.thickness, normal

    def shadow_bounds(self):
        """(lo, hi) world box outside which the density shadow field reads beyond its reach."""
        lo, hi = self._mesh_bounds
        reach = self.settings.reach + 2 * self.field.spacing
        return lo - reach, hi + reach

    def distance(self, points):
        """φ (N,) at world points: distance to the surface, the thickness taken off (negative inside)."""
        return self.field.distance(self._to_field(points)) - self.settings.thickness

    def _normal_speed(self, p, local, raw, normal):
        if self._previous_field is not None:
            old_field, old_inverse = self._previous_field
            old_raw = old_field.distance(p @ old_inverse[:3, :3].T + old_inverse[:3, 3])
            # Level sets move along n at −∂φ/∂t; beyond either field's reach the values are clamped, not moving.
            reach = min(old_field.exact_radius, self.field.exact_radius)
            valid = (np.abs(old_raw) < reach) & (np.abs(raw) < reach)
            return np.where(valid, -(raw - old_raw) / self._dt, 0.0)
        a = self._velocity_matrix
        if not a.any():
            return np.zeros(p.shape[0])
        velocity = p @ a[:3, :3].T + a[:3, 3]
        return np.einsum("ij,ij->i", velocity, normal)

    def _near(self, points, reach=None):
        """Rows of points inside the box where the obstacle acts (the mesh's box grown by ``reach``, or by
        the field's reach)."""
        if reach is None:
            lo, hi = self.world_bounds()
        else:
            lo, hi = self._mesh_bounds[0] - reach, self._mesh_bounds[1] + reach
        return np.flatnonzero(np.all((points >= lo) & (points <= hi), axis=1))

    def deflect(self, points, velocity):
        """The velocity (N, 3) at points with its part into the obstacle removed near it (module docstring, 1)."""
        s = self.settings
        rows = self._near(points, s.thickness + s.band)  # outside this box, φ ≥ band: no deflection
        if rows.size == 0:
            self.last_sample = SurfaceSample(len(points), rows, np.zeros(0), np.zeros((0, 3)), s.band)
            return velocity
        phi, n, u_n = self.sample(points[rows])
        self.last_sample = SurfaceSample(len(points), rows, phi, n, s.band)
        near = np.flatnonzero((phi < s.band) & n.any(axis=1))
        if near.size == 0:
            return velocity
        rows, phi, n, u_n = rows[near], phi[near], n[near], u_n[near]
        v = velocity[rows]
        along = np.einsum("ij,ij->i", v, n)
        blocked = (1.0 - s.permeability) * _smooth_weight(phi, s.band) * np.maximum(u_n - along, 0.0)
        out = v + blocked[:, None] * n
        hit = np.flatnonzero(blocked > 0)  # where gas meets the surface (the rest passes)
        if s.spread > 0 and hit.size:
            v, n, b = v[hit], n[hit], blocked[hit]
            tangential = v - along[hit, None] * n
            t2 = np.einsum("ij,ij->i", tangential, tangential)
            gain = np.sqrt(t2 + s.spread * b * b) - np.sqrt(t2)
            # Turned along the flow's own tangential part and away from where the gas presses hardest.
            direction = tangential
            if self.pressure.active:
                escape = self.pressure.escape(self._to_field(points[rows[hit]]))
                if self._moved:
                    escape = escape @ self._motion[:3, :3].T
                escape -= np.einsum("ij,ij->i", escape, n)[:, None] * n
                direction = tangential + b[:, None] * escape
            d2 = np.einsum("ij,ij->i", direction, direction)
            speed2 = np.einsum("ij,ij->i", v, v)
            out[hit] += direction * (gain / np.sqrt(d2 + 0.0025 * speed2 + _TINY))[:, None]
        if self.recording and hit.size:
            self.pressure.deposit(self._to_field(points[rows[hit]]), blocked[hit])
        velocity = velocity.copy()
        velocity[rows] = out
        return velocity

    def constrain(self, start, end, start_sample: SurfaceSample | None = None, iterations: int = 6):
        """Steps start → end (M, 3) stopped at the surface and slid along it; particles left inside pushed
        out (module docstring, 2). Returns the new ends.

        ``start_sample``: this obstacle's sample of points whose first M rows are ``start`` (``last_sample``
        after deflecting the velocity there), which saves sampling the starts again.
        """
        s = self.settings
        end = np.array(end, dtype=float)
        start = np.asarray(start, dtype=float)
        reach = s.thickness + s.standoff
        lo, hi = self._mesh_bounds[0] - reach, self._mesh_bounds[1] + reach
        step = end - start
        # Steps whose box misses the mesh's box (grown by what keeps particles off it) are free.
        rows = np.flatnonzero(np.all((np.maximum(start, end) >= lo) & (np.minimum(start, end) <= hi), axis=1))
        if rows.size == 0:
            return end
        if start_sample is not None and start_sample.count >= len(start):
            phi_start, normal_start = start_sample.lookup(rows)
            # A step shorter than its start's clear distance cannot reach the surface.
            length = np.sqrt(np.einsum("ij,ij->i", step[rows], step[rows]))
            reachable = phi_start - s.standoff < length
            rows, phi_start, normal_start = rows[reachable], phi_start[reachable], normal_start[reachable]
            if rows.size == 0:
                return end
            phi_end = self.distance(end[rows])
        else:
            m = rows.size
            phi = self.distance(np.concatenate([end[rows], start[rows]]))
            phi_end, phi_start, normal_start = phi[:m], phi[m:], None
        length = np.sqrt(np.einsum("ij,ij->i", step[rows], step[rows]))
        # Free: the end is clear, and the two clear balls around start and end cover the whole step.
        free = (phi_end >= s.standoff) & (phi_start + phi_end - 2 * s.standoff >= length)
        rows, length, clear = rows[~free], length[~free], phi_start[~free] - s.standoff
        if rows.size == 0:
            return end
        direction = step[rows] / np.maximum(length, _TINY)[:, None]
        # Where the step meets the surface, at distance t along it. From a start on the surface's skin
        # (within band / 2), the surface is taken as the tangent plane there: t = clear / (approach speed).
        # Other steps are sphere traced: advanced by the clear distance (no surface is closer) until they
        # reach the surface or end; starting off the skin, that takes a few iterations even at a slant.
        skin = np.flatnonzero(clear < 0.5 * s.band)
        if normal_start is None:
            normal_skin = self.sample(start[rows[skin]])[1]
        else:
            normal_skin = normal_start[~free][skin]
        approach = -np.einsum("ij,ij->i", direction[skin], normal_skin)
        t = np.minimum(np.maximum(clear, 0.0), length)
        t[skin] = np.where(
            approach > 1e-9,
            np.minimum(np.maximum(clear[skin], 0.0) / np.maximum(approach, 1e-9), length[skin]),
            length[skin],
        )
        on_skin = np.zeros(rows.size, bool)
        on_skin[skin] = True
        tolerance = max(0.05 * s.standoff, 1e-5)
        active = np.flatnonzero(~on_skin & (t < length))
        for _ in range(iterations):
            if active.size == 0:
                break
            clear = self.distance(start[rows[active]] + t[active, None] * direction[active]) - s.standoff
            reached = clear < tolerance
            t[active] = np.minimum(t[active] + np.maximum(clear, 0.0), length[active])
            active = active[~reached & (t[active] < length[active])]
        # Stopped steps slide: the rest of the step, less its part into the surface.
        stopped = np.flatnonzero(t < length)
        new = end[rows]
        if stopped.size:
            at = start[rows[stopped]] + t[stopped, None] * direction[stopped]
            n = self.sample(at)[1]
            rest = (length[stopped] - t[stopped])[:, None] * direction[stopped]
            into = np.minimum(np.einsum("ij,ij->i", rest, n), 0.0)
            new[stopped] = at + rest - into[:, None] * n
        # Whatever ends closer than the standoff (a slide along a concave surface, a start inside a moving
        # obstacle) goes out along the normal; twice, for points near edges, where the normal turns.
        for _ in range(2):
            phi, n, _ = self.sample(new)
            low = np.flatnonzero(phi < s.standoff - tolerance)
            if low.size == 0:
                break
            new[low] += (s.standoff - phi[low])[:, None] * n[low]
        end[rows] = new
        return end

    # ------------------------------------------------------------------ state
    def state(self) -> dict:
        """Everything a resumed simulation needs to go on bit for bit: the mesh and transform, the transform
        the field was built at (its grid's alignment shapes every value read from it), a deforming
        obstacle's field itself, and the impact pressure."""
        out = {
            "transform": self.transform,
            "vertices": self.local_vertices,
            "triangles": self.triangles,
            "field_transform": self._field_transform,
            "field_vertices": self._field_vertices,
            "deforming": np.array(self.deforming),
        }
        if self.deforming:
            out.update({f"field/{k}": v for k, v in self.field.state().items()})
        out.update({f"pressure/{k}": v for k, v in self.pressure.state().items()})
        return out

    def checked_state(self, state: dict, prefix: str = "") -> dict:
        """``state`` (as ``state()`` wrote it, keys after ``prefix``) checked and converted, ready for
        ``set_state``: every array present and of fitting shapes, triangles naming vertices, finite transforms,
        a deforming obstacle's field and the impact pressure readable. Raises StateError; changes nothing."""
        sizes = {}
        vertices = state_array(state, f"{prefix}vertices", float, ("V", 3), sizes)
        triangles = state_array(state, f"{prefix}triangles", np.int64, ("T", 3), sizes)
        if triangles.size and (triangles.min() < 0 or triangles.max() >= len(vertices)):
            raise StateError(f"{prefix}triangles in the saved state name vertices the obstacle does not have")
        out = {
            "vertices": vertices,
            "triangles": triangles,
            "field_vertices": state_array(state, f"{prefix}field_vertices", float, ("V", 3), sizes),
            "deforming": bool(state_array(state, f"{prefix}deforming", bool, (), sizes)),
        }
        for key in ("transform", "field_transform"):
            try:
                out[key] = _check_transform(state_array(state, f"{prefix}{key}", float, (4, 4), sizes), self.name)
            except FireSettingsError as exc:
                raise StateError(f"{prefix}{key} in the saved state cannot be used: {exc}") from None
        if out["deforming"]:
            field = {k[len(prefix) + 6 :]: v for k, v in state.items() if k.startswith(f"{prefix}field/")}
            try:
                numbers = state_array(field, "numbers", float, (5,), {})
                state_array(field, "values", np.float32, ("X", "Y", "Z"), {})
                state_array(field, "origin", float, (3,), {})
                state_array(field, "owner", np.int64, ("N",), {})
            except StateError as exc:
                raise StateError(f"{prefix}field/: {exc}") from None
            if numbers[0] <= 0:
                raise StateError(f"{prefix}field/numbers in the saved state has a spacing of {numbers[0]}")
            out["field"] = MeshDistanceField.from_state(field, self.name)
        pressure = {k[len(prefix) + 9 :]: v for k, v in state.items() if k.startswith(f"{prefix}pressure/")}
        pressure_keys = ("pressure", "impacts")
        grid = {}  # both on one grid; the one rebuilt with the field takes them if it has that shape too
        try:
            out["pressure"] = {key: state_array(pressure, key, float, ("X", "Y", "Z"), grid) for key in pressure_keys}
        except StateError as exc:
            raise StateError(f"{prefix}pressure/: {exc}") from None
        return out

    def restore(self, state: dict):
        """Continue from ``state()``'s arrays (checked first: raises StateError, changing nothing)."""
        self.set_state(self.checked_state(state))

    def set_state(self, checked: dict):
        """Take a state from ``checked_state`` (it cannot fail)."""
        self.local_vertices = checked["vertices"]
        self.triangles = checked["triangles"]
        self.transform = checked["transform"]
        self._pending_transform = self._pending_vertices = None
        field_transform, field_vertices = checked["field_transform"], checked["field_vertices"]
        self.deforming = checked["deforming"]
        if self.deforming:
            self.field = checked["field"]
        elif not (
            np.array_equal(field_transform, self._field_transform)
            and np.array_equal(field_vertices, self._field_vertices)
        ):
            self.field = MeshDistanceField(
                field_vertices, self.triangles, self._spacing(field_vertices), self.settings.reach, name=self.name
            )
        self._field_built(field_vertices, field_transform)
        self._rest()
        self._set_motion()
        self.pressure.restore(checked["pressure"])

    def describe(self) -> dict:
        """Everything the obstacle is made of, as arrays and plain values (for a bake's fingerprint)."""
        out = {"name": self.name, **{f"state/{k}": v for k, v in self.state().items()}}
        out.update({f"settings/{k}": getattr(self.settings, k) for k in self.settings.__dataclass_fields__})
        return out


# ---------------------------------------------------------------------------------------------- several
def deflect_all(obstacles, points, velocity):
    for obstacle in obstacles:
        velocity = obstacle.deflect(points, velocity)
    return velocity


def constrain_all(obstacles, start, end, start_samples=None):
    """Steps start → end kept out of every obstacle in turn; ``start_samples`` as Obstacle.constrain's,
    one per obstacle."""
    for i, obstacle in enumerate(obstacles):
        end = obstacle.constrain(start, end, None if start_samples is None else start_samples[i])
    return end


# ---------------------------------------------------------------------------------------------- density
class ObstacleShadow:
    """The density shadow test of voxelize (module docstring, 3), for the tiles of one frame's grid.

    For every voxel of the tiles that meet an obstacle's box it holds φ and n of the nearest obstacle at
    the voxel's centre (``tile_coords``: (T, 3) the voxelizer's tiles, e.g. one slab's). The tiles and the
    segments are in the grid's own space (an oriented domain's); obstacles, φ and n are in the world, so
    tiles and segments are taken into the world (``grid.grid_to_world``) before they meet them. ``visible`` answers,
    for (voxel, closest chain point) pairs, whether the glimmer may put density in the voxel: not inside an
    obstacle, and not with the voxel's closest surface point between them. That test is exact for pairs
    closer together than the voxel is to the surface, so it needs the distance field exact as far as a
    glimmer reaches: ``reach`` (density settings and voxel size) must not exceed any obstacle's shadow.
    """

    def __init__(self, obstacles, grid, tile_coords, tile_edge: int, reach: float):
        self.obstacles = list(obstacles)
        for o in self.obstacles:
            if o.settings.shadow < reach:
                raise FireSettingsError(
                    f"{o.name} shadow ({o.settings.shadow:g} m) is shorter than the glimmers' "
                    f"reach on this grid ({reach:.3g} m): set its ObstacleSettings.shadow to "
                    f"at least {reach:.3g}"
                )
        self.grid = grid
        self.tolerance = 0.5 * grid.voxel_size
        # Voxels this close to the surface count as inside: the trilinear field can read a little outside
        # a curved surface (about spacing² / (8 · radius of curvature)).
        self.clearance = 0.25 * grid.voxel_size
        self.voxels_per_tile = tile_edge**3
        h = grid.voxel_size
        dmin = np.asarray(grid.domain_min)
        tile_coords = np.asarray(tile_coords, np.int64)
        tile_lo = dmin + tile_coords * (tile_edge * h)
        tile_hi = tile_lo + tile_edge * h
        if grid.grid_to_world is not None:  # the tiles' world boxes (of their turned corners)
            rotation = grid.matrix[:3, :3]
            centre = grid.to_world(0.5 * (tile_lo + tile_hi))
            half = np.abs(rotation) @ np.full(3, 0.5 * tile_edge * h)
            tile_lo, tile_hi = centre - half, centre + half
        near = np.zeros(len(tile_coords), bool)
        for obstacle in self.obstacles:
            lo, hi = obstacle.shadow_bounds()
            near |= np.all((tile_hi >= lo) & (tile_lo <= hi), axis=1)
        self.slot = np.full(len(tile_coords), -1, np.int64)
        tiles_near = np.flatnonzero(near)
        self.slot[tiles_near] = np.arange(tiles_near.size)
        local = np.stack(np.unravel_index(np.arange(self.voxels_per_tile), (tile_edge,) * 3), axis=1)
        ijk = (tile_coords[tiles_near, None, :] * tile_edge + local[None]).reshape(-1, 3)
        centres = grid.voxel_centres(ijk)
        phi = np.full(centres.shape[0], np.inf)
        normal = np.zeros_like(centres)
        for obstacle in self.obstacles:
            lo, hi = obstacle.shadow_bounds()
            rows = np.flatnonzero(np.all((centres >= lo) & (centres <= hi), axis=1))
            if rows.size == 0:
                continue
            p, n = obstacle.shadow_sample(centres[rows])
            closer = p < phi[rows]
            phi[rows[closer]] = p[closer]
            normal[rows[closer]] = n[closer]
        # Per near voxel: φ, and the point p − φ·n... kept as the plane offset: the test is n·c < n·x − φ − tol.
        self.phi = phi
        self.normal = np.ascontiguousarray(normal.T)  # (3, V)
        self.offset = np.einsum("ij,ij->i", normal, centres) - phi - self.tolerance
        self.near_voxels = int(centres.shape[0])

    def use_segments(self, midpoints, directions):
        """The frame's glimmer segments ((G, S, 3) midpoints and start → end vectors in the grid's space), for
        points_on_segments (which gives them in the world)."""
        midpoints, directions = midpoints.reshape(-1, 3), directions.reshape(-1, 3)
        if self.grid.grid_to_world is not None:
            rotation = self.grid.matrix[:3, :3]
            midpoints = self.grid.to_world(midpoints).astype(midpoints.dtype)
            directions = (directions @ rotation.T).astype(directions.dtype)
        self._mid = np.ascontiguousarray(midpoints.T)
        self._dir = np.ascontiguousarray(directions.T)

    def points_on_segments(self, segment, along):
        """(3, m) world points at fraction ``along`` of flat segments ``segment`` (index glimmer · S + segment)."""
        t = along - 0.5
        return self._mid.take(segment, axis=1) + self._dir.take(segment, axis=1) * t

    def visible(self, bins, closest):
        """(P,) bool: may glimmers put density in voxels ``bins`` (compact tile number · tile voxels + index
        in the tile) from their closest chain points? ``closest(rows)`` gives those points (3, m) for the
        rows that need them."""
        rows = self.slot[bins // self.voxels_per_tile]
        keep = np.ones(bins.size, bool)
        check = np.flatnonzero(rows >= 0)
        if check.size == 0:
            return keep
        v = rows[check] * self.voxels_per_tile + bins[check] % self.voxels_per_tile
        c = closest(check)
        n = self.normal[:, v]
        # Behind the tangent plane at the voxel's closest surface point p: n·(c − p) < −tolerance.
        behind = n[0] * c[0]
        behind += n[1] * c[1]
        behind += n[2] * c[2]
        keep[check] = (behind >= self.offset[v]) & (self.phi[v] >= self.clearance)
        return keep
