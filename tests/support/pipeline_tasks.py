"""Frame writers for the pipeline's tests (imported by name in its worker processes, like job.write_frame_files)."""

import time
from dataclasses import dataclass


@dataclass
class Task:
    frame: int
    folder: str
    seconds: float = 0.0
    fail: bool = False


def square(task: Task):
    """Sleeps ``task.seconds`` (so later frames can finish first), then answers frame²; fails when asked."""
    time.sleep(task.seconds)
    if task.fail:
        raise ValueError(f"frame {task.frame} cannot be written")
    return task.frame**2


def timed(task: Task):
    """``square``, noting when the frame was made (its start and end, in ``task.folder``/time_<frame>.txt)."""
    started = time.time()
    answer = square(task)
    with open(f"{task.folder}/time_{task.frame}.txt", "w") as handle:
        handle.write(f"{started} {time.time()}")
    return answer


def warm_fails():
    """A worker's warm-up that fails (as a worker that cannot import what it needs)."""
    raise ImportError("this worker cannot start")


def timed_warm():
    """A worker's warm-up that takes a moment (as loading the density kernel does)."""
    time.sleep(0.2)
