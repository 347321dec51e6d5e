"""Small scene builders shared by the core tests."""

from blender_fire_addon.core import FieldSettings, FireSettings, GlimmerSettings, VortexParticleSettings

CALM_FIELD = FieldSettings(buoyancy=0.0, noise_amplitude=0.0)
NO_VORTICES = VortexParticleSettings(per_step=(0, 0))


def calm_settings(*, wind=(0.0, 0.0, 0.0), glimmers=None, time_step=0.01, seed=0, **field_changes) -> FireSettings:
    """A field with only what the test asks for: no buoyancy, noise or vortex particles by default."""
    field = FieldSettings(**{"buoyancy": 0.0, "noise_amplitude": 0.0, "wind": wind, **field_changes})
    return FireSettings(time_step=time_step, seed=seed, glimmers=glimmers or GlimmerSettings(), field=field,
                        vortices=NO_VORTICES)
