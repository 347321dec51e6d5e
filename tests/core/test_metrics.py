"""Figures of a voxelized fire (core/metrics.py) against direct computations on the dense grid."""

import numpy as np
import pytest

from blender_fire_addon.core.density import voxelize
from blender_fire_addon.core.grid import GridSpec
from blender_fire_addon.core.metrics import density_above, flame_top, flame_width, sides_reached, spectral_peak
from tests.support.frames import make_frame, vertical_chain

GRID = GridSpec(0.02, (-0.5, -0.5, -0.2), (0.5, 0.5, 1.0))


def dense_centres(grid):
    ijk = np.stack(np.meshgrid(*[np.arange(n) for n in grid.shape], indexing="ij"), axis=-1)
    return grid.voxel_centres(ijk)


def test_flame_top_width_and_density_above_match_the_dense_grid():
    volume = voxelize(make_frame([vertical_chain(-0.2, 0, 0, 0.6, 6), vertical_chain(0.25, 0.1, 0.1, 0.3, 4)]), GRID)
    dense, centres = volume.to_dense(), dense_centres(GRID)
    flame = dense > 0.1
    assert flame_top(volume) == pytest.approx(centres[flame][:, 2].max())
    assert flame_width(volume) == pytest.approx(np.ptp(centres[flame][:, 0]))
    assert flame_width(volume, axis=1) == pytest.approx(np.ptp(centres[flame][:, 1]))
    for height in (-1.0, 0.2, 0.45, 2.0):
        expected = dense[centres[..., 2] > height].sum(dtype=np.float64) * GRID.voxel_volume
        assert density_above(volume, height) == pytest.approx(expected, rel=1e-6, abs=1e-12)
    assert np.isnan(flame_top(volume, threshold=0.99)) and flame_width(volume, threshold=0.99) == 0.0


def test_spectral_peak_finds_a_sinusoid_in_noise():
    t = np.arange(480) / 24.0
    rng = np.random.default_rng(0)
    series = 5 + np.sin(2 * np.pi * 1.5 * t) + 0.3 * rng.standard_normal(t.size)
    peak, share = spectral_peak(series, 24.0, 1.5)
    assert peak == pytest.approx(1.5, abs=0.05) and share > 0.8
    assert spectral_peak(series, 24.0, 3.0)[1] < 0.1  # none of it near 3 Hz
    noise = rng.standard_normal(t.size)  # white noise: the share is about the band's fraction, 0.75/5.7
    assert spectral_peak(noise, 24.0, 1.5)[1] == pytest.approx(0.75 / 5.7, abs=0.08)
    with pytest.raises(ValueError, match="at least 8 samples"):
        spectral_peak([1.0, 2.0], 24.0, 1.5)


def _dense_sides(dense, threshold=0.1):
    outer = {
        "-X": dense[0],
        "+X": dense[-1],
        "-Y": dense[:, 0],
        "+Y": dense[:, -1],
        "-Z": dense[:, :, 0],
        "+Z": dense[:, :, -1],
    }
    return frozenset(side for side, layer in outer.items() if (layer > threshold).any())


@pytest.mark.parametrize(
    "chains, expected",
    [
        ([vertical_chain(0, 0, 0.0, 0.6, 6)], set()),  # well inside
        ([vertical_chain(0, 0, 0.5, 0.8, 6)], {"+Z"}),  # its tip past the top
        ([vertical_chain(0.49, 0, 0.0, 0.4, 5)], {"+X"}),  # along the +X side
        ([vertical_chain(-0.49, -0.49, -0.3, 0.5, 5)], {"-X", "-Y", "-Z"}),  # through a bottom corner
    ],
)
def test_sides_reached_are_the_sides_whose_outer_voxels_hold_flame(chains, expected):
    volume = voxelize(make_frame(chains), GRID)
    assert sides_reached(volume) == _dense_sides(volume.to_dense()) == frozenset(expected)
