"""Old-bake clean-up across files, sessions and Blenders (bake/ownership.py, bake/retention.py): a rebake never
deletes a bake folder that a saved .blend could still show, nor one another Blender is writing into.

The later session and the other Blender are separate processes (``tests/support/blender_session.py``): what
one Blender keeps in memory, the other cannot know.
"""

import os
import pathlib
import subprocess
import sys
import textwrap
import time

import bpy

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake import ownership
from blender_fire_addon.scene import paths
from tests.support.blender_scenes import add_sphere, quick_fire

ROOT = pathlib.Path(__file__).resolve().parents[2]
SESSION = ROOT / "tests" / "support" / "blender_session.py"


def _session(tmp_path, script, *args):
    """Start another Blender running ``script`` (a Popen, its output in pipes)."""
    path = tmp_path / f"session_{time.monotonic_ns()}.py"
    path.write_text(textwrap.dedent(script))
    return subprocess.Popen(
        [sys.executable, str(SESSION), str(path), *map(str, args)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _finished(process, timeout=600):
    out, err = process.communicate(timeout=timeout)
    assert process.returncode == 0, err
    return out, err


def _bakes(cache):
    return sorted(p.name for p in pathlib.Path(cache).iterdir() if bake_folder.FOLDER_PATTERN.match(p.name))


def _whole(folder, frames):
    return all(os.path.isfile(bake_folder.frame_file(str(folder), f)) for f in frames)


def _shot(tmp_path, frames=(1, 2)):
    cache = tmp_path / "cache"
    domain = quick_fire(add_sphere(subdivisions=1), cache_dir=cache, resolution=12, frames=frames)
    domain.name = "Fire"
    return cache


REBAKE_AND_SAVE = """
    import sys
    import bpy

    bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
    assert bpy.ops.fire.bake(domain="Fire") == {"FINISHED"}
    bpy.ops.wm.save_mainfile()
    bpy.ops.wm.read_homefile(use_empty=True)  # Blender quits: the undo history is gone
"""


def test_a_versioned_files_bake_survives_a_rebake_of_the_next_version_in_a_later_session(empty_scene, tmp_path):
    cache = _shot(tmp_path)
    v1, v2 = tmp_path / "shot_v1.blend", tmp_path / "shot_v2.blend"
    assert bpy.ops.fire.bake(domain="Fire") == {"FINISHED"}
    bpy.ops.wm.save_as_mainfile(filepath=str(v1))
    bpy.ops.wm.save_as_mainfile(filepath=str(v2))  # Save As copies the domain's bake identity
    assert bpy.ops.fire.bake(domain="Fire") == {"FINISHED"}
    bpy.ops.wm.save_mainfile()
    bpy.ops.wm.read_homefile(use_empty=True)
    assert _bakes(cache) == ["bake_0001", "bake_0002"]

    _finished(_session(tmp_path, REBAKE_AND_SAVE, v2))  # a later Blender opens only v2 and rebakes

    # v1 still shows its bake; v2's old one went, as nothing can show it any more.
    assert _bakes(cache) == ["bake_0001", "bake_0003"]
    assert _whole(cache / "bake_0001", (1, 2))
    bpy.ops.wm.open_mainfile(filepath=str(v1))
    assert os.path.basename(paths.absolute_path(bpy.data.objects["Fire"].fire.domain.bake_directory)) == "bake_0001"


def test_a_deleted_version_no_longer_keeps_its_bake(empty_scene, tmp_path):
    cache = _shot(tmp_path)
    v1, v2 = tmp_path / "shot_v1.blend", tmp_path / "shot_v2.blend"
    assert bpy.ops.fire.bake(domain="Fire") == {"FINISHED"}
    bpy.ops.wm.save_as_mainfile(filepath=str(v1))
    bpy.ops.wm.save_as_mainfile(filepath=str(v2))
    bpy.ops.wm.read_homefile(use_empty=True)
    v1.unlink()
    _finished(_session(tmp_path, REBAKE_AND_SAVE, v2))
    assert _bakes(cache) == ["bake_0002"]


SLOW_BAKE = """
    import sys
    import time
    import bpy
    from blender_fire_addon.bake import vdb_io

    real = vdb_io.write_frame

    def slow(*args, **kwargs):
        time.sleep(1.0)
        return real(*args, **kwargs)

    vdb_io.write_frame = slow
    bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
    assert bpy.ops.fire.bake(domain="Fire") == {"FINISHED"}
    settings = bpy.data.objects["Fire"].fire.domain
    print("SHOWN", bpy.path.abspath(settings.bake_directory), settings.baked_frame_start, settings.baked_frame_end)
"""


def test_another_blenders_bake_being_written_is_not_deleted_by_a_rebake(empty_scene, tmp_path):
    cache = _shot(tmp_path, frames=(1, 4))
    blend = tmp_path / "shot.blend"
    assert bpy.ops.fire.bake(domain="Fire") == {"FINISHED"}  # the file's bake identity is fixed by its first bake
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    other = _session(tmp_path, SLOW_BAKE, blend)  # Blender B, on the same file, bakes into bake_0002
    deadline = time.monotonic() + 300
    while not (cache / "bake_0002" / "fire_0001.vdb").is_file():
        assert other.poll() is None and time.monotonic() < deadline, other.communicate()
        time.sleep(0.2)
    assert bpy.ops.fire.bake(domain="Fire") == {"FINISHED"}  # Blender A rebakes while B writes
    assert (cache / "bake_0002").is_dir()
    out, _err = _finished(other)
    assert out.split()[-4:] == ["SHOWN", str(cache / "bake_0002"), "1", "4"], out  # B shows what it baked
    assert _whole(cache / "bake_0002", range(1, 5))


def test_a_lease_is_stale_when_its_process_is_gone_or_its_heartbeat_stopped(tmp_path):
    here = ownership.LEASE_PATTERN.match
    alive = f".lease.{ownership._host()}.{os.getpid()}.00ff"
    assert here(alive) and ownership.is_fresh(alive, time.time())
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    dead = f".lease.{ownership._host()}.{int(gone.stdout)}.00ff"
    assert not ownership.is_fresh(dead, time.time())
    elsewhere = ".lease.farm-node-7.4242.00ff"
    assert ownership.is_fresh(elsewhere, time.time())
    assert not ownership.is_fresh(elsewhere, time.time() - ownership.STALE_SECONDS - 1)

    folder = tmp_path / "bake_0001"
    folder.mkdir()
    (folder / elsewhere).touch()
    assert ownership.leased_elsewhere(str(folder))
    old = time.time() - ownership.STALE_SECONDS - 60
    os.utime(folder / elsewhere, (old, old))
    assert not ownership.leased_elsewhere(str(folder))
    ownership.hold(str(folder))  # this process's own lease never keeps it from itself
    assert ownership.holds(str(folder)) and not ownership.leased_elsewhere(str(folder))
    ownership.release(str(folder))
    assert sorted(p.name for p in folder.iterdir()) == [elsewhere]
