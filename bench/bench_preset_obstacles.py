"""What the Rock Overhang preset's obstacles cost in a bake through Blender (issue 11): the preset baked as Add
> Fire builds it, with its rock face and overhang as obstacles (Collision on) and without them (Collision off),
in turns, one bake of each per round; the ratio of their times. The engine's own figures (per step, per
obstacle, per field) are bench_obstacles_fields.py's.

Per bake: wall and CPU time of the whole bake (``BakeSession`` inline, as a headless bake runs), and the worker's
split from its frames — simulating (the steps: the velocity deflected near the obstacles, chains stopped at
them), voxelizing (the density shadow), lights, files; and the obstacles' distance fields, built once when
the bake starts.

    .venv/bin/python bench/bench_preset_obstacles.py [--frames 36] [--rounds 2] [--resolution N]
"""

import argparse
import os
import pathlib
import statistics
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_bench_user_"))

import bpy  # noqa: E402

import blender_fire_addon  # noqa: E402
from blender_fire_addon.bake.session import BakeSession  # noqa: E402
from blender_fire_addon.scene.reader import SceneReader  # noqa: E402
from tools.fire_render import preset_fire  # noqa: E402


def overhang(frames, cache, resolution, obstacles):
    domain = preset_fire("OVERHANG", frames, cache, resolution or None)
    for ob in bpy.context.scene.objects:
        if ob.collision is not None:
            ob.collision.use = obstacles
    return domain


def build_seconds(domain):
    """Seconds to build the obstacles' distance fields (once per bake), as the bake builds them."""
    reader = SceneReader(bpy.context.scene, bpy.context.view_layer, domain)
    sources = reader.new_sources()
    start = time.process_time()
    built = reader.new_obstacles(sources)
    return time.process_time() - start, built


def bake(domain):
    wall, cpu = time.perf_counter(), time.process_time()
    session = BakeSession.start(bpy.context, domain, threaded=False)
    outcome = session.run()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    assert outcome.complete, outcome.problem
    split = {
        key: sum(o.seconds[key] for o in session.job.outputs) for key in ("simulate", "voxelize", "lights", "write")
    }
    return {"wall": wall, "cpu": cpu, **split, "glimmers": session.job.outputs[-1].glimmers}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=36)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--resolution", type=int, default=0, help="the domain's resolution (default: the preset's)")
    args = parser.parse_args()
    blender_fire_addon.register()
    runs = {True: [], False: []}
    try:
        with tempfile.TemporaryDirectory() as scratch:
            for index in range(args.rounds):
                for obstacles in (True, False):
                    domain = overhang(
                        args.frames, pathlib.Path(scratch) / f"{index}_{obstacles}", args.resolution, obstacles
                    )
                    runs[obstacles].append(bake(domain))
            domain = overhang(args.frames, pathlib.Path(scratch) / "build", args.resolution, True)
            seconds, built = build_seconds(domain)
            resolution = domain.fire.domain.resolution
    finally:
        blender_fire_addon.unregister()
    print(f"Rock Overhang, {args.frames} frames at resolution {resolution}, {args.rounds} bake(s) each (medians):")
    keys = ("wall", "cpu", "simulate", "voxelize", "lights", "write")
    median = {o: {k: statistics.median(r[k] for r in runs[o]) for k in keys} for o in runs}
    print(f"  {'':18s}" + "".join(f"{k:>10s}" for k in keys) + "   glimmers at the end")
    for obstacles, label in ((False, "without obstacles"), (True, "with obstacles")):
        print(
            f"  {label:18s}"
            + "".join(f"{median[obstacles][k]:9.2f}s" for k in keys)
            + f"   {runs[obstacles][-1]['glimmers']}"
        )
    print(f"  {'ratio':18s}" + "".join(f"{median[True][k] / median[False][k]:9.2f}×" for k in keys))
    print(f"  per frame: {median[False]['wall'] / args.frames:.3f} s → {median[True]['wall'] / args.frames:.3f} s")
    print(
        f"  distance fields, built once per bake: {seconds:.2f} s CPU for "
        + ", ".join(f"{o.name} ({len(o.triangles)} triangles, grid {o.field.shape})" for o in built)
    )


if __name__ == "__main__":
    main()
    os._exit(0)  # skip bpy's slow teardown
