"""Writes the domain settings presets shipped with the extension
(``blender_fire_addon/presets/glimmer_fire/domain/*.py``).

Each preset is the extension's default domain settings with the changes in ``RECIPES``, saved by the
extension's own Add Preset operator (Blender's AddPresetBase), so a shipped preset has exactly the form
and the completeness of one an artist saves. The recipes are written with the paper's parameters; each is saved
re-expressed through the artist controls (content/artist_presets: its Flame Height, Wildness, Temperature …
over the default domain's, the remainder under Advanced), which give the engine the same settings.

    .venv/bin/python -m tools.make_presets      (from the repository root)
"""

import os
import pathlib
import shutil
import tempfile

from tools.blender_script import add_on_registered, exit_skipping_teardown

ROOT = pathlib.Path(__file__).resolve().parents[1]

# Changes from the default domain settings, per preset (file stem → {property path under the domain: value}).
# Every preset follows its fuel (Fire Size: Follow the Fuel), so scaling a preset fire's objects scales its
# fire. ``size.reference_diameter`` says how big a fuel the settings are for: the default settings are a
# fire 1 m across with flames 1.5 m tall; a preset that declares them for a smaller fuel gets taller flames
# for its size (a torch's rag burns harder than a pool of fuel). Lengths, speeds and times below are those of
# the reference fire (the bake scales them by Froude similarity); glimmer rates are on the emitters (set by
# the preset fires in preset_scenes.py).
_TORCH_FIRE = 0.3 / 0.09
"""The torch's flames are those of a fire 0.3 m across on a 9 cm head: it puffs as that fire does, at
1.5/√0.3 Hz (the frequency is per √m of the fuel's size), with stronger rings that hug its narrow flame
(puffing lengths are fractions of the fuel's size)."""
TORCH_PUFFING = {
    "puffing.frequency": 1.5 / _TORCH_FIRE**0.5,
    "puffing.ring_radius": 1.2,
    "puffing.birth_height": 0.1 * _TORCH_FIRE,
    "puffing.strength": 4.5,
}

WOOD_SMOKE = {"smoke.amount": 0.5}
"""A wood fire's smoke: a grey plume over the flames, thin enough not to hide them (1 is a sooty fire's dark
plume). The candle burns clean: no smoke."""


def embers_at_size(k: float, rate: float) -> dict:
    """Ember settings for a preset whose fire is k times its reference fire at the size Add › Fire makes it, so
    that there it sheds ``rate`` embers a second of the default ember settings' size, speeds and times (as they
    were judged on it): embers follow the fire's size by Froude similarity (core/embers.py), so its reference
    embers are 1/k as large, 1/√k as fast and as long-lived, and √k times as many a second."""
    from blender_fire_addon.core.embers import EmberSettings

    e, root = EmberSettings(), k**0.5
    return {
        "embers.rate": rate * root,
        "embers.lifetime_min": e.lifetime[0] / root,
        "embers.lifetime_max": e.lifetime[1] / root,
        "embers.kick": e.kick / root,
        "embers.drag_time": e.drag_time / root,
        "embers.fall_speed": e.fall_speed / root,
        "embers.cooling_time": e.cooling_time / root,
        "embers.size_min": e.size[0] / k,
        "embers.size_max": e.size[1] / k,
    }


CAMPFIRE_SIZE = 0.695
"""k of the Campfire as Add › Fire makes it: its logs are 0.695 m across (fire_size.footprint: the smallest
rectangle round their outline; 0.696 by the world-axis box before issue 27) and its settings are the reference
fire's, 1 m across."""
TEMPEST_SIZE = 1.983
"""k of the Tempest as Add › Fire makes it: its 2.38 m pile (the smallest rectangle round it; 2.4 m by the
world-axis box before issue 27) over its reference fire's 1.2 m."""
CAMPFIRE_EMBERS = embers_at_size(CAMPFIRE_SIZE, 15.0)
"""A wood fire crackles: sparks enough that a still shows a handful over the flames (fewer are lost in a shot;
python -m tools.preset_render CAMPFIRE --embers R to judge). The candle sheds none."""

AS_TUNED = {"size.heat_release": 0.0}
"""Each preset's flames were tuned at its own size, with heights in proportion to its reference fire (Froude
similarity alone): no heat release (Heskestad's heights, core/fire_size.py), so a preset fire scaled up or down
keeps its proportions and its look tests. Written out, as the domain's default may change."""

