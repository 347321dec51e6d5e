"""The char in EEVEE (Blender 5.x's EEVEE, 4.5's EEVEE Next): the same charred board as the Cycles test
(test_spreading_fire), rendered in EEVEE, is darker where it burnt and alike at both ends before."""

import bpy

from tests.blender.test_spreading_fire import assert_darker_where_it_burnt, charred_board
from tests.support.eevee import require_eevee
from tools import fire_render


def test_an_eevee_render_of_the_charred_surface_is_darker_where_it_burnt(empty_scene, cache_dir, tmp_path):
    require_eevee(tmp_path)
    scene = charred_board(cache_dir)
    scene.render.engine = fire_render.EEVEE_ENGINE
    scene.eevee.taa_render_samples = 4
    assert_darker_where_it_burnt(scene, tmp_path)
    assert bpy.context.scene.render.engine == fire_render.EEVEE_ENGINE
