"""The Physics tab behaves like Blender's: a Fire panel only for objects that can take a role, turned on by a
button; sub-panels at most two levels deep; no label twice in a panel; a control that needs another switch
greyed out with a line naming it; the artist's controls first in the Domain panel."""

from types import SimpleNamespace

import bpy
import pytest

from blender_fire_addon import panels
from blender_fire_addon.content import material
from blender_fire_addon.panels.physics import FIRE_PT_fire
from tests.support.blender_scenes import add_sphere, quick_fire, select_only
from tests.support.panel_drawing import draw_each, panel_depth

CONTINUATION_LABELS = {"Max", "End"}
"""The second field of a Min / Max or Start / End pair, drawn under the first in an aligned column, as
Blender's own range pairs."""


@pytest.fixture
def fire_scene(empty_scene, cache_dir):
    sphere = add_sphere()
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=16, frames=(1, 10))
    select_only(domain)
    bpy.ops.fire.add_flow_primitive(kind="VORTEX")
    return domain, sphere, bpy.context.active_object


def _fire_panel_shown(obj) -> bool:
    return FIRE_PT_fire.poll(SimpleNamespace(object=obj))


def test_no_sub_panel_is_deeper_than_two_levels():
    depths = {cls.__name__: panel_depth(cls) for cls in panels.classes if issubclass(cls, bpy.types.Panel)}
    assert max(depths.values()) <= 2, {name: d for name, d in depths.items() if d > 2}
    assert depths["FIRE_PT_domain_puffing"] == 2 and depths["FIRE_PT_domain_glimmers"] == 2


def test_no_fire_panel_on_cameras_and_lights(empty_scene):
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    light = bpy.data.objects.new("Light", bpy.data.lights.new("Light", "POINT"))
    empty = bpy.data.objects.new("Empty", None)
    curve = bpy.data.objects.new("Curve", bpy.data.curves.new("Curve", "CURVE"))
    for obj in (camera, light, empty, curve):
        bpy.context.scene.collection.objects.link(obj)
    assert not _fire_panel_shown(camera) and not _fire_panel_shown(light)
    assert _fire_panel_shown(empty) and _fire_panel_shown(curve) and _fire_panel_shown(add_sphere())
    assert not any(name.startswith("FIRE_PT_") for name in draw_each(camera))


def test_a_role_is_turned_on_by_a_button_for_its_object_type_and_off_by_an_x(fire_scene):
    domain, sphere, vortex = fire_scene
    mesh = add_sphere(location=(3.0, 0.0, 0.0))
    assert draw_each(mesh)["FIRE_PT_fire"]["enum_buttons"] == [("role", "EMITTER")]
    empty = bpy.data.objects.new("Empty", None)
    bpy.context.scene.collection.objects.link(empty)
    assert draw_each(empty)["FIRE_PT_fire"]["enum_buttons"] == [("role", "FLOW"), ("role", "IGNITION")]
    for obj in (domain, sphere, vortex):
        assert draw_each(obj)["FIRE_PT_fire"]["enum_buttons"] == [("role", "NONE")]  # the X
    curve = bpy.data.objects.new("Curve", bpy.data.curves.new("Curve", "CURVE"))
    bpy.context.scene.collection.objects.link(curve)
    assert draw_each(curve)["FIRE_PT_fire"]["enum_buttons"] == [("role", "EMITTER")]  # it burns once it has faces
    hair = bpy.data.objects.new("Hair", bpy.data.hair_curves.new("Hair"))
    bpy.context.scene.collection.objects.link(hair)
    shown = draw_each(hair)["FIRE_PT_fire"]
    assert "enum_buttons" not in shown and any("convert it to a mesh" in t for t in shown["labels"])


