"""The light table (paper §3.4): power follows density, colour follows temperature, jitter is small and
repeatable per frame."""

import numpy as np
import pytest

from blender_fire_addon.core import (
    FireSettings,
    FireSettingsError,
    GlimmerFrame,
    GlimmerSettings,
    Simulation,
    SurfaceSource,
    VolumeSource,
    shapes,
)
from blender_fire_addon.core.density import DensitySettings, reach_on, voxelize
from blender_fire_addon.core.grid import GridSpec
from blender_fire_addon.core.lights import LightTableSettings, blackbody_rgb, light_bounds, light_table
from tests.support.frames import make_frame, vertical_chain
from tests.support.settings import calm_settings

GRID = GridSpec(0.01, (-0.5, -0.5, -0.1), (0.5, 0.5, 0.8))
THIN = DensitySettings(thickness=0.06)
"""Glimmers thin enough to stay apart and inside GRID."""
THICKNESS = THIN.thickness


def lights(volume, *args, flame_thickness=THICKNESS, **kwargs):
    """The light table of glimmers of the default thickness (or ``flame_thickness``)."""
    return light_table(volume, *args, flame_thickness=flame_thickness, **kwargs)


def sheet_watts(volume, settings=None, thickness=THICKNESS):
    """The power the table should shed: W per m² of flame sheet (∫ flame dV / thickness) × strength."""
    s = settings or LightTableSettings()
    return s.watts_per_square_metre * s.strength * volume.total_flame() / thickness


def fire(chains, **kwargs):
    return voxelize(make_frame(chains, **kwargs), GRID, THIN)


def test_total_power_follows_the_area_of_flame_sheet():
    s = LightTableSettings(cells=(2, 2, 3), strength=3.0)
    one = fire([vertical_chain(-0.2, 0, 0)])
    two = fire([vertical_chain(-0.2, 0, 0), vertical_chain(0.2, 0.1, 0.1)])
    for volume in (one, two):
        table = lights(volume, s, frame=1)
        assert table.total_power == pytest.approx(3 * 60 * volume.total_flame() / THICKNESS, rel=1e-5)
    assert lights(two, s).total_power == pytest.approx(2 * lights(one, s).total_power, rel=1e-3)
    # the same flame volume in glimmers twice as thick is half the sheet: half the light
    assert lights(one, s, flame_thickness=2 * THICKNESS).total_power == pytest.approx(
        lights(one, s).total_power / 2, rel=1e-6
    )
    old = fire([vertical_chain(-0.2, 0, 0)], ages=[0.8])  # old gas glows less: less light
    assert 0 < lights(old, s).total_power < lights(one, s).total_power


def test_power_does_not_depend_on_the_resolution():
    frame = make_frame([vertical_chain(0, 0, 0), vertical_chain(0.05, 0, 0.1)])
    coarse = lights(voxelize(frame, GridSpec(0.01, (-0.3, -0.3, -0.1), (0.3, 0.3, 0.7))))
    fine = lights(voxelize(frame, GridSpec(0.005, (-0.3, -0.3, -0.1), (0.3, 0.3, 0.7))))
    assert coarse.total_power == pytest.approx(fine.total_power, rel=0.02)


def test_no_glimmers_means_no_light():
    frame = make_frame([vertical_chain()])
    empty = GlimmerFrame(**{k: (v[:0] if isinstance(v, np.ndarray) else v) for k, v in vars(frame).items()})
    table = lights(voxelize(empty, GRID), LightTableSettings(cells=(2, 2, 3)), frame=5)
    assert len(table) == 12
    assert np.all(table.powers == 0) and np.all(table.colours == 0)
    assert np.all(np.isfinite(table.positions))
    dead = voxelize(make_frame([vertical_chain()], ages=[1.0]), GRID, DensitySettings(amplitude_fade=1.0))
    assert lights(dead).total_power == 0


