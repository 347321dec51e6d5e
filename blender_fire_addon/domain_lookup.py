"""Which fire domain an operator acts on, found from the context the way an artist expects."""

from .properties import is_fire_domain


def linked_domain(obj):
    """The domain ``obj`` is, or belongs to (as an emitter or flow primitive), or None."""
    if obj is None:
        return None
    if is_fire_domain(obj):
        return obj
    role = obj.fire.role
    if role == "EMITTER" and is_fire_domain(obj.fire.emitter.domain):
        return obj.fire.emitter.domain
    if role == "FLOW" and is_fire_domain(obj.fire.flow.domain):
        return obj.fire.flow.domain
    return None


def context_domain(context, name: str = ""):
    """The domain named ``name``, else the active object's domain, else the scene's only domain."""
    scene = context.scene
    if name:
        obj = scene.objects.get(name)
        return obj if is_fire_domain(obj) else None
    domain = linked_domain(context.active_object)
    if domain is not None:
        return domain
    domains = [ob for ob in scene.objects if is_fire_domain(ob)]
    return domains[0] if len(domains) == 1 else None


def scene_domains(scene) -> list:
    """Every fire domain in the scene, by name."""
    return sorted((ob for ob in scene.objects if is_fire_domain(ob)), key=lambda ob: ob.name)
