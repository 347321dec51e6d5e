"""Every core for a bake: frame N's grids and files are made by worker processes while the simulation steps on.

The simulation is sequential (each step needs the last), but a finished frame's work — voxelizing it, its
light table, its three files (``job.write_frame_files``) — needs only that frame's glimmers and state, and
is most of a bake's time (about 95 % at resolution 128 and more above). ``FramePipeline`` hands each
finished frame to the first idle worker process and takes the results back in frame order, so a bake with
N workers steps the simulation on one core while N frames are written on the others.

Processes, not threads: the density kernel is a long run of numpy calls on arrays of about 2¹⁸ floats, and
between them the GIL serialises threads (two threads voxelizing made a frame slower on the 2-core machine:
25 → 40 ms at resolution 128, 640 → 820 ms at 512), and the OpenVDB calls hold it. Each worker is a plain
Python started with this Python's interpreter (inside Blender, whose ``sys.executable`` may be Blender itself,
the Python bundled beside it) and this process's ``sys.path``, so it imports numpy, OpenVDB and this package
(under the same name: ``bl_ext.…`` inside Blender) without bpy. A frame goes to it pickled at once (the
simulation's arrays change with the next step), and the worker writes its files itself: only the light table
comes back.

The compiled density kernel (``core/density_compiled.py``) releases the GIL, but OpenVDB and the rest of a
frame do not, so processes stay for bakes that are not small. A small bake (``SMALL_BAKE_TILE_FRAMES``), which
starts no worker process, is written by two threads of the bake's own process instead (``writer_threads``): its
frames are mostly the kernel's time, which two threads spend side by side, and nothing is started or loaded
twice. Each worker loads the kernel once, from numba's cache (about 0.4 s: numba's
import and the load); the first bake on a machine compiles it once (about 3.5 s), the other workers waiting on
a lock for it rather than compiling it too (with the cache there, they load it side by side).

A worker's start (a Python, numpy, OpenVDB, this package, the kernel: about a second of a core) is a bake's
fixed cost, so: the workers start as the bake does (``start``, from ``BakeJob.start``) and load all of it at once
(``warm``), while the first frames are simulated; each tells it is ready before its first frame; when the bake is
done with it, it ends with ``os._exit`` (the interpreter's teardown of numba and OpenVDB took half a second,
which the bake waited for); a short bake of a small fire (SMALL_BAKE_TILE_FRAMES) starts none; and a finished
bake of frames that are not big (KEEP_FRAME_BYTES) keeps its idle workers for the next bake in this process
(``_keep``: an artist baking again), if that bake has the same Python, code, paths and environment; they end
with the add-on's unregister or the process's exit, and a cancelled or failed bake kills its workers, never
keeping them.

Every frame is made by one worker (or writer thread) alone, with the same code as a single-core bake, so the
files are the same bit for bit whatever the number of workers. How many: ``GLIMMER_FIRE_WORKERS`` (an environment
variable, e.g. for a farm node shared by several tasks), else one per core, fewer when that many frames would not
fit in memory; 1 asked for writes each frame in the caller's thread, with no worker and no writer thread. The
memory is first counted from the box the fire can reach (``core.memory.frame_bytes``); when that would allow
fewer workers, from the frames themselves (``core.memory.frame_estimate``, about a third of it): the first
frame's estimate sets how many workers start, and a frame is handed out only when it fits beside the frames in
flight.
"""

from __future__ import annotations

import atexit
import glob
import os
import pickle
import struct
import subprocess
import sys
import threading
import time
from collections import deque

WORKERS_VARIABLE = "GLIMMER_FIRE_WORKERS"
KEEP_WORKERS = True
"""A finished bake's workers stay, idle, for the next bake in this process (``_keep``)."""
KEEP_FRAME_BYTES = 3 << 29
"""Workers are kept only after a bake whose frames the box estimate (``frame_bytes``) puts under this (1.5 GiB: the
Tempest at 512 and below, not at 1024): a worker idles holding part of its biggest frame's memory (measured after
the Tempest's frames 30–31 at 256: 276 MB resident against 178 MB fresh), and a bake of big frames takes minutes,
in which a second of start is lost anyway."""
_PACKAGE = __name__.rsplit(".", 2)[0]  # this package's name: blender_fire_addon, or bl_ext.….glimmer_fire
_PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class WorkerError(RuntimeError):
    """A worker process failed in a way that cannot be handed back as the original error."""


def cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


SMALL_FRAME_TILES = 512
"""A fire that can touch fewer tiles than this makes a frame in milliseconds: starting worker processes
(about half a second each) would cost more than they save, so its frames are written in the bake's process
(``writer_threads``)."""


SMALL_BAKE_TILE_FRAMES = 100_000
"""A bake whose frames to write times the tiles its fire can touch is under this is done in a few seconds of a core
(about 2–7·10⁻⁵ s per tile and frame, measured on Quick Fire at 128 and 256 and the Tempest at 192): a second
worker, which costs about a second to start, saves less than that, so it is written in the bake's process (Quick
Fire at 128 over 24 frames is 25 000, at 256 over 10 frames 65 000; the Tempest at 192 over 24 frames 185 000)."""


WRITER_THREADS = 2
"""Threads that write a small bake's frames in the bake's own process (``writer_threads``), at most one per core."""


def _requested(requested: int | None) -> int | None:
    """``requested``, else $GLIMMER_FIRE_WORKERS as a number, else None; checked (at least 1)."""
    if requested is None:
        text = os.environ.get(WORKERS_VARIABLE, "").strip()
        if text:
            try:
                requested = int(text)
            except ValueError:
                raise ValueError(f"{WORKERS_VARIABLE} must be a whole number of workers >= 1, got {text!r}") from None
    if requested is not None and requested < 1:
        raise ValueError(f"workers must be >= 1, got {requested}")
    return requested


def _small(tiles: int | None, frames: int | None) -> bool:
    """A fire that can touch fewer than SMALL_FRAME_TILES tiles, or a bake whose tiles × frames is under
    SMALL_BAKE_TILE_FRAMES: its frames are written in the bake's process."""
    if tiles is None:
        return False
    return tiles < SMALL_FRAME_TILES or (frames is not None and tiles * frames < SMALL_BAKE_TILE_FRAMES)


