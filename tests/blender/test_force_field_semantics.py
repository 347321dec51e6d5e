"""The engine's force fields against Blender's own: particles at rest (or moving) in a field, one Euler step.

A particle of mass 1 without gravity gains velocity force × dt in its first step, so its velocity after one
frame measures the force of Blender's effector at its birth place. Every case compares that with the
engine's formula (core/force_fields.py) for the same object, as the add-on reads it (scene/force_fields.py).
"""

import bpy
import numpy as np
import pytest

from blender_fire_addon.core import PerlinNoise
from blender_fire_addon.core.force_fields import _Evaluated, field_falloff, field_force, vortex_orbit_velocity
from blender_fire_addon.scene.force_fields import force_field

FPS = 24


def _particles(points, velocity=(0.0, 0.0, 0.0), frames=1, rk4=False):
    """A scene with one particle born at rest (or at ``velocity``) at each point on frame 1."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = FPS
    scene.frame_end = frames + 2
    mesh = bpy.data.meshes.new("points")
    mesh.from_pydata([tuple(map(float, p)) for p in points], [], [])
    emitter = bpy.data.objects.new("emitter", mesh)
    scene.collection.objects.link(emitter)
    emitter.modifiers.new("particles", "PARTICLE_SYSTEM")
    ps = emitter.particle_systems[0].settings
    ps.count, ps.frame_start, ps.frame_end, ps.lifetime = len(points), 1, 1, 1000
    ps.emit_from, ps.use_emit_random, ps.normal_factor = "VERT", False, 0.0
    ps.object_align_factor = velocity
    ps.effector_weights.gravity = 0.0
    ps.mass = 1.0
    ps.integrator = "RK4" if rk4 else "EULER"
    ps.timestep, ps.subframes = 1.0 / FPS, 4 if rk4 else 0
    return scene, emitter


def _states(scene, emitter, frames):
    """Locations and velocities at the given frames, stepping through every frame from 1 (a particle
    system jumped to a later frame simulates the gap in one step)."""
    out = []
    wanted = set(frames)
    for frame in range(1, max(frames) + 1):
        scene.frame_set(frame)
        if frame not in wanted:
            continue
        particles = emitter.evaluated_get(bpy.context.evaluated_depsgraph_get()).particle_systems[0].particles
        out.append((np.array([p.location[:] for p in particles]), np.array([p.velocity[:] for p in particles])))
    return out


def _field_object(kind, location, rotation, props):
    bpy.ops.object.effector_add(type=kind, location=location, rotation=rotation)
    obj = bpy.context.object
    for name, value in props.items():
        setattr(obj.field, name, value)
    return obj


def blender_forces(
    points, kind, props, *, location=(0.3, -0.2, 0.1), rotation=(0.4, 0.3, 1.1), velocity=(0.0, 0.0, 0.0)
):
    scene, emitter = _particles(points, velocity)
    obj = _field_object(kind, location, rotation, props)
    (start, v0), (_, v1) = _states(scene, emitter, (1, 2))
    order = np.argmin(((start[:, None] - np.asarray(points)[None]) ** 2).sum(-1), axis=0)
    return (v1 - v0)[order] * FPS, force_field(obj)


POINTS = np.random.default_rng(3).uniform(-2.0, 2.0, (30, 3))

CASES = [
    ("WIND", dict(strength=2.0, flow=0.0)),
    ("WIND", dict(strength=2.0, flow=0.0, falloff_power=2.0)),
    ("WIND", dict(strength=2.0, flow=0.0, shape="POINT", falloff_power=1.5, use_max_distance=True, distance_max=2.5)),
    ("FORCE", dict(strength=1.5)),
    ("FORCE", dict(strength=-1.5, shape="PLANE", falloff_power=1.0)),
    (
        "FORCE",
        dict(
            strength=1.5,
            shape="LINE",
            falloff_type="TUBE",
            falloff_power=1.0,
            use_radial_max=True,
            radial_max=1.5,
            radial_falloff=2.0,
            use_min_distance=True,
            distance_min=0.5,
        ),
    ),
    (
        "FORCE",
        dict(
            strength=1.5,
            falloff_type="CONE",
            falloff_power=0.5,
            use_radial_max=True,
            radial_max=60.0,
            radial_falloff=1.0,
        ),
    ),
    ("FORCE", dict(strength=1.5, z_direction="POSITIVE", falloff_power=1.0)),
    ("FORCE", dict(strength=1.5, use_gravity_falloff=True)),
    ("VORTEX", dict(strength=1.2, shape="POINT", falloff_power=1.0)),
    ("VORTEX", dict(strength=1.2, shape="PLANE")),
    (
        "VORTEX",
        dict(
            strength=0.8,
            falloff_power=1.0,
            z_direction="NEGATIVE",
            falloff_type="TUBE",
            use_radial_max=True,
            radial_max=1.2,
        ),
    ),
]


@pytest.mark.parametrize("kind,props", CASES, ids=[f"{k}-{i}" for i, (k, _) in enumerate(CASES)])
def test_force_at_rest_matches_blender(kind, props):
    measured, field = blender_forces(POINTS, kind, props)
    geometry = _Evaluated(field, POINTS)
    falloff = field_falloff(field, geometry)
    if kind == "VORTEX" and field.shape == "PLANE":
        # At rest Blender's vortex force is ω (z × v) − ω² r⃗ (the velocity-dependent part is zero).
        omega = field.strength * falloff
        expected = omega[:, None] * np.cross(geometry.z, geometry.v) - (omega**2)[:, None] * geometry.radial
    else:
        expected = field_force(field, geometry, falloff)
    assert np.abs(expected).max() > 0.01  # the case does something
    np.testing.assert_allclose(measured, expected, atol=2e-5 * max(1.0, np.abs(expected).max()))


@pytest.mark.parametrize("linear,quadratic", [(0.5, 0.0), (0.0, 0.7), (0.3, 0.4)])
def test_drag_matches_blender_whose_linear_coefficient_multiplies_the_speed_squared(linear, quadratic):
    velocity = np.array([1.5, -0.5, 0.8])
    measured, field = blender_forces(
        POINTS, "DRAG", dict(linear_drag=linear, quadratic_drag=quadratic, falloff_power=1.0), velocity=tuple(velocity)
    )
    falloff = field_falloff(field, _Evaluated(field, POINTS))
    speed = np.linalg.norm(velocity)
    expected = -(falloff * (linear * speed + quadratic))[:, None] * velocity
    np.testing.assert_allclose(measured, expected, atol=1e-5)


@pytest.mark.parametrize("inflow", [0.0, 1.0])
def test_plane_vortex_orbit_matches_blender_particles(inflow):
    """A particle released at rest settles on the orbit whose velocity the engine uses for a PLANE vortex."""
    frames = 200
    scene, emitter = _particles([(1.0, 0.0, 0.0)], frames=frames, rk4=True)
    obj = _field_object("VORTEX", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), dict(strength=1.0, inflow=inflow))
    states = _states(scene, emitter, [frames])
    location, velocity = states[-1][0][0], states[-1][1][0]
    field = force_field(obj)
    geometry = _Evaluated(field, location[None])
    ours = vortex_orbit_velocity(geometry, np.array([1.0]), np.array([inflow]))[0]
    np.testing.assert_allclose(velocity, ours, rtol=0.02, atol=2e-3)


def test_turbulence_has_blenders_amplitude():
    points = np.random.default_rng(5).uniform(-3.0, 3.0, (600, 3))
    measured, field = blender_forces(points, "TURBULENCE", dict(strength=1.0, size=0.37))
    geometry = _Evaluated(field, points)
    ours = field_force(field, geometry, field_falloff(field, geometry), PerlinNoise(0))
    rms_blender, rms_ours = np.sqrt((measured**2).mean()), np.sqrt((ours**2).mean())
    assert rms_ours == pytest.approx(rms_blender, rel=0.15)


def test_wind_with_flow_drives_particles_to_strength_over_flow():
    """The conversion the engine makes (velocity = force / flow) is where Blender's particles head."""
    frames = 96
    scene, emitter = _particles([(0.0, 0.0, 0.0)], frames=frames)
    _field_object("WIND", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), dict(strength=3.0, flow=2.0))
    speed = _states(scene, emitter, [frames + 1])[0][1][0, 2]
    assert speed == pytest.approx(3.0 / 2.0 * (1 - np.exp(-2.0 * frames / FPS)), rel=0.02)
