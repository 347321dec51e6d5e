"""The bake's frame pipeline (bake/pipeline.py): frames made by worker processes come back in order, a failed
frame stops the reports at it, and the worker count follows the cores, the environment and the memory."""

import os
import threading
import time

import pytest

from blender_fire_addon.bake import pipeline
from tests.support import pipeline_tasks
from tests.support.pipeline_tasks import Task, square


def _run(tasks, workers):
    written, failed = [], []
    frames = pipeline.FramePipeline(
        square, workers, on_written=lambda out, s: written.append(out), on_failed=failed.append
    )
    for task in tasks:
        frames.submit(task)
    frames.finish()
    return written, failed


def test_workers_answer_in_frame_order_though_later_frames_finish_first(tmp_path):
    tasks = [Task(f, str(tmp_path), seconds=0.3 if f % 2 else 0.0) for f in range(1, 7)]
    assert _run(tasks, 2) == ([f * f for f in range(1, 7)], [])
    assert _run(tasks, 1) == ([f * f for f in range(1, 7)], [])  # the single-core path: in this thread


def test_finish_returns_only_once_every_frame_is_reported(tmp_path):
    """A frame's ``on_written`` runs on a worker's reader thread; workers kept for the next bake are not joined,
    so ``finish`` itself must wait for the last report (the bake then sets its frame range and lights from them)."""
    written = []

    def slow_report(out, seconds):
        time.sleep(0.5)
        written.append(out)

    frames = pipeline.FramePipeline(square, 2, on_written=slow_report, on_failed=print)
    try:
        for frame in range(1, 4):
            frames.submit(Task(frame, str(tmp_path)))
        frames.finish()
        assert written == [1, 4, 9]
    finally:
        pipeline.release_kept_workers()


def test_a_failed_frame_is_reported_once_and_nothing_after_it(tmp_path):
    tasks = [Task(f, str(tmp_path), fail=f == 3) for f in range(1, 6)]
    for workers in (1, 2):
        written, failed = _run(tasks, workers)
        assert written == [1, 4]
        assert len(failed) == 1 and isinstance(failed[0], ValueError) and "frame 3" in str(failed[0])


def test_abort_drops_the_frames_in_flight_and_their_files(tmp_path):
    written = []
    frames = pipeline.FramePipeline(square, 2, on_written=lambda out, s: written.append(out), on_failed=print)
    frames.submit(Task(1, str(tmp_path)))
    frames.submit(Task(2, str(tmp_path), seconds=30))
    leftovers = [tmp_path / ".fire_0002.vdb.1234abcd.tmp", tmp_path / "fire_0002.vdb", tmp_path / "state_0002.npz"]
    for path in leftovers:  # what a worker killed while writing frame 2 may leave
        path.write_bytes(b"half a file")
    frames.abort()
    assert written in ([], [1]) and not any(path.exists() for path in leftovers)


def test_abort_waits_for_the_frame_being_reported_and_drops_those_queued_behind_it(tmp_path):
    """Frame 1's report is under way on a reader thread while frame 2's answer waits behind it: an abort from
    another thread returns once frame 1's report has (it is reported, its files stay), and drops frame 2 with
    its files (it is never reported), so the frames on disk are exactly the ones reported."""
    reporting, release, aborted = threading.Event(), threading.Event(), threading.Event()
    reports = []

    def report(out, seconds):
        if out == 1:
            reporting.set()
            release.wait(30)
        reports.append((out, aborted.is_set()))

    frames = pipeline.FramePipeline(square, 2, on_written=report, on_failed=print)
    frames.submit(Task(1, str(tmp_path)))
    frames.submit(Task(2, str(tmp_path)))
    assert reporting.wait(30)
    deadline = time.monotonic() + 30
    while not frames._reports and time.monotonic() < deadline:  # frame 2 answered, queued behind frame 1
        time.sleep(0.01)
    assert [frame for frame, _ in frames._reports] == [2]
    kept, dropped = tmp_path / "fire_0001.vdb", tmp_path / "fire_0002.vdb"
    for path in (kept, dropped):
        path.write_bytes(b"a frame")

    def abort():
        frames.abort()
        aborted.set()

    aborting = threading.Thread(target=abort)
    aborting.start()
    time.sleep(0.3)
    assert not aborted.is_set()  # it waits for frame 1's report
    release.set()
    aborting.join(30)
    assert aborted.is_set() and reports == [(1, False)]
    assert kept.exists() and not dropped.exists()


