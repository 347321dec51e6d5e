"""The density field (paper §3.4): voxelize against the brute-force reference, the paper's profile, ageing,
combination, the extra grids, sparsity and validation."""

from dataclasses import replace

import numpy as np
import pytest

from blender_fire_addon.core import (
    FireSettingsError,
    GlimmerFrame,
    density,
)
from blender_fire_addon.core.density import (
    DensitySettings,
    filtered_spread2,
    reach,
    reach_on,
    voxelize,
    voxelize_slabs,
)
from blender_fire_addon.core.grid import TILE, GridSpec
from tests.support.frames import awkward_frame, make_frame, simulated_sphere_frame, vertical_chain
from tests.support.references import brute_force_density, brute_force_fields


@pytest.fixture(scope="module")
def simulated_frame():
    frame = simulated_sphere_frame(seed=11, steps=30)
    assert len(frame) > 40 and len(set(frame.lengths.tolist())) >= 4 and frame.detached.any()
    return frame


SMALL = DensitySettings(thickness=0.05)


def assert_fields_match(volume, reference):
    np.testing.assert_allclose(volume.to_dense("density"), reference["density"], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(volume.to_dense("flame"), reference["flame"], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(volume.to_dense("temperature"), reference["temperature"], rtol=1e-5, atol=0.05)
    np.testing.assert_allclose(volume.to_dense("velocity"), reference["velocity"], rtol=1e-4, atol=1e-5)


# ---------------------------------------------------------------------------------------------- exactness
def test_voxelize_matches_brute_force_on_a_simulated_frame(simulated_frame):
    grid = GridSpec(0.02, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))
    volume = voxelize(simulated_frame, grid, SMALL)
    assert volume.active_voxel_count > 5000
    assert_fields_match(volume, brute_force_fields(simulated_frame, grid, SMALL))


def test_voxelize_matches_brute_force_on_awkward_glimmers():
    frame = awkward_frame()
    ageing = DensitySettings(thickness=0.05, age_along_chain=0.7)  # older gas downstream
    for voxel, settings in ((0.015, SMALL), (0.04, SMALL), (0.015, ageing)):  # the prefilter: slight, then most
        grid = GridSpec(voxel, (-0.2, -0.2, -0.1), (0.3, 0.15, 0.3))
        volume = voxelize(frame, grid, settings)
        assert_fields_match(volume, brute_force_fields(frame, grid, settings))
        assert volume.stats["evaluated_glimmers"] == 5  # the one outside the domain costs nothing


def test_gas_ages_along_the_chain_from_the_base_to_the_tip():
    s = DensitySettings(thickness=0.06, age_along_chain=0.8, voxel_filter=0.0, temperature_range=(800.0, 2000.0))
    frame = make_frame([vertical_chain(0, 0, 0, 0.4, 5)], ages=[0.25])
    grid = GridSpec(0.01, (-0.2, -0.2, -0.1), (0.2, 0.2, 0.5))
    volume = voxelize(frame, grid, s)
    temperature, density, flame = (volume.to_dense(n) for n in ("temperature", "density", "flame"))
    for z, along in ((0.005, 0.0125), (0.205, 0.5125), (0.395, 0.9875)):  # voxel centres on the axis
        k = int(round((z + 0.1) / 0.01 - 0.5))
        youth = 0.75 * (1 - 0.8 * along)
        assert temperature[20, 20, k] == pytest.approx(800 + 1200 * youth, rel=1e-4)
        assert flame[20, 20, k] == pytest.approx(density[20, 20, k] * youth, rel=1e-4)


def test_the_cutoff_drops_less_than_the_cutoff_per_glimmer():
    frame = make_frame([vertical_chain(0, 0, 0), vertical_chain(0.03, 0, 0.05), vertical_chain(-0.02, 0.02, 0.1)])
    grid = GridSpec(0.02, (-0.25, -0.25, -0.2), (0.25, 0.25, 0.7))
    settings = DensitySettings(cutoff=1e-2)
    full = brute_force_density(frame, grid, settings, apply_cutoff=False)
    gap = full - voxelize(frame, grid, settings).to_dense()
    assert gap.min() > -1e-6
    assert 1e-3 < gap.max() <= 3 * settings.cutoff  # three glimmers, each drops < cutoff


def test_matches_the_formula_for_one_straight_glimmer():
    s = DensitySettings(thickness=0.06, narrow_width=0.4, sigma=0.5, amplitude=0.6, voxel_filter=0.0)
    frame = make_frame([vertical_chain(0, 0, 0, 0.4, 5)], masses=[0.8])
    grid = GridSpec(0.01, (-0.2, -0.2, -0.1), (0.2, 0.2, 0.5))
    dense = voxelize(frame, grid, s).to_dense()
    i, j, k = 25, 20, 20  # x = 0.055, y = 0.005, z = 0.105 → r² = 0.055² + 0.005², s = 0.105 / 0.4
    x, y, z = grid.voxel_centres((i, j, k))
    width = 1 - (1 - 0.4) * z / 0.4
    expected = 0.6 * 0.8 * np.exp(-(x * x + y * y) / (2 * (0.5 * 0.06 * width) ** 2))
    assert dense[i, j, k] == pytest.approx(expected, rel=1e-5)


def test_a_hollow_flame_shell_lies_at_the_glimmer_s_surface_and_keeps_the_density():
    """DensitySettings.flame_shell: a glimmer's flame share is G (1 − K p) of its young density (p its own
    profile), capped at its density; the density itself is the filled glimmer's."""
    shell = DensitySettings(thickness=0.06, voxel_filter=0.0, flame_shell=0.8, flame_shell_gain=1.6)
    filled = replace(shell, flame_shell=0.0, flame_shell_gain=1.0)
    frame = make_frame([vertical_chain(0, 0, 0, 0.4, 5)], masses=[0.8], ages=[0.3])
    grid = GridSpec(0.01, (-0.2, -0.2, -0.1), (0.2, 0.2, 0.5))
    hollow, full = voxelize(frame, grid, shell), voxelize(frame, grid, filled)
    assert np.array_equal(hollow.to_dense("density"), full.to_dense("density"))
    d, flame = hollow.to_dense("density"), hollow.to_dense("flame")
    amplitude, young = 0.6 * 0.8 * (1 - 0.3), 1 - 0.3  # no prefilter, no detail: d = A p
    p = d / amplitude
    reached = d > 0
    expected = np.minimum(d * young * 1.6 * (1 - 0.8 * p), d)
    np.testing.assert_allclose(flame[reached], expected[reached], rtol=1e-5, atol=1e-7)
    row, filled_row = flame[:, 20, 20], full.to_dense("flame")[:, 20, 20]  # across the chain, 0.105 m up
    axis = int(np.argmax(d[:, 20, 20]))
    flank = axis + int(np.argmax(row[axis:]))
    assert flank > axis and row[flank] > row[axis]  # brightest off the chain: a sheet round it
    assert row[axis] < filled_row[axis] and (row > filled_row).any()  # moved from the inside outwards
    across = flame[:, :, 20].sum() / full.to_dense("flame")[:, :, 20].sum()
    assert across == pytest.approx(1.0, abs=0.1)  # G = 1 / (1 − K / 2): about the same flame across the chain
    assert np.all(flame <= d + 1e-7)


# ---------------------------------------------------------------------------------------------- combination
def test_combination_is_order_independent(simulated_frame):
    grid = GridSpec(0.025, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))
    rows = np.random.default_rng(0).permutation(len(simulated_frame))
    shuffled = GlimmerFrame(
        **{
            name: (value[rows] if isinstance(value, np.ndarray) else value)
            for name, value in vars(simulated_frame).items()
        }
    )
    a = voxelize(simulated_frame, grid, SMALL)
    b = voxelize(shuffled, grid, SMALL)
    np.testing.assert_allclose(a.to_dense(), b.to_dense(), rtol=1e-6, atol=1e-7)


