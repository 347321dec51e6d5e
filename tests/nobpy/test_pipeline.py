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


def _small_pipeline(written, failed, write=square):
    """A pipeline for a small bake (one worker, chosen by its size, not asked for): its writer threads."""
    return pipeline.FramePipeline(
        write, None, on_written=lambda out, s: written.append(out), on_failed=failed.append, tiles=100, frames=24
    )


def test_a_small_bake_is_written_by_threads_of_its_own_process_in_frame_order(tmp_path, monkeypatch):
    monkeypatch.delenv(pipeline.WORKERS_VARIABLE, raising=False)
    monkeypatch.setattr(pipeline, "cpu_count", lambda: 2)
    written, failed = [], []
    frames = _small_pipeline(written, failed, pipeline_tasks.timed)
    assert frames.workers == 1 and frames.threads == 2
    for task in [Task(f, str(tmp_path), seconds=0.3 if f % 2 else 0.0) for f in range(1, 7)]:
        frames.submit(task)
    frames.finish()
    assert written == [f * f for f in range(1, 7)] and failed == []
    assert all(isinstance(w, pipeline._ThreadWriter) for w in frames._workers) or not frames._workers
    assert not pipeline._pool  # no process started, none kept
    spans = [tuple(map(float, (tmp_path / f"time_{f}.txt").read_text().split())) for f in (1, 2)]
    assert spans[1][0] < spans[0][1]  # frame 2 was made while frame 1 was
    assert not [t for t in threading.enumerate() if t.name == "glimmer-fire-writer"]  # ended with the bake


def test_a_failed_frame_of_the_writer_threads_is_reported_once_and_nothing_after_it(tmp_path, monkeypatch):
    monkeypatch.delenv(pipeline.WORKERS_VARIABLE, raising=False)
    monkeypatch.setattr(pipeline, "cpu_count", lambda: 2)
    written, failed = [], []
    frames = _small_pipeline(written, failed)
    for task in [Task(f, str(tmp_path), fail=f == 3, seconds=0.2 if f == 2 else 0.0) for f in range(1, 6)]:
        frames.submit(task)
    frames.finish()
    assert written == [1, 4]
    assert len(failed) == 1 and isinstance(failed[0], ValueError) and "frame 3" in str(failed[0])


def test_abort_of_the_writer_threads_finishes_and_reports_the_frames_in_flight(tmp_path, monkeypatch):
    """A cancelled small bake: a thread cannot be killed, so the frames being made are finished and reported (a
    cancel stops at the next step, as in the caller's thread), and the threads end."""
    monkeypatch.delenv(pipeline.WORKERS_VARIABLE, raising=False)
    monkeypatch.setattr(pipeline, "cpu_count", lambda: 2)
    written, failed = [], []
    frames = _small_pipeline(written, failed)
    frames.submit(Task(1, str(tmp_path)))
    frames.submit(Task(2, str(tmp_path), seconds=0.5))
    frames.submit(Task(3, str(tmp_path), seconds=0.2))  # waits for a writer: frame 1's
    frames.abort()
    assert written == [1, 4, 9] and failed == []
    assert not [t for t in threading.enumerate() if t.name == "glimmer-fire-writer"]
    frames.submit(Task(4, str(tmp_path)))  # nothing after the abort
    assert written == [1, 4, 9]


def test_writer_threads_only_for_a_small_bake_not_asked_for_and_on_more_than_one_core(monkeypatch):
    monkeypatch.delenv(pipeline.WORKERS_VARIABLE, raising=False)
    monkeypatch.setattr(pipeline, "cpu_count", lambda: 8)
    assert pipeline.writer_threads(tiles=1024, frames=24) == pipeline.WRITER_THREADS
    assert pipeline.writer_threads(tiles=100) == pipeline.WRITER_THREADS  # a small fire, however long the bake
    assert pipeline.writer_threads(tiles=7728, frames=24) == 0  # the Tempest at 192: worker processes
    assert pipeline.writer_threads(1, tiles=1024, frames=24) == 0  # one worker asked for: the caller's thread
    assert pipeline.writer_threads(tiles=1024, frames=24, frame_bytes=3 << 30, available=5 << 30) == 0
    monkeypatch.setenv(pipeline.WORKERS_VARIABLE, "1")  # a farm node's share: one core
    assert pipeline.writer_threads(tiles=1024, frames=24) == 0
    monkeypatch.delenv(pipeline.WORKERS_VARIABLE)
    monkeypatch.setattr(pipeline, "cpu_count", lambda: 1)
    assert pipeline.writer_threads(tiles=1024, frames=24) == 0


def test_abort_from_inside_the_pipelines_lock_does_not_wait_and_the_writer_removes_its_frame(tmp_path, monkeypatch):
    """Ctrl+C's handler may cancel while the bake's thread is inside ``submit`` (holding the pipeline's lock, which
    a writer thread's answer needs): abort returns at once, and the frame in flight, once made, goes with its files."""
    monkeypatch.delenv(pipeline.WORKERS_VARIABLE, raising=False)
    monkeypatch.setattr(pipeline, "cpu_count", lambda: 2)
    written, failed = [], []
    frames = _small_pipeline(written, failed, pipeline_tasks.timed)
    frames.submit(Task(1, str(tmp_path), seconds=0.5))
    made = tmp_path / "time_1.txt"  # what the frame's writer leaves (as a frame's files)
    frames._folders = {str(tmp_path)}
    monkeypatch.setattr(frames, "_remove_frame_files", lambda frame: made.unlink(missing_ok=True))
    with frames._changed:
        started = time.perf_counter()
        frames.abort()
        assert time.perf_counter() - started < 0.4
    deadline = time.perf_counter() + 30
    while [t for t in threading.enumerate() if t.name == "glimmer-fire-writer"] and time.perf_counter() < deadline:
        time.sleep(0.05)
    assert written == [] and failed == [] and not made.exists()


def test_an_abort_from_a_report_is_waited_for_by_join_with_the_frame_in_flight_made_and_removed(tmp_path, monkeypatch):
    """A cancel in a frame's report aborts on that frame's writer thread, which cannot wait for itself: ``join``
    (the bake's own thread, ending it) returns only once both writer threads have ended and the other one's frame,
    made after the abort, is gone with its files."""
    monkeypatch.delenv(pipeline.WORKERS_VARIABLE, raising=False)
    monkeypatch.setattr(pipeline, "cpu_count", lambda: 2)
    written, failed, aborted_on = [], [], []

    def report(out, seconds):
        written.append(out)
        aborted_on.append(threading.current_thread().name)
        frames.abort()

    frames = pipeline.FramePipeline(
        pipeline_tasks.timed, None, on_written=report, on_failed=failed.append, tiles=100, frames=24
    )
    made = tmp_path / "time_2.txt"  # what frame 2's writer leaves (as a frame's files), after the abort
    monkeypatch.setattr(frames, "_remove_frame_files", lambda frame: (tmp_path / f"time_{frame}.txt").unlink(True))
    frames.submit(Task(1, str(tmp_path), seconds=0.2))
    frames.submit(Task(2, str(tmp_path), seconds=0.6))
    frames._folders = {str(tmp_path)}
    frames.join()
    assert not [t for t in threading.enumerate() if t.name == "glimmer-fire-writer"]
    assert written == [1] and aborted_on == ["glimmer-fire-writer"] and failed == [] and not made.exists()
    assert (tmp_path / "time_1.txt").exists()  # the frame reported stays
