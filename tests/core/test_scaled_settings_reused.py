"""A step whose settings, fire size and walls equal the last step's takes the last step's scaled settings as they
are (Simulation._scaled_settings); a change in any of them scales again, and the fire is the one made by scaling
every step, bit for bit (issue 29: the simulation step's per-step overhead, cut)."""

from dataclasses import replace

import numpy as np

from blender_fire_addon.core import fire_size, simulation
from tests.support.settings import busy_scene


def _states(sim, settings_per_step):
    out = []
    for settings in settings_per_step:
        sim.step(settings)
        out.append({k: np.array(v, copy=True) for k, v in sim.state_dict().items() if k != "meta"})
    return out


def test_equal_settings_reuse_the_scaled_ones_and_a_change_scales_again(monkeypatch):
    sim = busy_scene()
    settings = sim.settings
    calls = []
    real = simulation.scaled_settings

    def counted(*args):
        calls.append(args[1:])
        return real(*args)

    monkeypatch.setattr(simulation, "scaled_settings", counted)
    sim.step(settings)
    first = sim.effective_settings
    sim.step(replace(settings))  # an equal copy, as a bake hands each step
    assert sim.effective_settings is first and len(calls) == 1
    louder = replace(settings, field=replace(settings.field, noise_amplitude=settings.field.noise_amplitude * 1.5))
    sim.step(louder)
    assert len(calls) == 2 and sim.effective_settings is not first
    walls = calls[-1][1]
    assert sim.effective_settings == fire_size.scaled_settings(simulation.under_gravity(louder), sim.scale, walls)


def test_reused_scaled_settings_make_the_fire_of_scaling_every_step(monkeypatch):
    base = busy_scene().settings
    windy = replace(base, field=replace(base.field, wind=(0.4, 0.0, 0.0)))
    plan = [replace(base) for _ in range(6)] + [windy] * 4 + [replace(base) for _ in range(4)]
    reused = _states(busy_scene(), plan)

    def always_scaled(self, settings, walls):
        return simulation.scaled_settings(simulation.under_gravity(settings), self.scale, walls)

    monkeypatch.setattr(simulation.Simulation, "_scaled_settings", always_scaled)
    every_step = _states(busy_scene(), plan)
    for a, b in zip(reused, every_step):
        assert a.keys() == b.keys()
        assert all(np.array_equal(a[k], b[k]) for k in a)
