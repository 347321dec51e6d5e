"""Issue 27: the default fuel's flame heights follow Heskestad's law across sizes (not Froude's proportions), its
heat release counting the burning surface: the footprint, and a share of the emitters' sideways faces (walls),
so a solid burns taller than a plane of its footprint, the same whichever way it is turned about the vertical."""

import math

import numpy as np
import pytest

from blender_fire_addon.core import (
    FireSettings,
    FireSizeSettings,
    Simulation,
    SurfaceSource,
    VolumeSource,
    expected_flame_height,
    footprint,
    scaled_settings,
    shapes,
    wall_area,
)
from blender_fire_addon.core.fire_size import RISE_RESPONSE, WALL_SHARE, fire_heat_release, heskestad_height
from tests.support.plane_fire_tops import median_flame_top


def _turned(points, degrees, axis="z"):
    a = math.radians(degrees)
    c, s = math.cos(a), math.sin(a)
    if axis == "z":
        m = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    else:  # about x: a tilt
        m = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    return np.asarray(points, float) @ m.T


def test_the_default_fuel_follows_heskestad_not_froude():
    """A new fire's settings (FireSizeSettings()): flame heights over the 1 m reference fire's are Heskestad's
    L(D)/L(1 m) at 500 kW/m² (0.38 at 0.25 m, 2.39 at 4 m), not D (Froude: 0.25 and 4); the 1 m fire keeps the
    reference 1.5 m, as a 1 m pool at 500 kW/m² has (1.54 m)."""
    size = FireSizeSettings()
    assert size.heat_release == 500.0
    assert heskestad_height(1.0, 500.0) == pytest.approx(1.54, abs=0.01)
    assert expected_flame_height(size, 1.0) == pytest.approx(1.5)
    for d, ratio in ((0.25, 0.383), (4.0, 2.39)):
        assert expected_flame_height(size, d) / 1.5 == pytest.approx(ratio, abs=0.01), d
        assert expected_flame_height(size, d) / 1.5 != pytest.approx(d, rel=0.2)  # Froude's would be d
        expected = heskestad_height(d, 500.0) / heskestad_height(1.0, 500.0) / d
        stretch = scaled_settings(FireSettings(), d).field.rise_stretch
        assert stretch == pytest.approx(expected ** (1.0 / RISE_RESPONSE))
    # Small fires relatively taller, large ones relatively shorter (L/D falls with D).
    ratios = [expected_flame_height(size, d) / d for d in (0.25, 1.0, 4.0)]
    assert ratios[0] > 2.0 > ratios[1] > 1.0 > ratios[2]
    # The override stays: a Flame Height asked for, or the settings as set, are not stretched.
    asked = FireSizeSettings(mode="FLAME_HEIGHT", flame_height=3.0)
    assert expected_flame_height(asked, 4.0) == pytest.approx(3.0)
    assert scaled_settings(FireSettings(size=asked), 2.0, walls=16.0).field.rise_stretch == 1.0


def test_wall_area_counts_the_sideways_faces_by_the_sine_of_their_tilt():
    vertices, triangles = shapes.box((2.0, 2.0, 2.0))[:2]
    assert wall_area(vertices, triangles) == pytest.approx(16.0)  # four 2 × 2 walls; roof and floor nothing
    plane = shapes.plane((1.0, 1.0), (4, 4))[:2]
    assert wall_area(*plane) == pytest.approx(0.0, abs=1e-12)
    sphere = shapes.sphere(radius=0.5, segments=128, rings=64)[:2]
    assert wall_area(*sphere) == pytest.approx(math.pi**2 * 0.25, rel=2e-3)  # ∫ sin θ dA = π² r²
    # A face at 30° from the horizontal counts sin 30° = half its area.
    tilted = _turned(plane[0], 30.0, axis="x")
    assert wall_area(tilted, plane[1]) == pytest.approx(0.5)
    # Turning about the vertical or moving does not change it; tilting the cube does.
    for degrees in (17.0, 45.0, 90.0):
        assert wall_area(_turned(vertices, degrees) + [3.0, -1.0, 0.5], triangles) == pytest.approx(16.0)
    assert wall_area(_turned(vertices, 45.0, axis="x"), triangles) > 16.5
    # Along another up (gravity turned): the walls are those across it.
    assert wall_area(vertices, triangles, up=(1.0, 0.0, 0.0)) == pytest.approx(16.0)
    assert wall_area(*plane, up=(1.0, 0.0, 0.0)) == pytest.approx(1.0)


