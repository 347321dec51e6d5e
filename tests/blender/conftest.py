"""Blender tests drive the real bpy module (Blender as a Python module).

Without bpy these tests skip, unless FIRE_REQUIRE_BPY=1 (set by tools/test.sh and CI): then a missing bpy
is an error, so a broken environment can never pass as green.
"""

import os
import tempfile

import pytest

# Before bpy is imported: Blender must never write into the user's ~/.config during tests.
_user_resources = tempfile.mkdtemp(prefix="glimmer_fire_blender_user_")
os.environ["BLENDER_USER_RESOURCES"] = _user_resources

try:
    import bpy
except ImportError as exc:  # pragma: no cover - depends on the environment
    if os.environ.get("FIRE_REQUIRE_BPY") == "1":
        raise RuntimeError("FIRE_REQUIRE_BPY=1 but the bpy module cannot be imported") from exc
    pytest.skip("bpy (Blender as a Python module) is not installed", allow_module_level=True)


@pytest.fixture(scope="session")
def openvdb():
    """Blender's bundled OpenVDB bindings."""
    from blender_fire_addon.bake import vdb_io

    return vdb_io.load_openvdb()


@pytest.fixture(scope="session")
def addon():
    """The add-on registered once per session; unregistered at the end, because bpy 4.5 hangs at exit
    while an operator class is still registered."""
    import blender_fire_addon

    blender_fire_addon.register()
    yield blender_fire_addon
    blender_fire_addon.unregister()


@pytest.fixture
def empty_scene(addon):
    """A factory-empty file for each test (the add-on stays registered)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    yield bpy.context.scene


@pytest.fixture
def cache_dir(tmp_path):
    """An absolute cache folder for a test's bakes."""
    folder = tmp_path / "fire_cache"
    folder.mkdir()
    return folder
