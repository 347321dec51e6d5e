"""Live preview speed (issues 6 and 30): does it keep up with playback (>= 24 fps)?

Scenes: Quick Fire on a 0.6 m plane (a few hundred glimmers), the Campfire and the Torch preset fires. Each is
shown as chains (Curves) and as a volume (Live Preview › Show: Volume) at Preview Resolutions 48 and 64. For
each, with the preview on, ``scene.frame_set`` runs in a loop with the bpy module — the frame-change handler
does all the preview's work inside it:

* ``play``: frames 1…N in order, nothing cached (the first playback): the preview steps the engine;
* ``replay``: the same frames again, every state cached: restored, not simulated (a volume is made again);
* ``scrub``: random jumps over the played range (seeded): restore, or re-simulate from the nearest state;
* ``change``: a setting edited at a frame (as in the interface: the domain tagged, the depsgraph updated):
  every cached state is stale, the frame is simulated anew (from an empty fire, one fire-life before it);
* ``off``: ``frame_set`` with the preview off: what Blender itself costs per frame.

Per frame, the preview's own time is split into reading the scene, the engine, and what it shows: the Curves,
or the volume (its density and smoke on the preview's grid) and the hand-over to Blender (the .vdb written, the
Volume pointed at it and its grids read back, as the viewport reads them to draw). The viewport's own drawing is
not in it (headless there is none; it depends on the GPU). The machine is shared and has 2 cores: each figure is
the median over ``--repeats`` runs.

    .venv/bin/python bench/bench_preview.py [--frames 240] [--repeats 3] [--shows chains,volume48,volume64]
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


def torch_scene(frames):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.fire.add_preset_fire(preset="TORCH")
    return _domain(frames)


def scenes():
    return [
        ("Quick Fire, 0.6 m plane", plane_scene),
        ("Campfire preset", campfire_scene),
        ("Torch preset", torch_scene),
    ]


def show(domain, shows):
    """Set the preview to show ``shows``: "chains", or "volume" and a Preview Resolution ("volume48")."""
    preview = domain.fire.domain.preview
    if shows == "chains":
        preview.display = "CHAINS"
    else:
        preview.display = "VOLUME"
        preview.resolution = int(shows.removeprefix("volume"))


def read_grids(domain):
    """What the viewport does with a new file before it draws: read the grids' trees."""
    obj = domain.fire.domain.preview.volume_object
    if obj is not None:
        for grid in obj.data.grids:
            grid.load()


def time_frames(scene, frames, domain=None, loads=None):
    """Seconds per ``frame_set``; with ``domain``, each includes reading its preview Volume's grids back (their
    seconds added to ``loads``, a one-item list)."""
    seconds = []
    for frame in frames:
        t0 = time.perf_counter()
        scene.frame_set(frame)
        if domain is not None:
            t1 = time.perf_counter()
            read_grids(domain)
            if loads is not None:
                loads[0] += time.perf_counter() - t1
        seconds.append(time.perf_counter() - t0)
    return seconds


def one_run(build, frames, seed, shows="chains"):
    domain = build(frames)
    show(domain, shows)
    scene = bpy.context.scene
    scene.frame_set(0)
    off = time_frames(scene, range(1, frames + 1))
    scene.frame_set(0)
    domain.fire.domain.preview.enabled = True
    preview = live.preview_of(domain)
    before = dict(preview.seconds)
    loads = [0.0]
    play = time_frames(scene, range(1, frames + 1), domain, loads)
    parts = {k: (preview.seconds[k] - before[k]) / frames for k in before}
    parts["handover"] += loads[0] / frames
    glimmers = len(preview.simulation.sim.glimmers)
    cache = preview.simulation.cache
    cached_frames, cached_mb = len(cache), cache.nbytes / 2**20
    replay = time_frames(scene, range(1, frames + 1), domain)
    rng = random.Random(seed)
    scrub = time_frames(scene, [rng.randint(1, frames) for _ in range(60)], domain)
    change = []
    field = domain.fire.domain.field
    for i in range(5):
        scene.frame_set(frames // 2)
        field.noise_amplitude = 0.8 + 0.05 * (i + 1)
        t0 = time.perf_counter()
        domain.update_tag()
        bpy.context.view_layer.update()
        read_grids(domain)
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
    parser.add_argument("--shows", default="chains,volume48,volume64", help="what the preview shows, in turn")
    args = parser.parse_args()
    blender_fire_addon.register()
    table = []
    try:
        print(f"Blender {bpy.app.version_string}, {args.frames} frames, median of {args.repeats} runs")
        for label, build in scenes():
            for shows in args.shows.split(","):
                runs = [one_run(build, args.frames, seed, shows) for seed in range(args.repeats)]
                m = {key: statistics.median(run[key] for run in runs) for key in runs[0]}
                report(label, shows, m, args.frames)
                table.append((label, shows, m))
        print("\n| scene | shows | play fps | scene | engine | curves | volume | hand-over | replay fps | scrub ms |")
        print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
        for label, shows, m in table:
            ms = {key: m[key] * 1e3 for key in ("play", "replay", "scrub")}
            parts = " | ".join(
                f"{m[f'part_{k}'] * 1e3:.1f}" for k in ("scene", "simulate", "display", "volume", "handover")
            )
            print(
                f"| {label} | {shows} | {1e3 / ms['play']:.0f} | {parts} | {1e3 / ms['replay']:.0f} "
                f"| {ms['scrub']:.1f} |"
            )
    finally:
        blender_fire_addon.unregister()
    os._exit(0)  # bpy 4.5 may hang at exit; everything is unregistered


def report(label, shows, m, frames):
    ms = {key: value * 1e3 for key, value in m.items() if key not in ("glimmers", "cache_frames", "cache_mb")}
    fps = 1.0 / m["play"]
    print(
        f"\n{label}, {shows}: {m['glimmers']:.0f} glimmers at frame {frames}, "
        f"{m['cache_frames']:.0f} frames cached ({m['cache_mb']:.1f} MB)"
    )
    print(
        f"  play   {ms['play']:6.2f} ms/frame  = {fps:6.1f} fps  (all {frames}: "
        f"{frames / m['play_total']:.1f} fps, slowest {ms['play_max']:.1f} ms)  "
        f"{'OK' if fps >= TARGET_FPS else 'BELOW'} {TARGET_FPS:.0f} fps"
    )
    print(
        f"         mean per frame: scene {ms['part_scene']:.2f} ms, engine {ms['part_simulate']:.2f} ms, "
        f"curves {ms['part_display']:.2f} ms, volume {ms['part_volume']:.2f} ms, "
        f"hand-over {ms['part_handover']:.2f} ms; "
        f"frame_set without the preview {ms['off'] * 1e3:.0f} µs"
    )
    print(f"  replay {ms['replay']:6.2f} ms/frame  = {1e3 / ms['replay']:6.1f} fps  (cached states)")
    print(f"  scrub  {ms['scrub']:6.2f} ms/jump (p90 {ms['scrub_p90']:.1f} ms)")
    print(f"  change {ms['change']:6.2f} ms from a setting edited to the preview updated")


if __name__ == "__main__":
    main()
