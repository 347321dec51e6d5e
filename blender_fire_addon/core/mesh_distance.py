"""Signed distance of a triangle mesh, sampled on a small grid around it (issue 11: obstacles).

The grid's nodes sit at ``origin + (i, j, k) · spacing``. At every node within ``exact_radius`` of the
surface the distance is exact (the distance to the closest point of the closest triangle); farther nodes
hold ±exact_radius, which is all an obstacle needs (its effects reach only a band around the surface).
Between nodes the field is trilinear; its gradient is the trilinear gradient, the surface normal where
the field is exact.

Sign:
* a closed mesh (every edge shared by exactly two triangles) is negative inside, by the parity of the
  surface crossings of a +Z ray from each node (exact for any closed mesh, whatever its normals);
* an open mesh (a plane, a wall, a terrain patch) has no inside: its field is the unsigned distance, and
  an obstacle built from it subtracts a thickness, making the surface a shell (see obstacles.py).

Cost follows the surface, not the grid: exact distances are measured for the nodes in each triangle's
bounding box grown by one spacing, then each node hands its closest triangle on to its face neighbours,
layer by layer out to exact_radius, and a node measures its distance to an offered triangle only where
owners differ (the borders between the triangles' regions, and the growing front). The sign takes one ray
per grid column. The result is exact wherever a node's closest triangle is also one of its neighbours'
(everywhere outside convex parts; at medial points of concave ones, such as the middle of a tube seen
from inside, measured within 15 % of a spacing too far).
"""

from __future__ import annotations

import numpy as np

from .validation import FireSettingsError, check_mesh, check_number

_TINY = 1e-30


def welded_triangles(vertices, triangles):
    """Triangles re-indexed so that vertices at the same place (within 1e-6 of the mesh's size) are one:
    a UV sphere's seam and poles, or a mesh split for sharp edges, are still closed surfaces."""
    v = np.asarray(vertices, dtype=float)
    size = float(np.ptp(v, axis=0).max()) or 1.0
    cells = np.round((v - v.min(axis=0)) / (1e-6 * size)).astype(np.int64)
    _, inverse = np.unique(cells, axis=0, return_inverse=True)
    return inverse.reshape(-1)[np.asarray(triangles, dtype=np.int64)]


def is_closed(vertices, triangles) -> bool:
    """True when, with coincident vertices welded, every edge is shared by exactly two triangles (a
    watertight surface, which has an inside). Collapsed triangles (a UV sphere's poles) are ignored."""
    t = welded_triangles(vertices, triangles)
    t = t[(t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 2] != t[:, 0])]
    if t.size == 0:
        return False
    edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    if edges.size == 0:
        return False
    key = edges[:, 0] * (int(t.max()) + 1) + edges[:, 1]
    _, counts = np.unique(key, return_counts=True)
    return bool(np.all(counts == 2))


def grid_box(vertices, spacing: float, exact_radius: float, margin: float = 0.0):
    """(origin (3,), shape) of the nodes a field of ``vertices`` is sampled on: their bounding box grown by
    ``exact_radius``, one node and ``margin``."""
    lo = vertices.min(axis=0) - exact_radius - spacing - margin
    hi = vertices.max(axis=0) + exact_radius + spacing + margin
    return lo, tuple(int(n) for n in np.ceil((hi - lo) / spacing).astype(np.int64) + 1)


def _seed_boxes(lo, hi, origin, shape, spacing):
    """First and last node (T, 3) of each triangle's bounding box (``lo``, ``hi``: (T, 3)) grown by one
    spacing: the nodes that measure their distance to it first."""
    first = np.maximum(np.ceil((lo - spacing - origin) / spacing), 0).astype(np.int64)
    last = np.minimum(np.floor((hi + spacing - origin) / spacing), np.asarray(shape) - 1).astype(np.int64)
    return first, last


def seed_pair_count(vertices, triangles, origin, shape, spacing: float) -> int:
    """How many (node, triangle) pairs a build measures first (see MeshDistanceField._unsigned): what its
    memory follows, with the triangles and the nodes."""
    corners = vertices[triangles]
    first, last = _seed_boxes(corners.min(axis=1), corners.max(axis=1), origin, shape, spacing)
    return int(np.prod(np.maximum(last - first + 1, 0), axis=1).sum())


