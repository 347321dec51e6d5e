"""The add-on registers and unregisters cleanly, more than once, and leaves nothing behind."""

import bpy

from blender_fire_addon import cli_bake, settings_presets

OPERATORS = ("quick_fire", "add_flow_primitive", "add_material", "bake", "free_bake", "add_preset_fire",
             "load_bake", "domain_preset_add")


def _state():
    return {
        "operators": [hasattr(bpy.ops.fire, name) and _operator_exists(name) for name in OPERATORS],
        "object_property": hasattr(bpy.types.Object, "fire"),
        "panels": [hasattr(bpy.types, name) for name in ("FIRE_PT_fire", "FIRE_PT_bake", "FIRE_PT_sidebar")],
        "load_handlers": sum(getattr(h, "__name__", "") == "_forget_bake_on_load"
                             for h in bpy.app.handlers.load_pre),
        "preset_path": settings_presets.SHIPPED_PRESETS in bpy.utils.preset_paths(settings_presets.PRESET_SUBDIR),
        "add_menu": hasattr(bpy.types, "FIRE_MT_add_preset_fire"),
        "cli_command": bool(cli_bake._handles),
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
    assert registered == {"operators": [True] * n, "object_property": True, "panels": [True] * 3,
                          "load_handlers": 1, "preset_path": True, "add_menu": True, "cli_command": True}
    for _ in range(2):
        addon.unregister()
        assert _state() == {"operators": [False] * n, "object_property": False, "panels": [False] * 3,
                            "load_handlers": 0, "preset_path": False, "add_menu": False, "cli_command": False}
        addon.register()
        assert _state() == registered


def test_the_package_and_the_bake_worker_import_where_bpy_cannot():
    """The package's __init__ and the bake worker (bake_job, bake_folder) never need bpy: the engine and the
    worker can run outside Blender (a farm node, a test), and the worker thread cannot call into bpy."""
    import pathlib
    import subprocess
    import sys

    root = pathlib.Path(__file__).resolve().parents[2]
    code = ("import sys; sys.modules['bpy'] = None; sys.modules['mathutils'] = None\n"
            "import blender_fire_addon, blender_fire_addon.bake_job, blender_fire_addon.bake_folder\n"
            "print('ok')")
    result = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"
