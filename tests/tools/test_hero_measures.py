"""The hero look's edge measures on rows made to order (tests/support/hero_look.py): a crisp edge in front
of a gradient across the body is soft to ``edge_climb`` (it climbs to the row's peak) and crisp to
``edge_rise`` (it rises to the edge's own top); a dim shoulder beside the body is soft to both."""

import numpy as np

from tests.support import hero_look


def _row(*pieces):
    return np.concatenate([np.zeros(20), *pieces, np.zeros(20)])


def test_a_crisp_edge_before_a_gradient_is_crisp_to_the_rise_and_soft_to_the_climb():
    # The left edge jumps to 0.7 in two pixels, then the body brightens to 1 over 40; the right edge is a
    # jump from 1 to nothing.
    row = _row([0.35], np.linspace(0.7, 1.0, 40), np.ones(40))
    climb = hero_look.edge_climb(row, smoothing=1)
    rise = hero_look.edge_rise(row, smoothing=1)
    assert climb["width"] == rise["width"] == 81
    assert climb["left"] > 0.3  # 10 % to 90 % of the row's peak: across most of the gradient
    assert rise["left"] <= 2 / 81  # 10 % to 90 % of the edge's own top, where the gradient levels off
    assert climb["right"] == rise["right"] == 0.0


def test_a_dim_shoulder_beside_the_body_counts_as_soft_to_both():
    # A side tongue at 30 % of the peak, 20 pixels wide, sits against the body's left edge.
    row = _row(np.full(20, 0.3), np.ones(60))
    climb = hero_look.edge_climb(row, smoothing=1)
    rise = hero_look.edge_rise(row, smoothing=1)
    assert climb["left"] >= 0.2 and rise["left"] >= 0.2, (climb, rise)


def test_sample_noise_does_not_end_a_soft_rise_early():
    # A linear ramp over 40 pixels with ±1 % noise: the rise runs over most of it, not to the first wiggle.
    rng = np.random.default_rng(1)
    row = _row(np.linspace(0.02, 1.0, 40) + rng.uniform(-0.01, 0.01, 40), np.ones(40))
    rise = hero_look.edge_rise(row, smoothing=1)
    assert rise["left"] >= 0.3, rise


def test_a_one_pixel_wisp_above_the_flame_does_not_move_its_rows():
    mask = np.zeros((100, 80), bool)
    mask[40:90, 20:60] = True  # the flame: rows 40–89
    rows = hero_look.flame_rows(mask)
    mask[5:40, 33] = True  # a faint wisp one pixel wide rising from its top to near the picture's
    mask[10:40, 47:49] = True  # and one two pixels wide beside it, on the same rows
    assert hero_look.flame_rows(mask) == rows == [round(89 - s * 49) for s in (0.3, 0.45, 0.6)]
    mask[30:40, 30:33] = True  # three pixels wide: flame, the top moves up to it
    assert hero_look.flame_rows(mask)[2] < rows[2]