def writer_threads(
    requested: int | None = None,
    frame_bytes: int | None = None,
    available: int | None = None,
    tiles: int | None = None,
    frames: int | None = None,
) -> int:
    """Threads of the bake's own process that write a small bake's frames (``worker_count`` is 1 for it), side
    by side and beside the simulation: WRITER_THREADS, at most one per core and as many frames as fit in
    ``available`` bytes; 0 (each frame written in the caller's thread, as it ends) when the workers are asked for
    (``requested``, $GLIMMER_FIRE_WORKERS: 1 means one core), on one core, or for a bake that is not small.

    Threads, not processes, for these: a worker process costs about a second of a core to start, more than a
    small bake's frames take. The density kernel releases the GIL (``core.density_compiled``: nogil) and
    takes most of a small frame's time, so two frames are voxelized at once while the bake's thread simulates
    the next; the rest of a frame (numpy's small calls, OpenVDB's) takes turns under the GIL."""
    if _requested(requested) is not None or not _small(tiles, frames):
        return 0
    count = min(WRITER_THREADS, cpu_count())
    if frame_bytes and available:
        count = min(count, int(available // frame_bytes))
    return count if count > 1 else 0


def worker_count(
    requested: int | None = None,
    frame_bytes: int | None = None,
    available: int | None = None,
    tiles: int | None = None,
    frames: int | None = None,
) -> int:
    """Workers for a bake: ``requested``, else $GLIMMER_FIRE_WORKERS, else one per core (one for a fire that
    can touch fewer than SMALL_FRAME_TILES ``tiles``, or a bake of ``frames`` whose tiles × frames is under
    SMALL_BAKE_TILE_FRAMES); at most as many as frames of ``frame_bytes`` fit in ``available`` bytes (the memory
    left besides this process)."""
    requested = _requested(requested)
    if requested is None and _small(tiles, frames):
        requested = 1
    count = requested if requested is not None else cpu_count()
    if frame_bytes and available:
        count = min(count, max(1, int(available // frame_bytes)))
    if count > 1 and python_executable() is None:
        count = 1
    return count


def python_executable() -> str | None:
    """A Python interpreter for the workers: this one, or inside Blender (whose ``sys.executable`` may be the
    Blender binary) the one bundled under ``sys.prefix``; None when there is none."""
    exe = sys.executable or ""
    if "python" in os.path.basename(exe).lower() and os.access(exe, os.X_OK):
        return exe
    version = sys.version_info
    for name in (f"python{version.major}.{version.minor}", f"python{version.major}", "python"):
        for candidate in (os.path.join(sys.prefix, "bin", name), os.path.join(sys.prefix, "bin", name + ".exe")):
            if os.path.isfile(candidate) and os.access(candidate, os.X_OK):
                return candidate
    return None


# ---------------------------------------------------------------------------------------------- messages
def _send(stream, message: bytes):
    stream.write(struct.pack("<Q", len(message)))
    stream.write(message)
    stream.flush()


def _receive(stream) -> bytes | None:
    header = stream.read(8)
    if len(header) < 8:
        return None
    (size,) = struct.unpack("<Q", header)
    data = stream.read(size)
    return data if len(data) == size else None


def _picklable_error(exc: BaseException) -> BaseException:
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:  # noqa: BLE001 - any error that does not survive pickling is handed back as text
        return WorkerError(f"{type(exc).__name__}: {exc}")


# ---------------------------------------------------------------------------------------------- worker side
_BOOT = (
    "import sys; sys.path.insert(0, sys.argv[1]); "
    "from importlib import util; "
    "spec = util.spec_from_file_location('_glimmer_fire_worker_boot', sys.argv[2]); "
    "boot = util.module_from_spec(spec); spec.loader.exec_module(boot); boot.serve()"
)


def serve():
    """A worker process's loop (started by ``_Worker``): set up from the first message, then make each frame
    it is sent and answer with the result or the error."""
    import importlib
    import traceback
    import types

    inbox = sys.stdin.buffer
    outbox = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # anything printed goes to stderr, never into the answers
    setup = pickle.loads(_receive(inbox))
    sys.path[:] = setup["sys_path"]
    # Inside Blender the package lives under bl_ext.<repository>, made up at run time: rebuild the parents.
    parts = setup["package"].split(".")
    folder = setup["package_dir"]
    for depth in range(len(parts) - 1, 0, -1):
        folder = os.path.dirname(folder)
        name = ".".join(parts[:depth])
        if name not in sys.modules:
            module = types.ModuleType(name)
            module.__path__ = [folder]
            sys.modules[name] = module
    module = importlib.import_module(setup["module"])
    write = getattr(module, setup["function"])
    started = time.perf_counter()
    if setup.get("warm"):  # load now what the first frame would (OpenVDB, the density kernel), while the bake starts
        warm_module, warm_function = setup["warm"]
        getattr(importlib.import_module(warm_module), warm_function)()
    _send(outbox, pickle.dumps(("ready", None, time.perf_counter() - started)))
    while True:
        message = _receive(inbox)
        if message is None:
            # The bake is done with this worker and every answer is sent: end without the interpreter's teardown
            # (numba's and OpenVDB's took about half a second, which the bake waited for).
            outbox.close()
            sys.stderr.flush()
            os._exit(0)
        started = time.perf_counter()
        try:
            task = pickle.loads(message)
            answer = ("ok", write(task), time.perf_counter() - started)
        except BaseException as exc:  # noqa: BLE001 - every failure goes back to the bake, which reports it
            answer = ("error", _picklable_error(exc), traceback.format_exc())
        _send(outbox, pickle.dumps(answer, protocol=pickle.HIGHEST_PROTOCOL))


# ---------------------------------------------------------------------------------------------- bake side
_pool: list = []  # idle workers a finished bake left for the next one in this process (same key), see _keep
_pool_lock = threading.Lock()


def _pool_key(python, write, warm) -> tuple:
    """What a kept worker must share with the bake that takes it: its Python, code, paths and environment (a
    changed GLIMMER_FIRE_KERNEL or GLIMMER_FIRE_WORKERS, a new sys.path: a fresh worker)."""
    warmed = None if warm is None else (warm.__module__, warm.__name__)
    return (python, write.__module__, write.__name__, warmed, tuple(sys.path), tuple(sorted(os.environ.items())))


def _take_kept(key, count: int) -> list:
    """Up to ``count`` kept workers with ``key`` (still running); the others kept are ended."""
    with _pool_lock:
        kept, _pool[:] = list(_pool), []
    taken = []
    for worker in kept:
        if worker.key == key and worker.process.poll() is None and len(taken) < count:
            taken.append(worker)
        else:
            worker.stop()
    return taken


def _keep(workers):
    """Keep idle ``workers`` for the next bake in this process (an artist baking again skips their start); they
    are ended by ``release_kept_workers`` (the add-on's unregister, the process's exit), or by a bake that cannot
    use them (``_take_kept``)."""
    with _pool_lock:
        for worker in workers:
            worker.on_answer = _kept_answer
        _pool.extend(workers)


def _kept_answer(worker, answer):
    if answer is None:  # a kept worker that ended (killed from outside): forget it
        with _pool_lock:
            if worker in _pool:
                _pool.remove(worker)


def release_kept_workers():
    """End the workers kept for the next bake (the add-on's unregister; the process's exit)."""
    with _pool_lock:
        kept, _pool[:] = list(_pool), []
    for worker in kept:
        worker.stop()


atexit.register(release_kept_workers)


class _Worker:
    def __init__(self, python: str, write, warm, on_answer):
        self.key = _pool_key(python, write, warm)
        self.process = subprocess.Popen(
            [python, "-c", _BOOT, os.path.dirname(_PACKAGE_DIR), os.path.abspath(__file__)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
        )
        _send(
            self.process.stdin,
            pickle.dumps(
                {
                    "sys_path": list(sys.path),
                    "package": _PACKAGE,
                    "package_dir": _PACKAGE_DIR,
                    "module": write.__module__,
                    "function": write.__name__,
                    "warm": None if warm is None else (warm.__module__, warm.__name__),
                }
            ),
        )
        self.frame = None  # the frame being made, or None when idle
        self.need = 0  # that frame's estimated peak (FramePipeline's estimate), 0 when not estimated
        self.ready = False  # set up and warmed: a frame sent now starts at once
        self.on_answer = on_answer
        self.reader = threading.Thread(target=self._read, name="glimmer-fire-frames", daemon=True)
        self.reader.start()

    def send(self, frame: int, payload: bytes):
        self.frame = frame
        _send(self.process.stdin, payload)

    def _read(self):
        while True:
            message = _receive(self.process.stdout)
            if message is None:
                break
            self.on_answer(self, pickle.loads(message))
        self.on_answer(self, None)  # the process ended

    def stop(self, kill=False):
        try:
            if kill:
                self.process.kill()
            self.process.stdin.close()  # a worker ends when its inbox closes
            self.process.wait(timeout=30 if kill else None)
        except (OSError, subprocess.TimeoutExpired):
            self.process.kill()
            self.process.wait()
        self.reader.join(timeout=30)
        self.process.stdout.close()


class _ThreadWriter:
    """A frame writer in the bake's own process (``writer_threads``): a thread that makes each frame it is sent
    with ``write`` and answers as a worker process does (``_Worker``)."""

    def __init__(self, write, on_answer):
        self.write = write
        self.frame = None  # the frame being made, or None when idle
        self.need = 0
        self.ready = True
        self.on_answer = on_answer
        self._inbox: deque = deque()
        self._wake = threading.Condition()
        self.thread = threading.Thread(target=self._run, name="glimmer-fire-writer", daemon=True)
        self.thread.start()

    def send(self, frame: int, task):
        self.frame = frame
        with self._wake:
            self._inbox.append(task)
            self._wake.notify()

    def _run(self):
        while True:
            with self._wake:
                self._wake.wait_for(lambda: self._inbox)
                task = self._inbox.popleft()
            if task is None:
                return
            started = time.perf_counter()
            try:
                answer = ("ok", self.write(task), time.perf_counter() - started)
            except BaseException as exc:  # noqa: BLE001 - every failure goes back to the bake, which reports it
                answer = ("error", exc, "")  # the exception as raised (no worker's traceback text to print)
            del task  # the frame's glimmers and state go now, not when the next frame comes
            self.on_answer(self, answer)

    def stop(self, wait=True):
        """End the thread once the frame it is making is made (a thread cannot be killed: after an abort the
        pipeline drops that frame's answer); ``wait``: until then. A frame sent and not yet begun is not made
        (one sent while this thread was reporting the frame before it: stopped from that report)."""
        with self._wake:
            self._inbox.clear()
            self._inbox.append(None)
            self._wake.notify()
        if wait and self.thread is not threading.current_thread():
            self.thread.join()


class FramePipeline:
    """Makes a bake's frames with ``write(task) -> output`` (``job.write_frame_files``): in ``workers``
    processes, or with one worker in ``threads`` writer threads of this process (a small bake,
    ``writer_threads``), or in the caller's thread when there are none. ``on_written(output, seconds)`` is
    called for each frame, in the order submitted (from a reader or writer thread); ``on_failed(error)`` once,
    for the first frame that failed — no frame after it is reported."""

    def __init__(
        self,
        write,
        workers: int | None = None,
        *,
        on_written,
        on_failed,
        frame_bytes=None,
        available=None,
        tiles=None,
        estimate=None,
        warm=None,
        frames=None,
    ):
        self.write = write
        self.warm = warm  # ``warm()``: run by each worker process as it starts (job.warm_worker), or None
        self.workers = worker_count(workers, frame_bytes, available, tiles, frames)
        # ``estimate(task, task_bytes)``: a frame's own peak (core.memory.frame_estimate). When the box the fire
        # can reach (``frame_bytes``) lets fewer workers run than the cores, the frames' real content decides:
        # the first frame's estimate how many workers start, and each frame is handed out only when the frames
        # in flight and it fit in ``available``.
        self._estimate = None
        self._available = available
        self._frame_bytes = frame_bytes
        if estimate is not None and frame_bytes and available:
            uncapped = worker_count(workers, None, None, tiles, frames)
            if uncapped > self.workers:
                self.workers, self._estimate = uncapped, estimate
        # A small bake, one worker: its frames written by threads of this process, or in the caller's thread.
        self.threads = writer_threads(workers, frame_bytes, available, tiles, frames) if self.workers == 1 else 0
        self.estimates: dict = {}  # frame → the estimate it was handed out with (frames estimated only)
        self.on_written = on_written
        self.on_failed = on_failed
        self._workers: list[_Worker] = []
        self._changed = threading.Condition()
        self._order: deque = deque()  # frames submitted and not yet reported, in order
        self._reports: deque = deque()  # (frame, answer) taken in frame order, to hand to on_written/on_failed
        self._delivering = False  # a reader thread is handing them over (one at a time: in order)
        self._deliverer: int | None = None  # that thread's ident (an abort from its own callback cannot wait for it)
        self._answers: dict = {}  # frame → ("ok", output, seconds) / ("error", exc, traceback)
        self._failed = False
        self._folders: set = set()
        self._started = False  # the worker processes have been started (they are started once)
        self._writers: list[_ThreadWriter] = []  # every writer thread started, joined by ``join``
        self._ended = False  # ``_end`` has run: the workers are told to end

    @property
    def several_cores(self) -> bool:
        """The frames are written beside the simulation, on more than the caller's core (writer threads or worker
        processes): a frame made alone there may take a second core (``FrameTask.kernel_threads``)."""
        return bool(self.threads) or self.workers > 1

    def start(self):
        """Start the worker processes now, as the bake starts, so that their start (a Python, numpy, OpenVDB,
        this package and the density kernel: about a second of a core each) overlaps the first frames'
        simulation instead of following it. Not when the memory decides the count from the first frame
        (``estimate``): they start with it, as many as fit. Nothing with one worker."""
        if self.workers > 1 and self._estimate is None and not self._failed:
            self._start_workers()

    def _start_workers(self):
        if self._started:
            return
        self._started = True
        if self.threads:
            self._workers = [_ThreadWriter(self.write, self._answer) for _ in range(self.threads)]
            self._writers = list(self._workers)
            return
        python = python_executable()
        kept = _take_kept(_pool_key(python, self.write, self.warm), self.workers) if KEEP_WORKERS else []
        for worker in kept:
            worker.on_answer = self._answer
        fresh = [_Worker(python, self.write, self.warm, self._answer) for _ in range(self.workers - len(kept))]
        self._workers = kept + fresh

    def submit(self, task):
        """Make ``task``'s frame, or hand it to an idle worker (waiting for one)."""
        if self._failed:
            return
        if self.workers == 1 and not self.threads:
            started = time.perf_counter()
            try:
                output = self.write(task)
            except BaseException as exc:  # noqa: BLE001 - the bake reports it and stops
                self._failed = True
                self.on_failed(exc)
                return
            self.on_written(output, time.perf_counter() - started)
            return
        payload = pickle.dumps(task, protocol=pickle.HIGHEST_PROTOCOL)  # now: the simulation steps on
        if self.threads:  # the frame as a worker process would get it: nothing shared with the simulation
            payload = pickle.loads(payload)
        need = 0
        if self._estimate is not None:
            need = int(self._estimate(task, len(payload)))
            self.estimates[task.frame] = need
            if not self._started:  # the first frame: as many workers as frames like it fit
                self.workers = min(self.workers, max(1, int(self._available // max(need, 1))))
                if self.workers == 1:
                    self._estimate = None
                    self.submit(task)
                    return
        self._start_workers()
        self._folders.add(task.folder)
        with self._changed:

            def ready():  # an idle worker, and room for this frame beside those in flight (always for one alone)
                if not self._workers:  # all ended before being sent a frame (they could not start)
                    return True
                if not any(w.frame is None for w in self._workers):
                    return False
                if self._estimate is None:
                    return True
                busy = [w.need for w in self._workers if w.frame is not None]
                return not busy or sum(busy) + need <= self._available

            self._changed.wait_for(lambda: self._failed or ready())
            if self._failed:
                return
            if not self._workers:
                self._failed = True
                failed = WorkerError(
                    "the bake's worker processes ended as they started (see the console; set GLIMMER_FIRE_WORKERS=1 "
                    "to write the frames in Blender's process)"
                )
            else:
                failed = None
                worker = next(w for w in self._workers if w.frame is None)
                self._order.append(task.frame)
                worker.need = need
                worker.send(task.frame, payload)
        if failed is not None:
            self.on_failed(failed)

    def _answer(self, worker: _Worker, answer):
        with self._changed:
            if answer is not None and answer[0] == "ready":
                worker.ready = True
                self._changed.notify_all()
                return
            frame, worker.frame = worker.frame, None
            if answer is None and worker in self._workers:  # the process ended
                self._workers.remove(worker)
            if frame is None or frame not in self._order:  # idle, or a frame dropped by abort
                if frame is not None and self.threads and self._failed:  # made after abort stopped waiting
                    self._remove_frame_files(frame)
                self._changed.notify_all()
                return
            if answer is None:
                answer = (
                    "error",
                    WorkerError(
                        "a worker process making the frame ended unexpectedly (out of "
                        "memory? lower the resolution or set GLIMMER_FIRE_WORKERS=1)"
                    ),
                    "",
                )
            self._answers[frame] = answer
            while self._order and self._order[0] in self._answers and not self._failed:
                head = self._order.popleft()
                result = self._answers.pop(head)
                self._reports.append((head, result))
                if result[0] == "error":
                    self._failed = True
                    break
            self._changed.notify_all()
            if self._delivering:  # another reader thread is handing over: it takes these too, after its own
                return
            self._delivering = True
            self._deliverer = threading.get_ident()
        self._deliver()

    def _deliver(self):
        """Hand the queued answers to on_written/on_failed in frame order, outside the lock (the callbacks may
        take the job's lock); one reader thread at a time, so two workers' frames are never reported crossed."""
        try:
            while True:
                with self._changed:
                    if not self._reports:
                        self._delivering = False
                        self._deliverer = None
                        self._changed.notify_all()
                        return
                    _, (kind, value, extra) = self._reports.popleft()
                if kind == "ok":
                    self.on_written(value, extra)
                else:
                    if extra:
                        print(extra, file=sys.stderr, flush=True)
                    self.on_failed(value)
        except BaseException:
            with self._changed:
                self._delivering = False
                self._deliverer = None
                self._changed.notify_all()
            raise

    def finish(self):
        """Wait for the frames being made and reported (their ``on_written`` returned: a kept worker's reader
        thread is not joined), then end the workers. After a failed frame, the frames made after it are removed (a
        bake's frames are always one run from its first)."""
        with self._changed:
            self._changed.wait_for(
                lambda: (
                    (not self._order and not self._reports and not self._delivering)
                    or self._failed
                    or not self._workers
                )
            )
        if self._failed:
            self.abort()
        else:
            self._end(kill=False)

    def abort(self):
        """End the workers now (a cancelled bake): frames not yet reported are dropped, with their files, so
        the frames on disk are the ones reported. A frame another thread is reporting as this is called is
        reported (its ``on_written`` has begun), and nothing is reported after this returns.

        Writer threads cannot be killed: the frames they are making are finished and reported first (a small
        bake's frame takes milliseconds), as the caller's thread would have finished them — a cancel stops at the
        next step. Called where that cannot be waited for, their frames are dropped with their files, and the
        wait is left to ``join`` (whoever ends the bake): from a writer thread (a cancel in a frame's report),
        which waits for the other writers but cannot for itself; or by Ctrl+C's handler while this thread holds
        the pipeline's lock, which a writer's answer needs: it waits for none, and each writer removes its late
        frame's files itself."""
        wait = not self._changed._is_owned()  # a writer thread's answer needs the lock to end
        if self.threads and wait and not self._on_writer_thread():
            with self._changed:
                self._changed.wait_for(
                    lambda: (not self._order and not self._reports and not self._delivering) or self._failed
                )
        with self._changed:
            self._failed = True
            dropped = list(self._order) + [w.frame for w in self._workers if w.frame is not None]
            # Frames taken in order but not yet handed over go too (reported after this returned, the bake would
            # not show them though their files stayed); a failure still waiting to be reported is kept.
            dropped += [frame for frame, answer in self._reports if answer[0] == "ok"]
            self._reports = deque(report for report in self._reports if report[1][0] != "ok")
            self._order.clear()
            self._answers.clear()
            self._changed.notify_all()
            self._changed.wait_for(lambda: not self._delivering or self._deliverer == threading.get_ident())
        self._end(kill=True, wait=wait)
        for frame in sorted(set(dropped)):
            self._remove_frame_files(frame)

    def join(self):
        """Return once the workers have been told to end (``finish`` or ``abort``, on this thread or another) and
        every writer thread has ended: no frame is made, reported or removed after this, and the frames on disk
        are the ones reported. For whoever ends the bake (an inline job's ``close``): an ``abort`` run on a writer
        thread, or holding the pipeline's lock, could not wait for them all. At once with no writer thread, or
        from one of them, or holding the lock. Never from inside ``finish`` or ``abort`` on this thread (it would
        wait for itself: the job's ``close`` sees to that)."""
        if not self._writers or self._on_writer_thread() or self._changed._is_owned():
            return
        with self._changed:
            self._changed.wait_for(lambda: self._ended)
        for writer in self._writers:
            writer.thread.join()

    def _on_writer_thread(self) -> bool:
        return any(writer.thread is threading.current_thread() for writer in self._writers)

    def _remove_frame_files(self, frame: int):
        for folder in self._folders:
            for pattern in (
                f"fire_{frame:04d}.vdb",
                f".fire_{frame:04d}.vdb.*.tmp",
                f"state_{frame:04d}.npz*",
                f"lights_{frame:04d}.npz*",
                f"embers_{frame:04d}.csv",
                f".embers_{frame:04d}.csv.*.tmp",
            ):
                for path in glob.glob(os.path.join(glob.escape(folder), pattern)):
                    try:
                        os.remove(path)
                    except OSError:
                        pass

    def _end(self, kill: bool, wait: bool = True):
        with self._changed:
            workers, self._workers = self._workers, []
            self._ended = True
            self._changed.notify_all()
        if self.threads:  # writer threads: never kept (starting one costs nothing)
            for writer in workers:
                writer.stop(wait=wait)
            return
        if not kill and KEEP_WORKERS and (self._frame_bytes or 0) < KEEP_FRAME_BYTES:  # idle, for the next bake
            idle = [w for w in workers if w.frame is None and w.process.poll() is None]
            _keep(idle)
            workers = [w for w in workers if w not in idle]
        for worker in workers:
            worker.stop(kill=kill)
