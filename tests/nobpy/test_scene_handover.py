"""The hand-over between the scene reader and the engine (no bpy): step inputs, their digest, and engine
errors turned into the artist's words by class."""

import numpy as np

from blender_fire_addon.core import FireSettings, Simulation, SurfaceSource, VolumeSource, shapes
from blender_fire_addon.core.validation import FireSettingsError, MeshError, NoInsideError
from blender_fire_addon.scene.inputs import SourceGeometry, StepInput, apply_step
from blender_fire_addon.scene.problems import FireProblem, problem_from, stopped_by


def test_a_step_input_moves_every_kind_of_source_the_same_way():
    plane_v, plane_t, _ = shapes.plane((0.5, 0.5))
    box_v, box_t, _ = shapes.box((0.2, 0.2, 0.2))
    surface = SurfaceSource(plane_v, plane_t, glimmers_per_step=(1, 1))
    volume = VolumeSource(box_v, box_t, glimmers_per_step=(1, 1))
    sim = Simulation(FireSettings(), [surface, volume])
    moved = np.eye(4)
    moved[:3, 3] = (0.0, 0.0, 2.0)
    inputs = StepInput(
        FireSettings(),
        [(3, 3), (4, 4)],
        [SourceGeometry(plane_v + (1.0, 0.0, 0.0), plane_t), SourceGeometry(transform=moved)],
    )
    apply_step(sim, inputs)
    sim.step(inputs.settings)
    assert surface.glimmers_per_step == (3, 3) and volume.glimmers_per_step == (4, 4)
    np.testing.assert_allclose(surface.geometry().vertices, plane_v + (1.0, 0.0, 0.0))
    np.testing.assert_allclose(volume.geometry().transform, moved)


def test_equal_inputs_have_equal_digests():
    vertices, triangles, _ = shapes.plane((0.5, 0.5))

    def inputs(shift=0.0, counts=(3, 5), seed=0):
        return StepInput(FireSettings(seed=seed), [counts], [SourceGeometry(vertices + shift, triangles)])

    assert inputs().digest() == inputs().digest()
    assert (
        len({inputs().digest(), inputs(shift=1e-6).digest(), inputs(counts=(3, 6)).digest(), inputs(seed=1).digest()})
        == 4
    )


def test_engine_errors_become_problems_by_class():
    assert "has no inside to burn" in str(problem_from(NoInsideError("x has no inside"), '"Plane"'))
    assert str(problem_from(MeshError("no area"), '"Plane"')) == '"Plane" cannot burn: no area'
    assert str(problem_from(FireSettingsError("thickness must be > 0"), "The density settings")) == (
        "The density settings are out of range: thickness must be > 0"
    )
    same = FireProblem("already in words")
    assert problem_from(same, "anything") is same
    assert stopped_by(OSError(28, "No space left on device"), 4) == (
        "The bake stopped at frame 4: cannot write to the cache folder (No space left on device)"
    )
    assert stopped_by(MemoryError(), 2).endswith("out of memory; lower the resolution")
