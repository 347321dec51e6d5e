"""Messages that confused (issue 28, finding 12): each says what happened, and the case it got wrong works.

The own bake after Undo, ``--load`` on a folder that is no bake, the replay before a farm part far past the
range's start, and the bake counter at its maximum.
"""

import json
import os

import bpy
import pytest

from blender_fire_addon.bake import cli, display
from tests.support.blender_scenes import add_sphere, quick_fire


@pytest.fixture
def domain(empty_scene, cache_dir):
    domain = quick_fire(add_sphere(subdivisions=1), cache_dir=cache_dir, resolution=12, frames=(1, 2))
    domain.name = "Fire"
    bpy.ops.ed.undo_push(message="Quick Fire")
    return domain


def _bake_as_the_interface():
    """A bake as its button runs it: with its own undo step."""
    assert bpy.ops.fire.bake("EXEC_DEFAULT", True, domain="Fire") == {"FINISHED"}
    return os.path.basename(bpy.data.objects["Fire"].fire.domain.bake_directory.rstrip("/\\"))


def test_the_own_bake_loads_after_undo_and_a_rebake(domain, cache_dir):
    assert _bake_as_the_interface() == "bake_0001"
    bpy.ops.ed.undo()  # the domain's properties go back to before the bake: its folder stays
    assert _bake_as_the_interface() == "bake_0002"
    marker = json.loads((cache_dir / "bake_0001" / "bake.json").read_text())
    assert marker["domain_id"] == bpy.data.objects["Fire"].fire.domain.bake_identity  # the same domain's

    folder = str(cache_dir / "bake_0001")
    shown = display.show_bake_folder(bpy.context.scene, bpy.data.objects["Fire"], folder)
    assert (shown.first, shown.last) == (1, 2)


def test_another_domains_bake_of_the_same_name_is_named_as_such(domain, cache_dir):
    assert _bake_as_the_interface() == "bake_0001"
    folder = cache_dir / "bake_0001"
    marker = json.loads((folder / "bake.json").read_text())
    (folder / "bake.json").write_text(json.dumps({**marker, "domain_id": "0123456789abcdef"}))
    with pytest.raises(display.BakeFolderProblem) as refused:
        display.show_bake_folder(bpy.context.scene, bpy.data.objects["Fire"], str(folder))
    assert 'another domain named "Fire"' in str(refused.value)
    assert 'not of "Fire"' not in str(refused.value)


@pytest.fixture(scope="module")
def shot(addon, tmp_path_factory):
    """A saved .blend with the domain "Fire", resolution 12, frames 1–8."""
    base = tmp_path_factory.mktemp("messages")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    domain = quick_fire(add_sphere(subdivisions=1), cache_dir=base / "cache", resolution=12, frames=(1, 8))
    domain.name = "Fire"
    blend = base / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    return blend


def _command(capsys, *argv):
    """The command's exit code and its stderr."""
    code = cli.main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    return code, err


@pytest.mark.parametrize("holds", ["nothing", "other files", "a marker only"])
def test_load_on_a_folder_that_is_no_bake_says_so_as_a_usage_error(shot, tmp_path, capsys, holds):
    folder = tmp_path / "not_a_bake"
    folder.mkdir()
    if holds == "other files":
        (folder / "notes.txt").write_text("the render's notes")
    if holds == "a marker only":  # a farm's folder before its parts wrote a frame
        (folder / "bake.json").write_text(json.dumps({"tool": "glimmer_fire", "domain": "Fire", "frames": [1]}))
    code, err = _command(capsys, shot, "--domain", "Fire", "--output", folder, "--load", "--save")
    assert code == cli.EXIT_USAGE, err
    said = "no bake.json" if holds != "a marker only" else "holds no baked frames"
    assert said in err and "not a" in err and "bake folder" in err, err
    assert "damaged" not in err, err


def test_a_part_past_the_start_says_how_far_its_replay_is(shot, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli, "REPLAY_REPORT_SECONDS", 0.0)  # every replayed frame: a small replay shows each
    code, err = _command(capsys, shot, "--domain", "Fire", "--frames", "6-6", "--output", tmp_path / "part")
    assert code == cli.EXIT_DONE, err
    lines = [line for line in err.splitlines() if "simulated frame" in line]
    assert lines == [
        f'fire_bake: "Fire": simulated frame {f} of 1–5 first (not written, {f / 5:.0%})' for f in range(1, 6)
    ]
    assert err.index("simulated frame 5") < err.index("frame 6 written")


def test_the_modal_bakes_progress_says_it_replays(shot, tmp_path):
    from blender_fire_addon.bake.session import BakeSession

    bpy.ops.wm.open_mainfile(filepath=str(shot))
    domain = bpy.data.objects["Fire"]
    session = BakeSession.start(bpy.context, domain, threaded=False, frames=(6, 6), output=str(tmp_path / "part"))
    assert session.progress_text() == 'Baking fire "Fire": simulating frame 1 of 1–5 first, not written (0%)'
    assert session.status_text().endswith("not written (0%) — Esc to cancel")
    for _ in range(3 * domain.fire.domain.steps_per_frame):  # three frames replayed, a step at a time
        session.gather(time_budget=0.0)
    assert "simulating frame 4 of 1–5 first" in session.progress_text()
    outcome = session.run()
    assert outcome.complete
    assert session.progress_text().startswith('Baking fire "Fire": frame 1 of 1')


def test_bakes_after_the_bake_counters_largest_number_start_the_numbering_again(domain, cache_dir, capsys):
    domain.fire.domain.last_bake_number = 2**31 - 1  # the largest Blender's property holds
    assert bpy.ops.fire.bake(domain="Fire") == {"FINISHED"}
    assert "numbering starts again" in capsys.readouterr().out
    assert domain.fire.domain.last_bake_number == 1
    assert bpy.ops.fire.bake(domain="Fire") == {"FINISHED"}
    assert domain.fire.domain.last_bake_number == 2
    assert sorted(p.name for p in cache_dir.iterdir()) == ["bake_0001", "bake_0002"]


def test_a_command_bake_at_the_bake_counters_largest_number_takes_the_lowest_free_one(tmp_path, capsys, addon):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    domain = quick_fire(add_sphere(subdivisions=1), cache_dir=tmp_path / "cache", resolution=12, frames=(1, 1))
    domain.name = "Fire"
    domain.fire.domain.last_bake_number = 2**31 - 1
    blend = tmp_path / "counter.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    (tmp_path / "cache" / "bake_0001").mkdir(parents=True)  # a folder of another bake
    code, err = _command(capsys, blend)
    assert code == cli.EXIT_DONE, err
    assert 'numbering starts again at the lowest free number, "bake_0002"' in err, err
    assert (tmp_path / "cache" / "bake_0002" / "fire_0001.vdb").is_file()
