"""The compiled kernel's bookkeeping (issue 29): its tile numbering (``density_compiled._tile_numbers``, for
``density._tile_pairs``) and its order of the pairs (``density_compiled._pair_order``, for
``density._compiled_order``) make numpy's arrays exactly (np.unique's numbering, np.argsort's and np.lexsort's
stable permutation), so the compiled kernel adds its sums in the order it did with numpy's sorts."""

import numpy as np
import pytest

from blender_fire_addon.core import density
from blender_fire_addon.core import density_compiled as compiled_kernel
from blender_fire_addon.core.density import DensitySettings
from blender_fire_addon.core.grid import GridSpec
from tests.support.frames import simulated_sphere_frame
from tests.support.kernels import require_numba, use_kernel

FIELDS = ("rows", "tile", "brick", "first", "count", "coords")


@pytest.fixture
def kernels(monkeypatch):
    require_numba()
    use_kernel(monkeypatch, "compiled")
    return compiled_kernel.slab_kernel()


def _random_pairs(rng, pairs, box, longest):
    """Pairs in no order, on a box of tiles (repeated tiles, runs 1 … longest)."""
    tiles = np.stack([rng.integers(lo, lo + n, pairs) for lo, n in zip((3, 0, 17), box, strict=True)], axis=-1)
    rows = rng.integers(0, 50, pairs).astype(np.int32)
    brick = rng.integers(0, 8, pairs).astype(np.uint8)
    first = rng.integers(0, 4, pairs).astype(np.int32)
    runs = rng.integers(1, longest + 1, pairs).astype(np.int32)
    return rows, tiles.astype(np.int64), brick, first, runs


def _assert_same_pairs(reference, made):
    for name in FIELDS:
        a, b = getattr(reference, name), getattr(made, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name


@pytest.mark.parametrize("pairs, box", [(1, (1, 1, 1)), (500, (1, 6, 9)), (4000, (3, 40, 7)), (3000, (2, 2, 2))])
def test_the_compiled_tile_numbers_are_np_unique_s(kernels, pairs, box):
    rng = np.random.default_rng(pairs)
    arrays = _random_pairs(rng, pairs, box, 5)
    reference = density._tile_pairs(*arrays)
    made = density._tile_pairs(*arrays, numbers=kernels.tile_numbers)
    _assert_same_pairs(reference, made)
    assert len(made.coords) == len(np.unique(arrays[1], axis=0))


def test_a_box_of_tiles_too_big_to_mark_is_numbered_by_np_unique(kernels):
    tiles = np.array([[0, 0, 0], [5, 1 << 20, 1 << 20], [0, 0, 0]], np.int64)
    tile, coords = np.empty(3, np.int32), np.empty((3, 3), np.int64)
    assert kernels.tile_numbers(tiles, 8 * density.SLAB_TILES, tile, coords) == -1  # the box: 6 · 2⁴⁰ tiles
    arrays = (np.zeros(3, np.int32), tiles, np.zeros(3, np.uint8), np.zeros(3, np.int32), np.ones(3, np.int32))
    _assert_same_pairs(density._tile_pairs(*arrays), density._tile_pairs(*arrays, numbers=kernels.tile_numbers))


@pytest.mark.parametrize("per_chunk", [1, 7, 64, 100000])
def test_the_compiled_pair_order_is_numpy_s(kernels, per_chunk):
    rng = np.random.default_rng(per_chunk)
    pairs = density._tile_pairs(*_random_pairs(rng, 3000, (2, 9, 9), 6))
    reference = density._compiled_order(pairs, per_chunk)
    made = density._compiled_order(pairs, per_chunk, kernels.pair_order)
    assert made.dtype == np.int64 and np.array_equal(reference, made)
    assert np.array_equal(np.sort(made), np.arange(len(pairs.tile)))  # a permutation


def test_a_frame_s_slabs_have_numpy_s_pairs_and_order(kernels, monkeypatch):
    """A simulated fire's slabs (its edges among them): the planner's pairs with either numbering, and their
    order for the kernel, the same arrays."""
    frame = simulated_sphere_frame(seed=5, steps=30)
    grid = GridSpec(0.006, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))
    g = density._prepare(frame, grid, DensitySettings(thickness=0.05, detail=0.9))
    monkeypatch.setattr(density, "SLAB_TILES", 256)
    made = 0
    for slab in density._slabs(grid):
        reference = density._pairs_compiled(kernels.plan, g, grid, slab)
        numbered = density._pairs_compiled(kernels.plan, g, grid, slab, kernels.tile_numbers)
        assert (reference is None) == (numbered is None)
        if reference is None:
            continue
        _assert_same_pairs(reference, numbered)
        for per_chunk in (1, 4096):
            order = density._compiled_order(reference, per_chunk, kernels.pair_order)
            assert np.array_equal(density._compiled_order(reference, per_chunk), order)
        made += len(reference.tile)
    assert made > 10000
