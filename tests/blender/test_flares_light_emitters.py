"""Flares lighting another emitter, baked: the wind carries a burner's flares onto a spreading wall 30 cm
away, three times its Jump Distance, which its flames alone never reach; the wall catches and chars, and a
farm part that continues from the saved state after the catch equals one bake (grids, states, char)."""

import bpy
import numpy as np

from blender_fire_addon.bake import cli
from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.content import char
from blender_fire_addon.scene.reader import SceneReader
from tests.support.blender_scenes import quick_fire, same_npz, vdb_contents

FRAMES = (1, 36)


def burner_and_wall(cache_dir):
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=6, y_subdivisions=6, size=0.3)
    burner = bpy.context.active_object
    burner.name = "Burner"
    bpy.ops.mesh.primitive_grid_add(
        x_subdivisions=12, y_subdivisions=12, size=0.6, location=(0.45, 0.0, 0.3), rotation=(0.0, np.pi / 2, 0.0)
    )
    wall = bpy.context.active_object
    wall.name = "Wall"
    bpy.ops.object.transform_apply(rotation=True)
    domain = quick_fire(burner, wall, cache_dir=cache_dir, resolution=12, frames=FRAMES)
    domain.name = "Fire"
    domain.fire.domain.field.wind = (1.0, 0.0, 0.0)  # towards the wall
    s = wall.fire.emitter.spread
    s.use_spread, s.speed, s.burn_time, s.jump_distance = True, 0.2, 3.0, 0.1
    return domain, wall


def ignition_times(wall):
    times = np.zeros(len(wall.data.vertices), np.float32)
    wall.data.attributes[char.IGNITION_ATTRIBUTE].data.foreach_get("value", times)
    return times


def test_a_burners_flares_light_a_wall_its_flames_do_not_reach(empty_scene, cache_dir):
    domain, wall = burner_and_wall(cache_dir)
    reader = SceneReader(bpy.context.scene, bpy.context.view_layer, domain)
    assert np.isinf(reader.new_sources()[1].burn.arrival).all()  # out of the flames' reach: never, as it starts
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    times = ignition_times(wall)
    assert np.all(times < char.NEVER)  # lit by a flare, then spread all over it
    assert 0.2 < times.min() < FRAMES[1] / 24  # once the wind has carried a flare over


def test_a_part_continuing_after_a_flares_catch_equals_one_bake(empty_scene, cache_dir, tmp_path, capsys, openvdb):
    domain, wall = burner_and_wall(cache_dir)
    domain.fire.domain.state_files = "EVERY_FRAME"
    blend = tmp_path / "flares.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    full, parts = tmp_path / "full", tmp_path / "parts"
    assert cli.main([str(blend), "--frames", "1-30", "--output", str(parts)]) == 0
    # The second part starts from frame 30's saved state, the wall already lit in it.
    assert cli.main([str(blend), "--frames", "31-36", "--output", str(parts), "--save"]) == 0
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    caught = ignition_times(bpy.data.objects["Wall"])
    assert cli.main([str(blend), "--output", str(full), "--save"]) == 0
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    capsys.readouterr()
    for frame in range(1, FRAMES[1] + 1):
        assert vdb_contents(openvdb, bake_folder.frame_file(parts, frame)) == vdb_contents(
            openvdb, bake_folder.frame_file(full, frame)
        ), frame
        assert same_npz(bake_folder.state_file(parts, frame), bake_folder.state_file(full, frame)), frame
    # The char the last part wrote as it ended is the full bake's, lit before that part began (its times came
    # with the saved state).
    np.testing.assert_array_equal(caught, ignition_times(bpy.data.objects["Wall"]))
    assert np.all(caught < char.NEVER) and caught.min() < 30 / 24
