"""Restoring a saved state checks it first: a state that does not fit raises StateError and changes nothing."""

import json

import numpy as np
import pytest

from blender_fire_addon.core import Simulation, SurfaceSource, shapes
from blender_fire_addon.core.validation import FireSettingsError, StateError
from tests.support.settings import busy_scene


@pytest.fixture(scope="module")
def saved():
    sim = busy_scene()
    for _ in range(12):
        sim.step()
    assert len(sim.glimmers) > 20 and len(sim.vortex_particles) > 0
    return sim.state_dict()


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def _meta_with(state, **changes):
    meta = json.loads(str(state["meta"]))
    meta.update(changes)
    return np.array(json.dumps(meta))


def _corruptions(state):
    """(what is wrong, the damaged state) for each kind of damage."""
    glimmers_n = len(state["glimmers/age"])
    bad_rng = json.loads(str(state["meta"]))["rng"]
    bad_rng = {**bad_rng, "state": {"state": "not a number", "inc": 1}}
    yield "a missing array", {k: v for k, v in state.items() if k != "glimmers/mass"}
    yield "one array shorter", {**state, "glimmers/timer": state["glimmers/timer"][:-1]}
    yield "a chain of another capacity", {**state, "glimmers/chain": state["glimmers/chain"][:, :2]}
    yield "a vector of the wrong width", {**state, "glimmers/base": state["glimmers/base"][:, :2]}
    yield "vortex arrays that disagree", {**state, "vortices/radius": state["vortices/radius"][:-1]}
    yield "text instead of numbers", {**state, "glimmers/age": np.array(["x"] * glimmers_n)}
    yield "a value that is not finite", {**state, "glimmers/mass": np.full(glimmers_n, np.nan)}
    yield "a source index out of range", {**state, "glimmers/source": np.full(glimmers_n, 5, np.int32)}
    yield "an anchor outside its mesh", {**state, "glimmers/anchor_index": np.full(glimmers_n, 10**6)}
    yield "triangles outside the vertices", {**state, "source0/triangles": state["source0/triangles"] + 10**6}
    yield "a transform that is not 4×4", {**state, "source1/transform": np.eye(3)}
    yield "meta that is not JSON", {**state, "meta": np.array("{not json")}
    yield "a bad generator state", {**state, "meta": _meta_with(state, rng=bad_rng)}
    yield "no generator state", {**state, "meta": _meta_with(state, rng=None)}
    yield "no smoke generator state", {**state, "meta": _meta_with(state, smoke_rng=None)}
    yield "no smoke arrays", {k: v for k, v in state.items() if not k.startswith("smoke/")}
    yield "no obstacle count", {**state, "meta": _meta_with(state, obstacle_count=None)}
    yield "a negative step index", {**state, "meta": _meta_with(state, step_index=-3)}
    yield "another version", {**state, "meta": _meta_with(state, version=99)}


@pytest.mark.parametrize("index", range(19))
def test_a_state_that_does_not_fit_is_refused_and_changes_nothing(saved, index):
    what, damaged = list(_corruptions(saved))[index]
    sim = busy_scene()
    for _ in range(3):
        sim.step()
    before = sim.state_dict()
    with pytest.raises(StateError):
        sim.load_state_dict(damaged)
    assert _same(sim.state_dict(), before), what
    sim.step()  # and it still runs


def test_state_errors_are_settings_errors_and_name_the_array(saved):
    assert issubclass(StateError, FireSettingsError)
    with pytest.raises(StateError, match=r"glimmers/timer in the saved state has shape \(\d+,\), expected \(\d+\)"):
        busy_scene().load_state_dict({**saved, "glimmers/timer": saved["glimmers/timer"][:-1]})


def test_a_state_of_fewer_sources_is_refused(saved):
    other = Simulation(busy_scene().settings, [SurfaceSource(*shapes.plane()[:2])])
    with pytest.raises(StateError, match="saved state has 2 sources, this simulation has 1"):
        other.load_state_dict(saved)


def test_a_good_state_still_restores_exactly(saved):
    sim = busy_scene()
    sim.load_state_dict(saved)
    assert _same(sim.state_dict(), saved)
