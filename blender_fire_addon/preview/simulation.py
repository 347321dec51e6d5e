"""The engine stepped to whatever frame the live preview shows (no bpy).

Frames follow the bake's timing: with ``n`` steps per frame and the fire starting at frame ``s``, frame
``f`` shows the state after ``(f − s + 1)·n`` steps. To show a frame, the simulation continues from the
latest state it knows before it — the one it holds, a cached one, or the empty start — and steps forward.

What the bake does exactly and the preview only approximates: the bake reads the scene at every step's own
(sub)frame; a frame-change handler cannot change the frame, so the preview reads it once, at the frame it
is asked for, and uses that for every step it takes to get there. Moving emitters are interpolated from
the state's geometry to the frame's, so their speed (the paper's virtual wind) is spread evenly over the
steps; moving obstacles likewise (their transforms interpolated rigidly when both ends are rigid, so their
distance fields are kept), deforming ones vertex by vertex. Frames reached one at a time from the start are
*exact* in that sense; longer jumps hold the scene
still on the way. A jump further than the fire's memory (the longest life of a glimmer or a vortex) does
not re-simulate everything before it: it starts an empty fire that long before the frame, which looks the
same but differs in its random details. Everything is deterministic: the same frame, reached from the same
state with the same inputs, gives the same glimmers.
"""

from __future__ import annotations

import math

import numpy as np

from ..core import FireSettings, PointGeometry, Simulation, SourceGeometry, VelocityField
from ..scene.inputs import ObstacleGeometry, StepInput, apply_step
from .cache import CachedState, StateCache

MAX_SETTLE_FRAMES = 240
"""Longest run a jump re-simulates: bounds the time one frame change can take, whatever the settings."""

FLOW_SEEDS_PER_RING = 8
FLOW_SEED_RINGS = (0.4, 0.8)
"""Flow lines start on two rings around each primitive (shares of its radius), across its axis."""


def settle_frames(settings: FireSettings, steps_per_frame: int) -> int:
    """Frames after which an empty fire looks like one that always burned: every glimmer and vortex alive
    then was born after its start."""
    g, v = settings.glimmers, settings.vortices
    glimmer_life = (2 * g.max_length[1] - 1) * g.length_interval[1]
    vortex_life = v.lifetime[1] if (v.per_step[1] > 0 if v.per_step is not None else v.rate > 0) else 0.0
    frame_seconds = settings.time_step * steps_per_frame
    return min(math.ceil(max(glimmer_life, vortex_life) / frame_seconds) + 1, MAX_SETTLE_FRAMES)


