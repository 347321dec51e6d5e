"""The vortex particle system (paper §3.3): random at birth, noise-driven, fading in and out, carried."""

import numpy as np

from blender_fire_addon.core import (
    PerlinNoise,
    Simulation,
    SurfaceSource,
    VolumeSource,
    VortexParticles,
    VortexParticleSettings,
    envelope,
    shapes,
)
from tests.support.settings import calm_settings


def test_envelope_fades_in_and_out_smoothly():
    a = np.linspace(0, 1, 10001)
    e = envelope(a)
    assert e[0] == 0.0 and abs(e[-1]) < 1e-12 and abs(e[5000] - 1.0) < 1e-12
    slope = np.diff(e) / np.diff(a)
    assert abs(slope[0]) < 1e-2 and abs(slope[-1]) < 1e-2  # zero slope at birth and death
    assert np.abs(np.diff(slope)).max() < 1e-2  # no kinks


def test_births_are_random_within_the_ranges_and_capped():
    settings = VortexParticleSettings(radius=(0.1, 0.3), power_multiplier=(0.5, 2.0), lifetime=(0.2, 0.9), max_count=30)
    vp = VortexParticles()
    vp.emit(np.random.default_rng(0), np.zeros((50, 3)), settings)
    assert len(vp) == 30
    for name, (lo, hi) in (("radius", (0.1, 0.3)), ("power_multiplier", (0.5, 2.0)), ("lifetime", (0.2, 0.9))):
        values = getattr(vp, name)
        assert values.min() >= lo and values.max() <= hi and values.std() > 0


def test_power_fades_with_age_and_axis_wanders_by_noise():
    settings = VortexParticleSettings(power_variation=0.0, strength=2.0, wander_rate=3.0)
    vp = VortexParticles()
    vp.emit(np.random.default_rng(1), np.zeros((1, 3)), settings)
    vp.lifetime[:] = 1.0
    vp.power_multiplier[:] = 1.0
    noise = PerlinNoise(0)
    powers, axes = [], []
    # Finely sampled: 0.0075 noise cells apart (a tenth of a life is 0.3 cells, over which the axis may turn
    # round where the noise vector is small: 39 seeds in 40 of either noise pass at this spacing, 1 at a tenth).
    for age in np.linspace(0.0, 1.0, 401):
        vp.age[:] = age
        el = vp.flow_elements(settings, noise)
        powers.append(el.powers[0])
        axes.append(el.axes[0])
    np.testing.assert_allclose(powers, 2.0 * envelope(np.linspace(0, 1, 401)), atol=1e-12)
    axes = np.array(axes)
    np.testing.assert_allclose(np.linalg.norm(axes, axis=1), 1.0, rtol=1e-6)
    assert np.abs(axes[0] - axes[-1]).max() > 0.05
    assert np.all(np.einsum("ij,ij->i", axes[1:], axes[:-1]) > 0.5)  # it wanders, it does not jump


def test_vortex_particles_are_carried_by_the_field_and_expire():
    vortices = VortexParticleSettings(per_step=(3, 3), lifetime=(0.1, 0.1))
    settings = calm_settings(wind=(2.0, 0.0, 0.0), time_step=0.01).replace(vortices=vortices)
    source = SurfaceSource(*shapes.plane((0.01, 0.01), (1, 1))[:2], glimmers_per_step=(0, 0))
    sim = Simulation(settings, [source])
    sim.step()
    born_x = sim.vortex_particles.position[:, 0].copy()
    assert len(sim.vortex_particles) == 3
    for _ in range(5):
        sim.step()
    # The first three were born at step 1 and moved 5 steps × 0.01 s × 2 m/s (the rest of the field).
    first = sim.vortex_particles.position[:3, 0]
    np.testing.assert_allclose(first - born_x, 0.1, atol=1e-9)
    for _ in range(20):
        sim.step()
    assert len(sim.vortex_particles) == 3 * 10  # steady state: lifetime 0.1 s = 10 steps


def test_vortex_particles_swirl_the_glimmers():
    still = calm_settings(wind=(0, 0, 1.0), time_step=0.01)
    swirled = still.replace(vortices=VortexParticleSettings(per_step=(5, 5), strength=3.0))

    def run(settings):
        sim = Simulation(settings, [SurfaceSource(*shapes.plane((0.6, 0.6), (4, 4))[:2], glimmers_per_step=(30, 30))])
        for _ in range(20):
            sim.step()
        return sim.frame()

    f_still, f_swirl = run(still), run(swirled)
    sideways_still = np.abs(np.diff(f_still.positions[:, :, :2], axis=1)).max()
    sideways_swirl = np.abs(np.diff(f_swirl.positions[:, :, :2], axis=1)).max()
    assert sideways_still < 1e-12 < sideways_swirl


def test_a_separate_vortex_source_gives_birth_to_the_vortices_and_the_emitters_to_the_glimmers():
    """Simulation(..., vortex_source=...): vortices are born on the vortex source only (here a box 2 m away,
    in still air, so they stay where they were born), glimmers on the emitters only."""
    vortices = VortexParticleSettings(per_step=(4, 4), lifetime=(10.0, 10.0))
    settings = calm_settings(time_step=0.01).replace(vortices=vortices)
    emitter = SurfaceSource(*shapes.plane((0.4, 0.4), (2, 2))[:2], glimmers_per_step=(10, 10))
    box = VolumeSource(*shapes.box((0.2, 0.2, 0.2), (2.0, 0.0, 1.0))[:2], glimmers_per_step=(50, 50))
    sim = Simulation(settings, [emitter], vortex_source=box)
    for _ in range(5):
        sim.step()
    vp = sim.vortex_particles
    assert len(vp) == 20
    assert np.all(np.abs(vp.position - [2.0, 0.0, 1.0]) <= 0.1 + 1e-9)  # inside the vortex source
    g = sim.glimmers
    assert len(g) == 50 and np.all(g.source == 0)
    assert np.all(np.abs(g.base[:, :2]) <= 0.2 + 1e-9) and np.all(g.base[:, 2] == 0.0)  # on the emitter
    # Without a vortex source, the emitters give birth to both.
    sim = Simulation(settings, [emitter])
    sim.step()
    assert len(sim.vortex_particles) == 4 and np.all(sim.vortex_particles.position[:, 2] == 0.0)
