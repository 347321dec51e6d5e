"""A spreading fire as the simulation runs: what may still change its flame fronts after they were first
computed (``flame_jump.SpreadingFire``), checked at the end of every simulation step:

* a spreading surface deformed enough to matter gets its front made again (core/front_deformation.py);
* flares light the spreading surfaces they come within reach of (core/flare_ignition.py);
* where an emitter's simulated flames stand taller than the expected flame height (by TALLER), its flames
  reach that much higher: ``SpreadingSurface.flame_heights``, per vertex the tallest its flames have stood so
  far (the median of the attached glimmers' tips over their bases, up the scene, each step: the height flame
  is seen half the time, Zukoski's mean flame height), and the fire jumps on from it again (none catching
  before now).

Each spreading source's burn (``spread.SurfaceBurn``) follows its surface's times, and the fronts are in
the simulation's saved state (``state``), so a resume or a farm part continues exactly as one bake does.
``Simulation`` finds the LiveSpread its sources share through their burns (``live_spread_of``).
"""

from __future__ import annotations

import numpy as np

from .flame_jump import SpreadingFire
from .flare_ignition import FlareReach, flare_rows
from .front_deformation import DEFORMATION_SHARE, deformation
from .spread import SurfaceBurn
from .validation import StateError, state_array

TALLER = 1.1
"""A surface's simulated flames must stand this share taller than the reach it last jumped with to jump again."""


