"""A small bake's frames written by threads of the bake's own process (bake/pipeline.py, ``writer_threads``): the
same files, bit for bit, as the single-core bake in the caller's thread and as worker processes; a cancelled one
keeps exactly the frames it reported, each whole and readable."""

import glob
import os
import re
import signal
import threading
import time

import bpy
import pytest

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake import job as bake_job
from blender_fire_addon.bake import pipeline, vdb_io
from blender_fire_addon.bake.session import BakeSession
from tests.support.blender_scenes import moving_sphere_fire


@pytest.fixture(autouse=True)
def no_writer_thread_left():
    """Every bake ends its writer threads, whether it finished, failed or was cancelled."""
    yield
    assert not [t for t in threading.enumerate() if t.name == "glimmer-fire-writer"]


def _bake(cache_dir, monkeypatch, workers, threaded=False):
    """``workers``: None for the count the bake chooses (a small fire: one, its frames by writer threads)."""
    if workers is None:
        monkeypatch.delenv(pipeline.WORKERS_VARIABLE, raising=False)
    else:
        monkeypatch.setenv(pipeline.WORKERS_VARIABLE, str(workers))
    session = BakeSession.start(bpy.context, moving_sphere_fire(cache_dir / f"{workers}{threaded}"), threaded=threaded)
    outcome = session.run()
    assert outcome.complete and outcome.frames == (1, 6), outcome
    return session


_UUID = re.compile(rb"[0-9a-fA-F]{8}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{12}")


def _files(folder):
    """Every file of a bake but its marker (which holds the bake's timings), by name: its bytes; a VDB file's
    random identifier (the UUID in OpenVDB's header, new in every file written) blanked."""
    out = {}
    for path in sorted(glob.glob(os.path.join(folder, "*"))):
        name = os.path.basename(path)
        if os.path.isfile(path) and name != bake_folder.MARKER_NAME:
            with open(path, "rb") as handle:
                data = handle.read()
            if name.endswith(".vdb"):
                assert _UUID.search(data[:128]), name
                data = _UUID.sub(b"-" * 36, data[:128], count=1) + data[128:]
            out[name] = data
    return out


def _same_frames(a, b):
    files_a, files_b = _files(a), _files(b)
    assert files_a.keys() == files_b.keys()
    for name in files_a:
        assert files_a[name] == files_b[name], name


def test_writer_threads_write_the_single_core_bake_and_the_worker_processes_bake_bit_for_bit(
    addon, cache_dir, openvdb, monkeypatch
):
    monkeypatch.setattr(pipeline, "cpu_count", lambda: 2)
    single = _bake(cache_dir, monkeypatch, 1)
    assert single.job._frames.workers == 1 and single.job._frames.threads == 0  # asked for: the caller's thread
    threads = _bake(cache_dir, monkeypatch, None)
    assert threads.job._frames.workers == 1 and threads.job._frames.threads == 2
    modal = _bake(cache_dir, monkeypatch, None, threaded=True)  # the modal bake's engine thread hands them over
    assert modal.job._frames.threads == 2
    processes = _bake(cache_dir, monkeypatch, 2)
    pipeline.release_kept_workers()
    assert len(_files(single.folder)) > 6 * 3  # vdb, state, lights (and embers) of 6 frames
    for other in (threads, modal, processes):
        _same_frames(single.folder, other.folder)


def _cancelled_at_the_third_report(cache_dir, name):
    """A 12-frame bake by two writer threads, cancelled (Esc) as its third frame is reported, from that frame's
    writer thread: the session, its outcome and the frames reported, in order."""
    reported = []
    sessions = []

    def on_frame(output):
        reported.append(output.frame)
        if output.frame == 3:
            sessions[0].cancel()

    domain = moving_sphere_fire(cache_dir / name)
    domain.fire.domain.frame_end = 12
    session = BakeSession.start(bpy.context, domain, threaded=False, on_frame=on_frame)
    sessions.append(session)
    assert session.job._frames.threads == 2
    return session, session.run(), reported