def test_no_panel_shows_a_label_twice(fire_scene):
    domain, sphere, vortex = fire_scene
    domain.fire.domain.smoke.amount = 0.5
    for obj in (domain, sphere, vortex):
        for panel, record in draw_each(obj).items():
            labels = [text for text, _, _ in record.get("shown", []) if text not in CONTINUATION_LABELS]
            repeated = {text for text in labels if labels.count(text) > 1}
            assert not repeated, f"{panel} shows {sorted(repeated)} twice"


def test_the_artist_controls_come_first_in_the_domain_panel_and_the_papers_parameters_under_advanced(fire_scene):
    domain, _, _ = fire_scene
    drawn = draw_each(domain)
    first = [name for _, name, _ in drawn["FIRE_PT_domain"]["shown"][:6]]
    assert first == ["flame_height", "wildness", "flame_density", "amount", "temperature", "flicker_speed"]
    by_name = {cls.__name__: cls for cls in panels.classes}
    advanced = by_name["FIRE_PT_domain_advanced"]
    assert "DEFAULT_CLOSED" in advanced.bl_options
    for name in ("size", "puffing", "glimmers", "field", "vortices", "density", "smoke"):
        assert by_name[f"FIRE_PT_domain_{name}"].bl_parent_id == "FIRE_PT_domain_advanced", name


def _active(record, prop_name) -> bool:
    return next(active for _, name, active in record["shown"] if name == prop_name)


def test_controls_that_need_another_switch_are_greyed_out_with_a_line_naming_it(fire_scene):
    domain, _, _ = fire_scene
    mat = material.domain_material(domain)
    assert not material.reads_temperature(mat)  # a Quick Fire's material: no blackbody, no blue base
    drawn = draw_each(domain)
    density, look, smoke = drawn["FIRE_PT_domain_density"], drawn["FIRE_PT_look"], drawn["FIRE_PT_domain_smoke"]
    assert not _active(density, "temperature_old") and not _active(density, "temperature_young")
    assert any("need Blackbody" in text for text in density["labels"])
    blue = next(active for text, _, active in look["shown"] if text == "Blue")
    assert not blue and any("Blue needs a Blue Base" in text for text in look["labels"])
    assert not _active(smoke, "rise") and any("raise Smoke" in text for text in smoke["labels"])

    material.look_nodes(mat)[material.VOLUME_NODE].inputs["Blackbody Intensity"].default_value = 1.0
    nodes = material.look_nodes(mat)
    nodes[material.BLUE_BASE_NODE].object = domain
    domain.fire.domain.smoke.amount = 0.5
    drawn = draw_each(domain)
    assert _active(drawn["FIRE_PT_domain_density"], "temperature_old")
    assert next(active for text, _, active in drawn["FIRE_PT_look"]["shown"] if text == "Blue")
    assert _active(drawn["FIRE_PT_domain_smoke"], "rise")


def test_the_add_fire_menu_gives_each_entry_its_own_icon_and_settings_presets_are_named_apart(addon):
    from blender_fire_addon.content import settings_presets
    from blender_fire_addon.content.preset_scenes import PRESET_FIRES
    from blender_fire_addon.panels.menus import IGNITION_ICON, PRESET_FIRE_ICONS
    from blender_fire_addon.panels.presets import shown_name
    from blender_fire_addon.panels.sidebar import FLOW_PRIMITIVE_BUTTONS

    icons = (
        [PRESET_FIRE_ICONS[p.key] for p in PRESET_FIRES]
        + [icon for _, _, icon in FLOW_PRIMITIVE_BUTTONS]
        + [IGNITION_ICON]
    )
    assert len(set(icons)) == len(icons)
    fire_names = {p.label for p in PRESET_FIRES}
    assert shown_name(settings_presets.shipped_preset_path("Candle")) == "Candle Settings"
    assert shown_name("/some/user/presets/My_Fire.py") == "My Fire"
    for stem in ("Candle", "Torch", "Campfire", "Tempest"):
        assert shown_name(settings_presets.shipped_preset_path(stem)) not in fire_names
