"""A premixed gas flame renders blue (Fire › Look › Flame Colour: Premixed Gas), in Cycles and EEVEE, with no
shader of its own: the fire material's ramp."""

import colorsys

import bpy
import numpy as np
import pytest

from blender_fire_addon.content import flame_colour, material
from tests.support.blender_scenes import add_plane, bake, quick_fire, render, set_up_render
from tests.support.eevee import require_eevee
from tools import fire_render


def _hues(pixels, brightest=0.05):
    """Hues (degrees) of the fire's pixels: those brighter than ``brightest`` of the frame's brightest."""
    value = pixels.max(axis=2)
    fire = pixels[value > brightest * value.max()]
    return np.array([colorsys.rgb_to_hsv(*rgb)[0] * 360.0 for rgb in fire])


@pytest.fixture
def burner(empty_scene, cache_dir):
    """A 12 cm burner plate whose gas leaves it at 1 m/s, its flame coloured as premixed gas."""
    plate = add_plane(size=0.12)
    domain = quick_fire(plate, cache_dir=cache_dir, resolution=32, frames=(1, 12))
    plate.fire.emitter.jet.normal_speed = 1.0
    assert bpy.ops.fire.flame_colour(domain=domain.name, colour="PREMIXED") == {"FINISHED"}
    assert flame_colour.flame_colour(material.domain_material(domain)) == "PREMIXED"
    assert bake(domain) == {"FINISHED"}
    empty_scene.frame_set(12)
    floor, camera = set_up_render(empty_scene, size=48, samples=8)
    floor.hide_render = True
    camera.location = (0.0, -1.0, 0.15)
    return domain


def test_the_gas_burner_renders_blue_in_cycles(burner, tmp_path):
    hues = _hues(render(bpy.context.scene, tmp_path / "cycles.png"))
    assert len(hues) > 20
    assert np.median(hues) > 195 and np.median(hues) < 250, np.median(hues)
    assert np.mean((hues > 180) & (hues < 260)) > 0.9


def test_the_gas_burner_renders_blue_in_eevee(burner, tmp_path):
    require_eevee(tmp_path)
    fire_render.use_eevee(bpy.context.scene, burner)
    hues = _hues(render(bpy.context.scene, tmp_path / "eevee.png"))
    assert len(hues) > 20
    assert np.mean((hues > 180) & (hues < 260)) > 0.9, np.median(hues)


def test_wood_is_the_default_and_comes_back(burner):
    mat = material.domain_material(burner)
    assert bpy.ops.fire.flame_colour(domain=burner.name, colour="WOOD") == {"FINISHED"}
    assert flame_colour.flame_colour(mat) == "WOOD"
    mat.node_tree.nodes[material.COLOUR_NODE].color_ramp.elements[0].color = (1, 0, 1, 1)  # the artist's own
    assert flame_colour.flame_colour(mat) is None


def test_the_gas_burner_preset_burns_in_short_blue_cones(empty_scene, cache_dir, tmp_path, openvdb):
    from tests.support.blender_scenes import bake_frames, frame_path, world_density

    assert bpy.ops.fire.add_preset_fire(preset="GAS_BURNER") == {"FINISHED"}
    domain = bpy.context.active_object
    bake_frames(domain, cache_dir, 12, resolution=48)
    points, density = world_density(openvdb, frame_path(domain, 12), domain)
    assert density.sum() > 0
    radius = np.hypot(points[:, 0], points[:, 1])
    ring = (radius > 0.05) & (radius < 0.13)
    assert density[ring].sum() > 0.8 * density.sum()  # round the ring of ports, none in the middle
    height = np.average(points[:, 2], weights=density) - 0.031
    assert 0.0 < height < 0.05, height  # short cones over the ports
    empty_scene.frame_set(12)
    fire_render.stage(empty_scene, domain, width=64, height=48, samples=8)
    hues = _hues(render(empty_scene, tmp_path / "burner.png"), brightest=0.2)
    assert len(hues) > 10
    assert np.mean((hues > 180) & (hues < 260)) > 0.8, np.median(hues)
