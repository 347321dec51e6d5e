"""Disk per baked frame, beside Mantaflow's cache (issue 14: at most half of Mantaflow's at 128 and 256).

Scene: an icosphere of radius 0.5 → Quick Fire, baked with ``bpy.ops.fire.bake()`` at each resolution, with
the domain's default cache options and with a few others; the figure is every byte of the bake folder (frames,
light tables, state files, marker) over the frames baked, and, for a run of 20 frames or more, also over its
last ten frames alone (a grown fire: Mantaflow's is still growing in its first frames, ours burns at full
size from the first second). Per grid: each grid of the frame files written alone, the same way, over the
frames. Mantaflow: Blender's own Quick Smoke fire (flow type Fire + Smoke) at the same resolution and with its
default cache settings (OpenVDB, half floats, Blosc, clip 1e-6), baked by Debian's Blender
(``/usr/bin/blender``) through ``bench/mantaflow.py``: its whole cache folder over the frames, and its files
of the last ten frames.

``--renders RESOLUTION:FRAME[:ZOOM]`` also renders that frame of the default bake in Cycles (the stage of
tools/fire_render.py, its camera ZOOM times closer: 3 is a close-up in which a voxel covers several pixels)
beside the same frame baked at the Clip before (0.01), at Half and at Full precision without clip, and beside
the default bake rendered with another seed (the noise a render has anyway), and prints the pixel differences
(0–255 of the 8-bit PNGs; in the whole picture and in the box round the fire, which a close-up fills): at the
stage's framing the Compact precision and the default Clip must change the picture less than a new seed does.
The PNGs stay in out/bench_cache_size/.

    .venv/bin/python bench/bench_cache_size.py [--runs 128:60 256:10 256:30] [--no-mantaflow]
    .venv/bin/python bench/bench_cache_size.py --runs --renders 256:10 128:60 128:60:3    # renders only
"""

import argparse
import os
import pathlib
import re
import shutil
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_bench_user_"))

import bpy  # noqa: E402
from bench_blender_bake import quick_fire_scene  # noqa: E402
from mantaflow import bake_mantaflow  # noqa: E402

import blender_fire_addon  # noqa: E402
from blender_fire_addon.bake import vdb_io  # noqa: E402
from blender_fire_addon.scene import paths  # noqa: E402

LATE_FRAMES = 10
"""A run of at least twice as many frames is also measured over its last LATE_FRAMES frames."""
OUT = ROOT / "out" / "bench_cache_size"

# name → domain settings; "defaults" is the domain as Quick Fire makes it.
VARIANTS = {
    "defaults": {},
    "Half precision (the flame not rounded)": dict(cache_precision="HALF"),
    "defaults + temperature (a blue base reads it)": dict(cache_grids={"TEMPERATURE"}),
    "defaults + velocity (motion blur)": dict(cache_grids={"VELOCITY"}),
    "defaults + state every frame": dict(state_files="EVERY_FRAME"),
    "defaults with clip 0.01 (the default before)": dict(cache_clip=0.01),
    "defaults with clip 0 (every voxel a glimmer reaches)": dict(cache_clip=0.0),
    "every grid, full floats, no clip, state every frame": dict(
        cache_precision="FULL",
        cache_grids={"DENSITY", "TEMPERATURE", "VELOCITY"},
        cache_clip=0.0,
        state_files="EVERY_FRAME",
    ),
}
RENDERED = {
    "defaults": {},
    "clip 0.01 (the default before)": dict(cache_clip=0.01),
    "Half": dict(cache_precision="HALF"),
    "Full, no clip": dict(cache_precision="FULL", cache_clip=0.0),
}
_NUMBER = re.compile(r"_(\d+)\.[a-z]+$")


def frame_of(name):
    match = _NUMBER.search(name)
    return int(match.group(1)) if match else None


def files_of(folder):
    """(name, bytes) of every file under ``folder``."""
    return [(name, os.path.getsize(os.path.join(root, name))) for root, _, names in os.walk(folder) for name in names]


def window_bytes(files, first, last):
    """Bytes of the files of frames ``first``–``last`` (those named …_NNNN.ext)."""
    return sum(size for name, size in files if (frame := frame_of(name)) is not None and first <= frame <= last)


def grid_bytes(path) -> dict:
    """Bytes of each grid of a .vdb file, each written alone as it is stored (half floats stay half)."""
    vdb = vdb_io.load_openvdb()
    grids, _ = vdb.readAll(str(path))
    out = {}
    with tempfile.TemporaryDirectory() as folder:
        for grid in grids:
            single = os.path.join(folder, "grid.vdb")
            vdb.write(single, [grid])
            out[grid.name] = os.path.getsize(single)
    del grids
    return out


def quick_fire(resolution, frames, cache, settings):
    _, domain = quick_fire_scene(resolution, frames, cache)
    for name, value in settings.items():
        setattr(domain.fire.domain, name, value)
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    return domain


def measure_bake(resolution, frames, cache, settings) -> dict:
    domain = quick_fire(resolution, frames, cache, settings)
    folder = paths.absolute_path(domain.fire.domain.bake_directory)
    files = files_of(folder)
    kinds = {}
    for name, size in files:
        kind = name.split("_")[0].split(".")[0]
        kinds[kind] = kinds.get(kind, 0) + size
    grids = {}
    for frame in range(1, frames + 1):
        for name, size in grid_bytes(os.path.join(folder, f"fire_{frame:04d}.vdb")).items():
            grids[name] = grids.get(name, 0) + size
    late = window_bytes(files, frames - LATE_FRAMES + 1, frames) / LATE_FRAMES
    return {
        "per_frame": sum(size for _, size in files) / frames,
        "late": late,
        "kinds": {k: v / frames for k, v in kinds.items()},
        "grids": {k: v / frames for k, v in grids.items()},
    }


