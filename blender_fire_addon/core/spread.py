"""Fire that spreads by itself over surfaces: when each vertex of a mesh ignites, from ignition points.

The flame front is a travel-time field over the triangles (an anisotropic geodesic distance). In each
triangle the front moves, per unit of time, to an ellipse round where it started (Huygens' principle, as
wildland fire models draw it): Spread Speed sideways, Upward Factor times that straight up the surface
(the flame heats the fuel above it), ``downward_factor`` times it straight down, and pushed downwind by a
share of the wind along the surface. On a horizontal surface up is across it, so the front is a circle
there; the factors grow with the surface's steepness (the sine of its slope). The speeds are in
``SpreadSettings``; the facts behind them in the project's fire-facts ("Flame spread").

The travel time of a vector d inside a triangle is a Randers norm: with A the ellipse's axes (over the
speed) and g = A⁻¹·(its centre), e = A⁻¹·d, t(d) = (√(eᵀ M e) − e·g) / k, k = 1 − |g|², M = g gᵀ + k I.
A vertex's time is the least over the opposite edge's points P (the edge's times linear between its ends)
of T(P) + t(C − P): a convex function of where P is, minimised in closed form. The times are relaxed over
every triangle that touches a vertex whose time fell, until none falls (a label-correcting fast marching,
vectorised over the triangles, ``np.minimum.at`` for the vertices several triangles update): the front
crosses triangles, so it is not bent along the mesh's edges as a shortest path over edges would be.

Meshes may be non-manifold, in several parts, with stray vertices: triangles are updated one by one, and
a part no ignition reaches keeps ``inf`` (it may still catch from another burning surface: ``jump``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .spread_growth import FrontGrowth
from .validation import FireSettingsError, check_number

DEFAULT_UPWARD_FACTOR = 20.0
"""Upward over sideways spread: "one to two orders of magnitude faster" (fire-facts, Flame spread), at the
low end so that a sideways creep still shows within a shot."""
DEFAULT_DOWNWARD_FACTOR = 0.5
"""Downward over sideways spread: opposed spread, the slowest (the flame leans away from the fuel below)."""
DEFAULT_SPREAD_SPEED = 0.05
"""m/s sideways: a thin fuel's (cloth, card), quick enough to see in a shot; thick wood is 100 times slower."""
DEFAULT_BURN_TIME = 4.0
"""Seconds a point of full fuel burns once the front reaches it."""
DEFAULT_JUMP_DISTANCE = 0.15
"""m to the side another emitter's flames reach to set an emitter alight."""
WIND_SHARE = 0.1
"""Share of the wind along a surface the front is pushed by: wind-driven fires run at roughly a tenth of
the wind speed (fire-facts, the "10 % rule")."""
_MAX_DRIFT = 0.95
"""Most the wind may push the front, as a share of its speed against the wind (|g| < 1): it still creeps
upwind."""
DEFAULT_GROWTH_LENGTH = 0.1
"""m the front runs before its speed has doubled, when it speeds up (``SpreadSettings.max_speedup`` > 1)."""
_RELATIVE_TOLERANCE = 1e-9
"""A vertex whose time falls by less than this share is settled (floating-point noise, not progress)."""


class SpreadError(FireSettingsError):
    """A spread that cannot be computed: a speed of 0, an ignition off every surface."""


