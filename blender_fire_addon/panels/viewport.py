"""Draws each fire domain's box in the 3D viewport: an empty Volume object shows nothing by itself."""

import bpy
import gpu
from gpu_extras.batch import batch_for_shader
from mathutils import Vector

from ..scene.domains import is_fire_domain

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


def register():
    global _handle
    if bpy.app.background or _handle is not None:  # no viewport to draw into
        return
    _handle = bpy.types.SpaceView3D.draw_handler_add(_draw_domain_boxes, (), "WINDOW", "POST_VIEW")


def unregister():
    global _handle
    if _handle is not None:
        bpy.types.SpaceView3D.draw_handler_remove(_handle, "WINDOW")
        _handle = None