def test_overlapping_glimmers_combine_as_one_minus_product_and_never_exceed_one():
    s = DensitySettings(amplitude=0.9, max_amplitude=0.9)
    count = 40
    frame = make_frame([vertical_chain()] * count)
    grid = GridSpec(0.01, (-0.1, -0.1, -0.05), (0.1, 0.1, 0.45))
    dense = voxelize(frame, grid, s).to_dense()
    single = voxelize(make_frame([vertical_chain()]), grid, s).to_dense()
    np.testing.assert_allclose(dense, 1 - (1 - single.astype(np.float64)) ** count, rtol=1e-4, atol=1e-6)
    assert dense.max() <= 1.0
    assert dense.max() > 0.999


# ---------------------------------------------------------------------------------------------- profile
def density_at(volume, grid, points):
    ijk = np.floor((np.asarray(points) - np.asarray(grid.domain_min)) / grid.voxel_size).astype(int)
    return volume.to_dense()[tuple(ijk.T)]


WIDE = DensitySettings(thickness=0.08)


def radial_falloff(detached, heights, s=WIDE):
    """Density 3 cm off a 0.6 m vertical chain relative to on the chain, at each height (m)."""
    frame = make_frame([vertical_chain(0, 0, 0, 0.6, 7)], detached=[detached])
    grid = GridSpec(0.005, (-0.1, -0.1, -0.05), (0.1, 0.1, 0.65))
    volume = voxelize(frame, grid, s)
    centre = grid.voxel_centres((20, 20, 0))[:2]  # the voxel column nearest the chain
    off = centre + (0.03, 0.0)
    on = density_at(volume, grid, [(centre[0], centre[1], h) for h in heights])
    aside = density_at(volume, grid, [(off[0], off[1], h) for h in heights])
    return aside / on


