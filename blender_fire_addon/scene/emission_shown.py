"""How much an emitter burns in *this* fire, and the rate that gives a fire of this size its reference's look.

An emitter's rate, *Glimmers per m² and Second* (per m³ inside a volume), is this fire's own: the bake births
that many on each m² of burning surface each second, times the domain's Flame Density and the emitter's Fuel
Strength (core/sources: ``fire_size_scales_rate`` off). The panel shows what that makes: the glimmers a second the
emitter gives now.

The domain's settings, though, describe a reference fire, and Fire Size scales them to this one: a fire k times
larger gets k times larger glimmers that live √k times longer, so the reference fire's look needs k^−2.5 of the
reference rate per m² (k^−3.5 per m³; core/fire_size). ``rate_for_size`` gives that rate; Quick Fire and Add ›
Fire set it on the emitters they make (so a fire of any size starts with its reference's look), and the
emitter's *Rate for This Size* button sets it again after the emitter was scaled.
"""

import numpy as np
from mathutils import Vector

from ..core import (
    DEFAULT_GLIMMER_RATE,
    DEFAULT_VOLUME_GLIMMER_RATE,
    footprint,
    footprint_of_points,
    rate_scale,
    scale_factor,
    up_from_gravity,
)
from .domains import emitters_of
from .engine_settings import emitter_emission, scene_gravity
from .problems import FireProblem
from .reader import SceneReader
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
    """k: how many times its reference fire the domain's fire is now, quickly (the footprint across the scene's
    gravity of its emitters as modelled, without modifiers; 1 when it has none). ``baked_fire_scale`` gives the
    bake's own."""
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


def baked_fire_scale(context, domain) -> float:
    """k as a bake starting now finds it (bake/session: the footprint of the engine's sources, as evaluated with
    their modifiers); ``fire_scale`` when the emitters cannot be read yet (the bake will say why)."""
    try:
        reader = SceneReader(context.scene, context.view_layer, domain)
        sources = reader.new_sources(context.evaluated_depsgraph_get())
        settings = reader.fire_settings()
    except FireProblem:
        return fire_scale(context.scene, domain)
    if not sources:
        return 1.0
    return scale_factor(settings.size, footprint(sources, settings.field.up))


def rate_for_size(reference_rate: float, k: float, volume: bool = False) -> float:
    """The rate per m² (m³) and second that gives a fire k times its reference the look ``reference_rate`` gives
    the reference fire."""
    return reference_rate * rate_scale(k, 3 if volume else 2)


def default_rate_for_size(k: float, volume: bool = False) -> float:
    """The default rate's look (core: DEFAULT_GLIMMER_RATE, per m³ DEFAULT_VOLUME_GLIMMER_RATE) for a fire k times
    its reference."""
    return rate_for_size(DEFAULT_VOLUME_GLIMMER_RATE if volume else DEFAULT_GLIMMER_RATE, k, volume)


def set_rates_for_size(context, domain, emitters_and_rates):
    """Give each (emitter, its rate for the reference fire, None for the default) the rate for this fire's size
    (``rate_for_size``, k as a bake now finds it); returns k."""
    k = baked_fire_scale(context, domain)
    for ob, reference_rate in emitters_and_rates:
        e = ob.fire.emitter
        volume = e.emission == "VOLUME"
        rate = default_rate_for_size(k, volume) if reference_rate is None else rate_for_size(reference_rate, k, volume)
        if volume:
            e.volume_glimmer_rate = rate
        else:
            e.glimmer_rate = rate
    return k


def surface_area(obj, scene) -> float:
    """The mesh's surface in m² (its faces as modelled, scaled by the object's world scale)."""
    polygons = obj.data.polygons
    areas = np.empty(len(polygons), np.float32)
    polygons.foreach_get("area", areas)
    m = np.array(obj.matrix_world, float)[:3, :3]
    scale = abs(np.linalg.det(m)) ** (2.0 / 3.0)
    return float(areas.sum(dtype=np.float64)) * scale * SceneUnits.of(scene).metres ** 2


def emitter_now(scene, obj):
    """(glimmers a second the emitter gives while it burns, its rate per m² (m³ inside a volume) and second with
    its Fuel Strength and the domain's Flame Density), or None when it has no domain. The total counts its whole
    surface burning (a fuel map gives less), and is None but for a mesh's surface (a volume's, or points' balls)."""
    domain = obj.fire.emitter.domain
    if domain is None or domain.fire.role != "DOMAIN":
        return None
    rate = emitter_emission(obj) * obj.fire.emitter.fuel_strength
    surface = obj.fire.emitter.emission == "SURFACE" and obj.type == "MESH"
    total = rate * surface_area(obj, scene) if surface else None
    return total, rate
