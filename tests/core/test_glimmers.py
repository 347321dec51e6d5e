"""Glimmer life (paper §3.1): length 1 → max → 0, detachment, the attached share, chains along the field."""

import numpy as np
import pytest

from blender_fire_addon.core import FireSettings, GlimmerSettings, Simulation, SurfaceSource, shapes
from tests.support.settings import calm_settings, chi_square, chi_square_limit


def one_shot_source(count=1, first_step_time=0.01, **kwargs):
    """A plane that emits ``count`` glimmers at the first step only."""
    return SurfaceSource(
        *shapes.plane((0.2, 0.2), (1, 1))[:2],
        glimmers_per_step=lambda t: count if t < first_step_time * 1.5 else 0,
        **kwargs,
    )


def test_length_grows_one_per_interval_to_max_then_shrinks_to_death():
    glimmers = GlimmerSettings(max_length=(5, 5), length_interval=(0.05, 0.05), attached_fraction=1.0)
    sim = Simulation(calm_settings(wind=(0, 0, 1), glimmers=glimmers, time_step=0.01), [one_shot_source()])
    lengths = []
    for _ in range(60):
        sim.step()
        lengths.append(int(sim.glimmers.length[0]) if len(sim.glimmers) else 0)
    # Born at t=0.01 with length 1; a change every 5 steps: 1,2,3,4,5,4,3,2,1 then death.
    expected = [n for n in (1, 2, 3, 4, 5, 4, 3, 2, 1) for _ in range(5)]
    assert lengths[: len(expected)] == expected
    assert all(n == 0 for n in lengths[len(expected) :])


def test_a_step_longer_than_the_interval_runs_in_substeps():
    """Three intervals per step: three sub-steps, the birth falls in one of them, and the glimmer then changes
    length once per sub-step."""
    glimmers = GlimmerSettings(max_length=(6, 6), length_interval=(0.01, 0.01))
    settings = calm_settings(glimmers=glimmers, time_step=0.03)
    assert settings.substeps == 3
    born_in = set()
    for seed in range(12):
        sim = Simulation(settings.replace(seed=seed), [one_shot_source(first_step_time=0.03)])
        sim.step()
        first = int(sim.glimmers.length[0])
        assert first in (1, 2, 3)  # born in the last, middle or first sub-step
        born_in.add(first)
        sim.step()  # three more intervals
        assert sim.glimmers.length[0] == first + 3
        assert sim.stats["substeps"] == 3
    assert born_in == {1, 2, 3}


def test_glimmers_shorter_lived_than_a_step_are_seen_at_every_stage_of_life():
    """Interval 1 ms, step 20 ms: a whole life (9 intervals) fits in half a step. The step runs in 20
    sub-steps with its births spread over them, so a frame shows lengths 1…5 in proportion to the time a
    glimmer spends at each: (2, 2, 2, 2, 1)/9 (lengths 1-4 are passed growing and shrinking). Without
    sub-steps every glimmer alive at a step's end was a newborn of length 1."""
    glimmers = GlimmerSettings(max_length=(5, 5), length_interval=(0.001, 0.001))
    settings = calm_settings(wind=(0, 0, 1), glimmers=glimmers, time_step=0.02)
    assert settings.substeps == 20
    sim = Simulation(settings, [SurfaceSource(*shapes.plane((0.5, 0.5), (2, 2))[:2], glimmers_per_step=(900, 900))])
    counts = np.zeros(5)
    for step in range(6):
        sim.step()
        assert sim.glimmers.ident.max() == 900 * (step + 1) - 1  # every birth of the step happened
        counts += np.bincount(sim.glimmers.length, minlength=6)[1:]
    expected = counts.sum() * np.array([2, 2, 2, 2, 1]) / 9
    assert chi_square(counts, expected) < chi_square_limit(4)


def test_substeps_without_sources():
    settings = calm_settings(glimmers=GlimmerSettings(length_interval=(0.001, 0.001)), time_step=0.02)
    sim = Simulation(settings, [])
    sim.step()
    assert len(sim.glimmers) == 0 and sim.stats["substeps"] == 20 and sim.time == pytest.approx(0.02)


def test_a_step_too_long_for_the_interval_is_refused():
    assert FireSettings().substeps == 1
    with pytest.raises(ValueError, match=r"length_interval min .* time_step / 256"):
        FireSettings(time_step=1.0, glimmers=GlimmerSettings(length_interval=(0.001, 0.01)))


def test_non_attached_glimmers_detach_when_they_start_to_shrink_and_attached_never_do():
    glimmers = GlimmerSettings(max_length=(4, 4), length_interval=(0.02, 0.02), attached_fraction=0.5)
    sim = Simulation(calm_settings(wind=(0, 0, 1), glimmers=glimmers, time_step=0.01), [one_shot_source(200)])
    seen_detached_while_growing = False
    for _ in range(13):
        sim.step()
        g = sim.glimmers
        growing = g.change_count < g.max_length
        seen_detached_while_growing |= bool(np.any(g.detached & growing))
        assert not np.any(g.detached & g.attached_for_life)
    g = sim.glimmers
    shrinking = g.change_count >= g.max_length
    assert shrinking.all()
    assert np.array_equal(g.detached, ~g.attached_for_life)
    assert not seen_detached_while_growing