def test_each_light_gets_the_density_of_its_own_cell():
    left = fire([vertical_chain(-0.3, 0, 0.1, 0.2)])
    box = ((-0.5, -0.5, -0.1), (0.5, 0.5, 0.8))
    table = lights(left, LightTableSettings(cells=(2, 1, 1), jitter=0), bounds=box)
    assert table.powers[0] > 0 and table.powers[1] == 0
    np.testing.assert_allclose(table.positions, [[-0.25, 0, 0.35], [0.25, 0, 0.35]], atol=1e-6)


def test_lights_sit_near_their_cell_centres_and_stir_repeatably_per_frame():
    volume = fire([vertical_chain(-0.2, -0.1, 0), vertical_chain(0.2, 0.1, 0.1)])
    s = LightTableSettings(cells=(2, 2, 3), jitter=0.1, seed=4)
    still = lights(volume, LightTableSettings(cells=(2, 2, 3), jitter=0.0), frame=3)
    lo, hi = still.bounds
    cell = (hi - lo) / np.array([2, 2, 3])
    a, again, b = (lights(volume, s, frame=f) for f in (3, 3, 4))
    np.testing.assert_array_equal(a.positions, again.positions)
    assert not np.allclose(a.positions, b.positions)
    for table in (a, b):
        offset = np.abs(table.positions - still.positions)
        assert np.all(offset <= 0.1 * cell + 1e-6)
        assert offset.max() > 0.02 * cell.min()
    other_seed = lights(volume, LightTableSettings(cells=(2, 2, 3), jitter=0.1, seed=5), frame=3)
    assert not np.allclose(a.positions, other_seed.positions)
    negative = lights(volume, s, frame=-7)  # frames before 0 stir too, differently from frame 7
    assert not np.allclose(negative.positions, lights(volume, s, frame=7).positions)


def test_one_light_at_the_centre_carries_all_the_power():
    volume = fire([vertical_chain(-0.2, 0, 0), vertical_chain(0.2, 0.1, 0.1)])
    lo, hi = volume.world_bounds()
    table = lights(volume, LightTableSettings(cells=(1, 1, 1), jitter=0), bounds=(lo, hi))
    np.testing.assert_allclose(table.positions[0], (lo + hi) / 2, atol=1e-6)
    whole = lights(volume, LightTableSettings(cells=(1, 1, 1), jitter=0))  # default: the whole domain
    np.testing.assert_allclose(whole.positions[0], (np.add(GRID.domain_min, GRID.domain_max)) / 2, atol=1e-6)
    assert whole.total_power == pytest.approx(table.total_power, rel=1e-6)
    assert table.total_power == pytest.approx(sheet_watts(volume), rel=1e-5)


def test_colour_follows_the_mean_temperature():
    young = lights(fire([vertical_chain()], ages=[0.0]), LightTableSettings(cells=(1, 1, 1)))
    old = lights(fire([vertical_chain()], ages=[0.8]), LightTableSettings(cells=(1, 1, 1)))
    assert young.temperatures[0] > old.temperatures[0]
    assert young.colours[0, 1] / young.colours[0, 0] > old.colours[0, 1] / old.colours[0, 0]  # yellower
    np.testing.assert_allclose(young.colours[0], blackbody_rgb(young.temperatures[0]), rtol=1e-5)


