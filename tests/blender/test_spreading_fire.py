"""Fire that spreads by itself, baked: an Ignition Empty on a spreading emitter lights it, the front climbs
and creeps, each point burns out after its Burn Time and chars (the bake's attributes, the Fire Char
modifier), a second emitter catches across a gap, bad input is named, and farm parts equal one bake."""

import bpy
import numpy as np
import pytest

from blender_fire_addon.bake import cli
from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.content import char
from tests.support.blender_scenes import quick_fire, same_npz, select_only, vdb_contents, world_density

FPS = 24
PLANKS = ("Plank 1", "Plank 2", "Plank 3")


def vertical_plate(name="Plate", size=1.0, cuts=20, x=0.0):
    """A square plate standing in the XZ plane, its bottom edge on z = 0, subdivided ``cuts`` times."""
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=cuts, y_subdivisions=cuts, size=size, location=(x, 0.0, size / 2))
    plate = bpy.context.active_object
    plate.name = name
    plate.rotation_euler = (np.pi / 2, 0.0, 0.0)
    bpy.ops.object.transform_apply(rotation=True)
    return plate


def spreading(obj, speed=0.1, burn_time=0.5, upward_factor=20.0, jump_distance=0.15):
    s = obj.fire.emitter.spread
    s.use_spread, s.speed, s.burn_time, s.upward_factor, s.jump_distance = (
        True,
        speed,
        burn_time,
        upward_factor,
        jump_distance,
    )


def add_ignition(domain, location, lit_time=0.0, radius=0.03):
    bpy.context.scene.cursor.location = location
    select_only(domain)
    assert bpy.ops.fire.add_ignition() == {"FINISHED"}
    ignition = bpy.context.active_object
    ignition.fire.ignition.lit_time = lit_time
    ignition.fire.ignition.radius = radius
    return ignition


def burnt_at(obj, frame, point):
    """The Fire Char modifier's ``fire_burnt`` at the vertex nearest ``point``, at ``frame``."""
    bpy.context.scene.frame_set(frame)
    mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    burnt = np.zeros(len(mesh.vertices), np.float32)
    mesh.attributes[char.BURNT_ATTRIBUTE].data.foreach_get("value", burnt)
    positions = np.array([obj.matrix_world @ v.co for v in mesh.vertices])
    return float(burnt[np.argmin(np.linalg.norm(positions - point, axis=1))])


def flame_in(openvdb, domain, frame, lo, hi):
    points, values = world_density(openvdb, str(bake_folder_of(domain, frame)), domain)
    inside = np.all((points >= lo) & (points <= hi), axis=1)
    return float(values[inside].sum())


def bake_folder_of(domain, frame):
    from blender_fire_addon.scene import paths

    return bake_folder.frame_file(paths.absolute_path(domain.fire.domain.bake_directory), frame)


def test_a_lit_plate_spreads_burns_out_and_chars(empty_scene, cache_dir, openvdb):
    plate = vertical_plate()
    domain = quick_fire(plate, cache_dir=cache_dir, resolution=32, frames=(1, 36))
    spreading(plate)
    add_ignition(domain, (0.0, 0.0, 0.0))
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}

    # The front climbs 2 m/s (0.1 m/s × 20) and creeps 0.1 m/s sideways: by frame 12 (0.5 s) the flames are
    # up the middle, none at the plate's far sides.
    middle = flame_in(openvdb, domain, 12, (-0.15, -0.5, 0.0), (0.15, 0.5, 1.5))
    sides = flame_in(openvdb, domain, 12, (-0.6, -0.5, 0.0), (-0.35, 0.5, 0.5))
    sides += flame_in(openvdb, domain, 12, (0.35, -0.5, 0.0), (0.6, 0.5, 0.5))
    assert middle > 0 and sides == 0
    # The bottom centre caught at once and burnt out after its 0.5 s: its flames grow, then die down to
    # nothing behind the front (frames 18-22, 0.75-0.9 s; its neighbours' flames come by later).
    low = [flame_in(openvdb, domain, f, (-0.03, -0.5, 0.0), (0.03, 0.5, 0.05)) for f in range(1, 37)]
    peak = int(np.argmax(low))
    assert low[peak] > 0 and peak < 12
    assert max(low[17:22]) == 0.0

    # Char: the attributes are on the mesh, and the modifier's burnt goes 0 → 1 at the bottom centre (lit at
    # 0 s: frame 0 is the simulation's start, 1 / FPS s before frame 1), 0 where the front has not come.
    attributes = plate.data.attributes
    assert char.IGNITION_ATTRIBUTE in attributes and char.BURN_ATTRIBUTE in attributes
    bottom = (0.0, 0.0, 0.0)
    assert burnt_at(plate, 0, bottom) == pytest.approx(0.0, abs=1e-6)
    assert burnt_at(plate, 6, bottom) == pytest.approx(6 / FPS / 0.5, abs=0.02)
    assert burnt_at(plate, 13, bottom) == pytest.approx(1.0)
    assert burnt_at(plate, 36, (0.5, 0.0, 0.0)) == 0.0  # 5 s of sideways creep away
    assert char.CHAR_NODE in plate.active_material.node_tree.nodes


