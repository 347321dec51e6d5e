"""The add-on registers and unregisters cleanly, more than once, and leaves nothing behind."""

import bpy

OPERATORS = ("quick_fire", "add_flow_primitive", "add_material", "bake", "free_bake")


def _state():
    return {
        "operators": [hasattr(bpy.ops.fire, name) and _operator_exists(name) for name in OPERATORS],
        "object_property": hasattr(bpy.types.Object, "fire"),
        "panels": [hasattr(bpy.types, name) for name in ("FIRE_PT_fire", "FIRE_PT_bake", "FIRE_PT_sidebar")],
        "load_handlers": sum(getattr(h, "__name__", "") == "_forget_bake_on_load"
                             for h in bpy.app.handlers.load_pre),
    }


def _operator_exists(name):
    try:
        getattr(bpy.ops.fire, name).get_rna_type()
        return True
    except KeyError:
        return False


def test_register_unregister_twice(addon):
    registered = _state()
    assert registered == {"operators": [True] * 5, "object_property": True, "panels": [True] * 3,
                          "load_handlers": 1}
    for _ in range(2):
        addon.unregister()
        assert _state() == {"operators": [False] * 5, "object_property": False, "panels": [False] * 3,
                            "load_handlers": 0}
        addon.register()
        assert _state() == registered


def test_the_package_imports_without_bpy_side_effects():
    import importlib

    import blender_fire_addon

    # Importing the package itself must not import the Blender layer (the engine works without Blender).
    source = importlib.util.find_spec("blender_fire_addon").origin
    text = open(source).read()
    assert "import bpy" not in text.split("def register")[0]
    assert callable(blender_fire_addon.register) and callable(blender_fire_addon.unregister)


def test_the_bake_worker_modules_never_import_bpy():
    import pathlib

    import blender_fire_addon

    root = pathlib.Path(blender_fire_addon.__file__).parent
    for name in ("bake_job.py", "bake_folder.py"):
        lines = (root / name).read_text().splitlines()
        imports = [line for line in lines if line.strip().startswith(("import bpy", "from bpy", "import mathutils"))]
        assert imports == [], name
