"""Animated things change the fire at the time they change: a keyframed vortex, a moving emitter (and the
lights that follow its fire)."""

import bpy
import numpy as np
import pytest
from mathutils import Vector

from blender_fire_addon.content import light_rig
from blender_fire_addon.scene.domains import emitters_of, moving_sweep
from tests.support.blender_scenes import (
    add_keyframed_shape_key,
    add_plane,
    add_sphere,
    bake,
    density_centroid,
    frame_path,
    quick_fire,
    read_grid,
    select_only,
    world_density,
)


def _densities(openvdb, domain, frames):
    return {f: read_grid(openvdb, frame_path(domain, f))[0] for f in frames}


def _flame_centroid(openvdb, domain, frame, above=0.3):
    """Centroid of the density above the emitter (the flames, not the glow on its surface)."""
    points, values = world_density(openvdb, frame_path(domain, frame), domain)
    high = points[:, 2] > above
    return (points[high] * values[high, None]).sum(axis=0) / values[high].sum()


def test_a_keyframed_vortex_changes_the_fire_from_its_keyframe_on(empty_scene, cache_dir, openvdb):
    sphere = add_sphere()
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=24, frames=(1, 8))
    frames = range(1, 9)
    bake(domain)
    calm = _densities(openvdb, domain, frames)

    select_only(domain)
    empty_scene.cursor.location = (0.0, 0.0, 0.6)
    bpy.ops.fire.add_flow_primitive(kind="VORTEX")
    vortex = bpy.context.active_object
    flow = vortex.fire.flow
    flow.radius, flow.core_radius = 1.2, 0.3
    flow.power = 0.0
    flow.keyframe_insert("power", frame=4)  # still until frame 4, then spinning hard
    flow.power = 6.0
    flow.keyframe_insert("power", frame=5)
    bake(domain)
    swirled = _densities(openvdb, domain, frames)
    for f in (1, 2, 3, 4):
        assert np.array_equal(calm[f], swirled[f]), f"frame {f} changed before the vortex spun up"
    for f in (6, 7, 8):
        assert calm[f].shape != swirled[f].shape or not np.array_equal(calm[f], swirled[f])


def test_a_moved_flow_source_pushes_the_fire(empty_scene, cache_dir, openvdb):
    sphere = add_sphere()
    # 48 voxels: fine enough that the centroid follows the glimmers rather than the voxel grid.
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=48, frames=(1, 10))
    bake(domain)
    still = _flame_centroid(openvdb, domain, 10)
    select_only(domain)
    empty_scene.cursor.location = (-0.9, 0.0, 0.3)
    bpy.ops.fire.add_flow_primitive(kind="SOURCE")
    source = bpy.context.active_object
    source.fire.flow.power, source.fire.flow.radius = 6.0, 1.5
    bake(domain)
    pushed = _flame_centroid(openvdb, domain, 10)
    assert pushed[0] > still[0] + 0.03  # blown away from the source, towards +X (about 5 cm)


def test_a_moving_emitter_moves_the_fire(empty_scene, cache_dir, openvdb):
    sphere = add_sphere(radius=0.3)
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=24, frames=(1, 12))
    domain.scale.x *= 1.6  # room to travel along X
    bake(domain)
    still = _flame_centroid(openvdb, domain, 12, above=0.2)

    sphere.location = (-0.8, 0.0, 0.0)
    sphere.keyframe_insert("location", frame=0)
    sphere.location = (0.8, 0.0, 0.0)
    sphere.keyframe_insert("location", frame=12)
    bake(domain)
    start = density_centroid(openvdb, frame_path(domain, 2), domain)
    end = density_centroid(openvdb, frame_path(domain, 12), domain)
    assert start[0] < -0.4 and end[0] > 0.4  # the fire goes where the emitter is
    empty_scene.frame_set(12)
    # The paper's virtual movement: a moving source gets the opposite wind, so its flames (above the
    # sphere, not the glow on it) trail behind it: about 8 cm here, at 3.2 m/s.
    flames = _flame_centroid(openvdb, domain, 12, above=0.2)
    assert flames[0] - sphere.location.x < still[0] - 0.04


def _light_centre(domain, frame):
    """The lights' energy-weighted mean world position at ``frame``."""
    bpy.context.scene.frame_set(frame)
    lights = list(light_rig.light_collection(domain).objects)
    energy = np.array([ob.data.energy for ob in lights])
    positions = np.array([tuple(ob.matrix_world.translation) for ob in lights])
    return (positions * energy[:, None]).sum(axis=0) / energy.sum()


