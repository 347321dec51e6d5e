"""Domain settings presets: the preset menu in the header of the Domain panel (Blender's AddPresetBase /
PresetPanel pattern, as the Fluid domain's presets).

A preset is a Python file that sets every simulation setting of the active domain (not its seed, frame
range or cache folder). The presets shipped with the extension live in its ``presets/glimmer_fire/domain/``
folder, which is registered as a preset path so the menu lists them; they are read-only. Presets an artist
adds are written to the user scripts folder (``<user scripts>/presets/glimmer_fire/domain/``), never into
the extension's folder, so they survive updating or reinstalling the extension.
"""

import os

import bpy
from bl_operators.presets import AddPresetBase
from bl_ui.utils import PresetPanel

from .properties import is_fire_domain

PRESET_SUBDIR = "glimmer_fire/domain"
EXTENSION_ROOT = os.path.dirname(os.path.abspath(__file__))
SHIPPED_PRESETS = os.path.join(EXTENSION_ROOT, "presets", *PRESET_SUBDIR.split("/"))
"""The shipped presets, written by ``tools/make_presets.py``."""

# What a preset holds: the domain's simulation settings. Each group is written whole (every property in it),
# so loading a preset sets everything, whatever preset was loaded before.
PRESET_VALUES = (
    "domain.resolution",
    "domain.steps_per_frame",
    "domain.max_glimmers",
    "domain.settings_version",
    "domain.glimmers",
    "domain.field",
    "domain.vortices",
    "domain.size",
    "domain.puffing",
    "domain.density",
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
        bpy.ops.script.execute_preset(filepath=filepath, menu_idname=FIRE_PT_domain_presets.__name__)


class FIRE_OT_domain_preset_add(AddPresetBase, bpy.types.Operator):
    """Add or remove a fire domain settings preset (saved in your user scripts folder)"""

    bl_idname = "fire.domain_preset_add"
    bl_label = "Add Fire Preset"
    preset_menu = "FIRE_PT_domain_presets"
    preset_subdir = PRESET_SUBDIR
    preset_defines = ["domain = bpy.context.object.fire.domain"]
    preset_values = list(PRESET_VALUES)

    @classmethod
    def poll(cls, context):
        return is_fire_domain(context.object)

    def remove(self, _context, filepath):
        # An installed extension's presets are read-only to Blender already; this also guards a development
        # checkout, where the shipped presets sit in an ordinary folder.
        if is_shipped(filepath):
            raise PermissionError("the presets that come with Glimmer Fire cannot be removed")
        os.remove(filepath)


class FIRE_PT_domain_presets(PresetPanel, bpy.types.Panel):
    bl_label = "Fire Presets"
    preset_subdir = PRESET_SUBDIR
    preset_operator = "script.execute_preset"
    preset_add_operator = "fire.domain_preset_add"


classes = (FIRE_PT_domain_presets, FIRE_OT_domain_preset_add)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.utils.register_preset_path(EXTENSION_ROOT)


def unregister():
    bpy.utils.unregister_preset_path(EXTENSION_ROOT)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
