"""A new fire domain around emitters, ready to bake: the Volume object with its role and cache folder and the
fire material (used by Quick Fire and the preset fires). Its lights are made when it is first baked
(``light_rig.keyframe_lights``), as Quick Smoke adds only a domain: a scene set on fire keeps its own lights until
then. A preset fire, a whole small set, makes them at once (``update_lights``)."""

import bpy

from ..scene import emission_shown
from ..scene.engine_settings import lights_per_frame
from ..scene.paths import default_cache_directory
from . import light_rig, material


def new_domain(context, collection, name, location, scale, emitters):
    """A domain box centred at ``location`` with half-sizes ``scale`` (the Volume's local cube is [-1, 1]³),
    linked into ``collection``; ``emitters`` (meshes) become its emitters, each burning the default rate for the
    fire's size (scene/emission_shown: the reference fire's look, at any size)."""
    volume = bpy.data.volumes.new(name)
    domain = bpy.data.objects.new(name, volume)
    collection.objects.link(domain)
    domain.location = location
    domain.scale = scale
    domain.fire.role = "DOMAIN"
    domain.fire.domain.cache_directory = default_cache_directory(domain.name)
    material.ensure_fire_material(domain)
    for ob in emitters:
        ob.fire.role = "EMITTER"
        ob.fire.emitter.domain = domain
    emission_shown.set_rates_for_size(context, domain, [(ob, None) for ob in emitters])
    return domain


def update_lights(context, domain, emitters):
    """As many lights as the domain's light table has cells (after its settings changed)."""
    light_rig.ensure_lights(domain, context.scene, lights_per_frame(domain.fire.domain), emitters)
