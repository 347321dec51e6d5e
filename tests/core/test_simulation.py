"""The simulation as a whole: determinism, save and restore, the frame hand-out, animated settings."""

import numpy as np
import pytest

from blender_fire_addon.core import (
    FieldSettings,
    FireSettings,
    FireSizeSettings,
    FlowPrimitive,
    GlimmerFrame,
    GlimmerSettings,
    Simulation,
    SurfaceSource,
    VolumeSource,
    VortexParticleSettings,
    shapes,
)
from blender_fire_addon.core.glimmers import CHAIN_FIELDS, SCALAR_FIELDS, VECTOR_FIELDS
from tests.support.settings import AS_GIVEN, NO_PUFFING


def busy_scene(seed=11):
    settings = FireSettings(
        seed=seed,
        field=FieldSettings(
            primitives=(FlowPrimitive("VORTEX", (0, 0, 0.6), 1.0, 0.8), FlowPrimitive("SINK", (0.3, 0, 1.0), 0.5, 0.5))
        ),
        vortices=VortexParticleSettings(rate=60.0),
    )
    vertices, tris, uvs = shapes.plane((1, 1), (6, 6))
    fuel = np.random.default_rng(0).random((16, 16))
    # One source emits at a rate, the other a set count per step: both stay deterministic.
    sources = [
        SurfaceSource(vertices, tris, uvs=uvs, fuel_map=fuel, glimmer_rate=1200.0),
        VolumeSource(*shapes.box((0.3, 0.3, 0.3), (0, 0, 0.2))[:2], glimmers_per_step=(2, 5)),
    ]
    return Simulation(settings, sources)


def glimmer_arrays(sim):
    g = sim.glimmers
    return {name: getattr(g, name).copy() for name in (*SCALAR_FIELDS, *VECTOR_FIELDS, *CHAIN_FIELDS)}


def assert_same_state(a: Simulation, b: Simulation):
    ga, gb = glimmer_arrays(a), glimmer_arrays(b)
    for name in ga:
        assert np.array_equal(ga[name], gb[name]), name
    for name, value in a.vortex_particles.state().items():
        assert np.array_equal(value, b.vortex_particles.state()[name]), name
    for name, value in a.puff_rings.state().items():
        assert np.array_equal(value, b.puff_rings.state()[name]), name
    assert a.scale == b.scale
    assert a.time == b.time and a.step_index == b.step_index


def test_same_settings_and_seed_give_bit_identical_fires():
    a, b = busy_scene(), busy_scene()
    for _ in range(40):
        a.step()
        b.step()
    assert len(a.glimmers) > 100 and len(a.vortex_particles) > 5 and len(a.puff_rings) > 0
    assert_same_state(a, b)


def test_another_seed_gives_another_fire():
    a, b = busy_scene(1), busy_scene(2)
    for _ in range(10):
        a.step()
        b.step()
    assert len(a.glimmers) != len(b.glimmers) or not np.array_equal(a.glimmers.base, b.glimmers.base)


def test_save_and_restore_resume_bit_identically(tmp_path):
    straight = busy_scene()
    for _ in range(25):
        straight.step()
    straight.save(tmp_path / "state.npz")
    for _ in range(15):
        straight.step()

    resumed = busy_scene()
    resumed.load(tmp_path / "state.npz")
    for _ in range(15):
        resumed.step()
    assert_same_state(straight, resumed)


def test_restoring_into_a_scene_with_other_sources_is_refused(tmp_path):
    sim = busy_scene()
    sim.step()
    sim.save(tmp_path / "state.npz")
    other = Simulation(FireSettings(), [SurfaceSource(*shapes.plane()[:2])])
    with pytest.raises(ValueError, match="sources"):
        other.load(tmp_path / "state.npz")


def test_frame_hands_out_plain_arrays_that_round_trip_through_a_file(tmp_path):
    sim = busy_scene()
    for _ in range(20):
        sim.step()
    frame = sim.frame()
    g = len(sim.glimmers)
    assert frame.positions.shape == (g, sim.glimmers.capacity, 3) and frame.positions.dtype == np.float32
    assert frame.lengths.min() >= 1 and frame.lengths.max() <= sim.settings.glimmers.max_length[1]
    assert np.all((frame.age_fraction >= 0) & (frame.age_fraction <= 1))
    assert frame.segment_count == int((frame.lengths - 1).sum())
    frame.save(tmp_path / "frame.npz")
    back = GlimmerFrame.load(tmp_path / "frame.npz")
    assert back.time == frame.time and back.step == frame.step
    for name in ("positions", "velocities", "lengths", "detached", "age_fraction", "mass", "ident"):
        assert np.array_equal(getattr(back, name), getattr(frame, name))