def measure_mantaflow(resolution, frames, out):
    manta = bake_mantaflow(resolution, frames, out)
    if manta is None:
        return None
    grids = {}
    for frame in range(1, frames + 1):
        if manta.frame_file(frame).exists():
            for name, size in grid_bytes(manta.frame_file(frame)).items():
                grids[name] = grids.get(name, 0) + size
    return {
        "per_frame": manta.bytes_per_frame,
        "late": window_bytes(files_of(out), frames - LATE_FRAMES + 1, frames) / LATE_FRAMES,
        "grids": {k: v / frames for k, v in grids.items()},
    }


def megabytes(values: dict) -> str:
    return ", ".join(f"{k} {v / 1e6:.3f}" for k, v in sorted(values.items()) if v > 500)


def size_runs(runs, mantaflow, work):
    lines = []
    for resolution, frames in runs:
        late = frames >= 2 * LATE_FRAMES
        manta = measure_mantaflow(resolution, frames, work / f"manta_{resolution}") if mantaflow else None
        lines.append(
            f"resolution {resolution}, {frames} frames: MB per frame"
            + (f" (frames {frames - LATE_FRAMES + 1}–{frames}: MB per frame of them)" if late else "")
        )
        if manta:
            lines.append(
                f"  {manta['per_frame'] / 1e6:7.3f}"
                + (f"  [{manta['late'] / 1e6:6.3f}]" if late else "")
                + f"  Mantaflow, its defaults  (grids: {megabytes(manta['grids'])})"
            )
        for index, (name, settings) in enumerate(VARIANTS.items()):
            ours = measure_bake(resolution, frames, work / f"ours_{resolution}_{index}", settings)
            ratio = f" {ours['per_frame'] / manta['per_frame']:5.0%}" if manta else ""
            late_part = ""
            if late:
                late_part = (
                    f"  [{ours['late'] / 1e6:6.3f}" + (f" {ours['late'] / manta['late']:5.0%}" if manta else "") + "]"
                )
            lines.append(
                f"  {ours['per_frame'] / 1e6:7.3f}{ratio}{late_part}  {name}  (files: "
                f"{megabytes(ours['kinds'])}; grids: {megabytes(ours['grids'])})"
            )
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir()
    return lines


def _render(domain, frame, path, seed=0, zoom=1.0):
    from tools import fire_render

    scene = bpy.context.scene
    fire_render.stage(scene, domain, width=320, height=240, samples=64, zoom=zoom)
    scene.cycles.use_adaptive_sampling = False  # every pixel the same samples: differences are the volume's
    scene.cycles.seed = seed
    fire_render.render_frame(scene, frame, path)
    from tools.images import read_png

    return read_png(path)


def render_runs(renders, work):
    """The default bake's frame beside Half, Full without clip and another seed: pixel differences."""
    lines = []
    OUT.mkdir(parents=True, exist_ok=True)
    for resolution, frame, *zoom in renders:
        zoom = zoom[0] if zoom else 1
        pictures = {}
        stem = f"{resolution}_{frame}" + (f"_zoom{zoom}" if zoom != 1 else "")
        for index, (name, settings) in enumerate(RENDERED.items()):
            domain = quick_fire(resolution, frame, work / f"render_{resolution}_{index}", settings)
            pictures[name] = _render(domain, frame, OUT / f"{stem}_{index}.png", zoom=zoom)
            if name == "defaults":
                pictures["defaults, another seed"] = _render(domain, frame, OUT / f"{stem}_seed.png", seed=1, zoom=zoom)
        base = pictures["defaults"]
        height, width = base.shape[:2]
        fire = (slice(height // 4, height), slice(width * 5 // 16, width * 11 // 16))  # the fire's box on the stage
        lines.append(
            f"resolution {resolution}, frame {frame}"
            + (f", camera {zoom}× closer" if zoom != 1 else "")
            + ": Cycles 320×240, 64 samples, against the defaults "
            "(pixel values 0–255: max, mean; in the fire's box: mean, 99th percentile, mean signed)"
        )
        for name, picture in pictures.items():
            if name == "defaults":
                continue
            difference = (picture - base) * 255
            box = difference[fire]
            lines.append(
                f"  {name:24s} max {np.abs(difference).max():5.1f}  mean {np.abs(difference).mean():6.3f}  "
                f"| box: mean {np.abs(box).mean():6.3f}  p99 {np.percentile(np.abs(box).max(axis=2), 99):5.1f}"
                f"  signed {box.mean():+.3f}"
            )
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir()
    return lines


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="*", default=["128:60", "256:10", "256:30"], metavar="RESOLUTION:FRAMES")
    parser.add_argument("--renders", nargs="*", default=[], metavar="RESOLUTION:FRAME")
    parser.add_argument("--no-mantaflow", action="store_true")
    args = parser.parse_args()
    runs = [tuple(int(v) for v in run.split(":")) for run in args.runs]
    renders = [tuple(int(v) for v in run.split(":")) for run in args.renders]

    blender_fire_addon.register()
    work = pathlib.Path(tempfile.mkdtemp(prefix="glimmer_cache_bench_"))
    try:
        lines = size_runs(runs, not args.no_mantaflow, work) + render_runs(renders, work)
    finally:
        blender_fire_addon.unregister()
        shutil.rmtree(work, ignore_errors=True)
    print("\n".join(lines))
    sys.stdout.flush()
    os._exit(0)  # skip interpreter teardown (openvdb/nanobind leak warnings)


if __name__ == "__main__":
    main()
