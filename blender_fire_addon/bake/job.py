"""A bake's worker: steps the simulation, voxelizes finished frames, writes them. It never touches bpy,
so it can run in its own thread while the main thread gathers the next steps from the scene (the modal
bake), or inline, step by step, on the main thread (headless bakes).

The main thread ``submit``s one ``StepInput`` (``scene.inputs``) per simulation step, in order; a step that ends a
frame to write carries that frame's number and its density and light settings. For every finished frame the job writes,
each file atomically (a partial file is never visible under its final name):

* ``fire_####.vdb`` — the fire's flame grid and the heat, temperature and velocity grids the cache options ask
  for, and the smoke's density grid when the fire smokes;
* ``state_####.npz`` — the simulation state after the frame, so a bake can later resume from it (the cache
  options say which frames keep theirs once the bake has gone past them: the newest always has one);
* ``lights_####.npz`` — the frame's light table (positions, powers, colours);
* ``embers_####.csv`` — the frame's embers (bake/ember_points.py), once the fire has shed any: from then on every
  frame has one, empty or not.

Frames finish in order, so the finished frames are always the consecutive run ``outputs``. ``cancel``
stops at the next step; an error stops the job and is kept in ``error``. Either way every finished frame
stays valid.
"""

from __future__ import annotations

import os
import queue
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from ..core import (
    DensitySettings,
    GridSpec,
    LightSums,
    Simulation,
    SparseVolume,
    density_compiled,
    memory,
    smoke_grid,
    voxelize_slabs,
    voxelize_smoke,
)
from ..core.metrics import sides_reached
from ..scene.inputs import StepInput, apply_step
from . import ember_points, pipeline, vdb_io
from . import folder as bake_folder
from .cache_options import CacheOptions


@dataclass
class FrameOutput:
    frame: int
    vdb_path: str
    light_positions: np.ndarray  # (L, 3)
    light_powers: np.ndarray  # (L,)
    light_colours: np.ndarray  # (L, 3)
    glimmers: int
    seconds: dict = field(default_factory=dict)
    sides: frozenset = frozenset()  # the box's sides its flames reach (core.metrics.sides_reached): cut off there


