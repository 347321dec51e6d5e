"""Blender's force fields act on the fire (issue 11): read at every step (keyframes hold), scaled by the domain's
Field Weights, limited to its Effector Collection; fields the engine cannot follow are named, not faked.
Baked through Blender and read back from the VDB files. (How each field's force matches Blender's own
particles is test_force_field_semantics.)"""

import math

import bpy
import numpy as np
import pytest

from blender_fire_addon.scene.bake_digest import bake_digest
from blender_fire_addon.scene.force_fields import field_objects, ignored_fields
from blender_fire_addon.scene.reader import SceneReader
from tests.support.blender_scenes import (
    add_plane,
    bake,
    baked_grids,
    frame_path,
    quick_fire,
    same_grids,
    world_density,
)
from tests.support.panel_drawing import draw_all

FRAMES = (1, 24)
WIND_ON = 13
"""The keyframed wind blows from this frame on (constant interpolation: nothing before it)."""


def _fire(cache_dir, frames=FRAMES, seed=1):
    return quick_fire(add_plane(0.5), cache_dir=cache_dir, resolution=32, frames=frames, seed=seed)


def _wind(strength=4.0, name="Wind"):
    """A Wind field blowing towards +X (its local Z)."""
    bpy.ops.object.effector_add(type="WIND", location=(-1.0, 0.0, 0.3), rotation=(0.0, math.pi / 2, 0.0))
    wind = bpy.context.active_object
    wind.name = name
    wind.field.strength = strength
    return wind


def _lean(openvdb, domain, frame):
    """Density-weighted mean X of the flames above the burning plane's edge height (how far they lean)."""
    points, values = world_density(openvdb, frame_path(domain, frame), domain)
    high = points[:, 2] > 0.15
    return float((points[high, 0] * values[high]).sum() / values[high].sum())


def _still_bake(domain, frames):
    assert bake(domain) == {"FINISHED"}
    return baked_grids(domain, frames)


# --------------------------------------------------------------------------------------------- keyframes
def test_a_keyframed_wind_bends_the_flames_from_its_keyframe_on(empty_scene, cache_dir, openvdb):
    domain = _fire(cache_dir)
    still = _still_bake(domain, range(1, FRAMES[1] + 1))
    lean_still = [_lean(openvdb, domain, f) for f in range(18, 25)]

    wind = _wind(strength=0.0)
    wind.field.keyframe_insert("strength", frame=WIND_ON - 1)
    wind.field.strength = 4.0
    wind.field.keyframe_insert("strength", frame=WIND_ON)
    _constant_keys(wind)
    assert bake(domain) == {"FINISHED"}
    windy = baked_grids(domain, range(1, FRAMES[1] + 1))
    # Before its keyframe the wind is 0: frames 1 … WIND_ON − 1 are the windless fire's, to the bit; the last
    # step of frame WIND_ON (at the keyframe itself) has the wind.
    assert same_grids({f: windy[f] for f in range(1, WIND_ON)}, {f: still[f] for f in range(1, WIND_ON)})
    assert not same_grids({WIND_ON: windy[WIND_ON]}, {WIND_ON: still[WIND_ON]})
    lean_windy = [_lean(openvdb, domain, f) for f in range(18, 25)]
    assert np.mean(lean_windy) > np.mean(lean_still) + 0.1  # blown towards +X, by a 4 m/s wind


def _constant_keys(obj):
    """Constant interpolation on every keyframe of ``obj`` (Blender 4.4+ keeps them in slotted actions)."""
    from blender_fire_addon.scene.animation import fcurves_of

    for curve in fcurves_of(obj):
        for point in curve.keyframe_points:
            point.interpolation = "CONSTANT"


def test_the_fields_are_read_at_every_step(empty_scene, cache_dir):
    domain = _fire(cache_dir)
    wind = _wind(strength=0.0)
    wind.field.keyframe_insert("strength", frame=1)
    wind.location.x = -1.0
    wind.keyframe_insert("location", index=0, frame=1)
    wind.field.strength = 2.0
    wind.field.keyframe_insert("strength", frame=3)
    wind.location.x = 1.0
    wind.keyframe_insert("location", index=0, frame=3)
    scene = bpy.context.scene
    reader = SceneReader(scene, bpy.context.view_layer, domain)
    scene.frame_set(2, subframe=0.5)
    (field,) = reader.read_step().settings.field.force_fields
    assert field.kind == "WIND" and field.strength == pytest.approx(wind.field.strength)
    assert 0.0 < field.strength < 2.0 and field.matrix[0, 3] == pytest.approx(wind.matrix_world[0][3])
    np.testing.assert_allclose(field.matrix[:3, 2], (1.0, 0.0, 0.0), atol=1e-6)  # blowing along +X


# --------------------------------------------------------------------------------------------- weights
@pytest.mark.parametrize("weight", ["all", "wind"])
def test_a_field_weight_of_zero_takes_the_field_away(empty_scene, cache_dir, weight):
    domain = _fire(cache_dir, frames=(1, 12))
    still = _still_bake(domain, range(10, 13))
    _wind()
    windy = _still_bake(domain, range(10, 13))
    assert not same_grids(windy, still)
    setattr(domain.fire.domain.field_weights, weight, 0.0)
    assert same_grids(_still_bake(domain, range(10, 13)), still)
    setattr(domain.fire.domain.field_weights, weight, 1.0)
    domain.fire.domain.field_weights.turbulence = 0.0  # another kind's weight leaves the wind as it was
    assert same_grids(_still_bake(domain, range(10, 13)), windy)


