"""The char before any bake: the live preview of a spreading fire writes its char (the front as the preview
computes it), so the viewport shows the board blackening behind the front while the artist scrubs; a bake's
char is not overwritten by a preview."""

import bpy
import pytest

from blender_fire_addon.content import char
from tests.blender.test_spreading_fire import FPS, add_ignition, burnt_at, spreading
from tests.support.blender_scenes import quick_fire


def test_the_live_preview_chars_the_board_before_any_bake(empty_scene, cache_dir):
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=20, y_subdivisions=4, size=1.0)
    board = bpy.context.active_object
    domain = quick_fire(board, cache_dir=cache_dir, resolution=12, frames=(1, 48))
    spreading(board, speed=0.5, burn_time=0.5)
    add_ignition(domain, (-0.5, 0.0, 0.0))
    scene = bpy.context.scene
    scene.frame_set(1)
    assert char.IGNITION_ATTRIBUTE not in board.data.attributes
    domain.fire.domain.preview.enabled = True
    scene.frame_set(2)
    assert char.IGNITION_ATTRIBUTE in board.data.attributes and char.CHAR_MODIFIER in board.modifiers
    assert char.CHAR_NODE in board.active_material.node_tree.nodes
    # Lit at the left end at 0 s (frame 0): burnt out after its 0.5 s, the right end (1 m on) not reached yet.
    assert burnt_at(board, 6, (-0.5, 0.0, 0.0)) == pytest.approx(6 / FPS / 0.5, abs=0.03)
    assert burnt_at(board, 24, (-0.5, 0.0, 0.0)) == pytest.approx(1.0)
    assert burnt_at(board, 24, (0.5, 0.0, 0.0)) == 0.0
    domain.fire.domain.preview.enabled = False

    # Baked, the domain's char is the bake's: a preview leaves it.
    domain.fire.domain.frame_end = 2
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    ignition = board.data.attributes[char.IGNITION_ATTRIBUTE]
    ignition.data.foreach_set("value", [123.0] * len(ignition.data))  # marks what the bake left
    domain.fire.domain.preview.enabled = True
    scene.frame_set(3)
    assert {d.value for d in board.data.attributes[char.IGNITION_ATTRIBUTE].data} == {123.0}
    domain.fire.domain.preview.enabled = False
