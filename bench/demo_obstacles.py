"""Obstacles and Blender force fields at work, from the engine alone (issue 11): density pictures and the
figures the tests check.

Scenes (each also without the obstacle or field, for comparison):
* plate: a 1 m plate 4 cm thick, 0.3 m above a 0.5 m burning square;
* log: a log (radius 0.1 m) across the fire, 0.25 m up;
* ledge + wind: a torch-sized fire under a ledge sticking out of a wall, in a Blender Wind field blowing
  towards the wall;
* vortex: a Blender Vortex field (PLANE shape, tube falloff) around the fire.

Pictures are the density summed along the view (side views along Y, the log's along X, the vortex's from
above), orange on black, the obstacles in blue. Written to out/demo_obstacles/ (or the folder given).

    .venv/bin/python bench/demo_obstacles.py [OUTDIR]
"""

import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


from blender_fire_addon.core import (  # noqa: E402
    FieldSettings,
    FireSettings,
    ForceField,
    GridSpec,
    Obstacle,
    ObstacleSettings,
    Simulation,
    SurfaceSource,
    shapes,
    voxelize,
)
from tools.images import save_png  # noqa: E402

GRID = GridSpec(0.02, (-1.0, -1.0, -0.2), (1.0, 1.0, 1.4))


def fire(source, obstacles=(), fields=(), steps=96, seed=3):
    settings = FireSettings(seed=seed, field=FieldSettings(force_fields=tuple(fields)))
    sim = Simulation(settings, [source], obstacles=list(obstacles))
    times = []
    for _ in range(steps):
        start = time.perf_counter()
        sim.step()
        times.append(time.perf_counter() - start)
    start = time.perf_counter()
    volume = voxelize(sim.frame(), GRID, obstacles=list(obstacles))
    return sim, volume.to_dense(), 1000 * float(np.median(times[20:])), 1000 * (time.perf_counter() - start)


def centres():
    return np.moveaxis(
        GRID.voxel_centres(np.stack(np.meshgrid(*[np.arange(n) for n in GRID.shape], indexing="ij"), -1)), -1, 0
    )


def picture(density, obstacles, axis, path):
    """Density summed along ``axis`` (1: side view along Y, 0: along X, 2: from above), obstacles in blue."""
    image = np.clip(density.sum(axis=axis) / 15.0, 0, 1).T[::-1]
    rgb = np.stack([image, 0.6 * image, 0.2 * image], -1)
    points = np.stack(centres(), -1).reshape(-1, 3)
    for obstacle in obstacles:
        solid = (obstacle.distance(points) < 0).reshape(GRID.shape).any(axis=axis).T[::-1]
        rgb[solid] = 0.5 * rgb[solid] + [0.1, 0.15, 0.5]
    save_png(path, np.kron(rgb, np.ones((2, 2, 1))))


def spread_under(density, height, depth=0.08):
    x, y, z = centres()
    slab = (z > height - depth) & (z < height)
    r = np.hypot(x, y)[slab & (density > 0.05)]
    return float(np.quantile(r, 0.9)) if r.size else 0.0


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "out" / "demo_obstacles")
    out.mkdir(parents=True, exist_ok=True)

    def square(size=0.5, n=20):
        return SurfaceSource(*shapes.plane((size, size), (4, 4))[:2], glimmers_per_step=(n, n))

    x, y, z = centres()

    # Plate above a fire.
    plate = Obstacle(*shapes.box((1.0, 1.0, 0.04), (0, 0, 0.3))[:2], settings=ObstacleSettings(thickness=0.0))
    _, free, t_free, v_free = fire(square())
    _, under, t_plate, v_plate = fire(square(), [plate])
    footprint = (np.abs(x) < 0.5) & (np.abs(y) < 0.5)
    inset = (np.abs(x) < 0.46) & (np.abs(y) < 0.46)  # off its rim, where flames that went round rise
    print(
        f"plate: step {t_free:.1f} → {t_plate:.1f} ms, voxelize {v_free:.0f} → {v_plate:.0f} ms; density inside "
        f"{under[footprint & (np.abs(z - 0.3) < 0.02)].max():.3f}, above (> 1 voxel, off the rim) "
        f"{under[inset & (z > 0.34)].max():.3f}; 90 % radius of the flames just under it "
        f"{spread_under(free, 0.28):.2f} m without the plate, {spread_under(under, 0.28):.2f} m with it"
    )
    picture(free, [], 1, out / "plate_without.png")
    picture(under, [plate], 1, out / "plate_with.png")

    # Log across a fire.
    log = Obstacle(*shapes.closed_cylinder(0.1, 1.2, 24, (0, 0, 0.25)), settings=ObstacleSettings(thickness=0.0))
    _, free, _, _ = fire(square(0.6), seed=5)
    sim, around, t_log, _ = fire(square(0.6), [log], seed=5)
    inside = (np.abs(x) < 0.6) & (np.hypot(y, z - 0.25) < 0.1 * np.cos(np.pi / 24))
    print(
        f"log: step {t_log:.1f} ms; density inside {around[inside].max():.3f}; chain particles inside "
        f"{int((log.distance(sim.frame().positions.reshape(-1, 3)) < 0).sum())}"
    )
    picture(free, [], 0, out / "log_without.png")
    picture(around, [log], 0, out / "log_with.png")

    # A small fire under a ledge on a wall, a Wind blowing at the wall (the field's Z points along −X).
    wall = Obstacle(*shapes.box((0.1, 1.2, 1.6), (-0.45, 0, 0.6))[:2], name="wall")
    ledge = Obstacle(*shapes.box((0.5, 0.8, 0.08), (-0.15, 0, 0.55))[:2], name="ledge")
    m = np.eye(4)
    m[:3, :3] = [[0, 0, -1], [0, 1, 0], [1, 0, 0]]  # local Z → world −X
    m[:3, 3] = [0.8, 0, 0.3]
    wind = ForceField("WIND", m, strength=1.0)
    torch = SurfaceSource(*shapes.sphere(0.08, 12, 6, centre=(-0.2, 0, 0.15))[:2], glimmers_per_step=(8, 8))
    _, open_air, _, _ = fire(torch, fields=[wind])
    torch = SurfaceSource(*shapes.sphere(0.08, 12, 6, centre=(-0.2, 0, 0.15))[:2], glimmers_per_step=(8, 8))
    _, sheltered, t_ledge, _ = fire(torch, [wall, ledge], [wind])
    solid = (np.abs(x + 0.45) < 0.05) | ((np.abs(x + 0.15) < 0.25) & (np.abs(z - 0.55) < 0.04) & (np.abs(y) < 0.4))
    print(f"ledge + wind: step {t_ledge:.1f} ms; density inside the wall or ledge {sheltered[solid].max():.3f}")
    picture(open_air, [], 1, out / "ledge_without.png")
    picture(sheltered, [wall, ledge], 1, out / "ledge_with.png")

    # A Vortex field round the fire.
    vortex = ForceField(
        "VORTEX", strength=4.0, falloff_type="TUBE", use_radial_max=True, radial_max=0.6, radial_falloff=1.0
    )
    _, still, _, _ = fire(square())
    _, spun, t_vortex, _ = fire(square(), fields=[vortex])
    picture(still, [], 2, out / "vortex_without_top.png")
    picture(spun, [], 2, out / "vortex_with_top.png")
    print(f"vortex: step {t_vortex:.1f} ms")
    print(f"pictures in {out}")


if __name__ == "__main__":
    main()
