"""The scaling table in one run (issue 15): ours against Mantaflow, big fires, one core against two, the
density kernel against compiled code.

    .venv/bin/python bench/bench_scaling.py                      # the whole table (an hour or more on 2 cores)
    .venv/bin/python bench/bench_scaling.py --quick              # 64/128 against Mantaflow, Tempest to 256
    .venv/bin/python bench/bench_scaling.py --only cores --repeats 5

Sections (each bake runs in a process of its own, through the bake session a headless ``fire_bake`` uses,
so its peak memory is its own):

* ``mantaflow``: the Quick Fire scene (an icosphere of radius 0.5, the domain Quick Smoke makes), ours and
  Blender 3.4's Mantaflow fire (``/usr/bin/blender``, through ``bench/mantaflow.py``) at 64/128/256: seconds
  per frame, bytes per frame.
* ``tempest``: the Tempest preset at 128/256/512/1024, a part of the bake (``--frames`` 30–31: frames 1–29
  are simulated first, not written), one worker: seconds per frame, active voxels, seconds per million
  active voxels (the cost follows the fire, not the box), bytes per frame, peak memory.
* ``cores``: the same Tempest bake with 1 and with 2 workers, runs interleaved, medians and bests; parallel
  efficiency = t₁ / (2 t₂). The machine's load (``os.getloadavg``) is printed beside it: on a shared machine
  rerun this on a quiet one.
* ``smoke``: the Campfire preset at 128 with Smoke 1 and with smoke off (Smoke 0), runs interleaved, one
  worker: what the smoke costs per frame (issue 11 asks at most 1.5× the smokeless frame).
* ``kernel``: voxel–segment evaluations per second of the numpy density kernel against the compiled one
  (``core/density_compiled.py``, numba; ``bench/density_numba.py``), planning and evaluation, detail on.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

from mantaflow import bake_mantaflow

ROOT = pathlib.Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------------------------------------- one bake
def one_bake(
    scene: str,
    resolution: int,
    first: int,
    last: int,
    workers: int,
    folder: str,
    smoke: float | None = None,
    later: bool = False,
) -> dict:
    """Bake frames first–last (the simulation starts at frame 1) in this process; a dict of what it took.
    ``smoke``: the domain's Smoke amount (None: as the scene has it). ``later``: time an artist's next bake in the
    same Blender: a small bake of the scene (32, frames 1–2) runs first, untimed, so what a session's first bake
    loads once (the compiled kernel, the bake's modules) is loaded."""
    sys.path.insert(0, str(ROOT))
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_bench_user_"))
    if workers:  # 0: as the bake chooses (one per core, one for a small fire)
        os.environ["GLIMMER_FIRE_WORKERS"] = str(workers)
    import bpy
    from bench_scenes import staged_domain

    import blender_fire_addon
    from blender_fire_addon.bake import vdb_io
    from blender_fire_addon.bake.session import BakeSession

    if later:
        warm_folder = folder + "_first"
        first_bake = BakeSession.start(
            bpy.context, staged_domain(scene, 32, 2, warm_folder), threaded=False, frames=(1, 2), output=warm_folder
        ).run()
        assert first_bake.complete, first_bake
        blender_fire_addon.unregister()  # staged_domain registers it again for the timed scene
        shutil.rmtree(warm_folder, ignore_errors=True)
    domain = staged_domain(scene, resolution, last, folder)
    settings = domain.fire.domain
    if smoke is not None:
        settings.smoke.amount = smoke
    frames = []

    def on_frame(output):
        frames.append(output)

    started = time.perf_counter()
    session = BakeSession.start(
        bpy.context, domain, threaded=False, frames=(first, last), output=folder, on_frame=on_frame
    )
    written_from = time.perf_counter()
    outcome = session.run()
    ended = time.perf_counter()
    assert outcome.complete, outcome
    # The frames' own time: from the first frame's step on (the replayed steps before the part excluded).
    per_frame = [sum(o.seconds.values()) for o in frames]
    grid = vdb_io.read_frame(frames[-1].vdb_path) if resolution <= 256 else None
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    result = {
        "scene": scene,
        "resolution": resolution,
        "frames": len(frames),
        "workers": session.job._frames.workers,
        "wall": ended - started,
        "wall_writing": ended - written_from,
        "seconds_per_frame": statistics.median(per_frame),
        "bytes_per_frame": statistics.mean(os.path.getsize(o.vdb_path) for o in frames),
        "active_voxels": grid["flame"].active_voxel_count if grid else None,  # the fire's own grid
        "peak_rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
        "peak_rss_children": children.ru_maxrss * 1024,
        "glimmers": frames[-1].glimmers,
        "shape": list(session.grid.shape),
    }
    if grid is None:  # big frames: count without reading the whole file back into dense arrays
        openvdb = vdb_io.load_openvdb()
        flame = openvdb.read(frames[-1].vdb_path, "flame")
        result["active_voxels"] = int(flame.activeVoxelCount())
        del flame
    blender_fire_addon.unregister()
    return result


def run_bake(
    scene,
    resolution,
    first,
    last,
    workers,
    work: pathlib.Path,
    smoke: float | None = None,
    kernel: str | None = None,
    later: bool = False,
) -> dict:
    """``one_bake`` in a fresh process (its memory and its worker processes are its own); its folder removed.
    ``kernel``: the density kernel forced (GLIMMER_FIRE_KERNEL, core/density_compiled.py; None: as it chooses).
    ``later``: a later bake of that process (``one_bake``)."""
    folder = work / f"{scene}_{resolution}_{workers}_{time.monotonic_ns()}"
    command = [
        sys.executable,
        __file__,
        "--one",
        scene,
        str(resolution),
        str(first),
        str(last),
        str(workers),
        str(folder),
        "-" if smoke is None else str(smoke),
        "later" if later else "first",
    ]
    load = os.getloadavg()[0]
    env = {**os.environ, "GLIMMER_FIRE_KERNEL": kernel} if kernel else None
    done = subprocess.run(command, capture_output=True, text=True, timeout=6 * 3600, env=env)
    shutil.rmtree(folder, ignore_errors=True)
    match = re.search(r"^RESULT (.*)$", done.stdout, re.MULTILINE)
    if match is None:
        raise RuntimeError(f"bake {scene} {resolution} failed (exit {done.returncode}): {done.stderr[-2000:]}")
    result = json.loads(match.group(1))
    result["load"] = (load + os.getloadavg()[0]) / 2
    return result


# ---------------------------------------------------------------------------------------------- kernel
def kernel(resolution: int) -> dict | None:
    """Evaluations per second of the numpy kernel and of the compiled one (core/density_compiled.py), on a
    Tempest frame (frame 30's glimmers)."""
    try:
        sys.path[:0] = [str(ROOT), str(ROOT / "bench")]
        import density_numba
    except ImportError as exc:
        return {"error": f"numba not available ({exc})"}
    return density_numba.compare(resolution)


# ---------------------------------------------------------------------------------------------- table
def gb(value):
    return f"{value / 1e9:.2f} GB"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=("mantaflow", "tempest", "cores", "smoke", "kernel"))
    parser.add_argument("--quick", action="store_true", help="smaller resolutions, fewer frames")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each side of the 1-against-2 comparison")
    parser.add_argument("--tempest", type=int, nargs="+", help="the Tempest's resolutions (default 128 … 1024)")
    parser.add_argument(
        "--kernels",
        nargs="+",
        choices=("numpy", "compiled"),
        help="density kernels to bake ours with, interleaved per resolution (mantaflow, tempest; default: the one "
        "the bake chooses)",
    )
    parser.add_argument(
        "--later",
        action="store_true",
        help="mantaflow: also time a later bake in the same Blender, ours and Mantaflow's (each process bakes a "
        "small fire first, untimed), as an artist iterating does",
    )
    parser.add_argument("--one", nargs=8, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        scene, resolution, first, last, workers, folder, smoke, order = args.one
        result = one_bake(
            scene,
            int(resolution),
            int(first),
            int(last),
            int(workers),
            folder,
            None if smoke == "-" else float(smoke),
            later=order == "later",
        )
        print("RESULT " + json.dumps(result), flush=True)
        os._exit(0)  # skip interpreter teardown (openvdb/nanobind leak warnings)

    sections = args.only or ("mantaflow", "tempest", "cores", "smoke", "kernel")
    work = pathlib.Path(tempfile.mkdtemp(prefix="glimmer_scaling_"))
    print(f"machine: {os.cpu_count()} cores; load average at the start {os.getloadavg()}", flush=True)
    try:
        if "mantaflow" in sections:
            print(
                "\n## Quick Fire scene against Mantaflow (seconds per frame, workers as the bake chooses, VDB bytes "
                "per frame)"
            )
            print(
                f"{'res':>5} {'frames':>6} {'ours':>8} {'mantaflow':>10} {'ratio':>7} {'our bytes':>11} "
                f"{'manta bytes':>12} {'load':>5} kernel",
                flush=True,
            )
            for resolution, frames in ((64, 24), (128, 24), (256, 10))[: 2 if args.quick else 3]:
                kernels = args.kernels or [None]
                ours = {k: run_bake("quick", resolution, 1, frames, 0, work, kernel=k) for k in kernels[:1]}
                manta = bake_mantaflow(resolution, frames, work / f"manta_{resolution}")
                shutil.rmtree(work / f"manta_{resolution}", ignore_errors=True)
                ours.update({k: run_bake("quick", resolution, 1, frames, 0, work, kernel=k) for k in kernels[1:]})
                for k in kernels:
                    per = ours[k]["wall"] / frames
                    if manta:
                        manta_text = f"{manta.seconds_per_frame:10.3f} {manta.seconds_per_frame / per:6.1f}×"
                        manta_bytes = f"{manta.bytes_per_frame / 1e6:9.1f} MB"
                    else:
                        manta_text, manta_bytes = f"{'n/a':>10} {'':>7}", f"{'n/a':>12}"
                    print(
                        f"{resolution:>5} {frames:>6} {per:8.3f} {manta_text} "
                        f"{ours[k]['bytes_per_frame'] / 1e6:8.1f} MB {manta_bytes} {ours[k]['load']:5.1f} {k or ''}",
                        flush=True,
                    )
            if args.later:
                print(
                    "\n## The same, a later bake in the same Blender (each side's process baked a small fire first, "
                    "untimed: its one-time loads paid, as when an artist bakes again)"
                )
                print(f"{'res':>5} {'frames':>6} {'ours':>8} {'mantaflow':>10} {'ratio':>7} {'load':>5}", flush=True)
                for resolution, frames in ((64, 24), (128, 24), (256, 10))[: 2 if args.quick else 3]:
                    ours = run_bake("quick", resolution, 1, frames, 0, work, later=True)
                    manta = bake_mantaflow(resolution, frames, work / f"manta_{resolution}", later=True)
                    shutil.rmtree(work / f"manta_{resolution}", ignore_errors=True)
                    per = ours["wall"] / frames
                    manta_text = (
                        f"{manta.seconds_per_frame:10.3f} {manta.seconds_per_frame / per:6.1f}×"
                        if manta
                        else f"{'n/a':>10} {'':>7}"
                    )
                    print(f"{resolution:>5} {frames:>6} {per:8.3f} {manta_text} {ours['load']:5.1f}", flush=True)
        if "tempest" in sections:
            print("\n## Tempest preset, frames 30-31 (after 29 simulated), one worker")
            print(
                f"{'res':>5} {'domain':>16} {'s/frame':>8} {'active voxels':>14} {'s per M active':>15} "
                f"{'bytes/frame':>12} {'peak memory':>12} {'load':>5} kernel",
                flush=True,
            )
            for resolution in args.tempest or ((128, 256) if args.quick else (128, 256, 512, 1024)):
                last = 30 if resolution >= 1024 else 31
                for k in args.kernels or [None]:
                    r = run_bake("tempest", resolution, 30, last, 1, work, kernel=k)
                    shape = "×".join(str(n) for n in r["shape"])
                    print(
                        f"{resolution:>5} {shape:>16} {r['seconds_per_frame']:8.2f} {r['active_voxels']:>14,} "
                        f"{r['seconds_per_frame'] / r['active_voxels'] * 1e6:15.3f} "
                        f"{r['bytes_per_frame'] / 1e6:9.1f} MB {gb(max(r['peak_rss'], r['peak_rss_children'])):>12} "
                        f"{r['load']:5.1f} {k or ''}",
                        flush=True,
                    )
        if "cores" in sections:
            resolution = 128 if args.quick else 192
            print(f"\n## One core against two: Tempest at {resolution}, frames 1-24, runs interleaved")
            times = {1: [], 2: []}
            loads = []
            for repeat in range(args.repeats):
                for workers in (1, 2) if repeat % 2 == 0 else (2, 1):
                    r = run_bake("tempest", resolution, 1, 24, workers, work)
                    times[workers].append(r["wall"])
                    loads.append(r["load"])
                    print(
                        f"  run {repeat + 1}: {workers} worker(s) {r['wall']:7.2f} s (load {r['load']:.1f})", flush=True
                    )
            for label, pick in (("median", statistics.median), ("best (least disturbed by others)", min)):
                t1, t2 = pick(times[1]), pick(times[2])
                print(
                    f"{label}: 1 worker {t1:.2f} s, 2 workers {t2:.2f} s: speed-up {t1 / t2:.2f}, parallel "
                    f"efficiency {t1 / (2 * t2):.0%}",
                    flush=True,
                )
            print(
                f"(load average during the runs {statistics.median(loads):.1f} on {os.cpu_count()} cores, ours "
                f"included: another's job on the second core leaves two workers one core)",
                flush=True,
            )
        if "smoke" in sections:
            print("\n## Smoke's cost: Campfire at 128, frames 1-48, one worker, runs interleaved")
            times = {"smoke": [], "none": []}
            for repeat in range(args.repeats):
                for kind in ("smoke", "none") if repeat % 2 == 0 else ("none", "smoke"):
                    r = run_bake("campfire", 128, 1, 48, 1, work, smoke=1.0 if kind == "smoke" else 0.0)
                    times[kind].append(r["wall"] / r["frames"])
                    print(
                        f"  run {repeat + 1}: {'with smoke' if kind == 'smoke' else 'smoke off '} "
                        f"{times[kind][-1]:.3f} s/frame, {r['bytes_per_frame'] / 1e6:.2f} MB/frame "
                        f"(load {r['load']:.1f})",
                        flush=True,
                    )
            on, off = statistics.median(times["smoke"]), statistics.median(times["none"])
            print(
                f"median: with smoke {on:.3f} s/frame, without {off:.3f} s/frame: {on / off:.2f}× "
                f"(best of each: {min(times['smoke']) / min(times['none']):.2f}×)",
                flush=True,
            )
        if "kernel" in sections:
            print("\n## Density kernel: voxel-segment evaluations per second, one core")
            for resolution in (128,) if args.quick else (128, 256):
                k = kernel(resolution)
                if "error" in k:
                    print(f"  {k['error']}")
                    break
                print(
                    f"{resolution:>5}: numpy {k['numpy']:.3g}/s, compiled {k['numba']:.3g}/s: compiled is "
                    f"{k['numba'] / k['numpy']:.1f}× faster ({k['evaluations']:.3g} evaluations; the "
                    f"kernel before issue 15 needed {k['old_evaluations']:.3g} for the same frame)",
                    flush=True,
                )
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"\nload average at the end {os.getloadavg()}")


if __name__ == "__main__":
    main()
