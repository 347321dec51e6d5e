"""Seconds per frame of our whole frame (simulate + voxelize + light table + VDB write) beside Mantaflow's fire.

Scene: the paper's headline case, a few hundred glimmers of about 4 particles on a sphere of radius 0.5, in
the domain Blender's Quick Smoke makes around that sphere (object_quick_effects.py: location = bounds centre
+ (0, 0, 1), half size = half bounds + (1, 1, 2), i.e. 3 × 3 × 5 m), at the same resolutions (voxels along
the longest side). Mantaflow runs in Debian's Blender (``/usr/bin/blender``) through
``bench/mantaflow.py``, in the same run.

    .venv/bin/python bench/bench_frame.py                      # 64 and 128, with Mantaflow
    .venv/bin/python bench/bench_frame.py --extra 256 512      # also ours alone at higher resolutions
    .venv/bin/python bench/bench_frame.py --no-mantaflow --frames 5

Prints medians over the measured frames (the machine is shared and noisy), peak memory of a frame, and a
profile of where the time goes.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pathlib
import pstats
import shutil
import statistics
import sys
import tempfile
import time
import tracemalloc

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mantaflow import bake_mantaflow  # noqa: E402

from blender_fire_addon.bake import vdb_io  # noqa: E402
from blender_fire_addon.core import FireSettings, Simulation, SurfaceSource, shapes  # noqa: E402
from blender_fire_addon.core.density import DensitySettings, voxelize  # noqa: E402
from blender_fire_addon.core.grid import GridSpec  # noqa: E402
from blender_fire_addon.core.lights import LightTableSettings, light_bounds, light_table  # noqa: E402

FPS = 24
SPHERE_RADIUS = 0.5


def quick_smoke_domain(lo, hi):
    """The box Quick Smoke makes around objects with bounds lo … hi (a cube of half size 1, scaled)."""
    centre = [(a + b) / 2 + dz for a, b, dz in zip(lo, hi, (0.0, 0.0, 1.0))]
    half = [(b - a) / 2 + g for a, b, g in zip(lo, hi, (1.0, 1.0, 2.0))]
    return tuple(c - h for c, h in zip(centre, half)), tuple(c + h for c, h in zip(centre, half))


def build_simulation(seed=1):
    vertices, triangles, _ = shapes.sphere(SPHERE_RADIUS)
    return Simulation(FireSettings(seed=seed), [SurfaceSource(vertices, triangles, glimmers_per_step=(12, 16))])


class FireFrames:
    """Our frame loop, timed phase by phase."""

    def __init__(self, resolution, outdir, density=None, lights=None):
        self.sim = build_simulation()
        self.steps_per_frame = max(1, round(1.0 / FPS / self.sim.settings.time_step))
        lo, hi = quick_smoke_domain((-SPHERE_RADIUS,) * 3, (SPHERE_RADIUS,) * 3)
        self.grid = GridSpec.from_resolution(lo, hi, resolution)
        self.density = density or DensitySettings()
        self.lights = lights or LightTableSettings()
        self.light_bounds = light_bounds(
            np.concatenate([src.world_vertices() for src in self.sim.sources]),
            self.sim.settings,
            self.density,
            self.grid,
        )
        self.outdir = pathlib.Path(outdir)
        self.frame_number = 0
        self.settings_hash = vdb_io.settings_hash(self.sim.settings, self.density, self.lights)

    def warm_up(self, frames):
        for _ in range(frames * self.steps_per_frame):
            self.sim.step()
        self.frame_number = frames

    def run_frame(self):
        clock = time.perf_counter
        t0 = clock()
        for _ in range(self.steps_per_frame):
            self.sim.step()
        frame = self.sim.frame()
        t1 = clock()
        volume = voxelize(frame, self.grid, self.density)
        t2 = clock()
        table = light_table(
            volume,
            self.lights,
            frame=self.frame_number,
            bounds=self.light_bounds,
            flame_thickness=self.density.thickness * self.sim.scale,
        )
        t3 = clock()
        meta = {"seed": self.sim.settings.seed, "frame": self.frame_number, "settings_hash": self.settings_hash}
        vdb_io.write_frame(self.outdir / f"fire_{self.frame_number:04d}.vdb", volume, meta)
        t4 = clock()
        self.frame_number += 1
        return {
            "step": t1 - t0,
            "voxelize": t2 - t1,
            "lights": t3 - t2,
            "write": t4 - t3,
            "total": t4 - t0,
            "glimmers": len(frame),
            "mean_length": float(frame.lengths.mean()) if len(frame) else 0.0,
            "volume": volume,
            "table": table,
            "voxelize_split": volume.stats["seconds"],
        }


def median(rows, key):
    return statistics.median(r[key] for r in rows)


def run_ours(resolution, frames, warmup, outdir):
    fire = FireFrames(resolution, outdir)
    fire.warm_up(warmup)
    fire.run_frame()  # first frame in this process: imports, caches
    rows = [fire.run_frame() for _ in range(frames)]

    # Memory of one more frame, measured apart (tracemalloc slows numpy's allocations down).
    tracemalloc.start()
    memory_row = fire.run_frame()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    last = memory_row["volume"]
    return {
        "resolution": resolution,
        "shape": fire.grid.shape,
        "rows": rows,
        "peak_bytes": peak,
        "volume_bytes": last.nbytes,
        "active_voxels": last.active_voxel_count,
        "tiles": last.tile_count,
        "dense_bytes": int(fire.grid.shape[0]) * fire.grid.shape[1] * fire.grid.shape[2] * 24,
        "file_bytes": os.path.getsize(outdir / f"fire_{fire.frame_number - 1:04d}.vdb"),
        "stats": last.stats,
        "total_power": memory_row["table"].total_power,
        "total_density": last.total_density(),
        "fire": fire,
    }


def run_mantaflow(resolution, frames):
    """Mantaflow's seconds per frame at ``resolution``, or None (why, on stderr)."""
    with tempfile.TemporaryDirectory(prefix=f"mantaflow_{resolution}_") as cache:
        manta = bake_mantaflow(resolution, frames, cache)
    return manta.seconds_per_frame if manta else None


