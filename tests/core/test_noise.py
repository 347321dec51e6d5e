"""The turbulence's noise does not repeat within an hour of animation or a kilometre of set, and keeps
Perlin's amplitude and spectrum (core/noise.py)."""

import numpy as np

from blender_fire_addon.core import FieldSettings, PerlinNoise, turbulence

LAGS = 2**17
"""Whole lattice cells checked for a repeat along each axis: a kilometre at a candle's noise size (7.5 mm,
the default 0.25 m scaled to a 3 cm flame), and an hour at noise rates up to 36 cells a second."""


def test_no_whole_cell_shift_along_any_axis_repeats_the_noise():
    """A lattice noise can only repeat by a whole number of cells along an axis: none up to 2¹⁷ does (the
    table's did at 256)."""
    noise = PerlinNoise(7)
    points = np.random.default_rng(0).uniform(-3.0, 3.0, (6, 3))
    lags = np.arange(1, LAGS + 1, dtype=np.float64)
    for axis in range(3):
        shifted = np.repeat(points[None], lags.size, axis=0)
        shifted[:, :, axis] += lags[:, None]
        base = noise(*points.T)
        values = noise(*shifted.reshape(-1, 3).T).reshape(lags.size, -1)
        difference = np.abs(values - base).max(axis=1)
        assert difference.min() > 1e-3, (axis, int(lags[np.argmin(difference)]))


def test_the_default_turbulence_differs_after_the_old_period_in_time_and_in_space():
    f = FieldSettings()
    noise = PerlinNoise(0)
    points = np.random.default_rng(1).uniform(-0.5, 0.5, (50, 3))

    def at(p, t):
        return turbulence(noise, p, t, f.noise_amplitude, f.noise_scale, f.noise_rate, f.noise_octaves)

    period_in_time, period_in_space = 256 / f.noise_rate, 256 * f.noise_scale  # 170.7 s and 64 m before
    for t in (period_in_time, 10 * period_in_time, 3600.0):
        assert np.abs(at(points, t) - at(points, 0.0)).max() > 0.1
    for shift in (period_in_space, 1000.0):
        assert np.abs(at(points + [shift, 0.0, 0.0], 0.0) - at(points, 0.0)).max() > 0.1
        assert np.abs(at(points + [0.0, shift, 0.0], 0.0) - at(points, 0.0)).max() > 0.1


def test_the_noise_stays_smooth_a_kilometre_away_an_hour_in():
    """The cell is found in double precision, so the noise far away is as smooth as near the origin."""
    f = FieldSettings()
    noise = PerlinNoise(2)
    x = 1000.0 + np.linspace(0.0, 0.05, 5001)
    points = np.stack([x, np.full_like(x, -800.0), np.full_like(x, 950.0)], axis=1)
    values = turbulence(noise, points, 3600.0, 1.0, f.noise_scale, f.noise_rate)[:, 0]
    steps = np.abs(np.diff(values))
    # 10 µm apart is 4·10⁻⁵ of a cell, under float32's resolution there (5·10⁻⁴ of a cell at 4000 cells): a
    # float32 cell would make a staircase, flat between jumps.
    assert np.count_nonzero(steps == 0.0) < steps.size // 100
    assert steps.max() < 5e-4 and values.std() > 1e-3


def test_amplitude_and_spectrum_are_perlins():
    """rms 0.27 per channel and the autocorrelation along x at ¼, ½ and 1 cell (0.81, 0.415, −0.034): the
    figures of the permutation table's noise, measured over three seeds before the hash replaced it."""
    rng = np.random.default_rng(0)
    points = rng.uniform(0.0, 200.0, (200000, 3))
    for seed in range(3):
        noise = PerlinNoise(seed)
        v = noise.vector(points)
        np.testing.assert_allclose(v.std(axis=0), 0.270, atol=0.006)
        for lag, expected in ((0.25, 0.812), (0.5, 0.415), (1.0, -0.034)):
            shifted = noise.vector(points + [lag, 0.0, 0.0])
            correlation = np.mean(v[:, 0] * shifted[:, 0]) / np.mean(v[:, 0] ** 2)
            assert abs(correlation - expected) < 0.015, (seed, lag, correlation)