def test_worker_count(monkeypatch):
    monkeypatch.delenv(pipeline.WORKERS_VARIABLE, raising=False)
    assert pipeline.worker_count() == pipeline.cpu_count()
    assert pipeline.worker_count(3) == 3
    assert pipeline.worker_count(8, frame_bytes=2 << 30, available=5 << 30) == 2  # two frames fit in memory
    assert pipeline.worker_count(8, frame_bytes=9 << 30, available=5 << 30) == 1
    assert pipeline.worker_count(tiles=100) == 1 and pipeline.worker_count(tiles=10_000) == pipeline.cpu_count()
    assert pipeline.worker_count(2, tiles=100) == 2  # asked for: even for a small fire
    # A short bake of a small fire (Quick Fire at 128 over 24 frames) is done before a second worker pays off.
    assert pipeline.worker_count(tiles=1024, frames=24) == 1 and pipeline.worker_count(2, tiles=1024, frames=24) == 2
    assert pipeline.worker_count(tiles=7728, frames=24) == pipeline.cpu_count()  # the Tempest at 192
    monkeypatch.setenv(pipeline.WORKERS_VARIABLE, "5")
    assert pipeline.worker_count() == 5
    for bad in ("0", "two"):
        monkeypatch.setenv(pipeline.WORKERS_VARIABLE, bad)
        with pytest.raises(ValueError, match=pipeline.WORKERS_VARIABLE if bad == "two" else "workers must be"):
            pipeline.worker_count()


def test_the_workers_python_is_a_python():
    python = pipeline.python_executable()
    assert python is not None and "python" in os.path.basename(python).lower()


def test_workers_start_with_the_bake_wait_for_the_next_and_end_at_once_when_released(tmp_path):
    """``start`` starts the worker processes (and their warm-up) before the first frame is simulated; a finished
    bake keeps them, idle, for the next one alike; released, they end without a teardown to wait for."""
    written = []
    frames = pipeline.FramePipeline(
        square, 2, on_written=lambda out, s: written.append(out), on_failed=print, warm=pipeline_tasks.timed_warm
    )
    frames.start()
    processes = [w.process for w in frames._workers]
    assert len(processes) == 2
    with frames._changed:
        assert frames._changed.wait_for(lambda: all(w.ready for w in frames._workers), timeout=60)
    for task in [Task(f, str(tmp_path)) for f in range(1, 5)]:
        frames.submit(task)
    frames.finish()
    assert written == [1, 4, 9, 16]
    assert all(p.poll() is None for p in processes)  # kept for the next bake
    again = pipeline.FramePipeline(
        square, 2, on_written=lambda out, s: written.append(out), on_failed=print, warm=pipeline_tasks.timed_warm
    )
    again.start()
    assert [w.process for w in again._workers] == processes
    again.submit(Task(5, str(tmp_path)))
    again.finish()
    assert written[-1] == 25
    other = pipeline.FramePipeline(pipeline_tasks.timed, 2, on_written=print, on_failed=print)
    started = time.perf_counter()
    other.start()  # another writer cannot use them: they end (at once: no teardown), and it starts its own
    assert [p.returncode for p in processes] == [0, 0] and time.perf_counter() - started < 5
    assert not set(w.process for w in other._workers) & set(processes)
    theirs = [w.process for w in other._workers]
    other.abort()  # a cancelled bake's workers are killed, never kept
    assert len(theirs) == 2 and all(p.poll() is not None for p in theirs) and not pipeline._pool
    big = pipeline.FramePipeline(square, 2, on_written=print, on_failed=print, frame_bytes=pipeline.KEEP_FRAME_BYTES)
    big.start()
    bigs = [w.process for w in big._workers]
    big.finish()  # frames as big as a 1024³ Tempest's: its workers end with the bake
    assert len(bigs) == 2 and all(p.poll() is not None for p in bigs) and not pipeline._pool
    small = pipeline.FramePipeline(square, 2, on_written=print, on_failed=print)
    small.start()
    small.finish()
    kept = [w.process for w in pipeline._pool]
    assert len(kept) == 2 and all(p.poll() is None for p in kept)
    pipeline.release_kept_workers()  # the add-on's unregister
    assert [p.returncode for p in kept] == [0, 0] and not pipeline._pool


def test_workers_that_cannot_start_fail_the_bake_instead_of_hanging_it(tmp_path):
    failed = []
    frames = pipeline.FramePipeline(
        square, 2, on_written=print, on_failed=failed.append, warm=pipeline_tasks.warm_fails
    )
    frames.start()
    frames.submit(Task(1, str(tmp_path)))
    frames.finish()
    assert len(failed) == 1 and isinstance(failed[0], pipeline.WorkerError)
