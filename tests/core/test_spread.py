"""Fire spreading over surfaces by itself (core/spread.py): the flame front's arrival times against the
exact geodesic travel times, upward against sideways, round corners, over non-manifold and multi-part
meshes, and the bad input."""

import numpy as np
import pytest

from blender_fire_addon.core import shapes
from blender_fire_addon.core.spread import (
    DEFAULT_UPWARD_FACTOR,
    SpreadError,
    SpreadSettings,
    SurfaceFront,
    arrival_times,
)

SPEED = 0.05  # m/s sideways


def vertical_plate(subdivisions=100, size=1.0):
    """A 1 m square plate standing in the XZ plane, its bottom edge on z = 0, centred on x = 0."""
    vertices, triangles, _ = shapes.plane((size, size), (subdivisions, subdivisions))
    return vertices[:, [0, 2, 1]] + [0.0, 0.0, size / 2], triangles


def welded(vertices, triangles):
    """One vertex per position (parts made separately, joined where they touch)."""
    keys, inverse = np.unique(np.round(vertices, 9), axis=0, return_inverse=True)
    return keys, inverse.reshape(-1)[triangles]


def fine_box(subdivisions=40):
    """A closed unit cube centred on the origin, each face a grid of ``subdivisions``², welded."""
    vertices, triangles, _ = shapes.plane((1.0, 1.0), (subdivisions, subdivisions), centre=(0, 0, 0.5))
    faces = []
    for matrix in (
        np.eye(3),
        np.diag([1, -1, -1]),
        np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]]),
        np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]]),
        np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]]),
        np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]]),
    ):
        faces.append(vertices @ np.asarray(matrix, float).T)
    count = len(vertices)
    return welded(np.concatenate(faces), np.concatenate([triangles + i * count for i in range(6)]))


def test_horizontal_plate_front_is_the_distance_over_the_speed():
    """On a floor every way is sideways: a circle growing at the Spread Speed."""
    vertices, triangles, _ = shapes.plane((1.0, 1.0), (100, 100))
    times = arrival_times(vertices, triangles, [((0.0, 0.0, 0.0), 0.0, 0.0)], SpreadSettings(SPEED))
    distance = np.linalg.norm(vertices, axis=1)
    far = distance > 0.3
    error = times[far] * SPEED / distance[far] - 1.0
    assert error.min() > -1e-9  # never sooner than the exact front
    assert error.max() < 0.04
    assert abs(error.mean()) < 0.015
    # Along the axes (and the grid's diagonal) it is exact.
    for corner in ((0.5, 0.0, 0.0), (0.0, -0.5, 0.0), (0.5, 0.5, 0.0)):
        row = np.argmin(np.linalg.norm(vertices - corner, axis=1))
        assert times[row] == pytest.approx(np.linalg.norm(corner) / SPEED, rel=0.01)


def test_vertical_plate_runs_upward_factor_times_faster_up_than_sideways():
    vertices, triangles = vertical_plate()
    settings = SpreadSettings(SPEED)
    times = arrival_times(vertices, triangles, [((0.0, 0.0, 0.0), 2.0, 0.0)], settings)
    up_line = np.abs(vertices[:, 0]) < 1e-9
    side_line = np.abs(vertices[:, 2]) < 1e-9
    height, side = vertices[up_line, 2], np.abs(vertices[side_line, 0])
    np.testing.assert_allclose(times[up_line] - 2.0, height / (SPEED * DEFAULT_UPWARD_FACTOR), rtol=0.02, atol=1e-9)
    np.testing.assert_allclose(times[side_line] - 2.0, side / SPEED, rtol=0.02, atol=1e-9)
    top = np.argmin(np.linalg.norm(vertices - [0.0, 0.0, 0.5], axis=1))
    beside = np.argmin(np.linalg.norm(vertices - [0.5, 0.0, 0.0], axis=1))
    assert (times[beside] - 2.0) >= DEFAULT_UPWARD_FACTOR * (times[top] - 2.0) * 0.999
    # Everywhere the front comes no sooner than the exact one (a straight line at the plate's own speeds), and
    # on average a few percent later (the front crosses each triangle from one edge).
    front = SurfaceFront(vertices, triangles, settings)
    exact = 2.0 + front.metric.travel_time(np.zeros(len(vertices), np.int64), vertices)
    assert np.all(times >= exact - 1e-9)
    far = np.linalg.norm(vertices, axis=1) > 0.3
    assert np.mean(times[far] / exact[far] - 1.0) < 0.06


def test_downward_is_slowest_and_wind_pushes_the_front():
    vertices, triangles = vertical_plate(40)
    centre = [((0.0, 0.0, 0.5), 0.0, 0.0)]
    still = arrival_times(vertices, triangles, centre, SpreadSettings(SPEED))
    top = np.argmin(np.linalg.norm(vertices - [0.0, 0.0, 1.0], axis=1))
    bottom = np.argmin(np.linalg.norm(vertices - [0.0, 0.0, 0.0], axis=1))
    left = np.argmin(np.linalg.norm(vertices - [-0.5, 0.0, 0.5], axis=1))
    right = np.argmin(np.linalg.norm(vertices - [0.5, 0.0, 0.5], axis=1))
    assert still[bottom] > still[left] > still[top]
    assert still[left] == pytest.approx(still[right], rel=1e-9)
    windy = arrival_times(vertices, triangles, centre, SpreadSettings(SPEED, wind=(0.3, 0.0, 0.0)))
    assert windy[right] < still[right] * 0.8
    assert windy[left] > still[left]


