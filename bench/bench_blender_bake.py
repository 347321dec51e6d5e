"""Bake seconds per frame of the Quick Fire scene, beside the engine alone and Mantaflow (issue 4).

Scene: an icosphere of radius 0.5 → Quick Fire (the domain Quick Smoke would make for it), baked at each
resolution for ``--frames`` frames. Three figures per resolution, from one run:

* ``blender``: ``bpy.ops.fire.bake()`` wall time — the whole extension: scene gathering at every step
  (frame_set, evaluated meshes, animated settings), the worker, VDB/state/light files, light keyframes;
* ``core``: the same simulation, voxelization, light tables and files with no Blender in the loop (the
  inputs are taken from the scene once: the scene is static); ``overhead`` = blender / core − 1;
* ``layer``: the Blender layer's own work inside the bake (reading the scene at every step, showing the
  result), from the timings the bake keeps in its ``bake.json``: a steadier measure than the difference of
  two noisy wall times;
* ``mantaflow``: Blender's own Quick Smoke fire at the same resolution, baked by Debian's Blender
  (``/usr/bin/blender``, the bpy module cannot bake Mantaflow) through ``bench/mantaflow.py``.

    .venv/bin/python bench/bench_blender_bake.py [--resolutions 64 128] [--frames 48] [--repeats 6]

The machine is shared and has 2 cores: medians of ``--repeats`` runs are reported, and the overhead is the
median ratio of bake and core runs made one right after the other.
"""

import argparse
import os
import pathlib
import shutil
import statistics
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_bench_user_"))

import bpy  # noqa: E402
from mantaflow import bake_mantaflow  # noqa: E402

import blender_fire_addon  # noqa: E402
from blender_fire_addon.bake import folder as bake_folder  # noqa: E402
from blender_fire_addon.bake import vdb_io  # noqa: E402
from blender_fire_addon.bake.cache_options import CacheOptions  # noqa: E402
from blender_fire_addon.core import Simulation, SurfaceSource  # noqa: E402
from blender_fire_addon.core.density import voxelize  # noqa: E402
from blender_fire_addon.core.lights import light_bounds, light_table  # noqa: E402
from blender_fire_addon.scene import domains, engine_settings, meshes, paths  # noqa: E402

CACHE = CacheOptions()  # the files a default bake writes


def quick_fire_scene(resolution, frames, cache):
    """The scene both bake benchmarks measure: an icosphere of radius 0.5 under Quick Fire, frames 1 to
    ``frames`` at ``resolution``, baking into ``cache``. Returns (scene, domain)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, frames
    bpy.ops.mesh.primitive_ico_sphere_add(radius=0.5)
    bpy.ops.fire.quick_fire()
    domain = bpy.context.active_object
    domain.fire.domain.resolution = resolution
    domain.fire.domain.cache_directory = str(cache)
    return scene, domain


class Stopwatch:
    """Wall time and CPU time (all threads of this process): on a shared machine the CPU time is the
    steadier measure of the work done, the wall time what an artist waits."""

    def __enter__(self):
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall, self.cpu = time.perf_counter() - self.wall, time.process_time() - self.cpu


def time_blender_bake(domain):
    with Stopwatch() as watch:
        result = bpy.ops.fire.bake(domain=domain.name)
    assert result == {"FINISHED"}, result
    seconds = bake_folder.read_marker(paths.absolute_path(domain.fire.domain.bake_directory))["seconds"]
    watch.layer = seconds["scene"] + seconds["finish"]  # the Blender layer's own work (scene reads, results)
    return watch


def time_core(scene, domain, frames, folder):
    """The bake's engine work with the scene read once, up front: what the Blender layer adds is the rest."""
    settings = domain.fire.domain
    scene.frame_set(0)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    emitter = domains.emitters_of(scene, domain)[0]
    mesh = meshes.evaluated_mesh(emitter, depsgraph, world=True)
    e = emitter.fire.emitter
    fps = scene.render.fps / scene.render.fps_base
    fire = engine_settings.fire_settings(settings, 1.0 / (fps * settings.steps_per_frame), [])
    density = engine_settings.density_settings(settings)
    lights = engine_settings.light_settings(settings)
    grid = domains.domain_grid(domain)
    matrix = meshes.matrix_array(domain.matrix_world)
    os.makedirs(folder, exist_ok=True)
    with Stopwatch() as watch:
        _core_bake(mesh, e, fire, density, lights, grid, matrix, settings.steps_per_frame, frames, folder)
    return watch


