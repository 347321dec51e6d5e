"""Small scene builders shared by the core tests, and a comparison of settings."""

from dataclasses import fields, is_dataclass

import numpy as np

from blender_fire_addon.core import (
    FieldSettings,
    FireSettings,
    FireSizeSettings,
    FlowPrimitive,
    GlimmerSettings,
    PuffSettings,
    Simulation,
    SurfaceSource,
    VolumeSource,
    VortexParticleSettings,
    shapes,
)

CALM_FIELD = FieldSettings(buoyancy=0.0, noise_amplitude=0.0)
NO_VORTICES = VortexParticleSettings(rate=0.0)
AS_GIVEN = FireSizeSettings(mode="FIXED")
"""The settings taken as they are, whatever the sources' size (no Froude scaling)."""
NO_PUFFING = PuffSettings(strength=0.0)


def calm_settings(*, wind=(0.0, 0.0, 0.0), glimmers=None, time_step=0.01, seed=0, **field_changes) -> FireSettings:
    """A field with only what the test asks for: no buoyancy, noise, vortex particles or puffing by default,
    and the settings unscaled."""
    field = FieldSettings(**{"buoyancy": 0.0, "noise_amplitude": 0.0, "wind": wind, **field_changes})
    return FireSettings(
        time_step=time_step,
        seed=seed,
        glimmers=glimmers or GlimmerSettings(),
        field=field,
        vortices=NO_VORTICES,
        size=AS_GIVEN,
        puffing=NO_PUFFING,
    )


def busy_scene(seed=11) -> Simulation:
    """A simulation with some of everything: flow primitives, vortex particles, a fuel-mapped surface source
    and a volume source."""
    settings = FireSettings(
        seed=seed,
        field=FieldSettings(
            primitives=(FlowPrimitive("VORTEX", (0, 0, 0.6), 1.0, 0.8), FlowPrimitive("SINK", (0.3, 0, 1.0), 0.5, 0.5))
        ),
        vortices=VortexParticleSettings(rate=60.0),
    )
    vertices, tris, uvs = shapes.plane((1, 1), (6, 6))
    fuel = np.random.default_rng(0).random((16, 16))
    # One source emits at a rate, the other a count per step: both stay deterministic.
    sources = [
        SurfaceSource(vertices, tris, uvs=uvs, fuel_map=fuel, glimmer_rate=1200.0),
        VolumeSource(*shapes.box((0.3, 0.3, 0.3), (0, 0, 0.2))[:2], glimmers_per_step=(2, 5)),
    ]
    return Simulation(settings, sources)


def chi_square(observed, expected) -> float:
    """Pearson's statistic Σ (O − E)² / E over bins."""
    observed, expected = np.asarray(observed, float), np.asarray(expected, float)
    return float(((observed - expected) ** 2 / expected).sum())


def chi_square_limit(dof: int, z: float = 3.72) -> float:
    """Upper quantile of the chi-square distribution with ``dof`` degrees of freedom (Wilson–Hilferty; z = 3.72
    is the normal quantile for p = 1e-4, so a seeded test that passes is not passing by luck)."""
    c = 2.0 / (9.0 * dof)
    return dof * (1.0 - c + z * c**0.5) ** 3


def assert_same_settings(a, b, path="settings", rtol=1e-9, atol=1e-12):
    """Every number of two settings dataclasses equal within ``rtol``/``atol`` (a property's float32 rounding,
    say), everything else equal."""
    if is_dataclass(a):
        for f in fields(a):
            assert_same_settings(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}", rtol, atol)
    elif isinstance(a, (int, float, tuple)) and not isinstance(a, bool) and np.asarray(a).dtype.kind in "if":
        assert np.allclose(a, b, rtol=rtol, atol=atol), f"{path}: {a} != {b}"
    else:
        assert a == b, path
