"""Per-vertex fuel and propagation on a surface source (core.vertex_maps): a vertex group's weights or a mesh
attribute, interpolated over the triangles, laid over the image maps."""

import numpy as np
import pytest

from blender_fire_addon.core import FireSettingsError, SurfaceSource


def strip(columns=10):
    """A 1 m × 1 m plane of ``columns`` quads along x (two triangles each), vertices in two rows."""
    xs = np.linspace(0.0, 1.0, columns + 1)
    vertices = np.concatenate(
        [
            np.stack([xs, np.zeros_like(xs), np.zeros_like(xs)], 1),
            np.stack([xs, np.ones_like(xs), np.zeros_like(xs)], 1),
        ]
    )
    n = columns + 1
    triangles = []
    for i in range(columns):
        triangles += [[i, i + 1, n + i + 1], [i, n + i + 1, n + i]]
    return vertices, np.array(triangles)


def test_zero_fuel_half_never_burns_and_full_half_always_does():
    vertices, triangles = strip(10)
    fuel = (vertices[:, 0] >= 0.5 - 1e-9).astype(float)  # weight 1 from x = 0.5 on, 0 before
    src = SurfaceSource(vertices, triangles)
    src.set_vertex_maps(fuel=fuel)
    emission = src.sample(np.random.default_rng(1), 20000, 0.0)
    x = emission.positions[:, 0]
    assert x.min() >= 0.4 - 1e-9  # below 0.4 nothing: only the quad whose far corners weigh 1 burns there
    # that quad (a tenth of the area) burns at a mean fuel of ½: 0.05 of the candidates, of 0.55 born
    assert abs(np.count_nonzero(x < 0.5) / len(x) - 0.05 / 0.55) < 0.015
    # Half the area burns fully, the ramp quad at half: about 0.55 of the candidates are born.
    assert abs(len(emission) / 20000 - 0.55) < 0.02
    assert np.all(emission.fuel[x > 0.5 + 1e-9] == pytest.approx(1.0))


def test_vertex_propagation_delays_ignition_along_the_weights():
    vertices, triangles = strip(10)
    src = SurfaceSource(vertices, triangles, propagation_time=2.0)
    src.set_vertex_maps(propagation=vertices[:, 0])  # x = 0 ignites first, x = 1 after 2 s
    early = src.sample(np.random.default_rng(2), 20000, 1.0).positions[:, 0]
    assert early.max() <= 0.5 + 1e-9 and abs(len(early) / 20000 - 0.5) < 0.02
    assert len(src.sample(np.random.default_rng(3), 1000, 2.5)) == 1000


def test_weights_set_again_move_the_fire():
    vertices, triangles = strip(10)
    src = SurfaceSource(vertices, triangles)
    src.set_vertex_maps(fuel=(vertices[:, 0] < 0.25).astype(float))
    left = src.sample(np.random.default_rng(4), 5000, 0.0).positions[:, 0].mean()
    src.set_vertex_maps(fuel=(vertices[:, 0] > 0.75).astype(float))
    right = src.sample(np.random.default_rng(4), 5000, 0.0).positions[:, 0].mean()
    assert left < 0.2 and right > 0.8
    src.set_vertex_maps()  # none: the whole surface burns again
    assert len(src.sample(np.random.default_rng(5), 1000, 0.0)) == 1000


def test_values_that_do_not_fit_the_mesh_are_refused():
    vertices, triangles = strip(4)
    src = SurfaceSource(vertices, triangles)
    with pytest.raises(FireSettingsError, match="NaN"):
        src.set_vertex_maps(fuel=np.full(len(vertices), np.nan))
    src.set_vertex_maps(fuel=np.ones(3))
    with pytest.raises(FireSettingsError, match="3 vertex fuel values for a mesh of 10 vertices"):
        src.sample(np.random.default_rng(0), 10, 0.0)


def test_vertex_maps_count_in_the_description():
    vertices, triangles = strip(4)
    src = SurfaceSource(vertices, triangles)
    plain = src.describe()
    src.set_vertex_maps(fuel=np.linspace(0, 1, len(vertices)))
    described = src.describe()
    assert "vertex_maps/fuel" in described and "vertex_maps/fuel" not in plain