def test_front_goes_round_the_corner_of_a_box_not_through_it():
    vertices, triangles = fine_box(40)
    settings = SpreadSettings(SPEED, upward_factor=1.0, downward_factor=1.0)  # every way alike
    times = arrival_times(vertices, triangles, [((0.0, 0.0, 0.5), 0.0, 0.0)], settings)
    side = np.argmin(np.linalg.norm(vertices - [0.5, 0.0, 0.0], axis=1))  # the middle of a side face
    bottom = np.argmin(np.linalg.norm(vertices - [0.0, 0.0, -0.5], axis=1))
    assert times[side] * SPEED == pytest.approx(1.0, rel=0.02)  # 0.5 over the top, 0.5 down the side
    assert times[bottom] * SPEED == pytest.approx(2.0, rel=0.02)  # straight through would be 1.0


def test_non_manifold_and_separate_parts():
    """Three plates sharing an edge all catch; a plate apart from them never does by itself."""
    plate, triangles, _ = shapes.plane((1.0, 1.0), (20, 20), centre=(0.5, 0.0, 0.0))
    turned = plate @ np.array([[0, 0, 1], [0, 1, 0], [1, 0, 0]], float).T  # the XZ... YZ plate, up
    flipped = plate * [-1, 1, 1]
    count = len(plate)
    vertices, tris = welded(
        np.concatenate([plate, turned, flipped]), np.concatenate([triangles + i * count for i in range(3)])
    )
    apart = plate + [5.0, 0.0, 0.0]
    all_vertices = np.concatenate([vertices, apart])
    all_triangles = np.concatenate([tris, triangles + len(vertices)])
    times = arrival_times(all_vertices, all_triangles, [((1.0, 0.0, 0.0), 0.0, 0.0)], SpreadSettings(SPEED))
    assert np.all(np.isfinite(times[: len(vertices)]))
    assert np.all(np.isinf(times[len(vertices) :]))
    far_end = np.argmin(np.linalg.norm(vertices - [-1.0, 0.0, 0.0], axis=1))
    assert times[far_end] * SPEED == pytest.approx(2.0, rel=0.02)


def test_ignition_radius_and_times():
    vertices, triangles, _ = shapes.plane((1.0, 1.0), (20, 20))
    front = SurfaceFront(vertices, triangles, SpreadSettings(SPEED))
    assert not front.ignite((0.0, 0.0, 0.3), 1.0, radius=0.1)  # too far above the plate
    assert np.all(np.isinf(front.spread()))
    assert front.ignite((0.0, 0.0, 0.05), 1.0, radius=0.1)
    assert front.ignite((0.4, 0.4, 0.0), 3.0)  # a second, later ignition
    times = front.spread()
    assert times.min() == pytest.approx(1.0)
    corner = np.argmin(np.linalg.norm(vertices - [0.5, 0.5, 0.0], axis=1))
    # Caught from the second ignition (3 + 0.14/0.05 s), not the first (1 + 0.71/0.05 s).
    assert times[corner] == pytest.approx(3.0 + np.sqrt(0.02) / SPEED, rel=0.01)


def test_bad_input_is_named():
    vertices, triangles, _ = shapes.plane()
    with pytest.raises(SpreadError, match="more than 0"):
        SpreadSettings(0.0)
    with pytest.raises(SpreadError, match="no faces"):
        SurfaceFront(vertices, np.zeros((0, 3), np.int64), SpreadSettings(SPEED), name="Plank")


def test_100k_faces_are_quick_enough_to_finish():
    """The benchmark times it (bench/bench_spread.py); here only that it settles in few rounds per row."""
    vertices, triangles, _ = shapes.plane((1.0, 1.0), (224, 224))
    front = SurfaceFront(vertices, triangles, SpreadSettings(SPEED))
    front.ignite((0.0, 0.0, 0.0), 0.0)
    front.spread()
    assert len(triangles) > 100_000
    assert front.iterations < 3 * 224


def test_over_a_curved_surface_the_front_follows_great_circles():
    """A sphere lit on its equator: the far side catches after half a great circle (π r), not the diameter."""
    vertices, triangles = welded(*shapes.sphere(0.5, segments=96, rings=48)[:2])  # degenerate pole triangles too
    settings = SpreadSettings(SPEED, upward_factor=1.0, downward_factor=1.0)
    times = arrival_times(vertices, triangles, [((0.5, 0.0, 0.0), 0.0, 0.0)], settings)
    far = np.argmin(np.linalg.norm(vertices - [-0.5, 0.0, 0.0], axis=1))
    pole = np.argmin(np.linalg.norm(vertices - [0.0, 0.0, 0.5], axis=1))
    assert times[far] * SPEED == pytest.approx(np.pi * 0.5, rel=0.03)
    assert times[pole] * SPEED == pytest.approx(np.pi * 0.25, rel=0.03)


def test_over_a_flat_l_shape_the_front_goes_round_its_inner_corner():
    """Never across the missing quarter of an L: round its inner corner."""
    vertices, triangles, _ = shapes.plane((1.0, 1.0), (40, 40))
    centres = vertices[triangles].mean(axis=1)
    triangles = triangles[~((centres[:, 0] > 0) & (centres[:, 1] > 0))]
    times = arrival_times(vertices, triangles, [((0.45, -0.1, 0.0), 0.0, 0.0)], SpreadSettings(SPEED))
    target = np.argmin(np.linalg.norm(vertices - [-0.1, 0.45, 0.0], axis=1))
    round_the_corner = 2 * np.hypot(0.45, 0.1)  # via (0, 0); straight across the gap would be 0.78 m
    assert times[target] * SPEED == pytest.approx(round_the_corner, rel=0.03)
    visible = np.argmin(np.linalg.norm(vertices - [-0.4, -0.4, 0.0], axis=1))
    assert times[visible] * SPEED == pytest.approx(np.hypot(0.85, 0.3), rel=0.03)  # in a straight line
