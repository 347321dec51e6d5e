"""What obstacles and Blender force fields cost (issue 11): step time with 0, 1 and 5 of each, the distance
field's build time, a deforming obstacle rebuilt every step, and voxelize with the density shadow.

Scene: bench_step's (a sphere source kept at about 1000 glimmers of max length 8, 3 flow primitives, about
50 vortex particles). Obstacles sit where the fire meets them: a plate above it (1), plus two logs across
its top and two walls beside it (5). Fields: a Wind with falloff (1), plus a Force, a Vortex, a Turbulence
and a Drag (5). Configurations run in turns, so machine load spreads evenly over them; times are this
process's CPU time.

    .venv/bin/python bench/bench_obstacles_fields.py [--rounds 12] [--steps 10]
"""

import argparse
import pathlib
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from bench_step import build  # noqa: E402

from blender_fire_addon.core import (  # noqa: E402
    DensitySettings,
    ForceField,
    GridSpec,
    Obstacle,
    ObstacleSettings,
    Simulation,
    shapes,
    voxelize,
)

# This process's CPU time: on a machine shared with other work it varies far less than the wall clock
# (numpy runs single-threaded here, so CPU time is the time the work takes).
CLOCK = time.process_time


# As the add-on sets it for bench_voxelize's grid (128 voxels over 2.2 m): 1.5 times the glimmers' reach there
# (0.33 m), which the density shadow needs (core.obstacles refuses a shorter one).
SETTINGS = ObstacleSettings(shadow=0.5)


def obstacles(count):
    made = [Obstacle(*shapes.box((1.4, 1.4, 0.05), (0, 0, 1.0))[:2], settings=SETTINGS, name="plate")]
    if count > 1:
        made += [
            Obstacle(*shapes.closed_cylinder(0.08, 1.4, 24, (0, 0.2, 0.6)), settings=SETTINGS, name="log x"),
            Obstacle(*shapes.closed_cylinder(0.08, 1.4, 24, (0.2, 0, 0.72), "y"), settings=SETTINGS, name="log y"),
            Obstacle(*shapes.box((0.05, 1.4, 1.4), (0.65, 0, 0.3))[:2], settings=SETTINGS, name="wall +x"),
            Obstacle(*shapes.box((1.4, 0.05, 1.4), (0, -0.65, 0.3))[:2], settings=SETTINGS, name="wall -y"),
        ]
    return made[:count]


def matrix(location, angles=(0.0, 0.0, 0.0)):
    ax, ay, az = angles
    rx = np.array([[1, 0, 0], [0, np.cos(ax), -np.sin(ax)], [0, np.sin(ax), np.cos(ax)]])
    rz = np.array([[np.cos(az), -np.sin(az), 0], [np.sin(az), np.cos(az), 0], [0, 0, 1]])
    m = np.eye(4)
    m[:3, :3] = rz @ rx
    m[:3, 3] = location
    return m


def force_fields(count):
    made = [
        ForceField("WIND", matrix((-1.0, 0, 0.3), (0, 1.4, 0)), strength=1.5, falloff_power=1.0),
        ForceField("FORCE", matrix((0.4, 0.4, 0.8)), strength=-1.0, falloff_power=2.0),
        ForceField("VORTEX", matrix((0, 0, 0)), strength=2.0, falloff_type="TUBE", use_radial_max=True, radial_max=0.8),
        ForceField("TURBULENCE", matrix((0, 0, 0)), strength=1.0, size=0.3),
        ForceField("DRAG", matrix((0, 0, 1.0)), linear_drag=0.2, quadratic_drag=0.2, falloff_power=1.0),
    ]
    return made[:count]


class Deforming:
    """A log that bends a little every step: its field is rebuilt each step."""

    def __init__(self):
        self.rest, tris = shapes.closed_cylinder(0.08, 1.4, 24, (0, 0.2, 0.6))
        self.obstacle = Obstacle(self.rest, tris, name="bending log")
        self.step = 0

    def before_step(self):
        self.step += 1
        bent = self.rest.copy()
        bent[:, 2] += 0.05 * np.sin(0.2 * self.step) * (bent[:, 0] / 0.7) ** 2
        self.obstacle.set_geometry(bent)


