"""Emitters whose fire is born on points (``core.point_sources``): a particle system's alive emitter particles
(``foreach_get`` of their location, velocity, size and alive state: thousands read at once), or the evaluated
points of an object — a point cloud's (a Point Cloud object, or a mesh whose Geometry Nodes make points) or, when
it has none, its mesh's vertices. Each point is a ball of its size (a particle's Size, a point's ``radius``
attribute, else the emitter's Point Radius) times the Size Scale. Read at every step, in world metres. Main
thread only."""

import bpy
import numpy as np

from ..core import FireSettingsError, PointGeometry, PointSource
from .meshes import matrix_array, vertex_positions
from .problems import FireProblem, problem_from
from .units import SceneUnits
from .vertex_maps import wanted_maps

POINT_EMISSIONS = {"PARTICLES", "POINTS"}


def _alive_value() -> int:
    return bpy.types.Particle.bl_rna.properties["alive_state"].enum_items["ALIVE"].value


def particle_system(obj, evaluated=None):
    """The emitter's particle system (of ``evaluated``, the evaluated object, when given). Raises FireProblem."""
    wanted = obj.fire.emitter.points.particle_system
    systems = (evaluated or obj).particle_systems
    if len(systems) == 0:
        raise FireProblem(
            f'"{obj.name}" emits from particles but has no particle system: add one (Physics › Particles), or '
            f"set Emit From to Surface"
        )
    system = systems.get(wanted) if wanted else systems[0]
    if system is None:
        names = ", ".join(f'"{s.name}"' for s in systems)
        raise FireProblem(f'"{obj.name}" has no particle system "{wanted}" (it has {names})')
    return system


def unbaked_particle_emitters(emitters) -> list:
    """Names of the ``emitters`` that burn particles whose cache is not baked. Blender places such particles by
    the frames it evaluated before, so a Resume or a farm part (which starts mid-range) may continue a slightly
    different fire than one bake; with the cache baked (Particles › Cache › Bake) they match bit for bit."""
    names = []
    for obj in emitters:
        if obj.fire.emitter.emission != "PARTICLES" or len(obj.particle_systems) == 0:
            continue
        try:
            system = particle_system(obj)
        except FireProblem:
            continue  # the bake's own check names it
        if not system.point_cache.is_baked:
            names.append(obj.name)
    return sorted(names)


def check_points_emitter(obj, frame_range):
    """Before a bake: the emitter's points can burn over ``frame_range`` (first, last). Raises FireProblem."""
    emission = obj.fire.emitter.emission
    if obj.type == "POINTCLOUD" and emission not in POINT_EMISSIONS:
        word = "surface" if emission == "SURFACE" else "volume"
        raise FireProblem(f'"{obj.name}" is a point cloud, which has no {word} to burn: set its Emit From to Points')
    if emission != "PARTICLES":
        return
    system = particle_system(obj)
    settings = system.settings
    if settings.type == "HAIR":
        raise FireProblem(
            f'The particle system "{system.name}" of "{obj.name}" is hair, whose strands are never alive '
            f"particles: set its type to Emitter"
        )
    if settings.count == 0:
        raise FireProblem(f'The particle system "{system.name}" of "{obj.name}" emits no particles (its Number is 0)')
    first, last = frame_range
    dies = settings.frame_end + settings.lifetime * (1 + settings.lifetime_random)
    if settings.frame_start > last or dies < first:
        raise FireProblem(
            f'No particle of "{system.name}" on "{obj.name}" is alive during frames {first}–{last} (they are '
            f"born over frames {settings.frame_start:g}–{settings.frame_end:g} and live {settings.lifetime:g} "
            f"frames): change its Frame Start / End or Lifetime, or the fire's frame range"
        )


def _particles(obj, evaluated, scale: float):
    system = particle_system(obj, evaluated)
    particles = system.particles
    count = len(particles)
    location = np.empty(count * 3, np.float32)
    velocity = np.empty(count * 3, np.float32)
    size = np.empty(count, np.float32)
    state = np.empty(count, np.int32)
    particles.foreach_get("location", location)
    particles.foreach_get("velocity", velocity)
    particles.foreach_get("size", size)
    particles.foreach_get("alive_state", state)
    return (
        location.reshape(-1, 3).astype(np.float64),
        velocity.reshape(-1, 3).astype(np.float64),
        size.astype(np.float64) * scale,
        state == _alive_value(),
    )


def _attribute(attributes, name, width, count):
    attribute = attributes.get(name)
    if attribute is None or len(attribute.data) != count:
        return None
    values = np.empty(count * width, np.float32)
    attribute.data.foreach_get("vector" if width == 3 else "value", values)
    return values.reshape(-1, width).astype(np.float64) if width == 3 else values.astype(np.float64)


