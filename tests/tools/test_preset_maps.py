"""The burning ring's maps shipped in the extension are what tools/make_preset_maps.py makes (so they can be
remade), and they say what the preset needs: a ring of fuel, lit at one point."""

import os
import pathlib
import tempfile

import numpy as np
from PIL import Image

from tools import make_preset_maps

ROOT = pathlib.Path(__file__).resolve().parents[2]

os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_maps_user_"))

MAPS = ROOT / "blender_fire_addon" / "maps"


def _read_png(path):
    """Pixels of a PNG as 8-bit values (Pillow, a dev dependency), row 0 at the top."""
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"))


def test_the_shipped_maps_are_the_scripts_output(tmp_path):
    for made in make_preset_maps.write_maps(tmp_path):
        assert np.array_equal(_read_png(made), _read_png(MAPS / made.name)), "run python -m tools.make_preset_maps"


def test_the_fuel_map_is_a_ring_and_the_propagation_map_lights_it_at_one_point():
    fuel = _read_png(MAPS / make_preset_maps.FUEL_NAME)[:, :, 0] / 255.0
    propagation = _read_png(MAPS / make_preset_maps.PROPAGATION_NAME)[:, :, 0] / 255.0
    size = fuel.shape[0]
    middle = size // 2
    assert fuel[middle, middle] == 0 and fuel[0, 0] == 0  # nothing burns inside or outside the ring
    ring_column = int(size * (0.5 + make_preset_maps.RING_RADIUS))
    assert fuel[middle, ring_column] == 1.0  # the ring does
    on_ring = fuel > 0.5
    first = np.unravel_index(np.argmin(np.where(on_ring, propagation, 2)), fuel.shape)
    last = np.unravel_index(np.argmax(np.where(on_ring, propagation, -1)), fuel.shape)
    assert first[1] > middle and last[1] < middle  # lit on the +U side, last on the -U side