@dataclass(frozen=True)
class SpreadSettings:
    """How a fire spreads over one surface.

    ``speed``: m/s sideways on a wall, and every way on a floor (the fuel's opposed spread rate);
    ``upward_factor``: straight up a vertical surface, over ``speed``; ``downward_factor``: straight down;
    ``up``: the world's up (against gravity), unit vector; ``wind``: m/s in the world, of which WIND_SHARE
    along the surface pushes the front; ``max_speedup``: how many times faster the front may run as its flames
    grow (1: never faster), ``growth_length``: m it runs before its speed has doubled (core/spread_growth.py).
    """

    speed: float
    upward_factor: float = DEFAULT_UPWARD_FACTOR
    downward_factor: float = DEFAULT_DOWNWARD_FACTOR
    up: tuple = (0.0, 0.0, 1.0)
    wind: tuple = (0.0, 0.0, 0.0)
    max_speedup: float = 1.0
    growth_length: float = DEFAULT_GROWTH_LENGTH

    def __post_init__(self):
        if not np.isfinite(self.speed) or self.speed <= 0:
            raise SpreadError(f"the Spread Speed must be more than 0 m/s, got {self.speed:g}")
        check_number("speed", self.speed, low=0, high=1e3)
        check_number("upward_factor", self.upward_factor, low=1, high=1e3)
        check_number("downward_factor", self.downward_factor, low=1e-3, high=1)
        check_number("max_speedup", self.max_speedup, low=1, high=1e3)
        check_number("growth_length", self.growth_length, low=1e-4, high=1e3)
        up = np.asarray(self.up, float)
        if up.shape != (3,) or not np.all(np.isfinite(up)) or np.linalg.norm(up) < 1e-9:
            raise FireSettingsError(f"up must be a non-zero 3-vector, got {self.up}")
        wind = np.asarray(self.wind, float)
        if wind.shape != (3,) or not np.all(np.isfinite(wind)):
            raise FireSettingsError(f"wind must be a finite 3-vector, got {self.wind}")


class _TriangleMetric:
    """Per-triangle travel-time norm (see the module docstring): the in-plane frame (up the slope, across
    it), the ellipse's inverse axes over the speed (s/m), and g, k, M."""

    def __init__(self, vertices, triangles, settings: SpreadSettings):
        a, b, c = (vertices[triangles[:, i]] for i in range(3))
        normal = np.cross(b - a, c - a)
        length = np.linalg.norm(normal, axis=1)
        self.flat = length > 0
        normal = normal / np.where(self.flat, length, 1.0)[:, None]
        up = np.asarray(settings.up, float)
        up = up / np.linalg.norm(up)
        slope = up - (normal @ up)[:, None] * normal  # up along the surface; its length is the steepness
        steep = np.linalg.norm(slope, axis=1)
        edge = b - a
        fallback = edge / np.maximum(np.linalg.norm(edge, axis=1), 1e-300)[:, None]
        along = np.where((steep > 1e-9)[:, None], slope / np.maximum(steep, 1e-300)[:, None], fallback)
        across = np.cross(normal, along)
        s = np.clip(steep, 0.0, 1.0)
        upward = 1.0 + (settings.upward_factor - 1.0) * s
        downward = 1.0 + (settings.downward_factor - 1.0) * s
        # Ellipse (in units of the speed): reaches `upward` up, `downward` down, 1 across its start.
        major = 0.5 * (upward + downward)
        offset = 0.5 * (upward - downward)
        minor = major / np.sqrt(upward * downward)
        speed = settings.speed
        self.inverse_axes = np.stack([1.0 / (major * speed), 1.0 / (minor * speed)], axis=1)  # (T, 2)
        self.fastest = float(np.max((major + offset)[self.flat], initial=1.0)) * speed  # m/s, up the steepest
        self.frame = np.stack([along, across], axis=1)  # (T, 2, 3)
        wind = WIND_SHARE * np.asarray(settings.wind, float)
        drift = np.stack([offset * speed + along @ wind, across @ wind], axis=1)
        g = drift * self.inverse_axes
        # The wind may not push the front past _MAX_DRIFT of its speed upwind (the slope alone never does:
        # its offset is less than the ellipse's half axis).
        size = np.linalg.norm(g, axis=1)
        most = np.maximum(_MAX_DRIFT, offset / major)
        g *= (np.minimum(size, most) / np.maximum(size, 1e-300))[:, None]
        self.g = g
        self.k = 1.0 - np.einsum("ij,ij->i", g, g)

    def local(self, rows, vectors):
        """``vectors`` (n, 3) in the frames of triangles ``rows``, over the axes: e = A⁻¹ d, (n, 2)."""
        return np.einsum("nij,nj->ni", self.frame[rows], vectors) * self.inverse_axes[rows]

    def quadratic(self, rows, x, y):
        """xᵀ M y for (n, 2) rows of e-vectors, M = g gᵀ + k I of triangles ``rows``."""
        g = self.g[rows]
        return np.einsum("ij,ij->i", x, g) * np.einsum("ij,ij->i", y, g) + self.k[rows] * np.einsum("ij,ij->i", x, y)

    def travel_time(self, rows, vectors):
        """Seconds for the front to cross ``vectors`` (n, 3) in triangles ``rows``."""
        e = self.local(rows, vectors)
        root = np.sqrt(np.maximum(self.quadratic(rows, e, e), 0.0))
        return (root - np.einsum("ij,ij->i", e, self.g[rows])) / self.k[rows]