class PreviewSimulation:
    def __init__(
        self,
        settings: FireSettings,
        sources,
        *,
        frame_start: int,
        steps_per_frame: int,
        cache_bytes: int,
        vortex_source=None,
        obstacles=(),
    ):
        self.sim = Simulation(settings, sources, vortex_source=vortex_source, obstacles=obstacles)
        self.frame_start = frame_start
        self.steps_per_frame = steps_per_frame
        # The start (copied: state_dict hands out the live arrays); sources are placed anew at every start.
        self._empty = {key: np.array(value) for key, value in self.sim.state_dict().items()}
        for array in self._empty.values():
            array.flags.writeable = False
        self.cache = StateCache(cache_bytes, first_frame=frame_start - 1)
        self.frame: int | None = None  # the frame whose state the simulation holds (None: none)
        self.exact = False
        self.digest: bytes | None = None
        self.steps_taken = 0  # all steps simulated (benchmarks, tests)

    def invalidate(self):
        """The scene changed: no state simulated so far is right any more."""
        self.cache.clear()
        self.frame = None

    def go_to(self, frame: int, inputs: StepInput) -> bool:
        """Bring the simulation to ``frame`` (>= frame_start) with the scene ``inputs`` read at that frame (each
        step towards it takes them). False when it already was there (nothing changed)."""
        if frame < self.frame_start:
            raise ValueError(f"frame {frame} is before the fire starts (frame {self.frame_start})")
        digest = inputs.digest()
        cached = self.cache.get(frame)
        if (cached is not None and cached.digest != digest) or (self.frame == frame and self.digest != digest):
            self.invalidate()
            cached = None
        if self.frame == frame:
            return False
        if cached is not None and cached.exact:
            self._restore(frame, cached)
        elif self.frame == frame - 1 and self.exact:  # playback: one frame on, exact as the state before
            self._advance(1, inputs)
            self._remember(frame, digest, exact=True)
        elif cached is not None:
            self._restore(frame, cached)
        else:
            start, exact = self._start_before(frame, inputs)
            self._advance(frame - start, inputs)
            self._remember(frame, digest, exact=exact and frame - start == 1)
        return True

    # ------------------------------------------------------------------ starting points
    def _start_before(self, frame: int, inputs: StepInput):
        """Put the simulation at the latest known state before ``frame``; returns (its frame, exact)."""
        empty_start = self.frame_start - 1
        live = self.frame if self.frame is not None and self.frame < frame else None
        cached = self.cache.nearest_before(frame)
        best = max(f for f in (live, cached, empty_start) if f is not None)
        settle = settle_frames(inputs.settings, self.steps_per_frame)
        if frame - best > settle:
            self._start_empty(frame - settle, inputs)
            return frame - settle, False
        if best == live:
            return live, self.exact
        if best == cached:
            entry = self.cache.get(cached)
            self._restore(cached, entry)
            return cached, entry.exact
        self._start_empty(empty_start, inputs)
        return empty_start, True

    def _restore(self, frame: int, entry: CachedState):
        self.sim.load_state_dict(entry.state)
        self.frame, self.exact, self.digest = frame, entry.exact, entry.digest

    def _start_empty(self, after_frame: int, inputs: StepInput):
        """An empty fire whose clock reads the end of ``after_frame``, its sources where ``inputs`` put them."""
        sim = self.sim
        sim.load_state_dict(self._empty)
        for source, geometry in zip(sim.sources, inputs.geometry):
            geometry.put(source)
        if sim.vortex_source is not None and inputs.vortex_geometry is not None:
            inputs.vortex_geometry.put(sim.vortex_source)
        for obstacle, place in zip(sim.obstacles, inputs.obstacles):
            place.put(obstacle)
        steps = (after_frame - (self.frame_start - 1)) * self.steps_per_frame
        # The engine's clock drives the noise and the ignition times; the state after `steps` steps has it so.
        sim.set_clock(steps * inputs.settings.time_step, steps)
        self.frame, self.exact, self.digest = after_frame, False, None

    # ------------------------------------------------------------------ stepping
    def _advance(self, frames: int, inputs: StepInput):
        """Step ``frames`` frames with ``inputs``; sources move evenly from where they are to the inputs'."""
        sim = self.sim
        steps = frames * self.steps_per_frame
        plans = [_motion_plan(source, geometry) for source, geometry in zip(sim.sources, inputs.geometry)]
        if sim.vortex_source is not None and inputs.vortex_geometry is not None:
            plans.append(_motion_plan(sim.vortex_source, inputs.vortex_geometry))
        movers = [*sim.sources, sim.vortex_source][: len(plans)]
        obstacle_plans = [_obstacle_plan(o, place) for o, place in zip(sim.obstacles, inputs.obstacles)]
        for step in range(1, steps + 1):
            fraction = step / steps
            apply_step(sim, inputs, geometry=False)
            for source, plan in zip(movers, plans):
                plan(source, step, fraction)
            for plan in obstacle_plans:
                plan(fraction)
            sim.step(inputs.settings)
        self.steps_taken += steps

    def _remember(self, frame: int, digest: bytes, *, exact: bool):
        self.frame, self.exact, self.digest = frame, exact, digest
        self.cache.store(frame, self.sim.state_dict(), digest=digest, exact=exact)

    # ------------------------------------------------------------------ output
    def flow_lines(self, settings: FireSettings, seeds: np.ndarray, points_per_line: int) -> np.ndarray:
        """(L, points_per_line, 3): from each seed, the chain a glimmer born there now would have — the path
        the gas takes through the whole field (buoyancy, wind, noise, primitives, force fields, vortex particles,
        obstacles)."""
        sim = self.sim
        field = VelocityField(
            settings.field,
            sim.noise,
            sim.time,
            sim.vortex_particles.flow_elements(settings.vortices, sim.noise),
            obstacles=sim.obstacles,
        )
        h = settings.glimmers.chain_step
        lines = np.empty((len(seeds), points_per_line, 3))
        lines[:, 0] = seeds
        for k in range(points_per_line - 1):
            v = field.velocity(lines[:, k], np.full(len(seeds), (k + 1) * h))
            lines[:, k + 1] = lines[:, k] + h * v
        return lines


