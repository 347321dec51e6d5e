"""Per-step time of the glimmer engine (issue 2's benchmark).

Scene: a sphere source kept at about 1000 live glimmers of max length 8, 3 flow primitives
(source, sink, vortex) and about 50 live vortex particles. Prints the median and spread of the step time.

    .venv/bin/python bench/bench_step.py [--steps 300]
"""

import argparse
import pathlib
import statistics
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from blender_fire_addon.core import (  # noqa: E402
    FieldSettings,
    FireSettings,
    FlowPrimitive,
    GlimmerSettings,
    Simulation,
    SurfaceSource,
    VortexParticleSettings,
    shapes,
)


def build(target_glimmers=1000, target_vortices=50):
    glimmers = GlimmerSettings(max_length=(8, 8), length_interval=(0.04, 0.04))
    steps_per_life = round((2 * 8 - 1) * 0.04 / (1 / 48))  # live ≈ births/step × life in steps
    per_step = round(target_glimmers / steps_per_life)
    vortex_life = 0.5
    vortex_per_step = round(target_vortices / (vortex_life * 48))
    settings = FireSettings(
        seed=7,
        glimmers=glimmers,
        field=FieldSettings(
            primitives=(
                FlowPrimitive("SOURCE", (0.3, 0, 0.2), power=0.5, radius=0.6),
                FlowPrimitive("SINK", (-0.3, 0, 0.8), power=0.5, radius=0.6),
                FlowPrimitive("VORTEX", (0, 0, 0.5), power=1.0, radius=0.8, axis=(0, 0, 1)),
            )
        ),
        vortices=VortexParticleSettings(
            per_step=(vortex_per_step, vortex_per_step), lifetime=(vortex_life, vortex_life)
        ),
    )
    source = SurfaceSource(*shapes.sphere(0.5)[:2], glimmers_per_step=(per_step, per_step))
    return Simulation(settings, [source])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    args = parser.parse_args()
    sim = build()
    for _ in range(60):  # warm up to the steady state
        sim.step()
    times = []
    for _ in range(args.steps):
        t = time.perf_counter()
        sim.step()
        times.append(time.perf_counter() - t)
    ms = sorted(1000 * t for t in times)
    print(
        f"glimmers live: {len(sim.glimmers)}  max length 8  flow primitives: 3  "
        f"vortex particles live: {len(sim.vortex_particles)}"
    )
    print(
        f"step time over {args.steps} steps: median {statistics.median(ms):.2f} ms, "
        f"p10 {ms[len(ms) // 10]:.2f} ms, p90 {ms[9 * len(ms) // 10]:.2f} ms  (target: median <= 5 ms)"
    )


if __name__ == "__main__":
    main()
