"""Small scene builders shared by the core tests."""

from blender_fire_addon.core import (
    FieldSettings,
    FireSettings,
    FireSizeSettings,
    GlimmerSettings,
    PuffSettings,
    VortexParticleSettings,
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
    return FireSettings(time_step=time_step, seed=seed, glimmers=glimmers or GlimmerSettings(), field=field,
                        vortices=NO_VORTICES, size=AS_GIVEN, puffing=NO_PUFFING)
