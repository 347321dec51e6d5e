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


def test_the_split_breaks_the_tips_into_licks_and_leaves_the_base_whole():
    """The split is 1 at the base; across the tip it falls near 0 between licks and rises above 1.5 on them,
    1 on average."""
    wavelength = 0.2
    size = flame_detail.SPLIT_SIZE * wavelength
    x, y = np.meshgrid(np.linspace(0, 8 * size, 161)[:-1], np.linspace(0, 8 * size, 161)[:-1])
    offset = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    phases = flame_detail.glimmer_phases(np.zeros((1, 3)), [wavelength], [1.0], 0.0, 0.08)[0]
    rows = [np.full(x.size, p) for p in phases]

    def split(along):
        return flame_detail.split(offset, np.full(x.size, along), np.full(x.size, wavelength), rows, 1.0)

    np.testing.assert_allclose(split(0.0), 1.0)
    tip = split(1.0)
    assert tip.min() < 0.1 and tip.max() > 1.5
    assert abs(tip.mean() - 1.0) < 0.05


def test_a_laminar_flame_does_not_split_and_a_seen_from_the_front_split_cuts_through_the_fire():
    """A candle's glimmers (6 mm detail wavelength) are left whole; a campfire's, seen along y (the hero
    framing's view), show gaps that run through the fire's whole depth: the split's projection along y
    falls near 0 between the licks."""
    size = flame_detail.SPLIT_SIZE * 0.15
    x, y = np.meshgrid(np.linspace(0, 4 * size, 81)[:-1], np.linspace(0, 4 * size, 81)[:-1])  # rows: y
    point = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    for wavelength, whole in ((0.006, True), (0.15, False)):
        phases = flame_detail.glimmer_phases(np.zeros((1, 3)), [wavelength], [1.0], 0.0, 0.08)[0]
        rows = [np.full(x.size, p) for p in phases]
        tip = flame_detail.split(point, np.ones(x.size), np.full(x.size, wavelength), rows, 1.0)
        if whole:
            np.testing.assert_array_equal(tip, 1.0)
        else:
            through = tip.reshape(x.shape).mean(axis=0)  # along y, per column x
            assert through.min() < 1.0 - 0.8 * flame_detail.SPLIT and through.max() > 1.0 + 0.8 * flame_detail.SPLIT


def test_the_split_s_peaked_waves_keep_their_mean_and_make_denser_licks_and_wider_empty_gaps():
    """The waves' peaked shape w = c + s h (flame_detail.split_shape) has the plain cosine's mean (0) and its
    empty middle of the gaps (w(−1) = −1), never falls below −1, and is plain for n = 1; peaked, more of the
    period is nearly empty and the licks' middle is denser; young gas is peaked, old gas plain."""
    c = np.cos(np.linspace(0.0, 2.0 * np.pi, 4001)[:-1])

    def shape(n, s=1.0):
        h4, h3, h2, h1, h0 = flame_detail.split_shape(n)
        return c + s * ((((h4 * c + h3) * c + h2) * c + h1) * c + h0)

    assert flame_detail.split_shape(1) == (0.0, 0.0, 0.0, 0.0, 0.0)
    for n in (2, 3, 4):
        w = shape(n)
        assert abs(w.mean()) < 1e-9 and w.min() >= -1.0 - 1e-12 and abs(w.min() + 1.0) < 1e-9
        assert w.max() > 1.5 and (w < -0.8).mean() > (c < -0.8).mean() + 0.05
    peak = flame_detail.split_peak(np.array([0.0, flame_detail.SPLIT_PEAK_OLD[1], 1.0]))
    np.testing.assert_allclose(peak, [flame_detail.SPLIT_PEAK, 0.0, 0.0])
