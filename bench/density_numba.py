"""A compiled baseline of the density kernel, for bench/bench_scaling.py only (numba is never a dependency of
the extension): the same (glimmer, 4³ brick) pairs and segment runs as ``core.density``, evaluated in loops that
LLVM compiles and vectorises (one core, fastmath), each contribution added straight into the sums.

``compare(resolution)`` takes a Tempest frame (frame 30 of the preset, simulated through the bake with the
bpy module), plans its pairs with ``core.density`` and times both on each slab: voxel–segment evaluations
per second.
"""

import functools
import math
import os
import pathlib
import sys
import tempfile
import time
from dataclasses import replace

import numba
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]


@numba.njit(cache=False, fastmath=True)
def pair_kernel(
    rows,
    tile,
    brick,
    brick_origin,
    voxel_in_tile,
    first,
    count,
    coords,
    seg_mid,
    seg_dir,
    seg_len2,
    n_segments,
    amplitude,
    sigma2,
    profile_scale,
    profile_offset,
    peak_kept,
    q,
    youth,
    vel_start,
    vel_delta,
    dmin,
    h,
    limit,
    cutoff,
    filter2,
    sums,
):
    bias = np.float32(1 + 2e-6)
    contributions = 0
    best = np.empty(64, np.float32)
    best_kt = np.empty(64, np.float32)
    sx = np.empty(4, np.float32)
    sy = np.empty(4, np.float32)
    sz = np.empty(4, np.float32)
    px = np.empty(4, np.float32)
    py = np.empty(4, np.float32)
    pz = np.empty(4, np.float32)
    for p in range(rows.shape[0]):
        g = rows[p]
        b = brick[p]
        c0 = coords[tile[p], 0] * 8 + brick_origin[b, 0]
        c1 = coords[tile[p], 1] * 8 + brick_origin[b, 1]
        c2 = coords[tile[p], 2] * 8 + brick_origin[b, 2]
        best[:] = np.inf
        best_kt[:] = 0
        for m in range(count[p]):
            s = first[p] + m
            ux = seg_dir[g, s, 0]
            uy = seg_dir[g, s, 1]
            uz = seg_dir[g, s, 2]
            l2 = ux * ux + uy * uy + uz * uz
            inv = 1.0 / l2 if l2 > 0 else 0.0
            for a in range(4):
                ox = dmin[0] + (c0 + a + 0.5) * h - seg_mid[g, s, 0]
                oy = dmin[1] + (c1 + a + 0.5) * h - seg_mid[g, s, 1]
                oz = dmin[2] + (c2 + a + 0.5) * h - seg_mid[g, s, 2]
                sx[a] = np.inf if c0 + a >= limit[0] else ox * ox
                sy[a] = np.inf if c1 + a >= limit[1] else oy * oy
                sz[a] = np.inf if c2 + a >= limit[2] else oz * oz
                px[a] = ox * ux * inv
                py[a] = oy * uy * inv
                pz[a] = oz * uz * inv
            l2f = seg_len2[g, s]
            kts = np.float32(s + 0.5)
            for i in range(4):
                for j in range(4):
                    dxy = sx[i] + sy[j]
                    pxy = px[i] + py[j]
                    base = (i * 4 + j) * 4
                    for k in range(4):
                        dd = dxy + sz[k]
                        traw = pxy + pz[k]
                        t = min(max(traw, np.float32(-0.5)), np.float32(0.5))
                        r2 = (traw * np.float32(-2.0) + t) * t * l2f + dd
                        r2 = r2 * bias if t != traw else r2
                        v = base + k
                        if r2 < best[v]:
                            best[v] = r2
                            best_kt[v] = t + kts
        tb = tile[p] * 512
        for v in range(64):
            b2 = best[v]
            kt = best_kt[v]
            if math.floor(kt) == kt:
                b2 = b2 / bias
            b2 = max(b2, np.float32(0.0))
            w = np.float32(1.0) - q * abs(kt * profile_scale[g] - profile_offset[g])
            sw = w * w * sigma2[g]
            # the voxel prefilter (DensitySettings.voxel_filter): spread S = x + f⁴ / (x + f²), share
            # μ + (1 − μ) x / S (μ the glimmer's density.peak_kept)
            tot = sw + np.float32(filter2 * filter2) / (sw + np.float32(filter2)) if filter2 > 0 else sw
            mu = peak_kept[g] if filter2 > 0 else np.float32(0.0)
            d = amplitude[g] * (mu + (np.float32(1.0) - mu) * (sw / tot)) * math.exp(np.float32(-0.5) * b2 / tot)
            if d < cutoff:
                continue
            contributions += 1
            at = tb + voxel_in_tile[v, b]
            yo = youth[g]
            wd = -math.log1p(-d)
            sums[0, at] += wd
            sums[1, at] += -math.log1p(-d * yo)
            sums[2, at] += wd * yo
            seg = min(int(kt), n_segments[g] - 1)
            along = kt - seg
            for c in range(3):
                sums[3 + c, at] += wd * (vel_start[g, seg, c] + along * vel_delta[g, seg, c])
    return contributions


