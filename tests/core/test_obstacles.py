"""Obstacles (core/obstacles.py): the velocity deflection, the chain steps, moving and deforming obstacles,
and the fire around them (Simulation + voxelize): a plate above a fire, a log across it."""

import numpy as np
import pytest

from blender_fire_addon.core import (
    DensitySettings,
    FireSettings,
    FireSettingsError,
    GridSpec,
    Obstacle,
    ObstacleSettings,
    Simulation,
    SurfaceSource,
    shapes,
    voxelize,
)

RNG = np.random.default_rng(5)
SOLID = ObstacleSettings(thickness=0.0, spread=0.0)


def box_obstacle(size=(0.6, 0.6, 0.2), centre=(0.0, 0.0, 0.0), settings=SOLID, **kw):
    return Obstacle(*shapes.box(size, centre)[:2], settings=settings, **kw)


def surface_points(obstacle, count=400):
    """Points on the obstacle's surface (φ = 0), found by walking random points along the normal."""
    lo, hi = obstacle.world_bounds()
    p = RNG.uniform(lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo), (count * 3, 3))
    for _ in range(6):
        phi, n, _ = obstacle.sample(p)
        p = p - phi[:, None] * n
    phi, n, _ = obstacle.sample(p)
    keep = (np.abs(phi) < 1e-7) & (np.linalg.norm(n, axis=1) > 0.5)
    return p[keep][:count], n[keep][:count]


# ---------------------------------------------------------------------------------------------- deflection
@pytest.mark.parametrize(
    "make", [lambda: box_obstacle(), lambda: Obstacle(*shapes.sphere(0.3, 24, 12)[:2], settings=ObstacleSettings())]
)
def test_at_the_surface_no_velocity_points_into_the_obstacle(make):
    obstacle = make()
    points, normal = surface_points(obstacle)
    assert len(points) > 100
    velocity = RNG.normal(size=points.shape) * 3.0
    out = obstacle.deflect(points, velocity)
    assert np.all(np.einsum("ij,ij->i", out, normal) >= -1e-9)
    leaving = np.einsum("ij,ij->i", velocity, normal) > 0  # already leaving: untouched
    np.testing.assert_array_equal(out[leaving], velocity[leaving])


def test_the_velocity_into_the_obstacle_fades_in_smoothly_over_the_band():
    s = ObstacleSettings(thickness=0.0, band=0.1, spread=0.0)
    obstacle = box_obstacle(settings=s)
    heights = np.linspace(0.0, 0.15, 31)  # above the top face (z = 0.1)
    points = np.c_[np.zeros((31, 2)), 0.1 + heights]
    velocity = np.tile([0.4, -0.3, -2.0], (31, 1))  # down, into the face
    out = obstacle.deflect(points, velocity)
    q = np.clip(heights / 0.1, 0, 1)
    kept = 1 - (1 - q * q * (3 - 2 * q))  # share of the normal speed left
    np.testing.assert_allclose(out[:, 2], -2.0 * kept, atol=1e-9)
    np.testing.assert_allclose(out[:, :2], velocity[:, :2], atol=1e-12)  # spread 0: tangential untouched
    np.testing.assert_array_equal(out[heights > 0.1001], velocity[heights > 0.1001])  # beyond the band


def test_permeability_lets_that_share_of_the_normal_speed_through():
    obstacle = box_obstacle(settings=ObstacleSettings(thickness=0.0, permeability=0.25, spread=0.0))
    out = obstacle.deflect(np.array([[0.0, 0.0, 0.1]]), np.array([[0.0, 0.0, -2.0]]))
    np.testing.assert_allclose(out, [[0.0, 0.0, -0.5]], atol=1e-9)


