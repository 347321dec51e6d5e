"""Embers in Blender: the bake writes a CSV point cloud per frame; the domain's Embers object reads it with
Geometry Nodes (positions, velocity, age, temperature, radius) and renders sparks in Cycles."""

import os

import bpy
import numpy as np
import pytest

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake.ember_points import EMBER_COLUMNS, read_embers
from blender_fire_addon.content import embers as ember_object
from blender_fire_addon.scene import paths
from blender_fire_addon.scene.bake_digest import bake_digest
from tests.support.blender_scenes import add_sphere, bake, project, quick_fire, render, set_up_render

FRAMES = (1, 8)


def _sparky(cache_dir, frames=FRAMES, rate=400.0, size=(0.004, 0.008)):
    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=24, frames=frames, seed=3)
    embers = domain.fire.domain.embers
    embers.rate = rate
    embers.size_min, embers.size_max = size
    return domain


def _folder(domain):
    return paths.absolute_path(domain.fire.domain.bake_directory)


def _evaluated_points(obj, frame):
    bpy.context.scene.frame_set(frame)
    geometry = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).evaluated_geometry()
    cloud = geometry.pointcloud
    if cloud is None:
        return None
    names = set(cloud.attributes.keys())
    positions = np.empty(len(cloud.points) * 3, np.float32)
    cloud.attributes["position"].data.foreach_get("vector", positions)
    columns = {"position": positions.reshape(-1, 3), "names": names}
    for name in ("radius", "temperature"):
        if name in names:
            values = np.empty(len(cloud.points), np.float32)
            cloud.attributes[name].data.foreach_get("value", values)
            columns[name] = values
    if "velocity" in names:
        values = np.empty(len(cloud.points) * 3, np.float32)
        cloud.attributes["velocity"].data.foreach_get("vector", values)
        columns["velocity"] = values.reshape(-1, 3)
    return columns


def test_a_bake_with_embers_writes_a_point_cloud_per_frame(empty_scene, cache_dir):
    domain = _sparky(cache_dir)
    assert bake(domain) == {"FINISHED"}
    folder = _folder(domain)
    domain_scale = abs(np.linalg.det(np.array(domain.matrix_world)[:3, :3])) ** (1 / 3)  # files are in its space
    k = domain.fire.domain.baked_fire_scale  # the sphere's fire over the reference fire: its embers are k times
    assert k == pytest.approx(1.0, abs=0.1)
    counts = []
    for frame in range(FRAMES[0], FRAMES[1] + 1):
        path = bake_folder.embers_file(folder, frame)
        with open(path) as handle:
            assert handle.readline().strip() == ",".join(EMBER_COLUMNS)
        columns = read_embers(path)
        counts.append(len(columns["x"]))
        if counts[-1]:
            assert np.all((columns["temperature"] > 300) & (columns["temperature"] <= 1600))
            world_size = columns["size"] * domain_scale / k
            assert np.all((world_size >= 0.004 * (1 - 1e-4)) & (world_size <= 0.008 * (1 + 1e-4)))
            assert np.all(columns["age"] >= 0) and np.all(np.abs(columns["vz"]) < 20)
            assert np.all(np.abs(columns["x"]) < 3) and np.all(columns["z"] > -2)  # near the fire
    assert counts[-1] > 20 and counts[-1] >= counts[1], counts  # the fire grows and sheds


def test_the_embers_object_shows_each_frames_embers_with_their_attributes(empty_scene, cache_dir):
    domain = _sparky(cache_dir)
    bake(domain)
    obj = domain.fire.domain.embers_object
    assert obj is not None and obj.parent is domain and obj.name == f"{domain.name} Embers"
    folder = _folder(domain)
    world = np.array(domain.matrix_world)
    for frame in (6, 8):  # the first flares leave the sphere at about frame 5
        columns = read_embers(bake_folder.embers_file(folder, frame))
        points = _evaluated_points(obj, frame)
        assert len(points["position"]) == len(columns["x"]) > 0
        assert {"velocity", "age", "temperature", "radius"} <= points["names"]
        # Local to the domain, as the VDB: the domain's matrix places them where they flew.
        local = np.column_stack([columns["x"], columns["y"], columns["z"]])
        np.testing.assert_allclose(points["position"], local, atol=1e-5)
        expected = local @ world[:3, :3].T + world[:3, 3]
        evaluated_world = np.array(obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).matrix_world)
        np.testing.assert_allclose(
            points["position"] @ evaluated_world[:3, :3].T + evaluated_world[:3, 3], expected, atol=1e-5
        )
        np.testing.assert_allclose(
            points["velocity"], np.column_stack([columns["vx"], columns["vy"], columns["vz"]]), atol=1e-5
        )
        np.testing.assert_allclose(points["radius"], columns["size"], rtol=1e-5)
        np.testing.assert_allclose(points["temperature"], columns["temperature"], rtol=1e-5)
    assert _evaluated_points(obj, FRAMES[1] + 3) is None or len(_evaluated_points(obj, FRAMES[1] + 3)["position"]) == 0
    # A rebake without embers takes the object away.
    domain.fire.domain.embers.rate = 0.0
    bake(domain)
    assert domain.fire.domain.embers_object is None
    assert not os.path.exists(bake_folder.embers_file(_folder(domain), 4))


