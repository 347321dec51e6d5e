"""A fire that spreads over several surfaces and jumps between them: when every vertex of every spreading
surface catches, from ignition points, its own flame front (core/spread.py) and the flames of the others.

A burning point's flames reach the points of another surface above it up to the flame height (the expected
one, or the simulated flames' where they stood taller: ``SpreadingSurface.flame_heights``), and to the
side (and a little below: radiation, licking) as far as that surface's Jump Distance: inside the region

    ρ = √((horizontal / jump)² + (up⁺ / flame height)² + (up⁻ / jump)²) ≤ 1,

a point catches JUMP_DELAY·ρ seconds after the burning point did (the nearer, the sooner: the flame must
heat it first), while that point still burns (the delay is less than its burn time), unless a Collision
obstacle lies on the straight line between them. A surface that caught so spreads from there by itself,
and may pass the fire on again: the rounds repeat until no time falls.

Burning points are taken per cell of a quarter of the shorter reach (the earliest in each), so the cost is
the targets' vertices times the cells that burn nearby, not times every vertex.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .front_deformation import refront
from .spread import SpreadError, SpreadSettings, SurfaceFront

JUMP_DELAY = 0.5
"""Seconds a point at the edge of a flame's reach takes to catch from it (nearer ones sooner): a short
burn's flames (less than this) pass the fire on only to what is near them."""
_CELLS_PER_REACH = 4
_PAIR_CHUNK = 1 << 21


@dataclass
class SpreadingSurface:
    """One emitter's surface for ``spread_fire``, world space, metres.

    ``spreads``: its front moves by itself (``settings``) and it catches from the others; a surface that does
    not spread still passes its fire on: it burns from ``start`` s everywhere. ``burn_time`` s: how long a
    point burns (its flames reach others only meanwhile; 0: until the end). ``jump_distance`` m: how far
    to the side flames reach this surface from another's; ``flame_height`` m: how high its own flames reach.
    ``seeds``: (vertex indices, times s) that catch by themselves, beside the ignitions (a vertex group lit).
    """

    name: str
    vertices: np.ndarray
    triangles: np.ndarray
    settings: SpreadSettings | None = None
    spreads: bool = True
    start: float = 0.0
    burn_time: float = 0.0
    jump_distance: float = 0.0
    flame_height: float = 0.0
    seeds: tuple | None = None
    front: SurfaceFront | None = field(default=None, repr=False)
    flame_heights: np.ndarray | None = field(default=None, repr=False)
    """(V,) m: how high the simulated flames have stood over each vertex so far (core/live_spread.py); a
    vertex's flames reach as high as the taller of that and ``flame_height``. None: ``flame_height``."""


@dataclass
class Ignition:
    """Where and when the fire is lit: every spreading surface within ``radius`` m of ``point`` catches there
    at ``time`` s."""

    name: str
    point: tuple
    time: float
    radius: float


def spread_fire(surfaces, ignitions, obstacles=(), up=(0.0, 0.0, 1.0), max_rounds=None) -> list:
    """When each vertex of each surface catches: a list of (V,) arrays, s (``inf`` never), one per surface.
    ``obstacles``: (vertices, triangles) world meshes that block flames. Raises SpreadError for an ignition
    that reaches no spreading surface."""
    return SpreadingFire(surfaces, ignitions, obstacles, up, max_rounds).arrival