class LiveSpread:
    """The fronts of ``fire`` as the simulation runs; ``sources``: each surface's SurfaceSource (the order of
    ``fire.surfaces``), whose burn follows the surface's times."""

    def __init__(self, fire: SpreadingFire, sources):
        self.fire = fire
        self.sources = list(sources)
        self.catches = 0
        """Flares that have lit a surface sooner than it would have caught (since the start)."""
        self.refronts = 0
        """Fronts made again over a deformed surface (since the start)."""
        self.reshaped = set()
        """Surfaces whose front is over another shape than the one they started with."""
        self._reaches = {j: FlareReach(s) for j, s in enumerate(fire.surfaces) if s.spreads and s.jump_distance > 0}
        self._first_shapes = {j: s.front.vertices for j, s in enumerate(fire.surfaces) if s.spreads}
        """The shapes the fronts started on: a state saved before a front was made again is on them."""

    def attach(self):
        """Each spreading source's burn, from its surface's times, knowing this LiveSpread."""
        for j, s in enumerate(self.fire.surfaces):
            if s.spreads:
                self._update_burn(j)

    def step(self, glimmers, sim_sources, time: float):
        """At the end of a step at ``time`` s: fronts made again over deformed surfaces, jumps again from
        flames standing taller, then the flares (all of ``glimmers``, born at ``sim_sources``) light what they
        reach."""
        fell = set()
        for j, s in enumerate(self.fire.surfaces):
            vertices = self.sources[j].vertices
            if not s.spreads or vertices.shape != s.front.vertices.shape:  # another vertex count: refused elsewhere
                continue
            if deformation(s.front.vertices, vertices) > DEFORMATION_SHARE:
                fell |= self.fire.refront(j, vertices, time)
                self.refronts += 1
                self.reshaped.add(j)
        index_of = {id(src): i for i, src in enumerate(sim_sources)}
        fell |= self._taller_flames(glimmers, index_of, time)
        for j, reach in self._reaches.items():
            rows = flare_rows(glimmers, index_of.get(id(self.sources[j]), -1))
            if rows.size == 0:
                continue
            caught = reach.caught(self.sources[j].vertices, glimmers.base[rows], time)
            if caught is None:
                continue
            ids, times, origins, count = caught
            changed = self.fire.catch(j, ids, times, origins)
            if changed:
                self.catches += count
                fell |= changed
        for j in fell:
            self._update_burn(j)

    def _taller_flames(self, glimmers, index_of, time) -> set:
        """Jumps again from the surfaces whose attached flames now stand taller than they reached before."""
        g, surfaces, fell = glimmers, self.fire.surfaces, set()
        for i, s in enumerate(surfaces):
            k = index_of.get(id(self.sources[i]))
            others = any(t.spreads and t.jump_distance > 0 for m, t in enumerate(surfaces) if m != i)
            if k is None or not others or self.sources[i].triangles.shape != s.triangles.shape:
                continue
            rows = np.flatnonzero((g.source == k) & ~g.detached & (g.length > 1))
            if rows.size == 0:
                continue
            # The flames' height: the median of their tips over their bases (the height flame is seen half
            # the time, Zukoski's mean flame height), over the vertices they stand on now.
            height = float(np.median((g.chain[rows, g.length[rows] - 1] - g.base[rows]) @ self.fire.up))
            before = s.flame_heights if s.flame_heights is not None else np.zeros(len(s.vertices))
            grown = before.copy()
            np.maximum.at(grown, s.triangles[g.anchor_index[rows]].ravel(), height)
            if np.any(grown > TALLER * np.maximum(before, s.flame_height)):
                s.flame_heights = grown
                fell |= self.fire.jump_from(i, not_before=time)
        return fell

    def _update_burn(self, j):
        surface = self.fire.surfaces[j]
        self.sources[j].set_burn(SurfaceBurn(self.fire.arrival[j], surface.burn_time, live=self))

    # ------------------------------------------------------------------ state
    def state(self) -> dict:
        out = {}
        for j, s in enumerate(self.fire.surfaces):
            if s.spreads:
                out.update({f"{name}{j}": values for name, values in s.front.state().items()})
                if j in self.reshaped:
                    out[f"vertices{j}"] = s.front.vertices.copy()
        for i, s in enumerate(self.fire.surfaces):
            if s.flame_heights is not None:
                out[f"flame_heights{i}"] = s.flame_heights.copy()
        out["counts"] = np.array([self.catches, self.refronts], np.int64)
        return out

    def checked_state(self, state: dict, prefix: str = "") -> dict:
        """``state`` (keys after ``prefix``) checked: one time per vertex of every spreading surface, seeds of
        its vertices. Raises StateError."""
        fronts = {}
        for j, s in enumerate(self.fire.surfaces):
            if not s.spreads:
                continue
            front, count = {}, len(s.vertices)
            for name in ("arrival", *(("base", "origin") if s.front.growth is not None else ())):
                front[name] = _times(state, f"{prefix}{name}{j}", (count,))
            sizes = {}
            ids = state_array(state, f"{prefix}seed_ids{j}", np.int64, ("S",), sizes)
            if ids.size and (ids.min() < 0 or ids.max() >= count):
                raise StateError(f"{prefix}seed_ids{j} in the saved state name vertices the surface does not have")
            front["seed_ids"] = ids
            front["seed_times"] = _times(state, f"{prefix}seed_times{j}", (len(ids),))
            front["seed_origins"] = _times(state, f"{prefix}seed_origins{j}", (len(ids),))
            if f"{prefix}vertices{j}" in state:
                front["vertices"] = state_array(state, f"{prefix}vertices{j}", np.float64, (count, 3), {})
            fronts[j] = front
        heights = {}
        for i, s in enumerate(self.fire.surfaces):
            if f"{prefix}flame_heights{i}" in state:
                heights[i] = state_array(state, f"{prefix}flame_heights{i}", np.float64, (len(s.vertices),), {})
        counts = state_array(state, f"{prefix}counts", np.int64, (2,), {})
        return {"fronts": fronts, "heights": heights, "counts": counts}

    def set_state(self, checked: dict):
        for j, front in checked["fronts"].items():
            if "vertices" not in front and j in self.reshaped:  # back to before it was made again (a preview)
                front = {**front, "vertices": self._first_shapes[j]}
            self.fire.set_front_state(j, front)
            if "vertices" in front and front["vertices"] is not self._first_shapes[j]:
                self.reshaped.add(j)
            else:
                self.reshaped.discard(j)
            self._update_burn(j)
        for i, s in enumerate(self.fire.surfaces):
            s.flame_heights = checked["heights"].get(i)
        self.catches, self.refronts = (int(n) for n in checked["counts"])


def _times(state, key, shape) -> np.ndarray:
    """Seconds per vertex (or seed) from a saved state: numbers, inf allowed (never)."""
    if key not in state:
        raise StateError(f"the saved state has no {key}")
    values = np.asarray(state[key])
    if values.shape != shape or values.dtype.kind != "f" or np.any(np.isnan(values)):
        raise StateError(f"{key} in the saved state is not a time for each of {shape[0]}")
    return values.astype(np.float64)


def live_spread_of(sources) -> LiveSpread | None:
    """The LiveSpread the spreading sources among ``sources`` share (their burns know it), or None."""
    for src in sources:
        burn = getattr(src, "burn", None)
        if burn is not None and getattr(burn, "live", None) is not None:
            return burn.live
    return None
