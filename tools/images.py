"""Pictures for the dev tools: PNGs saved by Blender's own image saving, GIFs by Pillow (a dev-only dependency,
installed by tools/env.sh, never part of the extension).

Arrays are (H, W, 3) floats in [0, 1] (or uint8), row 0 at the top, as a picture is read.
"""

import numpy as np

GIF_COLOURS = 255
"""Palette entries of the GIF (one more is left free for Pillow's optimizer)."""


def _as_float(rgb):
    img = np.asarray(rgb)
    if img.dtype == np.uint8:
        return img.astype(np.float32) / 255.0
    return np.clip(img.astype(np.float32), 0.0, 1.0)


def save_png(path, rgb):
    """Save an (H, W, 3) array as an 8-bit RGB PNG with Blender's image saving (bpy)."""
    import bpy

    img = _as_float(rgb)
    height, width = img.shape[:2]
    image = bpy.data.images.new("dev picture", width, height, alpha=False, float_buffer=False)
    try:
        image.colorspace_settings.name = "Non-Color"  # the values are stored as they are, no view transform
        rgba = np.ones((height, width, 4), np.float32)
        rgba[:, :, :3] = img[::-1, :, :3]  # Blender's row 0 is the bottom
        image.pixels.foreach_set(rgba.ravel())
        image.filepath_raw = str(path)
        image.file_format = "PNG"
        image.save()
    finally:
        bpy.data.images.remove(image)
    return path


def read_png(path):
    """An (H, W, 3) float array of a PNG (or any image Blender reads), row 0 at the top."""
    import bpy

    image = bpy.data.images.load(str(path), check_existing=False)
    try:
        image.colorspace_settings.name = "Non-Color"
        width, height = image.size
        pixels = np.empty(width * height * 4, np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    return pixels.reshape(height, width, 4)[::-1, :, :3]


def write_gif(path, frames, fps=12):
    """Write frames as a looping GIF with one palette made for all of them (Pillow's median cut over every
    frame): the colours a render has, not a fixed grid of colours, and no palette flicker from frame to
    frame. Floyd–Steinberg dithering smooths the fire's gradients."""
    from PIL import Image

    pictures = [Image.fromarray((_as_float(frame)[:, :, :3] * 255 + 0.5).astype(np.uint8), "RGB") for frame in frames]
    width, height = pictures[0].size
    sheet = Image.new("RGB", (width, height * len(pictures)))
    for index, picture in enumerate(pictures):
        sheet.paste(picture, (0, index * height))
    palette = sheet.quantize(colors=GIF_COLOURS, method=Image.Quantize.MEDIANCUT)
    indexed = [picture.quantize(palette=palette, dither=Image.Dither.FLOYDSTEINBERG) for picture in pictures]
    indexed[0].save(
        path, save_all=True, append_images=indexed[1:], duration=round(1000 / fps), loop=0, optimize=False, disposal=1
    )
    return path
