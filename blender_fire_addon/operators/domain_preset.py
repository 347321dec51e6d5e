import os

import bpy
from bl_operators.presets import AddPresetBase

from ..content.settings_presets import PRESET_MENU, PRESET_SUBDIR, PRESET_VALUES, is_shipped, write_preset
from ..scene.domains import is_fire_domain


class FIRE_OT_domain_preset_add(AddPresetBase, bpy.types.Operator):
    """Add or remove a fire domain settings preset (saved in your user scripts folder)"""

    bl_idname = "fire.domain_preset_add"
    bl_label = "Add Fire Preset"
    preset_menu = PRESET_MENU
    preset_subdir = PRESET_SUBDIR
    preset_defines = ["domain = bpy.context.object.fire.domain"]
    preset_values = list(PRESET_VALUES)

    @classmethod
    def poll(cls, context):
        return is_fire_domain(context.object)

    def add(self, context, filepath):
        write_preset(filepath, context, self.preset_defines)  # in metres, whatever the scene's unit scale

    def remove(self, _context, filepath):
        # An installed extension's presets are read-only to Blender already; this also guards a development
        # checkout, where the shipped presets sit in an ordinary folder.
        if is_shipped(filepath):
            raise PermissionError("the presets that come with Glimmer Fire cannot be removed")
        os.remove(filepath)
