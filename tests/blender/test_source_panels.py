"""The emitter's panels for the Blender ways of making fire draw for each kind of emitter (headless, against a
recording layout): weights on a surface, Points and Jet for particles and point clouds, Flame Colour on the Look
panel."""

import bpy

from tests.support.blender_scenes import add_plane, quick_fire
from tests.support.panel_drawing import draw_all


def test_each_kind_of_emitter_gets_its_panels(empty_scene, cache_dir):
    plane = add_plane()
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=16, frames=(1, 4))
    surface = draw_all(plane)
    panels = {name for name, _ in surface["panels"]}
    assert {"FIRE_PT_emitter_maps", "FIRE_PT_emitter_jet"} <= panels and "FIRE_PT_emitter_points" not in panels
    assert ("fuel_from", True) in surface["props"] and ("normal_speed", True) in surface["props"]
    plane.fire.emitter.vertex_maps.fuel_from = "VERTEX_GROUP"
    assert ("fuel_name", True) in draw_all(plane)["props"]

    plane.fire.emitter.emission = "PARTICLES"
    particles = draw_all(plane)
    panels = {name for name, _ in particles["panels"]}
    assert "FIRE_PT_emitter_points" in panels and "FIRE_PT_emitter_maps" not in panels
    assert ("particle_system", True) in particles["props"] and ("size_scale", True) in particles["props"]

    cloud = bpy.data.objects.new("Cloud", bpy.data.pointclouds.new("Cloud"))
    empty_scene.collection.objects.link(cloud)
    cloud.fire.role, cloud.fire.emitter.domain = "EMITTER", domain
    assert any("Only meshes" in label for label in draw_all(cloud).get("labels", []))  # set to Surface: warned
    cloud.fire.emitter.emission = "POINTS"
    points = draw_all(cloud)
    assert not any("Only meshes" in label for label in points.get("labels", []))
    assert ("radius", True) in points["props"] and ("fuel_from", True) in points["props"]

    look = draw_all(domain)
    calls = [kwargs for idname, kwargs, _ in look["operator_calls"] if idname == "fire.flame_colour"]
    assert [c["text"] for c in calls] == ["Wood", "Premixed Gas"] and calls[0]["depress"]
