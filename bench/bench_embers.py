"""What the embers cost in a bake through Blender: the Campfire preset (embers on, 15 a second) baked with its
embers and with them off (Embers 0), in turns (which goes first alternates), one bake of each per round, one
worker, frames written in this process; the medians per frame.

Per bake: seconds per frame (the worker's split: simulate, voxelize, lights, write) and the embers' own share
— the time inside ``Embers.advance`` and ``Embers.shed`` (their field look-ups included) and in writing the
ember files — measured by wrapping those functions; embers alive and the ember file's bytes at the last frame.

    .venv/bin/python bench/bench_embers.py [--frames 36] [--rounds 2] [--resolution 128] [--rate R]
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
os.environ["GLIMMER_FIRE_WORKERS"] = "1"

import bpy  # noqa: E402

import blender_fire_addon  # noqa: E402
from blender_fire_addon.bake import ember_points  # noqa: E402
from blender_fire_addon.bake import folder as bake_folder  # noqa: E402
from blender_fire_addon.bake.session import BakeSession  # noqa: E402
from blender_fire_addon.core import embers as core_embers  # noqa: E402
from tools.fire_render import preset_fire  # noqa: E402

SPENT = {"embers": 0.0, "ember files": 0.0}


def _timed(owner, name, bucket):
    original = getattr(owner, name)

    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            SPENT[bucket] += time.perf_counter() - start

    setattr(owner, name, wrapper)


_timed(core_embers.Embers, "advance", "embers")
_timed(core_embers.Embers, "shed", "embers")
_timed(ember_points, "write_embers", "ember files")


def campfire(frames, cache, resolution, rate):
    domain = preset_fire("CAMPFIRE", frames, cache, resolution)
    if rate is not None:
        domain.fire.domain.embers.rate = rate
    return domain


def bake(domain):
    for key in SPENT:
        SPENT[key] = 0.0
    outputs = []
    wall = time.perf_counter()
    session = BakeSession.start(bpy.context, domain, threaded=False, on_frame=outputs.append)
    outcome = session.run()
    wall = time.perf_counter() - wall
    assert outcome.complete, outcome
    frames = len(outputs)
    split = {key: statistics.median(o.seconds[key] for o in outputs) for key in outputs[0].seconds}
    folder = os.path.dirname(outputs[-1].vdb_path)
    last = bake_folder.embers_file(folder, outputs[-1].frame)
    embers = len(ember_points.read_embers(last)["x"]) if os.path.exists(last) else 0
    return {
        "wall per frame": wall / frames,
        "per frame": statistics.median(sum(o.seconds.values()) for o in outputs),
        **split,
        "embers per frame": SPENT["embers"] / frames,
        "ember files per frame": SPENT["ember files"] / frames,
        "embers alive": embers,
        "ember file bytes": os.path.getsize(last) if os.path.exists(last) else 0,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=36)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--resolution", type=int, default=128)
    parser.add_argument(
        "--rate",
        type=float,
        default=None,
        help="Embers per Second, the reference fire's (default: the preset's; the Campfire, 0.7 "
        "times its reference, sheds 1.2 times as many)",
    )
    args = parser.parse_args()
    blender_fire_addon.register()
    results = {"on": [], "off": []}
    with tempfile.TemporaryDirectory(prefix="glimmer_bench_embers_") as cache:
        for round_ in range(args.rounds):
            for side in ("on", "off") if round_ % 2 == 0 else ("off", "on"):  # neither side always goes first
                domain = campfire(
                    args.frames, pathlib.Path(cache) / side, args.resolution, args.rate if side == "on" else 0.0
                )
                results[side].append(bake(domain))
    print(
        f"Campfire at {args.resolution}, {args.frames} frames, {args.rounds} rounds, one worker "
        f"(load {os.getloadavg()[0]:.1f})"
    )
    keys = list(results["on"][0])
    print(f"{'':>24} {'embers on':>12} {'embers off':>12}")
    for key in keys:
        on = statistics.median(r[key] for r in results["on"])
        off = statistics.median(r[key] for r in results["off"])
        print(f"{key:>24} {on:12.4f} {off:12.4f}")
    on = statistics.median(r["per frame"] for r in results["on"])
    off = statistics.median(r["per frame"] for r in results["off"])
    print(f"ratio on / off per frame: {on / off:.3f}")
    blender_fire_addon.unregister()
    os._exit(0)


if __name__ == "__main__":
    main()