def test_a_cancelled_bake_of_writer_threads_keeps_the_frames_it_reported_whole(addon, cache_dir, monkeypatch):
    monkeypatch.setattr(pipeline, "cpu_count", lambda: 2)
    monkeypatch.delenv(pipeline.WORKERS_VARIABLE, raising=False)
    session, outcome, reported = _cancelled_at_the_third_report(cache_dir, "cancelled")
    assert outcome.cancelled and outcome.frames == (1, reported[-1]) and reported[:3] == [1, 2, 3]
    assert reported == list(range(1, len(reported) + 1)) and len(reported) < 12
    on_disk = sorted(int(p[-8:-4]) for p in glob.glob(os.path.join(session.folder, "fire_*.vdb")))
    assert on_disk == reported
    assert not glob.glob(os.path.join(session.folder, ".*.tmp"))
    for frame in reported:
        assert vdb_io.read_frame(bake_folder.frame_file(session.folder, frame)).metadata["frame"] == frame
        assert bake_folder.read_npz(bake_folder.lights_file(session.folder, frame))["powers"].size
    assert bake_folder.read_npz(bake_folder.state_file(session.folder, reported[-1]))


def test_a_bake_cancelled_from_a_report_returns_once_the_frame_in_flight_is_made_and_removed(
    addon, cache_dir, monkeypatch
):
    """Esc from a frame's report runs the cancel on that frame's writer thread, which cannot wait for itself: the
    bake's own thread must, or ``run()`` returns while the other writer thread still makes the next frame (its files
    on disk, unreported). Made certain here: frame 3 is begun only once frame 4 is (so they are on the two threads),
    and frame 4's writer lingers after writing its files."""
    monkeypatch.setattr(pipeline, "cpu_count", lambda: 2)
    monkeypatch.delenv(pipeline.WORKERS_VARIABLE, raising=False)
    write = bake_job.write_frame_files
    fourth_begun = threading.Event()

    def write_frame_files(task):
        if task.frame == 3:
            assert fourth_begun.wait(30)
        if task.frame == 4:
            fourth_begun.set()
        output = write(task)
        if task.frame == 4:
            time.sleep(0.5)
        return output

    monkeypatch.setattr(bake_job, "write_frame_files", write_frame_files)
    session, outcome, reported = _cancelled_at_the_third_report(cache_dir, "cancelled_in_flight")
    assert not [t for t in threading.enumerate() if t.name == "glimmer-fire-writer"]
    assert outcome.cancelled and outcome.frames == (1, 3) and reported == [1, 2, 3] and fourth_begun.is_set()
    on_disk = sorted(os.path.basename(p) for p in glob.glob(os.path.join(session.folder, "*_0004*")))
    assert on_disk == [] and not glob.glob(os.path.join(session.folder, ".*.tmp"))
    assert sorted(int(p[-8:-4]) for p in glob.glob(os.path.join(session.folder, "fire_*.vdb"))) == [1, 2, 3]


def test_ctrl_c_while_the_last_frames_are_written_ends_the_bake_with_them(addon, cache_dir, monkeypatch):
    """Ctrl+C's handler cancels on the bake's thread wherever it is, here inside the job's ``close`` as it waits for
    the last frames (its writer threads): the cancel must not wait there for what that same thread is doing (it
    would never return); the frames in flight are finished and reported, as a cancel after the last step keeps them."""
    monkeypatch.setattr(pipeline, "cpu_count", lambda: 2)
    monkeypatch.delenv(pipeline.WORKERS_VARIABLE, raising=False)
    write = bake_job.write_frame_files
    interrupted = threading.Event()

    def write_frame_files(task):
        if task.frame == 6:  # the last: every step is handed over, the bake's thread waits in close
            time.sleep(0.5)
            signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
            interrupted.set()
            time.sleep(0.3)
        return write(task)

    monkeypatch.setattr(bake_job, "write_frame_files", write_frame_files)
    session = BakeSession.start(bpy.context, moving_sphere_fire(cache_dir / "ctrl_c_at_the_end"), threaded=False)
    assert session.job._frames.threads == 2
    stuck = []

    def watchdog():  # a bake stuck in its own close is ended from here, so that the test fails instead of hanging
        if not finished.wait(60):
            stuck.append(True)
            session.job._frames._end(kill=True, wait=False)

    finished = threading.Event()
    threading.Thread(target=watchdog, daemon=True).start()
    outcome = session.run()
    finished.set()
    assert not stuck and interrupted.is_set()
    assert outcome.cancelled and outcome.frames == (1, 6)
    assert not [t for t in threading.enumerate() if t.name == "glimmer-fire-writer"]
    assert sorted(int(p[-8:-4]) for p in glob.glob(os.path.join(session.folder, "fire_*.vdb"))) == list(range(1, 7))
