"""A frame's memory estimate (``core.memory``) beside the measured peak of making and writing that frame (issue 29).

    .venv/bin/python bench/bench_memory.py                          # Tempest at 256, 512 and 1024
    .venv/bin/python bench/bench_memory.py --scenes tempest quick --resolutions 256 512

For each scene and resolution, two processes of their own:

1. *capture* (bpy): the scene as the bake makes it (``tempest``: the Tempest preset; ``quick``: an icosphere of
   radius 0.5 with Quick Fire, as ``bench_scaling.py`` makes it), a bake session of its developed frame only
   (``--frame``, 30 by default: frames 1–29 are simulated first, not written), one worker. The frame's
   ``job.FrameTask`` — what a worker process is sent — is pickled, with what the bake's memory check was given
   (the grid, the fire's box, the settings, the grids the cache writes); nothing is written.
2. *measure* (no bpy: numpy, OpenVDB and the package, like the bake's worker processes): unpickle the task, reset
   the process's peak (``/proc/self/clear_refs``; else ``ru_maxrss`` is read, which holds the imports' peak
   too), make and write the frame (``job.write_frame_files``), and read the process's peak resident memory
   (``VmHWM``): OpenVDB's C++ allocations are invisible to tracemalloc. The whole process's peak is what a worker
   takes from the free memory, so that is what the estimate is compared with.

Prints: resolution, the estimate (``memory.frame_bytes`` of ``memory.touched_tiles``, as ``session`` computes
it), the measured peak, their ratio, the tiles estimated and the tiles the frame really filled (8³ tiles the
voxelizer made, and the leaves of the written flame grid), and for a smoking fire the peaks of its two phases
(``core.memory``'s docstring: voxelizing the smoke, then the fire's slabs and grids; the process's peak is
reset between them). Memory does not depend on the machine's load;
wall times do (printed for information only).
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import pathlib
import pickle
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------------------------------------- capture (bpy)
def capture(scene: str, resolution: int, frame: int, path: str):
    """Pickle the ``FrameTask`` of ``scene``'s frame ``frame`` at ``resolution`` and the memory check's inputs."""
    sys.path.insert(0, str(ROOT))
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_bench_user_"))
    os.environ["GLIMMER_FIRE_WORKERS"] = "1"
    import bpy
    from bench_scenes import staged_domain

    from blender_fire_addon.bake import session as bake_session
    from blender_fire_addon.bake.session import BakeSession
    from blender_fire_addon.scene import checks

    folder = tempfile.mkdtemp(prefix="glimmer_memory_capture_")
    domain = staged_domain(scene, resolution, frame, folder)

    record = {"scene": scene, "resolution": resolution, "frame": frame}
    real_tiles, real_check, real_bounds = bake_session.fire_tiles, checks.check_memory, bake_session.light_bounds

    def light_bounds(points, fire, density, grid, scale=1.0):
        record.update(emitter_points=points, scaled_fire=fire, scale=scale)
        return real_bounds(points, fire, density, grid, scale)

    def fire_tiles(simulation, grid, fire_box=None, density=None):
        record.update(fire=simulation.settings, grid=grid, fire_box=fire_box, density=density)
        return real_tiles(simulation, grid, fire_box, density)

    def check_memory(resolution, grid, tiles, grids=None, smoke_divisor=None, **kwargs):
        record.update(check_tiles=tiles, grids=grids, smoke_divisor=smoke_divisor)
        return real_check(resolution, grid, tiles, grids, smoke_divisor, **kwargs)

    bake_session.fire_tiles, checks.check_memory, bake_session.light_bounds = fire_tiles, check_memory, light_bounds

    def keep(task):
        record["task"] = task
        with open(path, "wb") as handle:
            pickle.dump(record, handle, protocol=pickle.HIGHEST_PROTOCOL)
        shutil.rmtree(folder, ignore_errors=True)
        os._exit(0)  # nothing written; skip the interpreter's teardown

    session = BakeSession.start(bpy.context, domain, threaded=False, frames=(frame, frame), output=folder)
    session.job._frames.write = keep
    session.run()
    raise RuntimeError("the frame was never handed to the writer")


# ---------------------------------------------------------------------------------------------- measure (no bpy)
def _status(field: str) -> int | None:
    try:
        with open("/proc/self/status") as handle:
            for line in handle:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def estimate(record) -> dict:
    """The bake's estimate for this frame with the current ``core.memory`` (as ``session``'s memory check)."""
    from blender_fire_addon.core import memory

    fire, grid = record["fire"], record["grid"]
    chain = memory.chain_length(fire)
    tiles = memory.touched_tiles(grid, record["fire_box"], fire.max_glimmers, record["density"], chain)
    return {
        "tiles": tiles,
        "bytes": memory.frame_bytes(grid, tiles, record["grids"], record["smoke_divisor"]),
    }


def measure(path: str) -> dict:
    sys.path.insert(0, str(ROOT))
    from blender_fire_addon.bake import job, vdb_io

    openvdb = vdb_io.load_openvdb()
    with open(path, "rb") as handle:
        record = pickle.load(handle)
    task = record["task"]
    folder = tempfile.mkdtemp(prefix="glimmer_memory_frame_")
    task.folder = folder
    filled = {"tiles": 0, "slab": 0}
    real_slabs = job.voxelize_slabs

    def voxelize_slabs(*args, **kwargs):  # counts the tiles the frame fills, slab by slab (no copy)
        for piece in real_slabs(*args, **kwargs):
            filled["tiles"] += piece.tile_count
            filled["slab"] = max(filled["slab"], piece.tile_count)
            yield piece

    job.voxelize_slabs = voxelize_slabs
    phases = {}
    real_smoke = job.voxelize_smoke

    def voxelize_smoke(*args, **kwargs):  # the smoke phase's peak, then the fire phase's from there on
        smoke = real_smoke(*args, **kwargs)
        phases["smoke"] = _status("VmHWM")
        phases["smoke_tiles"] = smoke.tile_count
        if reset:
            with open("/proc/self/clear_refs", "w") as handle:
                handle.write("5")
        return smoke

    job.voxelize_smoke = voxelize_smoke
    # The per-frame estimate (core.memory.frame_estimate, as the bake's pipeline makes it before sending the
    # frame), before the peak is reset: what it allocates is not the frame's.
    from blender_fire_addon.core import memory

    started = time.perf_counter()
    content = memory.frame_content(
        task.glimmers, task.grid, task.density, task.cache.clip, task.smoke, task.smoke_settings
    )
    task_bytes = len(pickle.dumps(task, protocol=pickle.HIGHEST_PROTOCOL))
    frame_estimate = memory.content_bytes(task.grid, grids=task.cache.grids, task_bytes=task_bytes, **content)
    estimate_seconds = time.perf_counter() - started
    reset = True
    try:
        with open("/proc/self/clear_refs", "w") as handle:
            handle.write("5")  # resets VmHWM to the current resident size
    except OSError:
        reset = False
    before = _status("VmRSS")
    started = time.perf_counter()
    output = job.write_frame_files(task)
    seconds = time.perf_counter() - started
    peak = _status("VmHWM") if reset else None
    if peak is None:
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    elif "smoke" in phases:
        phases["fire"] = peak
        peak = max(peak, phases["smoke"])
    flame = openvdb.read(str(output.vdb_path), "flame")
    result = {
        "scene": record["scene"],
        "resolution": record["resolution"],
        "shape": [int(n) for n in task.grid.shape],
        "grids": list(task.cache.grids) if task.cache.grids else None,
        "glimmers": len(task.glimmers),
        "before": before,
        "peak": peak,
        "peak_reset": reset,
        "smoke_phase": phases.get("smoke"),
        "fire_phase": phases.get("fire"),
        "seconds": seconds,
        "filled_tiles": filled["tiles"],
        "largest_slab_tiles": filled["slab"],
        "smoke_tiles": phases.get("smoke_tiles"),
        "flame_leaves": int(flame.leafCount()),
        "active_voxels": int(flame.activeVoxelCount()),
        "file_bytes": sum(os.path.getsize(p) for p in glob.glob(os.path.join(folder, "*"))),
        "check_tiles": record["check_tiles"],
        "frame_estimate": frame_estimate,
        "frame_estimate_seconds": estimate_seconds,
        "task_bytes": task_bytes,
        **{f"content_{k}": v for k, v in content.items()},
        **{f"estimate_{k}": v for k, v in estimate(record).items()},
    }
    shutil.rmtree(folder, ignore_errors=True)
    return result


# ---------------------------------------------------------------------------------------------- driver
def gb(value):
    return "-" if value is None else f"{value / 1e9:.2f} GB"


def _run(args, timeout=3 * 3600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, __file__, *args], capture_output=True, text=True, timeout=timeout)


def openvdb_path() -> str | None:
    """The folder of the OpenVDB module bpy bundles (the measuring process imports it without bpy)."""
    done = subprocess.run(
        [
            sys.executable,
            "-c",
            "import bpy; bpy.utils.expose_bundled_modules(); import openvdb, os; "
            "print(os.path.dirname(openvdb.__file__))",
        ],
        capture_output=True,
        text=True,
    )
    lines = done.stdout.strip().splitlines()
    return lines[-1] if done.returncode == 0 and lines else None


def one(scene, resolution, frame, work: pathlib.Path, vdb_dir) -> dict:
    path = work / f"{scene}_{resolution}.pickle"
    done = _run(["--capture", scene, str(resolution), str(frame), str(path)])
    if not path.exists():
        raise RuntimeError(f"capture {scene} {resolution} failed (exit {done.returncode}): {done.stderr[-2000:]}")
    if vdb_dir:  # appended to the measuring process's path: only OpenVDB comes from there
        os.environ["GLIMMER_BENCH_OPENVDB"] = vdb_dir
    done = _run(["--measure", str(path)])
    path.unlink(missing_ok=True)
    match = re.search(r"^RESULT (.*)$", done.stdout, re.MULTILINE)
    if match is None:
        raise RuntimeError(f"measure {scene} {resolution} failed (exit {done.returncode}): {done.stderr[-2000:]}")
    return json.loads(match.group(1))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=["tempest"], choices=("tempest", "quick"))
    parser.add_argument("--resolutions", type=int, nargs="+", default=[256, 512, 1024])
    parser.add_argument("--frame", type=int, default=30, help="the developed frame measured")
    parser.add_argument("--json", help="also write the rows to this file")
    parser.add_argument("--capture", nargs=4, help=argparse.SUPPRESS)
    parser.add_argument("--measure", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.capture:
        scene, resolution, frame, path = args.capture
        capture(scene, int(resolution), int(frame), path)
        return
    if args.measure:
        vdb_dir = os.environ.get("GLIMMER_BENCH_OPENVDB")
        if vdb_dir:
            sys.path.append(vdb_dir)
        print("RESULT " + json.dumps(measure(args.measure)), flush=True)
        os._exit(0)  # skip interpreter teardown (openvdb/nanobind leak warnings)

    vdb_dir = openvdb_path()
    work = pathlib.Path(tempfile.mkdtemp(prefix="glimmer_memory_"))
    print(f"machine: {os.cpu_count()} cores; load average at the start {os.getloadavg()}", flush=True)
    print(
        f"{'scene':>8} {'res':>5} {'domain':>14} {'grids':>18} {'estimate':>9} {'peak':>8} {'ratio':>6} "
        f"{'frame est.':>10} {'ratio':>6} {'reached':>8} "
        f"{'tiles est.':>10} {'tiles filled':>12} {'leaves':>8} {'baseline':>8} {'smoke ph.':>9} {'fire ph.':>8} "
        f"{'s':>6}",
        flush=True,
    )
    rows = []
    try:
        for scene in args.scenes:
            for resolution in args.resolutions:
                r = one(scene, resolution, args.frame, work, vdb_dir)
                rows.append(r)
                print(
                    f"{scene:>8} {resolution:>5} {'×'.join(map(str, r['shape'])):>14} "
                    f"{','.join(r['grids'] or ['all']):>18} {r['estimate_bytes'] / 1e9:7.2f} GB "
                    f"{r['peak'] / 1e9:5.2f} GB {r['estimate_bytes'] / r['peak']:5.2f}× "
                    f"{r['frame_estimate'] / 1e9:7.2f} GB {r['frame_estimate'] / r['peak']:5.2f}× "
                    f"{r['content_tiles']:>8,} {r['estimate_tiles']:>10,} "
                    f"{r['filled_tiles']:>12,} {r['flame_leaves']:>8,} {r['before'] / 1e9:5.2f} GB "
                    f"{gb(r['smoke_phase']):>9} {gb(r['fire_phase']):>8} {r['seconds']:6.1f}"
                    + ("" if r["peak_reset"] else "  (peak: ru_maxrss)"),
                    flush=True,
                )
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(rows, indent=1))
    print(f"load average at the end {os.getloadavg()}")


if __name__ == "__main__":
    main()
