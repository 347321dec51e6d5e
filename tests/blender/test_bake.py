"""Baking: frames on disk, the Volume showing them, lights keyframed, rebakes, freeing, cancelling."""

import os
import re

import bpy
import numpy as np
import pytest

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake import state as bake_state
from blender_fire_addon.bake.session import BakeSession
from blender_fire_addon.bake.shown import missing_grids
from blender_fire_addon.content import light_rig, material
from blender_fire_addon.core import FireSettings, Simulation, SurfaceSource, shapes
from blender_fire_addon.scene import paths
from blender_fire_addon.scene.bake_digest import bake_digest
from blender_fire_addon.scene.domains import domain_bounds
from blender_fire_addon.scene.problems import FireProblem
from tests.support.blender_scenes import (
    add_sphere,
    bake,
    evaluated_grids,
    frame_path,
    quick_fire,
    read_grid,
    total_density,
)


@pytest.fixture
def sphere_domain(empty_scene, cache_dir):
    return quick_fire(add_sphere(), cache_dir=cache_dir, resolution=24, frames=(1, 4))


def _bake_folders(cache_dir):
    return sorted(p.name for p in cache_dir.iterdir() if p.is_dir())


def test_bake_writes_every_frame_and_the_volume_shows_them(sphere_domain, cache_dir):
    empty_scene = bpy.context.scene
    empty_scene.frame_set(3)
    assert bake(sphere_domain) == {"FINISHED"}
    assert empty_scene.frame_current == 3  # the artist's frame is restored
    folder = paths.absolute_path(sphere_domain.fire.domain.bake_directory)
    assert os.path.basename(folder) == "bake_0001" and _bake_folders(cache_dir) == ["bake_0001"]
    for frame in range(1, 5):
        for path in (bake_folder.frame_file(folder, frame), bake_folder.lights_file(folder, frame)):
            assert os.path.isfile(path), path
    # By default only the last frame keeps its state (a cancelled bake resumes from its newest one).
    assert [os.path.isfile(bake_folder.state_file(folder, frame)) for frame in range(1, 5)] == [False] * 3 + [True]
    assert not [name for name in os.listdir(folder) if bake_folder.TEMPORARY_PATTERN.match(name)]
    settings = sphere_domain.fire.domain
    assert (settings.baked_frame_start, settings.baked_frame_end) == (1, 4)

    for frame in (1, 4):
        grids = evaluated_grids(sphere_domain, frame)
        assert grids.is_loaded and grids.error_message == ""
        assert os.path.samefile(grids.frame_filepath, frame_path(sphere_domain, frame))
        names = {g.name: g.data_type for g in grids}
        # Blender's fluid-cache names: flame (young gas) emits; heat (all of the fire's gas) is not written by
        # default, density would be smoke (none here), velocity only for motion blur, temperature only for a
        # material that reads it (below).
        assert names == {"flame": "FLOAT"}
    assert settings.baked_grids == "flame"
    assert len(evaluated_grids(sphere_domain, 5)) == 0  # past the bake: nothing shown


def test_a_scene_with_motion_blur_gets_the_velocity_grid(sphere_domain, empty_scene):
    """Velocity is the biggest grid (three values a voxel) and only motion blur reads it: written when the
    scene renders Motion Blur (or when chosen), shown as the volume's velocity grid."""
    without = bake_digest(empty_scene, sphere_domain)
    empty_scene.render.use_motion_blur = True
    assert bake_digest(empty_scene, sphere_domain) != without  # a bake without velocity is outdated
    assert bake(sphere_domain) == {"FINISHED"}
    names = {g.name: g.data_type for g in evaluated_grids(sphere_domain, 2)}
    assert names == {"flame": "FLOAT", "velocity": "VECTOR_FLOAT"}
    assert sphere_domain.data.velocity_grid == "velocity" and sphere_domain.data.velocity_unit == "SECOND"


