"""Every bake failure says what is wrong in an artist's words, and writes nothing."""

import bpy
import numpy as np
import pytest

from tests.support.blender_scenes import add_plane, add_sphere, bake, new_image, quick_fire, select_only


@pytest.fixture
def sphere_domain(empty_scene, cache_dir):
    return quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 3))


def _assert_nothing_written(domain, cache_dir):
    assert [p for p in cache_dir.rglob("*") if p.name != ".keep"] == []
    assert domain.data.filepath == "" and not domain.fire.domain.has_bake


def _emitter(obj, domain):
    obj.fire.role = "EMITTER"
    obj.fire.emitter.domain = domain
    return obj


def test_an_emitter_without_a_surface(sphere_domain, cache_dir):
    bpy.ops.object.camera_add()
    camera = _emitter(bpy.context.active_object, sphere_domain)
    camera.name = "Lens"
    with pytest.raises(RuntimeError, match='"Lens" is a Camera object, which has no surface to burn: only meshes'):
        bake(sphere_domain)
    _assert_nothing_written(sphere_domain, cache_dir)


def test_a_curve_without_bevel_or_extrusion(sphere_domain, cache_dir):
    bpy.ops.curve.primitive_bezier_circle_add()
    curve = _emitter(bpy.context.active_object, sphere_domain)
    curve.name = "Circle"
    with pytest.raises(RuntimeError, match='"Circle" is a curve without faces to burn: give it a Bevel Depth'):
        bake(sphere_domain)
    _assert_nothing_written(sphere_domain, cache_dir)


def test_a_faceless_emitter(sphere_domain, cache_dir):
    mesh = bpy.data.meshes.new("Points")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1)], [])
    points = bpy.data.objects.new("Points", mesh)
    bpy.context.scene.collection.objects.link(points)
    _emitter(points, sphere_domain)
    with pytest.raises(RuntimeError, match='"Points" has no faces to burn'):
        bake(sphere_domain)
    _assert_nothing_written(sphere_domain, cache_dir)


def test_a_volume_emitter_that_is_not_closed(empty_scene, cache_dir):
    plane = add_plane()
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=16, frames=(1, 2))
    plane.fire.emitter.emission = "VOLUME"
    with pytest.raises(RuntimeError, match='"Plane" has no inside to burn: volume emission needs a closed mesh'):
        bake(domain)
    _assert_nothing_written(domain, cache_dir)


def test_an_image_without_a_uv_map(empty_scene, cache_dir):
    plane = add_plane()
    plane.data.uv_layers.remove(plane.data.uv_layers[0])
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=16, frames=(1, 2))
    plane.fire.emitter.fuel_image = new_image("Fuel", np.ones((4, 4)))
    with pytest.raises(RuntimeError, match='"Plane" has no UV map, but its fuel map "Fuel" needs one'):
        bake(domain)
    plane.data.uv_layers.new(name="UVMap")
    plane.fire.emitter.uv_map = "Burn"
    with pytest.raises(RuntimeError, match='"Plane" has no UV map named "Burn", which its fuel map "Fuel"'):
        bake(domain)
    _assert_nothing_written(domain, cache_dir)


def test_a_missing_image_file(empty_scene, cache_dir, tmp_path):
    plane = add_plane()
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=16, frames=(1, 2))
    image = bpy.data.images.new("Ring", 4, 4)
    image.source = "FILE"
    image.filepath = str(tmp_path / "maps" / "ring.png")
    plane.fire.emitter.propagation_image = image
    with pytest.raises(RuntimeError, match='The propagation map "Ring" of "Plane" cannot be found: no file at'):
        bake(domain)
    _assert_nothing_written(domain, cache_dir)


def test_an_unreadable_image_file(empty_scene, cache_dir, tmp_path):
    plane = add_plane()
    domain = quick_fire(plane, cache_dir=cache_dir, resolution=16, frames=(1, 2))
    broken = tmp_path / "broken.png"
    broken.write_bytes(b"this is not a png")
    image = bpy.data.images.new("Broken", 4, 4)
    image.source = "FILE"
    image.filepath = str(broken)
    plane.fire.emitter.fuel_image = image
    with pytest.raises(RuntimeError, match='The fuel map "Broken" of "Plane" cannot be read'):
        bake(domain)
    _assert_nothing_written(domain, cache_dir)


def test_a_relative_cache_folder_in_a_saved_file_bakes_next_to_it(sphere_domain, tmp_path):
    sphere_domain.fire.domain.cache_directory = "//fire_cache/Fire/"
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    assert bake(sphere_domain) == {"FINISHED"}
    assert (tmp_path / "fire_cache" / "Fire" / "bake_0001" / "fire_0003.vdb").is_file()
    assert sphere_domain.data.filepath.startswith("//fire_cache")  # the project can move


def test_an_unwritable_cache_folder(sphere_domain, cache_dir, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("a file, not a folder")
    sphere_domain.fire.domain.cache_directory = str(blocker / "cache")
    with pytest.raises(RuntimeError, match="Cannot write to the cache folder .*a_file/cache"):
        bake(sphere_domain)
    _assert_nothing_written(sphere_domain, cache_dir)


def test_a_resolution_that_does_not_fit_in_memory(sphere_domain, cache_dir):
    sphere_domain.fire.domain.resolution = 4096
    with pytest.raises(
        RuntimeError,
        match=r"Resolution 4096 needs up to [\d.]+ GB of memory per frame \(the "
        r"fire can reach \d+ tiles of 8³ voxels of the domain's \d+ × \d+ × "
        r"4096\), but only [\d.]+ GB is free: lower the resolution",
    ):
        bake(sphere_domain)
    _assert_nothing_written(sphere_domain, cache_dir)


def test_settings_whose_minimum_exceeds_their_maximum(sphere_domain, cache_dir):
    glimmers = sphere_domain.fire.domain.glimmers
    glimmers.length_min, glimmers.length_max = 9, 8
    with pytest.raises(RuntimeError, match=r"Chain Length Min \(9\) is larger than its maximum \(8\)"):
        bake(sphere_domain)
    _assert_nothing_written(sphere_domain, cache_dir)


def test_a_vortex_core_wider_than_the_vortex(sphere_domain, cache_dir):
    select_only(sphere_domain)
    bpy.ops.fire.add_flow_primitive(kind="VORTEX")
    vortex = bpy.context.active_object
    vortex.fire.flow.radius = 0.5
    vortex.fire.flow.core_radius = 0.6
    with pytest.raises(RuntimeError, match="core radius .* is not smaller than its radius"):
        bake(sphere_domain)
    _assert_nothing_written(sphere_domain, cache_dir)


def test_a_domain_without_emitters_and_a_backwards_frame_range(sphere_domain, cache_dir):
    sphere_domain.fire.domain.frame_start, sphere_domain.fire.domain.frame_end = 10, 5
    with pytest.raises(RuntimeError, match=r"frame range ends \(frame 5\) before it starts \(frame 10\)"):
        bake(sphere_domain)
    sphere_domain.fire.domain.frame_start = 1
    for ob in bpy.data.objects:
        if ob.fire.role == "EMITTER":
            ob.fire.role = "NONE"
    with pytest.raises(RuntimeError, match="has no emitters"):
        bake(sphere_domain)
    _assert_nothing_written(sphere_domain, cache_dir)