def _corner_updates(metric, vertices, triangles, rows, times, origin=None):
    """For triangles ``rows``, each corner's time from the other two: (3n,) vertex ids and candidate times
    (and, given each vertex's ``origin``, the origin of the corner the candidate came from most)."""
    tri = triangles[rows]
    ids, candidates, origins = [], [], []
    for corner in range(3):
        c, a, b = tri[:, corner], tri[:, (corner + 1) % 3], tri[:, (corner + 2) % 3]
        ta, tb = times[a], times[b]
        ea = metric.local(rows, vertices[c] - vertices[a])
        eb = metric.local(rows, vertices[c] - vertices[b])
        k, g = metric.k[rows], metric.g[rows]
        # f(λ) = T_B + λ(T_A − T_B) + (√Q(λ) − e(λ)·g)/k, e(λ) = e_B + λΔ, Q = eᵀMe = pλ² + qλ + r.
        delta = ea - eb
        p = metric.quadratic(rows, delta, delta)
        q = 2.0 * metric.quadratic(rows, delta, eb)
        r = metric.quadratic(rows, eb, eb)
        gb = np.einsum("ij,ij->i", eb, g)
        gd = np.einsum("ij,ij->i", delta, g)
        both = np.isfinite(ta) & np.isfinite(tb)
        dt = np.subtract(ta, tb, out=np.zeros(len(rows)), where=both)
        # k·f = k·T_B − e_B·g + γλ + √Q with γ = k(T_A − T_B) − Δ·g: stationary where
        # (2pλ + q) = −2γ√Q, i.e. u = 2pλ + q = −γ √(D / (p − γ²)), D = 4pr − q² (≥ 0: M is positive).
        gamma = k * dt - gd
        disc = np.maximum(4.0 * p * r - q * q, 0.0)
        room = p - gamma * gamma
        inner = both & (room > 0) & (p > 0)
        u = -gamma * np.sqrt(disc / np.where(inner, room, 1.0))
        lam = np.clip((u - q) / np.where(p > 0, 2.0 * p, 1.0), 0.0, 1.0)
        lam = np.where(inner, lam, 0.0)
        quad = np.maximum(p * lam * lam + q * lam + r, 0.0)
        interior = np.where(both, tb + lam * dt + (np.sqrt(quad) - gb - lam * gd) / k, np.inf)
        from_a = ta + (np.sqrt(np.maximum(p + q + r, 0.0)) - gb - gd) / k
        from_b = tb + (np.sqrt(np.maximum(r, 0.0)) - gb) / k
        best = np.minimum(np.minimum(interior, from_a), from_b)
        keep = metric.flat[rows]
        ids.append(c[keep])
        candidates.append(best[keep])
        if origin is not None:
            nearer = np.where(lam >= 0.5, origin[a], origin[b])  # P = B + λ(A − B)
            came = np.where(best == from_a, origin[a], np.where(best == from_b, origin[b], nearer))
            origins.append(came[keep])
    if origin is not None:
        return np.concatenate(ids), np.concatenate(candidates), np.concatenate(origins)
    return np.concatenate(ids), np.concatenate(candidates)


class _Incidence:
    """Triangles round each vertex (CSR)."""

    def __init__(self, triangles, vertex_count):
        flat = triangles.ravel()
        order = np.argsort(flat, kind="stable")
        self.triangles = order // 3
        self.start = np.searchsorted(flat[order], np.arange(vertex_count + 1))

    def around(self, vertex_ids):
        start, stop = self.start[vertex_ids], self.start[vertex_ids + 1]
        count = stop - start
        offsets = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        return np.unique(self.triangles[np.repeat(start, count) + offsets])