@pytest.mark.parametrize("steps_per_second", [24, 96])
def test_vortex_births_per_second_follow_the_rate_per_square_metre_whatever_the_step(steps_per_second):
    settings = FireSettings(
        time_step=1.0 / steps_per_second,
        seed=2,
        size=FireSizeSettings(mode="FIXED"),
        vortices=VortexParticleSettings(rate=200.0, lifetime=(100.0, 100.0), max_count=10_000),
    )
    sim = Simulation(settings, [SurfaceSource(*shapes.plane((2.0, 1.0))[:2], glimmer_rate=0.0)])
    for _ in range(2 * steps_per_second):
        sim.step()
    assert len(sim.vortex_particles) == pytest.approx(200.0 * 2.0 * 2, abs=4 * 800**0.5)  # Poisson, ±4σ


def test_the_old_vortex_count_per_step_is_kept_explicitly():
    settings = FireSettings(vortices=VortexParticleSettings(per_step=(2, 2), lifetime=(100.0, 100.0)))
    sim = Simulation(settings, [SurfaceSource(*shapes.plane((3.0, 3.0))[:2], glimmer_rate=0.0)])
    for _ in range(5):
        sim.step()
    assert len(sim.vortex_particles) == 10


def test_animated_settings_take_effect_at_the_next_step():
    sim = busy_scene()
    for _ in range(10):
        sim.step()
    windy = sim.settings.replace(field={"wind": (3.0, 0.0, 0.0), "noise_amplitude": 0.0})
    sim.step(windy)
    assert sim.field.settings.wind == (3.0, 0.0, 0.0)
    tips = sim.glimmers.chain[sim.glimmers.length == sim.glimmers.length.max()]
    assert np.mean(tips[:, -1, 0] - tips[:, 0, 0]) > 0.1  # chains now lean downwind


def test_longer_max_length_later_grows_the_chain_capacity():
    sim = busy_scene()
    sim.step()
    sim.step(sim.settings.replace(glimmers={"max_length": (10, 12)}))
    assert sim.glimmers.capacity == 12
    for _ in range(30):
        sim.step()
    assert sim.glimmers.length.max() > 8


def test_live_glimmers_are_capped():
    sim = Simulation(FireSettings(max_glimmers=50), [SurfaceSource(*shapes.plane()[:2], glimmers_per_step=(40, 40))])
    for _ in range(10):
        sim.step()
    assert len(sim.glimmers) == 50


def test_a_simulation_can_start_part_way_through_a_shot():
    """An empty fire whose clock reads 2 s burns like one at 2 s: ignition and turbulence follow the clock."""
    late = SurfaceSource(*shapes.plane()[:2], ignition_time=1.5, glimmers_per_step=(20, 20))
    sim = Simulation(FireSettings(), [late])
    sim.step()
    assert len(sim.glimmers) == 0  # not lit at t = 1/48 s
    sim.set_clock(2.0, 96)
    sim.step()
    assert len(sim.glimmers) == 20 and sim.step_index == 97
    with pytest.raises(ValueError, match="clock"):
        sim.set_clock(float("nan"), 0)


def test_placing_a_source_moves_it_at_rest():
    vertices, tris, _ = shapes.plane((0.2, 0.2), (1, 1))
    src = SurfaceSource(vertices, tris, glimmers_per_step=(10, 10))
    src.place(vertices + [1.0, 0.0, 0.0])
    sim = Simulation(FireSettings(), [src])
    sim.step()
    assert np.all(sim.glimmers.base[:, 0] > 0.85)
    np.testing.assert_array_equal(sim.glimmers.frame_velocity, 0.0)  # placed, not moved: no virtual wind
    box = VolumeSource(*shapes.box((0.2, 0.2, 0.2))[:2], glimmers_per_step=(10, 10))
    m = np.eye(4)
    m[:3, 3] = (0.0, 0.0, 3.0)
    box.place(transform=m)
    sim = Simulation(FireSettings(), [box])
    sim.step()
    assert np.all(sim.glimmers.base[:, 2] > 2.85)
    np.testing.assert_array_equal(sim.glimmers.frame_velocity, 0.0)