def test_blackbody_ramp():
    rgb = blackbody_rgb([0.0, 800.0, 1500.0, 2500.0, 6500.0])
    np.testing.assert_array_equal(rgb[0], 0)
    assert np.all(rgb[1:].max(axis=1) == pytest.approx(1.0))
    green_over_red = rgb[1:, 1] / rgb[1:, 0]
    assert np.all(np.diff(green_over_red) > 0)  # cooler is redder
    assert rgb[1, 0] == 1 and rgb[1, 2] < 1e-3  # 800 K: deep red
    np.testing.assert_allclose(rgb[4], 1.0, atol=0.1)  # 6500 K: close to white
    assert blackbody_rgb(np.full((2, 3), 1200.0)).shape == (2, 3, 3)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"cells": (0, 1, 1)}, ["cells x", "[1, 64]"]),
        ({"cells": (2, 2)}, ["cells"]),
        ({"cells": (1, 1.5, 1)}, ["cells y", "whole"]),
        ({"jitter": 0.9}, ["jitter", "[0, 0.5]"]),
        ({"strength": -1}, ["light strength"]),
        ({"watts_per_square_metre": float("nan")}, ["watts_per_square_metre"]),
        ({"seed": -1}, ["seed"]),
    ],
)
def test_settings_name_the_bad_parameter(kwargs, words):
    with pytest.raises(FireSettingsError) as error:
        LightTableSettings(**kwargs)
    for word in words:
        assert word in str(error.value)


def test_bad_bounds_are_rejected():
    with pytest.raises(FireSettingsError, match="bounds"):
        lights(fire([vertical_chain()]), bounds=((0, 0, 0), (-1, 1, 1)))


def sphere_fire(seed=3):
    sphere = SurfaceSource(*shapes.sphere(0.5, 24, 12)[:2], glimmers_per_step=(5, 10))
    return Simulation(FireSettings(seed=seed), [sphere])


def test_with_no_jitter_the_lights_stand_still_over_a_bake():
    """The table's box is fixed over the bake (light_bounds): with jitter 0 no light moves, frame after frame,
    though the fire's own bounding box changes every frame (which the table used to follow)."""
    sim = sphere_fire()
    grid = GridSpec.from_resolution((-1.5, -1.5, -1.5), (1.5, 1.5, 3.5), 48)
    density = DensitySettings()
    bounds = light_bounds(np.concatenate([src.world_vertices() for src in sim.sources]), sim.settings, density, grid)
    settings = LightTableSettings(jitter=0.0)
    positions, fire_tops, total = [], [], 0.0
    for frame in range(1, 25):
        for _ in range(2):
            sim.step()
        volume = voxelize(sim.frame(), grid, density)
        table = lights(volume, settings, frame=frame, bounds=bounds, flame_thickness=density.thickness)
        positions.append(table.positions)
        fire_tops.append(volume.grid_bounds()[1][2])
        assert table.total_power == pytest.approx(sheet_watts(volume, settings, density.thickness), rel=1e-5)
        total += table.total_power
    assert total > 0 and np.ptp(fire_tops) > 0.1
    for p in positions[1:]:
        np.testing.assert_array_equal(p, positions[0])


def test_the_light_box_is_the_emitters_grown_by_the_reach_of_the_longest_straight_chain():
    """In a calm field with buoyancy and wind, every chain is straight; the longest, fastest one ends exactly
    at the formula's tip, and the fire's density stays inside the box."""
    glimmers = GlimmerSettings(
        max_length=(8, 8),
        speed_multiplier=(0.9, 1.25),
        attached_fraction=1.0,
        length_interval=(0.04, 0.04),
        mass=(0.5, 1.0),
    )
    settings = calm_settings(
        glimmers=glimmers, wind=(0.6, -0.2, 0.0), buoyancy=9.0, buoyancy_max_speed=3.0, time_step=0.02
    )
    plane = SurfaceSource(*shapes.plane((0.4, 0.4), (2, 2))[:2], glimmers_per_step=(30, 30))
    sim = Simulation(settings, [plane])
    grid = GridSpec(0.02, (-1.0, -1.0, -0.5), (1.5, 1.0, 2.5))
    density = DensitySettings()
    lo, hi = light_bounds(plane.world_vertices(), settings, density, grid)
    h, m = settings.glimmers.chain_step, 1.25
    tau = np.arange(1, 8) * h
    tip = h * m * (7 * np.array([0.6, -0.2, 0.0]) + [0, 0, (3 * -np.expm1(-3 * tau)).sum()])
    r = reach_on(density, 0.02, mass=1.0)
    np.testing.assert_allclose(lo, [-0.2 - r, -0.2 - r + tip[1], -r], atol=1e-12)
    np.testing.assert_allclose(hi, [0.2 + r + tip[0], 0.2 + r, r + tip[2]], atol=1e-12)
    for _ in range(16):  # the first births are 0.28 s old: 7 intervals, full length
        sim.step()
    g = sim.glimmers
    full = g.length == 8
    offsets = g.chain[full, 7] - g.chain[full, 0]
    fastest = np.argmax(g.speed_multiplier[full])
    np.testing.assert_allclose(offsets[fastest], tip * g.speed_multiplier[full][fastest] / m, rtol=1e-9)
    assert g.speed_multiplier[full].max() > 1.2
    fire_lo, fire_hi = voxelize(sim.frame(), grid, density).grid_bounds()
    assert np.all(fire_lo >= lo - grid.voxel_size) and np.all(fire_hi <= hi + grid.voxel_size)