def test_detached_bases_move_with_the_field_scaled_by_multiplier_and_base_speed():
    glimmers = GlimmerSettings(
        max_length=(2, 2),
        length_interval=(0.02, 0.02),
        attached_fraction=0.0,
        base_speed=0.5,
        speed_multiplier=(0.8, 1.2),
    )
    sim = Simulation(calm_settings(wind=(1.0, 0, 0), glimmers=glimmers, time_step=0.01), [one_shot_source(50)])
    for _ in range(5):  # born at 0.01, changes at 0.03 and 0.05: c = max = 2, so detached now
        sim.step()
    g = sim.glimmers
    assert g.detached.all()
    before = g.base.copy()
    ident, mult = g.ident.copy(), g.speed_multiplier.copy()
    sim.step()
    g = sim.glimmers
    order = np.argsort(g.ident)
    moved = g.base[order] - before[np.argsort(ident)]
    expected = 0.01 * 0.5 * mult[np.argsort(ident)]
    np.testing.assert_allclose(moved[:, 0], expected, rtol=1e-9)
    np.testing.assert_allclose(moved[:, 1:], 0.0, atol=1e-12)


def test_attached_share_follows_the_parameter():
    glimmers = GlimmerSettings(attached_fraction=0.4)
    source = SurfaceSource(*shapes.plane()[:2], glimmers_per_step=(200, 200))
    sim = Simulation(calm_settings(glimmers=glimmers, time_step=0.01), [source])
    sim.step()
    share = sim.glimmers.attached_for_life.mean()
    assert abs(share - 0.4) < 0.08  # 200 draws: 4 standard deviations


@pytest.mark.parametrize("multiplier", [0.5, 1.0, 2.0])
def test_uniform_wind_makes_a_straight_chain_of_the_right_length(multiplier):
    h = 0.02
    glimmers = GlimmerSettings(
        max_length=(6, 6),
        length_interval=(0.01, 0.01),
        chain_step=h,
        speed_multiplier=(multiplier, multiplier),
        attached_fraction=1.0,
    )
    wind = np.array([0.3, -0.2, 1.5])
    sim = Simulation(calm_settings(wind=wind, glimmers=glimmers, time_step=0.01), [one_shot_source()])
    for _ in range(6):
        sim.step()
    g = sim.glimmers
    assert g.length[0] == 6
    chain = g.chain[0]
    steps = np.diff(chain, axis=0)
    np.testing.assert_allclose(steps, np.tile(h * multiplier * wind, (5, 1)), rtol=1e-12, atol=1e-15)


def test_chain_bends_with_a_vortex_and_follows_its_tangent():
    from blender_fire_addon.core import FlowPrimitive

    h = 0.002
    glimmers = GlimmerSettings(
        max_length=(8, 8),
        length_interval=(0.01, 0.01),
        chain_step=h,
        speed_multiplier=(1.0, 1.0),
        attached_fraction=1.0,
    )
    vortex = FlowPrimitive("VORTEX", position=(0, 0, 0), power=2.0, radius=5.0, core_radius=0.5, falloff=5.0)
    settings = calm_settings(glimmers=glimmers, time_step=0.01, primitives=(vortex,))
    ring = SurfaceSource(*shapes.ring(0.3, 0.31, 32, 1)[:2], glimmers_per_step=lambda t: 1 if t < 0.015 else 0)
    sim = Simulation(settings, [ring])
    for _ in range(8):
        sim.step()
    chain = sim.glimmers.chain[0]
    radius = np.linalg.norm(chain[:, :2], axis=1)
    # Solid rotation inside the core: the chain is an arc of (nearly) constant radius, moving tangentially.
    np.testing.assert_allclose(radius, radius[0], rtol=2e-3)
    steps = np.diff(chain, axis=0)
    radial_part = np.einsum("ij,ij->i", steps[:, :2], chain[:-1, :2] / radius[:-1, None])
    assert np.all(np.abs(radial_part) < 1e-3 * np.linalg.norm(steps, axis=1).max() + 1e-9)


def test_particles_past_the_current_length_repeat_the_last_one():
    sim = Simulation(calm_settings(wind=(0, 0, 1)), [SurfaceSource(*shapes.plane()[:2], glimmers_per_step=(20, 20))])
    for _ in range(10):
        sim.step()
    frame = sim.frame()
    for row in range(len(frame)):
        n = frame.lengths[row]
        assert np.all(frame.positions[row, n:] == frame.positions[row, n - 1])
