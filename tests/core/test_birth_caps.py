"""Max Glimmers and the vortex cap bound what a step draws, not only what it keeps (issue 28, finding 6): a rate
far past a cap costs the cap's memory and time, never the rate's."""

import time
import tracemalloc

import numpy as np
import pytest

from blender_fire_addon.core import Simulation, SurfaceSource, VortexParticleSettings, shapes
from blender_fire_addon.core.sources import MIN_CANDIDATE_ROUND, sample_at_most
from tests.support.settings import calm_settings

SMALL_PLANE = shapes.plane((0.1, 0.1), (1, 1))[:2]
"""0.01 m²: a rate of 1e9 per m² makes about 2·10⁵ candidates a step of 1/48 s."""


def recording_draws(source):
    """``source`` whose ``sample`` records how many candidates each call was asked for."""
    asked = []
    sample = source.sample

    def counted(rng, n, time):
        asked.append(int(n))
        return sample(rng, n, time)

    source.sample = counted
    return asked


def stepped(sim, steps=2):
    """(peak bytes Python allocated, seconds) over ``steps`` steps of ``sim``."""
    tracemalloc.start()
    started = time.perf_counter()
    try:
        for _ in range(steps):
            sim.step()
        return tracemalloc.get_traced_memory()[1], time.perf_counter() - started
    finally:
        tracemalloc.stop()


def test_a_glimmer_rate_far_past_max_glimmers_draws_at_most_the_cap():
    source = SurfaceSource(*SMALL_PLANE, glimmer_rate=1e9)
    asked = recording_draws(source)
    sim = Simulation(calm_settings(time_step=1 / 48).replace(max_glimmers=100), [source])
    peak, seconds = stepped(sim)
    assert len(sim.glimmers) == 100
    assert max(asked) <= MIN_CANDIDATE_ROUND  # not the 2·10⁵ the rate asks for
    assert peak < 8 * 2**20 and seconds < 5.0
    assert sim.capped_births > 0  # what the bake's Max Glimmers warning counts


def test_a_vortex_rate_far_past_the_vortex_cap_draws_at_most_the_cap():
    source = SurfaceSource(*SMALL_PLANE, glimmers_per_step=(0, 0))
    asked = recording_draws(source)
    vortices = VortexParticleSettings(rate=1e9, max_count=50)
    sim = Simulation(calm_settings(time_step=1 / 48).replace(vortices=vortices), [source])
    peak, seconds = stepped(sim)
    assert len(sim.vortex_particles) == 50
    assert max(asked) <= MIN_CANDIDATE_ROUND
    assert peak < 8 * 2**20 and seconds < 5.0


def test_births_within_the_cap_are_one_draw_of_the_whole_count():
    """A step that fits under the cap draws exactly as it did before the cap bounded its draws."""
    source = SurfaceSource(*SMALL_PLANE, glimmers_per_step=(0, 0))
    direct = source.sample(np.random.default_rng(4), 300, 0.0)
    capped = sample_at_most(source, np.random.default_rng(4), 300, 1000, 0.0)
    np.testing.assert_array_equal(direct.positions, capped.positions)


def test_a_source_that_burns_sparsely_still_fills_the_cap_from_later_rounds():
    """Candidates are drawn round after round until the cap is reached: with a quarter of them born, a cap
    larger than a round's births is still filled."""
    source = SurfaceSource(*SMALL_PLANE, glimmers_per_step=(0, 0))
    source.set_ignition(fuel_strength=0.25)
    born = sample_at_most(source, np.random.default_rng(5), 10**7, 2000, 0.0)
    assert len(born) == 2000


def _live_per_source(rates, max_glimmers=300, steps=96):
    """Live glimmers of each of two 1 m planes side by side (their rates per m² and second) after ``steps``
    steps under ``max_glimmers``."""
    plane = shapes.plane((1.0, 1.0), (2, 2))[:2]
    sources = [
        SurfaceSource(plane[0] + [1.5 * i, 0.0, 0.0], plane[1], glimmer_rate=rate) for i, rate in enumerate(rates)
    ]
    sim = Simulation(calm_settings(time_step=1 / 48).replace(max_glimmers=max_glimmers), sources)
    counts = []
    for step in range(steps):
        sim.step()
        if step >= steps // 2:
            counts.append(np.bincount(sim.glimmers.source[: len(sim.glimmers)], minlength=len(rates)))
    return np.mean(counts, axis=0), sim


def test_the_glimmer_cap_is_shared_by_the_sources_emission_rates():
    """Two fires in one domain, each asking for more than the cap: both keep burning, in proportion to their
    rates (before, the first source took every slot the dying glimmers freed and the second went out)."""
    for rates, share in (((3000.0, 3000.0), 0.5), ((2000.0, 4000.0), 2 / 3)):
        live, sim = _live_per_source(rates)
        assert live.sum() > 0.9 * 300  # the cap is reached
        assert live[1] / live.sum() == pytest.approx(share, abs=0.08), live


def test_within_the_cap_the_sources_draw_as_they_always_did():
    """Far under the cap the shares never bind: the same glimmers as with no cap to speak of."""
    _, sim = _live_per_source((300.0, 600.0), max_glimmers=10**6, steps=20)
    _, ref_sim = _live_per_source((300.0, 600.0), max_glimmers=10**7, steps=20)
    np.testing.assert_array_equal(
        sim.glimmers.base[: len(sim.glimmers)], ref_sim.glimmers.base[: len(ref_sim.glimmers)]
    )


def test_a_simulation_counts_the_births_the_cap_turns_away_and_none_under_it():
    """``capped_births``, behind the bake's Max Glimmers warning: 0 while the rates fit under the cap, and growing
    once they ask more than it leaves room for."""
    _, sim = _live_per_source((300.0, 600.0), max_glimmers=10**6, steps=20)
    assert sim.capped_births == 0
    _, sim = _live_per_source((3000.0, 3000.0))
    assert sim.capped_births > 0