class SpreadingFire:
    """``spread_fire`` kept: its fronts, so that later catches (``catch``: a flare touching a surface during
    the simulation, core/flare_ignition.py) spread from where they land and jump on as the first ones did.
    ``arrival``: (V,) s per surface, ``inf`` never."""

    def __init__(self, surfaces, ignitions, obstacles=(), up=(0.0, 0.0, 1.0), max_rounds=None):
        up = np.asarray(up, float)
        self.up = up / np.linalg.norm(up)
        self.surfaces = list(surfaces)
        self.max_rounds = max_rounds
        spreading = [s for s in self.surfaces if s.spreads]
        for s in spreading:
            s.front = SurfaceFront(s.vertices, s.triangles, s.settings, s.name)
            if s.seeds is not None:
                s.front.seed(*s.seeds)
        for ignition in ignitions:
            lit = [s.front.ignite(ignition.point, ignition.time, ignition.radius) for s in spreading]
            if not any(lit):
                raise SpreadError(
                    f'The ignition "{ignition.name}" is not on any emitter that spreads fire: move it onto one '
                    f"(within {ignition.radius:.3g} m of its surface) or turn Spread on for the emitter it touches"
                )
        self.arrival = []
        for s in self.surfaces:
            if s.spreads:
                self.arrival.append(s.front.spread())
            else:
                self.arrival.append(np.full(len(s.vertices), float(s.start)))
        self.blockers = [_Blocker(*mesh) for mesh in obstacles]
        self._jump(set(range(len(self.surfaces))))

    def catch(self, index, vertex_ids, times, origins=None) -> set:
        """Surface ``index``'s vertices catch at these times (where that is sooner; ``origins``: when the fire
        they belong to caught, for a growing front): its front spreads from them and the fire jumps on. The
        surfaces whose times fell."""
        target = self.surfaces[index]
        vertex_ids, times = np.asarray(vertex_ids, np.int64), np.asarray(times, float)
        origins = times if origins is None else np.asarray(origins, float)
        sooner = times < self.arrival[index][vertex_ids]
        if not target.spreads or not sooner.any():
            return set()
        target.front.seed(vertex_ids[sooner], times[sooner], origins[sooner])
        self.arrival[index] = target.front.spread()
        return {index} | self._jump({index})

    def refront(self, index, vertices, time: float) -> set:
        """Surface ``index`` deformed (its vertices now ``vertices``): its front made again at ``time``
        (``front_deformation.refront``), and the fire jumps on from it. The surfaces whose times changed."""
        surface = self.surfaces[index]
        surface.front = refront(surface.front, np.asarray(vertices, float), time)
        surface.vertices = surface.front.vertices
        self.arrival[index] = surface.front.arrival
        return {index} | self._jump({index})

    def jump_from(self, index, not_before: float) -> set:
        """The fire jumps on from surface ``index`` again (its flames stood taller: ``flame_heights``), none
        catching before ``not_before`` s. The surfaces whose times fell."""
        return self._jump({index}, not_before)

    def set_front_state(self, index, state: dict):
        """Surface ``index``'s front as saved (``SurfaceFront.state``, a resumed simulation's): it continues
        from there."""
        surface = self.surfaces[index]
        if "vertices" in state:  # made again over a deformed shape before it was saved
            surface.front = SurfaceFront(state["vertices"], surface.triangles, surface.settings, surface.name)
            surface.vertices = surface.front.vertices
        surface.front.set_state(state)
        self.arrival[index] = surface.front.arrival

    def _jump(self, changed, not_before: float = -np.inf) -> set:
        """Jumps from the surfaces in ``changed`` (their times fell), round after round, none catching before
        ``not_before`` s; the surfaces whose times fell."""
        surfaces, arrival = self.surfaces, self.arrival
        rounds = self.max_rounds or 4 * len(surfaces) + 4
        fell = set()
        for _ in range(rounds):
            newly = set()
            for j, target in enumerate(surfaces):
                if not target.spreads or target.jump_distance <= 0:
                    continue
                caught = False
                for i, burning in enumerate(surfaces):
                    if i == j or i not in changed:
                        continue
                    times = _jump_times(burning, arrival[i], target, self.up, self.blockers, not_before)
                    better = times < arrival[j]
                    if better.any():
                        target.front.seed(np.flatnonzero(better), times[better])
                        caught = True
                if caught:
                    arrival[j] = target.front.spread()
                    newly.add(j)
            if not newly:
                break
            fell |= newly
            changed = newly
        return fell


def _burning_cells(vertices, times, cell, heights):
    """The earliest-burning vertex of each cell of size ``cell`` among those that burn: (points, times, the
    tallest of ``heights`` (per vertex) in the cell)."""
    burns = np.isfinite(times)
    points, times, heights = vertices[burns], times[burns], heights[burns]
    if len(points) == 0:
        return points, times, heights
    keys = np.floor(points / cell).astype(np.int64)
    order = np.lexsort((times, keys[:, 2], keys[:, 1], keys[:, 0]))
    keys = keys[order]
    first = np.ones(len(order), bool)
    first[1:] = np.any(keys[1:] != keys[:-1], axis=1)
    rows = order[first]
    tallest = np.maximum.reduceat(heights[order], np.flatnonzero(first))
    return points[rows], times[rows], tallest


