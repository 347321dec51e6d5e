"""What a bake asks of each frame's write (bake/job.py ``FrameTask``): the last frame's density kernel on two threads
when the bake writes on several cores (one core asked: never), and a state file the cache options drop a frame later
stored rather than deflated, the one kept deflated."""

import os
import zipfile

import bpy
import pytest

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake import job as bake_job
from blender_fire_addon.bake import pipeline
from blender_fire_addon.bake.session import BakeSession
from tests.support.blender_scenes import moving_sphere_fire


def _bake(cache_dir, monkeypatch, workers, state_files):
    if workers is None:
        monkeypatch.delenv(pipeline.WORKERS_VARIABLE, raising=False)
    else:
        monkeypatch.setenv(pipeline.WORKERS_VARIABLE, str(workers))
    tasks = {}
    real = bake_job.write_frame_files

    def write_frame_files(task):
        tasks[task.frame] = (task.kernel_threads, task.state_kept)
        return real(task)

    monkeypatch.setattr(bake_job, "write_frame_files", write_frame_files)
    domain = moving_sphere_fire(cache_dir / f"{workers}_{state_files}")
    domain.fire.domain.state_files = state_files
    session = BakeSession.start(bpy.context, domain, threaded=False)
    outcome = session.run()
    assert outcome.complete and outcome.frames == (1, 6), outcome
    return session, tasks


@pytest.mark.parametrize("state_files", ["LAST", "EVERY_FRAME"])
def test_the_last_frame_s_kernel_takes_two_threads_and_dropped_states_are_stored(
    addon, cache_dir, monkeypatch, state_files
):
    monkeypatch.setattr(pipeline, "cpu_count", lambda: 2)
    session, tasks = _bake(cache_dir, monkeypatch, None, state_files)
    assert session.job._frames.threads == 2 and session.job._frames.several_cores
    assert sorted(tasks) == [1, 2, 3, 4, 5, 6]
    assert [tasks[frame][0] for frame in range(1, 7)] == [1, 1, 1, 1, 1, 2]
    kept = [tasks[frame][1] for frame in range(1, 7)]
    assert kept == ([False] * 5 + [True] if state_files == "LAST" else [True] * 6)
    for frame in range(1, 7):
        path = bake_folder.state_file(session.folder, frame)
        if state_files == "LAST" and frame < 6:
            assert not os.path.exists(path)
            continue
        with zipfile.ZipFile(path) as archive:  # kept: deflated, as before
            assert {info.compress_type for info in archive.infolist()} == {zipfile.ZIP_DEFLATED}
        assert bake_folder.read_npz(path)


def test_one_core_asked_keeps_the_last_frame_s_kernel_on_one_thread(addon, cache_dir, monkeypatch):
    monkeypatch.setattr(pipeline, "cpu_count", lambda: 2)
    session, tasks = _bake(cache_dir, monkeypatch, 1, "LAST")
    assert not session.job._frames.several_cores
    assert {tasks[frame][0] for frame in range(1, 7)} == {1}


def test_a_stored_state_file_reads_as_the_deflated_one(tmp_path):
    import numpy as np

    arrays = {"chain": np.linspace(0.0, 1.0, 300).reshape(100, 3), "meta": np.array('{"version": 1}')}
    stored, deflated = str(tmp_path / "stored.npz"), str(tmp_path / "deflated.npz")
    bake_folder.write_npz(stored, arrays, compressed=False)
    bake_folder.write_npz(deflated, arrays)
    with zipfile.ZipFile(stored) as archive:
        assert {info.compress_type for info in archive.infolist()} == {zipfile.ZIP_STORED}
    a, b = bake_folder.read_npz(stored), bake_folder.read_npz(deflated)
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
