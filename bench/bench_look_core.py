"""The look in numbers, engine only (no Blender): flame height, width, glimmers, puffing, seconds per frame.

Scenes as Quick Fire makes them: a square plane of side ``a`` (``plane:a``) or Blender's default cube
(``cube``, a closed 2 m box), with the engine's default settings, in Quick Fire's domain (fitted to the
expected flames) at ``--resolution`` voxels along its longest side. Per frame after ``--settle`` s: the
top of density > 0.1 above the emitter's top, the width of that region, live glimmers; and the share of
the upper flame's 0.3–6 Hz density power within ±25 % of 1.5/√D.

    .venv/bin/python bench/bench_look_core.py plane:1 cube --seconds 8
    .venv/bin/python bench/bench_look_core.py plane:1 --resolution 128 --detail 0 0.9   # the detail's cost
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import sys
import time
from dataclasses import replace

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from blender_fire_addon.core import (  # noqa: E402
    FireSettings,
    Simulation,
    SurfaceSource,
    footprint,
    puff_frequency,
    scale_factor,
    shapes,
)
from blender_fire_addon.core.density import DensitySettings, voxelize  # noqa: E402
from blender_fire_addon.core.grid import GridSpec  # noqa: E402
from blender_fire_addon.core.metrics import density_above, flame_top, flame_width, spectral_peak  # noqa: E402

FPS = 24


def scene(name):
    """(sources, emitter bounds lo, hi) of a scene name."""
    if name == "cube":
        vertices, triangles, _ = shapes.box((2.0, 2.0, 2.0))
    else:
        side = float(name.split(":")[1]) if ":" in name else 1.0
        vertices, triangles, _ = shapes.plane((side, side), (4, 4))
    return [SurfaceSource(vertices, triangles)], vertices.min(axis=0), vertices.max(axis=0)


def quick_fire_grid(lo, hi, resolution, flames):
    """Quick Fire's box for emitters in lo … hi whose flames are expected ``flames`` m tall
    (operators/quick_fire.py: 0.6 flame heights round, 1.6 above, 0.1 below)."""
    low = np.array([lo[0] - 0.6 * flames, lo[1] - 0.6 * flames, lo[2] - 0.1 * flames])
    high = np.array([hi[0] + 0.6 * flames, hi[1] + 0.6 * flames, hi[2] + 1.6 * flames])
    return GridSpec.from_resolution(low, high, resolution)


def run(name, seconds, settle, resolution, settings, density, steps_per_frame):
    sources, lo, hi = scene(name)
    settings = settings.replace(time_step=1.0 / (FPS * steps_per_frame))
    sim = Simulation(settings, sources)
    fire = footprint(sources)
    k = scale_factor(settings.size, fire)
    expected = settings.size.reference_flame_height * k
    grid = quick_fire_grid(lo, hi, resolution, expected)
    frames = int(round(seconds * FPS))
    tops, widths, counts, uppers, step_s, vox_s = [], [], [], [], [], []
    for f in range(1, frames + 1):
        t0 = time.perf_counter()
        for _ in range(steps_per_frame):
            sim.step()
        t1 = time.perf_counter()
        volume = voxelize(sim.frame(), grid, density)
        t2 = time.perf_counter()
        if f <= settle * FPS:
            continue
        step_s.append(t1 - t0)
        vox_s.append(t2 - t1)
        tops.append(flame_top(volume) - hi[2])
        widths.append(flame_width(volume))
        counts.append(len(sim.glimmers))
        uppers.append(volume)
    top = float(np.nanmedian(tops))
    half = hi[2] + 0.5 * top
    series = [density_above(v, half) for v in uppers]
    target = puff_frequency(settings.puffing, k * settings.size.reference_diameter)
    peak, share = spectral_peak(series, FPS, target)
    return {
        "scene": name,
        "k": k,
        "shape": grid.shape,
        "top": top,
        "width": statistics.median(widths),
        "glimmers": statistics.median(counts),
        "step": statistics.median(step_s),
        "voxelize": statistics.median(vox_s),
        "target": target,
        "peak": peak,
        "share": share,
    }


def main(argv=None, settings=None, density=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", default=["plane:0.25", "plane:1", "plane:4", "cube"])
    parser.add_argument("--seconds", type=float, default=6.0)
    parser.add_argument("--settle", type=float, default=1.0)
    parser.add_argument("--resolution", type=int, default=64)
    parser.add_argument("--steps-per-frame", type=int, default=2)
    parser.add_argument(
        "--detail",
        type=float,
        nargs="+",
        help="DensitySettings.detail values to run each scene with, side by side in this run (the add-on's "
        "domains use properties.FLAME_DETAIL; 0 is the fire without it)",
    )
    args = parser.parse_args(argv)
    settings = settings or FireSettings()
    density = density or DensitySettings()
    variants = [replace(density, detail=d) for d in args.detail] if args.detail else [density]
    rows = []
    for name, variant in ((n, v) for n in args.scenes for v in variants):
        r = run(name, args.seconds, args.settle, args.resolution, settings, variant, args.steps_per_frame)
        rows.append(r)
        print(
            f"{r['scene']:>11} detail {variant.detail:4.2f} k {r['k']:5.2f} grid {str(r['shape']):>15}  "
            f"above top {r['top']:6.3f} m  width {r['width']:6.3f} m  glimmers {r['glimmers']:6.0f}  "
            f"step {r['step'] * 1e3:6.1f} ms  voxelize {r['voxelize'] * 1e3:6.1f} ms  "
            f"frame {(r['step'] + r['voxelize']) * 1e3:6.1f} ms  puff {r['target']:.2f} Hz: "
            f"peak {r['peak']:.2f} Hz, {r['share']:.0%} within ±25 %",
            flush=True,
        )
    return rows


if __name__ == "__main__":
    main()