class _Triangles:
    """Per-triangle constants of the distance computation, as (3, T) rows."""

    def __init__(self, vertices, triangles):
        a, b, c = (vertices[triangles[:, i]].T for i in range(3))
        self.corners = (a, b, c)
        self.edges = (b - a, c - b, a - c)  # edge i starts at corner i
        normal = np.cross(self.edges[0].T, (c - a).T).T
        area2 = np.sqrt(np.einsum("ij,ij->j", normal, normal))
        self.flat = area2 > 1e-12 * np.maximum(np.einsum("ij,ij->j", self.edges[0], self.edges[0]), _TINY)
        self.unit_normal = np.where(self.flat, normal / np.maximum(area2, _TINY), 0.0)
        # In-plane normal of each edge, pointing into the triangle: a point projects inside the triangle
        # when it is on the inner side of all three edges.
        self.inward = tuple(np.cross(self.unit_normal.T, e.T).T for e in self.edges)
        self.inverse_length2 = tuple(1.0 / np.maximum(np.einsum("ij,ij->j", e, e), _TINY) for e in self.edges)
        self.lo = np.minimum(np.minimum(a, b), c)
        self.hi = np.maximum(np.maximum(a, b), c)


def _segment_distance2(p, start, edge, inverse_length2):
    """Squared distance from (3, P) points to segments start + t·edge, t ∈ [0, 1] (all (3, P))."""
    d = p - start
    t = np.einsum("ij,ij->j", d, edge)
    t *= inverse_length2
    np.minimum(np.maximum(t, 0.0, out=t), 1.0, out=t)
    d -= edge * t
    return np.einsum("ij,ij->j", d, d)


def point_triangle_distance(points, vertices, triangles, pairs_point, pairs_triangle, tris=None):
    """Exact distance from points[pairs_point] to triangles[pairs_triangle], for (P,) index pairs."""
    tris = tris or _Triangles(vertices, triangles)
    p = np.asarray(points, dtype=float).T[:, pairs_point]
    ti = pairs_triangle
    best = None
    inside = tris.flat[ti].copy()
    for i in range(3):
        start = tris.corners[i][:, ti]
        inside &= np.einsum("ij,ij->j", p - start, tris.inward[i][:, ti]) >= 0.0
        d2 = _segment_distance2(p, start, tris.edges[i][:, ti], tris.inverse_length2[i][ti])
        best = d2 if best is None else np.minimum(best, d2, out=best)
    plane = np.einsum("ij,ij->j", p - tris.corners[0][:, ti], tris.unit_normal[:, ti])
    np.minimum(best, np.where(inside, plane * plane, np.inf), out=best)
    return np.sqrt(best)


def _enumerate_boxes(first, last):
    """All integer points of the boxes first[b] … last[b] (inclusive, (B, D) ints): (box id, (P, D) point)."""
    size = np.maximum(last - first + 1, 0)
    count = np.prod(size, axis=1)
    box = np.repeat(np.arange(len(first)), count)
    k = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
    coords = np.empty((k.size, first.shape[1]), np.int64)
    for axis in range(first.shape[1] - 1, -1, -1):  # mixed radix, last axis fastest
        s = size[box, axis]
        coords[:, axis] = first[box, axis] + k % s
        k //= s
    return box, coords


