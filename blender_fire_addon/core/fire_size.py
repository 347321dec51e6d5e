"""Fire size by Froude similarity: one set of settings for fires of any size (FireSizeSettings).

Buoyant fires of different sizes look alike when their Froude number U²/(g·D) is the same. Gravity (our
buoyancy) does not change with size, so a fire k times larger has lengths × k, speeds × √k and times × √k:
its flames are k times taller, it moves √k times faster and it puffs √k times slower (f ∝ 1/√D, as
measured on real fires). ``scaled_settings`` applies that to every length, speed and time of the settings;
``scale_factor`` finds k from the emitters' size (``footprint``) or from an asked-for flame height.

Emission rates per m² (m³) scale by k^−2.5 (k^−3.5): a fire k times larger holds as many glimmers, each
k times larger, so its cost does not grow with its size. Glimmer thickness scales with the glimmers
themselves (each keeps the k of its birth, ``GlimmerFrame.scale``), so voxelizing needs no setting. Embers
likewise: each is born at the fire's k and keeps it (core/embers.py), so ``scaled_settings`` leaves theirs as
they are.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .settings import FireSettings, FireSizeSettings
from .validation import FireSettingsError, ScaledSettingsError


@dataclass(frozen=True)
class Footprint:
    """Where the fire stands: the emitters' horizontal extent now."""

    centre: np.ndarray  # (3,) world: centre of the horizontal bounding box, at the lowest point's height
    lowest: float  # world z of the emitters' lowest point
    diameter: float  # D, metres (see footprint)


def footprint(sources) -> Footprint:
    """The fire's footprint from its sources' geometry now.

    D is the geometric mean of the horizontal bounding box's sides, √(w_x · w_y): the side of a square, the
    diameter of a disc. Each side counts as at least a quarter of the longer one, so a vertical emitter (a
    wall, a log on end) gets a size from its width instead of none.
    """
    sources = list(sources)
    if not sources:
        raise FireSettingsError("a fire's footprint needs at least one source")
    points = np.concatenate([np.asarray(src.world_vertices(), float).reshape(-1, 3) for src in sources])
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
    return Footprint(centre=centre, lowest=float(lo[2]), diameter=bounds_diameter(lo, hi))


def bounds_diameter(lo, hi) -> float:
    """D of a fire whose emitters fill the box lo … hi (see ``footprint``), metres."""
    sides = np.asarray(hi, float)[:2] - np.asarray(lo, float)[:2]
    sides = np.maximum(sides, 0.25 * sides.max())
    return max(float(np.sqrt(sides[0] * sides[1])), 1e-6)


def expected_flame_height(size: FireSizeSettings, diameter: float) -> float:
    """The mean flame height the settings give a fire ``diameter`` across, metres (for sizing a domain)."""
    fire = Footprint(centre=np.zeros(3), lowest=0.0, diameter=diameter)
    return size.reference_flame_height * scale_factor(size, fire)


def scale_factor(size: FireSizeSettings, fire_footprint: Footprint | None) -> float:
    """k: how many times larger than the reference fire this fire is."""
    if size.mode == "FIXED":
        return 1.0
    if size.mode == "FLAME_HEIGHT":
        return size.flame_height / size.reference_flame_height
    if fire_footprint is None:
        return 1.0
    return fire_footprint.diameter / size.reference_diameter


def fire_diameter(settings: FireSettings, k: float) -> float:
    """The size D of the fire the scaled settings describe, metres: k × the reference diameter."""
    return k * settings.size.reference_diameter


def scaled_settings(settings: FireSettings, k: float) -> FireSettings:
    """The settings of a fire k times the reference fire's size (Froude similarity, module docstring).

    Unchanged: counts and fractions, buoyancy (an acceleration), wind and flow primitives (the scene's
    own), the simulation step, the seed. Emission rates are scaled where they are used (births per step), and
    the embers' settings by each ember at its birth (core/embers.py).
    """
    if k == 1.0:
        return settings
    length, speed, time = k, np.sqrt(k), np.sqrt(k)
    g, f, v, p, sm = settings.glimmers, settings.field, settings.vortices, settings.puffing, settings.smoke
    changes = {
        "glimmers": {
            "length_interval": tuple(x * time for x in g.length_interval),
            "chain_step": g.chain_step * time,
            "flare_drag_time": g.flare_drag_time * time,
        },
        "field": {
            "buoyancy_max_speed": f.buoyancy_max_speed * speed,
            "noise_amplitude": f.noise_amplitude * speed,
            "noise_scale": f.noise_scale * length,
            "noise_rate": f.noise_rate / time,
        },
        "vortices": {
            "strength": v.strength * speed,
            "radius": tuple(x * length for x in v.radius),
            "lifetime": tuple(x * time for x in v.lifetime),
            "wander_rate": v.wander_rate / time,
        },
        "puffing": {"strength": p.strength * speed},
        "smoke": {
            "size": sm.size * length,
            "lifetime": tuple(x * time for x in sm.lifetime),
            "cooling_time": sm.cooling_time * time,
        },
    }
    return replace(settings, **{group: _scaled_group(settings, group, values, k) for group, values in changes.items()})


def _scaled_group(settings: FireSettings, group: str, values: dict, k: float):
    """``settings.<group>`` with ``values``; when one leaves its range, it is found and named."""
    original = getattr(settings, group)
    try:
        return replace(original, **values)
    except FireSettingsError:
        pass
    for name, scaled in values.items():
        try:
            replace(original, **{name: scaled})
        except FireSettingsError as exc:
            value = getattr(original, name)
            raise ScaledSettingsError(
                f"{group}.{name} {_shown(value)} becomes {_shown(scaled)} for a fire {k:.3g} times the size its "
                f"settings describe, outside its range ({exc})",
                group,
                name,
                value,
                scaled,
                k,
            ) from None
    return replace(original, **values)  # only together out of range (a scaled pair): raises as it is


def _shown(value) -> str:
    return f"({', '.join(f'{x:.3g}' for x in value)})" if isinstance(value, tuple) else f"{value:.3g}"


def rate_scale(k: float, dimension: int) -> float:
    """Factor on a rate per m² (dimension 2) or m³ (3) and second in a fire k times the reference."""
    return float(k) ** -(dimension + 0.5)