def test_a_material_that_reads_the_temperature_gets_the_temperature_grid(sphere_domain, empty_scene):
    """A new fire material reads the flame only: no temperature grid. Its blue base (a candle's) reads the
    temperature: switched on after a bake, the bake lacks a grid the scene reads (outdated); baked again, it has it."""
    mat = material.domain_material(sphere_domain)
    assert not material.reads_temperature(mat)
    assert bake(sphere_domain) == {"FINISHED"}
    assert missing_grids(empty_scene, sphere_domain) == []
    emitter = next(ob for ob in empty_scene.objects if ob.fire.role == "EMITTER")
    material.set_blue_base(mat, emitter, full_below=0.0, none_above=0.3)
    assert material.reads_temperature(mat)
    assert missing_grids(empty_scene, sphere_domain) == ["temperature"]
    assert bake(sphere_domain) == {"FINISHED"}
    assert {g.name for g in evaluated_grids(sphere_domain, 2)} == {"flame", "temperature"}
    assert missing_grids(empty_scene, sphere_domain) == []
    material.set_blue_base(mat, emitter, full_below=0.0, none_above=0.3, amount=0.0)  # off again
    assert not material.reads_temperature(mat)
    # Ticked by the artist (for a shader of their own): written, and a bake without it lacks it.
    sphere_domain.fire.domain.cache_grids = {"VELOCITY"}
    assert missing_grids(empty_scene, sphere_domain) == ["velocity"]


def test_other_nodes_that_read_the_temperature_count_too(sphere_domain):
    mat = material.domain_material(sphere_domain)
    volume = material.look_nodes(mat)[material.VOLUME_NODE]
    volume.inputs["Blackbody Intensity"].default_value = 0.5
    assert material.reads_temperature(mat)
    volume.inputs["Blackbody Intensity"].default_value = 0.0
    group = bpy.data.node_groups.new("Reads Temperature", "ShaderNodeTree")
    attribute = group.nodes.new("ShaderNodeAttribute")
    attribute.attribute_name = "temperature"
    mat.node_tree.nodes.new("ShaderNodeGroup").node_tree = group
    assert material.reads_temperature(mat)


def test_the_cache_settings_count_in_the_digest_as_they_are_set(sphere_domain, empty_scene):
    """A bake that wrote other grids, at another precision or another Clip, is outdated."""
    settings = sphere_domain.fire.domain
    assert set(settings.cache_grids) == set() and settings.cache_precision == "COMPACT"
    assert settings.cache_clip == pytest.approx(0.02)
    digests = {bake_digest(empty_scene, sphere_domain)}
    for name, value in (("cache_grids", {"TEMPERATURE"}), ("cache_precision", "HALF"), ("cache_clip", 0.01)):
        setattr(settings, name, value)
        digests.add(bake_digest(empty_scene, sphere_domain))
    assert len(digests) == 4


def test_frames_read_back_with_openvdb(sphere_domain, openvdb):
    sphere_domain.fire.domain.cache_grids = {"DENSITY", "TEMPERATURE", "VELOCITY"}  # heat too
    bake(sphere_domain)
    path = frame_path(sphere_domain, 4)
    density, affine = read_grid(openvdb, path, "heat")
    assert density is not None and 0.05 < density.max() < 1.0 and density.min() >= 0.0
    flame, _ = read_grid(openvdb, path, "flame")
    assert flame.max() <= density.max() + 1e-6
    temperature, _ = read_grid(openvdb, path, "temperature")
    assert 500 < temperature.max() < 3000  # Kelvin
    # Voxels are cubes of (longest side) / resolution in the world.
    lo, hi = domain_bounds(sphere_domain)
    world_step = np.array(sphere_domain.matrix_world)[:3, :3] @ affine[:3, :3]
    assert np.allclose(np.abs(world_step).max(axis=0), (hi - lo).max() / 24, rtol=1e-4)


def test_saved_state_resumes_the_simulation(sphere_domain):
    sphere_domain.fire.domain.state_files = "EVERY_FRAME"
    bake(sphere_domain)
    folder = paths.absolute_path(sphere_domain.fire.domain.bake_directory)
    state = bake_folder.read_npz(bake_folder.state_file(folder, 3))
    sim = Simulation(FireSettings(), [SurfaceSource(*shapes.sphere(0.5)[:2])])
    sim.load_state_dict(state)
    assert sim.step_index == 3 * sphere_domain.fire.domain.steps_per_frame
    assert len(sim.glimmers) > 0


