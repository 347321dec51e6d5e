"""The pipeline's workers from the frames' own memory (issue 29, bake/pipeline.py): when the box the fire can reach
(``frame_bytes``) would allow one worker, the frames' estimates decide how many start and when a frame is handed
out."""

from blender_fire_addon.bake import pipeline
from tests.support.pipeline_tasks import Task, square, timed

GB = 1 << 30


def _times(folder, frame):
    return tuple(float(v) for v in (folder / f"time_{frame}.txt").read_text().split())


def _overlap(folder, a, b):
    (a0, a1), (b0, b1) = _times(folder, a), _times(folder, b)
    return a0 < b1 and b0 < a1


def _pipeline(estimates, written, workers=2):
    return pipeline.FramePipeline(
        timed,
        workers,
        on_written=lambda out, s: written.append(out),
        on_failed=print,
        frame_bytes=3 * GB,  # the box: one frame of 3 GB in 4 GB free
        available=4 * GB,
        estimate=lambda task, task_bytes: estimates[task.frame],
    )


def test_the_box_alone_would_run_one_worker():
    assert pipeline.worker_count(2, frame_bytes=3 * GB, available=4 * GB) == 1
    frames = pipeline.FramePipeline(square, 2, on_written=print, on_failed=print, frame_bytes=3 * GB, available=4 * GB)
    assert frames.workers == 1  # no estimate: as before


def test_frames_that_fit_run_on_two_workers(tmp_path):
    written = []
    frames = _pipeline({f: GB for f in range(1, 5)}, written)
    assert frames.workers == 2
    for f in range(1, 5):
        frames.submit(Task(f, str(tmp_path), seconds=0.5))
    assert len(frames._workers) == 2
    frames.finish()
    assert written == [1, 4, 9, 16]
    assert frames.estimates == {f: GB for f in range(1, 5)}
    assert _overlap(tmp_path, 1, 2) and _overlap(tmp_path, 3, 4)  # two at a time


def test_a_first_frame_too_big_for_two_writes_every_frame_here(tmp_path):
    written = []
    frames = _pipeline({1: 3 * GB, 2: GB}, written)
    frames.submit(Task(1, str(tmp_path)))
    assert frames.workers == 1 and not frames._workers  # no worker process: in this thread, as the box says
    frames.submit(Task(2, str(tmp_path)))
    frames.finish()
    assert written == [1, 4]


def test_a_frame_that_does_not_fit_beside_the_one_in_flight_waits_for_it(tmp_path):
    for second, waits in ((GB, False), (3.5 * GB, True)):
        folder = tmp_path / str(second)
        folder.mkdir()
        written = []
        frames = _pipeline({1: GB, 2: second, 3: GB}, written)
        frames.submit(Task(1, str(folder), seconds=1.0))
        frames.submit(Task(2, str(folder), seconds=0.5))  # 1 + 3.5 GB > 4 GB: only once frame 1 is done
        frames.submit(Task(3, str(folder)))
        frames.finish()
        assert written == [1, 4, 9]
        assert _overlap(folder, 1, 2) != waits
