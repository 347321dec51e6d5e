"""Messages that confused (issue 28, finding 12): each says what happened, and the case it got wrong works.

The own bake after Undo, ``--load`` on a folder that is no bake, the replay before a farm part far past the
range's start, and the bake counter at its maximum.
"""

import json
import os

import bpy
import pytest

from blender_fire_addon.bake import display
from tests.support.blender_scenes import add_sphere, quick_fire


@pytest.fixture
def domain(empty_scene, cache_dir):
    domain = quick_fire(add_sphere(subdivisions=1), cache_dir=cache_dir, resolution=12, frames=(1, 2))
    domain.name = "Fire"
    bpy.ops.ed.undo_push(message="Quick Fire")
    return domain


def _bake_as_the_interface():
    """A bake as its button runs it: with its own undo step."""
    assert bpy.ops.fire.bake("EXEC_DEFAULT", True, domain="Fire") == {"FINISHED"}
    return os.path.basename(bpy.data.objects["Fire"].fire.domain.bake_directory.rstrip("/\\"))


def test_the_own_bake_loads_after_undo_and_a_rebake(domain, cache_dir):
    assert _bake_as_the_interface() == "bake_0001"
    bpy.ops.ed.undo()  # the domain's properties go back to before the bake: its folder stays
    assert _bake_as_the_interface() == "bake_0002"
    marker = json.loads((cache_dir / "bake_0001" / "bake.json").read_text())
    assert marker["domain_id"] == bpy.data.objects["Fire"].fire.domain.bake_identity  # the same domain's

    folder = str(cache_dir / "bake_0001")
    shown = display.show_bake_folder(bpy.context.scene, bpy.data.objects["Fire"], folder)
    assert (shown.first, shown.last) == (1, 2)


def test_another_domains_bake_of_the_same_name_is_named_as_such(domain, cache_dir):
    assert _bake_as_the_interface() == "bake_0001"
    folder = cache_dir / "bake_0001"
    marker = json.loads((folder / "bake.json").read_text())
    (folder / "bake.json").write_text(json.dumps({**marker, "domain_id": "0123456789abcdef"}))
    with pytest.raises(display.BakeFolderProblem) as refused:
        display.show_bake_folder(bpy.context.scene, bpy.data.objects["Fire"], str(folder))
    assert 'another domain named "Fire"' in str(refused.value)
    assert 'not of "Fire"' not in str(refused.value)
