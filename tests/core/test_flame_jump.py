"""Fire jumping between emitters (core/flame_jump.py): within the flames' reach, after a delay growing with
the distance, never through a Collision obstacle, never beyond the jump distance."""

import numpy as np
import pytest

from blender_fire_addon.core import SpreadError, SpreadSettings, shapes
from blender_fire_addon.core.flame_jump import JUMP_DELAY, Ignition, SpreadingSurface, spread_fire

SPEED = 0.2


def plank(x, name, jump=0.3):
    """A 1 m × 0.2 m horizontal plank from x to x + 1."""
    vertices, triangles, _ = shapes.plane((1.0, 0.2), (20, 4), centre=(x + 0.5, 0.0, 0.0))
    return SpreadingSurface(
        name, vertices, triangles, SpreadSettings(SPEED), burn_time=5.0, jump_distance=jump, flame_height=0.5
    )


def wall(x):
    """A vertical wall across the gap at ``x``, 1 m high and wide."""
    vertices, triangles, _ = shapes.plane((1.0, 1.0), (1, 1))
    return vertices[:, [2, 0, 1]] + [x, 0.0, 0.0], triangles


LIGHT = [Ignition("match", (0.0, 0.0, 0.0), 0.0, 0.01)]  # the first plank's far end


def test_second_plank_catches_across_a_small_gap_after_the_first_burns_there():
    first, second = plank(0.0, "first"), plank(1.1, "second")  # a 10 cm gap
    a, b = spread_fire([first, second], LIGHT)
    middle = a[np.argmin(np.linalg.norm(first.vertices - [0.5, 0.0, 0.0], axis=1))]
    assert middle == pytest.approx(0.5 / SPEED, rel=0.01)  # its own front
    near_end = a[np.argmin(np.linalg.norm(first.vertices - [1.0, 0.0, 0.0], axis=1))]
    assert near_end <= 1.0 / SPEED + 1e-9  # its own front, or the second's flames a little sooner
    start = b.min()
    # Not before the first burns within its 0.3 m reach (from x = 0.8 m), and no later than the first's end
    # plus the delay of the 10 cm gap (a third of the reach); sooner from farther back, which burns earlier.
    assert 0.8 / SPEED < start <= near_end + JUMP_DELAY * 0.1 / 0.3 + 1e-9
    farther = spread_fire([plank(0.0, "first"), plank(1.2, "second")], LIGHT)[1]
    assert farther.min() > start  # a wider gap: later
    far_end = b[np.argmin(np.linalg.norm(second.vertices - [2.1, 0.0, 0.0], axis=1))]
    assert far_end == pytest.approx(start + 1.0 / SPEED, rel=0.02)


def test_a_collision_wall_blocks_the_jump():
    first, second = plank(0.0, "first"), plank(1.1, "second")
    _, b = spread_fire([first, second], LIGHT, obstacles=[wall(1.05)])
    assert np.all(np.isinf(b))
    # A wall beside the gap, not in it, blocks nothing.
    _, b = spread_fire([plank(0.0, "first"), plank(1.1, "second")], LIGHT, obstacles=[wall(3.0)])
    assert np.all(np.isfinite(b))


def test_beyond_the_jump_distance_it_never_catches():
    first, second = plank(0.0, "first"), plank(1.35, "second", jump=0.3)  # 35 cm apart
    _, b = spread_fire([first, second], LIGHT)
    assert np.all(np.isinf(b))


def test_flames_reach_higher_than_to_the_side():
    """A plank 40 cm above the first's end (beyond the 30 cm to the side, within the 50 cm flames) catches."""
    first = plank(0.0, "first")
    above = plank(0.5, "above")
    above.vertices = above.vertices + [0.0, 0.0, 0.4]
    a, b = spread_fire([first, above], LIGHT)
    assert np.isfinite(b).all()
    assert b.min() > (0.5 - 0.3) / SPEED  # once the fire within reach of it burns


def test_an_emitter_that_does_not_spread_passes_its_fire_on():
    burning = plank(0.0, "torch")
    burning.spreads, burning.start, burning.burn_time = False, 2.0, 0.0
    target = plank(1.1, "curtain")
    _, b = spread_fire([burning, target], [])
    assert b.min() == pytest.approx(2.0 + JUMP_DELAY * 0.1 / 0.3, rel=0.02)  # all of it burns from 2 s


def test_an_ignition_off_every_surface_is_named():
    with pytest.raises(SpreadError, match='"stray".*not on any emitter'):
        spread_fire([plank(0.0, "first")], [Ignition("stray", (0.0, 0.0, 2.0), 0.0, 0.1)])