class BakeJob:
    """One domain's bake. Thread-safe where it says so; everything else belongs to the worker thread.

    ``threaded=False`` does each step on the caller's thread inside ``submit`` (same code, same files):
    for bakes that need no responsive interface, where handing steps to a thread costs more than the
    overlap with scene reading gains.
    """

    def __init__(
        self,
        simulation: Simulation,
        grid: GridSpec,
        folder: str,
        *,
        object_matrix=None,
        metadata: dict | None = None,
        max_pending_steps: int = 64,
        threaded: bool = True,
        on_frame=None,
        light_bounds=None,
        cache: CacheOptions | None = None,
        frame_range: tuple | None = None,
        workers: int | None = None,
        frames_to_write: int | None = None,
    ):
        self.simulation = simulation
        self.grid = grid
        self.light_bounds = light_bounds  # the light table's box, fixed for the bake (core.lights.light_bounds)
        self.folder = folder
        self.object_matrix = None if object_matrix is None else np.asarray(object_matrix, np.float64)
        self.metadata = dict(metadata or {})
        self._inputs: queue.Queue = queue.Queue(maxsize=max_pending_steps)
        self._cancel = threading.Event()
        self._thread = threading.Thread(target=self._run, name="glimmer-fire-bake", daemon=True)
        self._lock = threading.Lock()
        self._progress = threading.Condition(self._lock)
        self._wake_at: int | None = None  # pending-step count a waiting main thread wants to hear about
        self._outputs: list[FrameOutput] = []
        self.capped_frames: list[int] = []  # frames whose steps met the glimmer cap (births turned away)
        self._capped_births = simulation.capped_births
        self.error: BaseException | None = None
        self.steps_submitted = 0
        self.steps_done = 0
        self.core_seconds = 0.0
        self.threaded = threaded
        self._closed = False  # no more steps will come (inline jobs end there)
        self._closing: int | None = None  # the thread closing it now (its frames end in that close)
        self.on_frame = on_frame  # called with each FrameOutput as it is written (progress reports)
        self.cache = cache or CacheOptions()
        # (first, last) frame of the whole bake: where state files "every N frames" count from, and its end.
        self.frame_range = frame_range
        self._unkept_state: int | None = None  # the frame whose state file goes once the next one is written
        self._writes_embers = False  # once the fire sheds embers, every later frame gets an ember file
        # Frames are written by worker processes while the simulation steps on (None: as many as the cores
        # and the memory allow, pipeline.worker_count), by writer threads for a small bake
        # (pipeline.writer_threads), or here with workers=1 asked for.
        tiles = fire_tiles(simulation, grid, light_bounds)
        self._frames = pipeline.FramePipeline(
            write_frame_files,
            workers,
            on_written=self._publish,
            on_failed=self._frame_failed,
            tiles=tiles,
            frame_bytes=memory.frame_bytes(grid, tiles, *frame_grids(self.cache, simulation)),
            available=memory.available_bytes(),
            estimate=frame_estimate,
            warm=warm_worker,
            frames=frames_to_write,  # a short bake of a small fire: in this process (pipeline.SMALL_BAKE_TILE_FRAMES)
        )

    # ------------------------------------------------------------------ main-thread API
    def start(self):
        if self._frames.workers == 1:  # the frames are voxelized in this process: its kernel loads beside the steps
            density_compiled.load_in_background()
        self._frames.start()  # the worker processes start while the first frames are simulated
        if self.threaded:
            self._thread.start()

    def submit(self, step: StepInput, timeout: float | None = None) -> bool:
        """Queue the next step (inline jobs: do it now). Blocks while ``max_pending_steps`` are waiting (up
        to ``timeout``); returns False if it could not queue (full, or the job has stopped)."""
        if not self.is_running:
            return False
        if not self.threaded:
            self.steps_submitted += 1
            self._process(step)
            return True
        try:
            self._inputs.put(step, timeout=timeout)
        except queue.Full:
            return False
        self.steps_submitted += 1
        return True

    def close(self):
        """No more steps: the worker ends after the queued ones (an inline job: once its frames are written, also
        after an error stopped it: its writer threads or worker processes end here). Called again on an inline job,
        it returns once its writer threads have ended: a cancel from a frame's report ends the frames on that
        frame's writer thread, which cannot wait for itself, so the bake's own thread waits here (``finish``). Not
        when this thread is closing it already (Ctrl+C's handler cancelling while the frames end): it waits after."""
        if self._closed:
            if not self.threaded and self._closing != threading.get_ident():
                self._frames.join()
            return
        self._closing = threading.get_ident()  # before _closed: a close nested in this one must not wait for it
        self._closed = True
        try:
            if self.threaded:
                self._put_sentinel()
            else:
                self._end_frames()
                self._frames.join()
        finally:
            self._closing = None

    def cancel(self):
        """Stop at the next step; the frames finished so far stay."""
        self._cancel.set()
        self.close()

    def _put_sentinel(self):
        while self._thread.is_alive():
            try:
                self._inputs.put(None, timeout=0.05)
                return
            except queue.Full:
                try:  # a cancelled job drops its queued steps to make room
                    if self._cancel.is_set():
                        self._inputs.get_nowait()
                except queue.Empty:
                    pass

    def wait_until_pending_at_most(self, steps: int, timeout: float | None = None) -> bool:
        """Wait until at most ``steps`` submitted steps are still to do (or the worker has ended).

        The worker wakes the waiter only once that is true: waking it after every step cost the worker
        25-40 % of its speed (each wake-up takes the GIL and the cache away from it)."""
        if not self.threaded:
            return True
        with self._progress:
            self._wake_at = steps
            try:
                return self._progress.wait_for(
                    lambda: self.pending_steps <= steps or not self._thread.is_alive(), timeout
                )
            finally:
                self._wake_at = None

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the worker to end; True when it has."""
        if not self.threaded:
            return not self.is_running
        self._thread.join(timeout)
        return not self._thread.is_alive()

    @property
    def is_running(self) -> bool:
        if not self.threaded:
            return not (self._closed or self.error is not None)
        return self._thread.is_alive() or not self._thread.ident

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    @property
    def pending_steps(self) -> int:
        return self.steps_submitted - self.steps_done

    @property
    def outputs(self) -> list[FrameOutput]:
        """The finished frames so far, in order (a copy)."""
        with self._lock:
            return list(self._outputs)

    # ------------------------------------------------------------------ worker thread
    def _run(self):
        try:
            while not self._cancel.is_set() and self.error is None:
                step = self._inputs.get()
                if step is None or self._cancel.is_set():
                    break
                if not self._process(step):
                    break
        finally:
            self._end_frames()
            with self._progress:
                self._progress.notify_all()

    def _end_frames(self):
        """Wait for the frames still being written (a cancelled job drops them), then end the workers."""
        if self._cancel.is_set():
            self._frames.abort()
        else:
            self._frames.finish()

    def _process(self, step: StepInput) -> bool:
        """One step; False when it failed (the error is kept, the finished frames stay)."""
        try:
            self._step(step)
        except KeyboardInterrupt:  # Ctrl+C inside a step of an inline job: a cancel, not a failure
            self.cancel()
            return False
        except BaseException as exc:  # the main thread reports it
            self.error = exc
            return False
        with self._progress:
            self.steps_done += 1
            if self._wake_at is not None and self.pending_steps <= self._wake_at:
                self._progress.notify_all()
        return True

    def _step(self, step: StepInput):
        clock = time.perf_counter
        t0 = clock()
        apply_step(self.simulation, step)
        self.simulation.step(step.settings)
        t1 = clock()
        if step.frame is None:
            self.core_seconds += t1 - t0
            return
        self._finish_frame(step, t1 - t0)

    def _finish_frame(self, step: StepInput, step_seconds: float):
        clock = time.perf_counter
        t0 = clock()
        frame = self.simulation.frame()
        sim = self.simulation
        if sim.capped_births > self._capped_births:
            self._capped_births = sim.capped_births
            with self._lock:
                self.capped_frames.append(int(step.frame))
        self._writes_embers = self._writes_embers or sim.settings.embers.enabled or len(sim.embers) > 0
        task = FrameTask(
            frame=int(step.frame),
            glimmers=frame,
            folder=self.folder,
            # The frame's grid and file space: the domain where it is at that frame (it may move during a bake).
            grid=self.grid if step.grid is None else step.grid,
            object_matrix=self.object_matrix if step.domain_matrix is None else step.domain_matrix,
            density=step.density,
            lights=step.lights,
            light_bounds=self.light_bounds,
            flame_thickness=step.density.thickness * self.simulation.scale,
            cache=self.cache,
            smoke=self.simulation.smoke_frame() if self.simulation.settings.smoke.enabled else None,
            smoke_settings=self.simulation.settings.smoke,
            obstacles=tuple(self.simulation.obstacles),
            embers=sim.ember_frame() if self._writes_embers else None,
            metadata={
                **self.metadata,
                "frame": int(step.frame),
                "glimmers": int(len(frame)),
                "time": float(frame.time),
            },
            state=self.simulation.state_dict(),
            step_seconds=step_seconds,
            # A state file the cache options drop once the next frame's is written is stored, not deflated.
            state_kept=self.cache.keeps_state(int(step.frame), *(self.frame_range or (step.frame, step.frame))),
            # The bake's last frame is made while at most one other is: its kernel takes the core the simulation
            # and that frame leave (a bake that writes on several cores only).
            kernel_threads=2 if self._frames.several_cores and self._last_frame(step.frame) else 1,
        )
        self.core_seconds += step_seconds + (clock() - t0)
        self._frames.submit(task)  # written here, or by the pipeline's worker processes (bake/pipeline.py)

    def _last_frame(self, frame: int) -> bool:
        return self.frame_range is not None and int(frame) >= self.frame_range[1]

    def _publish(self, output: FrameOutput, core_seconds: float):
        """A frame is written (frames arrive in order): keep it, drop the previous frame's state file if the cache
        options do not keep it, and tell ``on_frame``."""
        self._drop_passed_state(output.frame)
        with self._lock:
            self.core_seconds += core_seconds
            self._outputs.append(output)
        if self.on_frame is not None:
            self.on_frame(output)

    def drop_state_when_passed(self, frame: int):
        """``frame``'s state file (written by an earlier bake into this folder, which this job resumes from) goes
        once the next frame's is written, unless the cache options keep it."""
        first, last = self.frame_range or (frame, frame)
        if not self.cache.keeps_state(frame, first, last):
            self._unkept_state = frame

    def _drop_passed_state(self, frame: int):
        """``frame``'s state file is written: the previous frame's goes if the cache options do not keep it
        (only a file this job wrote, or was told to drop: a shared folder's other parts keep theirs)."""
        if self._unkept_state is not None:
            try:
                os.remove(bake_folder.state_file(self.folder, self._unkept_state))
            except FileNotFoundError:
                pass
        first, last = self.frame_range or (frame, frame)
        self._unkept_state = None if self.cache.keeps_state(frame, first, last) else frame

    def _frame_failed(self, error: BaseException):
        """A frame could not be written: the job stops stepping (the frames before it stay)."""
        if self.error is None:
            self.error = error


