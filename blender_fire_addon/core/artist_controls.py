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
"""

from __future__ import annotations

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