def test_a_glimmer_that_goes_non_finite_is_dropped_counted_and_never_handed_out():
    sim = busy_scene()
    for _ in range(20):
        sim.step()
    g = sim.glimmers
    rows = np.flatnonzero(g.length >= 3)[:3]
    doomed = set(g.ident[rows])
    g.speed_multiplier[rows] = np.inf  # as an overflow anywhere in a step would leave them
    sim.vortex_particles.position[0] = np.nan
    sim.step()
    assert sim.stats["non_finite_glimmers"] == 3 and sim.stats["non_finite_vortices"] == 1
    assert doomed.isdisjoint(sim.glimmers.ident)
    frame = sim.frame()
    assert np.isfinite(frame.positions).all() and np.isfinite(frame.velocities).all()
    assert np.isfinite(sim.vortex_particles.position).all()
    state = sim.state_dict()
    resumed = busy_scene()
    resumed.load_state_dict(state)
    assert resumed.stats["non_finite_glimmers"] == 3


def test_heavy_gas_sinks_at_most_at_the_terminal_speed():
    """Buoyancy −1000 m/s² for 5 s: every chain segment is at most h · multiplier · V long and points down."""
    glimmers = GlimmerSettings(speed_multiplier=(1.0, 1.25), chain_step=0.05)
    settings = FireSettings(
        time_step=0.05,
        glimmers=glimmers,
        field=FieldSettings(buoyancy=-1000.0, buoyancy_max_speed=3.0, noise_amplitude=0.0),
        vortices=VortexParticleSettings(per_step=(0, 0)),
        size=AS_GIVEN,
        puffing=NO_PUFFING,
    )
    sim = Simulation(settings, [SurfaceSource(*shapes.plane()[:2], glimmers_per_step=(20, 20))])
    for _ in range(100):
        sim.step()
    steps = np.diff(sim.glimmers.chain, axis=1)
    assert sim.stats["non_finite_glimmers"] == 0 and np.isfinite(steps).all()
    np.testing.assert_allclose(steps[..., :2], 0.0, atol=1e-12)
    assert steps[..., 2].max() <= 0.0 and steps[..., 2].min() >= -0.05 * 1.25 * 3.0 - 1e-12


def test_ignition_and_fuel_strength_can_change_at_every_step():
    """Animated propagation time, ignition time, burn duration and fuel strength, read before every step: each
    step's births follow that step's values (band g ∈ [t − t_ign − duration, t − t_ign] / T; mass × strength)."""
    vertices, tris, uvs = shapes.plane((1.0, 1.0), (16, 16))
    propagation = np.tile((np.arange(64) + 0.5) / 64, (4, 1))  # g = u exactly (bilinear between centres)
    src = SurfaceSource(vertices, tris, uvs=uvs, propagation_map=propagation, glimmers_per_step=(3000, 3000))
    settings = FireSettings(time_step=0.05, glimmers=GlimmerSettings(mass=(1.0, 1.0)))
    sim = Simulation(settings, [src])
    for step in range(1, 11):
        t = 0.05 * step
        values = dict(
            propagation_time=1.0 - 0.05 * step,
            ignition_time=0.02 * step,
            burn_duration=0.1 + 0.02 * step,
            fuel_strength=0.3 + 0.05 * step,
        )
        src.set_ignition(**values)
        born_before = sim._next_ident
        sim.step()
        g = sim.glimmers
        new = g.ident >= born_before
        u = g.base[new, 0] + 0.5
        since = t - values["ignition_time"]
        lo = (since - values["burn_duration"]) / values["propagation_time"]
        hi = since / values["propagation_time"]
        assert np.all((u >= lo - 1e-9) & (u <= hi + 1e-9))
        np.testing.assert_allclose(g.mass[new], values["fuel_strength"], rtol=1e-6)
        burning_share = min(hi, 1.0) - max(lo, 0.0)
        expected = 3000 * values["fuel_strength"] * burning_share
        assert abs(new.sum() - expected) < 5 * np.sqrt(expected) + 1
