"""A flame front made again when its surface deforms enough to matter.

The front is computed over the surface as it was (``SurfaceFront.vertices``). Each simulation step the
surface's vertices now are compared with those: once a vertex has moved more than DEFORMATION_SHARE of the
surface's size away from where the front has it (after the surface's mean shift is taken off: moving the
whole surface changes no distance over it), the front is made again over the surface as it is now. Where it
has already caught stays as it was (those points burn on); from there, and from every seed still to come
(an ignition, a jump, a flare's catch, all kept by the front), the rest of it is spread again, over the new
shape. A turn of the whole surface counts as a deformation too: it changes which way is up the surface,
and so how fast the front climbs there.
"""

from __future__ import annotations

import numpy as np

from .spread import SurfaceFront

DEFORMATION_SHARE = 0.05
"""A vertex moved this share of the surface's size (its box's diagonal) from the front's shape: made again."""


def deformation(front_vertices, vertices) -> float:
    """The largest move of a vertex from ``front_vertices`` to ``vertices``, the mean shift taken off, over the
    surface's size."""
    moved = vertices - front_vertices
    moved = moved - moved.mean(axis=0)
    size = float(np.linalg.norm(front_vertices.max(axis=0) - front_vertices.min(axis=0)))
    return float(np.sqrt(np.max(np.einsum("ij,ij->i", moved, moved)))) / max(size, 1e-12)


def refront(front: SurfaceFront, vertices, time: float) -> SurfaceFront:
    """A new front over ``vertices`` (the same triangles): the points caught by ``time`` keep their times,
    the rest spread again from them and from the seeds after ``time``."""
    new = SurfaceFront(vertices, front.triangles, front.settings, front.name)
    burning = np.flatnonzero(front.arrival <= time)
    if front.growth is None:
        new.seed(burning, front.arrival[burning])
    else:  # on their own clocks still
        new.seed(burning, front.base[burning], front.origin[burning])
    ids, times, origins = front.seeds
    later = times > time
    if later.any():
        new.seed(ids[later], times[later], origins[later])
    new.spread()
    new.arrival[burning] = front.arrival[burning]  # exactly as they were: they are burning already
    return new
