"""A front made again when its surface deforms enough to matter (core/front_deformation.py, run by
core/live_spread.py each step): a strip lit at one end, its far half folded up to stand, climbs that half at
the upward speed once folded; what had caught keeps its times; a small wobble or a move of the whole strip
makes nothing again; a resumed simulation has the made-again front."""

from types import SimpleNamespace

import numpy as np
import pytest

from blender_fire_addon.core import SpreadSettings, SurfaceSource, shapes
from blender_fire_addon.core.flame_jump import SpreadingFire, SpreadingSurface
from blender_fire_addon.core.front_deformation import DEFORMATION_SHARE, deformation
from blender_fire_addon.core.live_spread import LiveSpread

SPEED, UPWARD = 0.1, 20.0
NO_FLARES = SimpleNamespace(
    detached=np.zeros(0, bool), length=np.zeros(0, np.int64), source=np.zeros(0, np.int32), base=np.zeros((0, 3))
)


def lit_strip():
    """A 2 m strip lying along x, lit at x = −1 at 0 s (it creeps 0.1 m/s: 20 s to its far end)."""
    vertices, triangles, _ = shapes.plane((2.0, 0.2), (80, 8))
    source = SurfaceSource(vertices, triangles, name="strip")
    surface = SpreadingSurface(
        "strip", vertices, triangles, settings=SpreadSettings(SPEED, upward_factor=UPWARD), burn_time=30.0
    )
    fire = SpreadingFire([surface], [])
    fire.catch(0, np.flatnonzero(np.abs(vertices[:, 0] + 1.0) < 1e-9), np.zeros(9))
    live = LiveSpread(fire, [source])
    live.attach()
    return source, live


def folded(vertices):
    """The strip's half past x = 0 folded up to stand: x → 0, z → x."""
    out = vertices.copy()
    far = vertices[:, 0] > 0
    out[far, 2], out[far, 0] = vertices[far, 0], 0.0
    return out


def move_to(source, vertices, live, time):
    source.set_geometry(vertices)
    source.begin_step(1 / 48)
    live.step(NO_FLARES, [source], time)


def test_deformation_is_the_largest_move_over_the_size_a_whole_shift_none():
    vertices, _, _ = shapes.plane((2.0, 0.2), (80, 8))
    assert deformation(vertices, vertices + (5.0, -2.0, 1.0)) == pytest.approx(0.0, abs=1e-12)
    assert deformation(vertices, folded(vertices)) > 0.3


def test_a_folded_strip_climbs_its_standing_half_and_keeps_what_had_caught():
    source, live = lit_strip()
    before = source.burn.arrival.copy()
    flat = source.vertices.copy()
    x = flat[:, 0]
    fold, top = np.abs(x) < 1e-9, np.abs(x - 1.0) < 1e-9
    assert before[top].min() - before[fold].max() == pytest.approx(1.0 / SPEED, rel=0.05)  # 10 s flat
    move_to(source, folded(flat), live, 2.0)
    assert live.refronts == 1
    after = source.burn.arrival
    caught = before <= 2.0
    np.testing.assert_array_equal(after[caught], before[caught])  # burning already: as they were
    # Standing, its 1 m climbs at 2 m/s (0.1 × 20): half a second past the fold, not 10 s.
    assert after[top].max() - after[fold].max() == pytest.approx(1.0 / (SPEED * UPWARD), rel=0.1)
    np.testing.assert_allclose(after[fold], before[fold], rtol=0.02)  # the flat half creeps as it did


def test_a_small_wobble_or_a_move_of_the_whole_strip_makes_nothing_again():
    source, live = lit_strip()
    flat = source.vertices.copy()
    wobble = flat + np.array([0.0, 0.0, 1.0]) * (0.25 * DEFORMATION_SHARE * 2.0) * np.sin(flat[:, :1] * 3)
    move_to(source, wobble, live, 1.0)
    move_to(source, flat + (3.0, 1.0, 0.5), live, 1.5)
    assert live.refronts == 0


def test_a_resumed_simulation_has_the_front_made_again():
    source, live = lit_strip()
    flat = source.vertices.copy()
    move_to(source, folded(flat), live, 2.0)
    saved = {k: np.array(v, copy=True) for k, v in live.state().items()}
    source2, live2 = lit_strip()
    source2.place(folded(flat))
    live2.set_state(live2.checked_state(saved))
    np.testing.assert_array_equal(source2.burn.arrival, source.burn.arrival)
    np.testing.assert_array_equal(live2.fire.surfaces[0].front.vertices, folded(flat))
    assert live2.refronts == 1
    move_to(source2, folded(flat), live2, 2.5)  # the same shape: nothing made again
    assert live2.refronts == 1


def test_going_back_to_a_state_from_before_the_fold_puts_the_first_front_back():
    source, live = lit_strip()
    flat = source.vertices.copy()
    start = {k: np.array(v, copy=True) for k, v in live.state().items()}  # as a preview keeps its start
    before = source.burn.arrival.copy()
    move_to(source, folded(flat), live, 2.0)
    live.set_state(live.checked_state(start))
    np.testing.assert_array_equal(live.fire.surfaces[0].front.vertices, flat)
    np.testing.assert_array_equal(source.burn.arrival, before)
    assert not live.reshaped
