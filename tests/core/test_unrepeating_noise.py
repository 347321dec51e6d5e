"""The fire's turbulence does not repeat within an hour of animation or a kilometre of set, while the first
256 cells round the origin stay Perlin's table noise bit for bit (core/noise.py's blocks)."""

import numpy as np

from blender_fire_addon.core import FieldSettings, PerlinNoise, turbulence
from blender_fire_addon.core.noise import PERIOD_CELLS

DEFAULTS = FieldSettings()
PERIOD_IN_TIME = PERIOD_CELLS / DEFAULTS.noise_rate  # 170.7 s: the table's repeat at the defaults
PERIOD_IN_SPACE = PERIOD_CELLS * DEFAULTS.noise_scale  # 64 m
HOUR_BLOCKS = int(np.ceil(3600.0 / PERIOD_IN_TIME))  # 22
KILOMETRE_BLOCKS = int(np.ceil(1000.0 / PERIOD_IN_SPACE))  # 16


def at(noise, points, t, octaves=1):
    f = DEFAULTS
    return turbulence(noise, points, t, f.noise_amplitude, f.noise_scale, f.noise_rate, octaves)


def table_noise(noise, points, t, octaves=1):
    """The table's repeating noise at the turbulence's coordinates (no blocks)."""
    coords = (np.asarray(points).T / DEFAULTS.noise_scale).astype(np.float32)
    coords[2] -= np.float32(DEFAULTS.noise_rate * t)
    return noise.vector_of_coordinates(coords, octaves).T


def test_within_128_cells_of_the_origin_it_is_the_tables_noise_bit_for_bit():
    """So every bake within 32 m of the origin and 85 s at the defaults reads the noise it read before."""
    rng = np.random.default_rng(0)
    points = rng.uniform(-20.0, 20.0, (30000, 3))
    for seed in (0, 7):
        noise = PerlinNoise(seed)
        for octaves in (1, 2, 3):
            for t in (0.0, 3.0, 20.0):
                np.testing.assert_array_equal(at(noise, points, t, octaves), table_noise(noise, points, t, octaves))


def test_it_differs_after_the_tables_period_in_time_and_space_and_no_block_repeats_another():
    """The table gave the same noise back after 170.7 s and 64 m; here every block in an hour and along a
    kilometre is uncorrelated with every other."""
    noise = PerlinNoise(3)
    points = np.random.default_rng(1).uniform(-6.0, 6.0, (3000, 3))
    repeated = table_noise(noise, points, 2.0 + PERIOD_IN_TIME)
    np.testing.assert_allclose(repeated, table_noise(noise, points, 2.0), atol=1e-4)  # float32's rounding
    in_time = [at(noise, points, 2.0 + k * PERIOD_IN_TIME)[:, 0] for k in range(HOUR_BLOCKS + 1)]
    along_x = [
        at(noise, points + [k * PERIOD_IN_SPACE, 0, 0], 2.0)[:, 0]
        for k in range(-KILOMETRE_BLOCKS, KILOMETRE_BLOCKS + 1)
    ]
    along_y = [
        at(noise, points + [0, k * PERIOD_IN_SPACE, 0], 2.0)[:, 0]
        for k in range(-KILOMETRE_BLOCKS, KILOMETRE_BLOCKS + 1)
    ]
    for samples in (in_time, along_x, along_y):
        correlation = np.corrcoef(np.array(samples))
        np.fill_diagonal(correlation, 0.0)
        assert np.abs(correlation).max() < 0.1


def test_no_block_is_a_shifted_copy_of_block_0():
    """The circular cross-correlation of a 256 × 256 cell slice of block 0 with the next block up, down and
    along x, over every shift: a translated repeat would peak near 1 (the table's slice with itself does)."""
    noise = PerlinNoise(5)
    cells = np.arange(-128, 128) + 0.37  # off the lattice points, where Perlin noise is 0
    x, z = np.meshgrid(cells, cells, indexing="ij")

    def slice_at(dx, dz):
        coords = np.stack([x.ravel() + dx, np.full(x.size, 0.61), z.ravel() + dz]).astype(np.float32)
        values = noise.vector_of_coordinates(coords, period_centre=(0, 0, 0))[0].reshape(x.shape)
        return (values - values.mean()) / values.std()

    def peak(a, b):
        return np.abs(np.fft.ifft2(np.fft.fft2(a) * np.conj(np.fft.fft2(b))).real).max() / a.size

    base = slice_at(0, 0)
    assert peak(base, np.roll(base, (17, -40), axis=(0, 1))) > 0.99
    for dx, dz in ((0, -256), (0, 256), (256, 0), (-256, 0), (256, -512)):
        assert peak(base, slice_at(dx, dz)) < 0.1, (dx, dz)


def test_other_blocks_keep_perlins_amplitude_and_spectrum():
    """rms and the autocorrelation along x, y and z at ¼, ½ and 1 cell match block 0's (the table's)."""
    rng = np.random.default_rng(2)
    cells = rng.uniform(-100.0, 100.0, (100000, 3))
    noise = PerlinNoise(1)

    def statistics(centre_cells):
        coords = (cells + centre_cells).T.astype(np.float32)
        v = noise.vector_of_coordinates(coords, period_centre=(0, 0, 0))
        figures = [v.std()]
        for axis in range(3):
            for lag in (0.25, 0.5, 1.0):
                step = np.zeros((3, 1), np.float32)
                step[axis] = lag
                shifted = noise.vector_of_coordinates(coords + step, period_centre=(0, 0, 0))
                figures.append(np.mean(v * shifted) / np.mean(v * v))
        return np.array(figures)

    block_0 = statistics([0, 0, 0])
    # The table's figures along x as measured before blocks existed; Perlin's 12 gradients are not isotropic,
    # so along y and z they differ a little, and the other blocks must match them too.
    np.testing.assert_allclose(block_0[:4], [0.270, 0.812, 0.415, -0.034], atol=0.015)
    for centre in ([0, 0, -2560], [1280, -768, 0], [-4096, 4096, -5120]):
        np.testing.assert_allclose(statistics(centre), block_0, atol=0.01)


def test_the_noise_is_continuous_across_block_boundaries():
    """Steps of 10⁻³ cell across the boundary in x (32 m) and in time (85.3 s) stay as small as elsewhere."""
    noise = PerlinNoise(4)
    scale, rate = DEFAULTS.noise_scale, DEFAULTS.noise_rate
    s = np.linspace(-0.5, 0.5, 1001)  # cells round the boundary
    across_x = np.stack([(128.0 + s) * scale, np.full_like(s, 0.3), np.full_like(s, 0.2)], axis=1)
    away_x = across_x - [60 * scale, 0, 0]
    for values, reference in (
        (at(noise, across_x, 0.0), at(noise, away_x, 0.0)),
        (
            np.array([at(noise, [[0.3, 0.2, 0.1]], (128.0 + 0.1 / scale + d) / rate)[0] for d in s]),
            np.array([at(noise, [[0.3, 0.2, 0.1]], (60.0 + d) / rate)[0] for d in s]),
        ),
    ):
        steps = np.abs(np.diff(values, axis=0)).max()
        assert steps < 3 * max(np.abs(np.diff(reference, axis=0)).max(), 1e-3)
        assert steps < 5e-3  # Perlin's gradient is at most a few per cell: 10⁻³ cell moves it < 5·10⁻³
