"""The noise's one-gather corner table and once-made block bounds give the integers and values of the
two-gather formula they replaced, bit for bit (issue 29: the simulation step's turbulence, cut)."""

import numpy as np
import pytest

from blender_fire_addon.core import noise as noise_module
from blender_fire_addon.core.noise import _CHANNEL_OFFSETS, _TABLE_CORNERS, PERIOD_CELLS, PerlinNoise


def _two_gather_corners(noise, cell, offsets):
    """The corner formula as two gathers of the permutation table (the form the table stands for)."""
    lattice = (cell[:, None, :] + offsets.T[:, :, None]) & 255
    ix, iy, iz = lattice
    perm = noise.perm
    a = perm[np.stack([ix, ix + 1])]
    a += iy
    b = perm[np.stack([a, a + 1], axis=1)]
    b += iz + _TABLE_CORNERS
    return np.stack([b, b + 1], axis=2)


def _blocks_reference(coords, octaves, period_centre):
    shift = np.arange(octaves, dtype=np.int32)
    centre = np.round(np.asarray(period_centre, dtype=np.float64)).astype(np.int32)[:, None]
    start = (centre - PERIOD_CELLS // 2) << shift
    length = np.int32(PERIOD_CELLS) << shift
    by_octave = coords.reshape(3, octaves, -1)
    inside = (by_octave >= start[:, :, None]) & (by_octave < (start + length - 1)[:, :, None])
    if inside.all():
        return None
    n = by_octave.shape[2]
    return np.repeat(start, n, axis=1), np.repeat(noise_module._PERIOD_BITS + shift, n)


@pytest.mark.parametrize("seed", [0, 7, 123456])
def test_corner_table_gives_the_two_gather_indices(seed):
    noise = PerlinNoise(seed)
    rng = np.random.default_rng(seed)
    # Every cell of a period on each axis, its edges, negatives and far cells.
    cells = np.concatenate(
        [np.arange(-300, 600), rng.integers(-(2**20), 2**20, 4000), [255, 256, -1, -256, -257]]
    ).astype(np.int32)
    cell = np.stack([rng.permutation(cells), rng.permutation(cells), cells])
    for channels in (1, 3, 4):
        offsets = _CHANNEL_OFFSETS[:channels]
        got = noise._table_corners(cell, offsets)
        want = _two_gather_corners(noise, cell, offsets)
        assert got.dtype == want.dtype and got.shape == want.shape
        assert np.array_equal(got, want)


@pytest.mark.parametrize("octaves", [1, 3])
@pytest.mark.parametrize("centre", [(0, 0, 0), (101.37, -57.13, 211.71)])
def test_block_bounds_give_the_blocks_made_each_call(octaves, centre):
    rng = np.random.default_rng(octaves)
    for spread in (10.0, 200.0, 5000.0):  # all inside block 0, some outside, most outside
        coords = (rng.standard_normal((3, octaves * 500)) * spread).astype(np.float32)
        coords[:, 7] = np.nan if spread == 5000.0 else coords[:, 7]
        got, want = noise_module._blocks_beyond_0(coords, octaves, centre), _blocks_reference(coords, octaves, centre)
        if want is None:
            assert got is None
        else:
            assert got is not None
            assert all(g.dtype == w.dtype and np.array_equal(g, w) for g, w in zip(got, want))
    assert noise_module._blocks_beyond_0(np.zeros((3, 0), np.float32), octaves, centre) is None


def test_turbulence_is_the_two_gather_noise_bit_for_bit(monkeypatch):
    """Whole turbulence values through both forms, inside block 0 and beyond it."""
    noise = PerlinNoise(3)
    rng = np.random.default_rng(1)
    points = np.concatenate([rng.uniform(-2, 2, (400, 3)), rng.uniform(-200, 200, (400, 3))])
    got = noise_module.turbulence(noise, points, 1.7, 0.9, 0.25, 1.5, 3)
    monkeypatch.setattr(PerlinNoise, "_table_corners", _two_gather_corners)
    monkeypatch.setattr(noise_module, "_blocks_beyond_0", _blocks_reference)
    want = noise_module.turbulence(noise, points, 1.7, 0.9, 0.25, 1.5, 3)
    assert np.array_equal(got.view(np.uint64), want.view(np.uint64))
