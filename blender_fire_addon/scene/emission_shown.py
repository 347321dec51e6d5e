"""How much an emitter burns in *this* fire, for its panel. Its rate, *Glimmers per m² and Second*, is set for
the reference fire its domain's settings describe, so that a fire scaled up or down keeps its look (Fire Size:
a fire k times larger gets k times larger glimmers, k^−2.5 as many per m² and second, core/fire_size); an artist
reads what that makes here: the glimmers a second this emitter gives now, and its rate per m² at this size.
"""

import numpy as np
from mathutils import Vector

from ..core import bounds_diameter, rate_scale
from .domains import emitters_of
from .engine_settings import emitter_emission
from .units import SceneUnits


def _world_bounds(objects):
    corners = np.array([ob.matrix_world @ Vector(c) for ob in objects for c in ob.bound_box], float)
    return corners.min(axis=0), corners.max(axis=0)


def fire_scale(scene, domain) -> float:
    """k: how many times its reference fire the domain's fire is now (core.scale_factor on its emitters'
    bounds; 1 when it has none)."""
    units = SceneUnits.of(scene)
    size = units.in_metres(domain.fire.domain.size)
    emitters = emitters_of(scene, domain)
    if size.mode == "FIXED" or (size.mode == "FUEL" and not emitters):
        return 1.0
    if size.mode == "FLAME_HEIGHT":
        return size.flame_height / size.reference_flame_height
    lo, hi = _world_bounds(emitters)
    return bounds_diameter(units.to_metres(lo), units.to_metres(hi)) / size.reference_diameter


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
