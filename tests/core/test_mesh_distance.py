"""The mesh distance field (core/mesh_distance.py) against brute force on small meshes."""

import numpy as np
import pytest

from blender_fire_addon.core import FireSettingsError, MeshDistanceField, shapes
from blender_fire_addon.core.mesh_distance import is_closed, point_triangle_distance
from blender_fire_addon.core.sources import MeshInsideTest

RNG = np.random.default_rng(8)


def l_shape():
    """A closed, concave L-shaped prism (two boxes joined), 0.6 × 0.6 × 0.2 m with a 0.3 m notch."""
    outline = np.array([[0, 0], [0.6, 0], [0.6, 0.3], [0.3, 0.3], [0.3, 0.6], [0, 0.6]], float)
    n = len(outline)
    vertices = np.concatenate([np.c_[outline, np.zeros(n)], np.c_[outline, np.full(n, 0.2)]])
    cap = [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]]  # fan of the (star-shaped) outline
    tris = [[a, c, b] for a, b, c in cap] + [[a + n, b + n, c + n] for a, b, c in cap]
    for i in range(n):
        j = (i + 1) % n
        tris += [[i, j, j + n], [i, j + n, i + n]]
    return vertices, np.array(tris)


MESHES = {
    "box": shapes.box((0.5, 0.4, 0.1))[:2],
    "sphere": shapes.sphere(0.3, 12, 6)[:2],
    "open plane": shapes.plane((0.6, 0.4), (3, 2))[:2],
    "open cylinder": shapes.cylinder(0.15, 0.4, 12, 2)[:2],
    "L": l_shape(),
}


def sampled_distance(points, vertices, triangles, per_edge=40):
    """Distance to a dense sampling of every triangle: an upper bound, within the sampling step of the truth."""
    u, v = np.meshgrid(np.linspace(0, 1, per_edge + 1), np.linspace(0, 1, per_edge + 1))
    keep = u + v <= 1
    u, v = u[keep], v[keep]
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    samples = (
        a[:, None] * (1 - u - v)[None, :, None] + b[:, None] * u[None, :, None] + c[:, None] * v[None, :, None]
    ).reshape(-1, 3)
    step = max(np.linalg.norm(b - a, axis=1).max(), np.linalg.norm(c - a, axis=1).max()) / per_edge
    d = np.empty(len(points))
    for i in range(0, len(points), 64):  # reference: chunks of points against every sample
        chunk = points[i : i + 64]
        d[i : i + 64] = np.sqrt(((chunk[:, None] - samples[None]) ** 2).sum(-1)).min(axis=1)
    return d, step


def exhaustive_distance(points, vertices, triangles):
    """Exact distance to the mesh: every point against every triangle."""
    pairs_p = np.repeat(np.arange(len(points)), len(triangles))
    pairs_t = np.tile(np.arange(len(triangles)), len(points))
    return (
        point_triangle_distance(points, vertices, triangles, pairs_p, pairs_t)
        .reshape(len(points), len(triangles))
        .min(axis=1)
    )


@pytest.mark.parametrize("name", ["box", "sphere", "open plane", "L"])
def test_point_triangle_distance_agrees_with_a_dense_sampling_of_the_triangles(name):
    vertices, triangles = MESHES[name]
    points = RNG.uniform(vertices.min(0) - 0.3, vertices.max(0) + 0.3, (100, 3))
    exact = exhaustive_distance(points, vertices, triangles)
    sampled, step = sampled_distance(points, vertices, triangles)
    assert np.all(exact <= sampled + 1e-12)  # never farther than a point of the surface
    assert np.all(sampled - exact <= step)  # and within the sampling step of it


@pytest.mark.parametrize("name", MESHES)
def test_field_equals_the_exhaustive_distance_at_its_nodes(name):
    vertices, triangles = MESHES[name]
    spacing, radius = 0.04, 0.12
    field = MeshDistanceField(vertices, triangles, spacing, radius)
    nodes = field.node_positions().reshape(-1, 3)
    exact = np.minimum(exhaustive_distance(nodes, vertices, triangles), radius)
    got = np.abs(field.values.reshape(-1).astype(float))
    error = np.abs(got - exact)
    assert np.mean(error < 1e-6) > 0.98  # exact almost everywhere
    assert error.max() < 0.15 * spacing  # and a little off at medial points of concave parts
    outside = nodes[exact >= radius - 1e-9]
    assert np.all(np.abs(field.distance(outside)) == pytest.approx(radius, rel=1e-6))