RECIPES = {
    "Candle": {
        **AS_TUNED,
        # A teardrop 1–1.5 cm wide and 3–5 cm tall from a source round the wick's tip: every glimmer stays
        # attached (no flares), slow buoyant gas, a breath of turbulence, no vortices and no puffing.
        "resolution": 48,
        "size.reference_diameter": 0.004,
        "size.reference_flame_height": 0.035,
        "glimmers.length_min": 7,
        "glimmers.length_max": 10,
        "glimmers.attached_fraction": 1.0,
        "glimmers.speed_min": 0.9,
        "glimmers.speed_max": 1.1,
        "glimmers.base_speed": 0.5,
        "glimmers.chain_step": 0.016,
        "field.buoyancy": 6.0,
        "field.buoyancy_max_speed": 0.45,
        "field.noise_amplitude": 0.03,
        "field.noise_scale": 0.015,
        "field.noise_rate": 1.0,
        "vortices.rate": 0.0,
        "puffing.strength": 0.0,  # steady in still air
        # Disturbed, it flickers at about 10 Hz (real candles: about 10 Hz in a draught): 3 m/s of swirl per m/s
        # of draught in rings as wide as the flame (2.5 D) shed 2 D up the 4 mm wick's flame, at 10 Hz there.
        "puffing.draught": 3.0,
        "puffing.frequency": 10.0 * 0.00386**0.5,
        "puffing.ring_radius": 2.5,
        "puffing.birth_height": 2.0,
        "density.thickness": 0.004,
        "density.sigma_growth": 0.3,
        "density.narrow_width": 0.25,
        "density.age_along_chain": 0.8,  # young gas at the flame's base, for its blue zone
        "density.temperature_old": 1450.0,
        "density.temperature_young": 2150.0,  # its light: about 1850 K
        "lights.cells": (1, 1, 1),
        # An artist's choice, as a photographer's: in its dark set the candle lights its wax and the table
        # round it (at Strength 1 its 0.01 W light shows on the wax only under Filmic).
        "lights.strength": 8.0,
    },
    "Torch": {
        **AS_TUNED,
        "resolution": 56,
        "size.reference_diameter": 0.3,  # flames of a 0.3 m fire (45 cm) on the 9 cm head,
        **TORCH_PUFFING,  # puffing as that fire
        "glimmers.attached_fraction": 0.5,
        **WOOD_SMOKE,
        "lights.cells": (1, 1, 2),
        "lights.strength": 2.0,  # an artist's choice: a torch lights the ground it stands on, 1.3 m below
    },
    "Campfire": {
        **AS_TUNED,
        "resolution": 72,
        "field.noise_octaves": 2,
        **WOOD_SMOKE,
        **CAMPFIRE_EMBERS,
        "lights.cells": (2, 2, 3),
    },
    "Burning_Ring": {
        **AS_TUNED,
        "resolution": 80,
        "size.reference_diameter": 6.0,  # the 2 m plane burns only along a thin ring: flames about 0.5 m
        "puffing.strength": 0.0,  # the ring is a line of fire, not a pool: no rings round the whole plane
        "lights.cells": (3, 3, 1),
        # The burning plane is the floor the ring runs over: lit by it (not left black inside a glowing floor).
        # Its lights stand over the ring, not centimetres from a log, so they make no hot spots on it.
        "lights.light_emitters": True,
    },
    "Moving_Torch": {
        **AS_TUNED,
        "resolution": 80,
        "steps_per_frame": 3,  # the torch moves fast: finer steps keep its trail smooth
        "size.reference_diameter": 0.3,
        **TORCH_PUFFING,
        # Its flames trail 0.6-0.7 m behind the head as it crosses (twice the fire's size): rings about as wide
        # as that trail (3 D, not the still torch's 1.2 D, which the trail outruns within a puff), stronger and
        # reaching further, so the whole trailing flame puffs as the still torch's does.
        "puffing.ring_radius": 3.0,
        "puffing.strength": 7.0,
        "puffing.reach": 1.0,
        "puffing.falloff": 1.0,
        "glimmers.attached_fraction": 0.2,
        "glimmers.speed_min": 1.0,
        "glimmers.speed_max": 1.6,
        "glimmers.base_speed": 1.6,
        "glimmers.flare_drag_time": 0.4,
        "lights.cells": (3, 1, 1),
        "lights.strength": 2.0,  # as the torch
    },
    "Overhang": {
        **AS_TUNED,
        # The campfire, under rock: its flames spread in a sheet under the overhang.
        "resolution": 80,
        "field.noise_octaves": 2,
        **WOOD_SMOKE,
        "lights.cells": (3, 2, 2),  # a row under the overhang, a row in front of and above it
    },
    "Gas_Burner": {
        **AS_TUNED,
        # A gas stove's ring of small jets (issue 25): premixed gas leaves each port at 1.2 m/s (the ports'
        # Jet) and burns in a short bright cone, attached, calm, clean (no smoke, no embers, no puffing).
        "resolution": 64,
        "size.reference_diameter": 0.17,  # the ring as Add › Fire makes it: its cones 2–4 cm
        "size.reference_flame_height": 0.05,
        "glimmers.length_min": 5,
        "glimmers.length_max": 7,
        "glimmers.attached_fraction": 1.0,
        "glimmers.chain_step": 0.008,
        "glimmers.flare_drag_time": 0.03,  # the jet's cone: it fades over 3 cm at 1.2 m/s
        "field.buoyancy": 4.0,
        "field.noise_amplitude": 0.05,
        "field.noise_scale": 0.02,
        "vortices.rate": 0.0,
        "puffing.strength": 0.0,
        "density.thickness": 0.005,
        "lights.cells": (1, 1, 1),
    },
    "Fire_Trail": {
        **AS_TUNED,
        # Burning debris thrown off a moving source (issue 25): each particle a small ball of fire. Its fire is
        # sized by its flames (Flame Height), not by the trail's length, which grows and shrinks as it flies.
        "resolution": 72,
        "steps_per_frame": 2,
        "size.mode": "FLAME_HEIGHT",
        "size.flame_height": 0.2,
        "glimmers.attached_fraction": 0.6,
        "puffing.strength": 0.0,
        **WOOD_SMOKE,
        "lights.cells": (3, 1, 1),
        "lights.strength": 2.0,
    },
    "Tempest": {
        **AS_TUNED,
        "resolution": 70,  # voxels of 9.4 cm along its 6.6 m box, as before in its 6 m one
        "size.reference_diameter": 1.2,  # flames of a 2 m fire on the 2.4 m pile, bent by the wind
        "glimmers.attached_fraction": 0.2,
        "glimmers.speed_min": 1.0,
        "glimmers.speed_max": 1.8,
        "glimmers.base_speed": 1.8,
        "glimmers.flare_drag_time": 0.5,
        "field.wind": (1.2, 0.3, 0.0),
        "field.noise_amplitude": 2.5,
        "field.noise_rate": 3.0,
        "field.noise_octaves": 2,
        "vortices.rate": 6.0,
        "vortices.strength": 2.0,
        "density.thickness": 0.1,  # more, thinner tongues than the reference fire's
        "smoke.amount": 0.35,  # less than the others': its tall flames would show the plume's puffs in front
        **embers_at_size(TEMPEST_SIZE, 25.0),  # the storm tears more sparks off its bigger pile
        "lights.cells": (3, 3, 3),
        # Dimmer than the others (1): its big fire over-brightens the floor near its base to a pale salmon
        # under bpy 4.5 (0.1039 of the glow's pixels with the hashed noise of issue 27, the look test allows 0.1).
        "lights.strength": 0.75,
    },
}