def test_a_second_emitter_catches_across_a_gap_but_not_through_a_wall(empty_scene, cache_dir):
    from blender_fire_addon.scene.reader import SceneReader

    first = vertical_plate("First", size=0.5, cuts=10, x=0.0)
    second = vertical_plate("Second", size=0.5, cuts=10, x=0.6)  # a 10 cm gap beside it
    domain = quick_fire(first, second, cache_dir=cache_dir, resolution=16, frames=(1, 4))
    spreading(first, speed=0.2, burn_time=2.0)
    spreading(second, speed=0.2, jump_distance=0.2)
    add_ignition(domain, (0.0, 0.0, 0.0))

    def caught():
        reader = SceneReader(bpy.context.scene, bpy.context.view_layer, domain)
        return [s.burn.arrival for s in reader.new_sources()]

    first_times, second_times = caught()
    # It catches, but only once the first burns within its reach (the first's points within 0.2 m of it).
    near = np.array([(first.matrix_world @ v.co).x >= 0.35 - 0.2 - 1e-6 for v in first.data.vertices])
    assert first_times.min() == 0.0 and np.isfinite(second_times).all()
    assert second_times.min() > first_times[near].min()
    # A wall with Collision physics between them, across the gap.
    bpy.ops.mesh.primitive_plane_add(size=2.0, location=(0.3, 0.0, 0.5), rotation=(0.0, np.pi / 2, 0.0))
    wall = bpy.context.active_object
    bpy.ops.object.modifier_add(type="COLLISION")
    assert np.isinf(caught()[1]).all()
    bpy.data.objects.remove(wall)
    # Farther than its jump distance.
    assert np.isfinite(caught()[1]).all()
    second.fire.emitter.spread.jump_distance = 0.05
    assert np.isinf(caught()[1]).all()


def test_bad_spread_input_is_named(empty_scene, cache_dir):
    plate = vertical_plate()
    domain = quick_fire(plate, cache_dir=cache_dir, resolution=12, frames=(1, 2))
    ignition = add_ignition(domain, (0.0, 0.0, 0.0))
    select_only(domain)
    with pytest.raises(RuntimeError, match=r'"Fire Ignition" lights nothing: no emitter .* has Spread on'):
        bpy.ops.fire.bake(domain=domain.name)
    spreading(plate)
    ignition.location = (0.0, 0.0, 3.0)  # far off the plate
    with pytest.raises(RuntimeError, match=r'"Fire Ignition" is not on any emitter that spreads fire'):
        bpy.ops.fire.bake(domain=domain.name)
    ignition.location = (0.0, 0.0, 0.0)
    plate.fire.emitter.spread.speed = 0.0
    with pytest.raises(RuntimeError, match=r'"Plate": the Spread Speed must be more than 0'):
        bpy.ops.fire.bake(domain=domain.name)
    assert not plate.data.attributes.get(char.IGNITION_ATTRIBUTE)  # nothing written by a failed bake


