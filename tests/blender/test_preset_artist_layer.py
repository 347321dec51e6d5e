"""The shipped settings presets set the artist layer: each recipe, written with the paper's parameters
(tools/make_presets), is saved as artist controls over the default domain's and a paper-level remainder under
Advanced (content/artist_presets), and the engine gets the same settings from it as from the recipe."""

import bpy
import pytest

from blender_fire_addon.content import settings_presets
from blender_fire_addon.scene import engine_settings
from tests.support.settings import assert_same_settings
from tools import make_presets


def _new_domain(name):
    domain = bpy.data.objects.new(name, bpy.data.volumes.new(name))
    bpy.context.scene.collection.objects.link(domain)
    domain.fire.role = "DOMAIN"
    return domain


def _engine(domain):
    settings = domain.fire.domain
    return engine_settings.fire_settings(settings, 1.0 / 48.0, ()), engine_settings.density_settings(settings)


@pytest.mark.parametrize("stem", list(make_presets.RECIPES))
def test_a_shipped_preset_gives_the_engine_its_recipes_settings(empty_scene, stem):
    recipe = _new_domain("Recipe")
    make_presets.apply_recipe(recipe.fire.domain, make_presets.RECIPES[stem])  # the paper's parameters alone
    shipped = _new_domain("Shipped")
    settings_presets.load_preset(bpy.context, shipped, settings_presets.shipped_preset_path(stem))
    (fire, density), (shipped_fire, shipped_density) = _engine(recipe), _engine(shipped)
    assert_same_settings(shipped_fire, fire, f"{stem} fire", rtol=2e-6, atol=1e-9)
    assert_same_settings(shipped_density, density, f"{stem} density", rtol=2e-6, atol=1e-9)


def test_the_presets_characters_read_in_the_artist_controls(empty_scene):
    artist = {}
    for stem in ("Candle", "Gas_Burner", "Torch", "Tempest", "Campfire"):
        domain = _new_domain(stem)
        settings_presets.load_preset(bpy.context, domain, settings_presets.shipped_preset_path(stem))
        artist[stem] = domain.fire.domain.artist
    # Short tongues (a fifth, a tenth of the default chain step), calm; the candle hotter at its core.
    assert artist["Candle"].flame_height == pytest.approx(0.2) and artist["Candle"].wildness < 0.2
    assert artist["Candle"].temperature > 1.05
    assert artist["Gas_Burner"].flame_height == pytest.approx(0.1) and artist["Gas_Burner"].wildness < 0.3
    # The torch puffs harder than the default, the tempest's storm is wilder still; the campfire is the default.
    assert 1.0 < artist["Torch"].wildness < artist["Tempest"].wildness
    c = artist["Campfire"]
    assert (c.flame_height, c.wildness, c.flame_density, c.temperature, c.flicker_speed) == (1.0,) * 5