def test_spread_turns_the_blocked_speed_along_the_surface_keeping_the_speed():
    obstacle = box_obstacle(settings=ObstacleSettings(thickness=0.0, spread=1.0))
    points = np.c_[RNG.uniform(-0.2, 0.2, (50, 2)), np.full(50, -0.1)]  # on the bottom face
    velocity = np.c_[RNG.normal(size=(50, 2)), np.full(50, 3.0)]  # up, into it, and sideways
    out = obstacle.deflect(points, velocity)
    np.testing.assert_allclose(out[:, 2], 0.0, atol=1e-9)  # none left into the face
    tangential_in = velocity[:, :2]
    np.testing.assert_allclose(
        np.cross(np.c_[out[:, :2], np.zeros(50)], np.c_[tangential_in, np.zeros(50)]), 0.0, atol=1e-9
    )  # along the flow's own direction
    fast = np.linalg.norm(tangential_in, axis=1) > 1.0
    np.testing.assert_allclose(
        np.linalg.norm(out[fast], axis=1), np.linalg.norm(velocity[fast], axis=1), rtol=0.02
    )  # the gas keeps its speed
    head_on = obstacle.deflect(np.array([[0.0, 0.0, -0.1]]), np.array([[0.0, 0.0, 3.0]]))
    np.testing.assert_allclose(head_on, 0.0, atol=1e-9)  # a stagnation point stays one


def test_a_moving_obstacle_pushes_the_gas_and_a_rigid_move_keeps_its_field():
    obstacle = box_obstacle()
    builds = obstacle.rebuilds
    lift = np.eye(4)
    lift[2, 3] = 0.05
    obstacle.set_transform(lift)
    obstacle.begin_step(0.025)  # rising at 2 m/s
    assert obstacle.rebuilds == builds
    top = np.array([[0.1, 0.0, 0.15], [-0.2, 0.1, 0.15]])  # its top face, moved up
    np.testing.assert_allclose(obstacle.sample(top)[0], 0.0, atol=1e-7)
    pushed = obstacle.deflect(top, np.zeros((2, 3)))
    np.testing.assert_allclose(pushed, [[0, 0, 2.0], [0, 0, 2.0]], atol=1e-6)
    beside = obstacle.deflect(np.array([[0.3, 0.0, 0.05]]), np.zeros((1, 3)))
    np.testing.assert_allclose(beside, 0.0, atol=1e-6)  # a side face slides past the gas
    obstacle.begin_step(0.025)  # no new transform: at rest again
    np.testing.assert_allclose(obstacle.deflect(top, np.zeros((2, 3))), 0.0, atol=1e-12)


def test_a_deforming_obstacle_pushes_at_the_speed_its_surface_moves():
    vertices, triangles, _ = shapes.sphere(0.3, 24, 12)
    obstacle = Obstacle(vertices, triangles, settings=SOLID)
    for radius in (0.32, 0.34, 0.36):  # growing at 2 m/s
        obstacle.set_geometry(vertices * (radius / 0.3))
        obstacle.begin_step(0.01)
    assert obstacle.rebuilds == 4 and obstacle.deforming
    directions = RNG.normal(size=(30, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    speed = obstacle.sample(directions * 0.37)[2]
    np.testing.assert_allclose(speed, 2.0, rtol=0.05)
    pushed = obstacle.deflect(directions * 0.36, np.zeros((30, 3)))  # still air at the surface
    np.testing.assert_allclose(np.einsum("ij,ij->i", pushed, directions), 2.0, rtol=0.05)


def test_an_obstacle_placed_by_its_transform_equals_one_built_there():
    vertices, triangles = shapes.closed_cylinder(0.1, 0.8)
    m = np.eye(4)
    angle = 0.7
    m[:3, :3] = [[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]]
    m[:3, :3] *= [1.5, 1.0, 1.0]  # a scaled object
    m[:3, 3] = [0.2, -0.1, 0.4]
    placed = Obstacle(vertices, triangles, transform=m, settings=SOLID)
    built = Obstacle(vertices @ m[:3, :3].T + m[:3, 3], triangles, settings=SOLID)
    points = RNG.uniform(-1.0, 1.0, (500, 3)) + m[:3, 3]
    np.testing.assert_allclose(placed.distance(points), built.distance(points), atol=1e-9)
    # Turning it (rigid) keeps the field; scaling it rebuilds the field.
    turn = m.copy()
    turn[:3, :3] = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]]) @ m[:3, :3]
    placed.set_transform(turn)
    placed.begin_step(0.1)
    assert placed.rebuilds == 1
    turned = Obstacle(vertices @ turn[:3, :3].T + turn[:3, 3], triangles, settings=SOLID)
    # Equal but for trilinear interpolation on differently aligned grids (a tenth of a spacing at most).
    np.testing.assert_allclose(placed.distance(points), turned.distance(points), atol=0.1 * placed.field.spacing)
    grown = turn.copy()
    grown[:3, :3] *= 1.2
    placed.set_transform(grown)
    placed.begin_step(0.1)
    assert placed.rebuilds == 2


