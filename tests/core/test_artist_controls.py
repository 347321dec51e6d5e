"""The artist's controls (core/artist_controls.py): each changes the simulated fire the way its name says, by a
measured amount, and at 1 changes nothing."""

import numpy as np
import pytest

from blender_fire_addon.core import (
    DensitySettings,
    FireSettings,
    FireSettingsError,
    GridSpec,
    Simulation,
    SmokeSettings,
    SurfaceSource,
    shapes,
    voxelize,
)
from blender_fire_addon.core.artist_controls import (
    ArtistControls,
    density_settings,
    emission_factor,
    fire_settings,
)

STEPS, MEASURED = 60, 24
"""Steps run (1/48 s each), and the last steps measured: the fire has grown by then."""
RATE = 150.0
BASE = FireSettings(seed=5).replace(size={"mode": "FIXED"})
GRID = GridSpec(0.03, (-0.6, -0.6, -0.1), (0.6, 0.6, 1.8))
RAMP_START = 0.02
"""The flame where the fire material's colour ramp starts (content/material.FLAME_RANGE): the mean flame above it
is how far up the ramp, from dark red towards the yellow-white core, the fire's glow sits."""


def run(controls: ArtistControls, settings: FireSettings = BASE, rate: float = RATE, steps: int = STEPS):
    """The frames of the last MEASURED steps of a 0.5 m plane burning under ``controls``."""
    source = SurfaceSource(*shapes.plane((0.5, 0.5), (4, 4))[:2], glimmer_rate=rate * emission_factor(controls))
    stepped = fire_settings(settings, controls)
    sim = Simulation(stepped, [source])
    frames = []
    for i in range(steps):
        sim.step()
        if i >= steps - MEASURED:
            frames.append(sim.frame())
    return sim, frames


def particles(frame):
    """(n, 3) positions and velocities of the chains' particles in use."""
    used = np.arange(frame.positions.shape[1])[None, :] < frame.lengths[:, None]
    return frame.positions[used], frame.velocities[used]


def flame_height(frames) -> float:
    """The 95th percentile of the particles' height, m, over the frames."""
    return float(np.percentile(np.concatenate([particles(f)[0][:, 2] for f in frames]), 95))


def sideways_speed(frames) -> float:
    """RMS horizontal gas speed at the chains' particles, m/s."""
    v = np.concatenate([particles(f)[1][:, :2] for f in frames])
    return float(np.sqrt((v**2).sum(axis=1).mean()))


def length_changes_per_second(frames, time_step: float) -> float:
    """How often a glimmer's length changes, per glimmer and second (the flicker)."""
    changes, pairs = 0, 0
    for before, after in zip(frames, frames[1:], strict=False):
        common, i, j = np.intersect1d(before.ident, after.ident, return_indices=True)
        changes += int((before.lengths[i] != after.lengths[j]).sum())
        pairs += len(common)
    return changes / max(pairs, 1) / time_step


def test_controls_at_one_change_nothing():
    neutral = ArtistControls()
    assert fire_settings(BASE, neutral) is BASE
    density = DensitySettings()
    assert density_settings(density, neutral) is density
    assert emission_factor(neutral) == 1.0


def test_a_control_out_of_range_is_named():
    with pytest.raises(FireSettingsError, match="wildness"):
        ArtistControls(wildness=-1.0)
    with pytest.raises(FireSettingsError, match="flicker_speed"):
        ArtistControls(flicker_speed=0.0)


def test_flame_height_makes_taller_and_shorter_flames():
    _, default = run(ArtistControls())
    _, tall = run(ArtistControls(flame_height=1.6))
    _, short = run(ArtistControls(flame_height=0.6))
    h, high, low = flame_height(default), flame_height(tall), flame_height(short)
    assert high > 1.3 * h, (low, h, high)
    assert low < 0.8 * h, (low, h, high)


def test_wildness_makes_the_gas_at_the_flames_swing_sideways_faster_and_frees_more_flares():
    _, default = run(ArtistControls())
    _, wild = run(ArtistControls(wildness=2.0))
    _, calm = run(ArtistControls(wildness=0.4))
    s, high, low = sideways_speed(default), sideways_speed(wild), sideways_speed(calm)
    assert high > 1.5 * s and low < 0.7 * s, (low, s, high)
    flares = [np.mean(np.concatenate([f.detached for f in frames])) for frames in (calm, default, wild)]
    assert flares[0] < flares[1] < flares[2], flares


def test_flame_density_fills_the_fire_with_more_glimmers():
    _, default = run(ArtistControls())
    _, dense = run(ArtistControls(flame_density=2.0))
    count = np.mean([len(f) for f in default])
    assert np.mean([len(f) for f in dense]) > 1.7 * count
    mass = voxelize(default[-1], GRID).total_density()
    assert voxelize(dense[-1], GRID).total_density() > 1.4 * mass


def test_temperature_moves_the_glow_up_the_colour_ramp_and_raises_the_kelvins():
    _, frames = run(ArtistControls())
    density = DensitySettings(age_along_chain=0.8)

    def measured(t):
        settings = density_settings(density, ArtistControls(temperature=t))
        volume = voxelize(frames[-1], GRID, settings)
        flame, temperature = volume.flame, volume.temperature
        return float(flame[flame > RAMP_START].mean()), float(temperature[temperature > 0].mean())

    (cool, kelvin_low), (default, kelvin), (hot, kelvin_high) = measured(0.7), measured(1.0), measured(1.5)
    assert hot > 1.2 * default and cool < 0.9 * default, (cool, default, hot)
    assert kelvin_high > 1.4 * kelvin and kelvin_low < 0.75 * kelvin


def test_flicker_speed_makes_the_glimmers_change_faster():
    step = BASE.time_step
    _, default = run(ArtistControls())
    _, fast = run(ArtistControls(flicker_speed=2.0))
    _, slow = run(ArtistControls(flicker_speed=0.5))
    rate = length_changes_per_second(default, step)
    assert length_changes_per_second(fast, step) > 1.6 * rate
    assert length_changes_per_second(slow, step) < 0.65 * rate
    # The same fire, only quicker: about as many glimmers alive (quicker ones live shorter, more are born), once
    # the slow fire's longer-lived glimmers have all been born (2 s).
    alive = [
        np.mean([len(f) for f in run(ArtistControls(flicker_speed=speed), rate=4 * RATE, steps=96)[1]])
        for speed in (0.5, 1.0, 2.0)
    ]
    assert alive[0] == pytest.approx(alive[1], rel=0.2) and alive[2] == pytest.approx(alive[1], rel=0.2), alive
    faster = fire_settings(BASE, ArtistControls(flicker_speed=2.0))
    assert faster.puffing.frequency == pytest.approx(2 * BASE.puffing.frequency)
    assert faster.field.noise_rate == pytest.approx(2 * BASE.field.noise_rate)


def test_smoke_is_the_amount_of_smoke_itself():
    """The panel's Smoke is SmokeSettings.amount (no factor): more of it, more smoke in the air."""
    masses = []
    for amount in (0.25, 1.0):
        sim, _ = run(ArtistControls(), BASE.replace(smoke=SmokeSettings(amount=amount)))
        masses.append(sim.smoke_frame().total())
    assert masses[1] > 3.0 * masses[0] > 0, masses
