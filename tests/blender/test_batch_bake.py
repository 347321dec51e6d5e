"""Headless batch bakes through their real entry points: the ``fire_bake`` command's handler with its argv
(as ``blender -c fire_bake ...`` calls it), and ``bpy.ops.fire.bake()`` on a saved .blend in a separate
Python (as ``blender -b file.blend --python-expr ...`` runs it). Parts of a bake (``--frames``) must write
exactly the files a full bake writes for those frames."""

import os
import pathlib
import subprocess
import sys

import bpy
import pytest

from blender_fire_addon.bake import cli
from blender_fire_addon.bake import folder as bake_folder
from tests.support.blender_scenes import add_sphere, quick_fire, same_npz, vdb_contents

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _animated_scene(cache_dir, frames=(1, 8), name="Fire"):
    """A sphere that moves, in a wind that changes: a replayed part that read the scene at the wrong times
    would not match the full bake."""
    sphere = add_sphere()
    sphere.location = (0.0, 0.0, 0.0)
    sphere.keyframe_insert("location", frame=1)
    sphere.location = (0.6, 0.0, 0.2)
    sphere.keyframe_insert("location", frame=8)
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=20, frames=frames)
    domain.name = name
    field = domain.fire.domain.field
    field.wind = (0.0, 0.0, 0.0)
    field.keyframe_insert("wind", frame=1)
    field.wind = (1.5, 0.0, 0.0)
    field.keyframe_insert("wind", frame=8)
    domain.fire.domain.state_files = "EVERY_FRAME"  # the parts' states are compared with the full bake's
    return domain


def _save(tmp_path, name="shot.blend"):
    path = tmp_path / name
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


def _run(capsys, *argv):
    """The command's exit code and what it printed (stdout, stderr)."""
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _frames_in(folder):
    return sorted(int(p.stem.split("_")[1]) for p in pathlib.Path(folder).glob("fire_*.vdb"))


# ------------------------------------------------------------------------------------------ the command
def test_help_and_usage_errors_say_what_to_do(empty_scene, cache_dir, tmp_path, capsys):
    code, out, _ = _run(capsys, "--help")
    assert code == 0 and "usage: blender -c fire_bake" in out and "--frames FIRST-LAST" in out

    code, _, err = _run(capsys)
    assert code == 2 and "usage:" in err and "required: FILE.blend" in err
    code, _, err = _run(capsys, tmp_path / "missing.blend")
    assert code == 2 and "there is no file" in err

    _animated_scene(cache_dir)
    blend = _save(tmp_path)
    for argv, message in (
        (["--domain", "Smoke"], 'no fire domain named \'Smoke\' in the scene "Scene" (its domains: "Fire")'),
        (["--frames", "x"], '"x" is not a frame range'),
        (["--frames", "9-3"], "ends before it starts"),
        (["--frames", "0-8"], 'starts before "Fire"\'s first frame (1), where its simulation starts'),
        (["--frames", "4-8"], 'is a part of "Fire"\'s bake (it starts at frame 1): give --output DIR'),
        (["--load"], "--load needs --output DIR"),
        (["--output", tmp_path / "o", "--load"], "--load needs --save"),
        (["--bogus"], "unrecognized arguments: --bogus"),
    ):
        code, _, err = _run(capsys, blend, *argv)
        assert code == 2, argv
        assert message in err, (argv, err)


def test_the_command_bakes_every_domain_and_saves_only_when_asked(empty_scene, cache_dir, tmp_path, capsys):
    _animated_scene(cache_dir)
    blend = _save(tmp_path)
    before = blend.read_bytes()
    code, _, err = _run(capsys, blend)
    assert code == 0, err
    assert '"Fire": frame 8 written (8 of 8' in err and '"Fire": done, frames 1–8' in err
    assert blend.read_bytes() == before  # not saved without --save
    first_bake = pathlib.Path(cache_dir) / "bake_0001"
    assert _frames_in(first_bake) == list(range(1, 9))

    code, _, err = _run(capsys, blend, "--domain", "Fire", "--save")
    assert code == 0, err
    assert first_bake.is_dir()  # a command-line bake never deletes the earlier bake the file may still show
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    settings = bpy.data.objects["Fire"].fire.domain
    assert os.path.basename(os.path.normpath(bpy.path.abspath(settings.bake_directory))) == "bake_0002"
    assert (settings.baked_frame_start, settings.baked_frame_end) == (1, 8)


