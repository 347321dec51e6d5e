"""The density kernel's two versions side by side, for bench/bench_scaling.py's ``kernel`` section: the numpy
kernel (``core.density._pairs`` and ``_evaluate``) against the compiled one the engine uses where numba is
installed (``core.density_compiled``: the same pairs planned and evaluated in compiled loops). Until issue 29
this file held a numba port of the Gaussian alone, for the bench; the engine's own kernel replaced it.

``compare(resolution)`` takes a Tempest frame (frame 30 of the preset, simulated through the bake with the
bpy module), with its detail on, and times both on each slab (planning and evaluation, one core, CPU time):
voxel–segment evaluations per second, and checks they made the same sums to float rounding.
"""

import functools
import os
import pathlib
import sys
import tempfile
import time
from dataclasses import replace

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]


@functools.cache
def tempest_frame(frame=30):
    """(GlimmerFrame, GridSpec, DensitySettings) of the Tempest preset's frame ``frame`` (made once)."""
    sys.path.insert(0, str(ROOT))
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_bench_user_"))
    os.environ["GLIMMER_FIRE_WORKERS"] = "1"
    import bpy

    import blender_fire_addon
    from blender_fire_addon.bake import job
    from blender_fire_addon.bake.session import BakeSession

    blender_fire_addon.register()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.fire.add_preset_fire(preset="TEMPEST")
    domain = next(o for o in bpy.context.scene.objects if o.fire.role == "DOMAIN")
    settings = domain.fire.domain
    settings.resolution = 32
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = 1, frame
    folder = tempfile.mkdtemp(prefix="glimmer_kernel_")
    tasks = []
    real = job.write_frame_files
    job.write_frame_files = lambda task: (tasks.append(task), real(task))[1]
    session = BakeSession.start(bpy.context, domain, threaded=False, frames=(frame, frame), output=folder)
    session.job._frames.write = job.write_frame_files
    assert session.run().complete
    job.write_frame_files = real
    task = tasks[-1]
    return task.glimmers, task.grid, task.density


def compare(resolution, frame=None):
    from blender_fire_addon.core import density as D
    from blender_fire_addon.core import density_compiled
    from blender_fire_addon.core.grid import GridSpec

    glimmers, grid, settings = frame or tempest_frame()
    grid = GridSpec(
        float(np.max(np.subtract(grid.domain_max, grid.domain_min))) / resolution,
        grid.domain_min,
        grid.domain_max,
        grid.grid_to_world,
    )
    glimmers = replace(glimmers, positions=grid.to_grid(glimmers.positions))
    g = D._prepare(glimmers, grid, settings)
    kernels = density_compiled.slab_kernel()
    if kernels is None:
        raise RuntimeError("the compiled density kernel is not available (numba missing, or GLIMMER_FIRE_KERNEL=numpy)")
    filter2 = (settings.voxel_filter * grid.voxel_size) ** 2
    per_chunk = (1 << 18) // D.BRICK_VOXELS  # voxelize's default chunk_voxels
    evaluations = numpy_seconds = compiled_seconds = 0.0
    for slab in D._slabs(grid):
        start = time.process_time()
        pairs = D._pairs(g, grid, slab)
        if pairs is None:
            continue
        acc = D._Contributions(len(pairs.coords))
        order = np.argsort(pairs.tile, kind="stable")
        for c in range(0, order.size, per_chunk):
            D._evaluate(pairs, order[c : c + per_chunk], g, grid, settings.cutoff, filter2, acc)
        numpy_seconds += time.process_time() - start
        start = time.process_time()
        planned = D._pairs_compiled(kernels.plan, g, grid, slab, kernels.tile_numbers)
        fast = D._Contributions(len(planned.coords))
        order = D._compiled_order(planned, per_chunk, kernels.pair_order)
        D._evaluate_compiled(kernels.evaluate, planned, order, g, grid, settings, fast)
        compiled_seconds += time.process_time() - start
        evaluations += pairs.evaluations
        assert fast.total == acc.total
        assert np.abs(fast.sums - acc.sums).max() <= 1e-5 * max(np.abs(acc.sums).max(), 1e-30)
    old = float((g.box_shape.prod(axis=1) * g.n_segments).sum())  # before issue 15: the glimmer's box × segments
    return {
        "numpy": evaluations / numpy_seconds,
        "numba": evaluations / compiled_seconds,
        "evaluations": evaluations,
        "old_evaluations": old,
        "numpy_seconds": numpy_seconds,
        "numba_seconds": compiled_seconds,
    }
