"""A bake whose box (the fire's reach, ``core.memory.frame_bytes``) fits one worker in the free memory runs two
when its frames' own estimates (``core.memory.frame_estimate``) fit two, and writes the single-core bake's files
bit for bit (issue 29)."""

import bpy
import numpy as np

from blender_fire_addon.bake import folder as bake_folder
from blender_fire_addon.bake import pipeline
from blender_fire_addon.bake.session import BakeSession
from blender_fire_addon.core import memory
from tests.support.blender_scenes import add_sphere, quick_fire

GB = 1 << 30


def _bake(cache_dir, name, monkeypatch, frame_gb=None):
    """A small smoking Quick Fire baked with 2 workers asked for, in 4 GB free where its box is said to need
    3 GB a frame (one worker); ``frame_gb``: what each frame's own estimate is said to be (None: the real one)."""
    monkeypatch.setenv(pipeline.WORKERS_VARIABLE, "2")
    monkeypatch.setattr(memory, "available_bytes", lambda: 4 * GB)
    monkeypatch.setattr(memory, "frame_bytes", lambda *args, **kwargs: 3 * GB)
    if frame_gb is not None:
        monkeypatch.setattr(memory, "frame_estimate", lambda *args, **kwargs: int(frame_gb * GB))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sphere = add_sphere(radius=0.4)
    domain = quick_fire(sphere, cache_dir=cache_dir / name, resolution=24, frames=(1, 4), seed=5)
    domain.fire.domain.smoke.amount = 1.0
    domain.fire.domain.state_files = "EVERY_FRAME"  # every frame's state compared
    session = BakeSession.start(bpy.context, domain, threaded=False)
    outcome = session.run()
    assert outcome.complete and outcome.frames == (1, 4), outcome
    return session.folder, session.job._frames


def test_frames_that_fit_run_two_workers_where_the_box_fits_one(addon, cache_dir, openvdb, monkeypatch):
    folder, frames = _bake(cache_dir, "real", monkeypatch)
    assert frames.workers == 2 and sorted(frames.estimates) == [1, 2, 3, 4]
    assert all(estimate < GB for estimate in frames.estimates.values())  # a small fire's frames: a few 100 MB
    single, one = _bake(cache_dir, "big", monkeypatch, frame_gb=3)  # frames said as big as the box: one worker
    assert one.workers == 1
    for frame in range(1, 5):
        a, b = (
            openvdb.readAll(bake_folder.frame_file(folder, frame)),
            openvdb.readAll(bake_folder.frame_file(single, frame)),
        )
        assert [g.name for g in a[0]] == [g.name for g in b[0]]
        for ga, gb in zip(a[0], b[0]):
            assert ga.activeVoxelCount() == gb.activeVoxelCount()
            if ga.activeVoxelCount():
                lo, hi = ga.evalActiveVoxelBoundingBox()
                shape = tuple(h - l + 1 for l, h in zip(lo, hi)) + ((3,) if "vec3" in ga.valueTypeName else ())
                va, vb = np.zeros(shape, np.float32), np.zeros(shape, np.float32)
                ga.copyToArray(va, ijk=lo)
                gb.copyToArray(vb, ijk=lo)
                assert va.tobytes() == vb.tobytes(), (frame, ga.name)
        del a, b
        for name in (bake_folder.state_file, bake_folder.lights_file):
            x, y = bake_folder.read_npz(name(folder, frame)), bake_folder.read_npz(name(single, frame))
            assert x.keys() == y.keys() and all(np.array_equal(x[k], y[k]) for k in x), frame
