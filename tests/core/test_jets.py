"""Jets (core.jets): gas that leaves an emitter along its normal, with its motion or along a vector, at that
speed, and then follows the air."""

import numpy as np
import pytest

from blender_fire_addon.core import FireSettingsError, Simulation, SurfaceSource, VolumeSource, shapes
from blender_fire_addon.core.jets import Jet, set_jet
from tests.support.settings import calm_settings


def wall(normal_sign=1.0):
    """A 1 m × 1 m wall in the y-z plane at x = 0, its normal along +x (or −x), as a Blender plane turned up."""
    vertices, triangles, _ = shapes.plane((1, 1), (4, 4))
    vertices = vertices[:, [2, 0, 1]] + [0.0, 0.0, 0.5]  # (x, y, z) ← (z, x, y): the normal +z becomes +x
    if normal_sign < 0:
        triangles = triangles[:, ::-1]
    return vertices, triangles


def run(source, steps=40, **settings):
    sim = Simulation(calm_settings(**settings), [source])
    for _ in range(steps):
        sim.step()
    return sim


def first_segment_speeds(sim):
    """Speed of the gas along each attached glimmer's first segment: (p1 − p0) / (h · m)."""
    g = sim.glimmers
    rows = np.flatnonzero(~g.detached & (g.length >= 2))
    h = sim.effective_settings.glimmers.chain_step
    return (g.chain[rows, 1] - g.chain[rows, 0]) / (h * g.speed_multiplier[rows, None])


def test_a_jet_along_the_normal_leaves_the_surface_at_its_speed_then_fades():
    src = SurfaceSource(*wall(), glimmer_rate=400.0)
    set_jet(src, Jet(normal_speed=2.0))
    sim = run(src)
    speeds = first_segment_speeds(sim)
    h, fade_time = sim.effective_settings.glimmers.chain_step, sim.effective_settings.glimmers.flare_drag_time
    assert len(speeds) > 20
    np.testing.assert_allclose(speeds[:, 0], 2.0 * np.exp(-h / fade_time), rtol=1e-6)  # still air: only the jet
    np.testing.assert_allclose(speeds[:, 1:], 0.0, atol=1e-9)
    g = sim.glimmers
    attached = ~g.detached & (g.length >= 4)
    later = (g.chain[attached, 3, 0] - g.chain[attached, 2, 0]) / (h * g.speed_multiplier[attached])
    assert np.all(later < speeds[:, 0].max() * np.exp(-2 * h / fade_time) + 1e-9)  # slower along the chain


def test_the_jet_follows_the_normal_of_a_turned_surface():
    src = SurfaceSource(*wall(normal_sign=-1.0), glimmer_rate=400.0)
    set_jet(src, Jet(normal_speed=1.5))
    speeds = first_segment_speeds(run(src, steps=20))
    assert np.all(speeds[:, 0] < -1.0)


def test_a_jet_pointing_down_still_burns_upward_at_its_end():
    vertices, triangles, _ = shapes.plane((1, 1), (4, 4))
    src = SurfaceSource(vertices + [0, 0, 1.0], triangles[:, ::-1], glimmer_rate=400.0)  # normal −z
    set_jet(src, Jet(normal_speed=1.0))
    sim = run(src, steps=60, buoyancy=6.0)
    g = sim.glimmers
    rows = np.flatnonzero(~g.detached & (g.length == g.capacity))
    assert rows.size
    first = g.chain[rows, 1, 2] - g.chain[rows, 0, 2]
    last = g.chain[rows, -1, 2] - g.chain[rows, -2, 2]
    assert np.all(first < 0) and np.all(last > 0)


def test_a_vector_jet_and_the_emitters_motion():
    src = SurfaceSource(*wall(), glimmer_rate=400.0)
    set_jet(src, Jet(velocity=(0.0, 3.0, 0.0)))
    speeds = first_segment_speeds(run(src, steps=20))
    assert np.all(speeds[:, 1] > 2.0) and np.allclose(speeds[:, [0, 2]], 0.0, atol=1e-9)

    moving = SurfaceSource(*wall(), glimmer_rate=400.0)
    set_jet(moving, Jet(motion_factor=1.0))
    sim = Simulation(calm_settings(), [moving])
    vertices = moving.vertices.copy()
    for step in range(20):
        moving.set_geometry(vertices + [0.0, 0.02 * (step + 1), 0.0])  # 2 m/s along y
        sim.step()
    # The gas is thrown along with the emitter: in its frame the chain no longer trails behind (−y).
    speeds = first_segment_speeds(sim)
    h, fade_time = sim.effective_settings.glimmers.chain_step, sim.effective_settings.glimmers.flare_drag_time
    np.testing.assert_allclose(speeds[:, 1], 2.0 * np.exp(-h / fade_time) - 2.0, atol=1e-6)


def test_flares_keep_their_jet_and_it_fades():
    src = SurfaceSource(*wall(), glimmer_rate=400.0)
    set_jet(src, Jet(normal_speed=2.0))
    sim = run(src, steps=60)
    g = sim.glimmers
    flares = g.detached
    assert flares.any()
    jet_x = g.jet_velocity[flares, 0]
    assert np.all(jet_x > 0) and np.all(jet_x < 2.0)
    assert g.base[flares, 0].mean() > 0.05  # carried off the wall


def test_bad_jets_are_refused():
    with pytest.raises(FireSettingsError, match="velocity needs 3"):
        Jet(velocity=(1.0, 2.0))
    with pytest.raises(FireSettingsError):
        Jet(normal_speed=float("nan"))
    volume = VolumeSource(*shapes.box()[:2])
    with pytest.raises(FireSettingsError, match="no surface normal"):
        set_jet(volume, Jet(normal_speed=1.0))
    set_jet(volume, Jet(velocity=(0.0, 0.0, 1.0)))
    assert volume.jet is not None
    set_jet(volume, Jet())
    assert volume.jet is None
