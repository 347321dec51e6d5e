"""The compiled kernel on two threads (``voxelize_slabs(kernel_threads=2)``, a bake's last frame): the slab's
pairs cut at a chunk boundary, the cut tile's pairs added after both halves; the same grids bit for bit as one
thread, and the cut really made."""

import numpy as np
import pytest

from blender_fire_addon.core import density
from blender_fire_addon.core.density import DensitySettings, voxelize_slabs
from blender_fire_addon.core.grid import GridSpec
from blender_fire_addon.core.validation import FireSettingsError
from tests.support.frames import simulated_sphere_frame
from tests.support.kernels import require_numba, use_kernel

GRIDS = ("tile_coords", "density", "flame", "temperature", "velocity")


@pytest.fixture(scope="module")
def frame():
    return simulated_sphere_frame(seed=5, steps=30)


def slabs(frame, grid, settings, threads, chunk_voxels):
    stats = {}
    pieces = list(voxelize_slabs(frame, grid, settings, stats=stats, chunk_voxels=chunk_voxels, kernel_threads=threads))
    return pieces, stats


@pytest.mark.parametrize("chunk_voxels", [4096, 1 << 14])
def test_two_kernel_threads_make_one_thread_s_grids_bit_for_bit(frame, chunk_voxels, monkeypatch):
    require_numba()
    use_kernel(monkeypatch, "compiled")
    grid = GridSpec(0.008, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))
    settings = DensitySettings(thickness=0.05, detail=0.9, age_along_chain=0.6)
    cuts = []
    real = density._split_order

    def split_order(pairs, order, per_chunk):
        parts = real(pairs, order, per_chunk)
        if parts is not None:
            cuts.append((pairs.tile.copy(), order.copy(), parts))
        return parts

    monkeypatch.setattr(density, "_split_order", split_order)
    one, one_stats = slabs(frame, grid, settings, 1, chunk_voxels)
    assert not cuts
    two, two_stats = slabs(frame, grid, settings, 2, chunk_voxels)
    assert cuts and one_stats["kernel"] == "compiled"
    for tile, order, (first, second, late) in cuts:
        # Every pair once; the halves share no tile; the late pairs are of tiles the first half has, in order.
        assert np.array_equal(np.sort(np.concatenate([first, second, late])), np.sort(order))
        assert not np.intersect1d(tile[first], tile[second]).size
        assert np.isin(tile[late], tile[first]).all()
        assert len(first) > 0 and len(second) > 0
        rest = order[len(first) :]
        assert np.array_equal(rest[np.isin(rest, late)], late)
    for key in ("evaluations", "contributions", "box_tiles", "slabs"):
        assert one_stats[key] == two_stats[key], key
    assert len(one) == len(two)
    for a, b in zip(one, two):
        for name in GRIDS:
            assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_kernel_threads_are_one_or_two(frame):
    grid = GridSpec(0.03, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))
    with pytest.raises(FireSettingsError, match="kernel_threads"):
        voxelize_slabs(frame, grid, kernel_threads=3)
