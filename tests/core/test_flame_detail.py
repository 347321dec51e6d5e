"""The detail inside each glimmer (core/flame_detail.py): exact against the reference, the fire's total kept,
more octaves on a finer grid, and continuous in time (no popping)."""

from dataclasses import replace

import numpy as np
import pytest

from blender_fire_addon.core import flame_detail
from blender_fire_addon.core.density import DensitySettings, voxelize
from blender_fire_addon.core.grid import GridSpec
from tests.support.frames import simulated_sphere_frame
from tests.support.references import brute_force_fields

DETAILED = DensitySettings(thickness=0.05, detail=0.9, detail_size=2.0)


@pytest.fixture(scope="module")
def frame():
    return simulated_sphere_frame(seed=5, steps=30)


GRID = GridSpec(0.02, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))


def test_voxelize_with_detail_matches_the_brute_force_reference(frame):
    volume = voxelize(frame, GRID, DETAILED)
    reference = brute_force_fields(frame, GRID, DETAILED)
    for name in ("density", "flame"):
        np.testing.assert_allclose(volume.to_dense(name), reference[name], rtol=1e-5, atol=2e-6)
    plain = voxelize(frame, GRID, replace(DETAILED, detail=0.0))
    changed = np.abs(volume.to_dense("flame") - plain.to_dense("flame"))
    assert changed.max() > 0.2, "the detail changes nothing"


def test_the_detail_keeps_the_fires_total_density(frame):
    plain = voxelize(frame, GRID, replace(DETAILED, detail=0.0)).total_density()
    detailed = voxelize(frame, GRID, DETAILED).total_density()
    assert abs(detailed / plain - 1) < 0.03


def test_a_finer_grid_resolves_more_octaves_and_keeps_the_coarse_ones():
    coarse = flame_detail.octave_weights(np.array([0.2]), 0.025)[:, 0]
    fine = flame_detail.octave_weights(np.array([0.2]), 0.0125)[:, 0]
    assert np.count_nonzero(fine) > np.count_nonzero(coarse)
    resolved = coarse == 0.5 ** np.arange(flame_detail.OCTAVES)
    assert resolved[0] and np.array_equal(fine[resolved], coarse[resolved])


def test_the_detail_moves_on_continuously_in_time(frame):
    """A frame's glimmers at a time a hundredth of a second later change less than a tenth as much as a
    second later: the pattern climbs smoothly, it does not jump."""
    flame = voxelize(frame, GRID, DETAILED).to_dense("flame")
    soon = voxelize(replace(frame, time=frame.time + 0.01), GRID, DETAILED).to_dense("flame")
    later = voxelize(replace(frame, time=frame.time + 1.0), GRID, DETAILED).to_dense("flame")
    assert np.abs(soon - flame).mean() < 0.1 * np.abs(later - flame).mean()
