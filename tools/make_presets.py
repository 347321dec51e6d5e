"""Writes the domain settings presets shipped with the extension
(``blender_fire_addon/presets/glimmer_fire/domain/*.py``).

Each preset is the extension's default domain settings with the changes in ``RECIPES``, saved by the
extension's own Add Preset operator (Blender's AddPresetBase), so a shipped preset has exactly the form
and the completeness of one an artist saves.

    .venv/bin/python tools/make_presets.py
"""

import os
import pathlib
import shutil
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]

# Changes from the default domain settings, per preset (file stem → {property path under the domain: value}).
# Scale follows the paper (§4): the number of glimmers, their size (length, thickness, mass) and the scale of
# turbulence; the dynamics: the time step, the turbulence's amplitude and rate; a tempestuous fire: more
# flares (fewer attached glimmers) and larger speed multipliers. Glimmer counts are on the emitters (set by
# the preset fires in preset_scenes.py), not in these files. Light power follows the material: a fire's glow
# goes with its flame's area, ∫D dV / thickness, so the default 600 W/m³ (at 6 cm) becomes 600 · 0.06 / thickness.
RECIPES = {
    "Candle": {
        "resolution": 40,
        "glimmers.length_min": 6, "glimmers.length_max": 9,
        "glimmers.interval_min": 0.04, "glimmers.interval_max": 0.07,
        "glimmers.attached_fraction": 0.85,
        "glimmers.speed_min": 0.9, "glimmers.speed_max": 1.1,
        "glimmers.base_speed": 0.5,
        "glimmers.chain_step": 0.008,
        "field.buoyancy": 6.0, "field.buoyancy_max_speed": 0.4,
        "field.noise_amplitude": 0.05, "field.noise_scale": 0.02, "field.noise_rate": 1.0,
        "vortices.per_step_min": 0, "vortices.per_step_max": 0,
        "density.thickness": 0.007, "density.sigma_growth": 0.6,
        "density.temperature_old": 1450.0, "density.temperature_young": 2150.0,  # its light: about 1850 K
        # Far above its share (600 × 0.06 / 0.007 ≈ 5 kW/m³ for the fire's brightness): a real candle is a
        # thousand times dimmer than the wax it lights at 10 cm; this makes the wax and the table glow.
        "lights.cells": (1, 1, 1), "lights.power": 100000.0,
    },
    "Torch": {
        "resolution": 56,
        "glimmers.attached_fraction": 0.5,
        "glimmers.chain_step": 0.03,
        "field.buoyancy_max_speed": 2.0,
        "field.noise_amplitude": 0.5, "field.noise_scale": 0.1, "field.noise_rate": 2.0,
        "vortices.per_step_min": 0, "vortices.per_step_max": 1, "vortices.strength": 0.6,
        "vortices.radius_min": 0.06, "vortices.radius_max": 0.15,
        "density.thickness": 0.035,
        "lights.cells": (1, 1, 2), "lights.power": 1000.0,
    },
    "Campfire": {
        "resolution": 72,
        "field.noise_octaves": 2,
        "lights.cells": (2, 2, 3),
    },
    "Burning_Ring": {
        "resolution": 80,
        "glimmers.chain_step": 0.03,
        "field.buoyancy_max_speed": 2.0,
        "field.noise_amplitude": 0.6, "field.noise_scale": 0.15,
        "density.thickness": 0.04,
        "lights.cells": (3, 3, 1), "lights.power": 900.0,
    },
    "Moving_Torch": {
        "resolution": 80,
        "steps_per_frame": 3,  # the torch moves fast: finer steps keep its trail smooth
        "glimmers.attached_fraction": 0.2,
        "glimmers.speed_min": 1.0, "glimmers.speed_max": 1.6,
        "glimmers.base_speed": 1.6,
        "glimmers.chain_step": 0.03,
        "glimmers.flare_drag_time": 0.4,
        "field.buoyancy_max_speed": 2.0,
        "field.noise_amplitude": 0.5, "field.noise_scale": 0.1, "field.noise_rate": 2.0,
        "vortices.per_step_min": 0, "vortices.per_step_max": 1, "vortices.strength": 0.6,
        "vortices.radius_min": 0.06, "vortices.radius_max": 0.15,
        "density.thickness": 0.035,
        "lights.cells": (3, 1, 1), "lights.power": 1000.0,
    },
    "Tempest": {
        "resolution": 96,
        "glimmers.length_min": 7, "glimmers.length_max": 13,
        "glimmers.attached_fraction": 0.2,
        "glimmers.speed_min": 1.0, "glimmers.speed_max": 1.8,
        "glimmers.base_speed": 1.8,
        "glimmers.chain_step": 0.06,
        "glimmers.flare_drag_time": 0.5,
        "field.buoyancy": 12.0, "field.buoyancy_max_speed": 5.0,
        "field.wind": (1.2, 0.3, 0.0),
        "field.noise_amplitude": 2.5, "field.noise_scale": 0.6, "field.noise_rate": 3.0, "field.noise_octaves": 2,
        "vortices.per_step_min": 2, "vortices.per_step_max": 5, "vortices.strength": 2.5,
        "vortices.radius_min": 0.4, "vortices.radius_max": 1.0,
        "vortices.lifetime_min": 0.4, "vortices.lifetime_max": 1.2,
        "density.thickness": 0.1,
        # Below 600 · 0.06 / 0.1 = 360: its 27 lights sit low over a wide floor, which AgX turns salmon.
        "lights.cells": (3, 3, 3), "lights.power": 250.0,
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

    from blender_fire_addon.build import settings_presets

    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    user_folder = pathlib.Path(bpy.utils.user_resource(
        "SCRIPTS", path=os.path.join("presets", settings_presets.PRESET_SUBDIR), create=True))
    # The shipped presets are unregistered meanwhile: Add Preset refuses a name that exists anywhere.
    bpy.utils.unregister_preset_path(settings_presets.EXTENSION_ROOT)
    written = []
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
        bpy.utils.register_preset_path(settings_presets.EXTENSION_ROOT)
    return written


def main():
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_fire_user_"))
    sys.path.insert(0, str(ROOT))
    import bpy

    import blender_fire_addon
    from blender_fire_addon.build import settings_presets

    blender_fire_addon.register()
    try:
        bpy.ops.wm.read_factory_settings(use_empty=True)
        for path in write_presets(settings_presets.SHIPPED_PRESETS):
            print(f"wrote {path.relative_to(ROOT)}")
    finally:
        blender_fire_addon.unregister()


if __name__ == "__main__":
    main()
    os._exit(0)  # skip bpy's slow teardown
