"""The add-on registers and unregisters cleanly, more than once, and leaves nothing behind."""

import bpy

from blender_fire_addon.bake import cli
from blender_fire_addon.content import settings_presets

OPERATORS = (
    "quick_fire",
    "add_flow_primitive",
    "add_material",
    "bake",
    "resume_bake",
    "free_bake",
    "add_preset_fire",
    "load_bake",
    "domain_preset_add",
)


def _state():
    return {
        "operators": [hasattr(bpy.ops.fire, name) and _operator_exists(name) for name in OPERATORS],
        "object_property": hasattr(bpy.types.Object, "fire"),
        "panels": [hasattr(bpy.types, name) for name in ("FIRE_PT_fire", "FIRE_PT_bake", "FIRE_PT_sidebar")],
        "load_handlers": sum(getattr(h, "__name__", "") == "_abandon_bake_on_load" for h in bpy.app.handlers.load_pre),
        "preset_path": settings_presets.SHIPPED_PRESETS in bpy.utils.preset_paths(settings_presets.PRESET_SUBDIR),
        "add_menu": hasattr(bpy.types, "FIRE_MT_add_preset_fire"),
        "cli_command": bool(cli._handles),
    }


def _operator_exists(name):
    try:
        getattr(bpy.ops.fire, name).get_rna_type()
        return True
    except KeyError:
        return False


def test_register_unregister_twice(addon):
    registered = _state()
    n = len(OPERATORS)
    assert registered == {
        "operators": [True] * n,
        "object_property": True,
        "panels": [True] * 3,
        "load_handlers": 1,
        "preset_path": True,
        "add_menu": True,
        "cli_command": True,
    }
    for _ in range(2):
        addon.unregister()
        assert _state() == {
            "operators": [False] * n,
            "object_property": False,
            "panels": [False] * 3,
            "load_handlers": 0,
            "preset_path": False,
            "add_menu": False,
            "cli_command": False,
        }
        addon.register()
        assert _state() == registered