def test_attached_glimmer_is_wide_at_the_base_and_narrow_at_the_top():
    base, middle, top = radial_falloff(False, [0.05, 0.3, 0.55])
    assert base > middle > top
    assert top < 0.2 * base


def test_detached_glimmer_is_widest_at_mid_length_and_narrow_at_both_ends():
    bottom, middle, top = radial_falloff(True, [0.0525, 0.3025, 0.5475])  # voxel centres, symmetric about 0.3
    assert middle > bottom and middle > top
    assert bottom == pytest.approx(top, rel=0.05)  # symmetric about mid-length


def test_age_widens_the_glimmer_and_lowers_its_amplitude():
    s = DensitySettings(sigma_growth=1.0, amplitude_fade=0.8, voxel_filter=0.0)
    grid = GridSpec(0.005, (-0.1, -0.1, -0.05), (0.1, 0.1, 0.45))
    centre = grid.voxel_centres((20, 20, 20))
    chain = [vertical_chain(centre[0], centre[1])]  # through voxel centres: the peak is sampled exactly
    points = [centre, centre + (0.025, 0, 0)]
    young_peak, young_side = density_at(voxelize(make_frame(chain, ages=[0.0]), grid, s), grid, points)
    old_peak, old_side = density_at(voxelize(make_frame(chain, ages=[0.7]), grid, s), grid, points)
    assert old_peak < young_peak
    assert old_peak == pytest.approx(young_peak * (1 - 0.8 * 0.7), rel=1e-3)
    assert old_side / old_peak > young_side / young_peak  # σ grew
    dead = voxelize(make_frame([vertical_chain()], ages=[1.0]), grid, DensitySettings(amplitude_fade=1.0))
    assert dead.active_voxel_count == 0 and dead.total_density() == 0.0


def test_amplitude_follows_mass():
    grid = GridSpec(0.01, (-0.1, -0.1, -0.05), (0.1, 0.1, 0.45))
    light = voxelize(make_frame([vertical_chain()], masses=[0.5]), grid).to_dense().max()
    heavy = voxelize(make_frame([vertical_chain()], masses=[1.0]), grid).to_dense().max()
    assert light == pytest.approx(heavy / 2, rel=1e-5)


# ---------------------------------------------------------------------------------------------- other grids
def test_flame_and_temperature_are_hotter_where_glimmers_are_young():
    s = DensitySettings(temperature_range=(900.0, 1900.0))
    frame = make_frame([vertical_chain(-0.15, 0, 0), vertical_chain(0.15, 0, 0)], ages=[0.05, 0.8])
    grid = GridSpec(0.01, (-0.3, -0.15, -0.1), (0.3, 0.15, 0.5))
    volume = voxelize(frame, grid, s)
    flame, density, temperature = (volume.to_dense(n) for n in ("flame", "density", "temperature"))
    young, old = grid.voxel_centres((15, 15, 20)), grid.voxel_centres((45, 15, 20))
    yi, oi = (tuple(np.floor((p - np.asarray(grid.domain_min)) / grid.voxel_size).astype(int)) for p in (young, old))
    assert temperature[yi] == pytest.approx(900 + 1000 * 0.95, rel=1e-5)
    assert temperature[oi] == pytest.approx(900 + 1000 * 0.2, rel=1e-5)
    assert flame[yi] / density[yi] > flame[oi] / density[oi]
    assert np.all(flame <= density + 1e-7)
    assert np.all(temperature[density == 0] == 0)
    assert temperature[density > 0].min() >= 900 - 1e-3


def test_velocity_grid_follows_the_gas():
    frame = make_frame(
        [vertical_chain(0, 0, 0), vertical_chain(0.02, 0, 0.05)], velocities=[(1.0, 0.0, 2.0), (1.0, 0.0, 2.0)]
    )
    grid = GridSpec(0.01, (-0.15, -0.15, -0.1), (0.15, 0.15, 0.55))
    volume = voxelize(frame, grid)
    reached = volume.density > 0
    np.testing.assert_allclose(
        volume.velocity[reached], np.broadcast_to((1.0, 0.0, 2.0), (reached.sum(), 3)), atol=1e-5
    )
    assert np.all(volume.velocity[~reached] == 0)


