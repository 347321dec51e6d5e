"""Anything that evaluates to a surface burns, read from the evaluated object: a bevelled curve, text, and a
mesh whose Geometry Nodes make its faces; Quick Fire takes them all."""

import bpy
import numpy as np
import pytest
from mathutils import Vector

from tests.support.blender_scenes import bake, frame_path, quick_fire, world_density


def _bevelled_circle():
    bpy.ops.curve.primitive_bezier_circle_add(radius=0.5)
    curve = bpy.context.active_object
    curve.data.bevel_depth = 0.04  # a ring of tube, 8 cm thick
    return curve


def _text():
    bpy.ops.object.text_add()
    text = bpy.context.active_object
    text.data.body = "FIRE"
    text.data.extrude = 0.02
    return text


def _geometry_nodes_grid():
    """A mesh with no faces of its own whose Geometry Nodes modifier makes a 1 m grid."""
    mesh = bpy.data.meshes.new("Nothing")
    obj = bpy.data.objects.new("Nodes Grid", mesh)
    bpy.context.scene.collection.objects.link(obj)
    group = bpy.data.node_groups.new("Grid Maker", "GeometryNodeTree")
    group.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    output = group.nodes.new("NodeGroupOutput")
    grid = group.nodes.new("GeometryNodeMeshGrid")
    grid.inputs["Size X"].default_value = grid.inputs["Size Y"].default_value = 1.0
    grid.inputs["Vertices X"].default_value = grid.inputs["Vertices Y"].default_value = 6
    group.links.new(grid.outputs["Mesh"], output.inputs[0])
    obj.modifiers.new("Grid", "NODES").node_group = group
    return obj


MAKERS = {"bevelled curve": _bevelled_circle, "text": _text, "geometry nodes": _geometry_nodes_grid}


@pytest.mark.parametrize("kind", list(MAKERS))
def test_it_burns_where_its_surface_is(empty_scene, cache_dir, openvdb, kind):
    obj = MAKERS[kind]()
    domain = quick_fire(obj, cache_dir=cache_dir, resolution=32, frames=(1, 8))
    assert obj.fire.role == "EMITTER"
    assert bake(domain) == {"FINISHED"}
    points, values = world_density(openvdb, frame_path(domain, 8), domain)
    assert values.sum() > 0
    corners = np.array([tuple(obj.matrix_world @ Vector(corner)) for corner in obj.bound_box])
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    low = points[:, 2] < hi[2] + 0.1  # the gas at the surface, before it rises away
    inside = np.all((points[low, :2] > lo[:2] - 0.2) & (points[low, :2] < hi[:2] + 0.2), axis=1)
    assert values[low].sum() > 0 and values[low][inside].sum() > 0.9 * values[low].sum()


def test_a_changed_bevel_or_text_outdates_the_bake(empty_scene, cache_dir):
    from blender_fire_addon.scene.bake_digest import bake_digest

    curve, text = _bevelled_circle(), _text()
    domain = quick_fire(curve, text, cache_dir=cache_dir, resolution=16, frames=(1, 2))
    scene = bpy.context.scene
    before = bake_digest(scene, domain)
    curve.data.bevel_depth = 0.08
    bevelled = bake_digest(scene, domain)
    text.data.body = "FIRES"
    assert len({before, bevelled, bake_digest(scene, domain)}) == 3
