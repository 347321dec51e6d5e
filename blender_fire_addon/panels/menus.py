"""Menu entries, where an artist looks for a physics tool, and where F3 (menu search) finds them:

* *Object › Quick Effects › Quick Fire*, beside Quick Smoke;
* *Object › Fire ›* Quick Fire, Bake Fire, Resume, Free, Load Baked Fire Frames, the flow primitives and the
  Fire Ignition (as Object › Rigid Body holds its bake);
* *Add › Fire ›* the preset fires, then Fire Source / Sink / Vortex and Fire Ignition.
"""

import bpy

from ..content.preset_scenes import PRESET_FIRES
from .sidebar import FLOW_PRIMITIVE_BUTTONS

FLOW_MENU_TEXT = {"SOURCE": "Fire Source", "SINK": "Fire Sink", "VORTEX": "Fire Vortex"}
PRESET_FIRE_ICONS = {
    "CANDLE": "LIGHT_POINT",
    "TORCH": "LIGHT_SPOT",
    "CAMPFIRE": "PARTICLES",
    "BURNING_RING": "MESH_CIRCLE",
    "MOVING_TORCH": "ANIM",
    "TEMPEST": "FORCE_WIND",
    "OVERHANG": "MESH_CUBE",
    "FIRE_TRAIL": "PARTICLE_DATA",
    "GAS_BURNER": "MESH_TORUS",
    "PLANKS": "MESH_PLANE",
}
"""Each preset fire's icon in Add › Fire (the flow primitives have their own: sidebar.FLOW_PRIMITIVE_BUTTONS)."""
PRESET_FIRE_ICON = "OUTLINER_OB_FORCE_FIELD"
"""The icon of a preset fire not in PRESET_FIRE_ICONS."""
IGNITION_ICON = "LIGHT_SUN"
"""Add › Fire › Fire Ignition's icon (and the Ignition role's in Physics › Fire)."""


def draw_flow_primitives(layout):
    for kind, _text, icon in FLOW_PRIMITIVE_BUTTONS:
        layout.operator("fire.add_flow_primitive", text=FLOW_MENU_TEXT[kind], icon=icon).kind = kind
    layout.operator("fire.add_ignition", text="Fire Ignition", icon=IGNITION_ICON)


class FIRE_MT_add_preset_fire(bpy.types.Menu):
    bl_idname = "FIRE_MT_add_preset_fire"
    bl_label = "Fire"

    def draw(self, _context):
        layout = self.layout
        layout.operator_context = "EXEC_REGION_WIN"
        for preset in PRESET_FIRES:
            icon = PRESET_FIRE_ICONS.get(preset.key, PRESET_FIRE_ICON)
            layout.operator("fire.add_preset_fire", text=preset.label, icon=icon).preset = preset.key
        layout.separator()
        draw_flow_primitives(layout)


class FIRE_MT_object_fire(bpy.types.Menu):
    bl_idname = "FIRE_MT_object_fire"
    bl_label = "Fire"

    def draw(self, _context):
        layout = self.layout
        layout.operator("fire.quick_fire", icon="FORCE_FORCE")
        layout.separator()
        layout.operator("fire.bake", text="Bake Fire", icon="RENDER_ANIMATION")
        layout.operator("fire.resume_bake", text="Resume Fire Bake", icon="PLAY")
        layout.operator("fire.free_bake", text="Free Fire Bake", icon="TRASH")
        layout.operator("fire.load_bake", text="Load Baked Fire Frames…", icon="FILEBROWSER")
        layout.separator()
        draw_flow_primitives(layout)


def _draw_add_menu_entry(self, _context):
    self.layout.menu(FIRE_MT_add_preset_fire.bl_idname, icon="FORCE_FORCE")


def _draw_quick_effects_entry(self, _context):
    self.layout.operator("fire.quick_fire", icon="FORCE_FORCE")


def _draw_object_menu_entry(self, _context):
    self.layout.menu(FIRE_MT_object_fire.bl_idname, icon="FORCE_FORCE")


classes = (FIRE_MT_add_preset_fire, FIRE_MT_object_fire)

MENU_ENTRIES = (
    ("VIEW3D_MT_add", _draw_add_menu_entry),
    ("VIEW3D_MT_object_quick_effects", _draw_quick_effects_entry),
    ("VIEW3D_MT_object", _draw_object_menu_entry),
)


def register():
    """After the classes (``panels.register``): the entries in Blender's menus."""
    for menu, entry in MENU_ENTRIES:
        getattr(bpy.types, menu).append(entry)


def unregister():
    for menu, entry in reversed(MENU_ENTRIES):
        getattr(bpy.types, menu).remove(entry)
