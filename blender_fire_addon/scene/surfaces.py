"""What can burn: any object Blender evaluates to a surface — a mesh (with its modifiers and Geometry Nodes,
realised instances included), a curve with a bevel or an extrusion, text, a NURBS surface, a metaball. The
engine reads each from its evaluated mesh (``evaluated_get(depsgraph).to_mesh()``), so all burn alike. Main
thread only."""

import numpy as np

from .problems import FireProblem

SURFACE_TYPES = {"MESH", "CURVE", "FONT", "SURFACE", "META"}
"""Object types whose evaluated geometry can be a mesh with faces."""

SURFACE_TYPE_WORDS = "meshes, curves, text, surfaces and metaballs"


def can_burn(obj) -> bool:
    """Whether ``obj`` is of a type that can evaluate to a surface (it may still have no faces)."""
    return obj.type in SURFACE_TYPES


def evaluated_face_count(obj, depsgraph) -> int:
    """Faces of ``obj``'s evaluated mesh (0 for a type that has none, or a curve without bevel or extrusion)."""
    if not can_burn(obj):
        return 0
    evaluated = obj.evaluated_get(depsgraph)
    try:
        mesh = evaluated.to_mesh()
    except RuntimeError:
        return 0
    try:
        return 0 if mesh is None else len(mesh.polygons)
    finally:
        evaluated.to_mesh_clear()


def type_problem(obj) -> FireProblem:
    kind = obj.type.replace("_", " ").title()
    return FireProblem(
        f'"{obj.name}" is a {kind} object, which has no surface to burn: only {SURFACE_TYPE_WORDS} can '
        f"(or set its Fire Type to None)"
    )


def faceless_problem(obj) -> FireProblem:
    """Why ``obj`` has no faces to burn, with what gives it some."""
    if obj.type == "CURVE":
        return FireProblem(
            f'"{obj.name}" is a curve without faces to burn: give it a Bevel Depth or an Extrude '
            f"(Object Data › Geometry), or a Fill, or set its Fire Type to None"
        )
    if obj.type == "FONT":
        return FireProblem(f'"{obj.name}" is text without faces to burn: give it a Fill or an Extrude')
    return FireProblem(
        f'"{obj.name}" has no faces to burn (only vertices or edges): give it faces, or set its Fire Type to None'
    )


def curve_digest_values(obj) -> tuple:
    """What shapes a curve's or text's surface, for *Outdated* (a mesh counts by its vertices): its control
    points and the settings that make its faces. Never raises."""
    data = obj.data
    if obj.type not in {"CURVE", "FONT", "SURFACE"}:
        return ()
    shape = tuple(
        getattr(data, name, None)
        for name in ("bevel_depth", "bevel_resolution", "extrude", "offset", "resolution_u", "fill_mode", "body")
    )
    points = []
    for spline in getattr(data, "splines", ()):
        for collection, size in ((spline.bezier_points, 9), (spline.points, 4)):
            if len(collection) == 0:
                continue
            names = ("co", "handle_left", "handle_right") if size == 9 else ("co",)
            for name in names:
                values = np.empty(len(collection) * (3 if size == 9 else 4), np.float32)
                collection.foreach_get(name, values)
                points.append(values)
    bevel = getattr(data, "bevel_object", None)
    return (shape, getattr(bevel, "name", None), *points)