def run_numba(pairs, g, grid, settings):
    sums = np.zeros((6, len(pairs.coords) * 512), np.float32)
    from blender_fire_addon.core import density as D

    n = pair_kernel(
        pairs.rows,
        pairs.tile,
        pairs.brick,
        D._BRICK_ORIGIN,
        D._BRICK_VOXEL_IN_TILE,
        pairs.first,
        pairs.count,
        pairs.coords,
        g.seg_mid,
        g.seg_dir,
        g.seg_len2,
        g.n_segments,
        g.amplitude,
        g.sigma2,
        g.profile_scale,
        g.profile_offset,
        g.peak_kept,
        g.narrowing,
        g.youth,
        g.vel_start,
        g.vel_delta,
        np.asarray(grid.domain_min),
        grid.voxel_size,
        np.asarray(grid.inside_shape),
        np.float32(settings.cutoff),
        (settings.voxel_filter * grid.voxel_size) ** 2,
        sums,
    )
    return sums, n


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
    from blender_fire_addon.core.grid import GridSpec

    glimmers, grid, settings = frame or tempest_frame()
    # The compiled port is the Gaussian kernel alone: both sides run without the detail inside each glimmer
    # (core/flame_detail.py, the Tempest's Detail 0.9), which it does not evaluate.
    settings = replace(settings, detail=0.0)
    grid = GridSpec(
        float(np.max(np.subtract(grid.domain_max, grid.domain_min))) / resolution,
        grid.domain_min,
        grid.domain_max,
        grid.grid_to_world,
    )
    glimmers = replace(glimmers, positions=grid.to_grid(glimmers.positions))
    g = D._prepare(glimmers, grid, settings)
    filter2 = (settings.voxel_filter * grid.voxel_size) ** 2
    evaluations = numpy_seconds = numba_seconds = 0.0
    for slab in D._slabs(grid):
        pairs = D._pairs(g, grid, slab)
        if pairs is None:
            continue
        if numba_seconds == 0.0:
            run_numba(pairs, g, grid, settings)  # compile once, untimed
        start = time.process_time()
        acc = D._Contributions(len(pairs.coords))
        order = np.argsort(pairs.tile, kind="stable")
        per_chunk = (1 << 18) // D.BRICK_VOXELS  # voxelize's default chunk_voxels
        for c in range(0, order.size, per_chunk):
            D._evaluate(pairs, order[c : c + per_chunk], g, grid, settings.cutoff, filter2, acc)
        numpy_seconds += time.process_time() - start
        start = time.process_time()
        sums, _ = run_numba(pairs, g, grid, settings)
        numba_seconds += time.process_time() - start
        evaluations += pairs.evaluations
        # The same work: fastmath may flip the closest segment on a voxel on the bisector of two segments.
        assert np.mean(~np.isclose(sums, acc.sums.reshape(sums.shape), rtol=1e-3, atol=1e-3)) < 1e-4
    old = float((g.box_shape.prod(axis=1) * g.n_segments).sum())  # before issue 15: the glimmer's box × segments
    return {
        "numpy": evaluations / numpy_seconds,
        "numba": evaluations / numba_seconds,
        "evaluations": evaluations,
        "old_evaluations": old,
        "numpy_seconds": numpy_seconds,
        "numba_seconds": numba_seconds,
    }