def test_velocity_is_interpolated_along_the_closest_segment():
    chain = vertical_chain(0, 0, 0, 0.4, 2)
    frame = make_frame([chain], velocities=[np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 3.0]])])
    grid = GridSpec(0.01, (-0.1, -0.1, -0.05), (0.1, 0.1, 0.45))
    vz = voxelize(frame, grid).to_dense("velocity")[10, 10, :, 2]
    z = grid.voxel_centres(np.stack([np.full(vz.size, 10), np.full(vz.size, 10), np.arange(vz.size)], -1))[:, 2]
    inside = (z > 0.01) & (z < 0.39)
    np.testing.assert_allclose(vz[inside], 1 + 2 * z[inside] / 0.4, atol=1e-4)


# ---------------------------------------------------------------------------------------------- sparsity
def test_cost_and_memory_follow_the_fire_not_the_domain(simulated_frame):
    p_lo, p_hi = (b.astype(np.float64) for b in simulated_frame.bounds())  # float32 bounds would round
    lo = p_lo - reach(DensitySettings())
    h = float((p_hi + reach(DensitySettings()) - lo).max()) / 64
    small = GridSpec(h, tuple(lo), tuple(lo + 64 * h))  # 64³ around the whole fire
    big = GridSpec(h, tuple(lo - 224 * h), tuple(lo + 288 * h))  # 512³, same voxels
    assert small.shape == (64, 64, 64) and big.shape == (512, 512, 512)
    a, b = voxelize(simulated_frame, small), voxelize(simulated_frame, big)
    assert b.active_voxel_count >= a.active_voxel_count > 10_000
    assert b.tile_count < 1.5 * a.tile_count
    assert b.nbytes < 1.5 * a.nbytes
    assert b.nbytes < 0.02 * 512**3 * 4  # far below even one dense float32 grid of the domain
    assert b.stats["evaluations"] < 1.5 * a.stats["evaluations"]
    # Growing the domain by whole voxels moves the fire in index space and changes nothing else, up to
    # float32 rounding of the shifted coordinates — which may flip which segment is closest on a voxel that
    # sits on the bisector of two segments, where the paper's density jumps with s.
    offset = np.array([224, 224, 224])
    shifted = b.to_dense()[tuple(slice(o, o + 64) for o in offset)]
    differ = ~np.isclose(a.to_dense(), shifted, rtol=1e-4, atol=1e-7)
    assert differ.sum() <= 1e-4 * a.active_voxel_count
    assert np.abs(a.to_dense() - shifted).max() < 2e-3


def test_sparse_volume_helpers(simulated_frame):
    grid = GridSpec(0.02, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))
    volume = voxelize(simulated_frame, grid)
    dense = volume.to_dense()
    assert dense.shape == grid.shape
    assert volume.active_voxel_count == np.count_nonzero(dense)
    assert volume.total_density() == pytest.approx(dense.sum(dtype=np.float64) * 0.02**3, rel=1e-6)
    assert np.all(volume.tile_coords * TILE < np.asarray(grid.shape))
    lo, hi = volume.world_bounds()
    ijk = np.argwhere(dense > 0)
    np.testing.assert_allclose(lo, grid.voxel_centres(ijk.min(0)) - 0.01)
    np.testing.assert_allclose(hi, grid.voxel_centres(ijk.max(0)) + 0.01)
    p_lo, p_hi = simulated_frame.bounds()
    assert np.all(lo <= np.maximum(p_lo, grid.domain_min) + 0.02)
    assert np.all(hi >= np.minimum(p_hi, grid.domain_max) - 0.02)


def test_total_density_does_not_depend_on_resolution(simulated_frame):
    totals = [
        voxelize(simulated_frame, GridSpec(h, (-0.4, -0.4, -0.3), (0.4, 0.4, 0.6)), SMALL).total_density()
        for h in (0.01, 0.005)
    ]
    assert totals[0] == pytest.approx(totals[1], rel=0.03)


@pytest.mark.parametrize("voxel_filter, max_spread", [(0.5, 0.02), (0.0, None)])
def test_the_voxel_prefilter_keeps_a_thin_glimmer_from_aliasing(voxel_filter, max_spread):
    """On a grid with voxels twice the glimmer's σ, sliding the glimmer by fractions of a voxel must not
    change how much density it makes (unfiltered, it jumps between voxel centres)."""
    s = DensitySettings(thickness=0.06, amplitude=0.3, voxel_filter=voxel_filter)
    h = 0.06
    grid = GridSpec(h, (-0.5, -0.5, -0.3), (0.5, 0.5, 0.8))
    totals = np.array(
        [
            voxelize(make_frame([vertical_chain(shift * h, 0.3 * h, 0, 0.4, 5)]), grid, s).total_density()
            for shift in np.linspace(0.0, 1.0, 7)
        ]
    )
    spread = (totals.max() - totals.min()) / totals.mean()
    fine = voxelize(
        make_frame([vertical_chain(0, 0, 0, 0.4, 5)]), GridSpec(0.005, grid.domain_min, grid.domain_max), s
    ).total_density()
    if max_spread is None:
        assert spread > 0.2
    else:
        assert spread < max_spread
        assert totals.mean() == pytest.approx(fine, rel=0.1)  # a coarse grid shows about as much fire


