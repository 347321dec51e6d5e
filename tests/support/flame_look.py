"""Whether a render reads as flame, shared by the Cycles and EEVEE look tests: renders kept linear, shown
through a view transform, and the hue, saturation and brightness of the fire's pixels judged."""

import math
import os

import bpy
import numpy as np


def hsv(rgb):
    """Hue in degrees (−180, 180], red at 0; saturation and value in [0, 1]."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    top, bottom = rgb.max(axis=-1), rgb.min(axis=-1)
    spread = np.maximum(top - bottom, 1e-9)
    hue = np.where(top == r, ((g - b) / spread) % 6, np.where(top == g, (b - r) / spread + 2, (r - g) / spread + 4))
    hue = hue * 60.0
    saturation = np.where(top > 0, (top - bottom) / np.maximum(top, 1e-9), 0.0)
    return np.where(hue > 180, hue - 360, hue), saturation, top


def render_linear(scene, path):
    """Render the current frame; the linear scene-referred image as an EXR at ``path``."""
    settings = scene.render.image_settings
    settings.file_format = "OPEN_EXR"
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return path


def displayed(scene, exr_path, view):
    """(rows, columns, 3) display sRGB values of a linear EXR as ``view`` shows it (row 0 at the bottom)."""
    scene.view_settings.view_transform = view
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_depth = "8"
    png = exr_path.with_name(f"{exr_path.stem}_{view}.png")
    image = bpy.data.images.load(str(exr_path), check_existing=False)
    image.save_render(str(png), scene=scene)
    bpy.data.images.remove(image)
    shown = bpy.data.images.load(str(png), check_existing=False)
    shown.colorspace_settings.name = "Non-Color"  # the file's values as they are, not linearised
    width, height = shown.size
    pixels = np.empty(width * height * 4, np.float32)
    shown.pixels.foreach_get(pixels)
    bpy.data.images.remove(shown)
    return pixels.reshape(height, width, 4)[:, :, :3]


def fire_alone(scene):
    """Show only the fire's volume: meshes hidden from the camera, black world."""
    for ob in scene.objects:
        if ob.type == "MESH":
            ob.visible_camera = False
    scene.world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0


def flame_report(pixels, mask):
    hue, saturation, value = (a[mask] for a in hsv(pixels))
    if "FIRE_LOOK_REPORT" in os.environ:
        print(np.histogram(hue, bins=[-180, -160, -30, -10, 0, 10, 20, 25, 30, 40, 50, 65, 180]))
    bright = value > 0.8
    warm = (hue >= -10) & (hue <= 65)
    blue = (hue < -10) & (hue >= -160)  # a candle's blue base, and its violet edge to the red (200°–350°)
    return {
        "count": int(mask.sum()),
        "flame_hue": float(np.mean(warm)),
        "blue": float(np.mean(blue)),
        "median_saturation": float(np.median(saturation)),
        "burnt_white": float(np.mean((saturation < 0.15) & (value > 0.9))),
        "salmon": float(np.mean(bright & (hue < 25) & (saturation < 0.75))),
        "bright": float(np.mean(bright)),
        "bright_hue": float(np.median(hue[bright])) if bright.any() else math.nan,
        "red": float(np.mean(warm & (hue < 20))),
        "orange_yellow": float(np.mean(warm & (hue >= 25))),
    }


def glow_report(pixels, mask):
    hue, saturation, value = (a[mask] for a in hsv(pixels))
    return {
        "count": int(mask.sum()),
        "flame_hue": float(np.mean((hue >= -10) & (hue <= 60))),
        "salmon": float(np.mean((value > 0.75) & (hue < 25) & (saturation < 0.7))),
    }


def assert_reads_as_flame(report, what, candle=False):
    """A candle may show its blue base (and violet where it meets the red edge), and its small flame is
    mostly its yellow-white core, so less saturated."""
    assert report["count"] >= 40, f"{what}: only {report['count']} fire pixels"
    blue_allowed = 0.3 if candle else 0.0
    assert report["flame_hue"] + min(report["blue"], blue_allowed) >= 0.95, f"{what}: hues off flame {report}"
    assert report["median_saturation"] >= (0.25 if candle else 0.6), f"{what}: washed out {report}"
    assert report["burnt_white"] <= 0.03, f"{what}: burnt-white {report}"
    assert report["salmon"] <= 0.03, f"{what}: salmon-pink {report}"
    assert report["red"] >= 0.05, f"{what}: no red edges {report}"
    assert report["orange_yellow"] >= 0.05, f"{what}: no orange-yellow body or core {report}"
    if report["bright"] >= 0.02:  # bright cores are yellow-white, not pink-white
        assert report["bright_hue"] >= 28, f"{what}: bright core not yellow {report}"
