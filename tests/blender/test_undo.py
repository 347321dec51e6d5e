"""Undo and Redo around bakes: Ctrl+Z after a bake, a rebake or Free Fire Bake must never leave a domain
pointing at a deleted folder (bake/retention.py keeps a folder while Undo can show it).

The bpy module undoes headless: ``bpy.ops.ed.undo_push`` / ``undo`` / ``redo`` work in 4.5 and 5.2, and an
operator pushes its own undo step only when called as the interface calls it, with ``undo=True``
(``bpy.ops.fire.bake("EXEC_DEFAULT", True, ...)``); a plain script call pushes none.
"""

import os

import bpy
import pytest

from blender_fire_addon.scene import paths
from tests.support.blender_scenes import add_sphere, evaluated_grids, quick_fire


def _shown(domain_name="Fire"):
    """The folder the domain shows, and whether its last frame is there (Blender can read it)."""
    domain = bpy.data.objects[domain_name]  # Undo replaces every object: look it up again
    settings = domain.fire.domain
    if not settings.bake_directory:
        return None
    folder = paths.absolute_path(settings.bake_directory)
    assert os.path.isfile(os.path.join(folder, f"fire_{settings.baked_frame_end:04d}.vdb")), folder
    grids = evaluated_grids(domain, settings.baked_frame_end)
    assert grids.is_loaded and grids.error_message == "", grids.error_message
    return os.path.basename(folder)


def _as_the_interface(operator, **properties):
    """An operator called as a button calls it: it pushes its undo step."""
    return operator("EXEC_DEFAULT", True, **properties)


def _undo():
    bpy.ops.ed.undo()


def _redo():
    bpy.ops.ed.redo()


@pytest.fixture
def domain(empty_scene, cache_dir):
    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=12, frames=(1, 3))
    domain.name = "Fire"
    bpy.ops.ed.undo_push(message="Quick Fire")
    return domain


def test_the_bake_is_an_undo_step():
    from blender_fire_addon.operators.bake import FIRE_OT_bake

    assert "UNDO" in FIRE_OT_bake.bl_options


def test_undo_after_a_bake_a_rebake_and_a_free_never_points_at_a_deleted_folder(domain, cache_dir):
    assert _as_the_interface(bpy.ops.fire.bake, domain="Fire") == {"FINISHED"}
    assert _shown() == "bake_0001"
    assert _as_the_interface(bpy.ops.fire.bake, domain="Fire") == {"FINISHED"}
    assert _shown() == "bake_0002"
    assert _as_the_interface(bpy.ops.fire.free_bake, domain="Fire") == {"FINISHED"}
    assert _shown() is None

    _undo()  # the free
    assert _shown() == "bake_0002"
    _undo()  # the rebake
    assert _shown() == "bake_0001"
    _undo()  # the bake
    assert _shown() is None
    _redo()
    assert _shown() == "bake_0001"
    _redo()
    assert _shown() == "bake_0002"

    # A bake after an undo: the undone branch is gone, its folder too once the file is closed.
    _undo()
    assert _shown() == "bake_0001"
    assert _as_the_interface(bpy.ops.fire.bake, domain="Fire") == {"FINISHED"}
    assert _shown() == "bake_0003"
    _undo()
    assert _shown() == "bake_0001"
    assert sorted(p.name for p in cache_dir.iterdir()) == ["bake_0001", "bake_0002", "bake_0003"]
    bpy.ops.wm.read_homefile(use_empty=True)  # the undo history is gone: what nothing shows goes
    assert sorted(p.name for p in cache_dir.iterdir()) == ["bake_0001"]  # what the discarded state showed stays


def test_a_saved_file_keeps_the_bake_it_shows_and_the_rest_goes_when_it_is_closed(domain, cache_dir, tmp_path):
    blend = tmp_path / "shot.blend"
    assert _as_the_interface(bpy.ops.fire.bake, domain="Fire") == {"FINISHED"}
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    assert _as_the_interface(bpy.ops.fire.bake, domain="Fire") == {"FINISHED"}
    assert _as_the_interface(bpy.ops.fire.bake, domain="Fire") == {"FINISHED"}
    _undo()
    assert _shown() == "bake_0002"
    bpy.ops.wm.open_mainfile(filepath=str(blend))  # closing without saving: the saved file shows bake_0001
    assert sorted(p.name for p in cache_dir.iterdir()) == ["bake_0001", "bake_0002"]  # 0002: shown when closed
    assert _shown() == "bake_0001"
    assert _as_the_interface(bpy.ops.fire.bake, domain="Fire") == {"FINISHED"}  # bake_0004 (numbers never reused)
    # bake_0002 no state of this session showed, and no saved file shows: deleted at once.
    assert sorted(p.name for p in cache_dir.iterdir()) == ["bake_0001", "bake_0004"]
    bpy.ops.wm.save_mainfile()
    bpy.ops.wm.read_homefile(use_empty=True)
    assert sorted(p.name for p in cache_dir.iterdir()) == ["bake_0004"]


def test_a_renamed_domain_keeps_its_bake_folders(domain, tmp_path):
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "shot.blend"))
    domain = bpy.data.objects["Fire"]
    domain.fire.domain.cache_directory = ""  # the default, which follows the domain's name
    assert _as_the_interface(bpy.ops.fire.bake, domain="Fire") == {"FINISHED"}
    assert domain.fire.domain.cache_directory == "//fire_cache/Fire/"  # fixed by the first bake
    bpy.data.objects["Fire"].name = "Torch"
    bpy.ops.ed.undo_push(message="rename")
    assert _as_the_interface(bpy.ops.fire.bake, domain="Torch") == {"FINISHED"}
    assert _shown("Torch") == "bake_0002"
    cache = tmp_path / "fire_cache" / "Fire"
    assert sorted(p.name for p in cache.iterdir()) == ["bake_0001", "bake_0002"]
    assert _as_the_interface(bpy.ops.fire.free_bake, domain="Torch") == {"FINISHED"}
    bpy.ops.wm.read_homefile(use_empty=True)
    assert list(cache.iterdir()) == []  # both were its own: none orphaned by the new name
