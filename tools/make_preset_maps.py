"""Writes the burning ring preset's maps (the paper's Figure 2) into the extension:

    blender_fire_addon/maps/burning_ring_fuel.png         white ring on black: only the ring burns
    blender_fire_addon/maps/burning_ring_propagation.png  the angle around the ring: black (lit first) on the
                                                          +X side, white (lit last) on the -X side

So the fire is lit at one point of the ring and runs round both halves to meet on the far side.

    .venv/bin/python -m tools.make_preset_maps [FOLDER]     (from the repository root; FOLDER defaults to the
                                                            extension's maps/)

The maps are numpy arrays; Blender's image saving writes the PNGs (``tools.images.save_png``), so it runs
with the bpy module.
"""

import pathlib
import sys

import numpy as np

from tools.images import save_png

ROOT = pathlib.Path(__file__).resolve().parents[1]

SIZE = 128
RING_RADIUS = 0.34  # in UV units (0.5 reaches the plane's edge)
RING_HALF_WIDTH = 0.06
EDGE = 0.02  # soft edge of the ring, UV units
FUEL_NAME = "burning_ring_fuel.png"
PROPAGATION_NAME = "burning_ring_propagation.png"


def _uv_grid(size):
    centres = (np.arange(size) + 0.5) / size
    u, v = np.meshgrid(centres, centres)
    return u - 0.5, v - 0.5


def fuel_map(size=SIZE):
    """1 on the ring, 0 elsewhere, with a smooth edge (a hard edge would alias into a jagged fire)."""
    du, dv = _uv_grid(size)
    distance = np.abs(np.hypot(du, dv) - RING_RADIUS)
    return np.clip((RING_HALF_WIDTH + EDGE - distance) / (2 * EDGE), 0.0, 1.0)


def propagation_map(size=SIZE):
    """|angle| / π around the centre: 0 on the +U axis, 1 on the −U axis (the same on both halves)."""
    du, dv = _uv_grid(size)
    return np.abs(np.arctan2(dv, du)) / np.pi


def write_maps(folder):
    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name, values in ((FUEL_NAME, fuel_map()), (PROPAGATION_NAME, propagation_map())):
        save_png(folder / name, np.repeat(values[:, :, None], 3, axis=2))
    return [folder / FUEL_NAME, folder / PROPAGATION_NAME]


if __name__ == "__main__":
    for path in write_maps(sys.argv[1] if len(sys.argv) > 1 else ROOT / "blender_fire_addon" / "maps"):
        print(f"wrote {path}")
