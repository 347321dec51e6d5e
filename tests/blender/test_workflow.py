"""The workflow of a physics tool (issue 14): where the fire's tools are in Blender's menus, baking an unsaved
file, Resume, the bake marked outdated when the scene changes, Free greyed out, frames shown while baking,
the bake's size in the panel, and labels through Blender's translation."""

import os

import bpy
import numpy as np
import pytest

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake import vdb_io
from blender_fire_addon.bake.session import BakeSession
from blender_fire_addon.bake.shown import can_resume
from blender_fire_addon.scene import paths, words
from blender_fire_addon.scene.bake_digest import bake_digest
from tests.support.blender_scenes import (
    add_sphere,
    bake,
    cancel_after,
    evaluated_grids,
    frame_path,
    quick_fire,
    select_only,
)
from tests.support.panel_drawing import draw_all
from tests.support.recording_layout import RecordingLayout


def _menu_entries(menu_name):
    """What our entries draw into one of Blender's menus (its appended draw functions, run on a recorder)."""
    record = {}
    menu = getattr(bpy.types, menu_name)
    for draw in menu._dyn_ui_initialize():
        if getattr(draw, "__module__", "").startswith("blender_fire_addon"):
            draw(type("Menu", (), {"layout": RecordingLayout(record)})(), bpy.context)
    return record


def _draw_menu(menu_class):
    record = {}
    menu_class.draw(type("Menu", (), {"layout": RecordingLayout(record)})(), bpy.context)
    return record


# --------------------------------------------------------------------------------------------- menus
def test_quick_fire_sits_in_quick_effects_and_the_tools_in_menus_f3_searches(addon):
    assert _menu_entries("VIEW3D_MT_object_quick_effects")["operators"] == ["fire.quick_fire"]
    assert _menu_entries("VIEW3D_MT_add")["menus"] == ["FIRE_MT_add_preset_fire"]
    assert _menu_entries("VIEW3D_MT_object")["menus"] == ["FIRE_MT_object_fire"]

    add = _draw_menu(bpy.types.FIRE_MT_add_preset_fire)
    kinds = [props.kind for idname, _, props in add["operator_calls"] if idname == "fire.add_flow_primitive"]
    assert kinds == ["SOURCE", "SINK", "VORTEX"] and "fire.add_preset_fire" in add["operators"]
    texts = {kwargs.get("text") for _, kwargs, _ in add["operator_calls"]}
    assert {"Fire Source", "Fire Sink", "Fire Vortex", "Campfire"} <= texts

    tools = _draw_menu(bpy.types.FIRE_MT_object_fire)["operators"]
    assert {"fire.quick_fire", "fire.bake", "fire.resume_bake", "fire.free_bake", "fire.load_bake"} <= set(tools)


def test_operators_have_labels_and_descriptions_for_search(addon):
    for name in ("quick_fire", "bake", "resume_bake", "free_bake", "load_bake", "add_flow_primitive"):
        rna = getattr(bpy.ops.fire, name).get_rna_type()
        assert rna.name and "Fire" in rna.name, name
        assert len(rna.description) > 30, name
    from blender_fire_addon.operators.add_flow_primitive import FIRE_OT_add_flow_primitive

    descriptions = {
        kind: FIRE_OT_add_flow_primitive.description(bpy.context, type("P", (), {"kind": kind})())
        for kind in ("SOURCE", "SINK", "VORTEX")
    }
    assert "outwards" in descriptions["SOURCE"] and "in" in descriptions["SINK"] and "Z" in descriptions["VORTEX"]


# --------------------------------------------------------------------------------------------- unsaved files
def test_an_unsaved_file_bakes_into_a_temporary_folder_that_moves_beside_it_on_save(empty_scene, tmp_path):
    sphere = add_sphere()
    select_only(sphere)
    bpy.ops.fire.quick_fire()
    domain = bpy.context.active_object
    settings = domain.fire.domain
    settings.resolution, settings.use_scene_frame_range = 16, False
    settings.frame_start, settings.frame_end = 1, 3
    assert settings.cache_directory.startswith("//") and not bpy.data.filepath

    assert bake(domain) == {"FINISHED"}
    temporary = paths.absolute_path(settings.bake_directory)
    assert paths.is_temporary(temporary) and os.path.isfile(bake_folder.frame_file(temporary, 3))
    assert temporary.startswith(os.path.normpath(bpy.app.tempdir))  # Blender removes it when it quits
    labels = draw_all(domain)["labels"]
    assert any("In a temporary folder until the file is saved" in text for text in labels)

    blend = tmp_path / "shot" / "fire.blend"
    blend.parent.mkdir()
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))  # save_pre moves the bake before the file is written
    moved = tmp_path / "shot" / "fire_cache" / "Fire" / "bake_0001"
    # The lease: this Blender made the bake and may still save a file showing it (bake/ownership.py).
    assert sorted(n for n in os.listdir(moved) if not bake_folder.LEASE_PATTERN.match(n)) == [
        "bake.json",
        "fire_0001.vdb",
        "fire_0002.vdb",
        "fire_0003.vdb",
        "lights_0001.npz",
        "lights_0002.npz",
        "lights_0003.npz",
        "state_0003.npz",
    ]
    assert not os.path.exists(temporary)
    assert settings.bake_directory.startswith("//") and domain.data.filepath.startswith("//")
    assert bake_folder.read_marker(str(moved))["domain"] == "Fire"

    bpy.ops.wm.open_mainfile(filepath=str(blend))  # the saved file points at the moved frames
    domain = bpy.data.objects["Fire"]
    grids = evaluated_grids(domain, 2)
    assert (
        grids.is_loaded
        and grids.error_message == ""
        and os.path.samefile(grids.frame_filepath, moved / "fire_0002.vdb")
    )


