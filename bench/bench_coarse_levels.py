"""Could a glimmer be evaluated on a coarser grid than the frame's (issue 29, its first direction)? The numbers.

    .venv/bin/python bench/bench_coarse_levels.py                 # Tempest 512/1024, Quick Fire 128/256
    .venv/bin/python bench/bench_coarse_levels.py --only widths   # the widths alone (seconds, no crop)

The density composes as −ln(1 − D) = Σ −ln(1 − dᵢ), so each glimmer's share could be summed on a grid of k
times the voxel and the levels added after trilinear interpolation to the frame's grid. Two sections:

* ``widths``: per glimmer of the frame (Tempest frame 30, Quick Fire frame 24: the scenes bench_scaling bakes,
  staged by bench_scenes), in voxels of the frame's grid: its σ (widest, before the width profile), its
  narrowest spread (σ · narrow_width, the voxel prefilter included: the tip, where the peak is kept) and the
  finest wavelength of the detail the grid resolves (core/flame_detail.py: the octaves fade in from 2 to 4
  voxels per wavelength, so it sits at the grid's limit by design), as quantiles weighted by the glimmer's
  voxel–segment evaluations; and the share of the evaluations held by glimmers wide enough for a 2× / 4×
  level at a few samples per width and per detail wavelength.
* ``error``: a cube of ``--side`` voxels around the fire's base evaluated exactly and on a level k× coarser
  (the engine's own ``voxelize`` on a coarser GridSpec, its lattice's centres on the fine grid's voxel
  corners, the prefilter and the detail's octaves kept as on the fine grid), interpolated back: the largest
  difference on density, flame and temperature as a share of the grid's maximum (the issue's bound is 1 %),
  with the detail on (the add-on's domains) and off. Then the split that keeps the detail: each glimmer
  exact where its density reaches c, its faint shell d < c (no detail below flame_detail.FLOOR) on the
  coarse level (the coarse shell made here as the coarse level's full sums less those at cutoff c).
"""

from __future__ import annotations

import argparse
import functools
import os
import pathlib
import sys
import tempfile
import time
from dataclasses import replace

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
GRIDS = ("density", "flame", "temperature")
SCENES = {"tempest": (30, (512, 1024)), "quick": (24, (128, 256))}
"""Scene → (frame, resolutions): the frames bench_scaling times (Tempest 30; Quick Fire's 24-frame run)."""


@functools.cache
def scene_frame(scene: str, frame: int):
    """(GlimmerFrame, GridSpec, DensitySettings) of ``scene``'s frame ``frame``, simulated through the bake
    (bpy module), as bench/density_numba.tempest_frame does for the Tempest."""
    sys.path[:0] = [str(ROOT), str(ROOT / "bench")]
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_bench_user_"))
    os.environ["GLIMMER_FIRE_WORKERS"] = "1"
    import bpy
    from bench_scenes import staged_domain

    import blender_fire_addon
    from blender_fire_addon.bake import job
    from blender_fire_addon.bake.session import BakeSession

    folder = tempfile.mkdtemp(prefix="glimmer_levels_")
    domain = staged_domain(scene, 32, frame, folder)
    tasks = []
    real = job.write_frame_files
    job.write_frame_files = lambda task: (tasks.append(task), real(task))[1]
    try:
        session = BakeSession.start(bpy.context, domain, threaded=False, frames=(frame, frame), output=folder)
        session.job._frames.write = job.write_frame_files
        assert session.run().complete
    finally:
        job.write_frame_files = real
        blender_fire_addon.unregister()  # staged_domain registers it again for the next scene
    return tasks[-1].glimmers, tasks[-1].grid, tasks[-1].density


def at_resolution(grid, resolution: int):
    from blender_fire_addon.core.grid import GridSpec

    size = float(np.max(np.subtract(grid.domain_max, grid.domain_min))) / resolution
    return GridSpec(size, grid.domain_min, grid.domain_max, grid.grid_to_world)


