"""Meshes with Blender's Collision physics as the fire's obstacles (main thread only).

Artists already mark the things particles, cloth and soft bodies bump into with a Collision modifier
(Physics tab › Collision); the fire takes the same objects as obstacles, so a scene's walls and ledges need no
second setup. (Mantaflow's Effector is a fluid-only modifier with settings of its own; the fire's gas is not a
fluid simulation, so it reads the convention every physics system shares.) A domain's **Obstacle Collection**,
when set, limits them to that collection's objects, as Mantaflow's Effector Collection does.

Collision settings the fire reads, once, when a bake or preview starts:

* **Collision** on (``collision.use``): the mesh is an obstacle;
* **Thickness Outer** → the obstacle's thickness: a closed mesh grows by it; an open one (a plane, a wall)
  becomes a shell this thick on each side;
* **Permeability** → the share of the gas's speed into the obstacle that passes (chains and density are
  kept out whatever it is);
* **Friction** → 1 − spread: at 0 (Blender's default) the gas stopped by the surface runs along it at its
  speed (flames spread under a ceiling); at 1 it only stops going in and piles up against it.

The rest (damping, stickiness, inner thickness, killing particles, force field absorption, the cloth and
soft body settings) means nothing to the fire's gas and is not read. What the fire derives itself: how far
before the surface the gas starts to turn (``band``: 0.4 of a chain segment, chain step × rising speed of
the fire at its size), how close chains may come (a tenth of that) and how far the distance field reaches
for the density's shadow (the glimmers' reach on the domain's grid, with room for half as much again).

Each step reads where each obstacle is (its world matrix) and, for a mesh whose modifiers or shape keys can
change it, its evaluated mesh; the engine rebuilds a distance field only when the mesh changes shape or the
transform stops being rigid.
"""

from dataclasses import dataclass

import numpy as np

from ..core import FireSettingsError, Obstacle, ObstacleSettings, memory
from ..core.density import reach_on
from .inputs import ObstacleGeometry
from .meshes import evaluated_mesh, matrix_array
from .problems import FireProblem, problem_from
from .units import METRES, SceneUnits

BAND_PER_SEGMENT = 0.4
"""The band over which the gas turns, in chain segments (the engine's 0.1 m default for the reference fire's
0.24 m segment)."""
STANDOFF_PER_BAND = 0.1
SHADOW_MARGIN = 1.5
"""The density shadow's reach over the glimmers' reach when the bake starts: room for a fire that grows."""


def has_collision(obj) -> bool:
    """A mesh with a Collision modifier that is switched on."""
    return (
        obj.type == "MESH"
        and obj.collision is not None
        and obj.collision.use
        and any(m.type == "COLLISION" for m in obj.modifiers)
    )


def obstacle_objects(scene, domain) -> list:
    """The domain's obstacles, by name: the meshes with Collision in its Obstacle Collection, or in the scene."""
    collection = domain.fire.domain.obstacle_collection
    candidates = collection.all_objects if collection is not None else scene.objects
    return sorted((ob for ob in candidates if ob != domain and has_collision(ob)), key=lambda ob: ob.name)


def is_deforming(obj) -> bool:
    """Whether the mesh may change shape during a bake: modifiers other than Collision itself, or shape keys."""
    return any(m.type != "COLLISION" for m in obj.modifiers) or obj.data.shape_keys is not None


@dataclass
class ObstacleReading:
    obj: object
    deforming: bool


def obstacle_reading(obj) -> ObstacleReading:
    return ObstacleReading(obj, is_deforming(obj))


def obstacle_settings(
    obj, scaled_fire, density, voxel_size: float, scale: float, units: SceneUnits = METRES
) -> ObstacleSettings:
    """The engine's settings for ``obj``'s Collision, for a fire whose settings at its size are ``scaled_fire``
    (``core.scaled_settings``) on a grid of ``voxel_size`` (module docstring; all in metres, the Collision's
    thickness read in scene units)."""
    c = obj.collision
    segment = scaled_fire.glimmers.chain_step * scaled_fire.field.buoyancy_max_speed
    band = max(BAND_PER_SEGMENT * segment, 1e-4)
    reach = reach_on(density, voxel_size, mass=max(scaled_fire.glimmers.mass[1], 1.0), scale=scale)
    try:
        return ObstacleSettings(
            thickness=units.to_metres(c.thickness_outer),
            permeability=c.permeability,
            spread=1.0 - c.friction_factor,
            band=band,
            standoff=STANDOFF_PER_BAND * band,
            shadow=max(SHADOW_MARGIN * reach, 2.0 * voxel_size),
        )
    except FireSettingsError as exc:
        raise problem_from(exc, f'The Collision settings of "{obj.name}"') from None


