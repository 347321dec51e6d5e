"""Remakes the README's pictures (docs/images/): a Cycles still of each preset fire, an animated campfire and an
animated moving torch.

    .venv/bin/python -m tools.make_pictures        (a few minutes on two cores; the Tempest bake is the slowest)
    .venv/bin/python -m tools.make_pictures --only CAMPFIRE --gif-only    (just the animated campfire)

Run from the repository root.

Every picture is a real bake and render of this project: the preset fire as Add > Fire builds it, baked with
its preset's settings, staged by tools/fire_render.py (floor, camera, night sky; Blender's default view). Stills are
rendered at twice their size and halved, which averages away most of Cycles' noise (and keeps the PNGs small).
"""

import argparse
import os
import pathlib
import tempfile

import numpy as np

from tools.blender_script import add_on_registered, exit_skipping_teardown

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "images"

# (preset, frames to bake, frame shown): each shown when its fire is at its most telling.
PICTURES = (
    ("CAMPFIRE", 48, 48),
    ("CANDLE", 36, 36),
    ("TORCH", 36, 36),
    ("BURNING_RING", 54, 54),  # the fire has run two thirds of the way round the ring
    ("MOVING_TORCH", 73, 30),  # mid-swing, flames trailing (a whole swing baked, for its animation)
    ("TEMPEST", 48, 48),
    ("OVERHANG", 36, 36),
    ("GAS_BURNER", 24, 24),
    ("FIRE_TRAIL", 36, 36),  # the source two thirds of the way across, its trail behind it
    ("PLANKS", 96, 56),  # the first plank charred, the second burning, the third catching
)
STAGING = {"OVERHANG": dict(elevation_degrees=4.0, zoom=0.9), "GAS_BURNER": dict(elevation_degrees=25.0)}
AZIMUTH = {"OVERHANG": 35.0}
"""Cameras other than the stage's: the overhang from low and to one side, to see the flames meet its underside
and curl out round its edge."""
STILL_SIZE, STILL_SAMPLES = (720, 540), 20  # halved to 360 × 270
GIF_SIZE, GIF_SAMPLES, GIF_STEP = (240, 180), 12, 2
ANIMATED = {"CAMPFIRE": (1, 48), "MOVING_TORCH": (1, 72), "PLANKS": (1, 96)}
"""Presets also shown animated, and the frames shown (every GIF_STEP-th): the campfire's first two seconds, one
whole swing of the moving torch (there and back, its flames trailing and puffing), the row of planks' first four
seconds (the fire spreading, jumping and charring)."""


def _bake_preset(key, frames, cache):
    import bpy

    from tools import fire_render

    domain = fire_render.preset_fire(key, frames, cache)
    if bpy.ops.fire.bake(domain=domain.name) != {"FINISHED"}:
        raise RuntimeError(f"the {key} bake failed")
    return domain


def halved(pixels):
    h, w, _ = pixels.shape
    return pixels[: h // 2 * 2, : w // 2 * 2].reshape(h // 2, 2, w // 2, 2, 3).mean(axis=(1, 3))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="PRESET",
        choices=[key for key, _, _ in PICTURES],
        help="remake only these presets' pictures",
    )
    parser.add_argument("--gif-only", action="store_true", help="remake only the animated pictures")
    args = parser.parse_args()
    wanted = [
        p for p in PICTURES if (args.only is None or p[0] in args.only) and (not args.gif_only or p[0] in ANIMATED)
    ]
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_pictures_user_"))
    import bpy

    from tools import fire_render
    from tools.images import read_png, save_png

    OUT.mkdir(parents=True, exist_ok=True)
    with add_on_registered():
        with tempfile.TemporaryDirectory() as scratch:
            scratch = pathlib.Path(scratch)
            for key, frames, shown in wanted:
                domain = _bake_preset(key, frames, scratch / key)
                scene = bpy.context.scene
                fire_render.stage(
                    scene,
                    domain,
                    width=STILL_SIZE[0],
                    height=STILL_SIZE[1],
                    samples=STILL_SAMPLES,
                    **STAGING.get(key, {}),
                )
                if key in AZIMUTH:
                    fire_render.turn_camera(scene.camera, domain, AZIMUTH[key])
                if not args.gif_only:
                    still = fire_render.render_frame(scene, shown, scratch / f"{key}.png")
                    path = OUT / f"{key.lower()}.png"
                    save_png(path, halved(read_png(still)))
                    print(f"wrote {path.relative_to(ROOT)}", flush=True)
                if key in ANIMATED:
                    first, last = ANIMATED[key]
                    scene.render.resolution_x, scene.render.resolution_y = GIF_SIZE
                    scene.cycles.samples = GIF_SAMPLES
                    pngs = [
                        fire_render.render_frame(scene, f, scratch / f"gif_{key}_{f:04d}.png")
                        for f in range(first, last + 1, GIF_STEP)
                    ]
                    gif = fire_render.write_preview_gif(pngs, OUT / f"{key.lower()}.gif", fps=24 // GIF_STEP)
                    print(f"wrote {gif.relative_to(ROOT)}", flush=True)


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
    exit_skipping_teardown()
