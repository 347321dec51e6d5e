"""Meshes and matrices of the evaluated scene as numpy arrays (main thread only)."""

from dataclasses import dataclass

import numpy as np


def matrix_array(matrix) -> np.ndarray:
    """A mathutils Matrix as a 4×4 float64 array (column vectors, as Blender)."""
    return np.array(matrix, dtype=np.float64)


@dataclass
class MeshArrays:
    vertices: np.ndarray  # (V, 3) float64, world (surface) or local (volume)
    triangles: np.ndarray  # (T, 3) int64
    corner_uvs: np.ndarray | None  # (T, 3, 2) float64, when asked for


def vertex_positions(mesh) -> np.ndarray:
    """A Blender mesh's vertex positions (V, 3) in its own space, float64, read in one call."""
    co = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", co)
    return co.reshape(-1, 3).astype(np.float64)


def evaluated_mesh(obj, depsgraph, *, world: bool, uv_map: str | None = None) -> MeshArrays:
    """The object's mesh with modifiers as evaluated now, triangulated.

    ``uv_map``: name of the UV map to return per triangle corner ('' = the active one; None = no UVs).
    """
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        vertices = vertex_positions(mesh)
        if world:
            m = matrix_array(evaluated.matrix_world)
            vertices = vertices @ m[:3, :3].T + m[:3, 3]
        mesh.calc_loop_triangles()
        n_tris = len(mesh.loop_triangles)
        tri = np.empty(n_tris * 3, np.int32)
        mesh.loop_triangles.foreach_get("vertices", tri)
        corner_uvs = None
        if uv_map is not None:
            layer = mesh.uv_layers.get(uv_map) if uv_map else mesh.uv_layers.active
            if layer is not None:
                loops = np.empty(n_tris * 3, np.int32)
                mesh.loop_triangles.foreach_get("loops", loops)
                uv = np.empty(len(mesh.loops) * 2, np.float32)
                layer.data.foreach_get("uv", uv)
                corner_uvs = uv.reshape(-1, 2)[loops].reshape(n_tris, 3, 2).astype(np.float64)
        return MeshArrays(vertices, tri.reshape(-1, 3).astype(np.int64), corner_uvs)
    finally:
        evaluated.to_mesh_clear()