def configurations():
    def sim(obstacle_count=0, field_count=0, deforming=None):
        base = build()
        settings = base.settings.replace(field={"force_fields": tuple(force_fields(field_count))})
        found = obstacles(obstacle_count) + ([deforming.obstacle] if deforming else [])
        return Simulation(settings, base.sources, obstacles=found), deforming

    bending = Deforming()
    return {
        "nothing": sim(),
        "1 obstacle": sim(1),
        "5 obstacles": sim(5),
        "1 deforming obstacle": sim(deforming=bending),
        "1 force field": sim(field_count=1),
        "5 force fields": sim(field_count=5),
        "5 obstacles + 5 fields": sim(5, 5),
    }


def bench_steps(rounds, steps):
    configs = configurations()
    for sim, deforming in configs.values():
        for _ in range(60):  # warm up to the steady state
            if deforming:
                deforming.before_step()
            sim.step()
    times = {name: [] for name in configs}
    for _ in range(rounds):
        for name, (sim, deforming) in configs.items():
            for _ in range(steps):
                if deforming:
                    deforming.before_step()
                t = CLOCK()
                sim.step()
                times[name].append(CLOCK() - t)
    base = statistics.median(times["nothing"])
    print(
        f"step CPU time, median of {rounds * steps} steps (interleaved), about "
        f"{len(configs['nothing'][0].glimmers)} glimmers:"
    )
    for name, ts in times.items():
        ms = 1000 * statistics.median(ts)
        print(f"  {name:24s} {ms:6.2f} ms   ×{ms / (1000 * base):.2f}")
    return configs


def bench_builds():
    print("distance field build (once per static obstacle; rigid motion reuses it):")
    meshes = {
        "plate (12 triangles)": shapes.box((1.4, 1.4, 0.05))[:2],
        "log (96 triangles)": shapes.closed_cylinder(0.08, 1.4, 24),
        "sphere (1024 triangles)": shapes.sphere(0.5, 32, 16)[:2],
        "sphere (4096 triangles)": shapes.sphere(0.5, 64, 32)[:2],
    }
    for name, (v, t) in meshes.items():
        runs = []
        for _ in range(3):
            start = CLOCK()
            o = Obstacle(v, t)
            runs.append(CLOCK() - start)
        f = o.field
        print(
            f"  {name:24s} {1000 * min(runs):7.1f} ms   grid {f.shape}, spacing {f.spacing * 100:.1f} cm, "
            f"exact to {f.exact_radius:.2f} m"
        )
    bending = Deforming()
    runs = []
    for _ in range(12):
        bending.before_step()
        start = CLOCK()
        bending.obstacle.begin_step(1 / 48)
        runs.append(CLOCK() - start)
    f = bending.obstacle.field
    print(
        f"  {'deforming log, per step':24s} {1000 * statistics.median(runs[2:]):7.1f} ms   grid {f.shape}, spacing "
        f"{f.spacing * 100:.1f} cm, exact to {f.exact_radius:.2f} m (from the last step's closest triangles)"
    )


def bench_voxelize(configs):
    sim = configs["5 obstacles"][0]
    frame = sim.frame()
    grid = GridSpec.from_resolution((-1.0, -1.0, -0.6), (1.0, 1.0, 1.6), 128)
    density = DensitySettings()
    for label, obstacle_list in (("no obstacles", []), ("5 obstacles", sim.obstacles)):
        runs = []
        for _ in range(3):
            start = CLOCK()
            volume = voxelize(frame, grid, density, obstacles=obstacle_list)
            runs.append(CLOCK() - start)
        print(
            f"  voxelize at 128, {label:13s} {1000 * min(runs):6.1f} ms  "
            f"(shadow table: {volume.stats.get('shadow_voxels', 0)} voxels)"
        )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=12)
    parser.add_argument("--steps", type=int, default=10)
    args = parser.parse_args()
    configs = bench_steps(args.rounds, args.steps)
    bench_builds()
    print("density (one frame of the 5-obstacle run):")
    bench_voxelize(configs)


if __name__ == "__main__":
    main()
