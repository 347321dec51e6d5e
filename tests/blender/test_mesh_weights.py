"""Fuel and propagation from the mesh: a weight-painted vertex group or an attribute says where an emitter burns,
read from the evaluated mesh at every step, so a Vertex Weight Proximity modifier moves the fire."""

import bpy
import numpy as np
import pytest

from tests.support.blender_scenes import bake, frame_path, quick_fire, world_density


def add_grid(size=2.0, cuts=20):
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=cuts, y_subdivisions=cuts, size=size)
    return bpy.context.active_object


def _low_density(openvdb, domain, frame, height=0.25):
    """World x of the glowing gas near the plane (up to ``height`` above it), and its weights."""
    points, values = world_density(openvdb, frame_path(domain, frame), domain)
    low = points[:, 2] < height
    return points[low, 0], values[low]


def _vertex_x(obj):
    co = np.empty(len(obj.data.vertices) * 3, np.float32)
    obj.data.vertices.foreach_get("co", co)
    return co.reshape(-1, 3)[:, 0]


def _paint_right_half(plane):
    group = plane.vertex_groups.new(name="Fuel")
    x = _vertex_x(plane)
    group.add([int(i) for i in np.flatnonzero(x > 0.01)], 1.0, "REPLACE")
    return group


def _store_right_half(plane, data_type):
    x = _vertex_x(plane)
    if data_type == "FLOAT":
        attribute = plane.data.attributes.new("fuel", "FLOAT", "POINT")
        attribute.data.foreach_set("value", (x > 0.01).astype(np.float32))
    else:  # a colour painted white on the right half, black on the left
        attribute = plane.data.color_attributes.new("fuel", "FLOAT_COLOR", "POINT")
        rgba = np.repeat((x > 0.01).astype(np.float32)[:, None], 4, axis=1)
        rgba[:, 3] = 1.0
        attribute.data.foreach_set("color", rgba.reshape(-1))


@pytest.mark.parametrize("painted", ["VERTEX_GROUP", "FLOAT", "COLOUR"])
def test_the_weight_painted_half_burns_and_the_other_does_not(empty_scene, cache_dir, openvdb, painted):
    plane = add_grid()
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=32, frames=(1, 12))
    maps = plane.fire.emitter.vertex_maps
    if painted == "VERTEX_GROUP":
        _paint_right_half(plane)
        maps.fuel_from = "VERTEX_GROUP"
    else:
        _store_right_half(plane, "FLOAT" if painted == "FLOAT" else "COLOUR")
        maps.fuel_from = "ATTRIBUTE"
    maps.fuel_name = "Fuel" if painted == "VERTEX_GROUP" else "fuel"
    assert bake(domain) == {"FINISHED"}
    x, weight = _low_density(openvdb, domain, 12)
    assert weight.sum() > 0
    assert weight[x < -0.2].sum() < 0.02 * weight.sum()  # the unpainted (left) half does not burn
    assert weight[x > 0.0].sum() > 0.9 * weight.sum()  # the painted half (x > 0) does
    assert weight[x > 0.2].sum() > 0.7 * weight.sum()


def test_a_vertex_weight_proximity_modifier_moves_the_fire(empty_scene, cache_dir, openvdb):
    plane = add_grid()
    group = plane.vertex_groups.new(name="Fuel")
    group.add(list(range(len(plane.data.vertices))), 0.0, "REPLACE")  # every vertex in it, weight 0
    bpy.ops.object.empty_add(location=(-0.8, 0.0, 0.0))
    torch = bpy.context.active_object
    for frame, x in ((1, -0.8), (24, 0.8)):
        torch.location.x = x
        torch.keyframe_insert("location", index=0, frame=frame)
    modifier = plane.modifiers.new("Near the torch", "VERTEX_WEIGHT_PROXIMITY")
    modifier.vertex_group = "Fuel"
    modifier.target = torch
    modifier.proximity_mode = "GEOMETRY"  # each vertex's distance to the Empty (its location: it has no geometry)
    modifier.proximity_geometry = {"VERTEX"}
    modifier.min_dist, modifier.max_dist = 0.5, 0.0  # weight 1 at the Empty, 0 from 0.5 away
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=32, frames=(1, 24))
    plane.fire.emitter.vertex_maps.fuel_from = "VERTEX_GROUP"
    plane.fire.emitter.vertex_maps.fuel_name = "Fuel"
    plane.fire.emitter.glimmer_rate = 3000.0  # a twentieth of the plane burns: a dense fire there
    assert bake(domain) == {"FINISHED"}
    centres = []
    for frame in (6, 14, 24):
        x, weight = _low_density(openvdb, domain, frame)
        assert weight.sum() > 0
        centres.append(float((x * weight).sum() / weight.sum()))
    empty_x = []
    for frame in (6, 14, 24):
        bpy.context.scene.frame_set(frame)
        empty_x.append(torch.matrix_world.translation.x)
    assert centres[0] < centres[1] < centres[2]
    assert centres[2] - centres[0] > 0.6 * (empty_x[2] - empty_x[0])
    # The fire burns where the Empty is, trailing it by the flames' life (the gas born there a moment ago).
    lag = np.subtract(empty_x, centres)
    assert np.all(lag > -0.1) and np.all(lag < 0.6), (centres, empty_x)  # at most 2.5 m/s × 0.25 s


def test_a_missing_vertex_group_or_attribute_is_named(empty_scene, cache_dir):
    plane = add_grid(cuts=4)
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=16, frames=(1, 2))
    maps = plane.fire.emitter.vertex_maps
    maps.fuel_from, maps.fuel_name = "VERTEX_GROUP", "Painted"
    with pytest.raises(RuntimeError, match='has no vertex group "Painted" to read its fire from'):
        bake(domain)
    maps.fuel_from, maps.fuel_name = "ATTRIBUTE", "heat"
    with pytest.raises(RuntimeError, match='has no attribute "heat" on its evaluated mesh'):
        bake(domain)
    maps.fuel_name = ""
    with pytest.raises(RuntimeError, match="reads its fuel from a attribute, but names none|names none"):
        bake(domain)


def test_changed_weights_outdate_the_bake(empty_scene, cache_dir):
    from blender_fire_addon.scene.bake_digest import bake_digest

    plane = add_grid(cuts=4)
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=16, frames=(1, 2))
    group = _paint_right_half(plane)
    plane.fire.emitter.vertex_maps.fuel_from = "VERTEX_GROUP"
    plane.fire.emitter.vertex_maps.fuel_name = "Fuel"
    before = bake_digest(bpy.context.scene, domain)
    group.add([0], 0.5, "REPLACE")
    assert bake_digest(bpy.context.scene, domain) != before
