"""The density kernels' shortcuts (issue 29) change no grid: a frame voxelized without the velocity grid (three
sums instead of six) has the same density, flame and temperature, bit for bit, with either kernel; the compiled
kernel's cosines (its sines shifted by π/2, for the split) are libm's within float32 rounding."""

import math

import numpy as np
import pytest

from blender_fire_addon.core import density
from blender_fire_addon.core import density_compiled as compiled_kernel
from blender_fire_addon.core.density import DensitySettings, voxelize_slabs
from blender_fire_addon.core.grid import GridSpec
from tests.support.frames import simulated_sphere_frame
from tests.support.kernels import require_numba, use_kernel

SPLIT_ON = DensitySettings(thickness=0.05, detail=0.9, detail_size=2.6)  # 0.13 m: the split all on
"""With the detail and the split (old glimmers, the chains' bases and tips among the voxels: every ramp case)."""


@pytest.fixture(scope="module")
def frame():
    return simulated_sphere_frame(seed=5, steps=30)


@pytest.mark.parametrize("kernel", ["numpy", "compiled"])
@pytest.mark.parametrize("settings", [SPLIT_ON, DensitySettings(thickness=0.05, age_along_chain=0.6)])
def test_a_frame_without_velocity_has_the_same_grids_bit_for_bit(frame, kernel, settings, monkeypatch):
    if kernel == "compiled":
        require_numba()
    use_kernel(monkeypatch, kernel)
    monkeypatch.setattr(density, "SLAB_TILES", 64)  # several slabs
    grid = GridSpec(0.008, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))
    sums = []
    real = density._Contributions

    def recorded(tile_count, velocity=True):
        made = real(tile_count, velocity)
        sums.append(made.sums.shape[0])
        return made

    monkeypatch.setattr(density, "_Contributions", recorded)
    stats_with, stats_without = {}, {}
    with_velocity = list(voxelize_slabs(frame, grid, settings, stats=stats_with))
    assert set(sums) == {6}
    sums.clear()
    without = list(voxelize_slabs(frame, grid, settings, velocity=False, stats=stats_without))
    assert set(sums) == {3}  # only the density, flame and temperature sums are made
    assert len(with_velocity) == len(without) >= 2 and stats_with["kernel"] == kernel
    assert all(piece.velocity is None for piece in without)
    assert sum(piece.tile_count for piece in without) > 100
    for a, b in zip(with_velocity, without):
        assert np.array_equal(a.tile_coords, b.tile_coords)
        for name in ("density", "flame", "temperature"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
    for name in ("evaluations", "contributions", "box_tiles"):
        assert stats_with[name] == stats_without[name], name


def test_the_compiled_cosines_are_within_float32_rounding():
    require_numba()
    compiled_kernel.slab_kernel()
    import numba

    sines = numba.njit(compiled_kernel._sines_python)
    angles = np.linspace(-400.0, 400.0, 200_001).astype(np.float32)
    out = angles.copy()
    sines(out, out.size, 0.5 * math.pi)
    assert np.max(np.abs(out - np.cos(angles.astype(np.float64)))) < 1.2e-7  # float32 spacing near 1: 6e-8
    plain = angles.copy()
    sines(plain, plain.size, 0.0)
    assert np.max(np.abs(plain - np.sin(angles.astype(np.float64)))) < 1.2e-7
