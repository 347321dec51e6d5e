"""The simulation loop (model-notes §1): refresh the field, update the glimmers, hand the state out.

    sim = Simulation(FireSettings(seed=3), [SurfaceSource(*shapes.sphere())])
    for _ in range(48):
        sim.step()            # or sim.step(new_settings) when animated values change
    frame = sim.frame()       # GlimmerFrame: arrays for the voxelizer, previews, files

Obstacles (obstacles.py: ``Simulation(settings, sources, obstacles=[...])``, moved or deformed by the caller
before each step like the sources) deflect the field and stop the chains; Blender's force fields come in
the settings (FieldSettings.force_fields).

Smoke puffs (smoke.py) and embers (embers.py) are carried by each step's field once its chains are traced;
``smoke_frame()`` and ``ember_frame()`` hand them out.

One seeded generator drives every random choice (smoke and embers each have a generator of their own, so
switching them on or off leaves the flames as they were), so the same settings, sources and seed give
bit-identical results; ``save``/``load`` round-trip the whole state so a bake can resume.

A step whose length intervals are shorter than itself runs in sub-steps (``FireSettings.substeps``): the
step's births are spread over them, every sub-step ages, moves and emits, and the chains are traced once,
at the step's end. The sources take their geometry once per step.

A glimmer (or vortex particle) whose numbers went NaN or infinite is dropped before it can reach a frame,
and counted in ``stats``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from .embers import EmberFrame, Embers
from .fire_size import fire_diameter, footprint, rate_scale, scale_factor, scaled_settings
from .flow import VelocityField, buoyant_speed, draught_speed
from .frame import GlimmerFrame
from .glimmers import SCALAR_FIELDS, VECTOR_FIELDS, Glimmers
from .gravity import under_gravity
from .jets import fade, jet_velocities, refresh_attached, source_jet
from .live_spread import live_spread_of
from .noise import PerlinNoise
from .obstacles import Obstacle, constrain_all
from .point_sources import PointSource
from .puffing import PuffRings
from .settings import FireSettings
from .smoke import SmokeFrame, SmokePuffs
from .sources import SurfaceSource, VolumeSource, sample_at_most
from .validation import FireSettingsError, StateError
from .vortex_particles import VortexParticles

STATE_VERSION = 3  # 3: glimmers carry their jet (core.jets)


class Simulation:
    def __init__(self, settings: FireSettings, sources: Sequence, vortex_source=None, obstacles: Sequence = ()):
        if not isinstance(settings, FireSettings):
            raise FireSettingsError(f"settings must be a FireSettings, got {type(settings).__name__}")
        sources = list(sources)
        for src in [*sources, *([vortex_source] if vortex_source is not None else [])]:
            if not isinstance(src, (SurfaceSource, VolumeSource, PointSource)):
                raise FireSettingsError(
                    f"sources must be SurfaceSource, VolumeSource or PointSource, got {type(src).__name__}"
                )
        obstacles = list(obstacles)
        for obstacle in obstacles:
            if not isinstance(obstacle, Obstacle):
                raise FireSettingsError(f"obstacles must be Obstacle values, got {type(obstacle).__name__}")
        self.settings = settings
        self.sources = sources
        self.vortex_source = vortex_source
        self.obstacles = obstacles
        self.rng = np.random.default_rng(np.random.SeedSequence(settings.seed))
        # Smoke draws from its own generator: switching smoke on or off leaves the flames as they were.
        self.smoke_rng = np.random.default_rng(np.random.SeedSequence([settings.seed, 1]))
        self.ember_rng = np.random.default_rng(np.random.SeedSequence([settings.seed, 2]))  # embers: likewise
        self.noise = PerlinNoise(settings.seed)
        self.glimmers = Glimmers(settings.glimmers.max_length[1])
        self.vortex_particles = VortexParticles()
        self.smoke = SmokePuffs()
        self.embers = Embers()
        self.puff_rings = PuffRings()
        self.live_spread = live_spread_of(sources)
        """A spreading fire's fronts as it runs: flares lighting emitters, deformed ones made again
        (core/live_spread.py); None."""
        self.scale = 1.0
        """k of the last step: the fire's size over the reference fire's (FireSizeSettings)."""
        self.effective_settings = settings
        """The settings of the last step scaled to the fire's size (fire_size.scaled_settings)."""
        self._last_scaled = None  # (settings, scale, walls) and what they scaled to: _scaled_settings
        self.time = 0.0
        self.step_index = 0
        self._next_ident = 0
        self.capped_births = 0
        """Birth candidates the glimmer cap (``max_glimmers``) has turned away since the simulation was made (or
        loaded): a count for the artist's warning, not part of the saved state."""
        self.field: VelocityField | None = None
        self.stats = {"substeps": 1, "non_finite_glimmers": 0, "non_finite_vortices": 0}
        """``substeps``: sub-steps of the last step; ``non_finite_glimmers`` / ``non_finite_vortices``: how
        many were dropped because a particle, velocity or base went NaN or infinite (total since the start)."""

    # ------------------------------------------------------------------ stepping
    def step(self, settings: FireSettings | None = None):
        """Advance one time step. ``settings`` replaces the current ones first (animated values)."""
        if settings is not None:
            if not isinstance(settings, FireSettings):
                raise FireSettingsError(f"settings must be a FireSettings, got {type(settings).__name__}")
            self.settings = settings
        s = self.settings
        dt = s.time_step
        t0, t1 = self.time, self.time + dt
        for src in self._all_sources():
            src.begin_step(dt)
        for obstacle in self.obstacles:
            obstacle.begin_step(dt)
        self.glimmers.ensure_capacity(s.glimmers.max_length[1])

        # The fire's size over the reference fire's (FireSizeSettings), under the scene's gravity (gravity.py):
        # every sub-step uses the scaled settings.
        fire = footprint(self.sources, s.field.up) if self.sources else None
        self.scale = scale_factor(s.size, fire)
        walls = fire.walls if fire is not None else 0.0  # a solid's sides add to its heat release
        scaled = self.effective_settings = self._scaled_settings(s, walls)
        n = scaled.substeps
        births = vortex_births = [None]  # one step: counts are drawn where they are used, as they always were
        if n > 1:  # the step's counts, spread over its sub-steps
            births = self._spread([src.count_for_step(self.rng, t1, dt, self.scale) for src in self.sources], n)
            vortex_births = self._spread([self._vortex_count(scaled, dt, t1)], n)[:, 0]
        sub_dt = dt / n
        # A glimmer gone NaN or infinite would warn at every numpy call it passes through; it is dropped and
        # counted at the end of the step instead.
        with np.errstate(invalid="ignore", over="ignore"):
            for k in range(n):
                t = t1 if k == n - 1 else t0 + sub_dt * (k + 1)
                self.field = self._refresh_field(scaled, sub_dt, t, fire, vortex_births[k])
                self._update_glimmers(scaled, sub_dt, t, births[k], first_substep=k == 0)
                if k < n - 1:
                    self._trace_bases(self.field, scaled.glimmers.chain_step)
                self.time = t
            for obstacle in self.obstacles:  # where the chains meet them shapes how the gas escapes next step
                obstacle.recording = True
            try:
                self._trace_chains(self.field, scaled.glimmers.chain_step)
            finally:
                for obstacle in self.obstacles:
                    obstacle.recording = False
            self.smoke.advance(dt, self.field, scaled.smoke)
            if len(self.embers) or scaled.embers.enabled:
                self.embers.advance(dt, self.field, scaled.embers, self.obstacles)
                if scaled.embers.enabled:
                    self._shed_embers(scaled, dt)
        self._drop_non_finite()
        if self.live_spread is not None:  # deformed fronts made again; the flares light what they reach
            self.live_spread.step(self.glimmers, self.sources, t1)
        self.stats["substeps"] = n
        self.time = t1
        self.step_index += 1

    def _scaled_settings(self, settings: FireSettings, walls: float) -> FireSettings:
        """``scaled_settings(under_gravity(settings), self.scale, walls)``, made again only when one of them
        changed: a bake hands each step settings equal to the last step's unless a value is animated, and the
        settings are frozen, so the last scaled ones serve as they are."""
        key = (settings, self.scale, walls)
        last = self._last_scaled
        if last is not None and last[0] == key:
            return last[1]
        scaled = scaled_settings(under_gravity(settings), self.scale, walls)
        self._last_scaled = (key, scaled)
        return scaled

    def _spread(self, counts, n):
        """(n, len(counts)) counts per sub-step: each step count split uniformly at random over n sub-steps."""
        if not counts:
            return np.zeros((n, 0), np.int64)
        return np.stack([self.rng.multinomial(c, np.full(n, 1.0 / n)) for c in counts], axis=1)

    def _drop_non_finite(self):
        finite = self.glimmers.finite_rows()
        dropped = int(finite.size - np.count_nonzero(finite))
        if dropped:
            self.glimmers.keep_rows(finite)
            self.stats["non_finite_glimmers"] += dropped

    def _all_sources(self):
        return self.sources if self.vortex_source is None else [*self.sources, self.vortex_source]

    def _refresh_field(self, s: FireSettings, dt, t1, fire, count=None) -> VelocityField:
        """Move, age and emit vortex particles (``count`` of them; None: drawn from the settings) and puffing
        rings; build the field of the new time."""
        vp = self.vortex_particles
        if len(vp):
            carrier = VelocityField(s.field, self.noise, self.time, obstacles=self.obstacles)
            vp.advance(dt, carrier.velocity(vp.position, vp.age, include_vortex_particles=False))
            self.stats["non_finite_vortices"] += vp.drop_non_finite()
        if count is None:
            count = self._vortex_count(s, dt, t1)
        room = max(s.vortices.max_count - len(vp), 0)
        if count and room:
            vp.emit(self.rng, self._vortex_birth_points(count, room, t1, s.vortices.per_step is None), s.vortices)
        rings = self.puff_rings
        if len(rings):  # rings rise with the plume: the wind plus the buoyant speed of gas as old as they are
            up = np.asarray(s.field.up)
            rise = buoyant_speed(rings.age, s.field.buoyancy, s.field.buoyancy_max_speed) * s.field.rise_stretch
            rise = rise[:, None] * up
            rings.advance(dt, rise + np.asarray(s.field.wind))
        if fire is not None:
            puffing = s.puffing
            if puffing.draught:  # disturbed, a flame flickers (PuffSettings.draught)
                disturbed = puffing.strength + puffing.draught * draught_speed(s.field, fire, self.noise)
                puffing = replace(puffing, strength=disturbed)
            rings.shed(self.rng, t1, puffing, fire, fire_diameter(s, self.scale), s.field.up)
        return VelocityField(
            s.field,
            self.noise,
            t1,
            vp.flow_elements(s.vortices, self.noise),
            rings.elements(s.puffing, s.field.up),
            self.obstacles,
        )

    def _vortex_count(self, s: FireSettings, dt, time) -> int:
        """Vortex particles born this step: Poisson from the rate per m² of the emitters (scaled to the
        fire's size), or uniform in the set count per step (``per_step``)."""
        v = s.vortices
        if v.per_step is not None:
            lo, hi = v.per_step
            return int(self.rng.integers(lo, hi + 1)) if hi > 0 else 0
        if v.rate == 0:
            return 0
        emitters = [self.vortex_source] if self.vortex_source is not None else self.sources
        area = sum(src.surface_area() for src in emitters)
        return int(self.rng.poisson(v.rate * area * dt * rate_scale(self.scale, 2)))

    def _vortex_birth_points(self, count, limit, time, by_area):
        """Birth points of ``count`` candidates on the emitters (kept where they burn), at most ``limit``:
        shared by area (rate), or evenly (per step)."""
        emitters = [self.vortex_source] if self.vortex_source is not None else self.sources
        if not emitters:
            return np.zeros((0, 3))
        share = np.array([src.surface_area() for src in emitters]) if by_area else np.ones(len(emitters))
        per_source = self.rng.multinomial(count, share / share.sum())
        if len(emitters) > 1 and count > limit:
            # Each emitter's share of the cap, not the first emitter's candidates filling it.
            per_source = np.minimum(per_source, self.rng.multinomial(limit, share / share.sum()))
        points = [sample_at_most(src, self.rng, int(k), limit, time).positions for src, k in zip(emitters, per_source)]
        return np.concatenate(points)

    def _update_glimmers(self, s: FireSettings, dt, t1, counts=None, first_substep=True):
        g = self.glimmers
        gs = s.glimmers
        length_before = g.length
        g.advance_lifecycle(dt)
        if s.smoke.enabled:
            self._release_smoke(s, length_before)
        dead = g.dead()
        detaching = g.starting_to_shrink()
        for i, src in enumerate(self.sources):
            if src.topology_changed and first_substep:  # anchors are void: let this source's glimmers go
                detaching |= (g.source == i) & ~g.detached
            elif first_substep and isinstance(src, PointSource):  # a particle died: its glimmers let go
                rows = np.flatnonzero((g.source == i) & ~g.detached)
                detaching[rows] |= src.dead_anchors(g.anchor_index[rows])
        g.detached |= detaching

        # Attached bases follow their anchor on the (possibly moving) source; the chain is traced in the
        # frame of that surface point: the paper's virtual movement (wind minus the source's velocity).
        attached = ~g.detached
        for i, src in enumerate(self.sources):
            rows = np.flatnonzero(attached & (g.source == i))
            if rows.size:
                g.base[rows] = src.anchor_positions(g.anchor_index[rows], g.anchor_coords[rows])
                g.frame_velocity[rows] = src.anchor_velocities(g.anchor_index[rows], g.anchor_coords[rows])
        refresh_attached(g, self.sources, attached)

        # Detached bases drift with the air (explicit Euler: the field at the old base, from the last trace),
        # scaled by their speed multiplier and the global base-speed coefficient. They forget the emitter's
        # motion over flare_drag_time.
        d = np.flatnonzero(g.detached)
        if d.size:
            frame_v = g.frame_velocity[d]
            air = g.chain_velocity[d, 0]
            moved = g.base[d] + dt * (frame_v + gs.base_speed * g.speed_multiplier[d, None] * (air - frame_v))
            moved += dt * g.jet_velocity[d]  # a flare keeps its jet while it fades (core.jets)
            g.base[d] = constrain_all(self.obstacles, g.base[d], moved) if self.obstacles else moved
            g.frame_velocity[d] *= np.exp(-dt / gs.flare_drag_time)
            g.jet_velocity[d] *= np.exp(-dt / gs.flare_drag_time)
            g.rise_time[d] += dt

        g.append_and_compact(self._births(s, t1, len(g) - int(dead.sum()), counts), ~dead)

    def _release_smoke(self, s: FireSettings, length_before):
        """The tip a glimmer loses as it shrinks is burnt gas leaving the flame: a smoke candidate, carrying its
        share of the glimmer's mass, at that particle's place in the last trace."""
        g = self.glimmers
        lost = length_before - np.maximum(g.length, 0)
        # An attached glimmer's last particle is on the burning surface: no smoke from under the flames.
        rows = np.flatnonzero((lost > 0) & ((length_before >= 2) | g.detached))
        if rows.size == 0:
            return
        tip = length_before[rows] - 1
        rise = g.rise_time[rows] + length_before[rows] * s.glimmers.chain_step
        # A glimmer k times the reference's holds k³ times the gas: so its smoke (puffs are k times as wide).
        masses = g.mass[rows] * lost[rows] / g.max_length[rows] * g.scale[rows] ** 3
        self.smoke.release(self.smoke_rng, g.chain[rows, tip], masses, rise, s.smoke)

    def _shed_embers(self, s: FireSettings, dt):
        """This step's embers, from the flares as the step's trace left them, at the fire's size now."""
        count = self.embers.birth_count(self.ember_rng, dt, s.embers, self.scale)
        if count == 0:
            return
        g = self.glimmers
        flares = np.flatnonzero(g.detached & (g.length > 0))
        if flares.size == 0:
            return
        weights = g.mass[flares] * g.scale[flares] ** 3
        self.embers.shed(
            self.ember_rng,
            count,
            g.chain[flares],
            g.chain_velocity[flares],
            g.length[flares],
            g.rise_time[flares],
            s.glimmers.chain_step,
            weights,
            s.embers,
            self.scale,
        )

    def _births(self, s: FireSettings, time, live, counts=None) -> dict:
        """Newborn rows from every source: ``counts[i]`` candidates from source i (None: its count_for_step),
        at most the room ``max_glimmers`` leaves beside the ``live`` glimmers, shared by the sources' emission
        rates (``_room_shares``)."""
        gs = s.glimmers
        rows = {name: [] for name in (*SCALAR_FIELDS, *VECTOR_FIELDS)}
        room = max(s.max_glimmers - live, 0)
        weights = self._emission_weights(s, time, counts)
        weight_left = float(weights.sum())
        for i, src in enumerate(self.sources):
            count = src.count_for_step(self.rng, time, s.time_step, self.scale) if counts is None else int(counts[i])
            # Each source's share of the room left, by its emission rate among the sources still to come (what
            # one leaves unused passes on), not the first sources' candidates filling the cap.
            limit = room if weight_left <= 0 else min(room, int(np.ceil(room * weights[i] / weight_left)))
            weight_left -= weights[i]
            # The cap bounds what is drawn, not only what is kept: a rate far past it costs the cap's memory.
            em = sample_at_most(src, self.rng, count, limit, time)
            n = len(em)
            if count > limit and n == limit:  # candidates were left when the cap's share ran out
                self.capped_births += count - limit
            if n == 0:
                continue
            attrs = {
                "max_length": self.rng.integers(gs.max_length[0], gs.max_length[1] + 1, n).astype(np.int32),
                "interval": self.rng.uniform(*gs.length_interval, n),
                "attached_for_life": self.rng.random(n) < gs.attached_fraction,
                "speed_multiplier": self.rng.uniform(*gs.speed_multiplier, n),
                "mass": self.rng.uniform(*gs.mass, n) * em.fuel,
            }
            room -= n
            attrs.update(
                ident=np.arange(self._next_ident, self._next_ident + n, dtype=np.int64),
                change_count=np.zeros(n, np.int32),
                timer=attrs["interval"].copy(),
                age=np.zeros(n),
                detached=np.zeros(n, bool),
                source=np.full(n, i, np.int32),
                anchor_index=em.anchor_index,
                rise_time=np.zeros(n),
                scale=np.full(n, self.scale),
                anchor_coords=em.anchor_coords,
                base=em.positions,
                frame_velocity=src.anchor_velocities(em.anchor_index, em.anchor_coords),
                jet_velocity=jet_velocities(src, em.anchor_index, em.anchor_coords),
            )
            self._next_ident += n
            for name in rows:
                rows[name].append(attrs[name])
        out = {}
        for name, parts in rows.items():
            if parts:
                out[name] = np.concatenate(parts)
            elif name in VECTOR_FIELDS:
                out[name] = np.zeros((0, 3))
            else:
                out[name] = np.zeros(0, dtype=SCALAR_FIELDS[name])
        cap = self.glimmers.capacity
        out["chain"] = np.repeat(out["base"][:, None, :], cap, axis=1)
        out["chain_velocity"] = np.zeros((len(out["age"]), cap, 3))
        return out

    def _emission_weights(self, s: FireSettings, time, counts=None) -> np.ndarray:
        """Each source's weight in sharing the glimmer cap: its candidates of this (sub)step when they are drawn
        already (``counts``), else its expected candidates (rate · area · step, or the middle of its count per
        step). Read before any count is drawn, so a step within the cap draws exactly as it always did."""
        if counts is not None:
            return np.asarray(counts, float)
        weights = []
        for src in self.sources:
            if src.emission_mode == "RATE":
                weights.append(src.expected_count(time, s.time_step, self.scale))
                continue
            value = src.glimmers_per_step
            value = value(time) if callable(value) else value
            weights.append(float(np.mean(value)))
        return np.asarray(weights, float)

    def _trace_bases(self, field: VelocityField, h):
        """The field at every base only (level 0 of the trace): all a sub-step before the last needs, for the
        detached bases' drift."""
        g = self.glimmers
        if len(g):
            g.chain[:, 0] = g.base
            g.chain_velocity[:, 0] = field.velocity(g.base, g.rise_time + h)

    def _trace_chains(self, field: VelocityField, h):
        """Re-trace every chain from its base by explicit Euler: p[k+1] = p[k] + h·m·(v(p[k]) − v_frame), the gas's
        v the air's plus the glimmer's jet faded to the particle's age (core.jets).

        Rows are sorted longest first, so level k works on the prefix of rows that have particle k + 1.
        """
        g = self.glimmers
        n = len(g)
        if n == 0:
            return
        chain, chain_v = g.chain, g.chain_velocity
        cap = g.capacity
        neg_len = -g.length
        # rows_with[k] = number of rows whose length exceeds k, i.e. that have particle k.
        rows_with = np.searchsorted(neg_len, -np.arange(cap + 1), side="left")
        mult = g.speed_multiplier[:, None]
        frame_v = g.frame_velocity
        jets = any(source_jet(src) is not None for src in self.sources) or np.any(g.jet_velocity)
        jet_fade_time = self.effective_settings.glimmers.flare_drag_time
        chain[:, 0] = g.base
        for k in range(cap):
            have = rows_with[k]
            need_next = rows_with[k + 1] if k + 1 < cap else 0
            evaluate = have if k == 0 else need_next
            if evaluate:
                v = field.velocity(chain[:evaluate, k], g.rise_time[:evaluate] + (k + 1) * h)
                if jets:
                    v = v + g.jet_velocity[:evaluate] * fade((k + 1) * h, jet_fade_time)
                chain_v[:evaluate, k] = v
                if need_next:
                    chain[:need_next, k + 1] = chain[:need_next, k] + h * mult[:need_next] * (
                        v[:need_next] - frame_v[:need_next]
                    )
                    if self.obstacles:  # a step into an obstacle stops at its surface and slides along it
                        chain[:need_next, k + 1] = constrain_all(
                            self.obstacles, chain[:need_next, k], chain[:need_next, k + 1], field.obstacle_samples
                        )
            if k > 0:
                chain_v[evaluate:have, k] = chain_v[evaluate:have, k - 1]  # last particle: velocity of the one before
                chain[have:, k] = chain[have:, k - 1]
                chain_v[have:, k] = chain_v[have:, k - 1]

    def set_clock(self, time: float, step_index: int):
        """Set the simulation clock, e.g. to start an empty fire part-way through a shot (a preview that
        jumps ahead). The clock drives the turbulence and the sources' ignition times."""
        time = float(time)
        if not np.isfinite(time) or step_index < 0:
            raise FireSettingsError(f"the clock needs a finite time and a step index >= 0, got {time}, {step_index}")
        self.time = time
        self.step_index = int(step_index)

    # ------------------------------------------------------------------ output
    def smoke_frame(self) -> SmokeFrame:
        """The smoke puffs now, as voxelizing needs them (``core.smoke.voxelize_smoke``)."""
        return SmokeFrame.of(self.smoke, self.effective_settings.smoke)  # puffs at the fire's size

    def ember_frame(self) -> EmberFrame:
        """The embers now (world space, metres), as the bake's files hold them."""
        return EmberFrame.of(self.embers, self.settings.embers)

    def frame(self) -> GlimmerFrame:
        g = self.glimmers
        return GlimmerFrame(
            time=self.time,
            step=self.step_index,
            positions=g.chain.astype(np.float32),
            velocities=g.chain_velocity.astype(np.float32),
            lengths=g.length.astype(np.int32),
            detached=g.detached.copy(),
            age_fraction=g.age_fraction.astype(np.float32),
            mass=g.mass.astype(np.float32),
            ident=g.ident.copy(),
            scale=g.scale.astype(np.float32),
        )

    # ------------------------------------------------------------------ state
    def state_dict(self) -> dict:
        out = {f"glimmers/{k}": v for k, v in self.glimmers.state().items()}
        out.update({f"vortices/{k}": v for k, v in self.vortex_particles.state().items()})
        out.update({f"smoke/{k}": v for k, v in self.smoke.state().items()})
        out.update({f"embers/{k}": v for k, v in self.embers.state().items()})
        out.update({f"puffing/{k}": v for k, v in self.puff_rings.state().items()})
        for i, src in enumerate(self._all_sources()):
            out.update({f"source{i}/{k}": v for k, v in src.state().items()})
        for i, obstacle in enumerate(self.obstacles):
            out.update({f"obstacle{i}/{k}": v for k, v in obstacle.state().items()})
        if self.live_spread is not None:
            out.update({f"spread/{k}": v for k, v in self.live_spread.state().items()})
        out["meta"] = np.array(
            json.dumps(
                {
                    "version": STATE_VERSION,
                    "time": self.time,
                    "step_index": self.step_index,
                    "next_ident": self._next_ident,
                    "scale": self.scale,
                    "rng": self.rng.bit_generator.state,
                    "smoke_rng": self.smoke_rng.bit_generator.state,
                    "ember_rng": self.ember_rng.bit_generator.state,
                    "source_count": len(self._all_sources()),
                    "stats": self.stats,
                    "obstacle_count": len(self.obstacles),
                }
            )
        )
        return out

    def load_state_dict(self, state: dict):
        """Continue from a state ``state_dict`` wrote. Everything is checked before anything changes: a state
        that does not fit this simulation (another version, other sources, damaged or mismatched arrays, a bad
        generator state) raises StateError and leaves the simulation as it was."""
        meta = self._checked_meta(state)
        sources = self._all_sources()
        glimmers = Glimmers.checked_state(state, "glimmers/")
        vortices = VortexParticles.checked_state(state, "vortices/")
        source_states = [src.checked_state(state, f"source{i}/") for i, src in enumerate(sources)]
        smoke = SmokePuffs.checked_state(state, "smoke/")
        embers = Embers.checked_state(state, "embers/")
        rings = PuffRings.checked_state(state, "puffing/")
        obstacle_states = [ob.checked_state(state, f"obstacle{i}/") for i, ob in enumerate(self.obstacles)]
        spread = self.live_spread.checked_state(state, "spread/") if self.live_spread is not None else None
        if np.any(glimmers["source"] < 0) or np.any(glimmers["source"] >= len(self.sources)):
            raise StateError(
                f"glimmers/source in the saved state names a source this simulation does not have "
                f"({len(self.sources)} sources)"
            )
        for i, (src, checked) in enumerate(zip(self.sources, source_states)):
            anchors = glimmers["anchor_index"][glimmers["source"] == i]
            count = src.anchor_limit(checked)
            if anchors.size and (anchors.min() < 0 or anchors.max() >= count):
                raise StateError(f"glimmers/anchor_index in the saved state is outside source {i}'s {count} triangles")
        for key in ("rng", "smoke_rng", "ember_rng"):
            trial = type(self.rng.bit_generator)(0)
            try:
                trial.state = meta[key]  # tried on a throwaway generator first: a bad state must change nothing
            except Exception as exc:  # noqa: BLE001 - numpy raises TypeError, ValueError, KeyError, OverflowError …
                raise StateError(f"the saved random generator state cannot be used: {exc}") from None

        self.glimmers.set_state(glimmers)
        self.vortex_particles.set_state(vortices)
        self.smoke.set_state(smoke)
        self.embers.set_state(embers)
        self.puff_rings.set_state(rings)
        for src, checked in zip(sources, source_states):
            src.set_state(checked)
        for obstacle, checked in zip(self.obstacles, obstacle_states):
            obstacle.set_state(checked)
        if spread is not None:
            self.live_spread.set_state(spread)
        self.time = meta["time"]
        self.step_index = meta["step_index"]
        self._next_ident = meta["next_ident"]
        self.stats.update(meta["stats"])
        self.scale = meta["scale"]
        self.rng.bit_generator.state = meta["rng"]
        self.smoke_rng.bit_generator.state = meta["smoke_rng"]
        self.ember_rng.bit_generator.state = meta["ember_rng"]

    def _checked_meta(self, state: dict) -> dict:
        if "meta" not in state:
            raise StateError("the saved state has no meta")
        try:
            meta = json.loads(str(np.asarray(state["meta"])))
        except (TypeError, ValueError) as exc:
            raise StateError(f"the saved state's meta cannot be read: {exc}") from None
        if not isinstance(meta, dict):
            raise StateError("the saved state's meta is not a table")
        if meta.get("version") != STATE_VERSION:
            raise StateError(f"saved state version {meta.get('version')} is not {STATE_VERSION}")
        if meta.get("source_count") != len(self._all_sources()):
            raise StateError(
                f"saved state has {meta.get('source_count')} sources, this simulation has {len(self._all_sources())}"
            )
        if meta.get("obstacle_count") != len(self.obstacles):
            raise StateError(
                f"saved state has {meta.get('obstacle_count')} obstacles, this simulation has {len(self.obstacles)}"
            )
        checked = {
            "rng": meta.get("rng"),
            "smoke_rng": meta.get("smoke_rng"),
            "ember_rng": meta.get("ember_rng"),
            "stats": meta.get("stats"),
        }
        for key, kind in (("time", float), ("step_index", int), ("next_ident", int), ("scale", float)):
            value = meta.get(key)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not np.isfinite(value)
                or (kind is int and (value != int(value) or value < 0))
            ):
                raise StateError(f"the saved state's {key} is {value!r}")
            checked[key] = kind(value)
        for key in ("rng", "smoke_rng", "ember_rng"):
            if not isinstance(checked[key], dict):
                raise StateError(f"the saved state has no random generator state ({key})")
        if not isinstance(checked["stats"], dict):
            raise StateError("the saved state's stats are not a table")
        return checked

    def save(self, path):
        """Write the whole state to an .npz file, deflated (written in place: callers rename for atomicity)."""
        np.savez_compressed(path, **self.state_dict())

    def load(self, path):
        with np.load(path, allow_pickle=False) as data:
            self.load_state_dict({k: data[k] for k in data.files})
