"""The paper's parametric sources (sphere, ring, cylinder, plane) as triangle meshes with UVs.

Each returns ``(vertices (V, 3), triangles (T, 3), uvs (V, 2))``, Z up, centred on ``centre``; but for
``closed_cylinder``, a log for obstacles, which has no UVs.
"""

from __future__ import annotations

import numpy as np


def _grid_triangles(rows, cols):
    """Triangles of a (rows+1) × (cols+1) vertex grid (cols columns of quads, each split in two)."""
    stride = cols + 1
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = r * stride + c
    b = a + 1
    d = a + stride
    e = d + 1
    quads = np.stack([a, b, e, d], axis=-1).reshape(-1, 4)
    return np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]).astype(np.int64)


def plane(size=(1.0, 1.0), subdivisions=(8, 8), centre=(0.0, 0.0, 0.0)):
    sx, sy = size
    nx, ny = subdivisions
    u, v = np.meshgrid(np.linspace(0, 1, nx + 1), np.linspace(0, 1, ny + 1), indexing="xy")
    verts = np.stack([(u - 0.5) * sx, (v - 0.5) * sy, np.zeros_like(u)], axis=-1).reshape(-1, 3)
    uvs = np.stack([u, v], axis=-1).reshape(-1, 2)
    return verts + np.asarray(centre, float), _grid_triangles(ny, nx), uvs


def ring(inner_radius=0.3, outer_radius=0.5, segments=48, rings=2, centre=(0.0, 0.0, 0.0)):
    """Flat annulus in the XY plane; UVs map the plane's square [-outer, outer]² to [0, 1]²."""
    t, s = np.meshgrid(np.linspace(0, 2 * np.pi, segments + 1), np.linspace(inner_radius, outer_radius, rings + 1))
    verts = np.stack([s * np.cos(t), s * np.sin(t), np.zeros_like(s)], axis=-1).reshape(-1, 3)
    uvs = verts[:, :2] / (2 * outer_radius) + 0.5
    return verts + np.asarray(centre, float), _grid_triangles(rings, segments), uvs


def cylinder(radius=0.3, height=1.0, segments=32, rows=4, centre=(0.0, 0.0, 0.0)):
    """Open side surface of a Z-axis cylinder, its base at centre z."""
    t, z = np.meshgrid(np.linspace(0, 2 * np.pi, segments + 1), np.linspace(0, height, rows + 1))
    verts = np.stack([radius * np.cos(t), radius * np.sin(t), z], axis=-1).reshape(-1, 3)
    uvs = np.stack([t / (2 * np.pi), z / height], axis=-1).reshape(-1, 2)
    return verts + np.asarray(centre, float), _grid_triangles(rows, segments), uvs


def sphere(radius=0.5, segments=32, rings=16, centre=(0.0, 0.0, 0.0)):
    """UV sphere (closed: the pole rows collapse to points, whose triangles are degenerate and never sampled)."""
    t, p = np.meshgrid(np.linspace(0, 2 * np.pi, segments + 1), np.linspace(0, np.pi, rings + 1))
    verts = np.stack(
        [radius * np.sin(p) * np.cos(t), radius * np.sin(p) * np.sin(t), -radius * np.cos(p)], axis=-1
    ).reshape(-1, 3)
    uvs = np.stack([t / (2 * np.pi), p / np.pi], axis=-1).reshape(-1, 2)
    return verts + np.asarray(centre, float), _grid_triangles(rings, segments), uvs


def box(size=(1.0, 1.0, 1.0), centre=(0.0, 0.0, 0.0)):
    """Closed axis-aligned box, 12 outward-facing triangles (a simple volume source)."""
    h = np.asarray(size, float) / 2
    verts = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float) * h
    tris = np.array(
        [
            [0, 1, 3],
            [0, 3, 2],
            [4, 6, 7],
            [4, 7, 5],
            [0, 4, 5],
            [0, 5, 1],
            [2, 3, 7],
            [2, 7, 6],
            [0, 2, 6],
            [0, 6, 4],
            [1, 5, 7],
            [1, 7, 3],
        ],
        dtype=np.int64,
    )
    uvs = (verts[:, :2] / (2 * h[:2])) + 0.5
    return verts + np.asarray(centre, float), tris, uvs


def closed_cylinder(radius, length, segments=24, centre=(0.0, 0.0, 0.0), along="x"):
    """A log: a cylinder along X (or Y) closed by a fan round each end's centre; ``(vertices, triangles)``."""
    t = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.c_[np.cos(t), np.sin(t)] * radius
    ends = np.array([-length / 2, length / 2])
    v = np.concatenate(
        [
            np.c_[np.full(segments, ends[0]), ring],
            np.c_[np.full(segments, ends[1]), ring],
            [[ends[0], 0, 0], [ends[1], 0, 0]],
        ]
    )
    if along == "y":
        v = v[:, [1, 0, 2]]
    tris = []
    for i in range(segments):
        j = (i + 1) % segments
        tris += [
            [i, j, j + segments],
            [i, j + segments, i + segments],
            [2 * segments, j, i],
            [2 * segments + 1, i + segments, j + segments],
        ]
    return v + np.asarray(centre, float), np.array(tris)