def test_a_bake_in_a_saved_file_is_not_moved_by_a_save(empty_scene, tmp_path):
    blend = tmp_path / "a.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    domain = quick_fire(add_sphere(), cache_dir=tmp_path / "cache", resolution=16, frames=(1, 2))
    bake(domain)
    before = domain.fire.domain.bake_directory
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "b.blend"))
    assert domain.fire.domain.bake_directory == before and os.path.isdir(paths.absolute_path(before))


# --------------------------------------------------------------------------------------------- after a bake


def _vdb_arrays(openvdb, path):
    frame = vdb_io.read_frame(path)
    return {name: (grid.origin.tolist(), grid.values) for name, grid in frame.grids.items()}


def test_resume_continues_a_cancelled_bake_and_gives_the_full_bakes_frames(empty_scene, cache_dir, openvdb):
    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 12), seed=3)
    assert not bpy.ops.fire.resume_bake.poll()  # nothing baked yet
    outcome = cancel_after(domain, 3)
    first, last = outcome.frames
    assert outcome.cancelled and last < 12
    folder = paths.absolute_path(domain.fire.domain.bake_directory)
    assert [f for f in range(1, last + 1) if os.path.isfile(bake_folder.state_file(folder, f))] == [last]
    assert can_resume(bpy.context.scene, domain) and bpy.ops.fire.resume_bake.poll()
    assert any(call[0] == "fire.resume_bake" for call in draw_all(domain)["operator_calls"])

    assert bpy.ops.fire.resume_bake(domain=domain.name) == {"FINISHED"}
    settings = domain.fire.domain
    assert paths.absolute_path(settings.bake_directory) == folder  # the same folder, continued
    assert (settings.baked_frame_start, settings.baked_frame_end) == (1, 12)
    assert (domain.data.frame_start, domain.data.frame_duration) == (1, 12)
    assert [f for f in range(1, 13) if os.path.isfile(bake_folder.state_file(folder, f))] == [12]
    assert not can_resume(bpy.context.scene, domain) and not bpy.ops.fire.resume_bake.poll()
    resumed = {f: _vdb_arrays(openvdb, bake_folder.frame_file(folder, f)) for f in (last, last + 1, 12)}

    assert bake(domain) == {"FINISHED"}  # the same bake in one go
    full = paths.absolute_path(settings.bake_directory)
    for frame, arrays in resumed.items():
        again = _vdb_arrays(openvdb, bake_folder.frame_file(full, frame))
        assert arrays.keys() == again.keys()
        for name in arrays:
            assert arrays[name][0] == again[name][0]
            np.testing.assert_array_equal(arrays[name][1], again[name][1])


def test_resume_refuses_a_changed_scene(empty_scene, cache_dir):
    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 12))
    cancel_after(domain, 2)
    domain.fire.domain.field.buoyancy *= 2
    with pytest.raises(RuntimeError, match="has changed since its bake: Resume would join two different fires"):
        bpy.ops.fire.resume_bake(domain=domain.name)


def test_edits_mark_the_bake_outdated_but_scrubbing_and_keyframes_do_not(empty_scene, cache_dir):
    sphere = add_sphere()
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=16, frames=(1, 4))
    field = domain.fire.domain.field
    field.noise_amplitude = 0.5
    field.keyframe_insert("noise_amplitude", frame=1)
    field.noise_amplitude = 2.0
    field.keyframe_insert("noise_amplitude", frame=4)
    bake(domain)
    scene = bpy.context.scene

    def outdated():
        return any(text.startswith("Outdated") for text in draw_all(domain)["labels"])

    assert domain.fire.domain.baked_digest == bake_digest(scene, domain) and not outdated()
    for frame in (1, 3, 4):  # the animated value changes as the frame does: the bake is not outdated by it
        scene.frame_set(frame)
        assert not outdated()
    domain.fire.domain.cache_directory = str(cache_dir / "elsewhere")  # not what the frames are made of
    domain.fire.domain.preview.show_flow = True
    assert not outdated()

    emitter, buoyancy = sphere.fire.emitter, field.buoyancy
    rate = emitter.glimmer_rate
    for edit, undo in (
        (lambda: setattr(field, "buoyancy", buoyancy + 1), lambda: setattr(field, "buoyancy", buoyancy)),
        (lambda: setattr(emitter, "glimmer_rate", 2 * rate), lambda: setattr(emitter, "glimmer_rate", rate)),
        (lambda: setattr(sphere, "location", (0.5, 0, 0)), lambda: setattr(sphere, "location", (0, 0, 0))),
        (lambda: sphere.data.vertices[0].co.__setitem__(2, 2.0), None),
    ):
        edit()
        assert outdated()
        if undo is not None:
            undo()
            assert not outdated()
    assert not any(call[0] == "fire.resume_bake" for call in draw_all(domain).get("operator_calls", []))


