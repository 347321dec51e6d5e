"""Flares lighting other emitters while the fire burns.

A flare is a detached glimmer (core/glimmers.py): a flame that has let go of its surface and rides the air.
When a flare's base comes within a spreading surface's Jump Distance of that surface (another emitter's
flare: a surface's own flares fly off where its front already is), the surface catches at its point nearest
the flare, JUMP_DELAY · d / reach seconds later (the nearer, the sooner, as a jump between emitters does);
its front spreads from there and the fire jumps on (``flame_jump.SpreadingFire.catch``, called by
``live_spread.LiveSpread`` at the end of each simulation step, with the flares as the step left them).

Cost: flares outside a surface's box grown by its reach are dropped first; the surface's vertices are filed
by cell (once, and again when it moves), each flare's nearest vertex is looked for in the 27 cells round it,
and only the triangles round that vertex are measured exactly.
"""

from __future__ import annotations

import numpy as np

from .flame_jump import JUMP_DELAY
from .spread import _closest_on_triangles


def flare_rows(glimmers, own_source: int):
    """Rows of the flares in ``glimmers`` not born at source ``own_source``."""
    g = glimmers
    return np.flatnonzero(g.detached & (g.length > 0) & (g.source != own_source))


class FlareReach:
    """Where flares light one spreading surface (a ``flame_jump.SpreadingSurface`` with its front)."""

    def __init__(self, surface):
        self.surface = surface
        self._cells = None  # its vertices by cell (made again when the surface moves)

    def caught(self, vertices, points, time):
        """(vertex ids, times, when each catch's fire began, flares) where flares at ``points`` light the
        surface, its vertices now at ``vertices`` (it may move: the same vertices as its front's), at ``time``;
        None: none."""
        surface = self.surface
        reach = surface.jump_distance
        cells = self._cells
        if cells is None or not cells.fits(vertices):
            cells = self._cells = _VertexCells(vertices, surface.triangles, reach, surface.front.incidence)
        points = points[np.all((points >= cells.lo) & (points <= cells.hi), axis=1)]
        if len(points) == 0:
            return None
        nearest, distance = cells.nearest_vertex(points)
        # A point within the reach of a triangle is within the reach and an edge of its corners.
        close = np.flatnonzero(distance <= reach + cells.longest_edge)
        if close.size == 0:
            return None
        points, nearest = points[close], nearest[close]
        # The nearest point of the triangles round each flare's nearest vertex.
        count = cells.incidence.start[nearest + 1] - cells.incidence.start[nearest]
        flare = np.repeat(np.arange(len(points)), count)
        offsets = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        rows = cells.incidence.triangles[np.repeat(cells.incidence.start[nearest], count) + offsets]
        tri = surface.triangles[rows]
        with np.errstate(invalid="ignore", divide="ignore"):
            q = _closest_on_triangles(points[flare], vertices[tri[:, 0]], vertices[tri[:, 1]], vertices[tri[:, 2]])
        d = np.linalg.norm(q - points[flare], axis=1)
        d[np.isnan(d)] = np.inf  # a degenerate triangle
        order = np.lexsort((rows, d, flare))  # per flare its nearest triangle (ties: the lowest row)
        first = np.ones(len(order), bool)
        first[1:] = flare[order][1:] != flare[order][:-1]
        pick = order[first]
        pick = pick[d[pick] <= reach]
        # Only a triangle with a corner still to catch after now can catch sooner.
        pick = pick[(surface.front.arrival[tri[pick]] > time).any(axis=1)]
        if pick.size == 0:
            return None
        rows, tri = rows[pick], tri[pick]
        # Where the flare touches, as a mix of the triangle's corners: the same point on the front's mesh.
        bary = _barycentric(q[pick], vertices[tri[:, 0]], vertices[tri[:, 1]], vertices[tri[:, 2]])
        front_vertices = surface.front.vertices
        touch = np.einsum("nk,nkd->nd", bary, front_vertices[tri])
        lit = time + JUMP_DELAY * d[pick] / reach
        ids = tri.ravel()
        offsets = front_vertices[ids] - np.repeat(touch, 3, axis=0)
        times = np.repeat(lit, 3) + surface.front.metric.travel_time(np.repeat(rows, 3), offsets)
        return ids, times, np.repeat(lit, 3), int(pick.size)