def test_a_solid_burns_on_its_sides_a_plane_only_on_its_face():
    """The fire's walls come with its footprint (surface and volume sources alike), the same whichever way the
    emitter is turned about the vertical; they add WALL_SHARE of the heat release per m²: the 2 m cube 3.2 MW
    (500 × (π + 0.2 × 16)), flames 1.25 times Froude's from its base, a 2 m plane's 0.78 of them."""
    cube_v, cube_t = shapes.box((2.0, 2.0, 2.0))[:2]
    fire = footprint([SurfaceSource(cube_v, cube_t)])
    assert fire.diameter == pytest.approx(2.0) and fire.walls == pytest.approx(16.0)
    volume = VolumeSource(*shapes.box((1.0, 1.0, 1.0))[:2], transform=np.diag([2.0, 2.0, 2.0, 1.0]))
    assert footprint([volume]).walls == pytest.approx(16.0)
    plane = footprint([SurfaceSource(*shapes.plane((2.0, 2.0), (4, 4))[:2])])
    assert plane.walls == pytest.approx(0.0, abs=1e-12)
    assert WALL_SHARE == pytest.approx(0.2)
    assert fire_heat_release(500.0, 2.0, 16.0) == pytest.approx(500.0 * (math.pi + 0.2 * 16.0))
    size = FireSizeSettings()
    cube, flat = expected_flame_height(size, 2.0, 16.0), expected_flame_height(size, 2.0, 0.0)
    assert cube / 3.0 == pytest.approx(1.25, abs=0.01)  # Froude's: 1.5 × 2 m
    assert flat / 3.0 == pytest.approx(0.78, abs=0.01)
    # Turned about the vertical, moved: the same fire (size, walls, and so its scaled settings).
    turned = footprint([SurfaceSource(_turned(cube_v, 33.0) + [1.0, 2.0, 0.0], cube_t)])
    assert turned.diameter == pytest.approx(fire.diameter, rel=1e-6)
    assert turned.walls == pytest.approx(fire.walls)
    a = scaled_settings(FireSettings(), fire.diameter, fire.walls)
    b = scaled_settings(FireSettings(), turned.diameter, turned.walls)
    assert b.field.rise_stretch == pytest.approx(a.field.rise_stretch, rel=1e-6)
    # A 1 m cube is no reference fire: its sides stretch its rise though its size is the reference's.
    assert scaled_settings(FireSettings(), 1.0, 4.0).field.rise_stretch > 1.5


def test_the_simulation_takes_the_walls_constant_over_a_still_bake():
    cube_v, cube_t = shapes.box((2.0, 2.0, 2.0))[:2]
    sim = Simulation(FireSettings(seed=2), [SurfaceSource(cube_v, cube_t)])
    stretches = []
    for _ in range(3):
        sim.step()
        stretches.append(sim.effective_settings.field.rise_stretch)
    expected = (expected_flame_height(FireSizeSettings(), 2.0, 16.0) / 3.0) ** (1.0 / RISE_RESPONSE)
    np.testing.assert_allclose(stretches, expected)
    # Its shape changes (twice as tall): the walls do, and with them the rise; turned about z, they do not.
    source = sim.sources[0]
    source.set_geometry(transform=np.diag([1.0, 1.0, 2.0, 1.0]))
    sim.step()
    assert footprint(sim.sources).walls == pytest.approx(32.0)
    taller = (expected_flame_height(FireSizeSettings(), 2.0, 32.0) / 3.0) ** (1.0 / RISE_RESPONSE)
    assert sim.effective_settings.field.rise_stretch == pytest.approx(taller)
    turn = np.eye(4)
    turn[:3, :3] = _turned(np.diag([1.0, 1.0, 2.0]), 40.0)
    source.set_geometry(transform=turn)
    sim.step()
    assert sim.effective_settings.field.rise_stretch == pytest.approx(taller)


def _median_top(side):
    """Median flame top of the default fire (new settings) on a ``side`` m plane."""
    settings = FireSettings(seed=5)
    return median_flame_top(settings, side, expected_flame_height(settings.size, side))


def test_the_default_fires_flames_follow_heskestad_across_sizes():
    """Baked, the default fire's flames over the 1 m fire's follow Heskestad (0.38 at 0.25 m, 2.39 at 4 m)
    within 15 %, not Froude (0.25 and 4)."""
    one = _median_top(1.0)
    assert 1.0 < one < 2.2  # the reference fire's flames about 1.5 m
    for side in (0.25, 4.0):
        expected = heskestad_height(side, 500.0) / heskestad_height(1.0, 500.0)
        assert _median_top(side) / one == pytest.approx(expected, rel=0.15), side