def _check_surface(vertices, triangles, name):
    v = np.asarray(vertices, float)
    t = np.asarray(triangles, np.int64)
    if v.ndim != 2 or v.shape[1] != 3 or not np.all(np.isfinite(v)):
        raise FireSettingsError(f"{name}: vertices must be finite (V, 3), got shape {v.shape}")
    if t.ndim != 2 or t.shape[1] != 3:
        raise FireSettingsError(f"{name}: triangles must be (T, 3), got shape {t.shape}")
    if len(t) == 0:
        raise SpreadError(f"{name} has no faces for a fire to spread over")
    if t.min() < 0 or t.max() >= len(v):
        raise FireSettingsError(f"{name}: triangles name vertices the mesh does not have")
    return v, t


class SurfaceFront:
    """The flame front over one mesh (world space, metres): ``arrival`` (V,) seconds, ``inf`` where it
    never arrives. Seed it (``ignite`` at points, ``seed`` per vertex), then ``spread``."""

    def __init__(self, vertices, triangles, settings: SpreadSettings, name="surface"):
        self.name = name
        self.vertices, self.triangles = _check_surface(vertices, triangles, name)
        self.settings = settings
        self.metric = _TriangleMetric(self.vertices, self.triangles, settings)
        self.incidence = _Incidence(self.triangles, len(self.vertices))
        self.growth = FrontGrowth.of(settings, self.metric.fastest)
        self.base = np.full(len(self.vertices), np.inf)
        """Times at the speeds set (the relaxed field); ``arrival`` is the same array unless the front speeds
        up as it grows (``growth``): then arrival = origin + growth.elapsed(base − origin)."""
        self.arrival = self.base if self.growth is None else self.base.copy()
        self.origin = np.zeros(len(self.vertices)) if self.growth is not None else None
        """When the seed each vertex's front came from caught (a growing front's clock starts there)."""
        self._changed = np.zeros(len(self.vertices), bool)
        self.iterations = 0
        self.seeds = (np.zeros(0, np.int64), np.zeros(0), np.zeros(0))
        """Every seed so far, (vertex ids, times, origins): a front made again over a deformed surface
        (core/front_deformation.py) is seeded again from those still to come."""

    def nearest_point(self, point):
        """The surface's nearest point to ``point``: (distance, triangle, point)."""
        p = np.asarray(point, float)
        a, b, c = (self.vertices[self.triangles[:, i]] for i in range(3))
        q = _closest_on_triangles(p, a, b, c)
        d = np.linalg.norm(q - p, axis=1)
        d[~self.metric.flat | np.isnan(d)] = np.inf  # degenerate triangles (a pole's) have no nearest point
        row = int(np.argmin(d))
        return float(d[row]), row, q[row]

    def ignite(self, point, time, radius=0.0) -> bool:
        """Light the surface at ``time`` s from ``point``: every vertex within ``radius`` m of it, and from
        the nearest surface point when that is within ``radius`` (or on the surface). False when the
        surface is farther than that."""
        distance, row, nearest = self.nearest_point(point)
        if distance > max(radius, 1e-6 * _size(self.vertices)):
            return False
        corners = self.triangles[row]
        rows = np.full(3, row)
        times = time + self.metric.travel_time(rows, self.vertices[corners] - nearest)
        self.seed(corners, times, origins=time)
        close = np.flatnonzero(np.linalg.norm(self.vertices - np.asarray(point, float), axis=1) <= radius)
        self.seed(close, np.full(len(close), float(time)))
        return True

    def seed(self, vertex_ids, times, origins=None):
        """These vertices catch at these times (or earlier, when they already do). A growing front's times
        are at the set speeds from ``origins``, when the fire they belong to caught (default: the times)."""
        vertex_ids = np.asarray(vertex_ids, np.int64)
        times = np.asarray(times, float)
        kept = times if origins is None else np.broadcast_to(np.asarray(origins, float), times.shape)
        self.seeds = tuple(np.concatenate([old, new]) for old, new in zip(self.seeds, (vertex_ids, times, kept)))
        if self.growth is None:
            before = self.arrival[vertex_ids].copy()
            np.minimum.at(self.arrival, vertex_ids, times)
            self._changed[vertex_ids[self.arrival[vertex_ids] < before]] = True
            return
        # A seed starts a fire of its own, small, its clock from ``origins`` (its own time when not given: an
        # ignition's corners run on the ignition's clock).
        origins = times if origins is None else np.broadcast_to(np.asarray(origins, float), times.shape)
        real = self.growth.arrival(times, origins)
        order = np.lexsort((real, vertex_ids))  # per vertex its soonest seed
        first = np.r_[True, vertex_ids[order][1:] != vertex_ids[order][:-1]]
        pick = order[first]
        ids = vertex_ids[pick]
        sooner = real[pick] < self.arrival[ids]
        ids, pick = ids[sooner], pick[sooner]
        self.base[ids], self.origin[ids], self.arrival[ids] = times[pick], origins[pick], real[pick]
        self._changed[ids] = True

    def spread(self, max_iterations=100_000):
        """Relax the times until none falls (see the module docstring); returns ``arrival``."""
        active = np.flatnonzero(self._changed)
        self._changed[:] = False
        rounds = 0  # per call: a resumed front must settle as the uninterrupted one does
        while active.size:
            self.iterations += 1
            rounds += 1
            if rounds > max_iterations:
                raise SpreadError(f"{self.name}: the flame front did not settle in {max_iterations} rounds")
            rows = self.incidence.around(active)
            base = self.base
            if self.growth is None:
                ids, candidates = _corner_updates(self.metric, self.vertices, self.triangles, rows, base)
            else:
                ids, candidates, origins = _corner_updates(
                    self.metric, self.vertices, self.triangles, rows, base, self.origin
                )
            before = base.copy()
            np.minimum.at(base, ids, candidates)
            if self.growth is not None:  # a vertex whose time fell takes the origin it came from
                won = (candidates == base[ids]) & (candidates < before[ids])
                self.origin[ids[won]] = origins[won]
            settled = np.where(np.isfinite(before), before, 0.0)
            settled -= _RELATIVE_TOLERANCE * np.abs(settled)
            fell = (base < settled) | (np.isinf(before) & np.isfinite(base))
            active = np.flatnonzero(fell)
        if self.growth is not None:
            self.arrival[:] = self.growth.arrival(self.base, self.origin)
        return self.arrival

    def state(self) -> dict:
        """What a resumed front continues from: its times (and a growing front's base times and origins),
        and its seeds."""
        out = {"arrival": self.arrival.copy()}
        if self.growth is not None:
            out.update(base=self.base.copy(), origin=self.origin.copy())
        out.update(seed_ids=self.seeds[0].copy(), seed_times=self.seeds[1].copy(), seed_origins=self.seeds[2].copy())
        return out

    def set_state(self, state: dict):
        """Continue from ``state`` (``state()``'s, checked by the caller: one number per vertex, seeds of
        this mesh's vertices)."""
        if self.growth is None:
            self.arrival[:] = state["arrival"]
        else:
            self.arrival[:], self.base[:], self.origin[:] = state["arrival"], state["base"], state["origin"]
        self.seeds = (state["seed_ids"], state["seed_times"], state["seed_origins"])
        self._changed[:] = False