@dataclass
class FrameTask:
    """Everything one frame's files are made from, taken as its last step ends (the simulation steps on)."""

    frame: int
    glimmers: object  # core.GlimmerFrame
    grid: GridSpec
    object_matrix: np.ndarray | None
    density: object  # core.DensitySettings
    lights: object  # core.LightTableSettings
    light_bounds: tuple | None
    flame_thickness: float  # metres: the glimmers' thickness at the fire's size (the lights' flame sheet)
    cache: CacheOptions
    smoke: object | None  # core.SmokeFrame, None when the fire does not smoke
    smoke_settings: object  # core.SmokeSettings
    obstacles: tuple  # core obstacles where they are at the frame (their density shadow)
    embers: object | None  # core.EmberFrame, None when the fire has shed none
    metadata: dict
    state: dict  # Simulation.state_dict() after the frame
    folder: str
    step_seconds: float = 0.0
    state_kept: bool = True  # the cache options keep the state file once the bake has gone past the frame
    kernel_threads: int = 1  # threads of the density kernel (core.voxelize_slabs): 2 for a bake's last frame


def write_frame_files(task: FrameTask) -> FrameOutput:
    """Voxelize one frame and write its files (no bpy: runs in the bake's worker thread or in a worker
    process of bake/pipeline.py). The grids are made and written slab by slab, so a frame of any size needs
    only one slab's sums besides the file's grids."""
    clock = time.perf_counter
    t0 = clock()
    stats = {}
    lights = LightSums(
        task.grid, task.lights, frame=task.frame, bounds=task.light_bounds, flame_thickness=task.flame_thickness
    )

    sides = set()

    def pieces():  # each slab goes into the light table as it goes into the file
        written = False
        for piece in voxelize_slabs(
            task.glimmers,
            task.grid,
            task.density,
            stats=stats,
            obstacles=task.obstacles,
            velocity="velocity" in task.cache.grids,  # only the file uses it (the lights do not)
            kernel_threads=task.kernel_threads,
        ):
            lights.add(piece)
            sides.update(sides_reached(piece))
            written = True
            yield piece
        if not written:
            yield SparseVolume.empty(task.grid)

    smoke = None
    if task.smoke is not None:
        smoke = voxelize_smoke(task.smoke, smoke_grid(task.grid, task.smoke_settings), task.smoke_settings)
    vdb_path = bake_folder.frame_file(task.folder, task.frame)
    cache = task.cache
    vdb_io.write_frame(
        vdb_path,
        pieces(),
        task.metadata,
        object_matrix=task.object_matrix,
        half_float=cache.half_float,
        grids=cache.grids,
        clip=cache.clip,
        smoke=smoke,
        flame_bits=cache.flame_bits,
    )
    if task.embers is not None:  # before the light table: a frame is finished once its light table is there
        ember_points.write_embers(bake_folder.embers_file(task.folder, task.frame), task.embers, task.object_matrix)
    t1 = clock()
    table = lights.table()
    t2 = clock()
    bake_folder.write_npz(bake_folder.state_file(task.folder, task.frame), task.state, compressed=task.state_kept)
    bake_folder.write_npz(
        bake_folder.lights_file(task.folder, task.frame),
        {"positions": table.positions, "powers": table.powers, "colours": table.colours},
    )
    t3 = clock()
    voxelize_seconds = sum(stats.get("seconds", {}).values())
    seconds = {
        "simulate": task.step_seconds,
        "voxelize": voxelize_seconds,
        "lights": t2 - t1,
        "write": (t1 - t0 - voxelize_seconds) + (t3 - t2),
    }
    return FrameOutput(
        task.frame,
        vdb_path,
        table.positions,
        table.powers,
        table.colours,
        len(task.glimmers),
        seconds,
        frozenset(sides),
    )