def _measured_spread(volume, grid, z):
    """√(Σ D x² / Σ D) over the voxel layer nearest height z: a Gaussian cross-section's spread."""
    dense = volume.to_dense().astype(np.float64)
    k = int(round((z - grid.domain_min[2]) / grid.voxel_size - 0.5))
    x = grid.voxel_centres(
        np.stack([np.arange(dense.shape[0]), np.zeros(dense.shape[0]), np.zeros(dense.shape[0])], axis=-1)
    )[:, 0]
    across = dense[:, :, k].sum(axis=1)
    return float(np.sqrt((across * x * x).sum() / across.sum())), float(grid.voxel_centres((0, 0, k))[2])


def test_the_voxel_prefilter_smooths_only_glimmers_thinner_than_the_grid():
    """A tongue 1 m tall, σ 5 cm at its base and 1.5 cm at its tip, on 4 cm voxels (f = 2 cm): the base keeps
    its width, the tip is floored near f, as filtered_spread2 says; the taper survives."""
    s = DensitySettings(thickness=0.1, sigma=0.5, narrow_width=0.3, sigma_growth=0.0, voxel_filter=0.5)
    h = 0.04
    grid = GridSpec(h, (-0.3 - h / 2, -0.3 - h / 2, -0.3), (0.3 + h / 2, 0.3 + h / 2, 1.3))
    volume = voxelize(make_frame([vertical_chain(0.0, 0.0, 0.0, 1.0, 6)]), grid, s)
    f2 = (0.5 * h) ** 2
    spreads = []
    for z in (0.1, 0.9):
        measured, zc = _measured_spread(volume, grid, z)
        own = 0.05 * (1 - 0.7 * zc)
        assert measured == pytest.approx(np.sqrt(filtered_spread2(own**2, f2)), rel=0.02)
        spreads.append((measured, own))
    (base, base_own), (tip, tip_own) = spreads
    assert base == pytest.approx(base_own, rel=0.02)  # 2.3 f wide: left (nearly) alone
    assert tip > 1.2 * tip_own and tip >= 0.5 * h * 0.99  # thinner than f: smoothed to about f
    assert tip / base < np.sqrt(tip_own**2 + f2) / np.sqrt(base_own**2 + f2)  # tapers more than √(x + f²)
    x = np.linspace(0.0, 25.0, 2501) * f2  # the floor is a smooth max: monotone, f at 0, < 1 % wider past 3 f
    spread = np.sqrt(filtered_spread2(x, f2))
    assert np.all(np.diff(spread) > 0) and spread[0] == pytest.approx(np.sqrt(f2))
    assert np.all(spread[x >= 9 * f2] < 1.01 * np.sqrt(x[x >= 9 * f2]))


def test_empty_frames_and_frames_outside_the_domain_give_empty_volumes():
    grid = GridSpec(0.05, (0, 0, 0), (1, 1, 1))
    empty = make_frame([vertical_chain()])
    empty = GlimmerFrame(**{k: (v[:0] if isinstance(v, np.ndarray) else v) for k, v in vars(empty).items()})
    for frame in (empty, make_frame([vertical_chain(5, 5, 5)])):
        volume = voxelize(frame, grid)
        assert volume.tile_count == 0 and volume.active_voxel_count == 0
        assert volume.world_bounds() is None and volume.total_density() == 0.0
        assert volume.to_dense().shape == grid.shape


