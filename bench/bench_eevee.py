"""EEVEE against Cycles on a baked preset fire: seconds per frame and what each picture shows.

A preset fire is baked, put on the render stage (``tools/fire_render.py``: floor, camera, dark world) and
rendered in Cycles (CPU) and in EEVEE (``fire_render.use_eevee``: small volume tiles, slices over the fire's
depth), each twice: the first EEVEE frame compiles its shaders (Mesa's software EGL, headless), the second is
what every further frame costs. PNGs of the last frame go to ``--out``.

    .venv/bin/python bench/bench_eevee.py --out /tmp/eevee
    .venv45/bin/python bench/bench_eevee.py CANDLE --size 320 240 --eevee-samples 16
"""

import argparse
import os
import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_eevee_user_"))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

import blender_fire_addon  # noqa: E402
from tools import fire_render  # noqa: E402


def _render(scene, path):
    scene.render.filepath = str(path)
    started = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    seconds = time.perf_counter() - started
    image = bpy.data.images.load(str(path), check_existing=False)
    pixels = np.empty(image.size[0] * image.size[1] * 4, np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    return seconds, pixels.reshape(-1, 4)[:, :3]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("preset", nargs="?", default="CAMPFIRE")
    parser.add_argument("--frames", type=int, default=24)
    parser.add_argument("--resolution", type=int, default=48)
    parser.add_argument("--size", type=int, nargs=2, default=(320, 240))
    parser.add_argument("--cycles-samples", type=int, default=32)
    parser.add_argument("--eevee-samples", type=int, default=16)
    parser.add_argument("--out", default=tempfile.mkdtemp(prefix="glimmer_eevee_"))
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    blender_fire_addon.register()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    assert bpy.ops.fire.add_preset_fire(preset=args.preset) == {"FINISHED"}
    domain = bpy.context.active_object
    settings = domain.fire.domain
    settings.cache_directory = tempfile.mkdtemp(prefix="glimmer_eevee_cache_")
    settings.resolution = args.resolution
    settings.use_scene_frame_range = False
    settings.frame_start, settings.frame_end = 1, args.frames
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    scene.frame_set(args.frames)
    fire_render.stage(scene, domain, width=args.size[0], height=args.size[1], samples=args.cycles_samples)
    scene.cycles.use_adaptive_sampling = False

    print(f"Blender {bpy.app.version_string}, {args.preset} at {args.size[0]}×{args.size[1]}, {os.cpu_count()} CPUs")
    for engine in ("CYCLES", fire_render.EEVEE_ENGINE):
        if engine != "CYCLES":
            fire_render.use_eevee(scene, domain, samples=args.eevee_samples)
        times = []
        for _attempt in range(2):
            seconds, pixels = _render(scene, out / f"{args.preset.lower()}_{engine.lower()}.png")
            times.append(seconds)
        samples = args.cycles_samples if engine == "CYCLES" else args.eevee_samples
        print(
            f"  {engine:20s} {samples:3d} samples: first frame {times[0]:5.1f} s, next {times[1]:5.1f} s; "
            f"mean pixel {pixels.mean():.3f}"
        )
    print(f"  pictures in {out}")
    blender_fire_addon.unregister()


if __name__ == "__main__":
    main()
