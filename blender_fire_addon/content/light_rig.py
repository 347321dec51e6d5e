"""The light table as real point lights: a collection ``<domain> Lights`` whose lights' power, colour and
(jittered) position are keyframed per baked frame, so the fire lights the set in Cycles. Light linking
keeps them off the fire's own volume.

Keyframes are written in bulk (``keyframe_points.add`` + ``foreach_set``), which costs well under a
millisecond per light and frame range. Before the first and after the last baked frame the lights are
dark, as the fire is not there.
"""

import bpy
import numpy as np

from ..scene.units import SceneUnits

LIGHT_RADIUS = 0.1
"""Soft-shadow radius of each light for the reference fire, metres: a flame is not a point. A fire k times the
reference (the domain's ``baked_fire_scale``) gets k times the radius; the light holds it in scene units."""

_LINEAR = None


def _linear_interpolation_value():
    global _LINEAR
    if _LINEAR is None:
        _LINEAR = bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items["LINEAR"].value
    return _LINEAR


def collection_name(domain_obj) -> str:
    return f"{domain_obj.name} Lights"


def light_collection(domain_obj):
    """The domain's light collection, if it exists (kept by pointer, so renaming the domain keeps it)."""
    return domain_obj.fire.domain.light_collection


def _light_objects(collection):
    return sorted((ob for ob in collection.objects if ob.type == "LIGHT"), key=lambda ob: ob.name)


def ensure_lights(domain_obj, scene, count: int, emitters=()) -> list:
    """Exactly ``count`` point lights in the domain's collection (made, reused or removed as needed), kept
    off the fire's volume, and off ``emitters`` unless the domain's lights are set to light them.

    New lights are copies of one template: in Blender 5.x ``bpy.data.lights.new`` takes time in proportion to
    the lights the file already has (4096 lights took 2.3 s, copies 0.4 s), so copies keep it linear."""
    collection = light_collection(domain_obj)
    if collection is None:
        collection = bpy.data.collections.new(collection_name(domain_obj))
        domain_obj.fire.domain.light_collection = collection
    if collection.name not in {c.name for c in scene.collection.children_recursive}:
        scene.collection.children.link(collection)
    lights = _light_objects(collection)
    extra = lights[count:]
    if extra:
        data = [ob.data for ob in extra]
        bpy.data.batch_remove(extra)
        bpy.data.batch_remove([d for d in data if d.users == 0])
    lights = lights[:count]
    if len(lights) < count:
        template = bpy.data.lights.new(f"{domain_obj.name} Light", "POINT")
        template.energy = 0.0
        template.shadow_soft_size = SceneUnits.of(scene).length_to_scene(LIGHT_RADIUS)
        location = domain_obj.matrix_world.translation
        objects = collection.objects
        for index in range(len(lights), count):
            data = template if index == count - 1 else template.copy()
            ob = bpy.data.objects.new(f"{domain_obj.name} Light {index:03d}", data)
            ob.location = location
            objects.link(ob)
            lights.append(ob)
    _exclude_the_fire(domain_obj, lights, emitters)
    return lights


def _exclude_the_fire(domain_obj, lights, emitters):
    """The lights stand for the fire's glow on the set: they must not light or shadow the fire's volume
    (that would count its light twice and wash its colours out), nor, by default, the burning objects inside
    it (a light a few centimetres from a surface turns it white). Light linking excludes them."""
    linking = domain_obj.fire.domain.light_linking_collection
    if linking is None:
        linking = bpy.data.collections.new(f"{domain_obj.name} Light Linking")
        domain_obj.fire.domain.light_linking_collection = linking
    excluded = [domain_obj] if domain_obj.fire.domain.lights.light_emitters else [domain_obj, *emitters]
    for ob in list(linking.objects):
        if ob not in excluded:
            linking.objects.unlink(ob)
    for ob in excluded:
        if ob.name not in linking.objects:
            linking.objects.link(ob)
    for entry in linking.collection_objects:
        entry.light_linking.link_state = "EXCLUDE"
    for ob in lights:
        ob.light_linking.receiver_collection = linking
        ob.light_linking.blocker_collection = linking


def _fcurve(idb, data_path, index=0):
    """The F-curve of ``data_path[index]`` on ``idb``, made with its action when missing (4.5 and 5.x)."""
    animation = idb.animation_data or idb.animation_data_create()
    if animation.action is None:
        animation.action = bpy.data.actions.new(f"{idb.name} Fire")
    return animation.action.fcurve_ensure_for_datablock(idb, data_path, index=index)


def _set_keys(fcurve, frames, values):
    points = fcurve.keyframe_points
    points.clear()
    n = len(frames)
    points.add(n)
    co = np.empty(2 * n, np.float32)
    co[0::2] = frames
    co[1::2] = values
    points.foreach_set("co", co)
    points.foreach_set("interpolation", np.full(n, _linear_interpolation_value(), np.int32))
    fcurve.update()


def keyframe_lights(domain_obj, scene, frames, positions, powers, colours, emitters=()):
    """Keyframe one light per table entry.

    ``frames`` (F,) baked frame numbers (consecutive), ``positions`` (F, L, 3) world metres,
    ``powers`` (F, L) watts, ``colours`` (F, L, 3) linear RGB, as the engine's light table has them: they
    are keyed in the scene's units (``SceneUnits``). A zero-power key on each side of the range puts the
    lights out where there is no baked fire.
    """
    units = SceneUnits.of(scene)
    frames = np.asarray(frames, np.float64)
    positions = units.points_to_scene(positions)
    powers = units.power_to_scene(powers)
    colours = np.asarray(colours, np.float64)
    count = positions.shape[1]
    lights = ensure_lights(domain_obj, scene, count, emitters)
    radius = units.length_to_scene(LIGHT_RADIUS * domain_obj.fire.domain.baked_fire_scale)
    for data in {ob.data for ob in lights}:
        data.shadow_soft_size = radius
    key_frames = np.concatenate([[frames[0] - 1], frames, [frames[-1] + 1]])

    def padded(values):  # hold the first/last value outside the range (only power goes to zero)
        return np.concatenate([values[:1], values, values[-1:]])

    for index, ob in enumerate(lights):
        energy = np.concatenate([[0.0], powers[:, index], [0.0]])
        _set_keys(_fcurve(ob.data, "energy"), key_frames, energy)
        for c in range(3):
            _set_keys(_fcurve(ob.data, "color", c), key_frames, padded(colours[:, index, c]))
            _set_keys(_fcurve(ob, "location", c), key_frames, padded(positions[:, index, c]))
    return lights


def clear_light_keyframes(domain_obj) -> int:
    """Remove the fire's keyframes from the domain's lights and put them out. Returns the lights touched."""
    collection = light_collection(domain_obj)
    if collection is None:
        return 0
    lights = _light_objects(collection)
    for ob in lights:
        _remove_fcurves(ob.data, {"energy", "color"})
        _remove_fcurves(ob, {"location"})
        ob.data.energy = 0.0
    return len(lights)


def _remove_fcurves(idb, data_paths):
    animation = idb.animation_data
    if animation is None or animation.action is None or animation.action_slot is None:
        return
    from bpy_extras import anim_utils

    bag = anim_utils.action_get_channelbag_for_slot(animation.action, animation.action_slot)
    if bag is None:
        return
    for fcurve in [fc for fc in bag.fcurves if fc.data_path in data_paths]:
        bag.fcurves.remove(fcurve)
