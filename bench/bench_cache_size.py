"""Disk per baked frame, beside Mantaflow's cache (issue 14: at most half of Mantaflow's at 128 and 256).

Scene: an icosphere of radius 0.5 → Quick Fire, baked with ``bpy.ops.fire.bake()`` at each resolution, with
the domain's default cache options and with a few others; the figure is every byte of the bake folder (frames,
light tables, state files, marker) over the frames baked. Mantaflow: Blender's own Quick Smoke fire (flow
type Fire + Smoke) at the same resolution and with its default cache settings (OpenVDB, half floats, Blosc,
clip 1e-6), baked by Debian's Blender (``/usr/bin/blender``) with ``/work/shared/anchors/mantaflow_fire_bench.py``:
its whole cache folder over the frames.

    .venv/bin/python bench/bench_cache_size.py [--runs 128:60 256:10] [--no-mantaflow]
"""

import argparse
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_bench_user_"))

import bpy  # noqa: E402

import blender_fire_addon  # noqa: E402
from blender_fire_addon.scene import paths  # noqa: E402

MANTAFLOW_BLENDER = "/usr/bin/blender"
MANTAFLOW_SCRIPT = "/work/shared/anchors/mantaflow_fire_bench.py"

# name → domain settings; "defaults" is the domain as Quick Fire makes it.
VARIANTS = {
    "defaults": {},
    "every grid, full floats, no clip, state every frame (before issue 14)": dict(
        cache_precision="FULL", cache_grids={"DENSITY", "TEMPERATURE", "VELOCITY"}, cache_clip=0.0,
        state_files="EVERY_FRAME"),
    "defaults + state every frame": dict(state_files="EVERY_FRAME"),
    "defaults + velocity (motion blur)": dict(cache_grids={"TEMPERATURE", "VELOCITY"}),
    "defaults with clip 0 (every voxel a glimmer reaches)": dict(cache_clip=0.0),
}


def folder_bytes(folder) -> int:
    return sum(entry.stat().st_size for entry in os.scandir(folder) if entry.is_file())


def bake_bytes_per_frame(resolution, frames, cache, settings) -> tuple[float, dict]:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, frames
    bpy.ops.mesh.primitive_ico_sphere_add(radius=0.5)
    bpy.ops.fire.quick_fire()
    domain = bpy.context.active_object
    domain.fire.domain.resolution = resolution
    domain.fire.domain.cache_directory = str(cache)
    for name, value in settings.items():
        setattr(domain.fire.domain, name, value)
    assert bpy.ops.fire.bake(domain=domain.name) == {"FINISHED"}
    folder = paths.absolute_path(domain.fire.domain.bake_directory)
    kinds = {}
    for entry in os.scandir(folder):
        kind = entry.name.split("_")[0].split(".")[0]
        kinds[kind] = kinds.get(kind, 0) + entry.stat().st_size
    return folder_bytes(folder) / frames, {k: v / frames for k, v in kinds.items()}


def mantaflow_bytes_per_frame(resolution, frames, out):
    if not (os.path.exists(MANTAFLOW_BLENDER) and os.path.exists(MANTAFLOW_SCRIPT)):
        return None
    env = {k: v for k, v in os.environ.items() if k != "OCIO"}  # Blender 3.4 cannot read the bpy module's OCIO
    result = subprocess.run([MANTAFLOW_BLENDER, "-b", "--factory-startup", "--python", MANTAFLOW_SCRIPT, "--",
                             str(resolution), str(frames), str(out)], capture_output=True, text=True, timeout=3600,
                            env=env)
    match = re.search(r"cache_bytes=(\d+)", result.stdout)
    if match is None:
        print(f"Mantaflow bake failed (exit {result.returncode}): {result.stderr[-500:]}", file=sys.stderr)
        return None
    return int(match.group(1)) / frames


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="+", default=["128:60", "256:10"], metavar="RESOLUTION:FRAMES")
    parser.add_argument("--no-mantaflow", action="store_true")
    args = parser.parse_args()
    runs = [tuple(int(v) for v in run.split(":")) for run in args.runs]

    blender_fire_addon.register()
    work = pathlib.Path(tempfile.mkdtemp(prefix="glimmer_cache_bench_"))
    lines = []
    try:
        for resolution, frames in runs:
            manta = None if args.no_mantaflow else mantaflow_bytes_per_frame(resolution, frames,
                                                                              work / f"manta_{resolution}")
            lines.append(f"resolution {resolution}, {frames} frames: MB per frame"
                         + (f" (Mantaflow {manta / 1e6:.3f})" if manta else ""))
            for index, (name, settings) in enumerate(VARIANTS.items()):
                per_frame, kinds = bake_bytes_per_frame(resolution, frames, work / f"ours_{resolution}_{index}",
                                                        settings)
                ratio = f"  {per_frame / manta:5.0%} of Mantaflow's" if manta else ""
                parts = ", ".join(f"{k} {v / 1e6:.3f}" for k, v in sorted(kinds.items()) if v > 500)
                lines.append(f"  {per_frame / 1e6:7.3f}{ratio}  {name}  ({parts})")
            shutil.rmtree(work, ignore_errors=True)
            work.mkdir()
    finally:
        blender_fire_addon.unregister()
        shutil.rmtree(work, ignore_errors=True)
    print("\n".join(lines))
    sys.stdout.flush()
    os._exit(0)  # skip interpreter teardown (openvdb/nanobind leak warnings)


if __name__ == "__main__":
    main()
