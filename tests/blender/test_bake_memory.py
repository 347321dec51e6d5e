"""The memory check counts what a bake holds beside its frames (issue 28, finding 7): the obstacles' distance
fields (about 1-3 KB a face to build) and the keyframed lights. A bake that would not fit is refused with a
message naming them, before a field is built."""

import bpy
import pytest

from blender_fire_addon.core import GridSpec, memory
from blender_fire_addon.scene import checks
from blender_fire_addon.scene import obstacles as scene_obstacles
from blender_fire_addon.scene.problems import FireProblem
from tests.support.blender_scenes import add_plane, bake, quick_fire


def _collision_grid(subdivisions):
    """A 1.2 m grid of about subdivisions² quads with Collision above the fire."""
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=subdivisions, y_subdivisions=subdivisions, size=1.2)
    grid = bpy.context.active_object
    grid.location.z = 0.4
    grid.modifiers.new("Collision", "COLLISION")
    return grid


def test_an_obstacle_too_big_for_the_free_memory_is_refused_by_name_before_it_is_built(
    empty_scene, cache_dir, monkeypatch
):
    domain = quick_fire(add_plane(0.5), cache_dir=cache_dir, resolution=12, frames=(1, 2))
    wall = _collision_grid(300)  # about 180,000 triangles: 0.3 to 0.6 GB to build
    faces = 2 * len(wall.data.polygons)
    monkeypatch.setattr(memory, "available_bytes", lambda: 100 * 2**20)

    def never_built(*args, **kwargs):
        raise AssertionError("an obstacle was built before the memory check")

    monkeypatch.setattr(scene_obstacles, "Obstacle", never_built)
    with pytest.raises(RuntimeError, match=rf'The obstacle "{wall.name}" \({faces:,} faces, .* GB\) needs about .* GB'):
        bake(domain)
    assert not any(cache_dir.iterdir())  # nothing written


def test_the_frame_check_counts_the_obstacles_and_the_lights():
    grid = GridSpec.from_resolution((0.0, 0.0, 0.0), (1.2, 1.2, 1.2), 24)
    tiles = 27
    frame = memory.frame_bytes(grid, tiles)
    wall = ("Wall", 1_000_000, 3 * 10**9)
    lights = memory.light_bytes(4096, 250)
    checks.check_memory(24, grid, tiles, available=frame + wall[2] + lights, obstacles=[wall], light_bytes=lights)
    with pytest.raises(FireProblem, match=r'the obstacle "Wall" \(1,000,000 faces, 3.0 GB\) and the lights'):
        checks.check_memory(
            24, grid, tiles, available=frame + wall[2] + lights - 1, obstacles=[wall], light_bytes=lights
        )
    with pytest.raises(FireProblem, match=r"and the lights .* GB: .* GB in all"):
        checks.check_memory(24, grid, tiles, available=frame + lights - 1, light_bytes=lights)


def test_what_rounds_to_nothing_is_not_named():
    """A few lights beside a frame that does not fit: the message speaks of the frame only (not of "the lights
    0.0 GB")."""
    grid = GridSpec.from_resolution((0.0, 0.0, 0.0), (1.2, 1.2, 1.2), 24)
    frame = memory.frame_bytes(grid, 27)
    with pytest.raises(FireProblem) as refused:
        checks.check_memory(24, grid, 27, available=frame - 1, light_bytes=memory.light_bytes(12, 6))
    assert "lights" not in str(refused.value) and str(refused.value).endswith("is free: lower the resolution")
