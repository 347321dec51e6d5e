"""Draws each fire domain's box in the 3D viewport (an empty Volume object shows nothing by itself), and the
3D map a selected volume emitter asks to show (its *Show in Viewport*), as points over its bounds."""

import bpy
import gpu
import numpy as np
from gpu_extras.batch import batch_for_shader
from mathutils import Vector

from ..scene.digest import Digest
from ..scene.domains import is_fire_domain
from ..scene.maps import volume_emitter_map

BOX_COLOUR = (1.0, 0.45, 0.1, 0.8)
_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
_CORNERS = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]

_handle = None


def _draw_domain_boxes():
    context = bpy.context
    view_layer = context.view_layer
    if view_layer is None:
        return
    lines = []
    for ob in view_layer.objects:
        if is_fire_domain(ob) and ob.fire.domain.show_domain_box and ob.visible_get():
            m = ob.matrix_world
            corners = [(m @ Vector(c))[:] for c in _CORNERS]
            for a, b in _EDGES:
                lines += (corners[a], corners[b])
    if not lines:
        return
    shader = gpu.shader.from_builtin("UNIFORM_COLOR")
    batch = batch_for_shader(shader, "LINES", {"pos": lines})
    gpu.state.blend_set("ALPHA")
    shader.uniform_float("color", BOX_COLOUR)
    batch.draw(shader)
    gpu.state.blend_set("NONE")


MAP_POINT_SIZE = 4.0
_map_cache: dict = {}  # key → (positions, colours): sampling a texture is a Python loop, not for every redraw


def _map_key(obj, kind):
    e = obj.fire.emitter
    digest = Digest().add("object", obj.name).add("kind", kind).add("matrix", np.array(obj.matrix_world))
    digest.add("bounds", [tuple(c) for c in obj.bound_box]).add("mode", (e.propagation_mode, e.propagation_axis))
    for texture in (e.fuel_texture if kind == "FUEL" else e.propagation_texture,):
        if texture is not None:
            digest.add("texture", texture.name)
            for prop in texture.bl_rna.properties:
                if prop.type in {"BOOLEAN", "INT", "FLOAT", "ENUM"}:
                    value = getattr(texture, prop.identifier)
                    digest.add(
                        prop.identifier,
                        tuple(value) if hasattr(value, "__len__") and not isinstance(value, str) else value,
                    )
    return digest.hexdigest()


def map_points(obj, kind):
    """What the viewport draws for an emitter's 3D map: (positions (N, 3), RGBA colours (N, 4)) of the cells
    that burn (fuel: brightness by fuel) or when they ignite (propagation: yellow first, dark red last)."""
    key = _map_key(obj, kind)
    if key in _map_cache:
        return _map_cache[key]
    sampled = volume_emitter_map(obj, kind)
    if sampled is None:
        result = (np.zeros((0, 3), np.float32), np.zeros((0, 4), np.float32))
    else:
        positions, values = sampled
        if kind == "FUEL":
            shown = values > 0.02
            level = np.clip(values[shown], 0.0, 1.0)[:, None]
            colours = np.hstack([level * (1.0, 0.55, 0.1), 0.25 + 0.75 * level])
        else:
            shown = np.ones(len(values), bool)
            late = np.clip(values, 0.0, 1.0)[:, None]
            colours = np.hstack([(1.0, 0.95, 0.3) * (1 - late) + (0.45, 0.0, 0.0) * late, np.full_like(late, 0.8)])
        result = (positions[shown].astype(np.float32), colours.astype(np.float32))
    if len(_map_cache) > 16:
        _map_cache.clear()
    _map_cache[key] = result
    return result


def _draw_emitter_maps():
    context = bpy.context
    obj = context.active_object
    if obj is None or obj.fire.role != "EMITTER" or obj.fire.emitter.emission != "VOLUME":
        return
    kind = obj.fire.emitter.show_map
    if kind == "NONE" or not obj.select_get():
        return
    positions, colours = map_points(obj, kind)
    if not len(positions):
        return
    shader = gpu.shader.from_builtin("FLAT_COLOR")
    batch = batch_for_shader(shader, "POINTS", {"pos": positions.tolist(), "color": colours.tolist()})
    gpu.state.blend_set("ALPHA")
    gpu.state.point_size_set(MAP_POINT_SIZE)
    batch.draw(shader)
    gpu.state.point_size_set(1.0)
    gpu.state.blend_set("NONE")


def _draw():
    _draw_domain_boxes()
    _draw_emitter_maps()


def register():
    global _handle
    if bpy.app.background or _handle is not None:  # no viewport to draw into
        return
    _handle = bpy.types.SpaceView3D.draw_handler_add(_draw, (), "WINDOW", "POST_VIEW")


def unregister():
    global _handle
    if _handle is not None:
        bpy.types.SpaceView3D.draw_handler_remove(_handle, "WINDOW")
        _handle = None
