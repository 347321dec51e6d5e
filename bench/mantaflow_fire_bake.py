"""Runs inside Debian's Blender 3.4 (not the bpy module): Blender's own Mantaflow fire, baked headless and timed.

    /usr/bin/blender -b --factory-startup --python bench/mantaflow_fire_bake.py -- RESOLUTION FRAMES CACHE [later]

The benchmarks run it through ``bench/mantaflow.py``; the bpy module cannot bake Mantaflow headless since 4.2
(``LevelsetGrid.setConst`` is missing there). Scene: an icosphere of radius 0.5 at the origin made a flow by
Quick Smoke, its flow type set to Fire + Smoke; the domain Quick Smoke makes around it at RESOLUTION voxels
along its longest side, frames 1–FRAMES cached as OpenVDB in the folder CACHE. The SMOKE style then Fire +
Smoke (not Quick Smoke's FIRE style) keeps the domain's noise upres off: the simulation alone at that
resolution, as our bake's resolution means. The bake (``fluid.bake_all``) is timed alone; prints one line,
``MANTAFLOW_BAKE {json}``: resolution, frames, seconds, cache_bytes (every file in CACHE). ``later``: the same
scene at 32 for 2 frames is baked first, untimed (into CACHE_first, removed), so the timed bake is a later one of
this Blender, as an artist's next bake is.
"""

import json
import os
import shutil
import sys
import time

import bpy

RESULT_PREFIX = "MANTAFLOW_BAKE "


def quick_smoke_fire(resolution, frames, cache):
    """The scene, its domain object returned."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, frames
    bpy.ops.mesh.primitive_ico_sphere_add(radius=0.5, location=(0.0, 0.0, 0.0))
    emitter = bpy.context.active_object
    bpy.ops.object.quick_smoke()
    emitter.modifiers["Fluid"].flow_settings.flow_type = "BOTH"
    domain = next(
        ob for ob in scene.objects if ob.modifiers.get("Fluid") and ob.modifiers["Fluid"].fluid_type == "DOMAIN"
    )
    settings = domain.modifiers["Fluid"].domain_settings
    settings.resolution_max = resolution
    settings.cache_directory = cache
    settings.cache_type = "ALL"
    settings.cache_data_format = "OPENVDB"
    settings.cache_frame_start, settings.cache_frame_end = 1, frames
    return domain


def folder_bytes(folder):
    return sum(os.path.getsize(os.path.join(parent, name)) for parent, _, names in os.walk(folder) for name in names)


def main(argv):
    resolution, frames, cache = int(argv[0]), int(argv[1]), os.path.abspath(argv[2])
    if argv[3:] == ["later"]:
        first = quick_smoke_fire(32, 2, cache + "_first")
        with bpy.context.temp_override(object=first, active_object=first, scene=bpy.context.scene):
            bpy.ops.fluid.bake_all()
        shutil.rmtree(cache + "_first", ignore_errors=True)
    domain = quick_smoke_fire(resolution, frames, cache)
    with bpy.context.temp_override(object=domain, active_object=domain, scene=bpy.context.scene):
        started = time.perf_counter()
        bpy.ops.fluid.bake_all()
        seconds = time.perf_counter() - started
    result = {"resolution": resolution, "frames": frames, "seconds": seconds, "cache_bytes": folder_bytes(cache)}
    print(RESULT_PREFIX + json.dumps(result), flush=True)


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1 :])