def test_embers_render_as_bright_sparks_in_cycles(empty_scene, cache_dir, tmp_path):
    scene = bpy.context.scene
    domain = _sparky(cache_dir, rate=400.0, size=(0.015, 0.025))
    bake(domain)
    _, camera = set_up_render(scene, size=64, samples=8)
    scene.frame_set(FRAMES[1])
    obj = domain.fire.domain.embers_object
    with_embers = render(scene, tmp_path / "with.png")
    obj.hide_render = True
    without = render(scene, tmp_path / "without.png")
    difference = (with_embers - without).max(axis=2)
    columns = read_embers(bake_folder.embers_file(_folder(domain), FRAMES[1]))
    world = np.array(domain.matrix_world)
    local = np.column_stack([columns["x"], columns["y"], columns["z"]])
    mask = np.zeros(difference.shape, bool)
    for point in local @ world[:3, :3].T + world[:3, 3]:
        column, row = project(scene, camera, point)
        if 0 <= column < 64 and 0 <= row < 64:
            mask[max(row - 1, 0) : row + 2, max(column - 1, 0) : column + 2] = True
    assert mask.sum() > 10
    assert difference[mask].max() > 0.5  # sparks glow
    assert difference[mask].mean() > 5 * max(np.abs(difference[~mask]).mean(), 1e-3)


def test_a_resumed_bake_writes_the_same_embers_as_one_in_one_go(empty_scene, cache_dir):
    domain = _sparky(cache_dir, frames=(1, 4))
    bake(domain)
    settings = domain.fire.domain
    settings.frame_end = 8
    assert bpy.ops.fire.resume_bake() == {"FINISHED"}
    resumed = _folder(domain)
    assert bake(domain) == {"FINISHED"}
    whole = _folder(domain)
    assert resumed != whole
    for frame in range(1, 9):
        with (
            open(bake_folder.embers_file(resumed, frame), "rb") as a,
            open(bake_folder.embers_file(whole, frame), "rb") as b,
        ):
            assert a.read() == b.read(), frame


def test_ember_settings_mark_the_bake_outdated(empty_scene, cache_dir):
    domain = _sparky(cache_dir, frames=(1, 3))
    scene = bpy.context.scene
    bake(domain)
    settings = domain.fire.domain
    assert settings.embers_object is not None
    assert settings.baked_digest == bake_digest(scene, domain)  # the Embers object the bake made is no input
    settings.embers.fall_speed = 2.0
    assert settings.baked_digest != bake_digest(scene, domain)  # outdated
    settings.embers.fall_speed = 1.0
    settings.embers.rate = 10.0
    assert settings.baked_digest != bake_digest(scene, domain)


def test_embers_are_in_the_scenes_units(empty_scene, cache_dir):
    scene = bpy.context.scene
    scene.unit_settings.system = "METRIC"
    scene.unit_settings.scale_length = 0.01  # a Blender unit is a centimetre: the same fire is 100 units across
    domain = quick_fire(add_sphere(radius=50.0), cache_dir=cache_dir, resolution=24, frames=FRAMES, seed=3)
    embers = domain.fire.domain.embers
    embers.rate = 400.0
    assert embers.size_max == pytest.approx(100 * 0.005)  # the defaults, in metres, became scene units
    bake(domain)
    columns = read_embers(bake_folder.embers_file(_folder(domain), FRAMES[1]))
    assert len(columns["x"]) > 0
    domain_scale = abs(np.linalg.det(np.array(domain.matrix_world)[:3, :3])) ** (1 / 3)
    metres = columns["size"] * domain_scale * 0.01 / domain.fire.domain.baked_fire_scale  # the reference fire's
    assert np.all((metres >= 0.002 * (1 - 1e-4)) & (metres <= 0.005 * (1 + 1e-4)))
    world = np.column_stack([columns["x"], columns["y"], columns["z"]]) * domain_scale
    assert 10 < np.abs(world).max() < 300  # units: around the 100-unit fire