def test_the_effector_collection_limits_the_fields(empty_scene, cache_dir):
    domain = _fire(cache_dir, frames=(1, 12))
    still = _still_bake(domain, range(10, 13))
    wind = _wind()
    gusts = bpy.data.collections.new("Gusts")
    bpy.context.scene.collection.children.link(gusts)
    bpy.ops.object.effector_add(type="TURBULENCE", location=(0.0, 0.0, 0.5))
    turbulence = bpy.context.active_object
    for collection in turbulence.users_collection:
        collection.objects.unlink(turbulence)
    gusts.objects.link(turbulence)
    turbulence.field.strength = 0.0  # in the collection, but doing nothing
    settings = domain.fire.domain
    settings.effector_collection = gusts
    assert field_objects(bpy.context.scene, domain) == [turbulence]
    assert same_grids(_still_bake(domain, range(10, 13)), still)  # the wind is outside it
    gusts.objects.link(wind)
    assert not same_grids(_still_bake(domain, range(10, 13)), still)
    settings.effector_collection = None
    assert {ob.name for ob in field_objects(bpy.context.scene, domain)} == {wind.name, turbulence.name}


# --------------------------------------------------------------------------------------------- every kind
def test_every_kind_reaches_the_engine_with_blenders_values(empty_scene, cache_dir):
    domain = _fire(cache_dir)
    made = {}
    for kind, props in (
        (
            "FORCE",
            dict(
                strength=-2.0,
                shape="LINE",
                falloff_type="TUBE",
                falloff_power=1.5,
                use_max_distance=True,
                distance_max=2.0,
                use_gravity_falloff=True,
            ),
        ),
        (
            "VORTEX",
            dict(
                strength=1.5,
                flow=0.5,
                falloff_type="CONE",
                use_radial_max=True,
                radial_max=40.0,
                z_direction="POSITIVE",
            ),
        ),
        ("TURBULENCE", dict(strength=3.0, size=0.4, use_global_coords=True, flow=2.0)),
        ("DRAG", dict(linear_drag=0.3, quadratic_drag=0.6, use_min_distance=True, distance_min=0.2)),
    ):
        bpy.ops.object.effector_add(type=kind, location=(0.1, 0.2, 0.3))
        ob = bpy.context.active_object
        for name, value in props.items():
            setattr(ob.field, name, value)
        made[kind] = (ob, props)
    reader = SceneReader(bpy.context.scene, bpy.context.view_layer, domain)
    fields = {f.kind: f for f in reader.fire_settings().field.force_fields}
    assert fields.keys() == made.keys()
    for kind, (ob, props) in made.items():
        for name, value in props.items():
            assert getattr(fields[kind], name) == pytest.approx(value), (kind, name)
        np.testing.assert_allclose(fields[kind].matrix, np.array(ob.matrix_world))
    weights = domain.fire.domain.field_weights
    weights.all, weights.vortex = 0.5, 2.0
    assert reader.fire_settings().field.field_weights.of("VORTEX") == pytest.approx(1.0)


def test_fields_the_fire_cannot_follow_are_named_and_left_out(empty_scene, cache_dir):
    domain = _fire(cache_dir)
    bpy.ops.object.effector_add(type="WIND")
    point_wind = bpy.context.active_object
    point_wind.field.shape = "POINT"
    bpy.ops.mesh.primitive_cube_add(location=(0, 0, 3))
    cube = bpy.context.active_object
    bpy.ops.object.forcefield_toggle()  # a Force field on the cube
    cube.field.shape = "SURFACE"
    bpy.ops.object.effector_add(type="MAGNET")
    magnet = bpy.context.active_object
    scene = bpy.context.scene
    assert field_objects(scene, domain) == [point_wind]
    ignored = dict(ignored_fields(scene, domain))
    assert set(ignored) == {cube, magnet}
    assert "Surface" in ignored[cube] and "Magnetic" in ignored[magnet]
    labels = draw_all(domain)["labels"]
    assert any(cube.name in text and "not supported" in text for text in labels)
    assert any("Force fields acting on the fire: 1" == text for text in labels)
    assert any("Ignored by the fire" in text for text in draw_all(magnet)["labels"])
    assert any("acts on the fire" in text for text in draw_all(point_wind)["labels"])


def test_editing_a_field_marks_the_bake_outdated_but_scrubbing_its_keyframes_does_not(empty_scene, cache_dir):
    domain = _fire(cache_dir)
    wind = _wind()
    scene = bpy.context.scene
    first = bake_digest(scene, domain)
    wind.field.strength = 5.0
    stronger = bake_digest(scene, domain)
    domain.fire.domain.field_weights.wind = 0.5
    weighted = bake_digest(scene, domain)
    assert len({first, stronger, weighted}) == 3
    wind.field.keyframe_insert("strength", frame=1)
    wind.field.strength = 1.0
    wind.field.keyframe_insert("strength", frame=20)
    keyed = bake_digest(scene, domain)
    scene.frame_set(10)
    assert bake_digest(scene, domain) == keyed
