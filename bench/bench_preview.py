"""Live preview speed (issue 6): does it keep up with playback (>= 24 fps)?

Scenes: Quick Fire on a 0.6 m plane (a few hundred glimmers), and the Campfire preset fire when the
extension has it. For each, with the preview on, ``scene.frame_set`` runs in a loop with the bpy module —
the frame-change handler does all the preview's work inside it:

* ``play``: frames 1…N in order, nothing cached (the first playback): the preview steps the engine;
* ``replay``: the same frames again, every state cached: restored, not simulated;
* ``scrub``: random jumps over the played range (seeded): restore, or re-simulate from the nearest state;
* ``change``: a setting edited at a frame (as in the interface: the domain tagged, the depsgraph updated):
  every cached state is stale, the frame is simulated anew (from an empty fire, one fire-life before it);
* ``off``: ``frame_set`` with the preview off: what Blender itself costs per frame.

Per frame, the preview's own time is split into reading the scene, the engine, and writing the Curves.
The machine is shared and has 2 cores: each figure is the median over ``--repeats`` runs.

    .venv/bin/python bench/bench_preview.py [--frames 240] [--repeats 3]
"""

import argparse
import os
import pathlib
import random
import statistics
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_bench_user_"))

import bpy  # noqa: E402

import blender_fire_addon  # noqa: E402
from blender_fire_addon.preview import live  # noqa: E402

TARGET_FPS = 24.0


def plane_scene(frames):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.mesh.primitive_plane_add(size=0.6)
    bpy.ops.fire.quick_fire()
    return _domain(frames)


def campfire_scene(frames):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.fire.add_preset_fire(preset="CAMPFIRE")
    return _domain(frames)


def _domain(frames):
    domain = next(ob for ob in bpy.context.scene.objects if ob.type == "VOLUME" and ob.fire.role == "DOMAIN")
    settings = domain.fire.domain
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = 1, frames
    return domain


def scenes():
    found = [("Quick Fire, 0.6 m plane", plane_scene)]
    if hasattr(bpy.ops.fire, "add_preset_fire"):
        try:
            bpy.ops.fire.add_preset_fire.get_rna_type()
            found.append(("Campfire preset", campfire_scene))
        except KeyError:
            pass
    return found


def time_frames(scene, frames):
    seconds = []
    for frame in frames:
        t0 = time.perf_counter()
        scene.frame_set(frame)
        seconds.append(time.perf_counter() - t0)
    return seconds


def one_run(build, frames, seed):
    domain = build(frames)
    scene = bpy.context.scene
    scene.frame_set(0)
    off = time_frames(scene, range(1, frames + 1))
    scene.frame_set(0)
    domain.fire.domain.preview.enabled = True
    preview = live.preview_of(domain)
    before = dict(preview.seconds)
    play = time_frames(scene, range(1, frames + 1))
    parts = {k: (preview.seconds[k] - before[k]) / frames for k in before}
    glimmers = len(preview.simulation.sim.glimmers)
    cache = preview.simulation.cache
    cached_frames, cached_mb = len(cache), cache.nbytes / 2**20
    replay = time_frames(scene, range(1, frames + 1))
    rng = random.Random(seed)
    scrub = time_frames(scene, [rng.randint(1, frames) for _ in range(60)])
    change = []
    field = domain.fire.domain.field
    for i in range(5):
        scene.frame_set(frames // 2)
        field.noise_amplitude = 0.8 + 0.05 * (i + 1)
        t0 = time.perf_counter()
        domain.update_tag()
        bpy.context.view_layer.update()
        change.append(time.perf_counter() - t0)
    result = {
        "glimmers": glimmers,
        "off": statistics.median(off),
        "play": statistics.median(play),
        "play_total": sum(play),
        "play_max": max(play),
        "replay": statistics.median(replay),
        "scrub": statistics.median(scrub),
        "scrub_p90": sorted(scrub)[int(0.9 * len(scrub))],
        "change": statistics.median(change),
        "cache_frames": cached_frames,
        "cache_mb": cached_mb,
        **{f"part_{k}": v for k, v in parts.items()},
    }
    domain.fire.domain.preview.enabled = False
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=240)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    blender_fire_addon.register()
    try:
        print(f"Blender {bpy.app.version_string}, {args.frames} frames, median of {args.repeats} runs")
        for label, build in scenes():
            runs = [one_run(build, args.frames, seed) for seed in range(args.repeats)]
            m = {key: statistics.median(run[key] for run in runs) for key in runs[0]}
            ms = {key: value * 1e3 for key, value in m.items() if key not in ("glimmers", "cache_frames", "cache_mb")}
            fps = 1.0 / m["play"]
            print(
                f"\n{label}: {m['glimmers']:.0f} glimmers at frame {args.frames}, "
                f"{m['cache_frames']:.0f} frames cached ({m['cache_mb']:.1f} MB)"
            )
            print(
                f"  play   {ms['play']:6.2f} ms/frame  = {fps:6.1f} fps  (all {args.frames}: "
                f"{args.frames / m['play_total']:.1f} fps, slowest {ms['play_max']:.1f} ms)  "
                f"{'OK' if fps >= TARGET_FPS else 'BELOW'} {TARGET_FPS:.0f} fps"
            )
            print(
                f"         mean per frame: scene {ms['part_scene']:.2f} ms, engine {ms['part_simulate']:.2f} ms, "
                f"curves {ms['part_display']:.2f} ms; frame_set without the preview {ms['off'] * 1e3:.0f} µs"
            )
            print(f"  replay {ms['replay']:6.2f} ms/frame  = {1e3 / ms['replay']:6.1f} fps  (cached states)")
            print(f"  scrub  {ms['scrub']:6.2f} ms/jump (p90 {ms['scrub_p90']:.1f} ms)")
            print(f"  change {ms['change']:6.2f} ms from a setting edited to the preview updated")
    finally:
        blender_fire_addon.unregister()
    os._exit(0)  # bpy 4.5 may hang at exit; everything is unregistered


if __name__ == "__main__":
    main()
