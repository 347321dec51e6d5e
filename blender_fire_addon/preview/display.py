"""The live preview's objects: Curves objects (one curve per glimmer chain, or per flow line) in world space.

They exist for the viewport only: never rendered, not selectable, drawn in front of the domain. Each object,
its curves datablock and (when no other preview uses it) its material are marked, so the preview's own
edits can be told apart from the artist's, and are removed together.
"""

import bpy
import numpy as np

MARKER = "glimmer_fire_preview"
"""ID property on everything the preview makes."""

LOOKS = {
    # kind: (object name suffix, material name, colour)
    "CHAINS": ("Preview", "Fire Preview", (1.0, 0.38, 0.05, 1.0)),
    "FLOW": ("Flow Preview", "Fire Flow Preview", (0.2, 0.55, 1.0, 1.0)),
    "SMOKE": ("Smoke Preview", "Fire Smoke Preview", (0.25, 0.25, 0.27, 1.0)),
    "EMBERS": ("Ember Preview", "Fire Ember Preview", (1.0, 0.75, 0.15, 1.0)),
}


def is_preview_data(id_data) -> bool:
    original = getattr(id_data, "original", None) or id_data
    return bool(original.get(MARKER, False))


def _material(kind):
    _suffix, name, colour = LOOKS[kind]
    found = bpy.data.materials.get(name)
    if found is not None and found.get(MARKER):
        return found
    material = bpy.data.materials.new(name)
    material[MARKER] = True
    material.diffuse_color = colour  # solid shading
    if material.node_tree is not None:  # 5.x: new materials have nodes; colour them for material preview too
        principled = material.node_tree.nodes.get("Principled BSDF")
        if principled is not None:
            principled.inputs["Base Color"].default_value = colour
            principled.inputs["Emission Color"].default_value = colour
            principled.inputs["Emission Strength"].default_value = 2.0
    return material


def new_object(domain, kind, scene):
    """A preview object of ``kind`` ("CHAINS" or "FLOW") beside the domain, in the domain's collection in
    ``scene`` (not, say, its light-linking collection, which no scene shows)."""
    suffix = LOOKS[kind][0]
    name = f"{domain.name} {suffix}"
    curves = bpy.data.hair_curves.new(name)
    curves[MARKER] = True
    curves.materials.append(_material(kind))
    obj = bpy.data.objects.new(name, curves)
    obj[MARKER] = True
    obj.hide_render = True
    obj.hide_select = True  # its points are world positions: moving it would misplace them
    obj.show_in_front = True
    link_beside(scene, domain, obj)
    return obj


def link_beside(scene, domain, obj):
    """Link a preview object into a collection of ``scene`` that holds the domain (the scene's own when none
    does), so it shows and hides with the domain."""
    shown = {scene.collection, *scene.collection.children_recursive}
    collection = next((c for c in domain.users_collection if c in shown), scene.collection)
    collection.objects.link(obj)


def remove_object(obj):
    """The object, its curves and materials no one else uses."""
    curves = obj.data
    materials = [m for m in curves.materials if m is not None]
    bpy.data.objects.remove(obj, do_unlink=True)
    if curves.users == 0:
        bpy.data.hair_curves.remove(curves)
    for material in materials:
        if material.users == 0:
            bpy.data.materials.remove(material)


def write_curves(obj, sizes: np.ndarray, points: np.ndarray):
    """Replace the object's curves: ``sizes`` (C,) points per curve, ``points`` (sum(sizes), 3) world."""
    curves = obj.data
    if len(curves.curves):
        curves.remove_curves()
    if len(sizes):
        curves.add_curves(np.asarray(sizes).tolist())
        curves.position_data.foreach_set("vector", np.ascontiguousarray(points, np.float32).ravel())
    curves.update_tag()


def puff_strokes(positions: np.ndarray, sigmas: np.ndarray) -> np.ndarray:
    """Two points per smoke puff, a vertical stroke as tall as the puff is wide (a curve needs two points)."""
    offset = np.zeros((len(positions), 1, 3))
    offset[:, 0, 2] = sigmas
    return (positions[:, None, :] + offset * np.array([-1.0, 1.0])[None, :, None]).reshape(-1, 3)


EMBER_STREAK_SECONDS = 0.04
"""An ember's preview stroke: where it was this long ago, to where it is (a streak along its flight)."""


def ember_strokes(positions: np.ndarray, velocities: np.ndarray) -> np.ndarray:
    """Two points per ember, a streak along its velocity (a curve needs two points)."""
    tails = positions - velocities * EMBER_STREAK_SECONDS
    return np.stack([tails, positions], axis=1).reshape(-1, 3)


def chain_points(positions: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """The particles in use of (G, P, 3) chains with (G,) lengths, chain after chain."""
    in_use = np.arange(positions.shape[1])[None, :] < lengths[:, None]
    return positions[in_use]


def curve_sizes(obj) -> np.ndarray:
    """Points per curve of a preview object (for tests and the panel)."""
    curves = obj.data
    if len(curves.curves) == 0:
        return np.zeros(0, np.int32)  # no curves, no offsets either
    offsets = np.empty(len(curves.curves) + 1, np.int32)
    curves.curve_offset_data.foreach_get("value", offsets)
    return np.diff(offsets)


def curve_points(obj) -> np.ndarray:
    curves = obj.data
    points = np.empty(len(curves.points) * 3, np.float32)
    curves.position_data.foreach_get("vector", points)
    return points.reshape(-1, 3)
