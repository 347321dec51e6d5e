"""What issue 12's exactness costs: sub-steps, source sampling, a deforming volume, an oriented grid.

    .venv/bin/python bench/bench_exact.py [--repeats 30]

Prints medians (ms). Timings on the shared 2-core machine are noisy: compare lines of one run.
"""

import argparse
import pathlib
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from blender_fire_addon.core import (  # noqa: E402
    FireSettings,
    GlimmerSettings,
    Simulation,
    SurfaceSource,
    VolumeSource,
    shapes,
)
from blender_fire_addon.core.density import voxelize  # noqa: E402
from blender_fire_addon.core.grid import GridSpec  # noqa: E402


def median_ms(run, repeats):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        run()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def substeps(repeats):
    """Step time of a sphere emitting 40 glimmers per step, for length intervals down to 1 ms."""
    print("length interval  sub-steps  live glimmers  ms/step")
    for interval in (0.04, 0.01, 0.004, 0.001):
        glimmers = GlimmerSettings(max_length=(8, 8), length_interval=(interval, interval))
        settings = FireSettings(seed=1, glimmers=glimmers)
        sim = Simulation(settings, [SurfaceSource(*shapes.sphere(0.5)[:2], glimmers_per_step=(40, 40))])
        for _ in range(40):
            sim.step()
        ms = median_ms(sim.step, repeats)
        print(f"{interval:15.3f}  {settings.substeps:9d}  {len(sim.glimmers):13d}  {ms:7.2f}")


def sampling(repeats):
    rng = np.random.default_rng(0)
    vertices, tris, _ = shapes.sphere(0.5, 32, 16)
    weights = rng.random(len(vertices))
    plain = SurfaceSource(vertices, tris)
    weighted = SurfaceSource(vertices, tris, vertex_weights=weights)
    volume = VolumeSource(vertices, tris)
    for n in (100, 10000):
        ms = [median_ms(lambda src=src, n=n: src.sample(rng, n, 0.0), repeats) for src in (plain, weighted, volume)]
        print(f"sample {n:5d}: surface {ms[0]:6.2f} ms, weighted surface {ms[1]:6.2f} ms, volume {ms[2]:6.2f} ms")


def deforming_volume(repeats):
    """A volume emitter whose mesh changes every step: the inside test and the sampling cells are rebuilt."""
    for segments, rings in ((32, 16), (128, 64)):
        vertices, tris, _ = shapes.sphere(0.5, segments, rings)
        src = VolumeSource(vertices, tris, glimmers_per_step=(20, 20))
        sim = Simulation(FireSettings(seed=2), [src])
        for _ in range(20):
            sim.step()
        rigid = median_ms(sim.step, repeats)
        phase = [0.0]

        def deformed_step(src=src, sim=sim, vertices=vertices, phase=phase):
            phase[0] += 0.1
            src.set_geometry(vertices * (1.0 + 0.1 * np.sin(phase[0] + vertices[:, 2:3] * 4)))
            sim.step()

        print(
            f"volume emitter, {len(tris):6d} triangles: {rigid:6.2f} ms/step rigid, "
            f"{median_ms(deformed_step, repeats):6.2f} ms/step deforming"
        )


def oriented_grid(repeats):
    sim = Simulation(FireSettings(seed=3), [SurfaceSource(*shapes.sphere(0.5)[:2], glimmers_per_step=(5, 10))])
    for _ in range(96):
        sim.step()
    frame = sim.frame()
    aligned = GridSpec.from_resolution((-1.5, -1.5, -1.5), (1.5, 1.5, 3.5), 128)
    box = np.diag([1.5, 1.5, 2.5, 1.0])
    box[:3, 3] = (0.0, 0.0, 1.0)
    turn = np.eye(4)
    c, s = np.cos(0.5), np.sin(0.5)
    turn[:2, :2] = [[c, -s], [s, c]]
    oriented = GridSpec.oriented(turn @ box, 128)
    ms = [median_ms(lambda grid=grid: voxelize(frame, grid), repeats) for grid in (aligned, oriented)]
    print(
        f"voxelize {len(frame)} glimmers at 128: world-aligned {ms[0]:6.2f} ms, oriented (turned 0.5 rad) "
        f"{ms[1]:6.2f} ms"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    args = parser.parse_args()
    substeps(args.repeats)
    sampling(args.repeats)
    deforming_volume(args.repeats)
    oriented_grid(args.repeats)


if __name__ == "__main__":
    main()