def _data_mesh(obj):
    """The mesh as stored (no modifiers), local: (vertices (V, 3) float64, triangles (T, 3) int64)."""
    mesh = obj.data
    co = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", co)
    mesh.calc_loop_triangles()
    tri = np.empty(len(mesh.loop_triangles) * 3, np.int32)
    mesh.loop_triangles.foreach_get("vertices", tri)
    return co.reshape(-1, 3).astype(np.float64), tri.reshape(-1, 3).astype(np.int64)


def _mesh(reading: ObstacleReading, depsgraph):
    if reading.deforming:
        mesh = evaluated_mesh(reading.obj, depsgraph, world=False)
        vertices, triangles = mesh.vertices, mesh.triangles
    else:
        vertices, triangles = _data_mesh(reading.obj)
    if len(triangles) == 0:
        raise FireProblem(
            f'The obstacle "{reading.obj.name}" has no faces: the fire cannot meet it (give it '
            f"faces, or switch its Collision off)"
        )
    return vertices, triangles


@dataclass
class ObstacleMesh:
    """What an obstacle is built from, read from the scene: its local mesh, placed in metres by ``transform``,
    and the engine's settings for it."""

    reading: ObstacleReading
    vertices: np.ndarray
    triangles: np.ndarray
    transform: np.ndarray
    settings: ObstacleSettings

    @property
    def name(self) -> str:
        return self.reading.obj.name

    def memory_bytes(self) -> int:
        """Peak memory of building its distance field (``core.memory.obstacle_bytes``)."""
        return memory.obstacle_bytes(
            self.vertices, self.triangles, self.transform, self.settings, deforming=self.reading.deforming
        )


def obstacle_mesh(
    reading: ObstacleReading, depsgraph, settings: ObstacleSettings, units: SceneUnits = METRES
) -> ObstacleMesh:
    """``reading``'s object as it is evaluated now, ready to build (``new_obstacle``)."""
    vertices, triangles = _mesh(reading, depsgraph)
    transform = units.matrix_to_metres(matrix_array(reading.obj.evaluated_get(depsgraph).matrix_world))
    return ObstacleMesh(reading, vertices, triangles, transform, settings)


def new_obstacle(mesh: ObstacleMesh) -> Obstacle:
    """The engine's obstacle for ``mesh`` (``obstacle_mesh``)."""
    try:
        return Obstacle(mesh.vertices, mesh.triangles, transform=mesh.transform, settings=mesh.settings, name=mesh.name)
    except FireSettingsError as exc:
        raise problem_from(exc, f'The obstacle "{mesh.name}"') from None


def obstacle_geometry(reading: ObstacleReading, depsgraph, units: SceneUnits = METRES) -> ObstacleGeometry:
    """Where the obstacle is now; a deforming one's mesh too."""
    obj = reading.obj
    transform = units.matrix_to_metres(matrix_array(obj.evaluated_get(depsgraph).matrix_world))
    if not reading.deforming:
        return ObstacleGeometry(transform)
    vertices, triangles = _mesh(reading, depsgraph)
    return ObstacleGeometry(transform, vertices, triangles)


def structure_key(obj) -> tuple:
    """What an obstacle is built from once (for the preview's structure digest): its Collision settings, whether
    it deforms, and a still mesh's vertices (an edit makes a new obstacle)."""
    c = obj.collision
    key = (obj.name, c.thickness_outer, c.permeability, c.friction_factor, is_deforming(obj))
    if is_deforming(obj):
        return key
    vertices, triangles = _data_mesh(obj)
    return (*key, vertices.tobytes(), triangles.shape)