def _size(vertices):
    return float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0))) if len(vertices) else 0.0


def _closest_on_triangles(p, a, b, c):
    """The closest point to ``p`` (3,) on each triangle (a, b, c rows): Ericson's region test, vectorised (NaN
    for a degenerate triangle)."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    denom = va + vb + vc
    safe = np.where(np.abs(denom) > 0, denom, 1.0)
    v = vb / safe
    w = vc / safe
    out = a + ab * v[:, None] + ac * w[:, None]  # inside the face
    with np.errstate(divide="ignore", invalid="ignore"):
        # Edges (the order of the tests below is from least to most specific: later ones win).
        t_bc = np.clip((d4 - d3) / ((d4 - d3) + (d5 - d6)), 0, 1)
        on_bc = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)
        out = np.where(on_bc[:, None], b + (c - b) * t_bc[:, None], out)
        t_ac = np.clip(d2 / (d2 - d6), 0, 1)
        on_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        out = np.where(on_ac[:, None], a + ac * t_ac[:, None], out)
        t_ab = np.clip(d1 / (d1 - d3), 0, 1)
        on_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        out = np.where(on_ab[:, None], a + ab * t_ab[:, None], out)
    out = np.where(((d6 >= 0) & (d5 <= d6))[:, None], c, out)
    out = np.where(((d3 >= 0) & (d4 <= d3))[:, None], b, out)
    out = np.where(((d1 <= 0) & (d2 <= 0))[:, None], a, out)
    return out


def arrival_times(vertices, triangles, ignitions, settings: SpreadSettings, name="surface"):
    """When each vertex of a mesh (world space, metres) catches fire from ``ignitions`` — (point, time s,
    radius m) each — spreading as ``settings`` say: (V,) seconds, ``inf`` where it never does."""
    front = SurfaceFront(vertices, triangles, settings, name)
    for point, time, radius in ignitions:
        front.ignite(point, time, radius)
    return front.spread()


RISE_SHARE = 0.15
"""Share of a point's burn time its flames take to grow to full emission."""
FALL_SHARE = 0.4
"""Share of a point's burn time, at its end, over which its flames die down to nothing."""
NEVER = 1e30
"""Arrival time of a point no front reaches, finite so that it interpolates across a triangle."""


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def burn_level(since, duration):
    """How strongly a point burns (0 … 1) ``since`` seconds after it caught, for ``duration`` seconds in all:
    growing over the first RISE_SHARE of it, full, then dying down over the last FALL_SHARE (smoothly, never
    switched on or off); 0 before it caught, after it burnt out, and where ``duration`` is 0."""
    since = np.asarray(since, float)
    duration = np.asarray(duration, float)
    safe = np.where(duration > 0, duration, 1.0)
    u = since / safe
    level = np.minimum(_smoothstep(u / RISE_SHARE), _smoothstep((1.0 - u) / FALL_SHARE))
    return np.where((duration > 0) & (u > 0) & (u < 1), level, 0.0)