def display_name(stem: str) -> str:
    return stem.replace("_", " ")


def apply_recipe(domain_settings, recipe: dict):
    for path, value in recipe.items():
        *groups, name = path.split(".")
        target = domain_settings
        for group in groups:
            target = getattr(target, group)
        setattr(target, name, value)


def write_presets(folder):
    """Write every preset of RECIPES into ``folder``; returns the files written. Needs the extension
    registered in bpy; Blender's user folder should be a scratch one (``BLENDER_USER_RESOURCES``), as the
    Add Preset operator saves there first."""
    import bpy

    from blender_fire_addon.content import artist_presets, settings_presets

    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    user_folder = pathlib.Path(
        bpy.utils.user_resource("SCRIPTS", path=os.path.join("presets", settings_presets.PRESET_SUBDIR), create=True)
    )
    # The shipped presets are unregistered meanwhile: Add Preset refuses a name that exists anywhere.
    bpy.utils.unregister_preset_path(settings_presets.EXTENSION_ROOT)
    written = []
    default = bpy.data.objects.new("Preset Default", bpy.data.volumes.new("Preset Default"))
    bpy.context.scene.collection.objects.link(default)
    default.fire.role = "DOMAIN"  # what the artist controls say a preset differs from
    try:
        for stem, recipe in RECIPES.items():
            saved = user_folder / f"{stem}.py"
            if saved.exists():
                raise RuntimeError(f"{saved} exists: run with a scratch BLENDER_USER_RESOURCES")
            volume = bpy.data.volumes.new(f"Preset {stem}")
            domain = bpy.data.objects.new(f"Preset {stem}", volume)
            bpy.context.scene.collection.objects.link(domain)
            domain.fire.role = "DOMAIN"
            apply_recipe(domain.fire.domain, recipe)
            artist_presets.express_through_artist(domain.fire.domain, default.fire.domain, bpy.context.scene)
            with bpy.context.temp_override(object=domain, active_object=domain):
                result = bpy.ops.fire.domain_preset_add(name=display_name(stem))
            bpy.data.objects.remove(domain)
            bpy.data.volumes.remove(volume)
            if result != {"FINISHED"} or not saved.exists():
                raise RuntimeError(f"Add Preset did not write the {stem} preset ({result})")
            target = folder / saved.name
            shutil.move(saved, target)
            written.append(target)
    finally:
        volume = default.data
        bpy.data.objects.remove(default)
        bpy.data.volumes.remove(volume)
        bpy.utils.register_preset_path(settings_presets.EXTENSION_ROOT)
    return written


def main():
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_user_"))
    import bpy

    from blender_fire_addon.content import settings_presets

    with add_on_registered():
        bpy.ops.wm.read_factory_settings(use_empty=True)
        for path in write_presets(settings_presets.SHIPPED_PRESETS):
            print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
    exit_skipping_teardown()
