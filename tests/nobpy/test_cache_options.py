"""The cache options a domain asks for: which grids, which state files (without Blender)."""

import pytest

from blender_fire_addon.bake.cache_options import STATE_EVERY_FRAME, STATE_EVERY_N, STATE_LAST, CacheOptions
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


@pytest.mark.parametrize("fields, words", [
    (dict(grids=("temperature",)), "must hold the flame grid"),
    (dict(grids=("flame", "smoke")), "Unknown cache grid 'smoke'"),
    (dict(clip=1.5), "Cache Clip must be between 0 and 1"),
    (dict(state_mode="SOMETIMES"), "Unknown state file mode"),
    (dict(state_interval=0), "needs N ≥ 1"),
])
def test_bad_options_say_what_is_wrong(fields, words):
    with pytest.raises(FireProblem, match=words):
        CacheOptions(**fields)


class _Settings:
    cache_grids = {"VELOCITY"}
    cache_precision = "FULL"
    cache_clip = 0.02
    state_files = STATE_EVERY_N
    state_interval = 3


def test_a_domains_settings_become_options():
    options = CacheOptions.of_domain(_Settings())
    assert options == CacheOptions(half_float=False, grids=("flame", "velocity"), clip=0.02,
                                   state_mode=STATE_EVERY_N, state_interval=3)
