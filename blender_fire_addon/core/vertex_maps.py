"""Fuel and propagation given per vertex of a surface source (paper §3.2's base distribution, the Blender way:
a vertex group's weights or a mesh attribute), interpolated linearly over each triangle.

They act as the image maps do, beside them: the fuel multiplies a birth's probability and mass (0 never burns),
the propagation value g delays a point's ignition by g · propagation_time (added to an image map's). The scene
hands new values with every step's mesh, so weights that modifiers animate move the fire.
"""

from __future__ import annotations

import numpy as np

from .validation import FireSettingsError


def _per_vertex(values, name: str) -> np.ndarray | None:
    if values is None:
        return None
    array = np.asarray(values, dtype=np.float64).reshape(-1)
    if not np.all(np.isfinite(array)):
        raise FireSettingsError(f"{name} holds NaN or infinite values")
    return array


class VertexMaps:
    """A surface's per-vertex fuel and propagation values (either may be None)."""

    def __init__(self, fuel=None, propagation=None, name: str = "surface source"):
        self.name = name
        self.fuel = _per_vertex(fuel, f"{name} vertex fuel")
        self.propagation = _per_vertex(propagation, f"{name} vertex propagation")
        if self.fuel is not None:
            self.fuel = np.clip(self.fuel, 0.0, 1.0)
        if self.propagation is not None:
            self.propagation = np.maximum(self.propagation, 0.0)

    @property
    def empty(self) -> bool:
        return self.fuel is None and self.propagation is None

    def describe(self) -> dict:
        """What the maps are, as arrays (for fingerprints)."""
        return {name: getattr(self, name) for name in ("fuel", "propagation") if getattr(self, name) is not None}

    def check(self, vertex_count: int):
        """The values fit a mesh of ``vertex_count`` vertices."""
        for label, values in (("fuel", self.fuel), ("propagation", self.propagation)):
            if values is not None and values.shape[0] != vertex_count:
                raise FireSettingsError(
                    f"{self.name} has {values.shape[0]} vertex {label} values for a mesh of {vertex_count} vertices"
                )

    def apply(self, corners, bary, fuel, propagation):
        """``fuel`` and ``propagation`` (n,) at points of triangles with vertex indices ``corners`` (n, 3) and
        barycentric ``bary`` (n, 3), with these per-vertex values laid over them."""
        if self.fuel is not None:
            fuel = fuel * np.einsum("ij,ij->i", self.fuel[corners], bary)
        if self.propagation is not None:
            propagation = propagation + np.einsum("ij,ij->i", self.propagation[corners], bary)
        return fuel, propagation
