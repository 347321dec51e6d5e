"""A saved state's obstacles are checked with the rest of it before anything is restored: damaged obstacle data
raises StateError (a bake then replays) and leaves the simulation as it was."""

import numpy as np
import pytest

from blender_fire_addon.core import FireSettings, Obstacle, ObstacleSettings, Simulation, SurfaceSource, shapes
from blender_fire_addon.core.validation import StateError


def _scene(deforming: bool):
    source = SurfaceSource(*shapes.plane((0.5, 0.5), (4, 4))[:2], glimmers_per_step=(10, 10))
    vertices, triangles = shapes.box((0.3, 0.3, 0.1), (0.0, 0.0, 0.5))[:2]
    box = Obstacle(vertices, triangles, settings=ObstacleSettings())
    sim = Simulation(FireSettings(seed=4), [source], obstacles=[box])
    for step in range(4):
        if deforming:
            box.set_geometry(vertices * (1.0 + 0.02 * step))
        sim.step()
    return sim


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def _damages(state):
    def without(key):
        return {k: v for k, v in state.items() if k != key}

    yield "no transform", without("obstacle0/transform")
    yield "no vertices", without("obstacle0/vertices")
    yield "a transform of text", {**state, "obstacle0/transform": np.array("x")}
    yield "a singular transform", {**state, "obstacle0/transform": np.zeros((4, 4))}
    yield "vertices that are not finite", {**state, "obstacle0/vertices": state["obstacle0/vertices"] * np.nan}
    yield "triangles outside the vertices", {**state, "obstacle0/triangles": state["obstacle0/triangles"] + 10**6}
    yield "field vertices of another count", {**state, "obstacle0/field_vertices": state["obstacle0/vertices"][:-1]}
    yield "no impact pressure", without("obstacle0/pressure/pressure")
    yield "impacts of another shape", {**state, "obstacle0/pressure/impacts": np.zeros((2, 2, 2))}
    if "obstacle0/field/values" in state:
        yield "a deforming field without values", without("obstacle0/field/values")
        yield "a deforming field of bad numbers", {**state, "obstacle0/field/numbers": np.zeros(5)}


@pytest.fixture(scope="module", params=[False, True], ids=["rigid", "deforming"])
def scene(request):
    """(a simulation, a state saved a step before where it is now): one per kind, shared (building an
    obstacle's field is the slow part); a refused state changes nothing, so the tests may share it."""
    sim = _scene(request.param)
    saved = sim.state_dict()
    sim.step()
    return sim, saved


def test_damaged_obstacle_data_is_refused_and_changes_nothing(scene):
    sim, saved = scene
    for what, damaged in _damages(saved):
        before = sim.state_dict()
        with pytest.raises(StateError, match="obstacle0/"):
            sim.load_state_dict(damaged)
        assert _same(sim.state_dict(), before), what
        sim.step()  # and it still runs


def test_a_good_obstacle_state_still_restores_exactly(scene):
    sim, saved = scene
    sim.load_state_dict(saved)
    assert _same(sim.state_dict(), saved)
