"""How saturated flame colours stay under a view transform as they get brighter (issue 23): for each flame hue
(green over red in the scene's linear colour) and radiance, the displayed sRGB, its HSV saturation and hue, and
its relative luminance, under AgX and Filmic.

Why it matters: the look tests (tests/support/flame_look.py) want the fire's pixels to be saturated (median
≥ 0.6), and the hero test (tests/blender/test_hero_look.py) wants each row through the flames to climb from
10 % to 90 % of its peak luminance within a short rim. Under AgX a flame colour stays that saturated only
while it shows at about a third of white's luminance or less; brighter, it turns cream. So a fire whose
pixels mostly sit at its peak luminance (a flat, crisp-edged plateau) is a washed-out one under AgX, and
crisp edges must come with a brightness that is not flat across the fire (or with the bright share small).

    .venv/bin/python bench/bench_view_saturation.py [--radiance 0.5 1 2 4 8] [--green 0.15 0.25 0.35 0.45 0.6]

Runs inside bpy: the colours are written to a float image and saved through the scene's view transform, as
the look tests show their renders (``tests.support.flame_look.displayed``).
"""

import argparse
import os
import pathlib
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

VIEWS = ("AgX", "Filmic")
BLUE_OVER_GREEN = 0.15
"""Blue is this share of green over red squared (b = radiance · g² · 0.15): a flame's blue is tiny, as in the
fire material's colour ramp."""


def displayed_colours(scene, colours, view, scratch):
    """(N, 3) display sRGB values of linear scene ``colours`` (N, 3) as ``view`` shows them."""
    import bpy

    image = bpy.data.images.new("view saturation", len(colours), 1, float_buffer=True)
    rgba = np.ones((len(colours), 4), np.float32)
    rgba[:, :3] = colours
    image.pixels.foreach_set(rgba.ravel())
    scene.view_settings.view_transform = view
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_depth = "8"
    path = pathlib.Path(scratch) / f"{view}.png"
    image.save_render(str(path), scene=scene)
    bpy.data.images.remove(image)
    shown = bpy.data.images.load(str(path), check_existing=False)
    shown.colorspace_settings.name = "Non-Color"  # the file's values as they are
    pixels = np.empty(len(colours) * 4, np.float32)
    shown.pixels.foreach_get(pixels)
    bpy.data.images.remove(shown)
    return pixels.reshape(-1, 4)[:, :3]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--radiance", type=float, nargs="+", default=[0.5, 1.0, 2.0, 4.0, 8.0])
    parser.add_argument("--green", type=float, nargs="+", default=[0.15, 0.25, 0.35, 0.45, 0.6])
    args = parser.parse_args()
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_bench_"))
    import bpy

    from tests.support.flame_look import hsv
    from tests.support.hero_look import luminance

    colours = np.array([(r, r * g, r * g * g * BLUE_OVER_GREEN) for g in args.green for r in args.radiance], np.float32)
    with tempfile.TemporaryDirectory() as scratch:
        for view in VIEWS:
            shown = displayed_colours(bpy.context.scene, colours, view, scratch)
            hue, saturation, _ = hsv(shown.astype(np.float64))
            lum = luminance(shown)
            print(f"{view}: scene linear RGB → display sRGB, saturation, hue°, luminance")
            for c, d, s, h, y in zip(colours, shown, saturation, hue, lum):
                print(f"  {np.round(c, 3)} → {np.round(d, 2)}  sat {s:.2f}  hue {h:3.0f}  lum {y:.2f}")


if __name__ == "__main__":
    main()
    sys.stdout.flush()
    os._exit(0)
