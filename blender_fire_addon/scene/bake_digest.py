"""A digest of what a domain's bake reads from the scene, cheap enough for a panel to compare on every redraw:
a bake stores it, and when the scene's differs the panel marks the bake *outdated* (Mantaflow instead greys
its settings out once baked data exists; our bakes are quick to redo, and the settings stay free to edit for
the live preview).

What counts: the domain's fire settings (not the live preview's, the cache folder or what the bake wrote),
the scene's frame rate, its unit scale and the first frame (a range made longer leaves the baked frames right),
and for the domain, each emitter, flow primitive, obstacle and force field (and the objects they are parented
to): their fire, Collision and force field settings, transforms, mesh vertices, and the settings of the 3D map
textures they read. An animated value counts by
its keyframes, not by its value at the current frame, so scrubbing never marks a bake outdated. Not seen:
drivers, constraints, modifiers, image pixels edited in place.

The cache settings count as they are set (the grids ticked, the precision, the Clip). A grid the scene reads
now and the shown bake lacks though it is not ticked (the temperature once the material's blue base is on, the
velocity once the scene renders motion blur) is found by ``bake.shown.missing_grids`` instead, against the
grids the bake's frames hold.
"""

import bpy
import numpy as np

from .animation import fcurves_of
from .digest import Digest
from .domains import emitters_of, flow_objects_of
from .force_fields import field_objects
from .obstacles import obstacle_objects
from .point_sources import particle_digest_values
from .spread import ignition_objects
from .surfaces import curve_digest_values
from .units import metres_per_unit
from .vertex_maps import vertex_map_digest_values

_NOT_READ = {
    "preview",
    "cache_directory",
    "bake_directory",
    "baked_frame_start",
    "baked_frame_end",
    "baked_fire_scale",
    "baked_metres_per_unit",
    "baked_shown_scale",
    "last_bake_number",
    "baked_digest",
    "baked_grids",
    "show_domain_box",
    "light_collection",
    "light_linking_collection",
    "state_files",
    "state_interval",
    "embers_object",
    "frame_start",
    "frame_end",
    "use_scene_frame_range",
}
"""Domain settings a bake does not read for its frames (or writes itself)."""

_FIELD_ALIASES = (
    ("strength", "linear_drag", "guide_minimum"),
    ("quadratic_drag", "harmonic_damping"),
    ("flow", "inflow"),
    ("size", "rest_length"),
)
"""``object.field`` properties that are one value under several names (Blender keeps a Drag's Linear in the
strength, …): keyframing one animates them all."""

_TRANSFORM = (
    "location",
    "rotation_mode",
    "rotation_euler",
    "rotation_quaternion",
    "rotation_axis_angle",
    "scale",
    "delta_location",
    "delta_rotation_euler",
    "delta_rotation_quaternion",
    "delta_scale",
)


def _add_animation(digest: Digest, id_data) -> set:
    """The keyframes of ``id_data``'s action into ``digest``; the animated data paths."""
    animated = set()
    for curve in sorted(fcurves_of(id_data), key=lambda c: (c.data_path, c.array_index)):
        points = curve.keyframe_points
        for name in ("co", "handle_left", "handle_right"):
            values = np.empty(len(points) * 2, np.float32)
            points.foreach_get(name, values)
            digest.add(f"fcurve {curve.data_path}[{curve.array_index}].{name}", values)
        digest.add("interpolation", [p.interpolation for p in points])
        digest.add("extrapolation", curve.extrapolation).add("modifiers", [m.type for m in curve.modifiers])
        animated.add(curve.data_path)
    return animated


def _plain(value):
    if isinstance(value, bpy.types.ID):
        return ("ID", value.name)
    if hasattr(value, "__len__") and not isinstance(value, str):
        return tuple(value) if not isinstance(value, set) else tuple(sorted(value))
    return value