def test_slabs_and_threads_give_the_same_grids(simulated_frame, monkeypatch):
    grid = GridSpec(0.01, (-0.3, -0.3, -0.25), (0.3, 0.3, 0.5))
    whole = voxelize(simulated_frame, grid, SMALL, chunk_voxels=4096)
    assert whole.stats["slabs"] == 1
    monkeypatch.setattr(density, "SLAB_TILES", 64)  # slabs one tile thick: 8 of them reach the fire
    one = voxelize(simulated_frame, grid, SMALL, workers=1, chunk_voxels=4096)
    two = voxelize(simulated_frame, grid, SMALL, workers=2, chunk_voxels=4096)
    assert one.stats["slabs"] >= 6 and two.stats["workers"] == 2
    pieces = list(voxelize_slabs(simulated_frame, grid, SMALL, chunk_voxels=4096))
    assert 6 <= len(pieces) <= one.stats["slabs"] and all(p.tile_count for p in pieces)  # empty slabs: none
    for name in ("tile_coords", "density", "flame", "temperature", "velocity"):
        assert np.array_equal(getattr(one, name), getattr(two, name))  # bit for bit, whoever evaluates a slab
        assert np.array_equal(np.concatenate([getattr(p, name) for p in pieces]), getattr(one, name))
    for name in ("density", "flame", "temperature", "velocity"):  # cut otherwise: the same up to rounding
        np.testing.assert_allclose(whole.to_dense(name), one.to_dense(name), rtol=1e-5, atol=1e-6)


def test_pairs_skip_tiles_and_segments_that_cannot_matter():
    """A long diagonal chain: its box is mostly empty, and far from a joint only one segment is closest."""
    chain = np.array([[0.02 * k, 0.02 * k, 0.02 * k] for k in range(12)])
    frame = make_frame([chain])
    grid = GridSpec(0.004, (-0.1, -0.1, -0.1), (0.35, 0.35, 0.35))
    volume = voxelize(frame, grid, SMALL)
    box_voxels = np.prod((np.ptp(chain, axis=0) + 2 * reach_on(SMALL, grid.voxel_size)) / grid.voxel_size)
    assert volume.stats["evaluations"] < 0.3 * box_voxels * 11  # the old cost: the glimmer's box × its segments
    np.testing.assert_allclose(volume.to_dense(), brute_force_density(frame, grid, SMALL), rtol=1e-5, atol=1e-6)


def test_bricks_hold_every_voxel_a_glimmer_reaches_with_its_closest_segment_in_their_run():
    """A glimmer is evaluated on the 4³ bricks of a tile within its reach, each against its own run of segments:
    checked voxel by voxel against the brute-force closest segment, on a thick zig-zag whose closest segment
    changes within tiles. The bricks cost less than even exact runs per whole tile would."""
    chain = np.array([[0.03 * k, 0.025 * (k % 2), 0.012 * k] for k in range(9)])
    frame = make_frame([chain])
    grid = GridSpec(0.006, (-0.1, -0.1, -0.1), (0.34, 0.13, 0.2))
    g = density._prepare(frame, grid, SMALL)
    (slab,) = density._slabs(grid)
    pairs = density._pairs(g, grid, slab)
    brute = brute_force_fields(frame, grid, SMALL)
    ijk = np.argwhere(brute["density"] > 0)  # voxels the glimmer reaches
    x = grid.voxel_centres(ijk)
    a, b = chain[:-1], chain[1:]
    u = b - a
    t = np.clip(np.einsum("nsi,si->ns", x[:, None] - a, u) / np.einsum("si,si->s", u, u), 0.0, 1.0)
    closest = np.argmin(np.linalg.norm(x[:, None] - a - t[..., None] * u, axis=2), axis=1)
    runs = {}
    for tile, brick, first, count in zip(pairs.tile, pairs.brick, pairs.first, pairs.count):
        runs[(*pairs.coords[tile], brick)] = (first, count)
    local = (ijk % TILE) // density.BRICK
    keys = [(*tile, brick) for tile, brick in zip(ijk // TILE, (local[:, 0] * 2 + local[:, 1]) * 2 + local[:, 2])]
    assert all(key in runs for key in keys)  # every reached voxel is in a kept brick
    first, count = np.array([runs[key] for key in keys]).T
    assert np.all((first <= closest) & (closest < first + count))  # … whose run holds its closest segment
    assert len(pairs.rows) < 0.8 * 8 * len(pairs.coords)  # some bricks of the tiles are skipped
    # Planned per whole tile (the same bound with a tile's reach from its centre) it would cost more.
    centre = grid.voxel_centres(pairs.coords * TILE + 3.5)
    t = np.clip(np.einsum("nsi,si->ns", centre[:, None] - a, u) / np.einsum("si,si->s", u, u), 0.0, 1.0)
    distance = np.linalg.norm(centre[:, None] - a - t[..., None] * u, axis=2)
    slack = 3.5 * np.sqrt(3) * grid.voxel_size
    candidate = distance - slack <= (distance + slack).min(axis=1, keepdims=True)
    tile_runs = candidate.shape[1] - np.argmax(candidate[:, ::-1], axis=1) - np.argmax(candidate, axis=1)
    assert pairs.evaluations < 0.5 * tile_runs.sum() * TILE**3
    assert_fields_match(voxelize(frame, grid, SMALL), brute)


# ---------------------------------------------------------------------------------------------- grids & checks
def test_grid_spec_geometry():
    grid = GridSpec.from_resolution((-1.5, -1.5, -1.5), (1.5, 1.5, 3.5), 128)
    assert grid.voxel_size == pytest.approx(5 / 128)
    assert grid.shape == (77, 77, 128)
    np.testing.assert_allclose(grid.voxel_centres((0, 0, 0)), np.array([-1.5, -1.5, -1.5]) + 2.5 / 128)
    m = grid.index_to_world()
    np.testing.assert_allclose((m @ [3, 4, 5, 1])[:3], grid.voxel_centres((3, 4, 5)))
    frame = make_frame([vertical_chain()])
    fitted = GridSpec.around(frame, 0.01, reach(DensitySettings()))
    assert voxelize(frame, fitted).total_density() == pytest.approx(
        voxelize(frame, GridSpec(0.01, (-1, -1, -1), (1, 1, 1.5))).total_density(), rel=1e-3
    )


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"thickness": 0.0}, ["thickness", "(0"]),
        ({"thickness": float("nan")}, ["thickness", "finite"]),
        ({"narrow_width": 1.5}, ["narrow_width", "[0, 1]"]),
        ({"sigma": -1}, ["sigma"]),
        ({"sigma_growth": -0.1}, ["sigma_growth"]),
        ({"amplitude_fade": 2}, ["amplitude_fade", "[0, 1]"]),
        ({"max_amplitude": 1.0}, ["max_amplitude"]),
        ({"cutoff": 0.0}, ["cutoff"]),
        ({"temperature_range": (2000, 800)}, ["temperature_range", "max"]),
    ],
)
def test_density_settings_name_the_bad_parameter(kwargs, words):
    with pytest.raises(FireSettingsError) as error:
        DensitySettings(**kwargs)
    for word in words:
        assert word in str(error.value)


