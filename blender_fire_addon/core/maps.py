"""Greyscale maps that say how much and when a point burns (paper §3.2).

A 2D map is sampled through UVs, with Blender's image conventions: ``pixels[row, column]`` with row 0 at
the bottom (v = 0), tiling outside [0, 1]. A 3D map is an array over a box (the source's local bounds),
``values[i, j, k]`` along x, y, z, or any callable taking (N, 3) local points.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .validation import FireSettingsError


class ImageMap:
    """A greyscale image sampled bilinearly through UV coordinates."""

    def __init__(self, pixels, name: str = "map"):
        arr = np.asarray(pixels, dtype=np.float32)
        if arr.ndim == 3:  # RGB(A): luminance of the colour channels, as Blender's greyscale conversion
            if arr.shape[2] < 3:
                arr = arr[:, :, 0]
            else:
                arr = arr[:, :, 0] * 0.2126 + arr[:, :, 1] * 0.7152 + arr[:, :, 2] * 0.0722
        if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
            raise FireSettingsError(f"{name} must be a 2D greyscale image (rows, columns), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise FireSettingsError(f"{name} holds NaN or infinite pixels")
        self.pixels = np.ascontiguousarray(np.clip(arr, 0.0, None))
        self.name = name

    def describe(self) -> dict:
        """What the map is, as arrays and plain values (for fingerprints and comparisons)."""
        return {"pixels": self.pixels}

    def sample(self, uv):
        """Values at (N, 2) UVs, bilinear between pixel centres.

        UVs outside [0, 1] repeat the image (tiling), but blending stops at the image's edges: a map's
        left and right columns describe opposite sides of the surface, not neighbours.
        """
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        uv = np.where((uv < 0) | (uv > 1), uv - np.floor(uv), uv)
        h, w = self.pixels.shape
        x = np.clip(uv[:, 0] * w - 0.5, 0.0, w - 1)
        y = np.clip(uv[:, 1] * h - 0.5, 0.0, h - 1)
        x0 = np.minimum(np.floor(x).astype(np.intp), w - 1)
        y0 = np.minimum(np.floor(y).astype(np.intp), h - 1)
        fx = x - x0
        fy = y - y0
        x1 = np.minimum(x0 + 1, w - 1)
        y1 = np.minimum(y0 + 1, h - 1)
        p = self.pixels
        lower = p[y0, x0] * (1 - fx) + p[y0, x1] * fx
        upper = p[y1, x0] * (1 - fx) + p[y1, x1] * fx
        return lower * (1 - fy) + upper * fy


class VolumeMap:
    """A 3D greyscale map: an array over a box, sampled trilinearly (clamped at the edges), or a callable."""

    def __init__(self, values, box_min=(0, 0, 0), box_max=(1, 1, 1), name: str = "3D map"):
        self.name = name
        self.function: Callable | None = None
        if callable(values):
            self.function = values
            self.values = None
        else:
            arr = np.asarray(values, dtype=np.float32)
            if arr.ndim != 3 or min(arr.shape) < 1:
                raise FireSettingsError(
                    f"{name} must be a 3D array (x, y, z) or a function of points, got shape {arr.shape}"
                )
            if not np.all(np.isfinite(arr)):
                raise FireSettingsError(f"{name} holds NaN or infinite values")
            self.values = np.clip(arr, 0.0, None)
        self.box_min = np.asarray(box_min, dtype=float)
        self.box_max = np.asarray(box_max, dtype=float)
        if np.any(self.box_max <= self.box_min):
            raise FireSettingsError(f"{name} box must have positive size, got {box_min} .. {box_max}")

    def describe(self) -> dict:
        """What the map is: its values and box, or the function's qualified name (a function's body is not
        compared)."""
        content = {"box_min": self.box_min, "box_max": self.box_max}
        if self.function is not None:
            content["function"] = getattr(self.function, "__qualname__", repr(self.function))
        else:
            content["values"] = self.values
        return content

    def sample(self, points):
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        if self.function is not None:
            out = np.asarray(self.function(points), dtype=float).reshape(-1)
            if out.shape[0] != points.shape[0]:
                raise FireSettingsError(
                    f"{self.name} function returned {out.shape[0]} values for {points.shape[0]} points"
                )
            return np.clip(np.nan_to_num(out, nan=0.0), 0.0, None)
        shape = np.array(self.values.shape)
        # Voxel centres sit at (i + 0.5) / n of the box, like image pixels.
        coord = (points - self.box_min) / (self.box_max - self.box_min) * shape - 0.5
        coord = np.clip(coord, 0.0, shape - 1)
        lo = np.minimum(np.floor(coord).astype(np.intp), shape - 1)
        hi = np.minimum(lo + 1, shape - 1)
        f = coord - lo
        v = self.values
        out = np.zeros(points.shape[0])
        for cx in (0, 1):
            ix = hi[:, 0] if cx else lo[:, 0]
            wx = f[:, 0] if cx else 1 - f[:, 0]
            for cy in (0, 1):
                iy = hi[:, 1] if cy else lo[:, 1]
                wy = f[:, 1] if cy else 1 - f[:, 1]
                for cz in (0, 1):
                    iz = hi[:, 2] if cz else lo[:, 2]
                    wz = f[:, 2] if cz else 1 - f[:, 2]
                    out += v[ix, iy, iz] * (wx * wy * wz)
        return out


def as_image_map(value, name):
    if value is None or isinstance(value, ImageMap):
        return value
    return ImageMap(value, name)


def as_volume_map(value, box_min, box_max, name):
    if value is None or isinstance(value, VolumeMap):
        return value
    return VolumeMap(value, box_min, box_max, name)