def test_the_lights_follow_a_moving_emitters_fire(empty_scene, cache_dir):
    """The light table's box spans where the emitter goes over the bake, not only where it starts: a sphere
    carried 1.6 m along X keeps the brightest lights near it (with the box of its start, every light stayed
    at the start and the end's light came from there)."""
    sphere = add_sphere(radius=0.3)
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=24, frames=(1, 12))
    domain.scale.x *= 1.6
    sphere.location = (-0.8, 0.0, 0.0)
    sphere.keyframe_insert("location", frame=0)
    sphere.location = (0.8, 0.0, 0.0)
    sphere.keyframe_insert("location", frame=12)
    bake(domain)
    xs = [_light_centre(domain, frame)[0] for frame in (2, 12)]
    assert xs[0] < -0.2 and xs[1] > 0.2, xs


def test_a_bake_says_when_an_emitter_leaves_the_box(empty_scene, cache_dir, capfd):
    """Keyframed after its Quick Fire, a sphere carried 3 m along X leaves its box: the bake warns, naming it
    and the first frame its centre is outside; the frames are baked all the same. Still, it is not named."""
    sphere = add_sphere(radius=0.3)
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=16, frames=(1, 12))
    capfd.readouterr()
    assert bake(domain) == {"FINISHED"}
    assert "leaves the fire's box" not in capfd.readouterr().out
    for frame, x in ((1, 0.0), (12, 3.0)):
        sphere.location.x = x
        sphere.keyframe_insert("location", index=0, frame=frame)
    fcurve = sphere.animation_data.action.fcurve_ensure_for_datablock(sphere, "location", index=0)
    for key in fcurve.keyframe_points:
        key.interpolation = "LINEAR"
    half_width = domain.matrix_world.to_scale().x  # the box's local cube is [-1, 1]³
    first_out = next(f for f in range(1, 13) if 3.0 * (f - 1) / 11 > half_width)
    assert bake(domain) == {"FINISHED"}
    out = capfd.readouterr().out
    said = f'Warning: "{sphere.name}" leaves the fire\'s box at frame {first_out}: its fire is cut off outside it'
    assert said in out, out


def test_the_light_box_follows_an_emitter_deformed_by_shape_keys_but_not_a_still_one(empty_scene, cache_dir):
    """Where a bake's lights must reach (scene.domains.moving_sweep of the domain's emitters): the deformed shape's
    corners over the frames for an emitter whose shape keys are animated; nothing for one that cannot move."""
    plane = add_plane(size=1.0)
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=24, frames=(1, 10))
    layer = bpy.context.view_layer
    emitters = emitters_of(empty_scene, domain)
    assert moving_sweep(empty_scene, layer, emitters, 1, 10).shape == (0, 3)  # a still plane: its start is enough
    add_keyframed_shape_key(plane, "Stretched", lambda co: co + Vector((2.0, 0.0, 0.0)), frames=(1, 10))
    corners = moving_sweep(empty_scene, layer, emitters, 1, 10)
    assert corners[:, 0].min() == pytest.approx(-0.5, abs=1e-4) and corners[:, 0].max() == pytest.approx(2.5, abs=1e-4)


def test_a_deforming_mesh_emits_where_its_evaluated_surface_is(empty_scene, cache_dir, openvdb):
    bpy.ops.mesh.primitive_plane_add(size=0.6)
    plane = bpy.context.active_object
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=24, frames=(1, 12))
    domain.scale.x *= 1.6
    # The whole surface slides to +X as the key's value goes 0 → 1.
    add_keyframed_shape_key(plane, "Moved", lambda co: co + Vector((1.2, 0.0, 0.0)), frames=(0, 12))
    bake(domain)
    start = density_centroid(openvdb, frame_path(domain, 2), domain)
    end = density_centroid(openvdb, frame_path(domain, 12), domain)
    assert start[0] < 0.3 and end[0] > 0.8  # the object itself never moved: its evaluated mesh did


def test_a_moving_volume_emitter_carries_its_fire(empty_scene, cache_dir, openvdb):
    bpy.ops.mesh.primitive_cube_add(size=0.5)
    cube = bpy.context.active_object
    domain = quick_fire(cube, cache_dir=cache_dir, resolution=24, frames=(1, 12))
    domain.scale.x *= 1.6
    cube.fire.emitter.emission = "VOLUME"
    cube.location.x = -0.8
    cube.keyframe_insert("location", frame=0)
    cube.location.x = 0.8
    cube.keyframe_insert("location", frame=12)
    bake(domain)
    start = density_centroid(openvdb, frame_path(domain, 2), domain)
    end = density_centroid(openvdb, frame_path(domain, 12), domain)
    assert start[0] < -0.4 and end[0] > 0.4
