"""Fuel and propagation maps read from Blender: images through the UV map (an image sequence frame by frame),
3D textures and gradients over a volume emitter's local bounds, as numpy arrays for the engine."""

import bisect
import os
import re

import bpy
import numpy as np

from .problems import FireProblem

VOLUME_MAP_RESOLUTION = 24
"""Cells per side of the grid a 3D texture map is sampled on (over the emitter's local bounds)."""

GRADIENT_AXES = {
    "POS_X": (0, 1),
    "POS_Y": (1, 1),
    "POS_Z": (2, 1),
    "NEG_X": (0, -1),
    "NEG_Y": (1, -1),
    "NEG_Z": (2, -1),
}


def image_pixels(image) -> np.ndarray:
    """The image as a (rows, columns, channels) float32 array, row 0 at the bottom (as UV v = 0). For an image
    sequence, see ``sequence_pixels``."""
    width, height = image.size
    channels = image.channels
    buffer = np.empty(width * height * channels, np.float32)
    image.pixels.foreach_get(buffer)
    return buffer.reshape(height, width, channels)


def sequence_numbered(image) -> dict:
    """{frame number: file} of an image sequence: the files beside its file named like it but for the frame
    number (the last run of digits in the name), in number order."""
    path = bpy.path.abspath(image.filepath, library=image.library)
    folder, name = os.path.split(os.path.normpath(path))
    stem, extension = os.path.splitext(name)
    match = re.fullmatch(r"(.*?)(\d+)", stem)
    if match is None or not os.path.isdir(folder):
        return {0: path} if os.path.isfile(path) else {}
    pattern = re.compile(re.escape(match.group(1)) + r"(\d+)" + re.escape(extension))
    numbered = {int(m.group(1)): f for f in os.listdir(folder) if (m := pattern.fullmatch(f))}
    return {number: os.path.join(folder, numbered[number]) for number in sorted(numbered)}


def sequence_files(image) -> list:
    """The files of an image sequence in frame order (``sequence_numbered``)."""
    return list(sequence_numbered(image).values())


def sequence_file(numbered: dict, frame: int, frame_start: int, cyclic: bool) -> str:
    """The file of a sequence (``sequence_numbered``) that shows at scene ``frame``: its first number at
    ``frame_start``, then one number a frame, by the numbers in the names (a gap in them is not skipped over:
    a missing number holds the image before it); before the start the first, after the end the last (or round
    again over first…last, ``cyclic``)."""
    numbers = list(numbered)
    first, last = numbers[0], numbers[-1]
    wanted = first + frame - frame_start
    if cyclic:
        wanted = first + (wanted - first) % (last - first + 1)
    wanted = min(max(wanted, first), last)
    return numbered[numbers[bisect.bisect_right(numbers, wanted) - 1]]


def sequence_pixels(image, path) -> np.ndarray:
    """One image of a sequence, read as Blender reads ``image`` (its colour space), as ``image_pixels``.
    Raises FireProblem naming the file when it is empty or Blender cannot read it."""
    if os.path.getsize(path) == 0:
        raise FireProblem(f'The image "{path}" of the image sequence "{image.name}" is empty (0 bytes)')
    try:
        frame_image = bpy.data.images.load(path, check_existing=False)
    except RuntimeError as exc:
        raise FireProblem(f'The image "{path}" of the image sequence "{image.name}" cannot be read: {exc}') from None
    try:
        if frame_image.size[0] == 0 or frame_image.size[1] == 0 or frame_image.channels == 0:
            raise FireProblem(f'The image "{path}" of the image sequence "{image.name}" cannot be read (no pixels)')
        frame_image.colorspace_settings.name = image.colorspace_settings.name
        return image_pixels(frame_image)
    finally:
        bpy.data.images.remove(frame_image)


def local_grid_points(box_min, box_max, resolution: int) -> np.ndarray:
    """Cell centres (n, n, n, 3) of a resolution³ grid over a box, indexed [i, j, k] along x, y, z."""
    axes = [box_min[a] + (np.arange(resolution) + 0.5) / resolution * (box_max[a] - box_min[a]) for a in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)


def texture_volume(texture, box_min, box_max, resolution: int) -> np.ndarray:
    """A Blender texture sampled at the cell centres of a grid over the local box (its intensity).

    Texture coordinates are the box mapped to [-1, 1]³, as a texture on an object's generated
    coordinates, so the pattern stretches with the object.
    """
    points = local_grid_points(box_min, box_max, resolution).reshape(-1, 3)
    centre = (np.asarray(box_max) + np.asarray(box_min)) / 2
    half = np.maximum((np.asarray(box_max) - np.asarray(box_min)) / 2, 1e-12)
    coords = (points - centre) / half
    values = np.fromiter((texture.evaluate(tuple(p))[3] for p in coords), np.float64, len(coords))
    return values.reshape(resolution, resolution, resolution)


def gradient_volume(axis: str, resolution: int) -> np.ndarray:
    """0 → 1 along one local axis of the box (the paper's Figure 3 propagation map)."""
    index, sign = GRADIENT_AXES[axis]
    ramp = (np.arange(resolution) + 0.5) / resolution
    if sign < 0:
        ramp = ramp[::-1]
    shape = [1, 1, 1]
    shape[index] = resolution
    return np.broadcast_to(ramp.reshape(shape), (resolution,) * 3).copy()


def local_bounds(obj):
    """The object's local bounding box (of its evaluated geometry), as (min, max)."""
    corners = np.array([tuple(corner) for corner in obj.bound_box], np.float64)
    return corners.min(axis=0), corners.max(axis=0)


def volume_map_values(emitter, kind: str, lo, hi, resolution: int = VOLUME_MAP_RESOLUTION):
    """A volume emitter's fuel (``kind`` "FUEL") or propagation ("PROPAGATION") map sampled on a
    ``resolution``³ grid over the local box ``lo``–``hi``, or None when the emitter has no such map."""
    if kind == "FUEL":
        return None if emitter.fuel_texture is None else texture_volume(emitter.fuel_texture, lo, hi, resolution)
    if emitter.propagation_mode == "GRADIENT":
        return gradient_volume(emitter.propagation_axis, resolution)
    if emitter.propagation_mode == "TEXTURE" and emitter.propagation_texture is not None:
        return texture_volume(emitter.propagation_texture, lo, hi, resolution)
    return None


def volume_emitter_map(obj, kind: str, resolution: int = VOLUME_MAP_RESOLUTION):
    """A volume emitter's 3D fuel or propagation map as the bake samples it (over the object's local bounds):
    (cell centres in world space (n³, 3), values (n³,)), or None when it has no such map. Propagation values
    are 0 where the fire starts and 1 after its propagation time."""
    lo, hi = local_bounds(obj)
    if np.any(hi - lo <= 0):
        return None
    values = volume_map_values(obj.fire.emitter, kind, lo, hi, resolution)
    if values is None:
        return None
    local = local_grid_points(lo, hi, resolution).reshape(-1, 3)
    matrix = np.array(obj.matrix_world, np.float64)
    return local @ matrix[:3, :3].T + matrix[:3, 3], np.asarray(values, np.float64).reshape(-1)
