"""Load Baked Frames in a scene of another unit scale: the bake's marker records the size it burned at (the unit
scale, the domain's matrix in metres, the fire's size), and the bake is shown at that size in metres: its
Volume through the domain's "Glimmer Baked Size" modifier, its embers and lights scaled as much about the
domain's origin; the panel and the operator's report say so. The picture is the one it rendered where it was
baked, the camera and the set scaled with the scene's units."""

import bpy
import numpy as np
import pytest
from mathutils import Matrix

from blender_fire_addon.bake import display
from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.content import shown_size
from blender_fire_addon.panels import physics
from blender_fire_addon.scene import paths
from tests.support.blender_scenes import add_sphere, bake, quick_fire, render, set_up_render
from tests.support.recording_layout import RecordingLayout

FRAMES = (1, 8)


def _set_unit_scale(scene, metres_per_unit):
    scene.unit_settings.system = "METRIC"
    scene.unit_settings.scale_length = metres_per_unit


def _world_box(obj, frame):
    """The evaluated object's bounding box in world units (its modifiers applied)."""
    bpy.context.scene.frame_set(frame)
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    m = np.array(evaluated.matrix_world)
    corners = np.array([tuple(c) for c in evaluated.bound_box]) @ m[:3, :3].T + m[:3, 3]
    return corners.min(axis=0), corners.max(axis=0)


def _ember_points(domain, frame):
    """World positions of the evaluated Embers object's points."""
    bpy.context.scene.frame_set(frame)
    obj = domain.fire.domain.embers_object
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    geometry = evaluated.evaluated_geometry()  # held: the cloud is its
    cloud = geometry.pointcloud
    positions = np.empty(len(cloud.points) * 3, np.float32)
    cloud.attributes["position"].data.foreach_get("vector", positions)
    m = np.array(evaluated.matrix_world)
    return positions.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3]


def _lights(domain, frame):
    bpy.context.scene.frame_set(frame)
    lights = sorted(
        (ob for ob in domain.fire.domain.light_collection.objects if ob.type == "LIGHT"), key=lambda ob: ob.name
    )
    return (
        np.array([tuple(ob.matrix_world.translation) for ob in lights]),
        np.array([ob.data.energy for ob in lights]),
        np.array([ob.data.shadow_soft_size for ob in lights]),
    )


def _size_labels(domain, scene):
    record = {}
    physics.draw_baked_size(RecordingLayout(record), domain.fire.domain, scene)
    return record.get("labels", [])


def _scale_about(objects, origin, factor):
    """Scale ``objects`` by ``factor`` about ``origin`` (world units), as S with the pivot there."""
    about = Matrix.Translation(origin) @ Matrix.Diagonal((factor, factor, factor, 1.0)) @ Matrix.Translation(-origin)
    for ob in objects:
        ob.matrix_world = about @ ob.matrix_world
    bpy.context.view_layer.update()


