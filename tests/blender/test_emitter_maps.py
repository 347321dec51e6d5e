"""Fuel and propagation maps change where and when an emitter burns; volume emitters' 3D maps too."""

import bpy
import numpy as np
import pytest

from tests.support.blender_scenes import add_plane, bake, frame_path, new_image, quick_fire, world_density


@pytest.fixture
def plane_domain(empty_scene, cache_dir):
    plane = add_plane(size=2.0)  # UVs: u along x from -1 (u = 0) to +1 (u = 1)
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=32, frames=(1, 12))
    return plane, domain


def _low_density(openvdb, domain, frame, height=0.25):
    """World x of the density near the plane (up to ``height`` above it), and its weights."""
    points, values = world_density(openvdb, frame_path(domain, frame), domain)
    low = points[:, 2] < height
    return points[low, 0], values[low]


def _columns(rows, columns, function):
    u = (np.arange(columns) + 0.5) / columns
    return np.broadcast_to(function(u)[None, :], (rows, columns)).astype(np.float32)


def test_a_fuel_map_says_where_it_burns(plane_domain, openvdb):
    plane, domain = plane_domain
    plane.fire.emitter.fuel_image = new_image("Fuel", _columns(8, 16, lambda u: (u > 0.5).astype(float)))
    bake(domain)
    x, weight = _low_density(openvdb, domain, 12)
    assert weight.sum() > 0
    assert weight[x < -0.15].sum() < 0.02 * weight.sum()  # the black (left) half does not burn
    assert weight[x > 0.15].sum() > 0.8 * weight.sum()


def test_a_propagation_map_says_when_it_burns(plane_domain, openvdb):
    plane, domain = plane_domain
    plane.fire.emitter.propagation_image = new_image("Spread", _columns(8, 16, lambda u: u))
    plane.fire.emitter.propagation_time = 0.5  # black (left edge) at 0 s, white (right edge) at 0.5 s
    domain.fire.domain.frame_end = 18
    bake(domain)
    early_x, early_w = _low_density(openvdb, domain, 4)  # 1/6 s: the left third is alight
    late_x, late_w = _low_density(openvdb, domain, 18)  # 3/4 s: all of it
    assert early_w.sum() > 0
    assert early_w[early_x > 0.2].sum() < 0.02 * early_w.sum()
    assert late_w[late_x > 0.5].sum() > 0.15 * late_w.sum()


def test_without_maps_the_whole_plane_burns(plane_domain, openvdb):
    plane, domain = plane_domain
    bake(domain)
    x, weight = _low_density(openvdb, domain, 12)
    left, right = weight[x < -0.2].sum(), weight[x > 0.2].sum()
    assert left > 0.25 * weight.sum() and right > 0.25 * weight.sum()


@pytest.fixture
def cube_domain(empty_scene, cache_dir):
    bpy.ops.mesh.primitive_cube_add(size=1.0)
    cube = bpy.context.active_object
    domain = quick_fire(cube, cache_dir=cache_dir, resolution=32, frames=(1, 8))
    cube.fire.emitter.emission = "VOLUME"
    return cube, domain


def test_a_volume_emitter_burns_inside_its_mesh(cube_domain, openvdb):
    cube, domain = cube_domain
    bake(domain)
    points, values = world_density(openvdb, frame_path(domain, 2), domain)
    assert values.sum() > 0
    inside_footprint = np.all(np.abs(points[:, :2]) < 0.75, axis=1)
    assert values[inside_footprint].sum() > 0.9 * values.sum()


def test_a_gradient_propagation_spreads_along_its_axis(cube_domain, openvdb):
    cube, domain = cube_domain
    emitter = cube.fire.emitter
    emitter.propagation_mode = "GRADIENT"
    emitter.propagation_time = 1.0
    centroids = {}
    for axis in ("POS_X", "NEG_X"):
        emitter.propagation_axis = axis
        bake(domain)
        points, values = world_density(openvdb, frame_path(domain, 4), domain)
        centroids[axis] = (points[:, 0] * values).sum() / values.sum()
    assert centroids["POS_X"] < -0.15 < 0.15 < centroids["NEG_X"]  # -X side lights first, or +X side first


def test_a_fuel_texture_says_where_a_volume_burns(cube_domain, openvdb):
    cube, domain = cube_domain
    texture = bpy.data.textures.new("Fuel", "BLEND")  # linear ramp: black at the object's -X, white at +X
    texture.progression = "LINEAR"
    cube.fire.emitter.fuel_texture = texture
    bake(domain)
    points, values = world_density(openvdb, frame_path(domain, 4), domain)
    x_mean = (points[:, 0] * values).sum() / values.sum()
    assert x_mean > 0.1


def test_new_makes_a_procedural_3d_map_the_panel_edits_and_the_viewport_shows(cube_domain):
    from blender_fire_addon.panels import viewport
    from tests.support.panel_drawing import draw_all

    cube, domain = cube_domain
    bpy.context.view_layer.objects.active = cube
    assert bpy.ops.fire.new_map_texture(target="FUEL") == {"FINISHED"}
    texture = cube.fire.emitter.fuel_texture
    assert texture.type == "CLOUDS" and cube.fire.emitter.show_map == "FUEL"
    drawn = {name for name, _ in draw_all(cube)["props"]}
    assert {"type", "noise_scale", "noise_depth", "intensity", "show_map"} <= drawn  # its settings, in our panel

    texture.type = "BLEND"  # a linear ramp along the object's local X: black at -X, white at +X
    texture = cube.fire.emitter.fuel_texture
    texture.progression = "LINEAR"
    assert "progression" in {name for name, _ in draw_all(cube)["props"]}
    positions, colours = viewport.map_points(cube, "FUEL")
    assert len(positions) > 100 and positions[:, 0].min() > -0.5 and positions[:, 0].max() < 0.5
    brightness = colours[:, 0]
    assert np.corrcoef(positions[:, 0], brightness)[0, 1] > 0.9  # brighter towards +X, as the bake burns it

    cube.fire.emitter.propagation_mode = "GRADIENT"
    cube.fire.emitter.propagation_axis = "POS_Z"
    positions, colours = viewport.map_points(cube, "PROPAGATION")
    assert len(positions) == 24**3
    assert np.corrcoef(positions[:, 2], colours[:, 1])[0, 1] < -0.9  # yellow (green high) at the bottom, first
    bake(domain)  # and the bake reads the map the viewport showed


def test_a_3d_map_is_shown_in_the_texture_properties_by_pinning_it(cube_domain):
    from blender_fire_addon.operators.edit_map_texture import show_in_texture_properties

    cube, _ = cube_domain
    texture = bpy.data.textures.new("Fuel", "CLOUDS")
    cube.fire.emitter.fuel_texture = texture
    screen = bpy.data.screens["Layout"]  # headless Blender has screens but no window showing them
    assert show_in_texture_properties(screen, texture)
    space = next(a for a in screen.areas if a.type == "PROPERTIES").spaces.active
    assert space.pin_id == texture and space.use_pin_id
    assert not show_in_texture_properties(None, texture)
