"""The artist's controls: a handful of knobs in an artist's words, mapped onto the paper's parameters.

The paper's parameters (glimmer chains, growth intervals, turbulence, puffing, the density profile) say how
the model works, not what an artist wants from a fire. Five controls say that instead. Each is a factor,
neutral at 1, applied on top of the paper's parameters when the engine's settings are built for a step
(``scene/engine_settings``): at 1 a fire is exactly what its paper-level settings make it, so files and presets
made with those keep their look, and a paper-level setting changed under *Advanced* still acts (the factor
multiplies whatever it is). Factors apply to the reference fire's settings, before Fire Size scales them to this
fire (core/fire_size: every mapping below is a product, so the order does not matter).

Each control, its goal, and the paper's parameters it multiplies by its factor f (unless said):

* **Flame Height** (taller or shorter tongues): ``glimmers.chain_step``. A chain's segment is the step × the gas
  speed, so the chain's length, and the tongue's height, follow it.
* **Wildness** (a calm or a wild fire): ``field.noise_amplitude``, ``vortices.strength``, ``puffing.strength``;
  the spread of ``glimmers.speed_multiplier`` about its middle; ``glimmers.attached_fraction`` a → a^f (more
  flares; a candle's 1 stays 1).
* **Flame Density** (a thin or a full fire): the emitters' glimmer rates, more tongues in the same place
  (``emission_factor``).
* **Temperature** (a cooler, redder or a hotter, yellower fire): ``density.amplitude`` (young gas denser: more of
  it climbs the fire material's colour ramp towards its yellow-white core), ``density.age_along_chain`` ÷ f (gas
  stays young further up the flame), ``density.temperature_range`` (the kelvins a Blackbody reads; the material's
  Blue Base reads the youth against the domain's own range, so a hotter fire's base is bluer).
* **Flicker Speed** (a lazy or a nervous fire): ``glimmers.length_interval`` ÷ f, ``field.noise_rate``,
  ``puffing.frequency``, ``vortices.wander_rate``; and the emitters' glimmer rates × f: a glimmer lives a number
  of growth intervals, so quicker glimmers live 1/f as long, and f times as many are born to keep as many alive
  (the same fire, only quicker, not a thinner one).

Smoke, the sixth control in the panel, is the smoke's amount itself (``SmokeSettings.amount``: 0 none, 1 a sooty
wood fire's plume): it needs no mapping, and a factor on a Quick Fire's 0 would do nothing.

Values a factor would push out of their range are clamped to it (an attached share ≤ 1, an age along the chain
≤ 1, a speed multiplier ≥ 0); the others are checked by the settings' own validation as usual.

The other way round, ``controls_for`` and ``paper_settings`` express a fire made with the paper's parameters (a
shipped preset, tools/make_presets) through the controls: the factors that say how it differs from the default
fire, and the paper-level remainder under *Advanced* with which the controls give the engine the same settings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from .density import DensitySettings
from .settings import FireSettings
from .validation import check_number

CONTROL_RANGE = (0.0, 10.0)
"""Every control is a factor in this range (0 is allowed where it means something: no flicker is not one)."""


@dataclass(frozen=True)
class ArtistControls:
    """The artist's factors, each neutral at 1 (see the module's table)."""

    flame_height: float = 1.0
    """× the tongues' height (chain step)."""
    wildness: float = 1.0
    """× the turbulence, vortices, puffing, the glimmers' speed spread and flares."""
    flame_density: float = 1.0
    """× the emitters' glimmer rates."""
    temperature: float = 1.0
    """× the young gas's density and the kelvins; ÷ the ageing along a chain."""
    flicker_speed: float = 1.0
    """× how fast everything changes (÷ the growth intervals)."""

    def __post_init__(self):
        low, high = CONTROL_RANGE
        for f in fields(self):
            value = check_number(f.name, getattr(self, f.name), low=low, high=high)
            object.__setattr__(self, f.name, value)
        for name in ("flame_height", "flicker_speed"):  # a chain step or a growth interval of 0 is no fire
            if getattr(self, name) <= 0:
                check_number(name, getattr(self, name), low=0, high=high, low_open=True)

    @property
    def neutral(self) -> bool:
        return all(getattr(self, f.name) == 1.0 for f in fields(self))


def _spread(pair: tuple, factor: float) -> tuple:
    """A (min, max) range widened (factor > 1) or narrowed about its middle, kept ≥ 0."""
    middle, half = (pair[0] + pair[1]) / 2, (pair[1] - pair[0]) / 2
    return (max(0.0, middle - half * factor), middle + half * factor)


def fire_settings(settings: FireSettings, controls: ArtistControls) -> FireSettings:
    """``settings`` with the artist's factors applied (the module's table; Flame Density is on the emitters'
    rates, ``emission_factor``)."""
    if controls.neutral:
        return settings
    g, f, v, p = settings.glimmers, settings.field, settings.vortices, settings.puffing
    h, w, speed = controls.flame_height, controls.wildness, controls.flicker_speed
    return settings.replace(
        glimmers={
            "chain_step": g.chain_step * h,
            "speed_multiplier": _spread(g.speed_multiplier, w),
            "attached_fraction": min(1.0, g.attached_fraction**w) if w > 0 else 1.0,
            "length_interval": tuple(x / speed for x in g.length_interval),
        },
        field={"noise_amplitude": f.noise_amplitude * w, "noise_rate": f.noise_rate * speed},
        vortices={"strength": v.strength * w, "wander_rate": v.wander_rate * speed},
        puffing={"strength": p.strength * w, "frequency": p.frequency * speed},
    )