def _point_attributes(obj, attributes, count, wanted) -> dict:
    """{kind: values (count,)} of the point attributes ``wanted`` (``vertex_maps.wanted_maps``) names."""
    found = {}
    for kind, _source, name in wanted:
        values = _attribute(attributes, name, 1, count)
        if values is None:
            names = ", ".join(f'"{a.name}"' for a in attributes if not a.name.startswith(".")) or "none"
            raise FireProblem(
                f'"{obj.name}" has no point attribute "{name}" to read its {kind} from (its points have {names})'
            )
        found[kind] = values
    return found


def _points(obj, evaluated, radius: float, scale: float, wanted=()):
    """World positions, velocities (or None), radii, alive and {kind: values} of the evaluated points: the
    point cloud's, else the mesh's vertices."""
    cloud = geometry = None
    if obj.type == "POINTCLOUD":
        cloud = evaluated.data
    elif hasattr(evaluated, "evaluated_geometry"):
        geometry = evaluated.evaluated_geometry()  # held while its point cloud is read: it owns it
        cloud = geometry.pointcloud
    matrix = matrix_array(evaluated.matrix_world)
    if cloud is not None and len(cloud.points):
        count = len(cloud.points)
        local = _attribute(cloud.attributes, "position", 3, count)
        velocity = _attribute(cloud.attributes, "velocity", 3, count)
        radii = _attribute(cloud.attributes, "radius", 1, count)
        maps = _point_attributes(obj, cloud.attributes, count, wanted)
    else:
        mesh = evaluated.to_mesh()
        try:
            count = len(mesh.vertices)
            local = vertex_positions(mesh)
            velocity = _attribute(mesh.attributes, "velocity", 3, count)
            radii = _attribute(mesh.attributes, "radius", 1, count)
            maps = _point_attributes(obj, mesh.attributes, count, wanted)
        finally:
            evaluated.to_mesh_clear()
    if count == 0:
        raise FireProblem(f'"{obj.name}" has no points to burn: neither a point cloud nor vertices')
    world = local @ matrix[:3, :3].T + matrix[:3, 3]
    if velocity is not None:
        velocity = velocity @ matrix[:3, :3].T
    radii = np.full(count, radius) if radii is None else radii * _mean_scale(matrix)
    return world, velocity, radii * scale, np.ones(count, bool), maps


def _mean_scale(matrix) -> float:
    return float(np.cbrt(abs(np.linalg.det(matrix[:3, :3])))) or 1.0


def point_geometry(obj, depsgraph, units: SceneUnits) -> PointGeometry:
    """Where the emitter's points are now, in metres. Raises FireProblem."""
    settings = obj.fire.emitter.points
    evaluated = obj.evaluated_get(depsgraph)
    maps = {}
    if obj.fire.emitter.emission == "PARTICLES":
        # Particle locations are world space already, their velocities world units per second.
        positions, velocities, radii, alive = _particles(obj, evaluated, settings.size_scale)
    else:
        positions, velocities, radii, alive, maps = _points(
            obj, evaluated, settings.radius, settings.size_scale, wanted_maps(obj)
        )
    return PointGeometry(
        units.points_to_metres(positions),
        velocities=None if velocities is None else units.points_to_metres(velocities),
        radii=radii * units.metres,
        alive=alive,
        fuel=maps.get("fuel"),
        propagation=maps.get("propagation"),
    )


def point_source(obj, depsgraph, units: SceneUnits, common: dict) -> PointSource:
    """The engine's source for a points emitter as it is evaluated now. Raises FireProblem."""
    geometry = point_geometry(obj, depsgraph, units)
    try:
        source = PointSource(
            geometry.vertices, geometry.radii, alive=geometry.alive, velocities=geometry.velocities, **common
        )
        source.set_point_maps(geometry.fuel, geometry.propagation)
        return source
    except FireSettingsError as exc:
        raise problem_from(exc, f'"{obj.name}"') from None


def particle_digest_values(obj) -> tuple:
    """What a bake reads of the emitter's particle systems, for *Outdated*: each system's seed and its settings'
    plain values (numbers, switches, choices). Never raises."""
    if obj.fire.role != "EMITTER" or obj.fire.emitter.emission != "PARTICLES":
        return ()
    out = []
    for system in obj.particle_systems:
        out.append((system.name, system.seed, system.settings.name))
        settings = system.settings
        for prop in settings.bl_rna.properties:
            if prop.type in {"BOOLEAN", "INT", "FLOAT", "ENUM"} and not prop.is_readonly:
                value = getattr(settings, prop.identifier)
                if isinstance(value, set):
                    value = tuple(sorted(value))
                elif hasattr(value, "__len__") and not isinstance(value, str):
                    value = tuple(value)
                out.append((prop.identifier, value))
    return tuple(out)
