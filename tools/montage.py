"""Side-by-side montage of PNGs (for comparing renders, e.g. bench/bench_look.py's stills):

.venv/bin/python -m tools.montage OUT.png A.png B.png … [--columns N]      (from the repository root)
"""

import argparse
import os

import bpy
import numpy as np

from tools.blender_script import exit_skipping_teardown


def load(path):
    image = bpy.data.images.load(path, check_existing=False)
    width, height = image.size
    pixels = np.empty(width * height * 4, np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    return pixels.reshape(height, width, 4)[::-1]  # row 0 at the top


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("out")
    parser.add_argument("images", nargs="+")
    parser.add_argument("--columns", type=int, default=4)
    args = parser.parse_args()
    tiles = [load(p) for p in args.images]
    h = max(t.shape[0] for t in tiles)
    w = max(t.shape[1] for t in tiles)
    rows = -(-len(tiles) // args.columns)
    sheet = np.zeros((rows * h, args.columns * w, 4), np.float32)
    sheet[..., 3] = 1
    for n, t in enumerate(tiles):
        r, c = divmod(n, args.columns)
        sheet[r * h : r * h + t.shape[0], c * w : c * w + t.shape[1]] = t
    image = bpy.data.images.new("montage", sheet.shape[1], sheet.shape[0])
    image.pixels.foreach_set(sheet[::-1].ravel())
    image.filepath_raw = os.path.abspath(args.out)
    image.file_format = "PNG"
    image.save()


if __name__ == "__main__":
    main()
    exit_skipping_teardown()
