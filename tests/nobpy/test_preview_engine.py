"""The live preview's engine side: its simulation and its cache of states (no bpy)."""

import numpy as np
import pytest

from blender_fire_addon.core import FireSettings, SurfaceSource, shapes
from blender_fire_addon.preview.cache import StateCache
from blender_fire_addon.preview.simulation import PreviewSimulation, settle_frames
from blender_fire_addon.scene.inputs import SourceGeometry, StepInput


def _engine(cache_bytes=64 << 20):
    vertices, triangles = shapes.plane((0.6, 0.6))[:2]
    settings = FireSettings(seed=2, time_step=1 / 48)
    surface = SourceGeometry(np.asarray(vertices, float), np.asarray(triangles, np.int64))
    inputs = StepInput(settings, [(12, 20)], [surface])
    simulation = PreviewSimulation(
        settings,
        [SurfaceSource(vertices, triangles, glimmers_per_step=(12, 20))],
        frame_start=1,
        steps_per_frame=2,
        cache_bytes=cache_bytes,
    )
    return simulation, inputs


def test_the_cache_stays_within_its_memory_and_thins_evenly():
    simulation, inputs = _engine()
    simulation.go_to(40, inputs)
    one_state = simulation.cache.nbytes
    simulation.invalidate()
    cap = 12 * one_state
    simulation.cache.set_max_bytes(cap)
    first_pass = {}
    for frame in range(1, 101):
        simulation.go_to(frame, inputs)
        assert simulation.cache.nbytes <= cap
        if frame in (20, 55):
            first_pass[frame] = simulation.sim.glimmers.chain.copy()
    frames = simulation.cache.frames
    assert 6 <= len(frames) < 100 and frames[-1] == 100
    assert max(np.diff([0, *frames])) <= 3 * 100 / len(frames)  # spread over the timeline, no big hole
    for frame in (20, 55):  # evicted or not: reached again, the same chains
        simulation.go_to(frame, inputs)
        assert np.array_equal(simulation.sim.glimmers.chain, first_pass[frame])


def test_a_still_emitters_arrays_are_cached_once():
    cache = StateCache(1 << 30, first_frame=0)
    vertices = np.random.default_rng(0).random((5000, 3))
    for frame in range(1, 11):
        cache.store(
            frame, {"source0/vertices": vertices, "glimmers/age": np.full(100, frame / 10)}, digest=b"", exact=True
        )
    assert cache.nbytes == vertices.nbytes + 10 * 100 * 8
    with pytest.raises(ValueError):  # restored states may alias cached arrays: they must stay intact
        cache.get(3).state["glimmers/age"][0] = 1.0


def test_a_far_jump_settles_the_fire_instead_of_simulating_everything():
    simulation, inputs = _engine()
    settle = settle_frames(inputs.settings, 2)
    simulation.go_to(500, inputs)
    assert simulation.steps_taken == settle * 2 < 500 * 2
    assert not simulation.exact and len(simulation.sim.glimmers) > 200
    # Playing on from a settled frame stays consistent with it; the start is exact.
    simulation.go_to(501, inputs)
    assert simulation.steps_taken == (settle + 1) * 2
    fresh, _ = _engine()
    fresh.go_to(1, inputs)
    assert fresh.exact and fresh.steps_taken == 2
