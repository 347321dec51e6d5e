"""The fire domain's settings preset menu (in the Domain panel's header).

A shipped settings preset shares its name with the preset fire it sets (Add › Fire › Candle loads the Candle
settings): the menu lists it as "Candle Settings", so the two menus do not read as the same thing.
"""

import bpy
from bl_ui.utils import PresetPanel

from ..content.settings_presets import PRESET_SUBDIR, is_shipped, preset_loaded

SHIPPED_SUFFIX = " Settings"


def shown_name(filepath: str) -> str:
    """A preset's name in the menu (``path_menu`` hands over its file's path): Blender's display name, a shipped
    preset's with SHIPPED_SUFFIX."""
    name = bpy.path.display_name(filepath, title_case=False)
    return name + SHIPPED_SUFFIX if is_shipped(filepath) else name


class FIRE_PT_domain_presets(PresetPanel, bpy.types.Panel):
    bl_label = "Domain Settings Presets"
    preset_subdir = PRESET_SUBDIR
    preset_operator = "script.execute_preset"
    preset_add_operator = "fire.domain_preset_add"
    post_cb = staticmethod(preset_loaded)  # the preset's metres into the scene's units

    def draw(self, _context):
        """Blender's preset menu (Menu.draw_preset), with the shipped presets' names told apart."""
        layout = self.layout
        layout.emboss = "PULLDOWN_MENU"
        layout.operator_context = "EXEC_DEFAULT"
        self.path_menu(
            bpy.utils.preset_paths(self.preset_subdir),
            self.preset_operator,
            filter_ext=lambda ext: ext.lower() == ".py",
            add_operator=self.preset_add_operator,
            display_name=shown_name,
        )


classes = (FIRE_PT_domain_presets,)