@pytest.mark.parametrize(
    "name,closed", [("box", True), ("sphere", True), ("L", True), ("open plane", False), ("open cylinder", False)]
)
def test_closed_meshes_are_negative_inside_and_open_ones_unsigned(name, closed):
    vertices, triangles = MESHES[name]
    assert is_closed(vertices, triangles) == closed  # a UV sphere's seam and poles are welded
    field = MeshDistanceField(vertices, triangles, 0.04, 0.12)
    assert field.closed == closed
    nodes = field.node_positions().reshape(-1, 3)
    negative = field.values.reshape(-1) < 0
    if closed:
        off_surface = exhaustive_distance(nodes, vertices, triangles) > 1e-9  # on it, either side will do
        np.testing.assert_array_equal(negative[off_surface], MeshInsideTest(vertices, triangles)(nodes[off_surface]))
        assert negative.any()
    else:
        assert not negative.any()


def test_sample_is_trilinear_with_its_gradient():
    vertices, triangles = MESHES["sphere"]
    field = MeshDistanceField(vertices, triangles, 0.05, 0.2)
    points = RNG.uniform(-0.55, 0.55, (300, 3))
    distance, gradient = field.sample(points)
    np.testing.assert_array_equal(distance, field.distance(points))
    # Trilinear interpolation of the eight corner values, written out.
    u = (points - field.origin) / field.spacing
    i = np.floor(u).astype(int)
    f = u - i
    expected = np.zeros(len(points))
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                w = (
                    (f[:, 0] if dx else 1 - f[:, 0])
                    * (f[:, 1] if dy else 1 - f[:, 1])
                    * (f[:, 2] if dz else 1 - f[:, 2])
                )
                expected += w * field.values[i[:, 0] + dx, i[:, 1] + dy, i[:, 2] + dz]
    np.testing.assert_allclose(distance, expected, atol=1e-6)
    e = 1e-6
    numeric = np.stack(
        [(field.distance(points + e * axis) - field.distance(points - e * axis)) / (2 * e) for axis in np.eye(3)],
        axis=1,
    )
    np.testing.assert_allclose(gradient, numeric, atol=1e-5)
    # Near a flat face the gradient is its normal and the distance exact.
    box = MeshDistanceField(*MESHES["box"], 0.05, 0.2)
    above = np.c_[RNG.uniform(-0.2, 0.2, (50, 2)), RNG.uniform(0.06, 0.2, 50)]
    d, g = box.sample(above)
    np.testing.assert_allclose(d, above[:, 2] - 0.05, atol=1e-6)
    np.testing.assert_allclose(g, np.tile([0.0, 0.0, 1.0], (50, 1)), atol=1e-5)


def test_points_outside_the_grid_are_beyond_reach_with_no_gradient():
    field = MeshDistanceField(*MESHES["box"], 0.05, 0.2)
    far = np.array([[5.0, 0, 0], [0, -3.0, 0.1], [0.2, 0.1, 9.0]])
    d, g = field.sample(far)
    np.testing.assert_allclose(d, 0.2, rtol=1e-6)
    np.testing.assert_array_equal(g, 0.0)


def test_bad_meshes_and_grids_are_refused():
    v, t = MESHES["box"]
    with pytest.raises(FireSettingsError, match="vertices must be a non-empty"):
        MeshDistanceField(np.zeros((0, 3)), t, 0.05, 0.1)
    with pytest.raises(FireSettingsError, match="triangle indices"):
        MeshDistanceField(v, t + 100, 0.05, 0.1)
    with pytest.raises(FireSettingsError, match="spacing"):
        MeshDistanceField(v, t, 0.0, 0.1)
    with pytest.raises(FireSettingsError, match="larger spacing"):
        MeshDistanceField(v * 1000, t, 0.001, 0.1)


def test_a_deformed_field_matches_the_exhaustive_distance_of_the_new_mesh():
    vertices, triangles = MESHES["L"]
    spacing, radius = 0.04, 0.12
    field = MeshDistanceField(vertices, triangles, spacing, radius, margin=2 * spacing)
    for step in range(1, 4):  # a bend that grows a little every step, like an animated mesh
        bent = vertices + np.c_[np.zeros((len(vertices), 2)), 0.02 * step * vertices[:, 0] ** 2]
        field = field.deformed(bent, triangles)
    nodes = field.node_positions().reshape(-1, 3)
    exact = np.minimum(exhaustive_distance(nodes, bent, triangles), radius)
    error = np.abs(np.abs(field.values.reshape(-1).astype(float)) - exact)
    assert np.mean(error < 1e-6) > 0.98 and error.max() < 0.15 * spacing
    off_surface = exact > 1e-9
    np.testing.assert_array_equal(
        (field.values.reshape(-1) < 0)[off_surface], MeshInsideTest(bent, triangles)(nodes[off_surface])
    )
    moved_away = field.deformed(bent + [1.0, 0.0, 0.0], triangles)  # no longer fits: a new grid
    assert moved_away.origin[0] == pytest.approx(field.origin[0] + 1.0)
