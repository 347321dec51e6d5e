"""The extension as an artist gets it: Blender's extension tool validates and builds the zip, and a fresh
Blender (another Python process, its user folder in a scratch directory) installs it from disk, enables it,
and bakes with it — a preset fire through the Bake operator and a part of a bake through the command."""

import pathlib
import zipfile

from tests.support import fresh_blender
from tools import build_extension

MODULE = "bl_ext.user_default.glimmer_fire"

# Runs in the fresh Blender; prints one JSON line of what it found.
INSTALL_AND_BAKE = r"""
import importlib, json, os, sys
import bpy, addon_utils
zip_path, work, module = sys.argv[1:4]
report = {}
report["install"] = sorted(bpy.ops.extensions.package_install_files(
    filepath=zip_path, repo="user_default", enable_on_install=True))
report["enabled"] = module in bpy.context.preferences.addons
extension = importlib.import_module(module)
report["folder"] = os.path.dirname(extension.__file__)
report["campfire_preset"] = bpy.utils.preset_find("Campfire", "glimmer_fire/domain")
report["add"] = sorted(bpy.ops.fire.add_preset_fire(preset="CANDLE"))
domain = bpy.context.active_object
with bpy.context.temp_override(object=domain):
    report["remove_shipped"] = sorted(bpy.ops.fire.domain_preset_add(name="Campfire", remove_name=True))
settings = domain.fire.domain
settings.cache_directory = os.path.join(work, "cache")
settings.resolution = 16
settings.use_scene_frame_range = False
settings.frame_start, settings.frame_end = 1, 3
report["bake"] = sorted(bpy.ops.fire.bake(domain=domain.name))
report["baked"] = [settings.baked_frame_start, settings.baked_frame_end]
blend = os.path.join(work, "candle.blend")
bpy.ops.wm.save_as_mainfile(filepath=blend)
cli = importlib.import_module(module + ".bake.cli")
part = os.path.join(work, "part")
report["command"] = cli.main([blend, "--domain", domain.name, "--frames", "2-3", "--output", part])
report["part"] = sorted(os.listdir(part))
addon_utils.disable(module, default_set=True)  # Blender 4.5 hangs at exit while an operator is registered
print("REPORT " + json.dumps(report))
sys.stdout.flush()
os._exit(0)
"""


def test_blenders_extension_tool_validates_the_extension():
    assert "Success" in build_extension.validate()


def test_the_built_zip_installs_from_disk_enables_and_bakes(tmp_path):
    zip_path = build_extension.build(tmp_path / "dist")
    with zipfile.ZipFile(zip_path) as archive:
        names = archive.namelist()
    assert "blender_manifest.toml" in names and "__init__.py" in names and "core/simulation.py" in names
    assert "presets/glimmer_fire/domain/Campfire.py" in names and "maps/burning_ring_fuel.png" in names
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc") or n.startswith(("tests/", "."))]

    work = tmp_path / "work"
    work.mkdir()
    report = fresh_blender.run_for_report(
        INSTALL_AND_BAKE, str(zip_path), str(work), MODULE, user_folder=tmp_path / "user", cwd=tmp_path
    )
    installed = tmp_path / "user" / "extensions" / "user_default" / "glimmer_fire"
    assert report["install"] == ["FINISHED"] and report["enabled"]
    assert pathlib.Path(report["folder"]) == installed
    # The shipped presets are found in the installed extension, and Blender keeps them read-only.
    assert pathlib.Path(report["campfire_preset"]).parent == installed / "presets" / "glimmer_fire" / "domain"
    assert report["remove_shipped"] == ["CANCELLED"]
    assert report["add"] == ["FINISHED"] and report["bake"] == ["FINISHED"] and report["baked"] == [1, 3]
    assert report["command"] == 0
    assert report["part"] == [
        "bake.json",
        "fire_0002.vdb",
        "fire_0003.vdb",
        "lights_0002.npz",
        "lights_0003.npz",
        "state_0003.npz",
    ]
