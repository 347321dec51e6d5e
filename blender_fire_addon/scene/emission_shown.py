"""How much an emitter burns in *this* fire, for its panel. Its rate, *Glimmers per m² and Second*, is set for
the reference fire its domain's settings describe, so that a fire scaled up or down keeps its look (Fire Size:
a fire k times larger gets k times larger glimmers, k^−2.5 as many per m² and second, core/fire_size); an artist
reads what that makes here: the glimmers a second this emitter gives now, and its rate per m² at this size.
"""

import numpy as np
from mathutils import Vector

from ..core import footprint_of_points, rate_scale, up_from_gravity
from .domains import emitters_of
from .engine_settings import emitter_emission, scene_gravity
from .units import SceneUnits


def _world_points(objects):
    """The objects' vertices as modelled (a mesh's), or their bounding boxes' corners, in world space."""
    points = []
    for ob in objects:
        if ob.type == "MESH" and len(ob.data.vertices):
            local = np.empty(3 * len(ob.data.vertices), np.float32)
            ob.data.vertices.foreach_get("co", local)
            m = np.array(ob.matrix_world, float)
            points.append(local.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3])
        else:
            points.append(np.array([ob.matrix_world @ Vector(c) for c in ob.bound_box], float))
    return np.concatenate(points)


def fire_scale(scene, domain) -> float:
    """k: how many times its reference fire the domain's fire is now (the engine's footprint across the scene's
    gravity, of its emitters as modelled; 1 when it has none)."""
    units = SceneUnits.of(scene)
    size = units.in_metres(domain.fire.domain.size)
    emitters = emitters_of(scene, domain)
    if size.mode == "FIXED" or (size.mode == "FUEL" and not emitters):
        return 1.0
    if size.mode == "FLAME_HEIGHT":
        return size.flame_height / size.reference_flame_height
    points = units.points_to_metres(_world_points(emitters))
    up = up_from_gravity(scene_gravity(scene))
    return footprint_of_points(points, up).diameter / size.reference_diameter


def surface_area(obj, scene) -> float:
    """The mesh's surface in m² (its faces as modelled, scaled by the object's world scale)."""
    polygons = obj.data.polygons
    areas = np.empty(len(polygons), np.float32)
    polygons.foreach_get("area", areas)
    m = np.array(obj.matrix_world, float)[:3, :3]
    scale = abs(np.linalg.det(m)) ** (2.0 / 3.0)
    return float(areas.sum(dtype=np.float64)) * scale * SceneUnits.of(scene).metres ** 2


def emitter_now(scene, obj):
    """(glimmers a second the emitter gives in this fire while it burns, its rate per m² (m³ inside a volume) and
    second at this fire's size, k), with its Fuel Strength and the domain's Flame Density; None when it has no
    domain. The total counts its whole surface burning (a fuel map gives less), and is None inside a volume."""
    domain = obj.fire.emitter.domain
    if domain is None or domain.fire.role != "DOMAIN":
        return None
    k = fire_scale(scene, domain)
    volume = obj.fire.emitter.emission == "VOLUME"
    rate = emitter_emission(obj) * rate_scale(k, 3 if volume else 2) * obj.fire.emitter.fuel_strength
    total = None if volume or obj.type != "MESH" else rate * surface_area(obj, scene)
    return total, rate, k
