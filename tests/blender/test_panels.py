"""The panels draw for every role without errors, every property they show exists, and a domain's settings
are greyed out while it bakes. (Headless Blender has no window to draw into, so each panel's draw() runs
against a layout that records what it is asked to show.)"""

import bpy
import pytest

from blender_fire_addon.bake.session import BakeSession
from tests.support.blender_scenes import add_sphere, quick_fire, select_only
from tests.support.panel_drawing import draw_all


@pytest.fixture
def fire_scene(empty_scene, cache_dir):
    sphere = add_sphere()
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=16, frames=(1, 30))
    select_only(domain)
    bpy.ops.fire.add_flow_primitive(kind="VORTEX")
    return domain, sphere, bpy.context.active_object


def test_each_role_gets_its_panels(fire_scene):
    domain, sphere, vortex = fire_scene
    shown = {name for name, _ in draw_all(domain)["panels"]}
    assert {
        "FIRE_PT_fire",
        "FIRE_PT_domain",
        "FIRE_PT_domain_field",
        "FIRE_PT_bake",
        "FIRE_PT_look",
        "FIRE_PT_lights",
        "FIRE_PT_sidebar",
    } <= shown
    assert "FIRE_PT_emitter" not in shown
    assert {"FIRE_PT_emitter", "FIRE_PT_emitter_maps"} <= {n for n, _ in draw_all(sphere)["panels"]}
    sphere.fire.emitter.emission = "VOLUME"
    draw_all(sphere)
    flow = draw_all(vortex)
    assert "FIRE_PT_flow" in {n for n, _ in flow["panels"]}
    assert ("core_radius", True) in flow["props"]


def test_the_look_panel_shows_the_materials_colour_ramp(fire_scene):
    domain, _, _ = fire_scene
    record = draw_all(domain)
    assert record["ramps"] == ["Fire Colour"]
    assert "fire.bake" in record["operators"] and "fire.free_bake" in record["operators"]


def test_settings_are_greyed_out_while_baking(fire_scene):
    domain, sphere, _ = fire_scene
    session = BakeSession.start(bpy.context, domain)
    try:
        record = draw_all(domain)
        greyed = dict(record["panels"])
        assert not greyed["FIRE_PT_domain"] and not greyed["FIRE_PT_domain_field"] and not greyed["FIRE_PT_lights"]
        assert record["progress"] and "fire.bake" not in record.get("operators", [])
        assert not dict(draw_all(sphere)["panels"])["FIRE_PT_emitter"]
    finally:
        session.cancel()
        session.finish()
    assert dict(draw_all(domain)["panels"])["FIRE_PT_domain"]