class TrilinearGrid:
    """Values on a regular grid of nodes ``origin + (i, j, k) · spacing``, interpolated trilinearly (with the
    exact gradient of that interpolation). Points outside the grid read its boundary."""

    def __init__(self, values, origin, spacing: float):
        self.shape = tuple(values.shape)
        self.origin = np.asarray(origin, dtype=float)
        self.spacing = float(spacing)
        # float64 values (the interpolation wants them anyway); constants of the lookups.
        self._flat_values = np.asarray(values, dtype=np.float64).reshape(-1)
        n = np.asarray(self.shape)
        self._origin_column = self.origin[:, None]
        self._last_node = (n - 1)[:, None].astype(float)
        self._last_cell = (n - 2)[:, None]
        self._strides = (int(n[1] * n[2]), int(n[2]))
        self._corner_offsets = np.array(
            [dx * n[1] * n[2] + dy * n[2] + dz for dx in (0, 1) for dy in (0, 1) for dz in (0, 1)]
        )[:, None]

    @property
    def nbytes(self) -> int:
        return self._flat_values.nbytes

    def _cells(self, points):
        """Flat index (N,) of each point's cell's first node and the fractions (3, N) in it; points outside
        the grid are clamped onto its boundary. Coordinates run along rows ((3, N)): numpy's inner loops then
        span the points, not three axes."""
        u = np.asarray(points, dtype=float).T - self._origin_column
        u *= 1.0 / self.spacing
        np.maximum(u, 0.0, out=u)
        np.minimum(u, self._last_node, out=u)
        cell = u.astype(np.int64)
        np.minimum(cell, self._last_cell, out=cell)
        u -= cell
        flat = cell[0] * self._strides[0]
        flat += cell[1] * self._strides[1]
        flat += cell[2]
        return flat, u

    def _corners(self, flat):
        """(2, 2, 2, N) values at the cells' corners, indexed [dx, dy, dz]."""
        return self._flat_values.take(self._corner_offsets + flat).reshape(2, 2, 2, -1)

    def value(self, points):
        """Trilinear value (N,) at (N, 3) points."""
        flat, f = self._cells(points)
        c = self._corners(flat)
        c = c[0] + (c[1] - c[0]) * f[0]  # along x: (2, 2, N) over (y, z)
        c = c[0] + (c[1] - c[0]) * f[1]  # along y
        return c[0] + (c[1] - c[0]) * f[2]  # along z

    def sample(self, points):
        """Trilinear value (N,) and its gradient (N, 3) at (N, 3) points."""
        flat, f = self._cells(points)
        c = self._corners(flat)
        dx = c[1] - c[0]  # (2, 2, N) x-differences over (y, z)
        cx = c[0] + dx * f[0]  # interpolated along x
        dy = cx[1] - cx[0]  # (2, N) y-differences over z
        cy = cx[0] + dy * f[1]
        dz = cy[1] - cy[0]
        value = cy[0] + dz * f[2]
        # ∂/∂x: the x-differences interpolated over y and z; ∂/∂y: the y-differences over z; ∂/∂z: dz.
        gradient = np.empty((3, value.size))
        gx = dx[0] + (dx[1] - dx[0]) * f[1]
        gradient[0] = gx[0] + (gx[1] - gx[0]) * f[2]
        gradient[1] = dy[0] + (dy[1] - dy[0]) * f[2]
        gradient[2] = dz
        gradient *= 1.0 / self.spacing
        return value, gradient.T


