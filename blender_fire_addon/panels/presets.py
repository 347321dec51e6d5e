"""The fire domain's settings preset menu (in the Domain panel's header)."""

import bpy
from bl_ui.utils import PresetPanel

from ..build.settings_presets import PRESET_SUBDIR


class FIRE_PT_domain_presets(PresetPanel, bpy.types.Panel):
    bl_label = "Fire Presets"
    preset_subdir = PRESET_SUBDIR
    preset_operator = "script.execute_preset"
    preset_add_operator = "fire.domain_preset_add"


classes = (FIRE_PT_domain_presets,)