def test_free_is_greyed_out_when_nothing_is_baked(empty_scene, cache_dir):
    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 2))
    assert not bpy.ops.fire.free_bake.poll()
    bake(domain)
    assert bpy.ops.fire.free_bake.poll()
    assert bpy.ops.fire.free_bake() == {"FINISHED"}
    assert not bpy.ops.fire.free_bake.poll()


def test_the_volume_plays_the_frames_finished_while_baking(empty_scene, cache_dir):
    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 30))
    scene = bpy.context.scene
    scene.frame_set(20)
    session = BakeSession.start(bpy.context, domain)
    try:
        seen = []
        while len(seen) < 3:
            session.gather(time_budget=0.0)
            session.job.wait(0.01)
            session.show_progress()  # what the modal bake does on each timer tick
            shown = scene.frame_current  # the worker may finish another frame meanwhile: check what was shown
            if session.frames_done and (not seen or seen[-1] != shown):
                assert shown in {o.frame for o in session.job.outputs}  # the scene shows a finished frame
                assert domain.data.frame_duration >= shown and domain.data.frame_start == 1
                grids = evaluated_grids(domain, shown)
                assert grids.is_loaded and grids.error_message == "", grids.error_message
                assert os.path.samefile(grids.frame_filepath, bake_folder.frame_file(session.folder, shown))
                seen.append(shown)
    finally:
        session.cancel()
        session.finish()
    assert scene.frame_current == 20  # restored when the bake ends


def test_the_panel_shows_the_bakes_size_on_disk(empty_scene, cache_dir):
    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 3))
    bake(domain)
    folder = paths.absolute_path(domain.fire.domain.bake_directory)
    size = sum(os.path.getsize(os.path.join(folder, name)) for name in os.listdir(folder))
    labels = draw_all(domain)["labels"]
    shown = [text for text in labels if text.startswith("Baked frames 1–3")]
    assert shown and f"{size / 1e3:.0f} KB on disk" in shown[0]


# --------------------------------------------------------------------------------------------- translation
def test_labels_with_values_go_through_translation_whole(empty_scene, cache_dir, monkeypatch):
    """Each label drawn with translate=False (text with values in it) came out of Blender's translation as one
    whole sentence; a label Blender translates itself holds no value (a name or a number)."""
    translated = []

    def fake_translation(message):
        translated.append(message)
        return f"⟨{message}⟩"

    monkeypatch.setattr(words, "_iface", fake_translation)
    sphere = add_sphere()
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=16, frames=(1, 3))
    domain.name = "Kiln 7"
    bake(domain)
    for obj in (domain, sphere):
        select_only(obj)
        for call in draw_all(obj)["label_calls"]:
            text = call.get("text", "")
            if call.get("translate", True):
                assert "Kiln 7" not in text and not any(c.isdigit() for c in text), text
            else:
                assert text.startswith("⟨") and text.endswith("⟩"), text
    assert "Baked frames {first}–{last}: {size} on disk ({per_frame} a frame)" in translated
    assert 'Domain "{domain}"' in translated


def test_save_copy_of_an_unsaved_file_moves_its_bake_and_keeps_showing_it(empty_scene, tmp_path):
    domain = quick_fire(add_sphere(), cache_dir="//fire_cache/Fire/", resolution=16, frames=(1, 2))
    bake(domain)
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "copy.blend"), copy=True)
    assert not bpy.data.filepath  # the session's file is still unsaved
    moved = tmp_path / "fire_cache" / "Fire" / "bake_0001"
    assert os.path.isfile(moved / "fire_0002.vdb")
    assert os.path.samefile(paths.absolute_path(domain.fire.domain.bake_directory), moved)
    grids = evaluated_grids(domain, 2)
    assert (
        grids.is_loaded
        and grids.error_message == ""
        and os.path.samefile(grids.frame_filepath, moved / "fire_0002.vdb")
    )


def test_a_longer_frame_range_is_not_outdated_and_resume_bakes_the_rest(empty_scene, cache_dir):
    domain = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 3))
    bake(domain)
    settings = domain.fire.domain
    assert not bpy.ops.fire.resume_bake.poll()  # baked to its end
    settings.frame_end = 6
    assert not any(text.startswith("Outdated") for text in draw_all(domain)["labels"])
    assert bpy.ops.fire.resume_bake.poll()
    assert bpy.ops.fire.resume_bake() == {"FINISHED"}
    assert (settings.baked_frame_start, settings.baked_frame_end) == (1, 6)
    assert os.path.isfile(frame_path(domain, 6))
    settings.frame_start = 2  # a later start is another simulation
    assert any(text.startswith("Outdated") for text in draw_all(domain)["labels"])
