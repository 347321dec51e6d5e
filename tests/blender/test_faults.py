"""Fault injection: the bake under a full disk, read-only folders, every kind of damaged file, processes
writing into one folder at once, and signals. Every test asserts the same three things: each finished frame
is readable and value-identical to a clean bake's; the message says what happened in one clear line (never
a traceback); the exit code is the documented one (0 done, 1 failed / cancelled / damaged, 2 usage, 130 a
second Ctrl+C).

Processes run ``tests/support/fire_bake_process.py`` (the command's handler in a separate bpy Python). The
full disk is a tiny tmpfs where the machine allows mounting one, else a write hook; read-only folders are
read-only bind mounts where root can mount, else permissions, which root then meets too (it gives up its
override of them meanwhile): these tests run as root and as any other user, never skipped.
"""

import json
import os
import pathlib
import queue
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass

import bpy
import numpy as np
import pytest

from blender_fire_addon.bake import cli, vdb_io
from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake import state as bake_state
from blender_fire_addon.bake.interrupt import EXIT_INTERRUPTED
from blender_fire_addon.scene import paths
from tests.support.blender_scenes import add_sphere, quick_fire, same_npz, select_only, vdb_contents
from tests.support.faults import read_only, tiny_filesystem

ROOT = pathlib.Path(__file__).resolve().parents[2]
WORKER = ROOT / "tests" / "support" / "fire_bake_process.py"
LAST = 12  # the clean bake's frames: 1–12 (the domain's own range is 1–6)
NO_SPACE = "No space left on device"


@dataclass
class Shot:
    blend: pathlib.Path
    clean: pathlib.Path  # a clean bake of frames 1–LAST, written by the command
    base: pathlib.Path


@pytest.fixture(scope="module")
def shot(addon, tmp_path_factory):
    """A saved .blend: a sphere that moves through a wind that changes, at resolution 12, frames 1–6."""
    base = tmp_path_factory.mktemp("faults")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sphere = add_sphere(subdivisions=1)
    sphere.keyframe_insert("location", frame=1)
    sphere.location = (0.5, 0.0, 0.2)
    sphere.keyframe_insert("location", frame=12)
    domain = quick_fire(sphere, cache_dir=base / "cache", resolution=12, frames=(1, 6), seed=3)
    domain.name = "Fire"
    domain.fire.domain.state_files = "EVERY_FRAME"  # the checks below compare every frame's state
    field = domain.fire.domain.field
    field.keyframe_insert("wind", frame=1)
    field.wind = (1.5, 0.0, 0.0)
    field.keyframe_insert("wind", frame=12)
    blend = base / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    clean = base / "clean"
    assert cli.main([str(blend), "--frames", f"1-{LAST}", "--output", str(clean)]) == 0
    return Shot(blend, clean, base)


def _command(capsys, *argv):
    """The command's exit code and its stderr."""
    code = cli.main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    return code, err


def _frames_with(folder, kind="fire"):
    return sorted(
        int(p.name.split("_")[1].split(".")[0])
        for p in pathlib.Path(folder).glob(f"{kind}_*.*")
        if bake_folder.FRAME_FILE_PATTERN.match(p.name)
    )


def assert_like_clean(folder, clean, openvdb, *, temporaries_allowed=False) -> list[int]:
    """Every frame file in ``folder`` is whole and identical to the clean bake's; returns the finished frames
    (those with all three files)."""
    folder = pathlib.Path(folder)
    for frame in _frames_with(folder, "fire"):
        assert vdb_contents(openvdb, bake_folder.frame_file(folder, frame)) == vdb_contents(
            openvdb, bake_folder.frame_file(clean, frame)
        ), frame
    for kind, name in (("state", bake_folder.state_file), ("lights", bake_folder.lights_file)):
        for frame in _frames_with(folder, kind):
            assert same_npz(name(folder, frame), name(clean, frame)), (kind, frame)
    if not temporaries_allowed:
        assert [p.name for p in folder.iterdir() if bake_folder.TEMPORARY_PATTERN.match(p.name)] == []
    finished = (
        set(_frames_with(folder, "fire")) & set(_frames_with(folder, "state")) & set(_frames_with(folder, "lights"))
    )
    return sorted(finished)