def warm_worker():
    """What a worker process loads before its first frame (``pipeline.FramePipeline``'s ``warm``): OpenVDB and the
    density kernel (numba's import and its cache: about half a second), while the bake's first frames are still
    being simulated."""
    vdb_io.load_openvdb()
    density_compiled.slab_kernel()


def frame_grids(cache: CacheOptions, simulation: Simulation) -> tuple:
    """What a frame holds in memory, for ``core.memory.frame_bytes``: the cache's grids, and the smoke grid's
    voxel size in fire voxels (None: the fire does not smoke)."""
    smoke = simulation.settings.smoke
    return cache.grids, (smoke.resolution_divisor if smoke.enabled else None)


def frame_estimate(task: FrameTask, task_bytes: int = 0) -> int:
    """Peak bytes of making ``task``'s frame (``core.memory.frame_estimate``), from its glimmers and smoke."""
    return memory.frame_estimate(
        task.glimmers,
        task.grid,
        task.density,
        task.cache.grids,
        task.cache.clip,
        task.smoke,
        task.smoke_settings,
        task_bytes=task_bytes,
    )


def fire_tiles(simulation: Simulation, grid: GridSpec, fire_box=None, density=None) -> int:
    """Tiles of 8³ voxels the fire can touch (``core.memory.touched_tiles``): how big its frames can get."""
    fire = simulation.settings
    return memory.touched_tiles(
        grid, fire_box, fire.max_glimmers, density or DensitySettings(), memory.chain_length(fire)
    )
