"""The 3D viewport's Add menu gets a "Fire" submenu listing the preset fires."""

import bpy

from ..build.preset_scenes import PRESET_FIRES


class FIRE_MT_add_preset_fire(bpy.types.Menu):
    bl_idname = "FIRE_MT_add_preset_fire"
    bl_label = "Fire"

    def draw(self, _context):
        layout = self.layout
        layout.operator_context = "EXEC_REGION_WIN"
        for preset in PRESET_FIRES:
            layout.operator("fire.add_preset_fire", text=preset.label).preset = preset.key


def _draw_add_menu_entry(self, _context):
    self.layout.menu(FIRE_MT_add_preset_fire.bl_idname, icon="FORCE_FORCE")


classes = (FIRE_MT_add_preset_fire,)


def register():
    """After the classes (``panels.register``): the Add menu's entry."""
    bpy.types.VIEW3D_MT_add.append(_draw_add_menu_entry)


def unregister():
    bpy.types.VIEW3D_MT_add.remove(_draw_add_menu_entry)
