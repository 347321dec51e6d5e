"""Domain settings presets: where they are and how one is loaded. The menu in the header of the Domain panel
(``panels.presets``) and the operator that adds one (``operators.domain_preset``) follow Blender's
AddPresetBase / PresetPanel pattern, as the Fluid domain's presets.

A preset is a Python file that sets every simulation setting of the active domain (not its seed, frame
range or cache folder). The presets shipped with the extension live in its ``presets/glimmer_fire/domain/``
folder, which is registered as a preset path so the menu lists them; they are read-only. Presets an artist
adds are written to the user scripts folder (``<user scripts>/presets/glimmer_fire/domain/``), never into
the extension's folder, so they survive updating or reinstalling the extension.

A preset holds lengths, speeds and accelerations in metres, whatever the unit scale of the scene it was saved
in (``write_preset``), and loading one turns them into the scene's units (``preset_loaded``, the preset
menu's ``post_cb``): a campfire preset makes a campfire in a scene modelled in centimetres too.
"""

import os

import bpy

from ..scene.units import SceneUnits, is_scaled

PRESET_SUBDIR = "glimmer_fire/domain"
PRESET_MENU = "FIRE_PT_domain_presets"
"""The preset menu's panel class (``panels.presets``), which runs a preset's file."""
EXTENSION_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHIPPED_PRESETS = os.path.join(EXTENSION_ROOT, "presets", *PRESET_SUBDIR.split("/"))
"""The shipped presets, written by ``tools/make_presets.py``."""

# What a preset holds: the domain's simulation settings. Each group is written whole (every property in it),
# so loading a preset sets everything, whatever preset was loaded before.
PRESET_VALUES = (
    "domain.resolution",
    "domain.steps_per_frame",
    "domain.max_glimmers",
    "domain.artist",
    "domain.glimmers",
    "domain.field",
    "domain.vortices",
    "domain.size",
    "domain.puffing",
    "domain.density",
    "domain.smoke",
    "domain.embers",
    "domain.lights",
)


def shipped_preset_path(stem: str) -> str:
    """The file of a shipped preset, by its file name without ``.py`` (e.g. ``"Campfire"``)."""
    return os.path.join(SHIPPED_PRESETS, stem + ".py")


def is_shipped(filepath: str) -> bool:
    return os.path.normcase(os.path.dirname(os.path.abspath(filepath))) == os.path.normcase(SHIPPED_PRESETS)


def load_preset(context, domain_obj, filepath: str):
    """Run a preset file on ``domain_obj`` (as the menu does for the active object)."""
    with context.temp_override(object=domain_obj, active_object=domain_obj):
        bpy.ops.script.execute_preset(filepath=filepath, menu_idname=PRESET_MENU)


def preset_loaded(context, _filepath):
    """After a preset file ran on the active domain: its metres into the scene's units."""
    SceneUnits.of(context.scene).group_to_scene(context.object.fire.domain)


def write_preset(filepath: str, context, defines):
    """Write the active domain's settings (``PRESET_VALUES``) as a preset file, in the form of Blender's
    AddPresetBase (``defines`` first, then one assignment per property), its scene-unit values in metres."""
    settings = context.object.fire.domain
    metres = SceneUnits.of(context.scene).metres
    lines = ["import bpy", *defines, ""]

    def write(group, name, path):
        value = getattr(group, name)
        if isinstance(value, bpy.types.PropertyGroup):
            for sub in value.bl_rna.properties.keys():
                if sub != "rna_type":
                    write(value, sub, f"{path}.{sub}")
            return
        try:  # arrays as plain lists, as AddPresetBase writes them
            value = value[:]
        except TypeError:
            pass
        if metres != 1.0 and is_scaled(group, name):
            value = type(value)(v * metres for v in value) if isinstance(value, (list, tuple)) else value * metres
        lines.append(f"{path} = {value!r}")

    for path in PRESET_VALUES:
        write(settings, path.split(".", 1)[1], path)
    with open(filepath, "w", encoding="utf-8") as file:
        file.write("\n".join(lines) + "\n")


def register():
    bpy.utils.register_preset_path(EXTENSION_ROOT)


def unregister():
    bpy.utils.unregister_preset_path(EXTENSION_ROOT)