def _jump_times(burning, burning_times, target, up, blockers, not_before=-np.inf):
    """When each vertex of ``target`` catches from the flames of ``burning`` (inf: never)."""
    jump, height = target.jump_distance, max(burning.flame_height, 0.0)
    out = np.full(len(target.vertices), np.inf)
    # Cells of a quarter of the shorter reach (the sideways one, mostly): a cell's earliest point stands for
    # the others within a small share of where the flames reach.
    cell = max(min(jump, height) if height > 0 else jump, 1e-6) / _CELLS_PER_REACH
    heights = np.full(len(burning.vertices), height)
    if burning.flame_heights is not None:  # taller where the simulated flames stood taller
        heights = np.maximum(heights, burning.flame_heights)
    points, times, heights = _burning_cells(burning.vertices, burning_times, cell, heights)
    if len(points) == 0:
        return out
    reach = max(jump, float(heights.max()))
    lo, hi = points.min(axis=0) - reach, points.max(axis=0) + reach
    near = np.flatnonzero(np.all((target.vertices >= lo) & (target.vertices <= hi), axis=1))
    if near.size == 0:
        return out
    targets = target.vertices[near]
    rows = max(1, _PAIR_CHUNK // len(points))
    for first in range(0, len(targets), rows):
        q = targets[first : first + rows]
        d = q[:, None, :] - points[None, :, :]  # (n, m, 3)
        rise = d @ up
        across = np.linalg.norm(d - rise[..., None] * up, axis=-1)
        above = np.maximum(rise, 0.0) / np.maximum(heights, 1e-9)[None, :]
        below = np.maximum(-rise, 0.0) / jump
        rho = np.sqrt((across / jump) ** 2 + above**2 + below**2)
        delay = JUMP_DELAY * rho
        ok = rho <= 1.0
        if burning.burn_time > 0:
            ok &= delay < burning.burn_time
        qi, pi = np.nonzero(ok)
        if qi.size == 0:
            continue
        caught = np.maximum(times[pi] + delay[qi, pi], not_before)
        for blocker in blockers:
            clear = ~blocker.blocks(points[pi], q[qi])
            qi, pi, caught = qi[clear], pi[clear], caught[clear]
        best = np.full(len(q), np.inf)
        np.minimum.at(best, qi, caught)
        out[near[first : first + rows]] = best
    return out


class _Blocker:
    """An obstacle's triangles, for whether a straight segment crosses one (Möller–Trumbore)."""

    def __init__(self, vertices, triangles):
        v = np.asarray(vertices, float)
        t = np.asarray(triangles, np.int64)
        self.a = v[t[:, 0]]
        self.e1 = v[t[:, 1]] - self.a
        self.e2 = v[t[:, 2]] - self.a
        corners = v[t]
        self.lo, self.hi = corners.min(axis=1), corners.max(axis=1)

    def blocks(self, starts, ends, chunk=1 << 21):
        """(n,) True where the segment starts[k] → ends[k] crosses a triangle."""
        out = np.zeros(len(starts), bool)
        if len(self.a) == 0 or len(starts) == 0:
            return out
        seg_lo, seg_hi = np.minimum(starts, ends), np.maximum(starts, ends)
        near = np.flatnonzero(np.all((seg_hi >= self.lo.min(axis=0)) & (seg_lo <= self.hi.max(axis=0)), axis=1))
        rows = max(1, chunk // len(self.a))
        for first in range(0, len(near), rows):
            k = near[first : first + rows]
            o = starts[k][:, None, :]
            d = (ends[k] - starts[k])[:, None, :]
            p = np.cross(d, self.e2[None])
            det = np.einsum("nmi,mi->nm", p, self.e1)
            valid = np.abs(det) > 1e-14
            inv = 1.0 / np.where(valid, det, 1.0)
            s = o - self.a[None]
            u = np.einsum("nmi,nmi->nm", s, p) * inv
            qv = np.cross(s, self.e1[None])
            v = np.einsum("nmi,nmi->nm", d, qv) * inv
            t = np.einsum("mi,nmi->nm", self.e2, qv) * inv
            hit = valid & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9) & (t < 1 - 1e-9)
            out[k] = hit.any(axis=1)
        return out
