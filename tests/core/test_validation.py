"""Bad parameters raise one clear error naming the parameter and the allowed range."""

import math

import numpy as np
import pytest

from blender_fire_addon.core import (
    FieldSettings,
    FireSettings,
    FireSettingsError,
    FlowPrimitive,
    GlimmerSettings,
    ImageMap,
    Simulation,
    SurfaceSource,
    VolumeSource,
    VortexParticleSettings,
    shapes,
)

PLANE = shapes.plane()[:2]


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: FireSettings(time_step=0.0), r"time_step must be in \(0, 10\], got 0.0"),
        (lambda: FireSettings(time_step=math.nan), r"time_step must be a finite number in \(0, 10\], got nan"),
        (lambda: FireSettings(time_step=-0.1), r"time_step must be in \(0, 10\]"),
        (lambda: FireSettings(seed=-1), r"seed must be in \[0, "),
        (lambda: FireSettings(seed=1.5), r"seed must be a whole number"),
        (lambda: FireSettings(max_glimmers=-5), r"max_glimmers must be in \[0, "),
        (lambda: GlimmerSettings(max_length=(0, 8)), r"max_length min must be in \[1, 64\], got 0"),
        (lambda: GlimmerSettings(max_length=(9, 8)), r"max_length min must not exceed its max"),
        (lambda: GlimmerSettings(max_length=8), r"max_length must be a \(min, max\) pair"),
        (lambda: GlimmerSettings(length_interval=(0.0, 0.1)), r"length_interval min must be in \(0, 60\]"),
        (lambda: GlimmerSettings(attached_fraction=1.2), r"attached_fraction must be in \[0, 1\], got 1.2"),
        (lambda: GlimmerSettings(chain_step=math.inf), r"chain_step must be a finite number"),
        (lambda: GlimmerSettings(speed_multiplier=(-1, 1)), r"speed_multiplier min must be in \[0, 100\]"),
        (lambda: FieldSettings(wind=(1, 2)), r"wind must be 3 finite numbers"),
        (lambda: FieldSettings(wind=(1, math.nan, 2)), r"wind must be 3 finite numbers"),
        (lambda: FieldSettings(noise_scale=0), r"noise_scale must be in \(0, "),
        (lambda: FieldSettings(noise_octaves=0), r"noise_octaves must be in \[1, 6\]"),
        (lambda: FieldSettings(buoyancy_max_speed=0), r"buoyancy_max_speed must be in \(0, "),
        (lambda: FieldSettings(primitives=("vortex",)), r"primitives must hold FlowPrimitive values"),
        (lambda: FlowPrimitive("WHIRL"), r"flow primitive kind must be one of SOURCE, SINK, VORTEX"),
        (lambda: FlowPrimitive("SOURCE", radius=0.0), r"flow primitive radius must be in \(0, "),
        (lambda: FlowPrimitive("VORTEX", axis=(0, 0, 0)), r"axis must be a non-zero vector"),
        (lambda: FlowPrimitive("VORTEX", radius=1.0, core_radius=2.0), r"core_radius must be in \(0, 1.0\]"),
        (lambda: VortexParticleSettings(per_step=(-1, 2)), r"vortex per_step min must be in \[0, 10000\]"),
        (lambda: VortexParticleSettings(lifetime=(0, 1)), r"vortex lifetime min must be in \(0, "),
        (lambda: SurfaceSource(*PLANE, glimmers_per_step=(-3, 5)), r"glimmers_per_step min must be in \[0, "),
        (lambda: SurfaceSource(np.zeros((0, 3)), np.zeros((0, 3), int)), r"vertices must be a non-empty \(N, 3\)"),
        (lambda: SurfaceSource(PLANE[0], np.zeros((0, 3), int)), r"must have at least one triangle"),
        (lambda: SurfaceSource(PLANE[0], PLANE[1] + 1000), r"triangle indices must be in \[0, "),
        (lambda: SurfaceSource(np.zeros((3, 3)), [[0, 1, 2]]), r"has no area"),
        (lambda: SurfaceSource(*PLANE, propagation_time=-1), r"propagation_time must be in \[0, "),
        (lambda: SurfaceSource(*PLANE, uvs=np.zeros((3, 2))), r"uvs must be \(V, 2\) per vertex"),
        (lambda: ImageMap(np.zeros(5), "fuel"), r"fuel must be a 2D greyscale image"),
        (lambda: ImageMap(np.full((2, 2), np.nan), "fuel"), r"fuel holds NaN"),
        (lambda: VolumeSource(*PLANE), r"has no inside"),
        (lambda: Simulation(FireSettings(), ["not a source"]), r"sources must be SurfaceSource, VolumeSource or"),
        (lambda: Simulation({"seed": 1}, []), r"settings must be a FireSettings"),
    ],
)
def test_bad_values_name_the_parameter_and_the_range(build, message):
    with pytest.raises(FireSettingsError, match=message):
        build()


def test_a_count_function_returning_a_negative_number_is_reported_when_called():
    src = SurfaceSource(*PLANE, glimmers_per_step=lambda t: -2)
    with pytest.raises(FireSettingsError, match=r"glimmers_per_step\(0.5\) must be in \[0, "):
        src.count_for_step(np.random.default_rng(), 0.5, 0.01)


def test_the_error_is_a_value_error_so_callers_can_catch_it_generically():
    assert issubclass(FireSettingsError, ValueError)
