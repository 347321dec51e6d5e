"""The panels' rows for the Blender ways of making fire: an emitter's fuel and propagation from a vertex group or
an attribute of the mesh (``source_properties``), and the Look panel's flame colour (``content.flame_colour``)."""

from ..content import flame_colour


def draw_vertex_maps(layout, obj, emitter):
    """Fuel From / Propagation From and the group or attribute each reads, searched on the object's own data
    (an attribute Geometry Nodes makes exists only on the evaluated mesh: type its name)."""
    settings = emitter.vertex_maps
    for kind in ("fuel", "propagation"):
        source = getattr(settings, f"{kind}_from")
        col = layout.column(align=True)
        col.prop(settings, f"{kind}_from")
        if source == "VERTEX_GROUP":
            col.prop_search(settings, f"{kind}_name", obj, "vertex_groups", text="Vertex Group")
        elif source == "ATTRIBUTE" and obj.type == "MESH":
            col.prop_search(settings, f"{kind}_name", obj.data, "attributes", text="Attribute")
        elif source == "ATTRIBUTE":
            col.prop(settings, f"{kind}_name", text="Attribute")


def draw_flame_colour(layout, domain, mat):
    """Wood / Premixed Gas buttons: the one the material's ramp holds is shown pressed."""
    shown = flame_colour.flame_colour(mat)
    row = layout.row(align=True)
    for key, label, _ in flame_colour.FLAME_COLOUR_ITEMS:
        op = row.operator("fire.flame_colour", text=label, depress=shown == key)
        op.colour, op.domain = key, domain.name
