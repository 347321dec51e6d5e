"""The size a bake burned at, as its marker records it, and the size it is shown at in a scene of another unit
scale or on a domain of another size (bake/baked_size.py), without Blender."""

import numpy as np
import pytest

from blender_fire_addon.bake import baked_size
from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake.baked_size import BakedSize


def _domain(metres_per_unit, half_sizes=(1.5, 1.0, 2.0), location=(3.0, -1.0, 0.5), angle=0.4):
    """A domain's world matrix in metres (SceneUnits.matrix_to_metres): rotated about z, scaled, moved."""
    c, s = np.cos(angle), np.sin(angle)
    m = np.eye(4)
    m[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.diag(half_sizes)
    m[:3, 3] = location
    m[:3] *= metres_per_unit
    return m


def test_the_marker_records_the_size_a_bake_burned_at(tmp_path):
    size = baked_size.record(0.01, _domain(0.01), 0.7)
    folder, _ = bake_folder.new_bake_folder(str(tmp_path), "Fire", (1, 24), fingerprint="abc", size=size)
    marker = bake_folder.read_marker(folder)
    assert marker["metres_per_unit"] == 0.01 and marker["fire_scale"] == 0.7
    baked = BakedSize.of_marker(marker)
    np.testing.assert_array_equal(baked.domain_matrix, _domain(0.01))
    farm = str(tmp_path / "farm")
    bake_folder.claim_output_folder(farm, "Fire", 1, "f1", size=size)
    bake_folder.claim_output_folder(farm, "Fire", 1, "f1", size=size)  # another part of the same bake
    assert BakedSize.of_marker(bake_folder.read_marker(farm)).fire_scale == 0.7


@pytest.mark.parametrize(
    "marker",
    [
        {},
        {**baked_size.record(1.0, _domain(1.0), 1.0), "fire_scale": None},
        {"metres_per_unit": "1", "domain_matrix": [[1, 0], [0, 1]], "fire_scale": -2.0},
        {"metres_per_unit": float("nan"), "domain_matrix": np.zeros((4, 4)).tolist(), "fire_scale": True},
    ],
)
def test_a_marker_without_a_usable_size_records_none(marker):
    assert BakedSize.of_marker(marker) is None


def test_a_bake_keeps_the_size_in_metres_it_burned_at():
    baked = BakedSize.of_marker(baked_size.record(1.0, _domain(1.0), 1.0))
    assert baked.shown_scale(_domain(1.0)) == 1.0  # where it was baked
    assert baked.shown_scale(_domain(1.0, location=(9, 9, 9), angle=2.0)) == 1.0  # moved and turned: same size
    # The unit scale changed, the domain kept its units: the files' size would be 100 times too small in metres.
    assert baked.shown_scale(_domain(0.01)) == pytest.approx(100.0, rel=1e-12)
    assert baked.shown_scale(_domain(4.0)) == pytest.approx(0.25, rel=1e-12)
    # Brought into a centimetre scene and scaled there to the same size in metres: its files' size is right.
    assert baked.shown_scale(_domain(0.01, half_sizes=(150.0, 100.0, 200.0))) == pytest.approx(1.0, abs=1e-12)
    # The domain's volume in m³ then over now, cube root: one factor on every axis.
    assert baked.shown_scale(_domain(1.0, half_sizes=(3.0, 1.0, 2.0))) == pytest.approx(0.5 ** (1 / 3))


def test_the_lights_stand_where_they_light_the_shown_fire():
    then = _domain(1.0)
    baked = BakedSize.of_marker(baked_size.record(1.0, then, 1.0))
    local = np.array([[0.1, -0.2, 0.3], [0.5, 0.5, -0.9]])  # in the domain's space, as the files are
    positions = local @ then[:3, :3].T + then[:3, 3]  # world metres, as the light table has them
    np.testing.assert_array_equal(baked.light_positions(positions, then, 1.0), positions)  # nothing changed
    for now in (_domain(0.01), _domain(2.0, location=(0, 4, 1), angle=-1.0)):
        scale = baked.shown_scale(now)
        expected = (local * scale) @ now[:3, :3].T + now[:3, 3]  # the files' point, shown `scale` times as large
        np.testing.assert_allclose(baked.light_positions(positions, now, scale), expected, rtol=1e-12, atol=1e-12)
        # In metres the lights keep their distances: the fire's size it burned at.
        moved = baked.light_positions(positions, now, scale)
        assert np.linalg.norm(moved[1] - moved[0]) == pytest.approx(np.linalg.norm(positions[1] - positions[0]))
    frames = np.stack([positions, positions + 0.01])  # (F, L, 3), as the display hands them
    assert baked.light_positions(frames, _domain(0.5), 2.0).shape == (2, 2, 3)
