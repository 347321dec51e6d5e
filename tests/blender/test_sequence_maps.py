"""Image-sequence maps are read by the frame numbers in their file names (issue 28): a gap in the numbering
holds the image before it instead of shifting every later image by one; an empty file is named."""

import os

import bpy
import numpy as np
import pytest

from blender_fire_addon.scene.sources import MapReader
from tests.support.blender_scenes import add_plane, bake, quick_fire


def _grey_sequence(folder, numbers):
    """map_NNNN.png for each number, all of grey level number / 10; the sequence, loaded from the first."""
    for number in numbers:
        image = bpy.data.images.new(f"map {number}", 4, 4, alpha=False)
        image.pixels.foreach_set(np.full(4 * 4 * 4, number / 10.0, np.float32))
        image.filepath_raw = os.path.join(folder, f"map_{number:04d}.png")
        image.file_format = "PNG"
        image.save()
        bpy.data.images.remove(image)
    image = bpy.data.images.load(os.path.join(folder, f"map_{numbers[0]:04d}.png"))
    image.source = "SEQUENCE"
    image.colorspace_settings.name = "Non-Color"
    return image


def _grey(reader, frame):
    reader.read(frame)
    return float(reader.pixels[0][..., 0].mean())


def _number_shown(reader, frame, folder, numbers):
    """Which file's grey the map shows at ``frame``."""
    greys = {}
    for number in numbers:
        image = bpy.data.images.load(os.path.join(folder, f"map_{number:04d}.png"), check_existing=False)
        image.colorspace_settings.name = "Non-Color"
        greys[number] = float(np.asarray(image.pixels[:])[0::4].mean())
        bpy.data.images.remove(image)
    grey = _grey(reader, frame)
    return min(greys, key=lambda n: abs(greys[n] - grey))


def test_a_gap_in_a_sequences_numbering_holds_the_image_before_it(empty_scene, tmp_path):
    plane = add_plane()
    numbers = [1, 2, 4, 5]  # no map_0003.png
    plane.fire.emitter.fuel_image = _grey_sequence(str(tmp_path), numbers)
    plane.fire.emitter.map_frame_start = 1
    reader = MapReader(plane)
    shown = [_number_shown(reader, frame, str(tmp_path), numbers) for frame in range(1, 8)]
    assert shown == [1, 2, 2, 4, 5, 5, 5]
    plane.fire.emitter.map_cyclic = True
    reader = MapReader(plane)
    assert [_number_shown(reader, frame, str(tmp_path), numbers) for frame in (5, 6, 7, 9)] == [5, 1, 2, 4]


def test_an_empty_image_in_a_sequence_is_named(empty_scene, cache_dir, tmp_path):
    plane = add_plane(size=2.0)
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=12, frames=(1, 3))
    plane.fire.emitter.fuel_image = _grey_sequence(str(tmp_path), [1, 2, 3])
    plane.fire.emitter.map_frame_start = 1
    empty = tmp_path / "map_0002.png"
    empty.write_bytes(b"")
    with pytest.raises(RuntimeError, match=rf'The image "{empty}" of the image sequence ".*" is empty \(0 bytes\)'):
        bake(domain)
