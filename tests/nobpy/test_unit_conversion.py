"""Scene units ↔ metres (``scene.units``) without Blender: what goes in comes back out where it was."""

import numpy as np
import pytest

from blender_fire_addon.bake import vdb_io
from blender_fire_addon.core import GridSpec
from blender_fire_addon.scene.units import METRES, SceneUnits


def _domain_matrix(rng):
    """A rotated, non-uniformly scaled and moved domain box (no shear)."""
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    m = np.eye(4)
    m[:3, :3] = q * rng.uniform(0.5, 3.0, 3)
    m[:3, 3] = rng.normal(size=3) * 5
    return m


class _Volume:  # what index_to_local reads of a voxelized frame
    def __init__(self, grid):
        self.grid = grid


@pytest.mark.parametrize("metres", [0.001, 0.01, 1.0, 100.0])
def test_a_domain_read_in_metres_is_written_back_in_its_own_local_space(metres):
    """The grid is built in metres from the domain's matrix in metres; the VDB's voxels, placed in the
    domain's local space with that matrix, land where a grid in scene units would put them."""
    rng = np.random.default_rng(3)
    units = SceneUnits(metres)
    m = _domain_matrix(rng)
    in_metres = units.matrix_to_metres(m)
    grid_m = GridSpec.oriented(in_metres, 32)
    grid_u = GridSpec.oriented(m, 32)
    assert grid_m.voxel_size == pytest.approx(grid_u.voxel_size * metres)
    local_m = vdb_io.index_to_local(_Volume(grid_m), in_metres)
    local_u = vdb_io.index_to_local(_Volume(grid_u), m)
    np.testing.assert_allclose(local_m, local_u, atol=1e-9)
    # A world point in scene units, in metres and back.
    point = rng.normal(size=(4, 3))
    np.testing.assert_allclose(units.points_to_scene(units.points_to_metres(point)), point)
    local = np.array([0.3, -0.2, 0.9, 1.0])
    np.testing.assert_allclose((in_metres @ local)[:3], units.points_to_metres((m @ local)[:3]))


def test_lights_come_back_in_scene_units():
    """A light d units from a surface lights it by W / d²: a fire 1/s times larger in units needs 1/s² the
    watts to light its set alike; its size is in units too."""
    units = SceneUnits(0.01)
    assert units.power_to_scene(0.1) == pytest.approx(1000.0)
    assert units.length_to_scene(0.1) == pytest.approx(10.0)
    distance_m, distance_units = 0.2, units.length_to_scene(0.2)
    assert units.power_to_scene(0.1) / distance_units**2 == pytest.approx(0.1 / distance_m**2)
    assert METRES.power_to_scene(0.1) == 0.1 and METRES.to_metres((1.0, 2.0, 3.0)) == (1.0, 2.0, 3.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_a_unit_scale_must_be_a_positive_number(bad):
    with pytest.raises(ValueError, match="metres per unit"):
        SceneUnits(bad)
