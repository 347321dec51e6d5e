"""Bake one preset fire and render stills of it with Cycles, to judge its look (and what its obstacles or smoke
do to it): the preset as Add > Fire builds it, staged by tools/fire_render.py (floor, camera, night sky;
Blender's default view).

    .venv/bin/python -m tools.preset_render OVERHANG --frames 36 --shown 24 36
    .venv/bin/python -m tools.preset_render OVERHANG --no-obstacles      # Collision switched off
    .venv/bin/python -m tools.preset_render CAMPFIRE --smoke 0                   # the preset without smoke
    .venv/bin/python -m tools.preset_render CAMPFIRE --embers 40                 # more sparks than the preset's
    .venv/bin/python -m tools.preset_render CANDLE --clip 0.01                   # the cache's Clip at 0.01
    .venv/bin/python -m tools.preset_render OVERHANG --azimuth 90 --cutaway "Rock Face"   # its side, the rock
                                                                                # face cut away

Run from the repository root. Writes out/preset_render/<preset>[_<variant>]_<frame>.png.
"""

import argparse
import os
import pathlib
import tempfile

import numpy as np

from tools.blender_script import add_on_registered, exit_skipping_teardown

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "out" / "preset_render"


def _bake(
    key, frames, cache, *, obstacles=True, smoke=None, embers=None, resolution=None, clip=None, light_emitters=None
):
    import bpy

    from tools import fire_render

    domain = fire_render.preset_fire(key, frames, cache, resolution)
    settings = domain.fire.domain
    if smoke is not None:
        settings.smoke.amount = smoke
    if embers is not None:
        settings.embers.rate = embers
    if clip is not None:
        settings.cache_clip = clip
    if light_emitters is not None:
        settings.lights.light_emitters = light_emitters
    if not obstacles:
        for ob in bpy.context.scene.objects:
            if ob.collision is not None:
                ob.collision.use = False
    if bpy.ops.fire.bake(domain=domain.name) != {"FINISHED"}:
        raise RuntimeError(f"the {key} bake failed")
    return domain


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("preset")
    parser.add_argument("--frames", type=int, default=36, help="frames to bake (default 36)")
    parser.add_argument("--shown", type=int, nargs="+", help="frames to render (default: the last)")
    parser.add_argument("--size", type=int, nargs=2, default=(480, 360))
    parser.add_argument("--samples", type=int, default=24)
    parser.add_argument("--azimuth", type=float, default=0.0, help="camera swung round the fire, degrees")
    parser.add_argument("--elevation", type=float, default=15.0)
    parser.add_argument("--zoom", type=float, default=1.0)
    parser.add_argument("--no-obstacles", action="store_true", help="switch every Collision off")
    parser.add_argument("--smoke", type=float, help="the domain's Smoke amount instead of the preset's")
    parser.add_argument(
        "--embers",
        type=float,
        help="Embers per Second instead of the preset's (the reference fire's: a preset fire k "
        "times its reference sheds 1/√k as many)",
    )
    parser.add_argument("--resolution", type=int, help="the domain's resolution instead of the preset's")
    parser.add_argument("--clip", type=float, help="the cache's Clip instead of the default")
    parser.add_argument(
        "--light-emitters",
        choices=("on", "off"),
        help="whether the lights light the burning objects (Light the Emitters), not as the preset",
    )
    parser.add_argument(
        "--cutaway",
        nargs="+",
        default=[],
        metavar="OBJECT",
        help="objects the camera does not see (they still act on the fire)",
    )
    parser.add_argument("--out", type=pathlib.Path, default=OUT)
    args = parser.parse_args()
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_render_user_"))
    import bpy

    from tools import fire_render

    variant = "".join(
        [
            f"_az{args.azimuth:g}" if args.azimuth else "",
            "_no_obstacles" if args.no_obstacles else "",
            f"_smoke{args.smoke:g}" if args.smoke is not None else "",
            f"_embers{args.embers:g}" if args.embers is not None else "",
            f"_clip{args.clip:g}" if args.clip is not None else "",
            f"_light_emitters_{args.light_emitters}" if args.light_emitters else "",
            "_cutaway" if args.cutaway else "",
        ]
    )
    args.out.mkdir(parents=True, exist_ok=True)
    with add_on_registered():
        with tempfile.TemporaryDirectory() as scratch:
            domain = _bake(
                args.preset,
                args.frames,
                pathlib.Path(scratch),
                obstacles=not args.no_obstacles,
                smoke=args.smoke,
                embers=args.embers,
                resolution=args.resolution,
                clip=args.clip,
                light_emitters=None if args.light_emitters is None else args.light_emitters == "on",
            )
            scene = bpy.context.scene
            camera = fire_render.stage(
                scene,
                domain,
                width=args.size[0],
                height=args.size[1],
                samples=args.samples,
                elevation_degrees=args.elevation,
                zoom=args.zoom,
            )
            if args.azimuth:
                fire_render.turn_camera(camera, domain, args.azimuth)
            for name in args.cutaway:
                scene.objects[name].visible_camera = False
            for frame in args.shown or [args.frames]:
                path = args.out / f"{args.preset.lower()}{variant}_{frame:04d}.png"
                fire_render.render_frame(scene, frame, path)
                print(f"wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}", flush=True)


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
    exit_skipping_teardown()
