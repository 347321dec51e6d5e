"""Mantaflow's fire for the benchmarks that compare with it: ``bench/mantaflow_fire_bake.py`` run in Debian's
Blender 3.4 (``/usr/bin/blender``; the bpy module cannot bake Mantaflow headless), its result line parsed.

    from mantaflow import bake_mantaflow   # in a script run as python bench/NAME.py (bench/ is on sys.path)

    manta = bake_mantaflow(128, 24, work / "manta_128")
    if manta:
        print(manta.seconds_per_frame, manta.bytes_per_frame)
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
from dataclasses import dataclass

BLENDER = pathlib.Path("/usr/bin/blender")
BAKE_SCRIPT = pathlib.Path(__file__).resolve().with_name("mantaflow_fire_bake.py")
RESULT_PREFIX = "MANTAFLOW_BAKE "  # the line bench/mantaflow_fire_bake.py prints


@dataclass(frozen=True)
class MantaflowBake:
    resolution: int
    frames: int
    seconds: float  # the bake alone (Blender's start and the scene set-up left out)
    cache_bytes: int  # every file of the cache folder
    cache: pathlib.Path

    @property
    def seconds_per_frame(self) -> float:
        return self.seconds / self.frames

    @property
    def bytes_per_frame(self) -> float:
        return self.cache_bytes / self.frames

    def frame_file(self, frame: int) -> pathlib.Path:
        """The frame's OpenVDB file of simulation data (density, flame, heat, velocity, …)."""
        return self.cache / "data" / f"fluid_data_{frame:04d}.vdb"


def bake_mantaflow(
    resolution: int, frames: int, cache, timeout: float = 6 * 3600, later: bool = False
) -> MantaflowBake | None:
    """Bake Mantaflow's fire at ``resolution`` for frames 1–``frames`` into the folder ``cache`` (left for the
    caller to read and remove). None when it cannot run here or fails; why, on stderr. ``later``: time a later
    bake of that Blender (a small one, 32 for 2 frames, baked first and untimed)."""
    if not BLENDER.exists():
        print(f"Mantaflow: no {BLENDER} (Debian: apt-get install blender)", file=sys.stderr)
        return None
    cache = pathlib.Path(cache).resolve()
    # Blender 3.4 aborts on bpy 5.2's colour config, which the bpy module may have pointed OCIO at.
    environment = {name: value for name, value in os.environ.items() if name != "OCIO"}
    try:
        done = subprocess.run(
            [
                str(BLENDER),
                "-b",
                "--factory-startup",
                "--python",
                str(BAKE_SCRIPT),
                "--",
                str(resolution),
                str(frames),
                str(cache),
                *(["later"] if later else []),
            ],
            capture_output=True,
            text=True,
            timeout=timeout,
            env=environment,
        )
    except subprocess.TimeoutExpired:
        print(f"Mantaflow at {resolution}: no result in {timeout:.0f} s", file=sys.stderr)
        return None
    for line in done.stdout.splitlines():
        if line.startswith(RESULT_PREFIX):
            result = json.loads(line[len(RESULT_PREFIX) :])
            return MantaflowBake(resolution, frames, result["seconds"], result["cache_bytes"], cache)
    print(f"Mantaflow at {resolution} failed (exit {done.returncode}): {done.stderr[-500:]}", file=sys.stderr)
    return None