def test_the_light_box_holds_almost_all_of_a_default_fire():
    """Turbulence and detached glimmers carry some fire beyond the box (it lights the outer cells); for the
    default fire that is a few percent of its density."""
    sim = sphere_fire(5)
    grid = GridSpec.from_resolution((-1.5, -1.5, -1.5), (1.5, 1.5, 3.5), 48)
    density = DensitySettings()
    lo, hi = light_bounds(sim.sources[0].world_vertices(), sim.settings, density, grid)
    inside = total = 0.0
    for step in range(60):
        sim.step()
        if step > 30 and step % 4 == 0:
            dense = voxelize(sim.frame(), grid, density).to_dense()
            centres = grid.voxel_centres(np.argwhere(dense > 0))
            within = np.all((centres >= lo) & (centres <= hi), axis=1)
            inside += dense[dense > 0][within].sum()
            total += dense.sum()
    assert inside > 0.95 * total
    assert np.all(hi - lo < np.subtract(grid.domain_max, grid.domain_min))  # tighter than the domain


def test_lights_ride_with_a_moving_domain():
    """The box is in the grid's space: when the domain (and the fire with it) moves, the lights move with it."""
    sim = sphere_fire()
    for _ in range(30):
        sim.step()
    frame = sim.frame()
    a = GridSpec(0.05, (-1.0, -1.0, -1.0), (1.0, 1.0, 2.0), np.eye(4))
    turn = np.eye(4)
    turn[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    turn[:3, 3] = (2.0, 0.5, -0.3)
    b = GridSpec(0.05, a.domain_min, a.domain_max, turn)
    moved = GlimmerFrame(
        **{
            **vars(frame),
            "positions": (frame.positions.astype(np.float64) @ turn[:3, :3].T + turn[:3, 3]).astype(np.float32),
        }
    )
    settings = LightTableSettings(jitter=0.1)
    bounds = ((-0.8, -0.8, -0.8), (0.8, 0.8, 1.5))
    ta = lights(voxelize(frame, a), settings, frame=4, bounds=bounds)
    tb = lights(voxelize(moved, b), settings, frame=4, bounds=bounds)
    np.testing.assert_allclose(tb.positions, ta.positions @ turn[:3, :3].T + turn[:3, 3], atol=1e-5)
    np.testing.assert_allclose(tb.powers, ta.powers, rtol=1e-4)


def test_light_bounds_fall_back_to_the_domain_when_the_emitters_are_outside_it():
    grid = GridSpec(0.1, (0, 0, 0), (1, 1, 1))
    box = VolumeSource(*shapes.box((0.2, 0.2, 0.2), (5.0, 5.0, 5.0))[:2])
    lo, hi = light_bounds(box.world_vertices(), FireSettings(), DensitySettings(), grid)
    np.testing.assert_array_equal(lo, (0, 0, 0))
    np.testing.assert_array_equal(hi, (1, 1, 1))