class MeshDistanceField:
    """Distance to a triangle mesh on a regular grid of nodes (see the module docstring).

    ``spacing``: node spacing, metres. ``exact_radius``: distances are exact up to this far from the surface.
    The grid covers the mesh's bounding box grown by exact_radius plus one node, so every point outside it
    is farther than exact_radius from the surface.
    """

    def __init__(
        self,
        vertices,
        triangles,
        spacing: float,
        exact_radius: float,
        *,
        name="obstacle",
        margin: float = 0.0,
        _previous: MeshDistanceField | None = None,
    ):
        self.name = name
        vertices, triangles = check_mesh(vertices, triangles, name)
        self.spacing = check_number(f"{name} spacing", spacing, low=0, high=1e4, low_open=True)
        self.exact_radius = check_number(f"{name} exact_radius", exact_radius, low=0, high=1e4, low_open=True)
        self.margin = check_number(f"{name} margin", margin, low=0, high=1e4)
        h = self.spacing
        if _previous is not None:  # same grid and topology: start from the previous closest triangles
            self.closed = _previous.closed
            self.origin, self.shape = _previous.origin, _previous.shape
        else:
            self.closed = is_closed(vertices, triangles)
            lo, self.shape = grid_box(vertices, h, self.exact_radius, self.margin)
            if int(np.prod([float(n) for n in self.shape])) > 64_000_000:
                raise FireSettingsError(
                    f"{name}: the distance grid would have {self.shape} nodes; use a larger "
                    f"spacing (now {h:g} m) for an obstacle this size"
                )
            self.origin = lo
        self.triangle_count = len(triangles)
        tris = _Triangles(vertices, triangles)
        unsigned = self._unsigned(vertices, triangles, tris, _previous)
        if self.closed:
            unsigned[self._inside(tris)] *= -1.0
        self.values = unsigned.astype(np.float32)
        self._grid = TrilinearGrid(self.values, self.origin, self.spacing)

    def deformed(self, vertices, triangles) -> MeshDistanceField:
        """The field of the same mesh (same triangles) with its vertices moved: on the same grid, starting
        from this field's closest triangles, which is cheaper than a new build while the deformation is a
        fraction of the reach per step; a new grid when the mesh no longer fits this one."""
        v = np.asarray(vertices, dtype=float)
        h = self.spacing
        fits = (
            len(triangles) == self.triangle_count
            and np.all(v.min(axis=0) - self.exact_radius - h >= self.origin)
            and np.all(v.max(axis=0) + self.exact_radius + h <= self.origin + (np.asarray(self.shape) - 1) * h)
        )
        return MeshDistanceField(
            v,
            triangles,
            self.spacing,
            self.exact_radius,
            name=self.name,
            margin=self.margin,
            _previous=self if fits else None,
        )

    def state(self) -> dict:
        """The field as plain arrays (for a simulation's saved state: a deformed field is not rebuilt
        bit for bit from its mesh alone, since it grew from the previous ones)."""
        return {
            "values": self.values,
            "owner": self._owner,
            "origin": self.origin,
            "numbers": np.array(
                [self.spacing, self.exact_radius, self.margin, float(self.closed), float(self.triangle_count)]
            ),
        }

    @classmethod
    def from_state(cls, state: dict, name: str = "obstacle") -> MeshDistanceField:
        field = cls.__new__(cls)
        field.name = name
        spacing, exact_radius, margin, closed, triangle_count = (float(v) for v in state["numbers"])
        field.spacing, field.exact_radius, field.margin = spacing, exact_radius, margin
        field.closed, field.triangle_count = bool(closed), int(triangle_count)
        field.values = np.array(state["values"], dtype=np.float32)
        field.shape = tuple(field.values.shape)
        field.origin = np.array(state["origin"], dtype=float)
        field._owner = np.array(state["owner"], dtype=np.int64)
        field._grid = TrilinearGrid(field.values, field.origin, field.spacing)
        return field

    # ------------------------------------------------------------------ build
    def _unsigned(self, vertices, triangles, tris, previous=None):
        """Exact distances at the nodes next to the surface, then closest triangles handed on to neighbours.

        Seeds: every node in a triangle's bounding box grown by one spacing gets its exact distance to that
        triangle, and the closest one becomes its owner (or, for a deformed mesh, every node the previous
        field had an owner for measures its distance to that triangle now). Then, one node layer per pass, a
        node whose face neighbour has another owner measures its exact distance to that triangle and adopts
        it when nearer. Only nodes on the borders between owners (and the growing front) are measured, so
        the cost follows the surface, not the band's volume. The result is the exact distance wherever a
        node's closest triangle is also one of a neighbour's (everywhere but at rare, nearly equidistant,
        medial points).
        """
        h = self.spacing
        n = np.asarray(self.shape)
        size = int(np.prod(n))
        if previous is not None:
            flat = np.flatnonzero(previous._owner >= 0)
            tri = previous._owner[flat]
            node = np.stack(np.unravel_index(flat, self.shape), axis=1)
        else:
            first, last = _seed_boxes(tris.lo.T, tris.hi.T, self.origin, self.shape, h)
            tri, node = _enumerate_boxes(first, last)
            flat = (node[:, 0] * n[1] + node[:, 1]) * n[2] + node[:, 2]
        distance = point_triangle_distance(self.origin + node * h, vertices, triangles, np.arange(len(tri)), tri, tris)
        best = np.full(size, np.inf)
        np.minimum.at(best, flat, distance)
        winner = np.flatnonzero(distance == best[flat])
        owner = np.full(size, -1, np.int64)
        owner[flat[winner]] = tri[winner]  # ties: any of the closest triangles
        self._propagate(owner, best, vertices, triangles, tris)
        owner[best >= self.exact_radius] = -1  # beyond the reach: no owner to hand on
        self._owner = owner
        return np.minimum(best, self.exact_radius).reshape(self.shape)

    def _propagate(self, owner, best, vertices, triangles, tris):
        """Hand closest triangles on to face neighbours until no node within exact_radius improves.

        Works on lists of the nodes whose owner just changed (the front), so a pass costs what the front
        holds, not the grid. ``owner`` and ``best`` are flat arrays, updated in place.
        """
        h, r = self.spacing, self.exact_radius
        n = np.asarray(self.shape)
        strides = np.array([n[1] * n[2], n[2], 1])
        fresh = np.flatnonzero(owner >= 0)
        for _ in range(4 * int(np.ceil(r / h)) + 4):
            fresh = fresh[best[fresh] < r]  # a node beyond r offers nothing: its neighbours are too
            if fresh.size == 0:
                break
            ijk = np.stack(np.unravel_index(fresh, self.shape), axis=1)
            targets, offered = [], []
            for axis in range(3):
                for sign in (1, -1):
                    ok = (ijk[:, axis] + sign >= 0) & (ijk[:, axis] + sign < n[axis])
                    src = fresh[ok]
                    dst = src + sign * strides[axis]
                    differs = owner[src] != owner[dst]
                    targets.append(dst[differs])
                    offered.append(owner[src[differs]])
            dst = np.concatenate(targets)
            cand = np.concatenate(offered)
            if dst.size == 0:
                break
            points = self.origin + np.stack(np.unravel_index(dst, self.shape), axis=1) * h
            d = point_triangle_distance(points, vertices, triangles, np.arange(dst.size), cand, tris)
            improved = d < best[dst] - 1e-9 * h  # not rounding: equidistant triangles would trade nodes forever
            dst, cand, d = dst[improved], cand[improved], d[improved]
            if dst.size == 0:
                break
            # Several offers may improve one node: the nearest wins (sorted by node, then distance).
            order = np.lexsort((d, dst))
            dst, cand, d = dst[order], cand[order], d[order]
            first = np.r_[True, dst[1:] != dst[:-1]]
            dst, cand, d = dst[first], cand[first], d[first]
            best[dst] = d
            owner[dst] = cand
            fresh = dst

    def _inside(self, tris):
        """Nodes inside the closed mesh: odd number of surface crossings above them in their grid column."""
        h = self.spacing
        n = np.asarray(self.shape)
        # Columns pass through node (i, j), nudged off shared edges and vertices by a fixed irrational-looking
        # fraction of the spacing; the nudge is far below the precision any obstacle needs.
        nudge = np.array([1.2345e-6, 2.7183e-6]) * h
        first = np.maximum(np.ceil((tris.lo[:2].T - nudge - self.origin[:2]) / h), 0).astype(np.int64)
        last = np.minimum(np.floor((tris.hi[:2].T - nudge - self.origin[:2]) / h), n[:2] - 1).astype(np.int64)
        tri, column = _enumerate_boxes(first, last)
        q = (self.origin[:2] + column * h + nudge).T  # (2, P) ray positions
        a, b, c = (corner[:, tri] for corner in tris.corners)
        e1, e2, d = b[:2] - a[:2], c[:2] - a[:2], q - a[:2]
        det = e1[0] * e2[1] - e1[1] * e2[0]
        ok = np.abs(det) > 1e-300
        safe = np.where(ok, det, 1.0)
        u = (d[0] * e2[1] - d[1] * e2[0]) / safe
        v = (e1[0] * d[1] - e1[1] * d[0]) / safe
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1)
        z = a[2] + u * (b[2] - a[2]) + v * (c[2] - a[2])
        # A crossing between nodes k − 1 and k lies above nodes 0 … k − 1: count it at node k − 1, then sum
        # from the top of the column down.
        above = np.clip(np.ceil((z[hit] - self.origin[2]) / h).astype(np.int64) - 1, -1, n[2] - 1)
        keep = above >= 0
        counts = np.zeros(self.shape, np.int32)
        cols = column[hit][keep]
        np.add.at(counts, (cols[:, 0], cols[:, 1], above[keep]), 1)
        crossings_above = np.cumsum(counts[:, :, ::-1], axis=2)[:, :, ::-1]
        return (crossings_above & 1).astype(bool)

    # ------------------------------------------------------------------ queries
    def distance(self, points):
        """Trilinear distance (N,) at (N, 3) points in the field's frame (exact_radius outside the grid)."""
        return self._grid.value(points)

    def sample(self, points):
        """Trilinear distance (N,) and its gradient (N, 3) at (N, 3) points in the field's frame.

        Outside the grid the distance is exact_radius and the gradient zero: the grid's boundary nodes are
        all farther than exact_radius from the surface (its margin), and points outside read them.
        """
        return self._grid.sample(points)

    def node_positions(self):
        """(nx, ny, nz, 3) positions of every node (for tests and pictures)."""
        axes = [self.origin[a] + np.arange(self.shape[a]) * self.spacing for a in range(3)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)

    @property
    def nbytes(self) -> int:
        return self.values.nbytes + self._grid.nbytes