def test_the_command_warns_of_an_emitter_that_leaves_the_box(empty_scene, cache_dir, tmp_path, capsys):
    sphere = add_sphere(radius=0.3)
    domain = quick_fire(sphere, cache_dir=cache_dir, resolution=16, frames=(1, 6))
    domain.name = "Fire"
    for frame, x in ((1, 0.0), (6, 3.0)):  # keyframed after Quick Fire made its box: it leaves it
        sphere.location.x = x
        sphere.keyframe_insert("location", index=0, frame=frame)
    name = sphere.name
    code, _, err = _run(capsys, _save(tmp_path))  # opens the saved file: ``sphere`` is gone
    assert code == 0, err
    assert f'warning: "Fire": "{name}" leaves the fire\'s box at frame' in err, err


def test_a_failed_bake_exits_non_zero_with_its_reason_and_leaves_the_file(empty_scene, cache_dir, tmp_path, capsys):
    _animated_scene(cache_dir)
    bpy.data.objects["Icosphere"].fire.role = "NONE"  # the domain has nothing to burn
    blend = _save(tmp_path)
    before = blend.read_bytes()
    code, _, err = _run(capsys, blend, "--save")
    assert code == 1
    assert 'error: "Fire": The domain "Fire" has no emitters' in err
    assert "not saved" in err and blend.read_bytes() == before


def test_parts_of_a_bake_write_exactly_the_full_bakes_frames(empty_scene, cache_dir, tmp_path, capsys, openvdb):
    _animated_scene(cache_dir)
    blend = _save(tmp_path)
    full, parts = tmp_path / "full", tmp_path / "parts"
    assert _run(capsys, blend, "--output", full)[0] == 0

    # The later part first: nothing to resume from, so it replays frames 1-4 without writing them.
    code, _, err = _run(capsys, blend, "--frames", "5-6", "--output", parts)
    assert code == 0, err
    assert "simulating frames 1–4 first (not written)" in err
    assert _frames_in(parts) == [5, 6]  # only the frames asked for
    assert _run(capsys, blend, "--frames", "1-4", "--output", parts)[0] == 0
    # This part starts where a written frame's saved state is: it resumes from it.
    code, _, err = _run(capsys, blend, "--frames", "7-8", "--output", parts)
    assert code == 0 and "resuming from the saved state of frame 6" in err

    assert _frames_in(parts) == list(range(1, 9))
    for frame in range(1, 9):
        assert vdb_contents(openvdb, bake_folder.frame_file(parts, frame)) == vdb_contents(
            openvdb, bake_folder.frame_file(full, frame)
        ), frame
        for name in (bake_folder.lights_file, bake_folder.state_file):
            assert same_npz(name(parts, frame), name(full, frame)), (frame, name.__name__)


def test_a_part_of_another_bake_is_refused_from_a_folder(empty_scene, cache_dir, tmp_path, capsys):
    _animated_scene(cache_dir)
    blend = _save(tmp_path)
    out = tmp_path / "out"
    assert _run(capsys, blend, "--frames", "1-4", "--output", out)[0] == 0
    bpy.data.objects["Fire"].fire.domain.seed = 7  # a changed bake
    bpy.ops.wm.save_mainfile()
    code, _, err = _run(capsys, blend, "--frames", "5-8", "--output", out)
    assert code == 1 and "baked from another scene or other settings: write a changed bake into a new folder" in err
    assert _frames_in(out) == [1, 2, 3, 4]