def test_open_meshes_are_shells_of_the_thickness():
    plane = Obstacle(*shapes.plane((1.0, 1.0), (2, 2))[:2], settings=ObstacleSettings(thickness=0.03))
    assert not plane.closed
    heights = np.array([-0.2, -0.1, -0.03, 0.03, 0.07, 0.17])  # beyond half a spacing from the sheet
    phi = plane.distance(np.c_[RNG.uniform(-0.4, 0.4, (6, 2)), heights])
    np.testing.assert_allclose(phi, np.abs(heights) - 0.03, atol=1e-6)
    middle = plane.distance(np.c_[RNG.uniform(-0.4, 0.4, (20, 2)), RNG.uniform(-0.01, 0.01, 20)])
    assert np.all(middle < 0)  # inside the shell


# ---------------------------------------------------------------------------------------------- chain steps
def test_a_step_through_a_thin_plate_stops_under_it_and_slides():
    s = ObstacleSettings(thickness=0.0, standoff=0.01)
    plate = box_obstacle((1.0, 1.0, 0.02), (0.0, 0.0, 0.3), settings=s)
    start = np.c_[RNG.uniform(-0.3, 0.3, (100, 2)), RNG.uniform(0.1, 0.25, 100)]
    step = np.c_[RNG.uniform(-0.1, 0.1, (100, 2)), np.full(100, 0.4)]  # straight through the plate
    end = plate.constrain(start, start + step)
    assert np.all(end[:, 2] <= 0.29 - 0.01 + 1e-6)  # stopped below it, standoff kept
    np.testing.assert_allclose(plate.distance(end), 0.01, atol=5e-4)  # to the tracing tolerance
    np.testing.assert_allclose(end[:, :2], start[:, :2] + step[:, :2], atol=1e-9)  # slid: tangential kept


def test_free_steps_are_untouched_and_particles_inside_are_pushed_out():
    obstacle = box_obstacle((0.4, 0.4, 0.4), settings=ObstacleSettings(thickness=0.0, standoff=0.01))
    start = RNG.uniform(-1.0, 1.0, (300, 3))
    start = start[obstacle.distance(start) > 0.3]
    end = start + RNG.normal(size=start.shape) * 0.05
    np.testing.assert_array_equal(obstacle.constrain(start, end), end)
    inside = RNG.uniform(-0.15, 0.15, (50, 3))  # a moving obstacle engulfed them
    out = obstacle.constrain(inside, inside + 0.01)
    assert np.all(obstacle.distance(out) >= 0.01 - 1e-3)


# ---------------------------------------------------------------------------------------------- the fire
PLATE_Z, PLATE_T = 0.3, 0.04
GRID = GridSpec(0.02, (-1.0, -1.0, -0.2), (1.0, 1.0, 1.0))


def plate_fire(with_plate: bool, steps=96):
    source = SurfaceSource(*shapes.plane((0.5, 0.5), (4, 4))[:2], glimmers_per_step=(20, 20))
    plate = (
        [Obstacle(*shapes.box((1.0, 1.0, PLATE_T), (0, 0, PLATE_Z))[:2], settings=ObstacleSettings(thickness=0.0))]
        if with_plate
        else []
    )
    sim = Simulation(FireSettings(seed=3), [source], obstacles=plate)
    for _ in range(steps):
        sim.step()
    return sim, plate