def test_parts_of_the_spreading_preset_equal_one_bake(empty_scene, cache_dir, tmp_path, capsys, openvdb):
    assert bpy.ops.fire.add_preset_fire(preset="PLANKS") == {"FINISHED"}
    domain = bpy.context.active_object
    domain.name = "Fire"
    settings = domain.fire.domain
    settings.resolution, settings.use_scene_frame_range = 24, False
    settings.frame_start, settings.frame_end = 1, 6
    settings.state_files = "EVERY_FRAME"
    settings.cache_directory = str(cache_dir)
    blend = tmp_path / "spread.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    full, parts = tmp_path / "full", tmp_path / "parts"
    assert cli.main([str(blend), "--output", str(full)]) == 0
    assert cli.main([str(blend), "--frames", "4-6", "--output", str(parts)]) == 0  # replays 1-3 first
    assert cli.main([str(blend), "--frames", "1-3", "--output", str(parts)]) == 0
    capsys.readouterr()
    for frame in range(1, 7):
        assert vdb_contents(openvdb, bake_folder.frame_file(parts, frame)) == vdb_contents(
            openvdb, bake_folder.frame_file(full, frame)
        ), frame
        assert same_npz(bake_folder.state_file(parts, frame), bake_folder.state_file(full, frame)), frame
    # The char attributes a part writes (and saves) are the full bake's.
    written = []
    for part in (["--output", tmp_path / "saved_full"], ["--frames", "4-6", "--output", tmp_path / "saved_part"]):
        assert cli.main([str(blend), *map(str, part), "--save"]) == 0
        bpy.ops.wm.open_mainfile(filepath=str(blend))
        attributes = {name: bpy.data.objects[name].data.attributes[char.IGNITION_ATTRIBUTE] for name in PLANKS}
        written.append({name: np.array([d.value for d in a.data]) for name, a in attributes.items()})
    for name in PLANKS:
        np.testing.assert_array_equal(written[0][name], written[1][name])
        assert np.all(written[0][name] < char.NEVER)  # every plank catches


