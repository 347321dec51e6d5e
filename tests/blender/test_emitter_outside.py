"""A still emitter outside its domain's box bakes no fire: the bake says so as it starts (issue 28)."""

import bpy

from tests.support.blender_scenes import add_sphere, bake, quick_fire


def test_a_still_emitter_moved_out_of_its_box_is_named_as_the_bake_starts(empty_scene, cache_dir, capfd):
    sphere = add_sphere(radius=0.3)
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=12, frames=(1, 2))
    capfd.readouterr()
    assert bake(domain) == {"FINISHED"}
    assert "outside the fire's box" not in capfd.readouterr().out  # inside: nothing to say
    sphere.location.x = 4.0 * domain.matrix_world.to_scale().x  # moved after its Quick Fire, not keyframed
    bpy.context.view_layer.update()
    assert bake(domain) == {"FINISHED"}
    out = capfd.readouterr().out
    assert f'Warning: "{sphere.name}" is outside the fire\'s box: its fire is cut off there' in out, out