def test_same_seed_same_fire_and_a_rebake_replaces_the_old_bake(sphere_domain, cache_dir, openvdb):
    bake(sphere_domain)
    first, _ = read_grid(openvdb, frame_path(sphere_domain, 4))
    bake(sphere_domain)  # into a new folder: Blender caches volume files by path
    second, _ = read_grid(openvdb, frame_path(sphere_domain, 4))
    assert np.array_equal(first, second)
    assert os.path.samefile(evaluated_grids(sphere_domain, 4).frame_filepath, frame_path(sphere_domain, 4))

    sphere_domain.fire.domain.seed = 7
    bake(sphere_domain)
    third, _ = read_grid(openvdb, frame_path(sphere_domain, 4))
    assert first.shape != third.shape or not np.array_equal(first, third)
    # The older bakes stay while Undo could show them again, and go when the file is closed.
    assert _bake_folders(cache_dir) == ["bake_0001", "bake_0002", "bake_0003"]
    bpy.ops.wm.read_homefile(use_empty=True)
    assert _bake_folders(cache_dir) == ["bake_0003"]


def test_lights_are_keyframed_per_frame_and_dark_outside_the_bake(sphere_domain):
    bake(sphere_domain)
    scene = bpy.context.scene
    lights = [ob for ob in light_rig.light_collection(sphere_domain).objects]
    assert len(lights) == 12
    energies = {}
    for frame in (0, 1, 4, 5):
        scene.frame_set(frame)
        energies[frame] = sum(ob.data.energy for ob in lights)
    assert energies[0] == 0.0 and energies[5] == 0.0
    assert energies[1] > 0.0 and energies[4] > energies[1]  # the fire grows
    fcurve = lights[0].data.animation_data.action.fcurve_ensure_for_datablock(lights[0].data, "energy")
    assert [k.co[0] for k in fcurve.keyframe_points] == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]


def test_the_lights_can_be_set_to_light_the_emitters(sphere_domain):
    sphere_domain.fire.domain.lights.light_emitters = True
    bake(sphere_domain)
    assert set(sphere_domain.fire.domain.light_linking_collection.objects) == {sphere_domain}


def test_a_dying_fire_goes_dark(empty_scene, cache_dir, openvdb):
    sphere = add_sphere()
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=16, frames=(1, 36))
    sphere.fire.emitter.burn_duration = 0.1  # burns for 0.1 s, then the flames die out
    bake(domain)
    assert total_density(openvdb, frame_path(domain, 3)) > 0
    assert total_density(openvdb, frame_path(domain, 36)) == 0
    empty_scene.frame_set(36)
    assert sum(ob.data.energy for ob in light_rig.light_collection(domain).objects) == 0.0


def _bake_files(folder):
    """The folder's files but this Blender's lease (bake/ownership.py: held until the file is closed)."""
    return sorted(name for name in os.listdir(folder) if not bake_folder.LEASE_PATTERN.match(name))


def test_free_bake_removes_only_that_domains_files_and_keys(empty_scene, cache_dir):
    left = quick_fire(add_sphere(location=(-3, 0, 0)), cache_dir=cache_dir, resolution=16, frames=(1, 2))
    right = quick_fire(add_sphere(location=(3, 0, 0)), cache_dir=cache_dir, resolution=16, frames=(1, 2))
    bake(left)
    bake(right)
    stranger = cache_dir / "notes.txt"
    stranger.write_text("not a bake file")
    left_folder = paths.absolute_path(left.fire.domain.bake_directory)
    right_folder = paths.absolute_path(right.fire.domain.bake_directory)
    assert left_folder != right_folder

    right_files = _bake_files(right_folder)
    assert bpy.ops.fire.free_bake(domain=left.name) == {"FINISHED"}
    assert os.path.isdir(left_folder)  # Undo could show it again: it goes when the file is closed
    assert _bake_files(right_folder) == right_files  # untouched
    assert os.path.isfile(bake_folder.frame_file(right_folder, 2)) and stranger.exists()
    assert left.data.filepath == "" and not left.fire.domain.has_bake and right.fire.domain.has_bake
    empty_scene.frame_set(2)
    assert all(ob.data.energy == 0 for ob in light_rig.light_collection(left).objects)
    assert any(ob.data.energy > 0 for ob in light_rig.light_collection(right).objects)
    left_light = light_rig.light_collection(left).objects[0]
    empty_scene.frame_set(1)
    assert left_light.data.energy == 0 and left_light.animation_data.action is not None
    bpy.ops.wm.read_homefile(use_empty=True)
    assert not os.path.exists(left_folder)
    assert _bake_files(right_folder) == right_files and stranger.exists()