_NEIGHBOURS = np.stack(np.meshgrid(*[np.arange(-1, 2)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
_FLARE_CHUNK = 256


class _VertexCells:
    """A surface's vertices by cubic cell of its reach and its longest edge: a flare's nearest vertex among
    the 27 cells round it (every corner of a triangle the flare reaches is among them)."""

    def __init__(self, vertices, triangles, reach, incidence):
        self.vertices = vertices
        self.incidence = incidence
        edges = vertices[triangles] - vertices[np.roll(triangles, 1, axis=1)]
        self.longest_edge = float(np.linalg.norm(edges, axis=2).max())
        self.cell = max(reach + self.longest_edge, 1e-9)
        self.lo, self.hi = vertices.min(axis=0) - reach, vertices.max(axis=0) + reach
        keys = self._keys(self._coords(vertices))
        self.order = np.argsort(keys, kind="stable")
        self.sorted_keys = keys[self.order]

    def fits(self, vertices) -> bool:
        return vertices is self.vertices or np.array_equal(vertices, self.vertices)

    def _coords(self, points):
        return np.floor((points - self.lo) / self.cell).astype(np.int64) + 1  # ≥ 0 with the neighbours

    @staticmethod
    def _keys(coords):
        return (coords[..., 0] << 42) | (coords[..., 1] << 21) | coords[..., 2]

    def nearest_vertex(self, points):
        """Each point's nearest vertex within the cells round it and its distance (inf: none there)."""
        nearest = np.zeros(len(points), np.int64)
        distance = np.full(len(points), np.inf)
        for first in range(0, len(points), _FLARE_CHUNK):
            p = points[first : first + _FLARE_CHUNK]
            keys = self._keys(self._coords(p)[:, None, :] + _NEIGHBOURS[None]).ravel()
            start = np.searchsorted(self.sorted_keys, keys, side="left")
            count = np.searchsorted(self.sorted_keys, keys, side="right") - start
            owner = np.repeat(np.repeat(np.arange(len(p)), len(_NEIGHBOURS)), count)
            if owner.size == 0:
                continue
            k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
            ids = self.order[np.repeat(start, count) + k]
            offset = self.vertices[ids] - p[owner]
            d2 = np.einsum("ij,ij->i", offset, offset)
            # ``owner`` runs in order: each point's pairs are one run; its first nearest wins a tie.
            runs = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
            least = np.minimum.reduceat(d2, runs)
            hits = np.flatnonzero(d2 == np.repeat(least, np.diff(np.r_[runs, len(d2)])))
            pick = hits[np.r_[True, owner[hits][1:] != owner[hits][:-1]]]
            nearest[first + owner[pick]] = ids[pick]
            distance[first + owner[pick]] = np.sqrt(d2[pick])
        return nearest, distance


def _barycentric(p, a, b, c):
    """(n, 3) weights of the points ``p`` in triangles (a, b, c), for points on them."""
    v0, v1, v2 = b - a, c - a, p - a
    d00, d01, d11 = (np.einsum("ij,ij->i", x, y) for x, y in ((v0, v0), (v0, v1), (v1, v1)))
    d20, d21 = np.einsum("ij,ij->i", v2, v0), np.einsum("ij,ij->i", v2, v1)
    denom = d00 * d11 - d01 * d01
    safe = np.where(np.abs(denom) > 0, denom, 1.0)
    v = np.where(np.abs(denom) > 0, (d11 * d20 - d01 * d21) / safe, 1 / 3)
    w = np.where(np.abs(denom) > 0, (d00 * d21 - d01 * d20) / safe, 1 / 3)
    return np.clip(np.stack([1.0 - v - w, v, w], axis=1), 0.0, 1.0)
