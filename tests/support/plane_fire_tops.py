"""The flame top of a fire on a square plane, as the engine makes it: shared by the tests of flame heights
across sizes (numpy only)."""

import math

import numpy as np

from blender_fire_addon.core import Simulation, SurfaceSource, shapes
from blender_fire_addon.core.density import voxelize
from blender_fire_addon.core.grid import GridSpec
from blender_fire_addon.core.metrics import flame_top


def median_flame_top(settings, side, flames, seconds=4.0, resolution=32):
    """Median flame top (density > 0.1) of a fire of ``settings`` on a ``side`` m plane, above the plane, in a
    grid sized for ``flames`` m of flame, sampled at 12 fps over the last half of ``seconds`` × √side of its
    life (its own time)."""
    sim = Simulation(settings, [SurfaceSource(*shapes.plane((side, side), (4, 4))[:2])])
    grid = GridSpec.from_resolution((-side, -side, -0.1 * flames), (side, side, 2.5 * flames), resolution)
    steps = int(round(seconds * math.sqrt(side) * 48))
    tops = []
    for step in range(steps):
        sim.step()
        if step >= steps // 2 and step % 4 == 0:
            tops.append(flame_top(voxelize(sim.frame(), grid)))
    return float(np.nanmedian(tops))
