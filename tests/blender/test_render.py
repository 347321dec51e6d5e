"""A Cycles render of a baked frame shows the fire and lights the floor (loose thresholds: 4.5 and 5.2
differ in brightness by up to 2×)."""

import pytest

from blender_fire_addon.content import light_rig
from tests.support.blender_scenes import add_sphere, bake, project, quick_fire, render, set_up_render


@pytest.fixture
def baked_scene(empty_scene, cache_dir):
    sphere = add_sphere()
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=32, frames=(1, 12))
    assert bake(domain) == {"FINISHED"}
    sphere.hide_render = True  # judge the fire itself, not the lit emitter in front of it
    floor, camera = set_up_render(empty_scene)
    empty_scene.frame_set(12)
    return empty_scene, domain, camera


def _patch(pixels, centre, half=2):
    column, row = centre
    return pixels[row - half : row + half + 1, column - half : column + half + 1].reshape(-1, 3)


def test_the_fire_renders_warm_and_bright_and_the_rest_dark(baked_scene, tmp_path):
    scene, domain, camera = baked_scene
    pixels = render(scene, tmp_path / "fire.png")
    left, bottom = project(scene, camera, (-0.6, 0, -0.4))
    right, top = project(scene, camera, (0.6, 0, 1.0))
    fire = pixels[bottom:top, left:right].reshape(-1, 3)
    bright = fire[fire.max(axis=1) > 0.3]
    assert len(bright) > 0.1 * len(fire)  # the fire covers a good part of its box
    r, g, b = bright.mean(axis=0)
    assert r > 0.5 and r > g > b  # warm: red over green over blue
    sky = _patch(pixels, project(scene, camera, (-1.4, 0.0, 1.9)))
    assert sky.max() < 0.05


def test_the_fire_lights_the_floor_but_not_itself(baked_scene, tmp_path):
    scene, domain, camera = baked_scene
    floor_spot = project(scene, camera, (1.4, -0.8, -0.55))  # beside the fire, where the picture is not clipped
    left, bottom = project(scene, camera, (-0.4, 0, 0.0))
    right, top = project(scene, camera, (0.4, 0, 0.8))
    lit_pixels = render(scene, tmp_path / "lit.png")
    for light in light_rig.light_collection(domain).objects:
        light.hide_render = True
    unlit_pixels = render(scene, tmp_path / "unlit.png")
    lit, unlit = _patch(lit_pixels, floor_spot).mean(axis=0), _patch(unlit_pixels, floor_spot).mean(axis=0)
    # Unlit, the floor still gets the volume's own emission (Cycles lights with emissive volumes too);
    # the lights must add clearly more.
    assert lit.mean() > 1.5 * unlit.mean() + 0.1
    assert lit[0] > lit[2]  # fire light is warm
    # Light linking keeps the lights off the fire's own volume: it looks the same with and without them.
    fire_lit, fire_unlit = lit_pixels[bottom:top, left:right].mean(), unlit_pixels[bottom:top, left:right].mean()
    assert abs(fire_lit - fire_unlit) < 0.1 * fire_unlit + 0.02
