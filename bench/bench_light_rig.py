"""Making and keyframing the fire's point lights (issue 13): seconds and memory per light count and frames.

For each (lights, frames) it makes the lights on a Quick Fire domain (``light_rig.ensure_lights``) and
keyframes them from random light tables (``light_rig.keyframe_lights``), first on fresh lights, then again
(a rebake); each in a fresh Blender process, so the memory figure (peak RSS above an empty scene) is its own.

    .venv/bin/python bench/bench_light_rig.py [--cases 1000x250 4096x250 4096x48]
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]

CHILD = r"""
import json, os, resource, sys, time
sys.path.insert(0, {root!r})
import bpy, numpy as np
import blender_fire_addon
blender_fire_addon.register()
from blender_fire_addon.content import light_rig
lights, frames = {lights}, {frames}
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.mesh.primitive_ico_sphere_add(radius=0.5)
bpy.ops.fire.quick_fire()
domain, scene = bpy.context.active_object, bpy.context.scene
rng = np.random.default_rng(0)
tables = rng.random((frames, lights, 3)), rng.random((frames, lights)), rng.random((frames, lights, 3))
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
clock = time.perf_counter
t0 = clock()
light_rig.ensure_lights(domain, scene, lights)
t1 = clock()
light_rig.keyframe_lights(domain, scene, list(range(1, frames + 1)), *tables)
t2 = clock()
light_rig.keyframe_lights(domain, scene, list(range(1, frames + 1)), *tables)
t3 = clock()
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print("RESULT", json.dumps({{"make": t1 - t0, "keyframe": t2 - t1, "rekeyframe": t3 - t2,
                            "megabytes": (peak - base) / 1024}}))
blender_fire_addon.unregister()
os._exit(0)
"""


def run_case(lights, frames):
    env = dict(os.environ, BLENDER_USER_RESOURCES=tempfile.mkdtemp(prefix="glimmer_bench_user_"))
    code = CHILD.format(root=str(ROOT), lights=lights, frames=frames)
    result = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=1800)
    line = next((ln for ln in result.stdout.splitlines() if ln.startswith("RESULT ")), None)
    if line is None:
        raise RuntimeError(f"the case {lights}x{frames} failed:\n{result.stderr[-2000:]}")
    return json.loads(line[len("RESULT ") :])


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--cases", nargs="+", default=["1000x250", "4096x250", "4096x48", "100x250"], help="LIGHTSxFRAMES"
    )
    args = parser.parse_args()
    import bpy  # noqa: F401 - only for the version line

    print(f"Blender {bpy.app.version_string}")
    print(f"{'lights':>7} {'frames':>7} {'make s':>8} {'keys s':>8} {'again s':>8} {'MB':>7} {'kB/light':>9}")
    for case in args.cases:
        lights, frames = (int(v) for v in case.lower().split("x"))
        r = run_case(lights, frames)
        print(
            f"{lights:7d} {frames:7d} {r['make']:8.2f} {r['keyframe']:8.2f} {r['rekeyframe']:8.2f} "
            f"{r['megabytes']:7.0f} {r['megabytes'] * 1024 / lights:9.1f}"
        )
    os._exit(0)


if __name__ == "__main__":
    main()