def profile_frames(resolution, frames, warmup, outdir, top=14):
    fire = FireFrames(resolution, outdir)
    fire.warm_up(warmup)
    fire.run_frame()
    profiler = cProfile.Profile()
    profiler.enable()
    for _ in range(frames):
        fire.run_frame()
    profiler.disable()
    text = io.StringIO()
    pstats.Stats(profiler, stream=text).sort_stats("tottime").print_stats(top)
    lines = [line for line in text.getvalue().splitlines() if line.strip()]
    start = next(i for i, line in enumerate(lines) if line.lstrip().startswith("ncalls"))
    return "\n".join(lines[start : start + top + 1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolutions", type=int, nargs="+", default=[64, 128])
    parser.add_argument("--extra", type=int, nargs="*", default=[], help="resolutions to run ours only")
    parser.add_argument("--frames", type=int, default=12, help="measured frames of ours per resolution")
    parser.add_argument("--warmup", type=int, default=24, help="frames simulated first (steady state)")
    parser.add_argument("--mantaflow-frames", type=int, default=20)
    parser.add_argument("--no-mantaflow", action="store_true")
    parser.add_argument("--profile", type=int, default=128, help="resolution to profile (0: none)")
    args = parser.parse_args()

    outroot = pathlib.Path(tempfile.mkdtemp(prefix="bench_frame_"))
    results = []
    try:
        for res in [*args.resolutions, *args.extra]:
            ours = run_ours(res, args.frames, args.warmup, outroot / f"r{res}")
            manta = None
            if res in args.resolutions and not args.no_mantaflow:
                manta = run_mantaflow(res, args.mantaflow_frames)
            results.append((ours, manta))
        profile = profile_frames(args.profile, 5, args.warmup, outroot / "profile") if args.profile else ""
    finally:
        shutil.rmtree(outroot, ignore_errors=True)

    first = results[0][0]
    print(
        f"scene: sphere r={SPHERE_RADIUS} m, Quick Smoke domain {first['fire'].grid.domain_min} … "
        f"{first['fire'].grid.domain_max}; {median(first['rows'], 'glimmers'):.0f} glimmers, mean length "
        f"{median(first['rows'], 'mean_length'):.2f} particles; {first['fire'].steps_per_frame} steps per "
        f"{FPS} fps frame; medians of {args.frames} frames (Mantaflow: {args.mantaflow_frames}-frame bake / frames)"
    )
    print(f"density: {DensitySettings()}")
    print()
    header = (
        f"{'res':>4} {'grid':>15} {'ours s/frame':>12} {'step':>7} {'voxelize':>8} {'lights':>7} {'write':>7}"
        f" {'mantaflow':>9} {'ratio':>6}  {'active vox':>10} {'tiles':>6} {'grids MB':>8} {'peak MB':>7}"
        f" {'dense MB':>8} {'file MB':>7}"
    )
    print(header)
    for ours, manta in results:
        rows = ours["rows"]
        total = median(rows, "total")
        ratio = f"{manta / total:5.1f}x" if manta else "    -"
        manta_text = f"{manta:9.3f}" if manta else "        -"
        shape = "×".join(str(n) for n in ours["shape"])
        print(
            f"{ours['resolution']:>4} {shape:>15} {total:12.4f} {median(rows, 'step'):7.4f} "
            f"{median(rows, 'voxelize'):8.4f} {median(rows, 'lights'):7.4f} {median(rows, 'write'):7.4f} "
            f"{manta_text} {ratio:>6}  {ours['active_voxels']:>10} {ours['tiles']:>6} "
            f"{ours['volume_bytes'] / 1e6:8.2f} {ours['peak_bytes'] / 1e6:7.1f} {ours['dense_bytes'] / 1e6:8.1f} "
            f"{ours['file_bytes'] / 1e6:7.2f}"
        )
    print()
    print(
        "voxelize split (median s): "
        + "; ".join(
            f"{o['resolution']}: "
            + ", ".join(
                f"{k} {statistics.median(r['voxelize_split'][k] for r in o['rows']):.4f}"
                for k in ("prepare", "evaluate", "finish")
            )
            for o, _ in results
        )
    )
    print(
        "voxelize work: "
        + "; ".join(
            f"{o['resolution']}: {o['stats']['evaluations']} voxel-segment evaluations, {o['stats']['contributions']} "
            f"contributions, {o['stats']['slabs']} slabs"
            for o, _ in results
        )
    )
    print(
        "light table: "
        + "; ".join(
            f"{o['resolution']}: {o['total_power']:.0f} W from {o['total_density']:.4f} m³ density" for o, _ in results
        )
    )
    print(
        "(grids MB: the SparseVolume's arrays; peak MB: tracemalloc peak over one whole frame; dense MB: the four "
        "grids as dense float32 arrays of the domain)"
    )
    if profile:
        print(f"\nprofile, 5 frames at {args.profile} (tottime):\n{profile}")


if __name__ == "__main__":
    main()