def widths(glimmers, grid, settings):
    """Per evaluated glimmer: (σ, narrowest spread, finest detail wavelength) in voxels and its evaluations."""
    from blender_fire_addon.core import density as D
    from blender_fire_addon.core import density_compiled, flame_detail

    frame = replace(glimmers, positions=grid.to_grid(glimmers.positions))
    g = D._prepare(frame, grid, settings)
    h = grid.voxel_size
    kernels = density_compiled.slab_kernel()
    evaluations = np.zeros(g.index.size)
    for slab in D._slabs(grid):
        pairs = D._pairs(g, grid, slab) if kernels is None else D._pairs_compiled(kernels.plan, g, grid, slab)
        if pairs is not None:
            evaluations += np.bincount(pairs.rows, pairs.count * float(D.BRICK_VOXELS), g.index.size)
    sigma = np.sqrt(g.sigma2.astype(np.float64))
    narrowest = np.sqrt(D.filtered_spread2((sigma * (1.0 - g.narrowing)) ** 2, (settings.voxel_filter * h) ** 2))
    finest = np.full(g.index.size, np.inf)
    if g.detail > 0:
        for octave in range(flame_detail.OCTAVES):
            finest = np.where(g.detail_weight[octave] > 0, g.detail_wavelength / 2.0**octave, finest)
    return sigma / h, narrowest / h, finest / h, evaluations


def print_widths(scene, resolution):
    frame_number, _ = SCENES[scene]
    glimmers, grid, settings = scene_frame(scene, frame_number)
    sigma, narrowest, finest, evaluations = widths(glimmers, at_resolution(grid, resolution), settings)
    share = evaluations / evaluations.sum()

    def quantiles(values, at=(0.1, 0.5, 0.9)):
        order = np.argsort(values)
        cumulative = np.cumsum(share[order])
        return " / ".join(f"{values[order][np.searchsorted(cumulative, q)]:.1f}" for q in at)

    print(f"\n{scene} {resolution}: {sigma.size} glimmers, {evaluations.sum() / 1e6:.0f} M evaluations")
    print(f"  σ (widest), voxels, 10/50/90 % of the evaluations: {quantiles(sigma)}")
    print(f"  narrowest spread (tip), voxels:                  {quantiles(narrowest)}")
    print(f"  finest detail wavelength, voxels:                {quantiles(finest)}")
    for k in (2, 4):
        for per_width, per_wave in ((3, 8), (6, 22)):
            wide = (narrowest >= per_width * k) & (finest >= per_wave * k)
            print(
                f"  level {k}×, narrowest ≥ {per_width} and detail ≥ {per_wave} coarse voxels: "
                f"{share[wide].sum() * 100:5.1f} % of the evaluations "
                f"(saves {share[wide].sum() * (1 - k**-3) * 100:.1f} %)"
            )
        smooth = narrowest >= 3 * k
        print(
            f"  level {k}×, the smooth Gaussian alone (narrowest ≥ 3 coarse voxels): {share[smooth].sum() * 100:5.1f} %"
        )