def _pages(size):
    return -(-size // 4096) * 4096


def _frame_bytes(clean, frame):
    return sum(
        _pages(os.path.getsize(f(clean, frame)))
        for f in (bake_folder.frame_file, bake_folder.state_file, bake_folder.lights_file)
    )


class _WriteBudget:
    """The write hook for machines without a tiny file system: frame files and markers fail with ENOSPC
    once ``frames`` frame files were written."""

    def __init__(self, monkeypatch, frames):
        self.left = frames
        real_vdb, real_json = vdb_io.write_frame, bake_folder._write_json

        def write_frame(*args, **kwargs):
            if self.left <= 0:
                raise OSError(28, NO_SPACE)
            self.left -= 1
            return real_vdb(*args, **kwargs)

        def write_json(*args, **kwargs):
            if self.left <= 0:
                raise OSError(28, NO_SPACE)
            return real_json(*args, **kwargs)

        monkeypatch.setattr(vdb_io, "write_frame", write_frame)
        monkeypatch.setattr(bake_folder, "_write_json", write_json)


# ------------------------------------------------------------------------------------------ a full disk
def test_a_full_disk_stops_the_command_with_the_frames_before_whole(shot, tmp_path, capsys, openvdb, monkeypatch):
    disk = tmp_path / "disk"
    room = 3 * 4096 + _frame_bytes(shot.clean, 1) + _frame_bytes(shot.clean, 2) + _frame_bytes(shot.clean, 3) // 2
    with tiny_filesystem(disk, room) as mounted:
        if not mounted:
            _WriteBudget(monkeypatch, frames=2)
        code, err = _command(capsys, shot.blend, "--frames", "1-6", "--output", disk / "out")
        assert code == 1
        found = re.search(
            r"error: \"Fire\": The bake stopped at frame (\d+): cannot write to the cache folder "
            rf"\({NO_SPACE}\); frames 1–(\d+) are kept",
            err,
        )
        assert found, err
        stopped, kept = int(found.group(1)), int(found.group(2))
        assert stopped == kept + 1 and kept >= 1
        assert assert_like_clean(disk / "out", shot.clean, openvdb) == list(range(1, kept + 1))


def test_a_full_disk_in_blender_keeps_and_shows_the_frames_and_restores_the_frame(shot, tmp_path, openvdb, monkeypatch):
    # Here the marker is updated after the failed frame too (finish): that must not raise either.
    disk = tmp_path / "disk"
    room = 3 * 4096 + _frame_bytes(shot.clean, 1) + _frame_bytes(shot.clean, 2) + _frame_bytes(shot.clean, 3) // 2
    bpy.ops.wm.open_mainfile(filepath=str(shot.blend))
    with tiny_filesystem(disk, room) as mounted:
        if not mounted:
            _WriteBudget(monkeypatch, frames=2)
        domain = bpy.data.objects["Fire"]
        domain.fire.domain.cache_directory = str(disk)
        bpy.context.scene.frame_set(4)
        with pytest.raises(
            RuntimeError,
            match=rf"stopped at frame \d: cannot write to the cache folder "
            rf"\({NO_SPACE}\)\. Frames 1–\d are kept",
        ):
            bpy.ops.fire.bake(domain="Fire")
        assert bpy.context.scene.frame_current == 4 and bake_state.current() is None
        folder = paths.absolute_path(domain.fire.domain.bake_directory)
        kept = assert_like_clean(folder, shot.clean, openvdb)
        assert kept and (domain.fire.domain.baked_frame_start, domain.fire.domain.baked_frame_end) == (1, kept[-1])


def test_a_marker_that_cannot_be_updated_after_a_whole_bake_is_a_warning(shot, openvdb, monkeypatch, tmp_path):
    bpy.ops.wm.open_mainfile(filepath=str(shot.blend))
    bpy.data.objects["Fire"].fire.domain.cache_directory = str(tmp_path / "cache")

    def disk_full(*_args, **_kwargs):
        raise OSError(28, NO_SPACE)

    monkeypatch.setattr(bake_folder, "_write_json", disk_full)
    with pytest.raises(RuntimeError, match="Cannot write into the bake folder"):  # the new folder's marker
        bpy.ops.fire.bake(domain="Fire")
    monkeypatch.undo()
    real = bake_folder._write_json
    calls = []

    def fail_on_update(path, data):
        calls.append(path)
        if "finished_frames" in data:
            raise OSError(28, NO_SPACE)
        return real(path, data)

    monkeypatch.setattr(bake_folder, "_write_json", fail_on_update)
    assert bpy.ops.fire.bake(domain="Fire") == {"FINISHED"}  # a WARNING, not an error: every frame is there
    domain = bpy.data.objects["Fire"]
    folder = paths.absolute_path(domain.fire.domain.bake_directory)
    assert assert_like_clean(folder, shot.clean, openvdb) == list(range(1, 7)) and len(calls) == 2


def test_frames_that_cannot_be_shown_are_a_clear_error_and_the_bake_ends(shot, tmp_path, monkeypatch):
    from blender_fire_addon.content import light_rig

    bpy.ops.wm.open_mainfile(filepath=str(shot.blend))
    bpy.data.objects["Fire"].fire.domain.cache_directory = str(tmp_path / "cache")
    bpy.context.scene.frame_set(2)

    def out_of_memory(*_args, **_kwargs):
        raise MemoryError("keyframes")

    monkeypatch.setattr(light_rig, "keyframe_lights", out_of_memory)
    with pytest.raises(
        RuntimeError,
        match=r"The frames could not be shown on the domain \(MemoryError: keyframes\)"
        r"\. Frames 1–6 are kept",
    ):
        bpy.ops.fire.bake(domain="Fire")
    assert bpy.context.scene.frame_current == 2 and bake_state.current() is None


# ------------------------------------------------------------------------------------------ read-only folders
def test_a_read_only_output_folder_is_refused_in_one_line(shot, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    with read_only(out):
        code, err = _command(capsys, shot.blend, "--frames", "1-3", "--output", out)
    assert code == 1
    assert re.search(
        rf"error: \"Fire\": Cannot write to the cache folder \"{re.escape(str(out))}\": "
        r"(Read-only file system|Permission denied)",
        err,
    ), err
    assert list(out.iterdir()) == []


def test_an_old_bake_that_cannot_be_deleted_is_a_warning_and_the_new_bake_stands(shot, tmp_path, openvdb, capfd):
    bpy.ops.wm.open_mainfile(filepath=str(shot.blend))
    domain = bpy.data.objects["Fire"]
    cache = tmp_path / "cache"
    domain.fire.domain.cache_directory = str(cache)
    assert bpy.ops.fire.bake(domain="Fire") == {"FINISHED"}
    # A leftover of this domain that nothing shows (a crash's): a rebake deletes it at once, if it can.
    shutil.copytree(cache / "bake_0001", cache / "bake_0007")
    with read_only(cache / "bake_0007"):
        capfd.readouterr()
        assert bpy.ops.fire.bake(domain="Fire") == {"FINISHED"}
        out = capfd.readouterr().out
        assert re.search(
            r"Warning: Fire baked: frames 1–6; the old bake at \".*bake_0007\" could not be removed: "
            r"(Read-only file system|Permission denied)",
            out,
        ), out
        assert os.path.basename(paths.absolute_path(domain.fire.domain.bake_directory)) == "bake_0008"
        assert assert_like_clean(cache / "bake_0008", shot.clean, openvdb) == list(range(1, 7))
        # bake_0001 is kept while Undo can show it; closing the file deletes it, if it can.
        with read_only(cache / "bake_0001"):
            bpy.ops.wm.read_homefile(use_empty=True)
            err = capfd.readouterr().err
        assert re.search(r"Glimmer Fire: the old bake at \".*bake_0001\" could not be removed", err), err
    assert (cache / "bake_0001").is_dir() and (cache / "bake_0008" / "fire_0006.vdb").is_file()


# ------------------------------------------------------------------------------------------ damaged files
def _rewritten_state(path, change):
    state = bake_folder.read_npz(path)
    change(state)
    os.remove(path)
    bake_folder.write_npz(path, state)


def _bad_generator(state):
    meta = json.loads(str(state["meta"]))
    meta["rng"]["state"] = {"state": "not a number", "inc": 1}
    state["meta"] = np.array(json.dumps(meta))


def _flip(path, at):
    data = bytearray(pathlib.Path(path).read_bytes())
    data[at] ^= 0xFF
    pathlib.Path(path).write_bytes(bytes(data))


STATE_DAMAGE = {
    "truncated zip": lambda p: pathlib.Path(p).write_bytes(pathlib.Path(p).read_bytes()[: os.path.getsize(p) // 2]),
    "flipped byte": lambda p: _flip(p, os.path.getsize(p) // 2),
    "empty file": lambda p: pathlib.Path(p).write_bytes(b""),
    "bad generator state": lambda p: _rewritten_state(p, _bad_generator),
    "wrong array shapes": lambda p: _rewritten_state(
        p, lambda s: s.update({"glimmers/timer": s["glimmers/timer"][:-1]})
    ),
    # A whole state, but frame 2's under frame 3's name: resuming from it would shift every frame after it.
    "another frame's state": lambda p: shutil.copyfile(p.replace("_0003.", "_0002."), p),
}


@pytest.fixture(scope="module")
def first_part(shot):
    """An output folder holding frames 1–3 of the bake (the parts' shared folder after the first part)."""
    folder = shot.base / "first_part"
    shutil.copytree(
        shot.clean,
        folder,
        ignore=lambda _d, names: [
            n for n in names if bake_folder.FRAME_FILE_PATTERN.match(n) and int(n.split("_")[1].split(".")[0]) > 3
        ],
    )
    return folder


@pytest.mark.parametrize("damage", sorted(STATE_DAMAGE))
def test_a_saved_state_that_cannot_be_used_is_replayed_and_said(shot, first_part, tmp_path, capsys, openvdb, damage):
    folder = tmp_path / "parts"
    shutil.copytree(first_part, folder)
    STATE_DAMAGE[damage](bake_folder.state_file(folder, 3))
    code, err = _command(capsys, shot.blend, "--frames", "4-6", "--output", folder)
    assert code == 0, err
    assert re.search(
        r"\"Fire\": simulating frames 1–3 first \(not written\): the simulation starts at frame 1 "
        r"\(the saved state of frame 3 cannot be used: .+\)",
        err,
    ), err
    assert "resuming" not in err
    os.remove(bake_folder.state_file(folder, 3))  # the damaged one: everything else must be the clean bake's
    assert assert_like_clean(folder, shot.clean, openvdb) == [1, 2, 4, 5, 6]


def test_a_damaged_bake_marker_is_named_as_such(shot, first_part, tmp_path, capsys):
    folder = tmp_path / "parts"
    shutil.copytree(first_part, folder)
    marker = folder / "bake.json"
    marker.write_bytes(marker.read_bytes()[:20])
    code, err = _command(capsys, shot.blend, "--frames", "4-6", "--output", folder)
    assert code == 1
    assert re.search(
        r"error: \"Fire\": The bake marker \".*bake.json\" is damaged \(20 bytes that are not a bake "
        r"marker\): write the bake into a new folder",
        err,
    ), err
    assert "another domain" not in err and _frames_with(folder) == [1, 2, 3]
    code, err = _command(capsys, shot.blend, "--output", folder, "--load", "--save")
    assert code == 1 and "is damaged" in err and "not saved" in err


def test_a_bake_marker_that_does_not_record_the_bakes_size_is_not_shown(shot, first_part, tmp_path, capsys):
    folder = tmp_path / "parts"
    shutil.copytree(first_part, folder)
    marker = folder / "bake.json"
    record = json.loads(marker.read_text())
    del record["domain_matrix"]
    marker.write_text(json.dumps(record))
    code, err = _command(capsys, shot.blend, "--output", folder, "--load", "--save")
    assert code == 1 and "does not record the size the bake burned at" in err and "not saved" in err


def test_stale_temporary_files_do_not_refuse_a_folder(shot, tmp_path, capsys, openvdb):
    folder = tmp_path / "out"
    folder.mkdir()
    stale = [
        ".fire_0001.vdb.1a2b3c4d.tmp",
        ".state_0002.npz.0badc0ffee00.tmp",
        ".bake.json.123456.tmp",
    ]
    for name in stale:
        (folder / name).write_bytes(b"half a file")
    code, err = _command(capsys, shot.blend, "--frames", "1-3", "--output", folder)
    assert code == 0, err
    assert assert_like_clean(folder, shot.clean, openvdb, temporaries_allowed=True) == [1, 2, 3]
    assert bake_folder.remove_bake_folder(str(folder)) == 10 + len(stale) and not folder.exists()


def test_load_names_damaged_frames_and_shows_those_before(shot, tmp_path, capsys):
    folder = tmp_path / "farm"
    shutil.copytree(shot.clean, folder)
    frame4 = pathlib.Path(bake_folder.frame_file(folder, 4))
    frame4.write_bytes(frame4.read_bytes()[: frame4.stat().st_size * 9 // 10])  # truncated
    pathlib.Path(bake_folder.frame_file(folder, 5)).write_bytes(b"")  # empty
    _flip(bake_folder.lights_file(folder, 7), os.path.getsize(bake_folder.lights_file(folder, 7)) // 2)
    before = shot.blend.read_bytes()
    code, err = _command(capsys, shot.blend, "--output", folder, "--load", "--save")
    assert code == 1
    assert re.search(
        r"error: \"Fire\": Frames 4, 5, 7 in \".*farm\" are damaged \(fire_0004\.vdb is damaged: grid 1 reaches "
        r"past the end of the file \(\d+ of \d+ bytes\); fire_0005\.vdb is empty; lights_0007\.npz cannot be read "
        r".*\)\. Frames 1–3 are shown",
        err,
    ), err
    assert "not saved" in err and shot.blend.read_bytes() == before

    bpy.ops.wm.open_mainfile(filepath=str(shot.blend))
    with pytest.raises(RuntimeError, match=r"Frames 4, 5, 7 in .* are damaged"):
        bpy.ops.fire.load_bake(directory=str(folder), domain="Fire")
    settings = bpy.data.objects["Fire"].fire.domain
    assert (settings.baked_frame_start, settings.baked_frame_end) == (1, 3)  # the good frames before the damage

    code, err = _command(capsys, shot.blend, "--output", tmp_path / "nowhere", "--load", "--save")
    assert code == 2 and "There is no folder" in err  # a usage error, as the README says


def test_frames_past_blenders_last_frame_are_a_usage_error(shot, capsys):
    code, err = _command(capsys, shot.blend, "--frames", "1-99999999999", "--output", "/nonexistent")
    assert code == 2 and "ends after Blender's last frame (1048574)" in err


def test_too_many_lights_are_refused_before_anything_is_written(shot, tmp_path):
    bpy.ops.wm.open_mainfile(filepath=str(shot.blend))
    domain = bpy.data.objects["Fire"]
    domain.fire.domain.cache_directory = str(tmp_path / "cache")
    domain.fire.domain.lights.cells = (24, 24, 24)
    with pytest.raises(
        RuntimeError,
        match=r"Lights 24 × 24 × 24 \(13,824 point lights\) are more than the 4,096 a "
        r"bake makes \(over 6 frames they would need about 0\.3 GB of memory\): "
        r"lower the Lights",
    ):
        bpy.ops.fire.bake(domain="Fire")
    assert not (tmp_path / "cache").exists() or list((tmp_path / "cache").iterdir()) == []


def test_an_unexpected_error_is_one_line_and_exit_1(shot, capsys, monkeypatch, tmp_path):
    from blender_fire_addon.bake import session as bake_session

    def broken(*_args, **_kwargs):
        raise PermissionError(13, "Permission denied", "/farm")

    monkeypatch.setattr(bake_session.BakeSession, "start", broken)
    code, err = _command(capsys, shot.blend, "--frames", "1-2", "--output", tmp_path / "out")
    assert code == 1
    assert (
        "error: \"Fire\": the bake could not start (PermissionError: [Errno 13] Permission denied: '/farm'); "
        "no frame was written" in err
    )


def test_ctrl_c_inside_a_step_is_a_cancel(shot, capsys, monkeypatch, tmp_path, openvdb):
    from blender_fire_addon.bake import job

    real, calls = job.apply_step, []

    def interrupted(simulation, step):
        calls.append(1)
        if len(calls) == 5:  # the first step of frame 3
            raise KeyboardInterrupt
        return real(simulation, step)

    monkeypatch.setattr(job, "apply_step", interrupted)
    code, err = _command(capsys, shot.blend, "--frames", "1-6", "--output", tmp_path / "out")
    assert code == 1
    assert 'error: "Fire": cancelled at frame 3; frames 1–2 are kept' in err and "KeyboardInterrupt" not in err
    assert assert_like_clean(tmp_path / "out", shot.clean, openvdb) == [1, 2]


# ------------------------------------------------------------------------------------------ processes
class _Process:
    """A fire_bake process, its stderr read as it comes."""

    def __init__(self, job: dict, tmp_path, name="job"):
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps(job))
        env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"), PYTHONUNBUFFERED="1")
        self.popen = subprocess.Popen(
            [sys.executable, str(WORKER), str(path)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        self.lines = {"out": [], "err": []}
        self._new: queue.Queue = queue.Queue()
        for key, stream in (("out", self.popen.stdout), ("err", self.popen.stderr)):
            threading.Thread(target=self._read, args=(key, stream), daemon=True).start()

    def _read(self, key, stream):
        for line in stream:
            self.lines[key].append(line)
            self._new.put(line)

    def wait_for(self, text, timeout=60.0):
        deadline = time.monotonic() + timeout
        while not any(text in line for line in self.lines["out"] + self.lines["err"]):
            if time.monotonic() > deadline or (self.popen.poll() is not None and self._new.empty()):
                raise AssertionError(f"never saw {text!r}:\n{''.join(self.lines['err'][-20:])}")
            try:
                self._new.get(timeout=0.05)
            except queue.Empty:
                pass

    def finish(self, timeout=120.0):
        code = self.popen.wait(timeout)
        time.sleep(0.05)  # the reader threads catch up with the last lines
        return code, "".join(self.lines["out"]), "".join(self.lines["err"])


@pytest.mark.parametrize("parts", [("1-6", "1-6"), ("1-6", "2-6", "4-6")], ids=["two", "three"])
def test_processes_writing_overlapping_parts_at_once(shot, tmp_path, openvdb, parts):
    rounds = 2  # each round with every file written by the parts at the same moment (the worker's barrier)
    barrier = tmp_path / "barrier"
    barrier.mkdir()
    outs = [tmp_path / f"out{r}" for r in range(rounds)]
    processes = [
        _Process(
            {
                "rounds": [[str(shot.blend), "--frames", part, "--output", str(out)] for out in outs],
                "barrier": str(barrier),
                "parties": len(parts),
                "party": index,
            },
            tmp_path,
            name=f"part{index}",
        )
        for index, part in enumerate(parts)
    ]
    results = [p.finish() for p in processes]
    for code, out, err in results:
        assert code == 0 and "Traceback" not in err, err
        assert [line.split()[-1] for line in out.splitlines() if line.startswith("ROUND")] == ["0"] * rounds, err
    for out in outs:
        assert assert_like_clean(out, shot.clean, openvdb) == list(range(1, 7))
        assert bake_folder.load_marker(str(out))["domain"] == "Fire"


def test_the_first_ctrl_c_cancels_cleanly_and_blenders_handler_comes_back(shot, tmp_path, openvdb):
    out = tmp_path / "out"
    process = _Process(
        {
            "rounds": [[str(shot.blend), "--frames", f"1-{LAST}", "--output", str(out)]],
            "slow_frames": 0.2,
            "blender_sigint": True,
        },
        tmp_path,
    )
    process.wait_for("frame 2 written")
    process.popen.send_signal(signal.SIGINT)
    process.wait_for("BAKE RETURNED")
    process.popen.send_signal(signal.SIGINT)  # after the bake: Blender's own disposition (here: ignore)
    code, out_text, err = process.finish()
    assert code == 1 and "STILL ALIVE" in out_text, err
    assert 'Ctrl+C: cancelling the bake of "Fire" after this step' in err
    found = re.search(r"error: \"Fire\": cancelled at frame (\d+); frames 1–(\d+) are kept", err)
    assert found and "Traceback" not in err, err
    assert assert_like_clean(out, shot.clean, openvdb) == list(range(1, int(found.group(2)) + 1))


def test_a_second_ctrl_c_stops_at_once_with_exit_130(shot, tmp_path, openvdb, capsys):
    out = tmp_path / "out"
    process = _Process(
        {"rounds": [[str(shot.blend), "--frames", f"1-{LAST}", "--output", str(out)]], "slow_frames": 0.6}, tmp_path
    )
    process.wait_for("frame 2 written")
    process.popen.send_signal(signal.SIGINT)
    process.wait_for("Ctrl+C: cancelling")
    process.popen.send_signal(signal.SIGINT)  # while the next frame is still being made
    code, _out, err = process.finish()
    assert code == EXIT_INTERRUPTED, err
    assert "Ctrl+C again: stopped at once (exit code 130)" in err and "Traceback" not in err
    finished = assert_like_clean(out, shot.clean, openvdb)
    assert finished[:2] == [1, 2] and finished == list(range(1, len(finished) + 1))
    # Rerunning the part is safe: it resumes and writes the rest exactly as a clean bake.
    code, err = _command(capsys, shot.blend, "--frames", f"{finished[-1] + 1}-{LAST}", "--output", out)
    assert code == 0 and f"resuming from the saved state of frame {finished[-1]}" in err
    assert assert_like_clean(out, shot.clean, openvdb) == list(range(1, LAST + 1))


def test_a_killed_bake_keeps_whole_frames_and_a_rerun_completes_it(shot, tmp_path, openvdb, capsys):
    out = tmp_path / "out"
    process = _Process(
        {"rounds": [[str(shot.blend), "--frames", f"1-{LAST}", "--output", str(out)]], "slow_frames": 0.2}, tmp_path
    )
    process.wait_for("frame 3 written")
    process.popen.kill()
    code, _out, _err = process.finish()
    assert code == -signal.SIGKILL
    finished = assert_like_clean(out, shot.clean, openvdb, temporaries_allowed=True)
    assert finished[:3] == [1, 2, 3]
    code, err = _command(capsys, shot.blend, "--frames", f"1-{LAST}", "--output", out)
    assert code == 0, err
    assert assert_like_clean(out, shot.clean, openvdb, temporaries_allowed=True) == list(range(1, LAST + 1))


def test_lights_that_would_not_fit_in_memory_are_refused():
    from blender_fire_addon.scene import checks
    from blender_fire_addon.scene.problems import FireProblem

    with pytest.raises(
        FireProblem,
        match=r"Lights 10 × 10 × 10 \(1,000 point lights\) keyframed over 1000 frames "
        r"need about 0\.5 GB of memory, but only 0\.1 GB is free: lower the Lights "
        r"or bake fewer frames at a time",
    ):
        checks.check_light_count((10, 10, 10), 1000, available=1e8)
    checks.check_light_count((16, 16, 16), 250, available=1e9)  # the maximum, over 250 frames: 0.6 GB


# ------------------------------------------------------------------------------------------ issue 28
@pytest.mark.parametrize("kept_bytes", [7, 300, "half"])
def test_a_truncated_frame_is_named_before_openvdb_reads_it(shot, tmp_path, capsys, monkeypatch, kept_bytes):
    # OpenVDB trusts a truncated file's lengths: one of a few hundred bytes made it allocate 24 GB.
    folder = tmp_path / "farm"
    shutil.copytree(shot.clean, folder)
    frame = pathlib.Path(bake_folder.frame_file(folder, 2))
    data = frame.read_bytes()
    frame.write_bytes(data[: len(data) // 2 if kept_bytes == "half" else kept_bytes])
    real = vdb_io.load_openvdb()

    class NeverTheTruncatedFile:
        def __getattr__(self, name):
            return getattr(real, name)

        def readAll(self, path):  # noqa: N802 - OpenVDB's name
            assert os.path.basename(path) != "fire_0002.vdb", "OpenVDB was handed the truncated file"
            return real.readAll(path)

    monkeypatch.setattr(vdb_io, "load_openvdb", NeverTheTruncatedFile)
    code, err = _command(capsys, shot.blend, "--output", folder, "--load", "--save")
    assert code == 1, err
    assert re.search(
        r"Frames? 2 in \".*farm\" (is|are) damaged \(fire_0002\.vdb is damaged: "
        r"(it ends inside its header \(\d+ bytes\)|grid 1 reaches past the end of the file \(\d+ of \d+ bytes\))\)",
        err,
    ), err


def _unsaved_bake(tmp_path):
    """A never-saved file's bake of frames 1–3 in the temporary folder: (domain, folder, {frame file: bytes})."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sphere = add_sphere(subdivisions=1)
    select_only(sphere)
    assert bpy.ops.fire.quick_fire() == {"FINISHED"}
    domain = bpy.context.active_object
    domain.name = "Fire"
    settings = domain.fire.domain
    settings.resolution, settings.use_scene_frame_range = 12, False
    settings.frame_start, settings.frame_end = 1, 3
    settings.cache_directory = "//fire_cache/Fire/"
    assert bpy.ops.fire.bake(domain="Fire") == {"FINISHED"}
    folder = paths.absolute_path(settings.bake_directory)
    assert paths.is_temporary(folder)
    return domain, folder, _frame_files(folder)


def _frame_files(folder):
    return {
        p.name: p.read_bytes() for p in pathlib.Path(folder).iterdir() if bake_folder.FRAME_FILE_PATTERN.match(p.name)
    }


def _assert_still_in_the_temporary_folder(folder, files, cache, err):
    domain = bpy.data.objects["Fire"]
    assert paths.absolute_path(domain.fire.domain.bake_directory) == folder
    assert os.path.normpath(bpy.path.abspath(domain.data.filepath)).startswith(folder)
    assert _frame_files(folder) == files and len(files) == 7  # 3 frames, 3 light tables, the last state
    assert not [p for p in cache.rglob("*") if p.is_file()], "a copy was left at the target"
    assert f"Nothing was moved: the whole bake is still in {folder}" in err, err


def test_an_unsaved_files_bake_that_does_not_fit_beside_it_stays_whole(tmp_path, capfd, monkeypatch, addon):
    domain, folder, files = _unsaved_bake(tmp_path)
    shot = tmp_path / "shot"
    cache = shot / "fire_cache"
    with tiny_filesystem(cache, 8 * 4096) as mounted:
        if not mounted:
            monkeypatch.setattr(shutil, "disk_usage", lambda _p: shutil._ntuple_diskusage(8 * 4096, 0, 8 * 4096))
        capfd.readouterr()
        bpy.ops.wm.save_as_mainfile(filepath=str(shot / "fire.blend"))
        err = capfd.readouterr().err
        assert re.search(r'could not move the bake of "Fire" beside .*fire\.blend: it needs [\d.]+ MB and only ', err)
        _assert_still_in_the_temporary_folder(folder, files, cache, err)
        bpy.ops.wm.read_homefile(use_empty=True)


def test_a_disk_that_fills_up_during_the_first_save_move_leaves_the_bake_whole(tmp_path, capfd, monkeypatch, addon):
    domain, folder, files = _unsaved_bake(tmp_path)
    shot = tmp_path / "shot"
    cache = shot / "fire_cache"
    # The free space said is wrong (another program filled the disk since): the copy fails half-way.
    monkeypatch.setattr(shutil, "disk_usage", lambda _p: shutil._ntuple_diskusage(1 << 40, 0, 1 << 40))
    with tiny_filesystem(cache, 6 * 4096) as mounted:
        if not mounted:
            copies = {"left": 3}
            real = bake_folder.copy_file

            def copy_file(source, target):
                if copies["left"] <= 0:
                    raise OSError(28, NO_SPACE)
                copies["left"] -= 1
                return real(source, target)

            monkeypatch.setattr(bake_folder, "copy_file", copy_file)
        capfd.readouterr()
        bpy.ops.wm.save_as_mainfile(filepath=str(shot / "fire.blend"))
        err = capfd.readouterr().err
        assert f'could not move the bake of "Fire" beside {shot / "fire.blend"}: {NO_SPACE}.' in err, err
        _assert_still_in_the_temporary_folder(folder, files, cache, err)
        bpy.ops.wm.read_homefile(use_empty=True)
