"""A bake's fingerprint: a digest of everything its simulation starts from — the settings at its first step
(Blender's force fields and their weights included), the grid, the domain's place, the timing, each source's
geometry, maps and ignition, and each obstacle's mesh, place and settings (no bpy).

Two parts of one bake (a farm's chunks) have the same fingerprint, so they may share a folder and resume
from each other's saved state. Later keyframes are not part of it: a change to the animation after the
start goes unnoticed here (a changed bake belongs in a new folder anyway).
"""

import numpy as np

from ..scene.digest import Digest


def bake_fingerprint(
    simulation, grid, object_matrix, *, first_frame: int, steps_per_frame: int, density, lights
) -> str:
    digest = Digest()
    digest.add("settings", simulation.settings).add("density", density).add("lights", lights).add("grid", grid)
    digest.add("matrix", np.asarray(object_matrix, np.float64)).add("timing", (first_frame, steps_per_frame))
    for index, source in enumerate(simulation.sources):
        for name, value in sorted(source.describe().items()):
            digest.add(f"source{index}/{name}", value)
    for index, obstacle in enumerate(simulation.obstacles):
        for name, value in sorted(obstacle.describe().items()):
            digest.add(f"obstacle{index}/{name}", value)
    return digest.hexdigest()[:16]