def _add_group(digest: Digest, group, path: str, animated: set, skip=frozenset()):
    """Every property of a PropertyGroup (its pointer groups too), except ``skip`` and animated ones."""
    for prop in group.bl_rna.properties:
        name = prop.identifier
        if name in {"rna_type", "name"} or name in skip:
            continue
        full = f"{path}.{name}"
        if prop.type == "POINTER" and not isinstance(getattr(group, name), (bpy.types.ID, type(None))):
            _add_group(digest, getattr(group, name), full, animated)
        elif full not in animated:
            digest.add(full, _plain(getattr(group, name)))


def _add_texture(digest: Digest, label: str, texture):
    if texture is None:
        return
    digest.add(label, texture.name)
    for prop in texture.bl_rna.properties:
        if prop.type in {"BOOLEAN", "INT", "FLOAT", "ENUM"} and not prop.is_readonly:
            digest.add(f"{label}.{prop.identifier}", _plain(getattr(texture, prop.identifier)))


def _add_object(digest: Digest, obj, *, mesh: bool):
    animated = _add_animation(digest, obj)
    digest.add("object", obj.name)
    chain = obj
    while chain is not None:  # the object's transform and its parents'
        chain_animated = animated if chain is obj else _add_animation(digest, chain)
        for name in _TRANSFORM:
            if name not in chain_animated:
                digest.add(f"{chain.name}.{name}", _plain(getattr(chain, name)))
        digest.add("parent", chain.parent.name if chain.parent else None)
        chain = chain.parent
    fire = obj.fire
    digest.add("role", fire.role)
    if fire.role == "EMITTER":
        _add_group(digest, fire.emitter, "fire.emitter", animated, skip={"show_map"})
        _add_texture(digest, "fuel texture", fire.emitter.fuel_texture)
        _add_texture(digest, "propagation texture", fire.emitter.propagation_texture)
    elif fire.role == "FLOW":
        _add_group(digest, fire.flow, "fire.flow", animated)
    if mesh and obj.type == "MESH":
        vertices = obj.data.vertices
        coordinates = np.empty(len(vertices) * 3, np.float32)
        vertices.foreach_get("co", coordinates)
        digest.add("vertices", coordinates).add("faces", len(obj.data.polygons))
        vertex_maps = vertex_map_digest_values(obj)
        if vertex_maps:  # only an emitter that reads them: other digests stay as they were
            digest.add("vertex maps", vertex_maps)
    if mesh and obj.type in {"CURVE", "FONT", "SURFACE"}:
        digest.add("curve", curve_digest_values(obj))
    particles = particle_digest_values(obj) if mesh else ()
    if particles:
        digest.add("particles", particles)
    return animated


def bake_digest(scene, domain) -> str:
    """The digest of what a bake of ``domain`` reads, as it is now."""
    digest = Digest()
    render = scene.render
    settings = domain.fire.domain
    # The first frame, not the last: a longer range leaves the baked frames right (Resume bakes the rest).
    digest.add("fps", (render.fps, render.fps_base)).add("first frame", settings.frame_range(scene)[0])
    digest.add("metres per unit", metres_per_unit(scene))
    digest.add("gravity", (scene.use_gravity, tuple(scene.gravity)))  # the fire rises against it
    if render.use_motion_blur and "VELOCITY" not in settings.cache_grids:  # the bake writes velocity for it
        digest.add("motion blur", True)
    animated = _add_object(digest, domain, mesh=False)
    _add_group(digest, settings, "fire.domain", animated, skip=_NOT_READ)
    for obj in emitters_of(scene, domain):
        _add_object(digest, obj, mesh=True)
    for obj in flow_objects_of(scene, domain):
        _add_object(digest, obj, mesh=False)
    for obj in ignition_objects(scene, domain):
        animated = _add_object(digest, obj, mesh=False)
        _add_group(digest, obj.fire.ignition, "fire.ignition", animated)
    for obj in obstacle_objects(scene, domain):
        animated = _add_object(digest, obj, mesh=True)
        _add_group(digest, obj.collision, "collision", animated)
    for obj in field_objects(scene, domain):
        animated = _add_object(digest, obj, mesh=False)
        for names in _FIELD_ALIASES:
            if any(f"field.{name}" in animated for name in names):
                animated |= {f"field.{name}" for name in names}
        _add_group(digest, obj.field, "field", animated)
    return digest.hexdigest()[:16]
