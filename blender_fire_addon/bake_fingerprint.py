"""A bake's fingerprint: a hash of everything its simulation starts from — the settings at its first step,
the grid, the domain's place, the timing, and each source's geometry, maps and ignition.

Two parts of one bake (a farm's chunks) have the same fingerprint, so they may share a folder and resume
from each other's saved state. Later keyframes are not part of it: a change to the animation after the
start goes unnoticed here (a changed bake belongs in a new folder anyway). No bpy.
"""

import hashlib

import numpy as np


def _arrays_of(obj):
    """The numpy arrays and plain values held by an engine object (a source's map, its ignition)."""
    if obj is None:
        return []
    items = []
    for name, value in sorted(vars(obj).items()):
        if name.startswith("_pending"):
            continue  # not applied yet: part of the next step, not of the start
        if isinstance(value, np.ndarray):
            items.append((name, value))
        elif isinstance(value, (int, float, str, bool, tuple)) or value is None:
            items.append((name, repr(value)))
    return items


def bake_fingerprint(simulation, grid, object_matrix, *, first_frame: int, steps_per_frame: int, density,
                     lights) -> str:
    digest = hashlib.sha256()

    def add(label, value):
        digest.update(label.encode())
        if isinstance(value, np.ndarray):
            array = np.ascontiguousarray(value)
            digest.update(repr((array.dtype.str, array.shape)).encode())
            digest.update(array.tobytes())
        else:
            digest.update(repr(value).encode())

    add("settings", simulation.settings)
    add("density", density)
    add("lights", lights)
    add("grid", grid)
    add("matrix", np.asarray(object_matrix, np.float64))
    add("timing", (first_frame, steps_per_frame))
    for index, source in enumerate(simulation.sources):
        add(f"source{index}", (source.kind, source.name, source.glimmers_per_step))
        for name, value in sorted(source.state().items()):
            add(f"source{index}/{name}", value)
        uvs = getattr(source, "uvs", None)
        if uvs is not None:
            add(f"source{index}/uvs", uvs)
        for part in ("fuel_map", "propagation_map", "ignition"):
            for name, value in _arrays_of(getattr(source, part, None)):
                add(f"source{index}/{part}/{name}", value)
    return digest.hexdigest()[:16]
