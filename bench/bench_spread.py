"""Fire that spreads by itself (issue 24): the flame front's time on 100 000 faces, and a spreading fire's
step time beside the same fire lit everywhere at once.

* ``front``: ``core.spread`` arrival times from one ignition on a flat 100 352-face plate, horizontal (every
  way alike) and vertical (Upward Factor 20), and on a 100 000-face UV sphere (a curved surface lit at its
  equator); the median of ``--repeats`` runs;
* ``step``: the engine's step (births, growth, the flow, chains) on a 1 m vertical plate of 3 200 faces, the
  Campfire's glimmer rate, 48 steps a second, over ``--seconds`` seconds: lit everywhere from the start, and
  spreading from its bottom centre (Spread Speed 0.1 m/s, Burn Time 1.5 s). The spreading fire samples as
  many candidates per step (it draws over the whole surface, then keeps the burning ones), so its extra
  cost is the arrival time interpolated at each candidate and the front's checks at each step's end
  (core.live_spread: deformation, flares, taller flames); fewer points burn, so it has fewer glimmers;
* ``flares``: ``core.flare_ignition``'s test of one step's flares against the same 100 352-face plate not yet
  alight (``--flares`` flares inside its box grown by the reach, none touching it: the test's whole cost,
  every triangle still open; the vertices filed by cell at the first step), and a step where one touches it
  (the catch: its front spread from there).

    .venv/bin/python bench/bench_spread.py [--repeats 5] [--seconds 3]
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
    Simulation,
    SpreadSettings,
    SurfaceFront,
    SurfaceSource,
    shapes,
)
from blender_fire_addon.core.flame_jump import Ignition, SpreadingFire, SpreadingSurface  # noqa: E402
from blender_fire_addon.core.live_spread import LiveSpread  # noqa: E402


def welded(vertices, triangles):
    """One vertex per position (the UV sphere repeats its seam and poles, as a Blender mesh does not)."""
    keys, inverse = np.unique(np.round(vertices, 9), axis=0, return_inverse=True)
    return keys, inverse.reshape(-1)[triangles]


def vertical(vertices):
    return vertices[:, [0, 2, 1]] + [0.0, 0.0, 0.5]


def time_front(vertices, triangles, point, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        front = SurfaceFront(vertices, triangles, SpreadSettings(0.1))
        front.ignite(point, 0.0)
        front.spread()
        times.append(time.perf_counter() - start)
    return statistics.median(times), front.iterations


def spreading_plate(spread: bool):
    vertices, triangles, _ = shapes.plane((1.0, 1.0), (40, 40))
    vertices = vertical(vertices)
    source = SurfaceSource(vertices, triangles, glimmer_rate=150.0)
    if spread:  # as a bake has it: the front checked each step (deformation, flares, taller flames)
        surface = SpreadingSurface(
            "plate", vertices, triangles, settings=SpreadSettings(0.1), burn_time=1.5, jump_distance=0.15
        )
        LiveSpread(SpreadingFire([surface], [Ignition("ignition", (0.0, 0.0, 0.0), 0.0, 0.02)]), [source]).attach()
    return Simulation(FireSettings(seed=3, time_step=1 / 48), [source])


def time_steps(spread: bool, seconds: float):
    sim = spreading_plate(spread)
    times, live = [], []
    for _ in range(int(seconds * 48)):
        start = time.perf_counter()
        sim.step()
        times.append(time.perf_counter() - start)
        live.append(len(sim.frame().lengths))
    return statistics.median(times[24:]), float(np.mean(live[24:]))


def time_flares(vertices, triangles, count, repeats):
    """(test, catch) seconds: ``count`` flares near the plate's corners, out of its 10 cm reach; then one
    touching its middle."""
    source = SurfaceSource(vertices, triangles)
    surface = SpreadingSurface(
        "plate", vertices, triangles, settings=SpreadSettings(0.1), burn_time=4.0, jump_distance=0.1
    )
    rng = np.random.default_rng(0)
    corners = rng.choice([-0.58, 0.58], size=(count, 2)) + rng.uniform(-0.005, 0.005, (count, 2))
    far = np.column_stack([corners, rng.uniform(-0.01, 0.01, count)])

    class Flares:
        def __init__(self, points):
            self.base, n = np.asarray(points, float), len(points)
            self.detached, self.length, self.source = np.ones(n, bool), np.full(n, 3), np.full(n, 1, np.int32)

    tests, catches = [], []
    for _ in range(repeats):
        flares = LiveSpread(SpreadingFire([surface], []), [source])
        flares.attach()
        flares.step(Flares(far), [source], 1.0)  # born at another source (1); the first files the vertices
        start = time.perf_counter()
        flares.step(Flares(far), [source], 1.0)
        tests.append(time.perf_counter() - start)
        start = time.perf_counter()
        flares.step(Flares([(0.0, 0.0, 0.05)]), [source], 1.0)
        catches.append(time.perf_counter() - start)
        assert flares.catches == 1
    return statistics.median(tests), statistics.median(catches)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--flares", type=int, default=300)
    args = parser.parse_args()

    plate_v, plate_t, _ = shapes.plane((1.0, 1.0), (224, 224))
    sphere_v, sphere_t = welded(*shapes.sphere(0.5, segments=316, rings=158)[:2])
    for label, vertices, triangles, point in (
        ("horizontal plate", plate_v, plate_t, (0.0, 0.0, 0.0)),
        ("vertical plate", vertical(plate_v), plate_t, (0.0, 0.0, 0.0)),
        ("sphere", sphere_v, sphere_t, (0.5, 0.0, 0.0)),
    ):
        seconds, rounds = time_front(vertices, triangles, point, args.repeats)
        print(f"front  {label:17s} {len(triangles):7d} faces  {seconds:6.2f} s  ({rounds} rounds)")

    test, catch = time_flares(plate_v, plate_t, args.flares, args.repeats)
    print(f"flares {args.flares} near, none touching {len(plate_t):7d} faces  {test * 1e3:6.1f} ms a step")
    print(f"flares one touching (its catch)  {len(plate_t):7d} faces  {catch:6.2f} s")

    lit, lit_live = time_steps(False, args.seconds)
    spreading, spreading_live = time_steps(True, args.seconds)
    print(f"step   lit everywhere     {lit * 1e3:6.1f} ms  ({lit_live:.0f} glimmers on average)")
    print(f"step   spreading          {spreading * 1e3:6.1f} ms  ({spreading_live:.0f} glimmers on average)")
    print(f"step   spreading / lit    {spreading / lit:6.2f}")


if __name__ == "__main__":
    main()
