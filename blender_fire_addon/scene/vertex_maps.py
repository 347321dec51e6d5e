"""A surface emitter's fuel and propagation read per vertex from its evaluated mesh: a vertex group's weights
or a float, integer, boolean or colour attribute (``FireVertexMapSettings``). Read at every step, from the
mesh as the modifiers leave it, so a Vertex Weight Proximity modifier or Geometry Nodes animate where the fire
burns (the paper's time-dependent base distribution). Main thread only."""

import numpy as np

from .problems import FireProblem

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
"""A colour attribute counts by its luminance, as a colour fuel map does (``core.maps.ImageMap``)."""

_VALUE_TYPES = {"FLOAT": "value", "INT": "value", "BOOLEAN": "value", "INT8": "value"}
_COLOUR_TYPES = {"FLOAT_COLOR", "BYTE_COLOR"}
_LABELS = {"fuel": "fuel", "propagation": "propagation"}


def wanted_maps(obj) -> tuple:
    """((kind, source, name) …) of the maps ``obj`` reads from its mesh: kind "fuel" or "propagation", source
    "VERTEX_GROUP" or "ATTRIBUTE". Raises FireProblem for one without a name, or on a volume emitter."""
    settings = obj.fire.emitter.vertex_maps
    wanted = []
    for kind in ("fuel", "propagation"):
        source, name = getattr(settings, f"{kind}_from"), getattr(settings, f"{kind}_name")
        if source == "NONE":
            continue
        what = "vertex group" if source == "VERTEX_GROUP" else "attribute"
        if obj.fire.emitter.emission == "POINTS" and source == "ATTRIBUTE":
            pass  # a point attribute: each point's own (scene.point_sources)
        elif obj.fire.emitter.emission != "SURFACE":
            raise FireProblem(
                f'"{obj.name}" reads its {kind} from a {what}, which only a surface emitter (or points, from an '
                f"attribute) can: set Emit From to Surface, or {kind.title()} From to None"
            )
        if not name:
            raise FireProblem(
                f'"{obj.name}" reads its {kind} from a {what}, but names none: pick one in Fuel and Propagation'
            )
        wanted.append((kind, source, name))
    return tuple(wanted)


def _group_weights(obj, evaluated, mesh, name: str) -> np.ndarray:
    group = evaluated.vertex_groups.get(name)
    if group is None:
        names = ", ".join(f'"{g.name}"' for g in evaluated.vertex_groups) or "none"
        raise FireProblem(
            f'"{obj.name}" has no vertex group "{name}" to read its fire from (it has {names}): '
            f"add it in Object Data › Vertex Groups, or pick another"
        )
    index = group.index
    weights = np.zeros(len(mesh.vertices))
    # Blender offers no array read of vertex-group weights: a loop over the vertices' group entries.
    pairs = [(v.index, g.weight) for v in mesh.vertices for g in v.groups if g.group == index]
    if pairs:
        rows, values = np.array(pairs).T
        weights[rows.astype(np.int64)] = values
    return weights


def group_weights(obj, depsgraph, name: str) -> np.ndarray:
    """The weights of ``obj``'s vertex group ``name`` per vertex of its evaluated mesh (in the order
    ``meshes.evaluated_mesh`` reads), 0 where a vertex is not in it. Raises FireProblem when it has no such group."""
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        return _group_weights(obj, evaluated, mesh, name)
    finally:
        evaluated.to_mesh_clear()


def _attribute_values(obj, mesh, name: str) -> np.ndarray:
    attribute = mesh.attributes.get(name)
    if attribute is None:
        names = ", ".join(f'"{a.name}"' for a in mesh.attributes if not a.name.startswith(".")) or "none"
        raise FireProblem(
            f'"{obj.name}" has no attribute "{name}" on its evaluated mesh to read its fire from (it has {names})'
        )
    count = len(attribute.data)
    if attribute.data_type in _COLOUR_TYPES:
        rgba = np.empty(count * 4, np.float32)
        attribute.data.foreach_get("color", rgba)
        values = rgba.reshape(-1, 4)[:, :3].astype(np.float64) @ LUMINANCE
    elif attribute.data_type in _VALUE_TYPES:
        raw = np.empty(count, np.float64 if attribute.data_type == "FLOAT" else np.int64)
        if attribute.data_type == "BOOLEAN":
            raw = np.empty(count, bool)
        attribute.data.foreach_get("value", raw)
        values = raw.astype(np.float64)
    else:
        raise FireProblem(
            f'The attribute "{name}" of "{obj.name}" holds {attribute.data_type.lower().replace("_", " ")} values: '
            f"the fire reads a float, integer, boolean or colour attribute"
        )
    return _to_vertices(obj, mesh, name, attribute.domain, values)