@dataclass
class SurfaceBurn:
    """When each vertex of a surface source caught (``arrival``, (V,) s, ``inf`` never) and how long a point
    of full fuel burns (``burn_time`` s; a point burns for burn_time × its fuel). A point between vertices
    caught at the barycentric mix of its corners' times; it burns from then, but never before the source's
    own ignition time + g · propagation time (its propagation map still delays it)."""

    arrival: np.ndarray
    burn_time: float
    live: object = field(default=None, repr=False, compare=False)
    """The ``live_spread.LiveSpread`` that may change these times as the simulation runs (flares, a deformed
    surface; None: they stay as computed)."""

    def __post_init__(self):
        self.arrival = np.asarray(self.arrival, float)
        if self.arrival.ndim != 1 or np.any(np.isnan(self.arrival)):
            raise FireSettingsError(f"arrival times must be (V,) numbers, got shape {self.arrival.shape}")
        self.burn_time = check_number("burn_time", self.burn_time, low=1e-3, high=1e6)
        self._finite = np.where(np.isfinite(self.arrival), self.arrival, NEVER)

    def caught(self, corners, bary):
        """When points (``corners`` (n, 3) vertex ids, ``bary`` (n, 3)) caught, s."""
        t = self._finite
        return t[corners[:, 0]] * bary[:, 0] + t[corners[:, 1]] * bary[:, 1] + t[corners[:, 2]] * bary[:, 2]

    def level(self, corners, bary, fuel, ignition, propagation, time):
        """How strongly these points burn at ``time`` (0 … 1), for their fuel (``fuel``, the fuel map's
        value) and the source's ``ignition`` (``sources._Ignition``) and propagation values."""
        start = np.maximum(self.caught(corners, bary), ignition.ignition_time + propagation * ignition.propagation_time)
        return burn_level(time - start, self.burn_time * fuel)

    def describe(self) -> dict:
        return {"spread/arrival": self.arrival, "spread/burn_time": self.burn_time}