def voxel_centres(grid):
    return grid.voxel_centres(np.stack(np.meshgrid(*[np.arange(n) for n in grid.shape], indexing="ij"), -1))


def test_a_plate_above_a_fire_keeps_the_density_below_it_and_spreads_the_flames_sideways():
    spread = {}
    for with_plate in (False, True):
        sim, plate = plate_fire(with_plate)
        density = voxelize(sim.frame(), GRID, obstacles=plate).to_dense()
        x, y, z = np.moveaxis(voxel_centres(GRID), -1, 0)
        footprint = (np.abs(x) < 0.5) & (np.abs(y) < 0.5)
        inside = footprint & (np.abs(z - PLATE_Z) < PLATE_T / 2)
        # Above it by more than a voxel; its rim aside (two voxels), where flames that went round rise.
        within_rim = (np.abs(x) < 0.5 - 2 * GRID.voxel_size) & (np.abs(y) < 0.5 - 2 * GRID.voxel_size)
        above = within_rim & (z > PLATE_Z + PLATE_T / 2 + GRID.voxel_size)
        under = (z > PLATE_Z - PLATE_T / 2 - 0.08) & (z < PLATE_Z - PLATE_T / 2)
        if with_plate:
            assert density[inside].max() == 0.0
            assert density[above].max() == 0.0
            particles = sim.frame().positions.reshape(-1, 3)
            assert plate[0].distance(particles).min() >= 0.0
            over = (np.abs(particles[:, 0]) < 0.5) & (np.abs(particles[:, 1]) < 0.5) & (particles[:, 2] > PLATE_Z)
            assert not over.any()  # no chain went through
        else:
            assert density[inside].max() > 0.5 and density[above].max() > 0.5  # the flames do reach there
        radius = np.hypot(x, y)[under & (density > 0.05)]
        spread[with_plate] = np.quantile(radius, 0.9)
    assert spread[True] > 1.25 * spread[False]  # measured: 0.35 m → 0.48 m


def test_the_density_shadow_holds_in_a_turned_and_moved_domain_box():
    """An oriented grid (a Blender domain: its own space turned and moved) voxelizes in its own space; the
    shadow meets the obstacles in the world, so nothing may show above the plate there either."""
    sim, plate = plate_fire(True)
    angle = np.radians(30.0)
    box_to_world = np.eye(4)
    box_to_world[:3, :3] = [[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]]
    box_to_world[:3, :3] *= [[1.0, 1.0, 0.7]]  # half sizes 1 × 1 × 0.7 m
    box_to_world[:3, 3] = (0.1, -0.05, 0.45)
    grid = GridSpec.oriented(box_to_world, 100)
    density = voxelize(sim.frame(), grid, obstacles=plate).to_dense()
    x, y, z = np.moveaxis(voxel_centres(grid), -1, 0)
    within_rim = (np.abs(x) < 0.5 - 2 * grid.voxel_size) & (np.abs(y) < 0.5 - 2 * grid.voxel_size)
    above = within_rim & (z > PLATE_Z + PLATE_T / 2 + grid.voxel_size)
    under = within_rim & (z < PLATE_Z - PLATE_T / 2 - grid.voxel_size) & (z > PLATE_Z - 0.15)
    assert density[under].max() > 0.5 and density[above].max() == 0.0