def test_a_bake_loaded_at_another_unit_scale_shows_at_the_size_it_burned_at(empty_scene, cache_dir, tmp_path):
    scene = empty_scene
    sphere = add_sphere(location=(0.3, 0.2, 0.0))  # the domain's origin is not the world's
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=24, frames=FRAMES, seed=3)
    settings = domain.fire.domain
    settings.embers.rate = 400.0
    assert bake(domain) == {"FINISHED"}
    folder = paths.absolute_path(settings.bake_directory)
    assert bake_folder.read_marker(folder)["metres_per_unit"] == 1.0
    assert settings.baked_metres_per_unit == 1.0 and settings.baked_shown_scale == 1.0
    assert shown_size.MODIFIER_NAME not in domain.modifiers and _size_labels(domain, scene) == []
    last = FRAMES[1]
    box = _world_box(domain, last)
    embers = _ember_points(domain, last)
    lights, watts, radii = _lights(domain, last)
    assert len(embers) > 20 and box[1][2] - box[0][2] > 0.5
    sphere.hide_render = True
    _, camera = set_up_render(scene, size=48, samples=8)
    floor = scene.objects["Floor"]
    scene.frame_set(last)
    baked_picture = render(scene, tmp_path / "baked.png")

    # The same file at a unit scale of 0.5: the domain's units are half as many metres. Shown as its files say,
    # the fire would be half the size in metres it burned at; it is shown twice its files' size instead.
    _set_unit_scale(scene, 0.5)
    fire_scale = settings.baked_fire_scale
    settings.baked_fire_scale = 1.0  # another file's domain: what the bake's marker says is restored
    assert bpy.ops.fire.load_bake(directory=folder, domain=domain.name) == {"FINISHED"}
    assert settings.baked_shown_scale == pytest.approx(2.0, rel=1e-9)
    assert settings.baked_metres_per_unit == 1.0 and settings.baked_fire_scale == pytest.approx(fire_scale)
    modifier = domain.modifiers[shown_size.MODIFIER_NAME]
    assert shown_size.shown_scale_of(domain) == pytest.approx(2.0)
    assert modifier.node_group.name == shown_size.NODE_GROUP_NAME
    origin = np.array(domain.matrix_world.translation)
    loaded_box = _world_box(domain, last)
    for corner, loaded in zip(box, loaded_box):
        np.testing.assert_allclose(loaded, origin + 2 * (corner - origin), atol=1e-4)
    loaded_embers = _ember_points(domain, last)
    np.testing.assert_allclose(loaded_embers, origin + 2 * (embers - origin), atol=1e-4)
    loaded_lights, loaded_watts, loaded_radii = _lights(domain, last)
    np.testing.assert_allclose(loaded_lights, origin + 2 * (lights - origin), rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(loaded_watts, 4 * watts, rtol=1e-5)  # twice as far in units: the same real power
    np.testing.assert_allclose(loaded_radii, 2 * radii, rtol=1e-5)
    labels = _size_labels(domain, scene)
    assert "Baked at a unit scale of 1 (this scene's: 0.5)" in labels
    assert any(label.startswith("Shown 2× its files' size") for label in labels)
    shown = display.show_bake_folder(scene, domain, folder)  # what the operator reports
    assert "baked at a unit scale of 1, this scene's is 0.5" in shown.size_report(0.5)

    # The camera and the set scaled with the units (the same metres): the same picture.
    _scale_about([camera, floor], domain.matrix_world.translation, 2.0)
    scene.frame_set(last)
    loaded_picture = render(scene, tmp_path / "loaded.png")
    baked_brightness, loaded_brightness = baked_picture.mean(axis=2), loaded_picture.mean(axis=2)
    lit = baked_brightness > 0.05
    print(
        f"mean pixel {baked_brightness.mean():.4f} baked, {loaded_brightness.mean():.4f} loaded; {lit.sum()} lit pixels"
    )
    assert lit.sum() > 40
    assert np.mean(loaded_brightness > 0.05) == pytest.approx(np.mean(lit), abs=0.04)  # the fire as large
    assert loaded_brightness[lit].mean() == pytest.approx(baked_brightness[lit].mean(), rel=0.1)
    assert np.abs(loaded_brightness - baked_brightness).mean() < 0.1 * baked_brightness[lit].mean()

    # Back at the unit scale it was baked at: its files' size, no modifier, nothing to say.
    _set_unit_scale(scene, 1.0)
    assert bpy.ops.fire.load_bake(directory=folder, domain=domain.name) == {"FINISHED"}
    assert settings.baked_shown_scale == 1.0 and shown_size.MODIFIER_NAME not in domain.modifiers
    assert tuple(settings.embers_object.scale) == (1.0, 1.0, 1.0) and domain.data.velocity_scale == 1.0
    assert _size_labels(domain, scene) == []


def test_a_bake_appended_into_a_centimetre_scene_and_scaled_to_fit_is_shown_as_its_files_say(empty_scene, cache_dir):
    """A domain brought into a scene at 0.01 keeps its units (it is 100 times smaller in metres) and is scaled
    up 100 times to the same size in metres: its files are then the right size, and the panel says only
    that the bake was made at another unit scale."""
    scene = empty_scene
    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 3), seed=1)
    assert bake(domain) == {"FINISHED"}
    folder = paths.absolute_path(domain.fire.domain.bake_directory)
    _set_unit_scale(scene, 0.01)
    _scale_about([ob for ob in scene.objects if ob.parent is None], domain.matrix_world.translation, 100.0)
    assert bpy.ops.fire.load_bake(directory=folder, domain=domain.name) == {"FINISHED"}
    assert domain.fire.domain.baked_shown_scale == 1.0 and shown_size.MODIFIER_NAME not in domain.modifiers
    assert _size_labels(domain, scene) == ["Baked at a unit scale of 1 (this scene's: 0.01)"]


def test_free_bake_and_a_new_bake_show_the_files_size_again(empty_scene, cache_dir):
    scene = empty_scene
    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 3), seed=1)
    settings = domain.fire.domain
    settings.embers.rate = 200.0
    bake(domain)
    folder = paths.absolute_path(settings.bake_directory)
    _set_unit_scale(scene, 2.0)
    assert bpy.ops.fire.load_bake(directory=folder, domain=domain.name) == {"FINISHED"}
    assert settings.baked_shown_scale == pytest.approx(0.5) and shown_size.MODIFIER_NAME in domain.modifiers
    assert domain.data.velocity_scale == pytest.approx(0.5)
    assert bake(domain) == {"FINISHED"}  # baked here: in this scene's units
    assert settings.baked_shown_scale == 1.0 and shown_size.MODIFIER_NAME not in domain.modifiers
    assert settings.baked_metres_per_unit == 2.0 and domain.data.velocity_scale == pytest.approx(1.0)
    assert tuple(settings.embers_object.scale) == (1.0, 1.0, 1.0)
    _set_unit_scale(scene, 1.0)
    assert bpy.ops.fire.load_bake(directory=paths.absolute_path(settings.bake_directory), domain=domain.name) == {
        "FINISHED"
    }
    assert settings.baked_shown_scale == pytest.approx(2.0)
    assert bpy.ops.fire.free_bake(domain=domain.name) == {"FINISHED"}
    assert shown_size.MODIFIER_NAME not in domain.modifiers and settings.baked_shown_scale == 1.0
    assert settings.baked_metres_per_unit == 0.0 and domain.data.velocity_scale == pytest.approx(1.0)
