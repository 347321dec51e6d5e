"""The scene's gravity in the fire (FieldSettings.gravity): which way it rises and how strongly.

Hot gas rises because gravity pulls the cold air round it down harder: buoyancy is gravity's, so it turns
and scales with the scene's (Blender's *Scene › Gravity*, as its particles and Mantaflow's smoke do). The
settings describe the fire under standard gravity (9.81 m/s²); under gravity r times as strong, by Froude
similarity at a fixed size (speeds ∝ √(g·D), times ∝ √(D/g)):

* buoyancy (an acceleration) × r, the rising speed × √r, and the chain step × 1/√r, so a chain of a given
  length reaches about as high (measured: the flames 0.8 times as high at r = 0.2, tests/core/test_gravity.py);
* puffing (the buoyant ring vortex) √r times as fast and as strong;
* embers fall r times as fast (fall speed = g · drag time).

With the scene's gravity off (r = 0) nothing rises or puffs: the glimmers burn where they are born, moved
only by the wind, the turbulence and the fields. The direction is ``FieldSettings.up``, against gravity:
buoyancy, the puffing rings, the fire's footprint (fire_size.footprint) and the embers' fall follow it.
"""

from __future__ import annotations

import math
from dataclasses import replace

from .settings import FireSettings
from .validation import FireSettingsError

STANDARD_GRAVITY = 9.81
"""m/s²: the gravity the settings describe (Blender's default scene gravity)."""


def gravity_ratio(settings: FireSettings) -> float:
    """r: the scene's gravity over STANDARD_GRAVITY. Blender stores gravity in single precision, so its default
    −9.81 reads 9.8100004…: within a millionth of standard counts as standard (a setting at its limit stays in
    range under the default gravity)."""
    r = math.sqrt(sum(g * g for g in settings.field.gravity)) / STANDARD_GRAVITY
    return 1.0 if abs(r - 1.0) < 1e-6 else r


def under_gravity(settings: FireSettings) -> FireSettings:
    """The settings under the scene's gravity (module docstring); unchanged under standard gravity."""
    r = gravity_ratio(settings)
    if abs(r - 1.0) < 1e-9:
        return settings
    f, g, p, e = settings.field, settings.glimmers, settings.puffing, settings.embers
    if r == 0.0:
        changes = {
            "field": replace(f, buoyancy=0.0),
            "puffing": replace(p, strength=0.0),
            "embers": replace(e, fall_speed=0.0),
        }
        return replace(settings, **changes)
    root = math.sqrt(r)
    try:
        changes = {
            "field": replace(f, buoyancy=f.buoyancy * r, buoyancy_max_speed=f.buoyancy_max_speed * root),
            "glimmers": replace(g, chain_step=g.chain_step / root),
            "puffing": replace(p, strength=p.strength * root, frequency=p.frequency * root),
            "embers": replace(e, fall_speed=e.fall_speed * r),
        }
    except FireSettingsError as exc:
        raise FireSettingsError(
            f"the scene's gravity ({r * STANDARD_GRAVITY:.3g} m/s², {r:.3g} × standard) takes a setting out of "
            f"its range: {exc}"
        ) from None
    return replace(settings, **changes)