def test_a_log_across_a_fire_keeps_the_density_out_of_the_log():
    log_centre, radius = (0.0, 0.0, 0.25), 0.1
    log = Obstacle(*shapes.closed_cylinder(radius, 1.2, 24, log_centre), settings=ObstacleSettings(thickness=0.0))
    source = SurfaceSource(*shapes.plane((0.6, 0.6), (4, 4))[:2], glimmers_per_step=(20, 20))
    sim = Simulation(FireSettings(seed=5), [source], obstacles=[log])
    for _ in range(96):
        sim.step()
    particles = sim.frame().positions.reshape(-1, 3)
    assert log.distance(particles).min() >= 0.0
    density = voxelize(sim.frame(), GRID, obstacles=[log]).to_dense()
    x, y, z = np.moveaxis(voxel_centres(GRID), -1, 0)
    r = np.hypot(y - log_centre[1], z - log_centre[2])
    # Exact geometry: the polygonal log's inscribed radius is radius·cos(π/24).
    inside = (np.abs(x) < 0.6) & (r < radius * np.cos(np.pi / 24))
    assert density[inside].max() == 0.0
    # The flames go round it: dense at its sides, and rising past its top on both sides, beside the wake.
    sides = (np.abs(x) < 0.3) & (np.abs(np.abs(y) - radius - 0.05) < 0.05) & (np.abs(z - log_centre[2]) < 0.03)
    assert density[sides].mean() > 0.3
    for side in (-1, 1):
        past = (np.abs(x) < 0.3) & (side * y > radius) & (z > log_centre[2] + radius + 0.05)
        assert density[past].max() > 0.3


def test_voxelize_says_when_an_obstacle_shadow_is_shorter_than_the_glimmers_reach():
    sim, plate = plate_fire(True, steps=10)
    short = Obstacle(
        *shapes.box((1.0, 1.0, PLATE_T), (0, 0, PLATE_Z))[:2], settings=ObstacleSettings(thickness=0.0, shadow=0.05)
    )
    with pytest.raises(FireSettingsError, match="shadow"):
        voxelize(sim.frame(), GRID, DensitySettings(), obstacles=[short])


@pytest.mark.parametrize("motion", ["moving", "deforming"])
def test_a_simulation_with_an_obstacle_resumes_bit_for_bit_from_its_saved_state(tmp_path, motion):
    vertices, triangles = shapes.closed_cylinder(0.08, 0.8, 16, (0, 0, 0.25))

    def scene(at_step):
        """The scene as a part of a bake would build it: the obstacle where it is at its first step."""
        source = SurfaceSource(*shapes.plane((0.5, 0.5), (4, 4))[:2], glimmers_per_step=(10, 10))
        v, t, m = pose(at_step)
        log = Obstacle(v, t, transform=m, settings=ObstacleSettings())
        return Simulation(FireSettings(seed=9), [source], obstacles=[log]), log

    def pose(step):
        if motion == "moving":
            m = np.eye(4)
            m[0, 3] = 0.01 * step
            return vertices, triangles, m
        bent = vertices + np.c_[np.zeros((len(vertices), 2)), 0.1 * np.sin(0.3 * step) * vertices[:, 0] ** 2]
        return bent, triangles, np.eye(4)

    def move(log, step):
        v, _, m = pose(step)
        if motion == "moving":
            log.set_transform(m)
        else:
            log.set_geometry(v)

    a, log_a = scene(0)
    for i in range(20):
        move(log_a, i)
        a.step()
    a.save(tmp_path / "state.npz")
    b, log_b = scene(19)
    b.load(tmp_path / "state.npz")
    np.testing.assert_array_equal(log_b.transform, log_a.transform)
    for i in range(20, 30):
        for sim, log in ((a, log_a), (b, log_b)):
            move(log, i)
            sim.step()
    np.testing.assert_array_equal(a.glimmers.chain, b.glimmers.chain)
    assert log_a.pressure.active
    np.testing.assert_array_equal(log_a.pressure.pressure, log_b.pressure.pressure)
    with pytest.raises(FireSettingsError, match="obstacles"):
        Simulation(FireSettings(seed=9), [SurfaceSource(*shapes.plane()[:2])]).load(tmp_path / "state.npz")


@pytest.mark.parametrize(
    "changes,message",
    [
        (dict(band=0.0), "obstacle band"),
        (dict(permeability=1.5), "obstacle permeability"),
        (dict(standoff=0.5), "obstacle standoff"),
        (dict(resolution=2), "obstacle resolution"),
        (dict(thickness=-0.1), "obstacle thickness"),
    ],
)
def test_bad_obstacle_settings_name_the_parameter(changes, message):
    with pytest.raises(FireSettingsError, match=message):
        ObstacleSettings(**changes)