def test_the_embers_node_group_is_the_artists_to_extend(empty_scene, cache_dir):
    domain = _sparky(cache_dir, frames=(1, 3))
    bake(domain)
    obj = domain.fire.domain.embers_object
    modifier = obj.modifiers[ember_object.MODIFIER_NAME]
    assert modifier.node_group.name == ember_object.NODE_GROUP_NAME
    material = bpy.data.materials[ember_object.MATERIAL_NAME]
    assert ember_object.BRIGHTNESS_NODE in material.node_tree.nodes
    bake(domain)  # a rebake keeps the object and the artist's node group, pointed at the new folder
    assert domain.fire.domain.embers_object is obj and modifier.node_group.name == ember_object.NODE_GROUP_NAME
    assert os.path.samefile(
        bpy.path.abspath(ember_object.input_value(modifier, ember_object.FOLDER_INPUT)), _folder(domain)
    )
    name = obj.name
    assert bpy.ops.fire.free_bake(domain=domain.name) == {"FINISHED"}
    assert domain.fire.domain.embers_object is None and name not in bpy.data.objects  # freed with the bake


def test_the_live_preview_draws_the_embers_as_streaks(empty_scene, cache_dir):
    from blender_fire_addon.preview import display as preview_display
    from blender_fire_addon.preview import live

    domain = _sparky(cache_dir, frames=(1, 12))
    settings = domain.fire.domain
    settings.preview.enabled = True
    for frame in range(1, 11):  # the first flares leave the sphere at about frame 5
        empty_scene.frame_set(frame)
    embers = settings.preview.embers_object
    assert embers is not None and embers.hide_render  # a viewport aid, never rendered
    sizes = preview_display.curve_sizes(embers)
    assert len(sizes) > 10 and set(sizes) == {2}
    settings.embers.rate = 0.0
    settings.preview.enabled = False
    assert settings.preview.embers_object is None
    settings.preview.enabled = True
    empty_scene.frame_set(1)  # a fire that sheds none and has none: no ember preview
    live.refresh(empty_scene)
    assert settings.preview.embers_object is None
    settings.preview.enabled = False


def test_a_bake_saved_beside_its_file_keeps_its_embers(empty_scene, tmp_path):
    domain = _sparky(tmp_path, frames=(1, 8))
    domain.fire.domain.cache_directory = "//fire_cache/"  # an unsaved file: the bake goes to a temporary folder
    bake(domain)
    assert paths.is_temporary(_folder(domain))
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "shot.blend"))  # the bake moves beside the file
    domain = bpy.data.objects[domain.name]
    folder = _folder(domain)
    assert not paths.is_temporary(folder) and os.path.isfile(bake_folder.embers_file(folder, 8))
    modifier = domain.fire.domain.embers_object.modifiers[ember_object.MODIFIER_NAME]
    assert ember_object.input_value(modifier, ember_object.FOLDER_INPUT).startswith("//")
    columns = read_embers(bake_folder.embers_file(folder, 8))
    assert len(_evaluated_points(domain.fire.domain.embers_object, 8)["position"]) == len(columns["x"]) > 0


def test_loading_a_bake_checks_its_ember_files_like_its_frames(empty_scene, cache_dir, tmp_path):
    domain = _sparky(cache_dir)
    assert bake(domain) == {"FINISHED"}
    folder = _folder(domain)
    path = bake_folder.embers_file(folder, 8)
    lines = open(path).read().splitlines()
    assert len(lines) > 2, "frame 8 has embers"
    lines[2] = "nan," + lines[2].split(",", 1)[1]  # a position that is no number
    with open(path, "w") as handle:
        handle.write("\n".join(lines) + "\n")
    with pytest.raises(
        RuntimeError, match=r"Frames? 8.* damaged \(embers_0008\.csv cannot be read \(row 2 has x = nan\)"
    ):
        bpy.ops.fire.load_bake(directory=folder, domain=domain.name)
    settings = domain.fire.domain
    assert (settings.baked_frame_start, settings.baked_frame_end) == (1, 7)  # the good frames before it
