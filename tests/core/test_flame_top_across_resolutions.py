"""The visible flame top does not depend on the grid (issue 27): the default 1 m fire's median top (density
> 0.1) at 32 and 64 voxels across is within 10 % of its top at 128, and so is the density it makes in all.

The same frames are voxelized at every resolution, so only the grid differs. Glimmers thinner than a voxel
are widened to it (DensitySettings.voxel_filter); scaled point by point to keep the density across the chain,
their thin tips fell under the visible density and the top fell with the grid (0.79 of 128's at 32 voxels)."""

import numpy as np
import pytest

from blender_fire_addon.core import FireSettings, Simulation, SurfaceSource, shapes
from blender_fire_addon.core.density import (
    PEAK_KEPT_BELOW,
    PEAK_KEPT_UNTIL,
    DensitySettings,
    filtered_share,
    filtered_spread2,
    peak_kept,
    voxelize,
)
from blender_fire_addon.core.grid import GridSpec
from blender_fire_addon.core.metrics import flame_top
from tests.support.frames import make_frame, vertical_chain


@pytest.fixture(scope="module")
def frames():
    """Frames of the default 1 m fire (seed 5) over its second and fourth seconds, at 6 fps."""
    sim = Simulation(FireSettings(seed=5), [SurfaceSource(*shapes.plane((1.0, 1.0), (4, 4))[:2])])
    kept = []
    for step in range(4 * 48):
        sim.step()
        if step >= 48 and step % 8 == 0:
            kept.append(sim.frame())
    return kept


def _top_and_density(frames, resolution):
    grid = GridSpec.from_resolution((-1.0, -1.0, -0.2), (1.0, 1.0, 3.0), resolution)
    volumes = [voxelize(frame, grid) for frame in frames]
    return float(np.nanmedian([flame_top(v) for v in volumes])), float(np.mean([v.total_density() for v in volumes]))


def test_the_flame_top_and_the_fires_density_hold_from_32_to_128_voxels(frames):
    top_fine, density_fine = _top_and_density(frames, 128)
    assert 1.2 < top_fine < 2.2  # a 1 m fire's flames, about 1.5 m tall
    for resolution in (32, 64):
        top, density = _top_and_density(frames, resolution)
        assert top == pytest.approx(top_fine, rel=0.10), resolution
        assert density == pytest.approx(density_fine, rel=0.10), resolution


@pytest.mark.parametrize("narrow_width", [0.3, 0.0, 1.0])
def test_the_filtered_share_keeps_a_glimmers_density_along_its_chain(narrow_width):
    """filtered_share against the chain's sums on a fine grid of s: with μ of its peak kept, the glimmer's
    density in all (A × share × 2π ∫ (x + μ r) ds, r = S − x) is the unfiltered one (2π A ∫ σ²w² ds)."""
    sigma2 = np.array([0.0004, 0.0025, 0.01, 0.04])
    f2 = 0.05**2
    s = (np.arange(100000) + 0.5) / 100000
    for kept in (0.0, 0.4, 1.0):
        for profiled, w in ((True, 1 - (1 - narrow_width) * s), (False, np.ones_like(s))):
            x = sigma2[:, None] * w[None] ** 2
            expected = x.mean(axis=1) / (x + kept * (filtered_spread2(x, f2) - x)).mean(axis=1)
            share = filtered_share(sigma2, f2, narrow_width, np.full(4, profiled), kept)
            np.testing.assert_allclose(share, expected, rtol=1e-6)
        assert np.all(filtered_share(sigma2, 0.0, narrow_width, np.ones(4, bool), kept) == 1.0)
    # Keeping the peak, a glimmer three filters wide keeps 99 % of its amplitude (9 f² / 9.1 f²); one far
    # thinner, about x / f².
    share = filtered_share(np.array([9 * f2, 1e-4 * f2]), f2, 1.0, np.ones(2, bool), 1.0)
    assert share[0] > 0.985 and share[1] == pytest.approx(1e-4, rel=0.01)


def test_glimmers_thinner_than_the_grid_keep_their_peak_and_wide_ones_are_left_as_they_were():
    f = 0.05
    mu = peak_kept(np.array([0.0, PEAK_KEPT_BELOW, 2.0, 2.5, PEAK_KEPT_UNTIL, 10.0]) * f, f)
    assert mu[0] == mu[1] == 1.0 and mu[-2] == mu[-1] == 0.0 and np.all(np.diff(mu) <= 0) and 0 < mu[3] < 1
    assert np.all(peak_kept(np.array([0.0, 0.1]), 0.0) == 0.0)  # no filter: nothing to keep


def test_a_thin_glimmer_keeps_its_peak_to_its_tip():
    """A tongue thinner than the grid (σ 2.5 cm on 10 cm voxels, narrowing to 0.3 at its tip): its density
    on the axis near the tip is more than half the one near the base (scaled point by point it was a fifth)."""
    s = DensitySettings(thickness=0.05, narrow_width=0.3, sigma_growth=0.0, amplitude=0.5)
    grid = GridSpec(0.1, (-0.5, -0.5, -0.2), (0.5, 0.5, 1.4))
    volume = voxelize(make_frame([vertical_chain(0.05, 0.05, 0.0, 1.2, 6)]), grid, s)
    axis = volume.to_dense()[5, 5]  # the voxels the chain runs through (centres at x = y = 0.05)
    base, tip = axis[3], axis[12]  # z = 0.15 and 1.05 m: 0.91 and 0.39 of the glimmer's width
    assert base > 0.05 and tip > 0.5 * base