def density_settings(density: DensitySettings, controls: ArtistControls) -> DensitySettings:
    """``density`` with the Temperature factor applied (the module's table)."""
    t = controls.temperature
    if t == 1.0:
        return density
    age_along = min(1.0, density.age_along_chain / t) if t > 0 else 1.0
    return replace(
        density,
        amplitude=density.amplitude * t,
        age_along_chain=age_along,
        temperature_range=tuple(x * t for x in density.temperature_range),
    )


def emission_factor(controls: ArtistControls) -> float:
    """The factor on every emitter's glimmer rate: Flame Density, times Flicker Speed (which shortens the glimmers'
    lives by as much: the module's table)."""
    return controls.flame_density * controls.flicker_speed


def _shown(value: float) -> float:
    """A factor as an artist reads it: three significant digits."""
    return float(f"{value:.3g}")


def _ratio(value: float, default: float) -> float | None:
    return value / default if value > 0 and default > 0 else None


def _geometric_mean(ratios) -> float:
    ratios = [r for r in ratios if r is not None]
    return math.exp(sum(math.log(r) for r in ratios) / len(ratios)) if ratios else 1.0


def controls_for(
    settings: FireSettings, density: DensitySettings, default: FireSettings, default_density: DensitySettings
) -> ArtistControls:
    """The factors that say how ``settings`` and ``density`` (paper-level, the controls at 1) differ from the
    default ones, each read from the paper's parameters it drives (the module's table), three digits:

    * Flame Height: the chain step over the default's.
    * Wildness: the geometric mean of the turbulence's amplitude, the vortices' strength (when there are any) and
      the puffing's (when it puffs), each over the default's, where both are above 0.
    * Temperature: the young gas's kelvins over the default's.
    * Flicker Speed: the default's growth intervals over these (geometric mean of both ends).
    * Flame Density: 1 / Flicker Speed (not rounded), so the emitters' births stay as they were (their rates
      are their own).

    Each is kept where ``paper_settings`` can carry the rest exactly: Wildness no lower than a speed range's half
    width over its middle (its remainder's range would cross 0), Temperature no higher than 1 / the ageing along
    the chain (its remainder's would pass 1); and within CONTROL_RANGE."""
    low, high = 0.01, CONTROL_RANGE[1]
    g, d = settings.glimmers, default.glimmers

    def bounded(value, floor=low, ceiling=high):
        return min(max(_shown(value), floor), ceiling)

    height = bounded(g.chain_step / d.chain_step)
    flicker = bounded(_geometric_mean(a / b for a, b in zip(d.length_interval, g.length_interval)))
    wild_ratios = [_ratio(settings.field.noise_amplitude, default.field.noise_amplitude)]
    if settings.vortices.rate > 0:
        wild_ratios.append(_ratio(settings.vortices.strength, default.vortices.strength))
    wild_ratios.append(_ratio(settings.puffing.strength, default.puffing.strength))
    lo, hi = g.speed_multiplier
    calmest = (hi - lo) / (hi + lo) if hi > 0 else 0.0  # half width over middle
    # Three decimals, rounded up (past the float32 properties' rounding): the remainder's range stays ≥ 0.
    calmest = math.ceil(calmest * 1000 - 1e-4) / 1000
    wildness = bounded(_geometric_mean(wild_ratios), floor=max(low, calmest))
    hottest = high if density.age_along_chain <= 0 else math.floor(1000 / density.age_along_chain + 1e-4) / 1000
    young, default_young = density.temperature_range[1], default_density.temperature_range[1]
    temperature = bounded(_ratio(young, default_young) or 1.0, ceiling=min(high, hottest))
    return ArtistControls(
        flame_height=height,
        wildness=wildness,
        flame_density=1.0 / flicker,
        temperature=temperature,
        flicker_speed=flicker,
    )


def _unspread(pair: tuple, factor: float) -> tuple:
    """The (min, max) range that ``_spread`` by ``factor`` turns into ``pair`` (its min kept ≥ 0)."""
    middle, half = (pair[0] + pair[1]) / 2, (pair[1] - pair[0]) / 2
    return (max(0.0, middle - half / factor), middle + half / factor)


def paper_settings(
    settings: FireSettings, density: DensitySettings, controls: ArtistControls
) -> tuple[FireSettings, DensitySettings]:
    """The paper-level settings that ``controls`` turn into ``settings`` and ``density`` (``fire_settings``,
    ``density_settings``: the inverse of both, exact within rounding for factors from ``controls_for``)."""
    if controls.neutral:
        return settings, density
    g, f, v, p = settings.glimmers, settings.field, settings.vortices, settings.puffing
    h, w, speed, t = controls.flame_height, controls.wildness, controls.flicker_speed, controls.temperature
    paper = settings.replace(
        glimmers={
            "chain_step": g.chain_step / h,
            "speed_multiplier": _unspread(g.speed_multiplier, w),
            "attached_fraction": g.attached_fraction ** (1.0 / w),
            "length_interval": tuple(x * speed for x in g.length_interval),
        },
        field={"noise_amplitude": f.noise_amplitude / w, "noise_rate": f.noise_rate / speed},
        vortices={"strength": v.strength / w, "wander_rate": v.wander_rate / speed},
        puffing={"strength": p.strength / w, "frequency": p.frequency / speed},
    )
    paper_density = replace(
        density,
        amplitude=density.amplitude / t,
        age_along_chain=density.age_along_chain * t,
        temperature_range=tuple(x / t for x in density.temperature_range),
    )
    return paper, paper_density
