"""An emitter's glimmer rate is this fire's own: a bake births as many glimmers per m² and second as the rate
says, whatever the fire's size; Quick Fire and Add › Fire set the rate that gives a fire of their size its
reference fire's look (the preset fires burn as many glimmers as before), and Rate for This Size sets it again."""

import json

import bpy
import pytest

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.content import preset_scenes
from blender_fire_addon.core import DEFAULT_GLIMMER_RATE
from blender_fire_addon.scene import paths
from blender_fire_addon.scene.emission_shown import baked_fire_scale, emitter_now
from tests.support.blender_scenes import add_plane, quick_fire
from tests.support.panel_drawing import draw_each


def _born_per_second(domain) -> float:
    """Glimmers born a second over the bake: every one gets the next ident, which the last frame's state keeps."""
    settings = domain.fire.domain
    folder = paths.absolute_path(settings.bake_directory)
    state = bake_folder.read_npz(bake_folder.state_file(folder, settings.frame_end))
    meta = json.loads(str(state["meta"]))
    return meta["next_ident"] / meta["time"]


def test_a_bake_births_the_rate_its_label_says_on_a_fire_half_its_reference(empty_scene, cache_dir):
    plane = add_plane(size=0.5)  # 0.25 m²: a fire half the default settings' 1 m reference
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=16, frames=(1, 12), seed=2)
    k = baked_fire_scale(bpy.context, domain)
    assert k == pytest.approx(0.5, rel=1e-3)
    e = plane.fire.emitter
    # Quick Fire set the reference fire's look at this size: 2^2.5 times the default per m².
    assert e.glimmer_rate == pytest.approx(DEFAULT_GLIMMER_RATE * 0.5**-2.5, rel=1e-3)
    e.glimmer_rate = 4000.0  # 1000 a second on the plane
    total, rate = emitter_now(bpy.context.scene, plane)
    assert (total, rate) == pytest.approx((1000.0, 4000.0), rel=1e-4)
    assert "About 1000 glimmers a second while it all burns" in draw_each(plane)["FIRE_PT_emitter"]["labels"]
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    born = _born_per_second(domain)
    print(f"rate 4000 per m² on 0.25 m²: {born:.0f} born a second")
    assert born == pytest.approx(1000.0, rel=0.1)  # Poisson: 500 in the half second, σ 22; a reference's 5657

    domain.fire.domain.artist.flame_density = 1.5
    total, rate = emitter_now(bpy.context.scene, plane)
    assert total == pytest.approx(1500.0, rel=1e-4)
    labels = draw_each(plane)["FIRE_PT_emitter"]["labels"]
    assert "With Flame Density and Fuel Strength: 6000 per m² and second" in labels


def test_rate_for_this_size_sets_the_default_look_for_the_fire_as_scaled(empty_scene, cache_dir):
    plane = add_plane(size=0.5)
    quick_fire(plane, cache_dir=cache_dir, resolution=16)
    plane.scale = (4.0, 4.0, 1.0)  # now 2 m across: twice its reference
    bpy.context.view_layer.update()
    bpy.context.view_layer.objects.active = plane
    assert bpy.ops.fire.rate_for_size() == {"FINISHED"}
    assert plane.fire.emitter.glimmer_rate == pytest.approx(DEFAULT_GLIMMER_RATE * 2**-2.5, rel=1e-3)


@pytest.mark.parametrize("key", ["TORCH", "CAMPFIRE", "FIRE_TRAIL"])
def test_a_preset_fires_emitters_burn_its_reference_rate_scaled_to_its_size(empty_scene, key):
    """As before the rate was this fire's: the preset's rate for its reference fire × k^−2.5, k as a bake finds
    it (the Fire Trail's from its flame height)."""
    domain = preset_scenes.build_preset_fire(bpy.context, key)
    k = baked_fire_scale(bpy.context, domain)
    emitters = [ob for ob in bpy.data.objects if ob.fire.role == "EMITTER" and ob.fire.emitter.domain == domain]
    reference = {"TORCH": preset_scenes.TORCH_RATE, "CAMPFIRE": preset_scenes.CAMPFIRE_RATE}.get(
        key, preset_scenes.TRAIL_RATE
    )
    assert emitters
    for ob in emitters:
        assert ob.fire.emitter.glimmer_rate == pytest.approx(reference * k**-2.5, rel=1e-5), ob.name