def test_bad_obstacle_inputs_are_refused():
    v, t = shapes.box()[:2]
    with pytest.raises(FireSettingsError, match="transform"):
        Obstacle(v, t, transform=np.zeros((4, 4)))
    with pytest.raises(FireSettingsError, match="obstacles must be Obstacle"):
        Simulation(FireSettings(), [], obstacles=["wall"])
    with pytest.raises(FireSettingsError, match="settings must be ObstacleSettings"):
        Obstacle(v, t, settings={"band": 0.1})


def test_new_settings_rebuild_the_field_only_when_its_reach_or_spacing_must_change():
    obstacle = box_obstacle(settings=ObstacleSettings(thickness=0.03))
    point = np.array([[0.0, 0.0, 0.2]])  # 0.1 above the top face
    obstacle.set_settings(ObstacleSettings(thickness=0.0, permeability=0.5))
    assert obstacle.rebuilds == 1
    np.testing.assert_allclose(obstacle.distance(point), 0.1, atol=1e-6)  # the thickness applies at once
    obstacle.set_settings(ObstacleSettings(thickness=0.03, shadow=0.5))  # a longer reach: a new field
    assert obstacle.rebuilds == 2 and obstacle.field.exact_radius >= 0.53


def test_impact_pressure_is_the_smoothed_impacts_and_the_gas_escapes_away_from_them():
    plate = box_obstacle((1.0, 1.0, 0.04), (0.0, 0.0, 0.3))
    pressure = plate.pressure
    centre = np.array([[0.1, -0.05, 0.27]])  # just under the plate
    pressure.deposit(centre, np.array([2.0]))
    pressure.update()
    ijk = tuple(np.rint((centre[0] - pressure.origin) / pressure.spacing).astype(int))  # where it landed
    row = pressure.pressure[ijk[0] - 4 : ijk[0] + 5, ijk[1], ijk[2]]
    np.testing.assert_allclose(row / row.max(), np.array([1, 8, 28, 56, 70, 56, 28, 8, 1]) / 70)  # binomial
    assert pressure.pressure.max() == 1.0
    node = pressure.origin + np.array(ijk) * pressure.spacing
    angles = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    around = node + 0.15 * np.c_[np.cos(angles), np.sin(angles), np.zeros(12)]
    escape = pressure.escape(around)
    outward = (around - node)[:, :2] / 0.15
    assert np.all(np.einsum("ij,ij->i", escape[:, :2], outward) > 0.5)  # away from the impact
    assert np.all(np.linalg.norm(escape, axis=1) <= 1 + 1e-12)
    offsets = RNG.uniform(-0.06, 0.06, (20, 3))  # symmetric about its centre
    np.testing.assert_allclose(pressure.escape(node + offsets), -pressure.escape(node - offsets), atol=1e-9)
    pressure.update()  # no new impacts: gone
    assert not pressure.active


def test_in_still_air_flames_under_a_plate_still_spread_from_where_they_hit_it():
    spread = {}
    for with_plate in (False, True):
        source = SurfaceSource(*shapes.plane((0.5, 0.5), (4, 4))[:2], glimmers_per_step=(20, 20))
        plate = (
            [Obstacle(*shapes.box((1.0, 1.0, PLATE_T), (0, 0, PLATE_Z))[:2], settings=ObstacleSettings(thickness=0.0))]
            if with_plate
            else []
        )
        settings = FireSettings(seed=3).replace(field={"noise_amplitude": 0.0}, vortices={"per_step": (0, 0)})
        sim = Simulation(settings, [source], obstacles=plate)
        for _ in range(96):
            sim.step()
        density = voxelize(sim.frame(), GRID, obstacles=plate).to_dense()
        x, y, z = np.moveaxis(voxel_centres(GRID), -1, 0)
        under = (z > PLATE_Z - PLATE_T / 2 - 0.08) & (z < PLATE_Z - PLATE_T / 2)
        spread[with_plate] = np.quantile(np.hypot(x, y)[under & (density > 0.05)], 0.9)
    assert spread[True] > 1.3 * spread[False]
