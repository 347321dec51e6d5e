"""The add-on registers and unregisters cleanly, more than once, and leaves nothing behind. The classes checked
are the class lists ``register()`` iterates, and every Blender class the add-on's modules define is in them."""

import importlib
import inspect
import pkgutil

import bpy

import blender_fire_addon
from blender_fire_addon import addon as registration
from blender_fire_addon.bake import cli
from blender_fire_addon.content import settings_presets

REGISTERED_CLASSES = tuple(cls for part in registration._parts for cls in getattr(part, "classes", ()))
OPERATORS = tuple(cls for cls in REGISTERED_CLASSES if issubclass(cls, bpy.types.Operator))


def _defined_blender_classes():
    """Every subclass of a Blender type defined in a module of the add-on."""
    found = set()
    for module_info in pkgutil.walk_packages(blender_fire_addon.__path__, "blender_fire_addon."):
        module = importlib.import_module(module_info.name)
        for value in vars(module).values():
            defined_here = inspect.isclass(value) and value.__module__ == module.__name__
            if defined_here and issubclass(value, bpy.types.bpy_struct):
                found.add(value)
    return found


def _operator_callable(cls):
    """``bpy.ops.<category>.<name>`` of the operator's bl_idname resolves to a registered operator."""
    category, name = cls.bl_idname.split(".")
    try:
        getattr(getattr(bpy.ops, category), name).get_rna_type()
        return True
    except (AttributeError, KeyError):
        return False


def _state():
    return {
        "classes": {cls.__name__: cls.is_registered for cls in REGISTERED_CLASSES},
        "operators": {cls.bl_idname: _operator_callable(cls) for cls in OPERATORS},
        "object_property": hasattr(bpy.types.Object, "fire"),
        "load_handlers": sum(getattr(h, "__name__", "") == "_abandon_bake_on_load" for h in bpy.app.handlers.load_pre),
        "preset_path": settings_presets.SHIPPED_PRESETS in bpy.utils.preset_paths(settings_presets.PRESET_SUBDIR),
        "add_menu": hasattr(bpy.types, "FIRE_MT_add_preset_fire"),
        "cli_command": bool(cli._handles),
    }


def test_every_blender_class_the_add_on_defines_is_in_a_class_list_register_iterates():
    assert set(REGISTERED_CLASSES) == _defined_blender_classes()
    assert len(REGISTERED_CLASSES) == len(set(REGISTERED_CLASSES))  # none registered twice


def _state_when(registered: bool) -> dict:
    """What _state() reads with the add-on registered, or not."""
    return {
        "classes": {cls.__name__: registered for cls in REGISTERED_CLASSES},
        "operators": {cls.bl_idname: registered for cls in OPERATORS},
        "object_property": registered,
        "load_handlers": int(registered),
        "preset_path": registered,
        "add_menu": registered,
        "cli_command": registered,
    }


def test_register_unregister_twice(addon):
    assert _state() == _state_when(registered=True)
    for _ in range(2):
        addon.unregister()
        assert _state() == _state_when(registered=False)
        addon.register()
        assert _state() == _state_when(registered=True)
