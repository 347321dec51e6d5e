"""What reading particles costs a bake, beside the same fire from a mesh: per frame, the time the scene reader
takes to hand the engine an emitter's geometry (``SceneReader.read_step``: a particle system's location,
velocity, size and alive state by ``foreach_get``, or a mesh's evaluated vertices and triangles), and the
engine's step with that source (glimmers born and traced on the points' balls, or on the mesh).

The particles: 10 000 on a 1 m plane, all alive (born at frame 1, living past the frames measured), still (no
gravity, no velocity), Size 0.01 m. The mesh: the same plane subdivided to 10 201 vertices (a 100 × 100 grid).
Both burn at the same glimmer rate per m² of their surface; medians over the frames.

    .venv/bin/python bench/bench_point_sources.py [--particles 10000] [--frames 12] [--steps 2]
"""

import argparse
import os
import pathlib
import statistics
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="glimmer_bench_user_"))

import bpy  # noqa: E402

import blender_fire_addon  # noqa: E402
from blender_fire_addon.core import Simulation  # noqa: E402
from blender_fire_addon.scene.inputs import apply_step  # noqa: E402
from blender_fire_addon.scene.reader import SceneReader  # noqa: E402


def _scene(kind: str, particles: int):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if kind == "particles":
        bpy.ops.mesh.primitive_plane_add(size=1.0)
        emitter = bpy.context.active_object
        emitter.modifiers.new("Sparks", "PARTICLE_SYSTEM")
        settings = emitter.particle_systems[0].settings
        settings.count, settings.frame_start, settings.frame_end, settings.lifetime = particles, 1, 1, 1000
        settings.normal_factor, settings.particle_size = 0.0, 0.01
        settings.effector_weights.gravity = 0.0
    else:
        bpy.ops.mesh.primitive_grid_add(x_subdivisions=100, y_subdivisions=100, size=1.0)
        emitter = bpy.context.active_object
    emitter.select_set(True)
    bpy.context.view_layer.objects.active = emitter
    assert bpy.ops.fire.quick_fire() == {"FINISHED"}
    domain = bpy.context.active_object
    if kind == "particles":
        emitter.fire.emitter.emission = "PARTICLES"
    return domain


def measure(kind: str, particles: int, frames: int, steps: int) -> dict:
    domain = _scene(kind, particles)
    domain.fire.domain.steps_per_frame = steps
    scene = bpy.context.scene
    scene.frame_set(1)
    reader = SceneReader(scene, bpy.context.view_layer, domain)
    sim = Simulation(reader.fire_settings(), reader.new_sources())
    reading, stepping = [], []
    for frame in range(2, frames + 2):
        read = step = 0.0
        for sub in range(steps):
            scene.frame_set(frame - 1 if sub < steps - 1 else frame, subframe=(sub + 1) / steps % 1.0)
            started = time.perf_counter()
            inputs = reader.read_step()
            read += time.perf_counter() - started
            started = time.perf_counter()
            apply_step(sim, inputs)
            sim.step(inputs.settings)
            step += time.perf_counter() - started
        reading.append(read)
        stepping.append(step)
    source = sim.sources[0]
    count = int(source.alive.sum()) if source.kind == "POINTS" else len(source.vertices)
    return {
        "read ms/frame": 1000 * statistics.median(reading),
        "step ms/frame": 1000 * statistics.median(stepping),
        "points or vertices": count,
        "glimmers": len(sim.glimmers),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=10000)
    parser.add_argument("--frames", type=int, default=12)
    parser.add_argument("--steps", type=int, default=2)
    args = parser.parse_args()
    blender_fire_addon.register()
    try:
        for kind in ("particles", "mesh"):
            result = measure(kind, args.particles, args.frames, args.steps)
            print(kind, "  ".join(f"{k}: {v:.1f}" if isinstance(v, float) else f"{k}: {v}" for k, v in result.items()))
    finally:
        blender_fire_addon.unregister()


if __name__ == "__main__":
    main()
