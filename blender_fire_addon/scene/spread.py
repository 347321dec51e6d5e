"""Fire that spreads by itself: the scene's Ignition Empties and spreading emitters as the engine's flame
front (core/spread.py, core/flame_jump.py), computed once when a fire's sources are built (the bake's first
step, the preview's start: the same in every part of a bake), and each spreading surface told when its
points catch. Main thread only."""

import numpy as np

from ..core import FireSettingsError, SpreadError, SpreadSettings, footprint, scale_factor
from ..core.flame_jump import Ignition, SpreadingFire, SpreadingSurface
from ..core.flow import air_velocity
from ..core.live_spread import LiveSpread
from ..core.noise import PerlinNoise
from .ignition_times import ignition_lit_time
from .meshes import evaluated_mesh
from .problems import FireProblem
from .vertex_maps import group_weights

IGNITE_WEIGHT = 0.5
"""A vertex of an emitter's Ignite Group catches at its Ignition Time from this weight up."""


def ignition_objects(scene, domain_obj) -> list:
    """The domain's Ignition Empties in the scene, by name."""
    found = [ob for ob in scene.objects if ob.fire.role == "IGNITION" and ob.fire.ignition.domain == domain_obj]
    return sorted(found, key=lambda ob: ob.name)


def spreads(obj) -> bool:
    return obj.fire.emitter.spread.use_spread


def _spread_settings(obj, metres: float, wind, up) -> SpreadSettings:
    s = obj.fire.emitter.spread
    try:
        return SpreadSettings(
            s.speed * metres,
            upward_factor=s.upward_factor,
            up=up,
            wind=wind,
            max_speedup=s.max_speedup,
            growth_length=s.growth_length * metres,
        )
    except FireSettingsError as exc:  # a SpreadError (a speed of 0) says what to do; a range names the value
        raise FireProblem(f'"{obj.name}": {exc}') from None


def _lit_group(obj, depsgraph, vertex_count):
    """(vertices, times) of the emitter's Ignite Group, lit at its Ignition Time; None without one."""
    e = obj.fire.emitter
    name = e.spread.ignite_group
    if not name:
        return None
    weights = group_weights(obj, depsgraph, name)
    lit = np.flatnonzero(weights >= IGNITE_WEIGHT)
    if len(weights) != vertex_count or len(lit) == 0:
        raise FireProblem(
            f'The Ignite Group "{name}" of "{obj.name}" has no vertex of weight {IGNITE_WEIGHT:g} or more: '
            f"paint where the fire starts, or clear the Ignite Group"
        )
    return lit, np.full(len(lit), float(e.ignition_time))


def apply_spread(reader, sources, depsgraph):
    """Tell each spreading emitter's source (``sources``, in the reader's order) when its points catch, from
    the domain's ignitions and the other emitters' flames (Collision obstacles block them). Raises
    FireProblem for an ignition off every spreading emitter, a spreading volume emitter, a speed of 0."""
    objects = [r.obj for r in reader.emitters]
    ignitions = ignition_objects(reader.scene, reader.domain)
    if not any(spreads(obj) for obj in objects):
        if ignitions:
            raise FireProblem(
                f'The ignition "{ignitions[0].name}" lights nothing: no emitter of "{reader.domain_name}" has '
                f"Spread on (Physics › Fire › Emitter › Spread)"
            )
        return
    for reading in reader.emitters:
        if spreads(reading.obj) and reading.kind == "VOLUME":
            raise FireProblem(
                f'"{reading.obj.name}" spreads fire but emits from its volume: fire spreads over surfaces (set '
                f"Emit From to Surface, or turn Spread off)"
            )
    units = reader.units
    settings = reader.fire_settings()
    up = settings.field.up  # fire climbs fastest against the scene's gravity (+Z when it is off)
    scale = scale_factor(settings.size, footprint(sources, up))
    flame_height = settings.size.reference_flame_height * scale
    noise = PerlinNoise(settings.seed)  # the simulation's own, for a Turbulence field's share
    surfaces = []
    for reading, source in zip(reader.emitters, sources):
        if reading.kind != "SURFACE":
            continue
        obj, e = reading.obj, reading.obj.fire.emitter
        if spreads(obj):
            # The air at the emitter's middle pushes its front: the domain's wind and Blender's fields (Wind…).
            wind = tuple(air_velocity(settings.field, [np.mean(source.vertices, axis=0)], noise)[0])
            surface = SpreadingSurface(
                obj.name,
                source.vertices,
                source.triangles,
                seeds=_lit_group(obj, depsgraph, len(source.vertices)),
                settings=_spread_settings(obj, units.metres, wind, up),
                burn_time=e.spread.burn_time,
                jump_distance=e.spread.jump_distance * units.metres,
                flame_height=flame_height,
            )
        else:  # burns as it always did, and passes its fire on to the spreading ones
            surface = SpreadingSurface(
                obj.name,
                source.vertices,
                source.triangles,
                spreads=False,
                start=e.ignition_time,
                burn_time=e.burn_duration,
                flame_height=flame_height,
            )
        surfaces.append((source, surface))
    lights = []
    for ob in ignitions:  # where it is as the bake starts; when: its Lit and Lit At over the bake's range
        lit_time = ignition_lit_time(ob, reader.scene, reader.settings, reader.time_step)
        if lit_time is None:
            continue  # not lit before the bake's end
        lights.append(
            Ignition(
                ob.name,
                tuple(units.points_to_metres(np.array([ob.matrix_world.translation]))[0]),
                lit_time,
                ob.fire.ignition.radius * units.metres * max(ob.matrix_world.to_scale()),
            )
        )
    obstacles = []
    for r in reader.obstacles:
        mesh = evaluated_mesh(r.obj, depsgraph, world=True)
        if len(mesh.triangles):
            obstacles.append((units.points_to_metres(mesh.vertices), mesh.triangles))
    try:
        fire = SpreadingFire([s for _, s in surfaces], lights, obstacles, up=up)
    except SpreadError as exc:
        raise FireProblem(str(exc)) from None
    # As it burns, flares light others and a deformed emitter's front is made again.
    LiveSpread(fire, [source for source, _ in surfaces]).attach()
