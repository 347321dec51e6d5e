"""The fire domain's settings preset menu (in the Domain panel's header)."""

import bpy
from bl_ui.utils import PresetPanel

from ..content.settings_presets import PRESET_SUBDIR, preset_loaded


class FIRE_PT_domain_presets(PresetPanel, bpy.types.Panel):
    bl_label = "Fire Presets"
    preset_subdir = PRESET_SUBDIR
    preset_operator = "script.execute_preset"
    preset_add_operator = "fire.domain_preset_add"
    post_cb = staticmethod(preset_loaded)  # the preset's metres into the scene's units


classes = (FIRE_PT_domain_presets,)