def crop_errors(scene, resolution, side: int):
    from blender_fire_addon.core import density as D
    from blender_fire_addon.core import flame_detail
    from blender_fire_addon.core.grid import GridSpec

    glimmers, grid, settings = scene_frame(scene, SCENES[scene][0])
    h = at_resolution(grid, resolution).voxel_size
    base = np.median(grid.to_grid(np.asarray(glimmers.positions)[:, 0]), axis=0)
    lo = np.maximum(base - side * h / 2, grid.domain_min)
    hi = lo + side * h
    fine = GridSpec(h, tuple(lo), tuple(hi), grid.grid_to_world)
    t_old, t_young = settings.temperature_range
    octave_weights = flame_detail.octave_weights

    def sums(grid_, settings_, coarse=1):
        """Dense (−ln(1 − D), −ln(1 − F), Σ w·youth) of the volume; on a level, the fine grid's detail octaves."""
        if coarse > 1:
            flame_detail.octave_weights = lambda wavelength, _size: octave_weights(wavelength, h)
        try:
            volume = D.voxelize(glimmers, grid_, settings_)
        finally:
            flame_detail.octave_weights = octave_weights
        density, flame, temperature = (
            volume.to_dense(n).astype(np.float64) for n in ("density", "flame", "temperature")
        )
        weight = -np.log1p(-np.minimum(density, 1 - 6e-8))  # float32's last D below 1
        youth = np.where(weight > 0, (temperature - t_old) / (t_young - t_old), 0.0)
        return [weight, -np.log1p(-np.minimum(flame, 1 - 6e-8)), weight * youth]

    def level(k):
        return GridSpec(k * h, tuple(lo - k * h), tuple(hi + k * h), grid.grid_to_world)  # centres on fine corners

    def interpolate(values, k, shape):
        for axis in range(3):  # coarse centre j at fine corner k (j − ½); fine centre i at i + ½
            x = (np.arange(shape[axis]) + 0.5) / k + 0.5
            j = np.floor(x).astype(int)
            t = (x - j).reshape([-1 if a == axis else 1 for a in range(3)])
            values = (
                np.take(values, j, axis=axis, mode="clip") * (1 - t)
                + np.take(values, j + 1, axis=axis, mode="clip") * t
            )
        return values

    def grids(s):
        with np.errstate(invalid="ignore", divide="ignore"):
            temperature = np.where(s[0] > 0, t_old + (t_young - t_old) * s[2] / s[0], 0.0)
        return -np.expm1(-s[0]), -np.expm1(-s[1]), temperature

    def differences(exact, approximate):
        both = (exact[0] > 0) & (approximate[0] > 0)  # temperature: where both have one
        e, a = grids(exact), grids(approximate)
        worst = [np.abs(a[i] - e[i])[both if i == 2 else ...].max() / e[i].max() * 100 for i in range(3)]
        return "ΔD {:5.2f} %  ΔF {:5.2f} %  ΔT {:5.2f} %".format(*worst)

    print(f"\n{scene} {resolution}, a {side}³ crop (load {os.getloadavg()[0]:.1f}): largest difference / grid max")
    for label, s in (("detail on ", settings), ("detail off", replace(settings, detail=0.0))):
        start = time.process_time()
        exact = sums(fine, s)
        seconds = time.process_time() - start
        shape = exact[0].shape
        for k in (2, 4):
            start = time.process_time()
            coarse = sums(level(k), replace(s, voxel_filter=s.voxel_filter / k), k)
            coarse_seconds = time.process_time() - start
            approximate = [interpolate(c, k, shape) for c in coarse]
            print(
                f"  {label} level {k}×: {differences(exact, approximate)}   "
                f"CPU {seconds:.1f} s exact, {coarse_seconds:.1f} s on the level"
            )
    exact = sums(fine, settings)
    smooth = replace(settings, detail=0.0)
    for k in (2, 4):
        coarse_all = sums(level(k), replace(smooth, voxel_filter=smooth.voxel_filter / k), k)
        for cutoff in (0.0025, 0.005, 0.01, flame_detail.FLOOR):
            core = sums(fine, replace(settings, cutoff=cutoff))
            coarse_core = sums(level(k), replace(smooth, voxel_filter=smooth.voxel_filter / k, cutoff=cutoff), k)
            split = [core[i] + interpolate(coarse_all[i] - coarse_core[i], k, shape) for i in range(3)]
            print(f"  split, shell d < {cutoff:<6} on level {k}×: {differences(exact, split)}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", choices=("widths", "error"))
    parser.add_argument("--side", type=int, default=192, help="the error crop's edge in voxels (default 192)")
    args = parser.parse_args()
    for scene, (_, resolutions) in SCENES.items():
        for resolution in resolutions:
            if args.only in (None, "widths"):
                print_widths(scene, resolution)
            if args.only in (None, "error"):
                crop_errors(scene, resolution, args.side)


if __name__ == "__main__":
    main()