def _run_steps_until(session, frames):
    while session.frames_done < frames:
        session.gather(time_budget=0.0)  # one step at a time, as the modal timer does
        session.job.wait(0.01)
        assert session.job.error is None


def test_cancel_mid_bake_keeps_every_finished_frame(empty_scene, cache_dir, openvdb):
    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 40))
    empty_scene.frame_set(7)
    session = BakeSession.start(bpy.context, domain)
    _run_steps_until(session, 3)
    session.cancel()
    outcome = session.finish()
    assert outcome.cancelled and outcome.problem is None
    first, last = outcome.frames
    assert first == 1 and 3 <= last < 40
    assert empty_scene.frame_current == 7 and bake_state.current() is None
    for frame in range(1, last + 1):  # every finished frame is whole and readable
        assert read_grid(openvdb, frame_path(domain, frame))[0] is not None
    assert not os.path.exists(frame_path(domain, last + 1))
    assert (domain.data.frame_start, domain.data.frame_duration) == (1, last)
    assert len(evaluated_grids(domain, last)) > 0 and len(evaluated_grids(domain, last + 1)) == 0
    assert bake(domain) == {"FINISHED"}  # and the next bake starts normally


def test_baking_while_baking_is_refused(empty_scene, cache_dir):
    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 30))
    session = BakeSession.start(bpy.context, domain)
    try:
        with pytest.raises(RuntimeError, match="A fire bake is already running"):
            bake(domain)
        with pytest.raises(FireProblem, match="already running"):
            BakeSession.start(bpy.context, domain)
        with pytest.raises(RuntimeError, match="poll"):  # Free is greyed out while the domain bakes
            bpy.ops.fire.free_bake(domain=domain.name)
        assert _bake_folders(cache_dir) == ["Fire"] or len(os.listdir(cache_dir)) == 1
    finally:
        session.cancel()
        session.finish()


def test_a_failing_bake_keeps_the_frames_before_the_failure(empty_scene, cache_dir, openvdb):
    sphere = add_sphere()
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=16, frames=(1, 8))
    glimmers = domain.fire.domain.glimmers
    glimmers.length_min = 4
    glimmers.keyframe_insert("length_min", frame=4)
    glimmers.length_min = 12  # above the maximum (8) from frame 5 on: the engine refuses it
    glimmers.keyframe_insert("length_min", frame=5)
    with pytest.raises(RuntimeError, match="stopped at frame 5.*Frames 1–4 are kept"):
        bake(domain)
    for frame in range(1, 5):
        assert read_grid(openvdb, frame_path(domain, frame))[0] is not None
    assert (domain.data.frame_start, domain.data.frame_duration) == (1, 4)


def test_a_rotated_domain_shows_the_fire_where_it_burns(empty_scene, cache_dir, openvdb):
    from tests.support.blender_scenes import world_density

    sphere = add_sphere(location=(0.4, -0.3, 0.0))
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=32, frames=(1, 3))
    domain.scale.x = domain.scale.y = 1.5  # a square footprint
    bake(domain)
    upright = world_density(openvdb, frame_path(domain, 3), domain)
    # The turned domain's grid turns with it (its voxels sit elsewhere in the world), but the same fire must come
    # back at the same world place, with the same density in all.
    domain.rotation_euler = (0.0, 0.0, np.pi / 2)
    domain.name = "Turned"  # and the light collection follows a renamed domain
    bake(domain)
    turned = world_density(openvdb, frame_path(domain, 3), domain)
    assert light_rig.light_collection(domain).name == "Fire Lights"
    voxel = max(domain.dimensions) / domain.fire.domain.resolution
    centroids = [(points * values[:, None]).sum(axis=0) / values.sum() for points, values in (upright, turned)]
    assert np.linalg.norm(centroids[0] - centroids[1]) < 0.5 * voxel
    assert turned[1].sum() == pytest.approx(upright[1].sum(), rel=0.02)


