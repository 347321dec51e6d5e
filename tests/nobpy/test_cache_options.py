"""The cache options a domain asks for: which grids, which state files (without Blender)."""

import numpy as np
import pytest

from blender_fire_addon.bake.cache_options import (
    COMPACT_FLAME_BITS,
    STATE_EVERY_FRAME,
    STATE_EVERY_N,
    STATE_LAST,
    CacheOptions,
)
from blender_fire_addon.bake.vdb_io import round_to_bits
from blender_fire_addon.scene.problems import FireProblem


def kept(options, first=1, last=10):
    return [frame for frame in range(first, last + 1) if options.keeps_state(frame, first, last)]


def test_state_files_every_frame_every_n_or_the_last_only():
    assert kept(CacheOptions(state_mode=STATE_EVERY_FRAME)) == list(range(1, 11))
    assert kept(CacheOptions(state_mode=STATE_EVERY_N, state_interval=4)) == [4, 8, 10]  # and the last one
    assert kept(CacheOptions(state_mode=STATE_EVERY_N, state_interval=4), first=5, last=14) == [8, 12, 14]
    assert kept(CacheOptions(state_mode=STATE_LAST)) == [10]
    assert CacheOptions().state_mode == STATE_LAST


def test_grids_are_written_in_the_engines_order_and_the_flame_always():
    assert CacheOptions.with_grids(["velocity", "density"]).grids == ("density", "flame", "velocity")
    assert CacheOptions.with_grids([]).grids == ("flame",)
    assert CacheOptions().grids == ("flame", "temperature", "velocity")


@pytest.mark.parametrize(
    "fields, words",
    [
        (dict(grids=("temperature",)), "must hold the flame grid"),
        (dict(grids=("flame", "smoke")), "Unknown cache grid 'smoke'"),
        (dict(clip=1.5), "Cache Clip must be between 0 and 1"),
        (dict(state_mode="SOMETIMES"), "Unknown state file mode"),
        (dict(state_interval=0), "needs N ≥ 1"),
        (dict(flame_bits=0), "significant bits must be between 1 and 23"),
    ],
)
def test_bad_options_say_what_is_wrong(fields, words):
    with pytest.raises(FireProblem, match=words):
        CacheOptions(**fields)


class _Settings:
    cache_grids = {"VELOCITY"}
    cache_precision = "FULL"
    cache_clip = 0.05
    state_files = STATE_EVERY_N
    state_interval = 3


def test_a_domains_settings_become_options():
    options = CacheOptions.of_domain(_Settings())
    assert options == CacheOptions(
        half_float=False,
        flame_bits=None,
        grids=("flame", "velocity"),
        clip=0.05,
        state_mode=STATE_EVERY_N,
        state_interval=3,
    )


def test_precision_compact_rounds_the_flame_of_half_floats():
    settings = _Settings()
    settings.cache_precision = "COMPACT"
    assert CacheOptions.of_domain(settings).half_float and CacheOptions.of_domain(settings).flame_bits == 3
    settings.cache_precision = "HALF"
    assert CacheOptions.of_domain(settings).half_float and CacheOptions.of_domain(settings).flame_bits is None
    settings.cache_precision = "QUARTER"
    with pytest.raises(FireProblem, match="Unknown cache precision 'QUARTER'"):
        CacheOptions.of_domain(settings)


def test_temperature_and_velocity_are_written_when_something_reads_them():
    settings = _Settings()
    settings.cache_grids = set()
    assert CacheOptions.of_domain(settings).grids == ("flame",)  # a new fire material reads the flame only
    assert CacheOptions.of_domain(settings, temperature=True).grids == ("flame", "temperature")  # a blue base
    assert CacheOptions.of_domain(settings, motion_blur=True).grids == ("flame", "velocity")
    settings.cache_grids = {"TEMPERATURE"}
    assert CacheOptions.of_domain(settings).grids == ("flame", "temperature")


def test_values_rounded_to_bits_are_the_nearest_with_that_many_significant_bits():
    rng = np.random.default_rng(3)
    values = np.concatenate(
        [rng.random(2000, np.float32), rng.random(200, np.float32) * 1e-3, np.float32([0.0, 1.0, 0.5, 0.3125, 0.34375])]
    )
    for bits in (1, 3, 6):
        rounded = round_to_bits(values, bits)
        assert rounded.dtype == np.float32
        assert rounded[values == 0].tolist() == [0.0]
        # Brute force: of the values with `bits` significant bits in the value's octave [2^(e−1), 2^e] (the
        # ends included), the nearest.
        positive = values > 0
        _, exponent = np.frexp(values[positive])
        candidates = np.arange(2 ** (bits - 1), 2**bits + 1)[None, :] * 2.0 ** (exponent[:, None] - bits)
        nearest = np.abs(candidates - values[positive, None].astype(np.float64)).min(axis=1)
        error = np.abs(rounded[positive] - values[positive].astype(np.float64))
        np.testing.assert_allclose(error, nearest, rtol=0, atol=1e-12)
        assert np.all(error <= values[positive] * 2.0**-bits)
    assert round_to_bits(values, 3)[-2:].tolist() == [0.3125, 0.375]  # 1.25·2⁻², 1.375·2⁻² rounds to even
    # Three bits leave a half float's low byte zero (what Blosc then removes), from the clip's 0.01 up.
    kept = round_to_bits(values[values >= 0.01], COMPACT_FLAME_BITS).astype(np.float16)
    assert np.all(kept.view(np.uint16) & 0xFF == 0)
