"""An emitter's jet (Physics › Fire › Emitter › Jet): the gas leaves the surface at the set speed, then follows
the air, so a wall's jet along its normal carries the flames sideways before they rise."""

import math

import bpy
import numpy as np
import pytest

from tests.support.blender_scenes import add_plane, bake, frame_path, quick_fire, world_density

SPEED = 2.0  # m/s


def _velocities(openvdb, path, domain):
    """(world positions (N, 3), velocities (N, 3)) of the voxels of the frame's velocity grid."""
    grid = openvdb.read(path, "velocity")
    lo, hi = grid.evalActiveVoxelBoundingBox()
    values = np.zeros((*(h - l + 1 for l, h in zip(lo, hi)), 3), np.float32)
    grid.copyToArray(values, ijk=lo)
    index = np.argwhere(np.abs(values).sum(axis=-1) > 0)
    world = np.array([grid.transform.indexToWorld(tuple(int(c) for c in i + lo)) for i in index])
    m = np.array(domain.matrix_world)
    return world @ m[:3, :3].T + m[:3, 3], values[tuple(index.T)]


@pytest.fixture
def wall(empty_scene, cache_dir):
    """A 1 m plane stood up facing +x (its normal), its fire baked with the velocity grid."""
    plane = add_plane(size=1.0, location=(0.0, 0.0, 0.6))
    plane.rotation_euler = (0.0, math.radians(90.0), 0.0)  # the normal +z turns to +x
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=40, frames=(1, 18))
    # The fire the jet's speeds were measured on: flames in proportion to its size (Froude), in the box Quick Fire
    # gives them (0.75 m flames). The default fuel counts the wall's face as burning sides (Heskestad, core/
    # fire_size.py WALL_SHARE): 1.4 m flames rising 3 times as fast, which outrun a 2 m/s jet near the wall and
    # carry the gas up before it mixes behind the wall, in a box half as large again (coarser voxels at 40).
    domain.fire.domain.size.heat_release = 0.0
    domain.location, domain.scale = (0.0, 0.0, 1.1625), (0.45, 0.95, 1.1375)
    domain.scale.x *= 2.0  # room for the jet
    domain.fire.domain.cache_grids = {"VELOCITY"}
    return plane, domain


def test_a_jet_along_the_normal_carries_the_flames_sideways_at_its_speed_then_they_rise(wall, openvdb):
    plane, domain = wall
    plane.fire.emitter.jet.normal_speed = SPEED
    assert bake(domain) == {"FINISHED"}
    path = frame_path(domain, 18)
    points, density = world_density(openvdb, path, domain)
    assert density.sum() > 0
    ahead, behind = density[points[:, 0] > 0.1].sum(), density[points[:, 0] < -0.1].sum()
    assert ahead > 5 * behind  # blown off the wall's front
    where, velocity = _velocities(openvdb, path, domain)
    near = (where[:, 0] > 0.0) & (where[:, 0] < 0.12) & (np.abs(where[:, 2] - 0.6) < 0.4)
    sideways = float(np.median(velocity[near, 0]))
    assert 0.6 * SPEED < sideways < 1.1 * SPEED, sideways  # leaves at about the set speed
    far = where[:, 0] > 0.35
    assert far.any() and np.median(velocity[far, 2]) > np.median(velocity[far, 0])  # then it rises


def test_without_a_jet_the_flames_rise_along_the_wall(wall, openvdb):
    plane, domain = wall
    assert bake(domain) == {"FINISHED"}
    points, density = world_density(openvdb, frame_path(domain, 18), domain)
    ahead, behind = density[points[:, 0] > 0.05].sum(), density[points[:, 0] < -0.05].sum()
    assert ahead < 3 * behind and behind < 3 * ahead  # both sides alike


def test_a_jet_in_the_objects_space_turns_with_it(wall):
    from blender_fire_addon.scene.jets import emitter_jet
    from blender_fire_addon.scene.units import SceneUnits

    plane, _ = wall
    plane.fire.emitter.jet.velocity = (0.0, 0.0, 1.0)  # local z: the normal
    units = SceneUnits.of(bpy.context.scene)
    np.testing.assert_allclose(emitter_jet(plane, units).velocity, (1.0, 0.0, 0.0), atol=1e-6)
    plane.fire.emitter.jet.space = "WORLD"
    np.testing.assert_allclose(emitter_jet(plane, units).velocity, (0.0, 0.0, 1.0), atol=1e-6)
    plane.fire.emitter.jet.normal_speed = 1.0
    plane.fire.emitter.emission = "VOLUME"
    with pytest.raises(Exception, match="burns inside its volume, which has none"):
        emitter_jet(plane, units)
