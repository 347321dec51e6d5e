"""flame_detail.split's lattice stands in the world: the same glimmers voxelized in a world-aligned grid and in
a grid turned (about z, or tilted about x) or moved give the same density at the same world points, with
either kernel. (A lattice in the grid's own frame turned with the domain and moved the licks: a turned
Campfire's density centroid moved 0.035 m, tests/blender/test_bake.py.)"""

import numpy as np
import pytest

from blender_fire_addon.core import flame_detail
from blender_fire_addon.core.density import DensitySettings, voxelize
from blender_fire_addon.core.grid import GridSpec
from tests.support.frames import simulated_sphere_frame
from tests.support.kernels import require_numba, use_kernel

H = 1.0 / 64.0
"""Voxel size (binary-exact, as the box's corners and the shifts are, so each turned grid's voxel centres
fall exactly on the world grid's)."""
WORLD_MIN = np.array([-0.3125, -0.3125, -0.25])
WORLD_MAX = np.array([0.3125, 0.3125, 0.5])
SPLIT_ON = DensitySettings(thickness=0.05, detail=0.9, detail_size=2.6)  # 0.13 m: the split all on
TURN_Z = ((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0))  # 90° about z
TILT_X = ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0))  # 90° about x: the lattice's waves have a z part
FRAMES = {
    "turned about z": (TURN_Z, (0.0, 0.0, 0.0)),
    "moved": (np.eye(3), (0.25, -0.125, 0.0625)),
    "turned and moved": (TURN_Z, (-0.1875, 0.3125, 0.125)),
    "tilted and moved": (TILT_X, (0.125, 0.0625, -0.1875)),
}
BOUND = 1e-5
"""Largest |turned − world| density (the density's largest is about 1): float rounding only (the glimmers'
positions are taken into each grid's frame in float64, then the kernels work in float32; measured: at most
1.4e-6). A lattice in the grid's own frame (wt-23t before the fix) differed by 0.30–0.73."""


@pytest.fixture(scope="module")
def frame():
    return simulated_sphere_frame(seed=5, steps=30)


def _grid_for(rotation, shift) -> GridSpec:
    """A grid whose box is the world grid's box, turned by ``rotation`` and moved by ``shift``."""
    m = np.eye(4)
    m[:3, :3] = rotation
    m[:3, 3] = shift
    corners = np.array([[(WORLD_MIN, WORLD_MAX)[c][a] for a, c in enumerate(pick)] for pick in np.ndindex(2, 2, 2)])
    own = (corners - m[:3, 3]) @ m[:3, :3]  # Rᵀ (X − t)
    return GridSpec(H, tuple(own.min(axis=0)), tuple(own.max(axis=0)), grid_to_world=tuple(map(tuple, m)))


def _world_density(frame, grid, monkeypatch):
    """The density voxelized on ``grid``, at the world grid's voxels (the wrinkles off: only the split)."""
    # The wrinkles' octaves weighted 0 (the kernels then skip them): the wrinkles' pattern is tied to the grid's
    # axes, which this test is not about.
    monkeypatch.setattr(
        flame_detail, "octave_weights", lambda wavelength, voxel: np.zeros((flame_detail.OCTAVES, len(wavelength)))
    )
    dense = voxelize(frame, grid, SPLIT_ON).to_dense("density")
    ijk = np.stack(np.meshgrid(*[np.arange(n) for n in grid.shape], indexing="ij"), axis=-1).reshape(-1, 3)
    world_index = np.rint((grid.voxel_centres(ijk) - WORLD_MIN) / H - 0.5).astype(np.int64)
    world_shape = np.rint((WORLD_MAX - WORLD_MIN) / H).astype(np.int64)
    assert (world_index >= 0).all() and (world_index < world_shape).all()
    out = np.full(tuple(world_shape), np.nan, np.float32)
    out[tuple(world_index.T)] = dense.reshape(-1)
    assert not np.isnan(out).any()  # each world voxel once
    return out


@pytest.mark.parametrize("kernel", ["numpy", "compiled"])
@pytest.mark.parametrize("name", FRAMES)
def test_a_turned_or_moved_grid_shows_the_split_where_the_world_grid_does(frame, name, kernel, monkeypatch):
    if kernel == "compiled":
        require_numba()
    use_kernel(monkeypatch, kernel)
    world = _world_density(frame, GridSpec(H, tuple(WORLD_MIN), tuple(WORLD_MAX)), monkeypatch)
    turned = _world_density(frame, _grid_for(*FRAMES[name]), monkeypatch)
    assert world.max() > 0.5 and (world > 0.01).sum() > 5000
    worst = float(np.abs(turned - world).max())
    assert worst <= BOUND, worst


@pytest.mark.parametrize("kernel", ["numpy", "compiled"])
def test_a_grid_too_coarse_for_the_split_leaves_it_out(frame, kernel, monkeypatch):
    """Below SPLIT_RESOLVED[0] voxels per split wavelength the split is off (its lattice would alias into a beat
    across the voxels, which moved with a turned domain), above SPLIT_RESOLVED[1] fully on."""
    if kernel == "compiled":
        require_numba()
    use_kernel(monkeypatch, kernel)
    split_wavelength = flame_detail.SPLIT_SIZE * SPLIT_ON.detail_size * SPLIT_ON.thickness  # the frame's scale is 1
    for per_wavelength, off in ((1.5, True), (4.0, False)):
        grid = GridSpec(split_wavelength / per_wavelength, tuple(WORLD_MIN), tuple(WORLD_MAX))
        split = voxelize(frame, grid, SPLIT_ON).to_dense("density")
        with monkeypatch.context() as whole:
            whole.setattr(flame_detail, "SPLIT", 0.0)
            unsplit = voxelize(frame, grid, SPLIT_ON).to_dense("density")
        assert np.array_equal(split, unsplit) == off