def _to_vertices(obj, mesh, name: str, domain: str, values: np.ndarray) -> np.ndarray:
    """Per-vertex values: a point attribute's own, a corner's or face's averaged over each vertex's corners."""
    if domain == "POINT":
        return values
    if domain not in {"CORNER", "FACE"}:
        raise FireProblem(
            f'The attribute "{name}" of "{obj.name}" is stored per {domain.lower()}: the fire reads one stored '
            f"per vertex (point), face corner or face"
        )
    corner_vertex = np.empty(len(mesh.loops), np.int64)
    mesh.loops.foreach_get("vertex_index", corner_vertex)
    if domain == "FACE":
        totals = np.empty(len(mesh.polygons), np.int64)
        mesh.polygons.foreach_get("loop_total", totals)
        values = np.repeat(values, totals)  # faces' loops are stored face after face
    count = len(mesh.vertices)
    sums = np.bincount(corner_vertex, weights=values, minlength=count)
    corners = np.bincount(corner_vertex, minlength=count)
    return np.divide(sums, corners, out=np.zeros(count), where=corners > 0)


def vertex_map_values(obj, depsgraph, wanted: tuple, kept: dict | None = None):
    """(fuel, propagation) per vertex of ``obj``'s evaluated mesh (each None when not read from it), or None
    when it reads neither (``wanted``: ``wanted_maps(obj)``). The vertices are those ``meshes.evaluated_mesh``
    reads, in its order. Raises FireProblem.

    ``kept``: a dict the caller keeps between steps. An object without modifiers cannot change its weights or
    attributes during a bake (they are not animatable; only modifiers and Geometry Nodes change them), so its
    values are read once into it and handed out again: a vertex group is read vertex by vertex."""
    if not wanted:
        return None
    if kept is not None and "values" in kept and len(obj.modifiers) == 0:
        return kept["values"]
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        values = {"fuel": None, "propagation": None}
        for kind, source, name in wanted:
            if source == "VERTEX_GROUP":
                values[kind] = _group_weights(obj, evaluated, mesh, name)
            else:
                values[kind] = _attribute_values(obj, mesh, name)
        if kept is not None:
            kept["values"] = (values["fuel"], values["propagation"])
        return values["fuel"], values["propagation"]
    finally:
        evaluated.to_mesh_clear()


def vertex_map_digest_values(obj) -> tuple:
    """What a bake reads of ``obj``'s own (unevaluated) mesh for its vertex maps, for *Outdated*: the named
    groups' weights and attributes' values, and its spread's Ignite Group. Never raises."""
    if obj.type != "MESH" or obj.fire.role != "EMITTER":
        return ()
    out = []
    settings = obj.fire.emitter.vertex_maps
    for kind in ("fuel", "propagation"):
        source, name = getattr(settings, f"{kind}_from"), getattr(settings, f"{kind}_name")
        try:
            if source == "VERTEX_GROUP":
                out.append((kind, _group_weights(obj, obj, obj.data, name)))
            elif source == "ATTRIBUTE" and name in obj.data.attributes:
                out.append((kind, _attribute_values(obj, obj.data, name)))
        except FireProblem:
            out.append((kind, None))  # missing: the bake will say so
    ignite = obj.fire.emitter.spread.ignite_group
    if obj.fire.emitter.spread.use_spread and ignite:  # where the fire starts (scene.spread)
        try:
            out.append(("ignite", _group_weights(obj, obj, obj.data, ignite)))
        except FireProblem:
            out.append(("ignite", None))
    return tuple(out)