def _core_bake(mesh, e, fire, density, lights, grid, matrix, steps_per_frame, frames, folder):
    source = SurfaceSource(mesh.vertices, mesh.triangles, glimmer_rate=e.glimmer_rate)
    source.fire_size_scales_rate = False  # the emitter's rate is this fire's, as in the extension's bake
    sim = Simulation(fire, [source])
    box = light_bounds(source.world_vertices(), fire, density, grid)
    for frame in range(1, frames + 1):
        for _ in range(steps_per_frame):
            source.set_geometry(mesh.vertices)
            sim.step(fire)
        glimmers = sim.frame()
        volume = voxelize(glimmers, grid, density)
        table = light_table(volume, lights, frame=frame, bounds=box, flame_thickness=density.thickness * sim.scale)
        vdb_io.write_frame(
            bake_folder.frame_file(folder, frame),
            volume,
            {"frame": frame},
            object_matrix=matrix,
            half_float=CACHE.half_float,
            grids=CACHE.grids,
            clip=CACHE.clip,
        )
        bake_folder.write_npz(bake_folder.state_file(folder, frame), sim.state_dict())
        if frame > 1 and not CACHE.keeps_state(frame - 1, 1, frames):  # as the bake's state files
            os.remove(bake_folder.state_file(folder, frame - 1))
        bake_folder.write_npz(
            bake_folder.lights_file(folder, frame),
            {"positions": table.positions, "powers": table.powers, "colours": table.colours},
        )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolutions", type=int, nargs="+", default=[64, 128])
    parser.add_argument("--frames", type=int, default=48)
    parser.add_argument("--repeats", type=int, default=6)
    parser.add_argument("--no-mantaflow", action="store_true")
    args = parser.parse_args()

    blender_fire_addon.register()
    work = pathlib.Path(tempfile.mkdtemp(prefix="glimmer_bench_"))
    rows = []
    try:
        for resolution in args.resolutions:
            blender, core = [], []
            for repeat in range(args.repeats):
                scene, domain = quick_fire_scene(resolution, args.frames, work / f"cache_{resolution}_{repeat}")
                core_folder = work / f"core_{resolution}_{repeat}"
                if repeat % 2:  # alternate the order, so neither gets the quieter moments of the machine
                    core.append(time_core(scene, domain, args.frames, core_folder))
                    blender.append(time_blender_bake(domain))
                else:
                    blender.append(time_blender_bake(domain))
                    core.append(time_core(scene, domain, args.frames, core_folder))
            manta = None if args.no_mantaflow else bake_mantaflow(resolution, args.frames, work / f"manta_{resolution}")
            manta = manta.seconds_per_frame if manta else None
            per_frame = [
                statistics.median(getattr(w, key) for w in runs) / args.frames
                for runs, key in ((blender, "wall"), (core, "wall"), (blender, "layer"), (core, "cpu"))
            ]
            # Each bake is paired with the core run next to it in time (the machine's load drifts), and the
            # overhead is the median of the pairs' ratios.
            overhead = statistics.median(b.wall / c.wall for b, c in zip(blender, core)) - 1
            rows.append((resolution, *per_frame, overhead, manta))
            shutil.rmtree(work, ignore_errors=True)
            work.mkdir(parents=True, exist_ok=True)
    finally:
        blender_fire_addon.unregister()
        shutil.rmtree(work, ignore_errors=True)

    print(f"Quick Fire scene (icosphere r=0.5), {args.frames} frames, median of {args.repeats}; seconds per frame")
    print(
        f"{'resolution':>10} {'bake':>8} {'core':>8} {'overhead':>9} {'layer':>8} {'layer/core':>11} {'mantaflow':>10}"
    )
    for resolution, bake, core, layer, core_cpu, overhead, manta in rows:
        manta_text = f"{manta:10.3f}" if manta is not None else f"{'n/a':>10}"
        print(
            f"{resolution:>10} {bake:8.3f} {core:8.3f} {overhead:9.1%} {layer:8.4f} {layer / core_cpu:11.1%}"
            f" {manta_text}"
        )
    print(
        "bake: bpy.ops.fire.bake() wall time; core: the same engine work without Blender (wall); overhead: "
        "median of bake / core - 1 over runs side by side;\nlayer: the Blender layer's own work in the bake (reading "
        "the scene at every step, keyframing lights, pointing the Volume), as a share of the core's CPU time;\n"
        "mantaflow: Blender 3.4's Quick Smoke fire at the same resolution (its data bake, its own timer)"
    )
    sys.stdout.flush()
    os._exit(0)  # skip interpreter teardown (openvdb/nanobind leak warnings)


if __name__ == "__main__":
    main()
