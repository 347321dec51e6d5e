"""A domain's settings, made with the paper's parameters, re-expressed through its artist controls: what a shipped
settings preset holds (tools/make_presets), so its character reads in the artist's words at the top of the Domain
panel (a candle's Flame Height 0.2 and Wildness 0.1, a tempest's Wildness 1.61) and the rest under Advanced.

The factors say how the settings differ from a default domain's (core.artist_controls.controls_for); the paper
parameters they drive get the remainder (``paper_settings``), so the engine gets the same settings as before,
within the float properties' rounding.
"""

from ..core import artist_controls
from ..scene import engine_settings
from ..scene.units import SceneUnits, is_scaled

ARTIST_NAMES = ("flame_height", "wildness", "flame_density", "temperature", "flicker_speed")

FIRE_PATHS = {
    "glimmers.chain_step": lambda s: s.glimmers.chain_step,
    "glimmers.speed_min": lambda s: s.glimmers.speed_multiplier[0],
    "glimmers.speed_max": lambda s: s.glimmers.speed_multiplier[1],
    "glimmers.attached_fraction": lambda s: s.glimmers.attached_fraction,
    "glimmers.interval_min": lambda s: s.glimmers.length_interval[0],
    "glimmers.interval_max": lambda s: s.glimmers.length_interval[1],
    "field.noise_amplitude": lambda s: s.field.noise_amplitude,
    "field.noise_rate": lambda s: s.field.noise_rate,
    "vortices.strength": lambda s: s.vortices.strength,
    "vortices.wander_rate": lambda s: s.vortices.wander_rate,
    "puffing.strength": lambda s: s.puffing.strength,
    "puffing.frequency": lambda s: s.puffing.frequency,
}
"""The domain's properties the artist controls drive (core/artist_controls' table), read from the engine's
settings (metres)."""
DENSITY_PATHS = {
    "density.amplitude": lambda d: d.amplitude,
    "density.age_along_chain": lambda d: d.age_along_chain,
    "density.temperature_old": lambda d: d.temperature_range[0],
    "density.temperature_young": lambda d: d.temperature_range[1],
}


def _paper(domain_settings, units: SceneUnits):
    """The engine's settings from ``domain_settings`` with its artist controls at 1 (its paper-level ones)."""
    for name in ARTIST_NAMES:
        setattr(domain_settings.artist, name, 1.0)
    return (
        engine_settings.fire_settings(domain_settings, 1.0 / 24.0, (), units),
        engine_settings.density_settings(domain_settings, units),
    )


def express_through_artist(domain_settings, default_settings, scene):
    """Set ``domain_settings``' artist controls to how its paper-level settings (the controls at 1) differ from
    ``default_settings``' (a default domain's), and its paper parameters to the remainder: the engine's settings
    stay what they were. Returns the controls (core.artist_controls.ArtistControls)."""
    units = SceneUnits.of(scene)
    fire, density = _paper(domain_settings, units)
    default_fire, default_density = _paper(default_settings, units)
    controls = artist_controls.controls_for(fire, density, default_fire, default_density)
    paper, paper_density = artist_controls.paper_settings(fire, density, controls)
    for paths, settings in ((FIRE_PATHS, paper), (DENSITY_PATHS, paper_density)):
        for path, read in paths.items():
            group_name, name = path.split(".")
            group = getattr(domain_settings, group_name)
            value = read(settings)
            setattr(group, name, value / units.metres if is_scaled(group, name) else value)
    for name in ARTIST_NAMES:
        setattr(domain_settings.artist, name, getattr(controls, name))
    return controls