def test_a_write_failure_mid_bake_keeps_the_frames_written_before(empty_scene, cache_dir, openvdb, monkeypatch):
    from blender_fire_addon.bake import vdb_io

    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 6))
    real_write = vdb_io.write_frame

    def disk_full_at_frame_4(path, volume, metadata=None, object_matrix=None, **kwargs):
        if metadata["frame"] == 4:
            raise OSError(28, "No space left on device")
        return real_write(path, volume, metadata, object_matrix, **kwargs)

    monkeypatch.setattr(vdb_io, "write_frame", disk_full_at_frame_4)
    with pytest.raises(
        RuntimeError,
        match="stopped at frame 4: cannot write to the cache folder "
        r"\(No space left on device\)\. Frames 1–3 are kept",
    ):
        bake(domain)
    for frame in (1, 2, 3):
        assert read_grid(openvdb, frame_path(domain, frame))[0] is not None
    assert not os.path.exists(frame_path(domain, 4))
    assert (domain.data.frame_start, domain.data.frame_duration) == (1, 3)
    assert bake_state.current() is None


def test_deleting_an_emitter_mid_bake_stops_it_and_keeps_the_frames(empty_scene, cache_dir, openvdb):
    sphere = add_sphere()
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=16, frames=(1, 40))
    session = BakeSession.start(bpy.context, domain)
    _run_steps_until(session, 2)
    bpy.data.objects.remove(sphere)
    while not session.done:
        session.gather(time_budget=0.0)
        session.job.wait(0.01)
    outcome = session.finish()
    assert "was deleted or undone while baking" in outcome.problem
    assert outcome.frames[0] == 1 and outcome.frames[1] >= 2
    for frame in range(1, outcome.frames[1] + 1):
        assert read_grid(openvdb, frame_path(domain, frame))[0] is not None


def test_deleting_the_domain_mid_bake_ends_the_bake_cleanly(empty_scene, cache_dir):
    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 40))
    empty_scene.frame_set(5)
    session = BakeSession.start(bpy.context, domain)
    _run_steps_until(session, 1)
    bpy.data.objects.remove(domain)
    while not session.done:
        session.gather(time_budget=0.0)
        session.job.wait(0.01)
    outcome = session.finish()
    assert outcome.problem and bake_state.current() is None
    assert bpy.context.scene.frame_current == 5


def test_a_threaded_bake_and_an_inline_bake_write_the_same_frames(sphere_domain, openvdb):
    bake(sphere_domain)  # the operator, headless: the engine runs on the calling thread
    inline = [read_grid(openvdb, frame_path(sphere_domain, f))[0] for f in range(1, 5)]
    session = BakeSession.start(bpy.context, sphere_domain, threaded=True)  # as the modal bake does
    outcome = session.run()
    assert outcome.complete and outcome.frames == (1, 4)
    threaded = [read_grid(openvdb, frame_path(sphere_domain, f))[0] for f in range(1, 5)]
    assert all(np.array_equal(a, b) for a, b in zip(inline, threaded))


def test_a_bake_says_when_its_glimmers_meet_max_glimmers(empty_scene, cache_dir, capfd):
    """A fire whose rates ask more glimmers than Max Glimmers leaves room for is thinner than asked: the bake's
    report says so, and in how many frames (a fire within the cap says nothing)."""
    sphere = add_sphere(radius=0.3)
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=16, frames=(1, 6))
    capfd.readouterr()
    assert bake(domain) == {"FINISHED"}
    assert "Max Glimmers" not in capfd.readouterr().out
    domain.fire.domain.max_glimmers = 20
    assert bake(domain) == {"FINISHED"}
    out = capfd.readouterr().out
    assert re.search(r"Warning: Fire baked: frames 1–6; .*the glimmers met Max Glimmers in \d of 6 frames", out), out


def test_a_bake_says_when_the_flames_reach_the_side_of_the_box(empty_scene, cache_dir, capfd):
    """Quick Fire's box holds its flames; blown by a gale they leave it at +X, and the bake's report says where
    and how often (its frames are written all the same)."""
    sphere = add_sphere(radius=0.3)
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=24, frames=(1, 12))
    capfd.readouterr()
    assert bake(domain) == {"FINISHED"}
    assert "reach the side" not in capfd.readouterr().out
    domain.fire.domain.field.wind = (3.0, 0.0, 0.0)
    assert bake(domain) == {"FINISHED"}
    out = capfd.readouterr().out
    assert re.search(
        r"Warning: Fire baked: frames 1–12; the flames reach the side of the fire's box \(\+X in "
        r"\d+ of 12 frames, from frame \d+\): they are cut off there",
        out,
    ), out