def test_load_shows_a_farm_bakes_frames_and_saves_the_file(empty_scene, cache_dir, tmp_path, capsys):
    _animated_scene(cache_dir)
    blend = _save(tmp_path)
    out = tmp_path / "farm"
    for part in ("1-3", "4-8"):
        assert _run(capsys, blend, "--domain", "Fire", "--frames", part, "--output", out)[0] == 0
    code, _, err = _run(capsys, blend, "--domain", "Fire", "--output", out, "--load", "--save")
    assert code == 0 and '"Fire": shows frames 1–8' in err, err
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    domain = bpy.data.objects["Fire"]
    assert (domain.fire.domain.baked_frame_start, domain.fire.domain.baked_frame_end) == (1, 8)
    scene = bpy.context.scene
    scene.frame_set(6)
    grids = domain.evaluated_get(bpy.context.evaluated_depsgraph_get()).data.grids
    assert os.path.samefile(grids.frame_filepath, bake_folder.frame_file(out, 6))
    lights = domain.fire.domain.light_collection.objects
    assert sum(light.data.energy for light in lights) > 0  # keyframed from the parts' light tables


def test_the_command_is_registered_with_the_add_on(addon):
    assert cli._handles  # one handle, given back on unregister
    addon.unregister()
    try:
        assert not cli._handles
    finally:
        addon.register()


# ------------------------------------------------------------------------------------------ python-expr
def test_bpy_ops_fire_bake_in_a_headless_blender_bakes_every_domain_of_the_file(empty_scene, cache_dir, tmp_path):
    _animated_scene(cache_dir, name="Fire")
    other = quick_fire(add_sphere(location=(3.0, 0.0, 0.0)), cache_dir=cache_dir, resolution=16, frames=(1, 3))
    other.name = "Fire Two"
    blend = _save(tmp_path)
    # The same Python as this test's, opening the file and calling the operator as
    #   blender -b shot.blend --python-expr "import bpy; bpy.ops.fire.bake(); bpy.ops.wm.save_mainfile()"
    # does (the bpy module cannot take Blender's command line; the extension is enabled by hand).
    code = (
        f"import os, sys; sys.path.insert(0, {str(ROOT)!r})\n"
        "import bpy, blender_fire_addon\n"
        "blender_fire_addon.register()\n"
        f"bpy.ops.wm.open_mainfile(filepath={str(blend)!r})\n"
        "bpy.ops.fire.bake()\n"
        "bpy.ops.wm.save_mainfile()\n"
        "blender_fire_addon.unregister()\n"
        "os._exit(0)\n"
    )
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    result = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert '"Fire" baked: frames 1–8' in result.stdout and '"Fire Two" baked: frames 1–3' in result.stdout
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    for name, last in (("Fire", 8), ("Fire Two", 3)):
        settings = bpy.data.objects[name].fire.domain
        assert (settings.baked_frame_start, settings.baked_frame_end) == (1, last)


def test_a_headless_batch_bakes_the_other_domains_when_one_fails(empty_scene, cache_dir):
    good = quick_fire(add_sphere(), cache_dir=cache_dir, resolution=16, frames=(1, 3))
    bad = quick_fire(add_sphere(location=(3.0, 0.0, 0.0)), cache_dir=cache_dir, resolution=16, frames=(1, 3))
    bad.fire.domain.glimmers.length_min = 20  # above its maximum: refused before anything is written
    with pytest.raises(RuntimeError, match="Chain Length Min .* is larger than its maximum"):
        bpy.ops.fire.bake()
    assert good.fire.domain.has_bake and not bad.fire.domain.has_bake


def test_load_baked_frames_in_blender_shows_a_folder_and_refuses_another_domains(
    empty_scene, cache_dir, tmp_path, capsys
):
    domain = _animated_scene(cache_dir)
    blend = _save(tmp_path)
    out = tmp_path / "farm"
    assert _run(capsys, blend, "--frames", "1-5", "--output", out)[0] == 0
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    domain = bpy.data.objects["Fire"]
    assert bpy.ops.fire.load_bake(directory=str(out), domain="Fire") == {"FINISHED"}
    assert (domain.fire.domain.baked_frame_start, domain.fire.domain.baked_frame_end) == (1, 5)
    other = quick_fire(add_sphere(location=(3.0, 0.0, 0.0)), cache_dir=cache_dir, resolution=16, frames=(1, 3))
    with pytest.raises(RuntimeError, match=f'holds the bake of the domain "Fire", not of "{other.name}"'):
        bpy.ops.fire.load_bake(directory=str(out), domain=other.name)
    with pytest.raises(RuntimeError, match="is not a Glimmer Fire bake folder"):
        bpy.ops.fire.load_bake(directory=str(tmp_path), domain="Fire")
