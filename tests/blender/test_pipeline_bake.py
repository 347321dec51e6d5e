"""A bake whose frames are written by worker processes (bake/pipeline.py) writes exactly the files of the
single-core bake: the same grids, bit for bit, the same states, light tables and ember files."""

import bpy
import numpy as np

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake import pipeline
from blender_fire_addon.bake.job import BakeJob
from blender_fire_addon.bake.session import BakeSession
from tests.support.blender_scenes import add_sphere, moving_sphere_fire, quick_fire
from tests.support.kernels import require_numba, use_kernel


def _bake(cache_dir, workers, monkeypatch, kernel=None, seed=3):
    monkeypatch.setenv(pipeline.WORKERS_VARIABLE, str(workers))
    if kernel:
        use_kernel(monkeypatch, kernel)  # the worker processes inherit it
    domain = moving_sphere_fire(cache_dir / f"{workers}{kernel or ''}", seed=seed)  # the workers write every file
    session = BakeSession.start(bpy.context, domain, threaded=workers > 2)  # the modal bake's thread too
    assert session.job._frames.workers == workers
    outcome = session.run()
    assert outcome.complete and outcome.frames == (1, 6), outcome
    return session.folder


def _grids(openvdb, path):
    grids, metadata = openvdb.readAll(str(path))
    out = {"file": dict(metadata)}
    for grid in grids:
        if grid.activeVoxelCount() == 0:  # e.g. the first frames' smoke
            out[grid.name] = 0
            continue
        lo, hi = grid.evalActiveVoxelBoundingBox()
        values = np.zeros(
            tuple(h - l + 1 for l, h in zip(lo, hi)) + ((3,) if "vec3" in grid.valueTypeName else ()), np.float32
        )
        grid.copyToArray(values, ijk=lo)
        out[grid.name] = (
            grid.activeVoxelCount(),
            tuple(lo),
            values.tobytes(),
            [tuple(grid.transform.indexToWorld(p)) for p in ((0, 0, 0), (1, 2, 3))],
        )
    del grids
    return out


def test_worker_processes_write_the_single_core_bake_bit_for_bit(addon, cache_dir, openvdb, monkeypatch):
    single = _bake(cache_dir, 1, monkeypatch)
    for workers in (2, 3):
        parallel = _bake(cache_dir, workers, monkeypatch)
        for frame in range(1, 7):
            assert _grids(openvdb, bake_folder.frame_file(single, frame)) == _grids(
                openvdb, bake_folder.frame_file(parallel, frame)
            ), (workers, frame)
            for name in (bake_folder.state_file, bake_folder.lights_file):
                a, b = bake_folder.read_npz(name(single, frame)), bake_folder.read_npz(name(parallel, frame))
                assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a), (workers, frame)
            with (
                open(bake_folder.embers_file(single, frame), "rb") as a,
                open(bake_folder.embers_file(parallel, frame), "rb") as b,
            ):
                assert a.read() == b.read(), (workers, frame)
    with open(bake_folder.embers_file(single, 6)) as embers:
        assert len(embers.readlines()) > 1  # some embers to compare


def test_worker_processes_with_the_compiled_kernel_write_the_single_core_bake_bit_for_bit(
    addon, cache_dir, openvdb, monkeypatch
):
    """The compiled density kernel forced (core/density_compiled.py: a failure raises, no silent numpy), in
    the bake's thread and in two worker processes: the same files, bit for bit."""
    require_numba()
    single = _bake(cache_dir, 1, monkeypatch, kernel="compiled")
    parallel = _bake(cache_dir, 2, monkeypatch, kernel="compiled")
    for frame in range(1, 7):
        assert _grids(openvdb, bake_folder.frame_file(single, frame)) == _grids(
            openvdb, bake_folder.frame_file(parallel, frame)
        ), frame


def test_workers_kept_from_a_bake_write_a_later_bake_as_fresh_workers_do(addon, cache_dir, openvdb, monkeypatch):
    """A finished bake leaves its idle workers for the next one in the same Blender (pipeline._keep): after baking
    another fire, the same processes write the bake bit for bit as fresh ones did (no state kept between bakes)."""
    pipeline.release_kept_workers()
    fresh = _bake(cache_dir, 2, monkeypatch)
    kept = sorted(w.process.pid for w in pipeline._pool)
    assert len(kept) == 2
    _bake(cache_dir, 2, monkeypatch, seed=8)  # another fire in between, by the same workers
    again = _bake(cache_dir, 2, monkeypatch)
    assert sorted(w.process.pid for w in pipeline._pool) == kept and again != fresh
    for frame in range(1, 7):
        assert _grids(openvdb, bake_folder.frame_file(fresh, frame)) == _grids(
            openvdb, bake_folder.frame_file(again, frame)
        ), frame
        for name in (bake_folder.state_file, bake_folder.lights_file):
            a, b = bake_folder.read_npz(name(fresh, frame)), bake_folder.read_npz(name(again, frame))
            assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a), frame
    processes = [w.process for w in pipeline._pool]
    pipeline.release_kept_workers()
    assert all(p.poll() is not None for p in processes)


def test_an_inline_bake_stopped_by_an_error_ends_its_worker_processes(addon, cache_dir, monkeypatch):
    """A headless bake (the engine inline) whose step fails keeps the frames before it, and its pipeline ends
    there: its workers are ended or kept idle for the next bake, never left running with the bake gone."""
    pipeline.release_kept_workers()
    monkeypatch.setenv(pipeline.WORKERS_VARIABLE, "2")
    started = []

    class RecordedWorker(pipeline._Worker):
        def __init__(self, *args):
            super().__init__(*args)
            started.append(self)

    monkeypatch.setattr(pipeline, "_Worker", RecordedWorker)
    step = BakeJob._step

    def failing_step(job, step_input):
        if step_input.frame == 4:
            raise RuntimeError("the step of frame 4 failed")
        step(job, step_input)

    monkeypatch.setattr(BakeJob, "_step", failing_step)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    domain = quick_fire(add_sphere(radius=0.4), cache_dir=cache_dir, resolution=24, frames=(1, 6), seed=3)
    session = BakeSession.start(bpy.context, domain, threaded=False)
    try:
        outcome = session.run()
        assert not outcome.complete and outcome.frames == (1, 3), outcome
        assert len(started) == 2 and session.job._frames._workers == []  # the pipeline ended: none left to it
        assert all(w.process.poll() is not None or w in pipeline._pool for w in started)
    finally:
        pipeline.release_kept_workers()