def flow_seeds(primitives) -> np.ndarray:
    """Start points of the flow lines: rings around each primitive, across its axis (vortices) or level
    (sources and sinks), at FLOW_SEED_RINGS of its radius."""
    centres = np.array([p.position for p in primitives], dtype=float)
    radii = np.array([p.radius for p in primitives], dtype=float)
    axes = np.array([p.axis if p.kind == "VORTEX" else (0.0, 0.0, 1.0) for p in primitives], dtype=float)
    helper = np.where(np.abs(axes[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    u = np.cross(axes, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(axes, u)
    angles = np.arange(FLOW_SEEDS_PER_RING) * (2 * np.pi / FLOW_SEEDS_PER_RING)
    ring = np.cos(angles)[:, None, None] * u + np.sin(angles)[:, None, None] * w  # (A, K, 3)
    shares = np.array(FLOW_SEED_RINGS)[:, None, None, None]
    seeds = centres + shares * radii[:, None] * ring  # (R, A, K, 3)
    return seeds.reshape(-1, 3)


def _motion_plan(source, geometry: SourceGeometry):
    """How a source moves during a run of steps: a function (source, step, fraction) that sets its geometry
    for the step, interpolated from where the source is now to ``geometry``: its vertices (same topology) and
    its transform."""
    if isinstance(geometry, PointGeometry):
        return _points_plan(source, geometry)
    now = source.geometry()
    if geometry.vertices is not None and (
        geometry.vertices.shape != now.vertices.shape
        or (geometry.triangles is not None and not np.array_equal(now.triangles, geometry.triangles))
    ):

        def jump(src, step, _fraction):  # new topology: the anchors are void anyway; one jump, then still
            if step == 1:
                geometry.move(src)

        return jump

    def between(start, end):
        if end is None:
            return lambda _fraction: None
        end = np.asarray(end, dtype=float)
        delta = end - start
        return lambda fraction: end if fraction == 1 else start + delta * fraction

    vertices, transform = between(now.vertices, geometry.vertices), between(now.transform, geometry.transform)
    return lambda src, _step, fraction: src.set_geometry(vertices(fraction), transform=transform(fraction))


def _points_plan(source, geometry: PointGeometry):
    """``_motion_plan`` of a point source: its points move evenly to ``geometry``'s (the same number of them), or
    jump there at the first step (another number: the anchors are void anyway), alive and sized as there."""
    start, end = source.positions, geometry.vertices
    same = start.shape == end.shape

    def plan(src, step, fraction):
        if not same and step > 1:
            return
        positions = end if not same or fraction == 1 else start + (end - start) * fraction
        PointGeometry(
            positions,
            velocities=geometry.velocities,
            radii=geometry.radii,
            alive=geometry.alive,
            fuel=geometry.fuel,
            propagation=geometry.propagation,
        ).move(src)

    return plan


def _obstacle_plan(obstacle, place: ObstacleGeometry):
    """How an obstacle moves during a run of steps: a function (fraction) that hands it its place for the step,
    interpolated from where it is now to ``place`` (its transform by ``interpolated_transform``; a deforming
    mesh's vertices linearly when its topology stays, else in one jump at the first step)."""
    start_transform, start_vertices = obstacle.transform.copy(), obstacle.local_vertices.copy()
    same_topology = (
        place.vertices is not None
        and place.vertices.shape == start_vertices.shape
        and (place.triangles is None or np.array_equal(place.triangles, obstacle.triangles))
    )

    def at(fraction):
        vertices = place.vertices
        if same_topology and fraction < 1:
            vertices = start_vertices + (place.vertices - start_vertices) * fraction
        ObstacleGeometry(
            interpolated_transform(start_transform, place.transform, fraction), vertices, place.triangles
        ).move(obstacle)

    return at


def _polar(linear):
    """(R, P): the rotation (or, for a mirroring matrix, rotation-reflection) and the symmetric stretch of a 3×3
    matrix, linear = R·P."""
    u, _, vt = np.linalg.svd(linear)
    rotation = u @ vt
    return rotation, rotation.T @ linear


def interpolated_transform(start, end, fraction: float):
    """A 4×4 transform ``fraction`` of the way from ``start`` to ``end``: the translation and the stretch linearly,
    the rotation along the way (the polar rotation of the linear blend). Between two placements of one rigid
    body the result is rigid relative to both, so an obstacle moving along it keeps its distance field."""
    if fraction >= 1:
        return end
    if np.array_equal(start, end):
        return start
    rotation, _ = _polar((1 - fraction) * start[:3, :3] + fraction * end[:3, :3])
    stretch = (1 - fraction) * _polar(start[:3, :3])[1] + fraction * _polar(end[:3, :3])[1]
    out = np.eye(4)
    out[:3, :3] = rotation @ stretch
    out[:3, 3] = (1 - fraction) * start[:3, 3] + fraction * end[:3, 3]
    return out