def charred_board(cache_dir):
    """A 1 m board lit at its left end, baked (which writes its char), alone in the render under a dim sun,
    seen from above by an orthographic camera; the scene."""
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=40, y_subdivisions=8, size=1.0, location=(0.0, 0.0, 0.0))
    board = bpy.context.active_object
    board.scale = (1.0, 0.25, 1.0)
    bpy.ops.object.transform_apply(scale=True)
    domain = quick_fire(board, cache_dir=cache_dir, resolution=12, frames=(1, 2))
    spreading(board, speed=0.5, burn_time=0.3)
    add_ignition(domain, (-0.5, 0.0, 0.0))
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}  # writes the char
    scene = bpy.context.scene
    for ob in scene.objects:
        ob.hide_render = ob is not board
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.data.energy = 0.3  # the unburnt wood mid-grey, not white
    scene.collection.objects.link(sun)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.data.type = "ORTHO"
    camera.data.ortho_scale = 1.1
    camera.location = (0.0, 0.0, 2.0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    return scene


def assert_darker_where_it_burnt(scene, tmp_path):
    """Rendered (the engine as set, 64 × 16 px): at 1 s the front has run 0.5 m from the left end, the left end
    burnt out (black), the right end not reached (the front between them glows); at frame 1 both ends alike."""
    from tests.support.blender_scenes import render

    scene.render.resolution_x, scene.render.resolution_y = 64, 16
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "PNG"
    scene.frame_set(FPS)
    pixels = render(scene, tmp_path / "char.png").mean(axis=2)
    columns = pixels.shape[1]
    left, right = pixels[:, 4 : columns // 4].mean(), pixels[:, 3 * columns // 4 : -4].mean()
    assert 0.1 < right < 0.9 and left < 0.5 * right  # display values: 0.4 is a fifth of the light
    scene.frame_set(1)  # before it burnt: both ends alike
    pixels = render(scene, tmp_path / "before.png").mean(axis=2)
    left, right = pixels[:, 4 : columns // 4].mean(), pixels[:, 3 * columns // 4 : -4].mean()
    assert left == pytest.approx(right, rel=0.15)


def test_a_cycles_render_of_the_charred_surface_is_darker_where_it_burnt(empty_scene, cache_dir, tmp_path):
    from tools import fire_render

    scene = charred_board(cache_dir)
    fire_render.use_cycles_on_cpu(scene, samples=8, width=64, height=32, adaptive_sampling=False)
    assert_darker_where_it_burnt(scene, tmp_path)


def test_the_live_preview_shows_the_front_while_scrubbing(empty_scene, cache_dir):
    from blender_fire_addon.preview import display as preview_display

    bpy.ops.mesh.primitive_grid_add(x_subdivisions=40, y_subdivisions=8, size=1.0)
    board = bpy.context.active_object
    board.scale = (2.0, 0.25, 1.0)  # 2 m long, lying on the floor
    bpy.ops.object.transform_apply(scale=True)
    domain = quick_fire(board, cache_dir=cache_dir, resolution=16, frames=(1, 48))
    spreading(board, speed=0.5, burn_time=5.0)
    add_ignition(domain, (-1.0, 0.0, 0.0))
    scene = bpy.context.scene
    scene.frame_set(1)
    domain.fire.domain.preview.enabled = True
    reach = {}
    for frame in (12, 24, 48):  # the front at 0.25 m, 0.5 m, 1 m from the lit end after ½, 1, 2 s
        scene.frame_set(frame)
        points = preview_display.curve_points(domain.fire.domain.preview.object)
        assert len(points) > 0
        reach[frame] = float(np.max(np.array(points)[:, 0]))
    assert reach[12] < reach[24] < reach[48]
    assert reach[12] < -1.0 + 0.5 and reach[48] < -1.0 + 1.0 + 0.3  # none ahead of the front (flames lean)


def test_the_front_is_the_same_in_a_scene_modelled_in_centimetres(empty_scene, cache_dir):
    from blender_fire_addon.scene.reader import SceneReader

    def front(unit, speedup=1.0):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        scene = bpy.context.scene
        scene.unit_settings.system, scene.unit_settings.scale_length = "METRIC", 1.0 / unit
        plate = vertical_plate(size=0.5 * unit, cuts=10)
        domain = quick_fire(plate, cache_dir=cache_dir, resolution=12, frames=(1, 2))
        spreading(plate, speed=0.1 * unit)  # 10 cm/s in either scene
        plate.fire.emitter.spread.max_speedup = speedup
        plate.fire.emitter.spread.growth_length = 0.05 * unit  # 5 cm in either scene
        add_ignition(domain, (0.0, 0.0, 0.0), radius=0.02 * unit)
        return SceneReader(scene, bpy.context.view_layer, domain).new_sources()[0].burn.arrival

    np.testing.assert_allclose(front(100.0), front(1.0), rtol=1e-5, atol=1e-6)
    growing = front(100.0, speedup=3.0)
    np.testing.assert_allclose(growing, front(1.0, speedup=3.0), rtol=1e-5, atol=1e-6)
    assert np.all(growing <= front(1.0) + 1e-9) and growing.max() < 0.8 * front(1.0).max()  # it sped up


def test_the_front_climbs_against_the_scenes_gravity(empty_scene, cache_dir):
    """Scene › Gravity turned upside down: a plate lit at its middle catches fastest towards its world bottom."""
    from blender_fire_addon.scene.reader import SceneReader

    plate = vertical_plate(size=0.6, cuts=12)
    domain = quick_fire(plate, cache_dir=cache_dir, resolution=12, frames=(1, 2))
    spreading(plate, speed=0.05)
    add_ignition(domain, (0.0, 0.0, 0.3), radius=0.03)
    world = np.array([plate.matrix_world @ v.co for v in plate.data.vertices])
    top, bottom = (int(np.argmin(np.linalg.norm(world - (0.0, 0.0, z), axis=1))) for z in (0.6, 0.0))

    def arrival():
        return SceneReader(empty_scene, bpy.context.view_layer, domain).new_sources()[0].burn.arrival

    upright = arrival()
    empty_scene.gravity = (0.0, 0.0, 9.81)
    turned = arrival()
    assert upright[top] * 5 < upright[bottom], upright[[top, bottom]]
    assert turned[bottom] * 5 < turned[top], turned[[top, bottom]]


def test_a_blender_wind_field_pushes_the_front_downwind(empty_scene, cache_dir):
    """A floor lit at its centre spreads evenly; a Wind field blowing along +X makes it reach the +X edge first."""
    import math

    from blender_fire_addon.scene.reader import SceneReader

    bpy.ops.mesh.primitive_grid_add(x_subdivisions=16, y_subdivisions=16, size=1.0)
    floor = bpy.context.active_object
    domain = quick_fire(floor, cache_dir=cache_dir, resolution=12, frames=(1, 2))
    spreading(floor, speed=0.05)
    add_ignition(domain, (0.0, 0.0, 0.0), radius=0.03)
    world = np.array([floor.matrix_world @ v.co for v in floor.data.vertices])
    east, west = (int(np.argmin(np.linalg.norm(world - (x, 0.0, 0.0), axis=1))) for x in (0.5, -0.5))

    def arrival():
        return SceneReader(empty_scene, bpy.context.view_layer, domain).new_sources()[0].burn.arrival

    still = arrival()
    np.testing.assert_allclose(still[east], still[west], rtol=0.05)
    bpy.ops.object.effector_add(type="WIND", location=(-2.0, 0.0, 0.0), rotation=(0.0, math.pi / 2, 0.0))
    bpy.context.active_object.field.strength = 5.0
    windy = arrival()
    assert windy[east] < 0.8 * windy[west], windy[[east, west]]


def test_a_painted_vertex_group_lights_the_fire_where_it_is_painted(empty_scene, cache_dir):
    """No Ignition Empty: the emitter's Ignite Group catches at its Ignition Time, and the front spreads from it."""
    from blender_fire_addon.scene.problems import FireProblem
    from blender_fire_addon.scene.reader import SceneReader

    plate = vertical_plate(size=0.6, cuts=12)
    domain = quick_fire(plate, cache_dir=cache_dir, resolution=12, frames=(1, 2))
    spreading(plate, speed=0.05)
    plate.fire.emitter.ignition_time = 0.25
    world = np.array([plate.matrix_world @ v.co for v in plate.data.vertices])
    painted = np.flatnonzero(world[:, 0] > 0.29)  # the right edge
    group = plate.vertex_groups.new(name="Lit")
    group.add([int(i) for i in painted], 1.0, "REPLACE")
    bpy.context.view_layer.update()  # the evaluated mesh with its new group, as a bake's frame change makes it
    reader = SceneReader(empty_scene, bpy.context.view_layer, domain)
    plate.fire.emitter.spread.ignite_group = "Missing"
    with pytest.raises(FireProblem, match='no vertex group "Missing"'):
        reader.new_sources()
    plate.fire.emitter.spread.ignite_group = "Lit"
    arrival = reader.new_sources()[0].burn.arrival
    np.testing.assert_allclose(arrival[painted], 0.25)
    left = world[:, 0] < -0.29
    assert np.all(arrival[~np.isin(np.arange(len(world)), painted)] > 0.25)
    # The left edge's bottom is 0.6 m sideways from the right edge's bottom: about 12 s at 5 cm/s.
    bottom_left = int(np.argmin(np.linalg.norm(world - (-0.3, 0.0, 0.0), axis=1)))
    assert left[bottom_left] and 0.25 + 0.6 / 0.05 * 0.9 < arrival[bottom_left] < 0.25 + 0.6 / 0.05 * 1.2
    from blender_fire_addon.scene.bake_digest import bake_digest

    before = bake_digest(empty_scene, domain)
    group.remove([int(i) for i in painted])
    assert bake_digest(empty_scene, domain) != before  # repainted where it starts: the bake is Outdated
    bpy.context.view_layer.update()
    with pytest.raises(FireProblem, match="has no vertex of weight 0.5"):
        reader.new_sources()


def test_every_hard_limit_of_the_spread_settings_bakes_or_is_refused_with_a_message(empty_scene, cache_dir):
    plate = vertical_plate(size=0.5, cuts=6)
    domain = quick_fire(plate, cache_dir=cache_dir, resolution=8, frames=(1, 1))
    spreading(plate)
    ignition = add_ignition(domain, (0.0, 0.0, 0.0))
    tracebacks = []
    for group in (plate.fire.emitter.spread, ignition.fire.ignition):
        for prop in group.bl_rna.properties:
            if prop.type not in {"FLOAT", "INT"} or prop.is_readonly:
                continue
            for value in (prop.hard_min, prop.hard_max):
                before = getattr(group, prop.identifier)
                setattr(group, prop.identifier, value)
                try:
                    bpy.ops.fire.bake(domain=domain.name)
                except RuntimeError as exc:
                    if "Traceback" in str(exc):
                        tracebacks.append(f"{prop.identifier} = {value:g}: {str(exc).splitlines()[-2:]}")
                setattr(group, prop.identifier, before)
    assert not tracebacks, "\n".join(tracebacks)