def test_grid_spec_rejects_bad_grids():
    with pytest.raises(FireSettingsError, match="voxel_size"):
        GridSpec(0.0, (0, 0, 0), (1, 1, 1))
    with pytest.raises(FireSettingsError, match="domain_max must exceed domain_min"):
        GridSpec(0.1, (0, 0, 0), (1, -1, 1))
    with pytest.raises(FireSettingsError, match="domain_min"):
        GridSpec(0.1, (0, 0), (1, 1, 1))
    with pytest.raises(FireSettingsError, match="too small"):
        GridSpec(1e-6, (0, 0, 0), (100, 100, 100))
    with pytest.raises(FireSettingsError, match="resolution"):
        GridSpec.from_resolution((0, 0, 0), (1, 1, 1), 0)
    with pytest.raises(FireSettingsError, match="DensitySettings"):
        voxelize(make_frame([vertical_chain()]), GridSpec(0.1, (0, 0, 0), (1, 1, 1)), {"thickness": 1})


# ---------------------------------------------------------------------------------------------- oriented boxes
def rotation(axis, angle):
    """Rodrigues' rotation matrix."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def domain_matrix(scale=(0.22, 0.3, 0.35), axis=(1.0, 2.0, 0.5), angle=0.7, centre=(0.03, -0.02, 0.15)):
    """A Blender-like domain matrix: the local cube [-1, 1]³ rotated, non-uniformly scaled and moved."""
    m = np.eye(4)
    m[:3, :3] = rotation(axis, angle) * np.asarray(scale)
    m[:3, 3] = centre
    return m


def test_an_oriented_box_matches_brute_force_and_clips_exactly(simulated_frame):
    """A rotated, non-uniformly scaled domain: the grid lives in the box's own frame, the density matches the
    world-space brute force, and no voxel centred outside the box gets any (a world-aligned grid around the
    same box put a share of its density outside it)."""
    box_to_world = domain_matrix()
    grid = GridSpec.oriented(box_to_world, 24)
    volume = voxelize(simulated_frame, grid, SMALL)
    assert volume.active_voxel_count > 2000
    assert_fields_match(volume, brute_force_fields(simulated_frame, grid, SMALL))

    def local(world):  # independent of GridSpec: the inverse of the domain's own matrix
        return (np.linalg.inv(box_to_world) @ np.c_[world, np.ones(len(world))].T).T[:, :3]

    dense = volume.to_dense()
    active = np.argwhere(dense > 0)
    inside = np.abs(local(grid.voxel_centres(active))).max(axis=1)
    assert inside.max() <= 1 + 1e-9 and inside.max() > 0.95  # the fire reaches the box's faces
    # The same box covered by a world-axis-aligned grid (its bounding box): density falls outside the box.
    corners = (box_to_world @ np.c_[np.array(list(np.ndindex(2, 2, 2))) * 2 - 1, np.ones(8)].T).T[:, :3]
    aligned = GridSpec(grid.voxel_size, tuple(corners.min(0)), tuple(corners.max(0)))
    wide = voxelize(simulated_frame, aligned, SMALL).to_dense()
    cells = np.argwhere(wide > 0)
    outside = np.abs(local(aligned.voxel_centres(cells))).max(axis=1) > 1
    assert wide[tuple(cells[outside].T)].sum() > 0.05 * wide.sum()


def test_a_moving_domain_samples_one_continuous_fire(simulated_frame):
    """A domain moved between frames by whole voxels along its own axes, and turned a quarter about its z:
    voxels at the same world place get the same density from either grid."""
    a = GridSpec.oriented(domain_matrix(), 24)
    m = a.matrix.copy()
    m[:3, 3] += m[:3, :3] @ np.array([3.0, -2.0, 1.0]) * a.voxel_size  # moved by (3, −2, 1) voxels
    b = GridSpec(a.voxel_size, a.domain_min, a.domain_max, m)
    inside = tuple(slice(0, n) for n in a.inside_shape)  # the voxels each box holds (the same for both)
    da, db = (voxelize(simulated_frame, grid, SMALL).to_dense()[inside] for grid in (a, b))
    # Voxel ijk of b sits where voxel ijk + (3, −2, 1) of a does.
    np.testing.assert_allclose(db[:-3, 2:, :-1], da[3:, :-2, 1:], rtol=1e-5, atol=1e-6)
    quarter = np.eye(4)
    quarter[:3, :3] = rotation((0, 0, 1), np.pi / 2)
    rigid = domain_matrix() @ np.diag([1 / 0.22, 1 / 0.3, 1 / 0.35, 1])  # its rotation and translation
    turned = GridSpec(1 / 32, (-0.5, -0.5, -0.5), (0.5, 0.5, 0.5), rigid)  # 32 whole voxels a side
    c = GridSpec(turned.voxel_size, turned.domain_min, turned.domain_max, turned.matrix @ quarter)
    dt, dc = voxelize(simulated_frame, turned, SMALL).to_dense(), voxelize(simulated_frame, c, SMALL).to_dense()
    # c's axes are turned's (y, −x, z): voxel (i, j, k) of c sits where voxel (n − 1 − j, i, k) of turned does.
    np.testing.assert_allclose(dc, np.transpose(dt[::-1], (1, 0, 2)), rtol=1e-5, atol=1e-6)
    assert dt.sum() > 0


def test_oriented_grid_geometry():
    box_to_world = domain_matrix()
    grid = GridSpec.oriented(box_to_world, 40)
    assert grid.voxel_size == pytest.approx(2 * 0.35 / 40)
    np.testing.assert_allclose(grid.domain_max, (0.22, 0.3, 0.35))
    m = grid.index_to_world()
    np.testing.assert_allclose((m @ [3, 4, 5, 1])[:3], grid.voxel_centres((3, 4, 5)))
    points = np.random.default_rng(0).normal(size=(10, 3))
    np.testing.assert_allclose(grid.to_world(grid.to_grid(points)), points, atol=1e-12)
    first = np.linalg.solve(box_to_world, np.r_[grid.voxel_centres((0, 0, 0)), 1])[:3]
    np.testing.assert_allclose(first, -1 + 0.5 * grid.voxel_size / np.array([0.22, 0.3, 0.35]))
    mirrored = box_to_world @ np.diag([1.0, 1.0, -1.0, 1.0])
    flipped = GridSpec.oriented(mirrored, 40)
    assert np.linalg.det(flipped.matrix[:3, :3]) > 0
    np.testing.assert_allclose(
        flipped.to_world([flipped.domain_min, flipped.domain_max]).sum(0), 2 * box_to_world[:3, 3], atol=1e-12
    )  # the same box, centred alike
    # 0.44 / 0.0175 = 25.1 voxels along x: 26 of them, 25 centred inside the box.
    assert grid.shape == (26, 35, 40) and grid.inside_shape == (25, 34, 40)
    partial = GridSpec(0.3, (0, 0, 0), (1.0, 0.9, 1.2))  # 3.33, 3, 4 voxels
    assert partial.shape == (4, 3, 4) and partial.inside_shape == (3, 3, 4)
    sheared = box_to_world.copy()
    sheared[:3, 1] += 0.1 * sheared[:3, 0]
    with pytest.raises(FireSettingsError, match="sheared"):
        GridSpec.oriented(sheared, 40)
    with pytest.raises(FireSettingsError, match="rotation and a translation"):
        GridSpec(0.1, (0, 0, 0), (1, 1, 1), np.diag([2.0, 1, 1, 1]))
