"""A bake shown at another size than its files' (bake/baked_size.py: baked at another unit scale, or on a domain
of another size): the domain's Volume through a Geometry Nodes modifier "Glimmer Baked Size" (node group of that
name: Transform Geometry, Scale = the modifier's Scale), the velocity grid's motion blur by as much, and the
Embers object (parented to the domain with no offset) scaled as much; all about the domain's origin. At the
files' size there is no modifier, and the Embers object is at scale 1.
"""

from .embers import geometry_node_group, input_value, set_input

MODIFIER_NAME = NODE_GROUP_NAME = "Glimmer Baked Size"
SCALE_INPUT = "Scale"


def _node_group():
    return geometry_node_group(
        NODE_GROUP_NAME, ((SCALE_INPUT, "NodeSocketFloat", {"default_value": 1.0, "min_value": 1e-9}),), _add_nodes
    )


def _add_nodes(tree):
    group_in = tree.nodes.new("NodeGroupInput")
    group_in.location = (-300, 0)
    transform = tree.nodes.new("GeometryNodeTransform")
    group_out = tree.nodes.new("NodeGroupOutput")
    group_out.location = (300, 0)
    tree.links.new(group_in.outputs["Geometry"], transform.inputs["Geometry"])
    tree.links.new(group_in.outputs[SCALE_INPUT], transform.inputs["Scale"])  # a float: the same on every axis
    tree.links.new(transform.outputs["Geometry"], group_out.inputs["Geometry"])


def _has_scale_input(modifier) -> bool:
    tree = modifier.node_group
    return tree is not None and any(
        item.item_type == "SOCKET" and item.in_out == "INPUT" and item.name == SCALE_INPUT
        for item in tree.interface.items_tree
    )


def shown_scale_of(domain) -> float:
    """The scale the domain's modifier shows its bake at (1 without one)."""
    modifier = domain.modifiers.get(MODIFIER_NAME)
    if modifier is None or not _has_scale_input(modifier):
        return 1.0
    return float(input_value(modifier, SCALE_INPUT))


def show_at_scale(domain, scale: float):
    """Show ``domain``'s bake (its Volume and its Embers object) ``scale`` times its files' size."""
    volume = domain.data
    # The velocity grid is in the files' units per second: motion blur follows the shown size (by a factor on
    # the artist's own Velocity Scale).
    volume.velocity_scale *= scale / shown_scale_of(domain)
    modifier = domain.modifiers.get(MODIFIER_NAME)
    if scale == 1.0:
        if modifier is not None:
            domain.modifiers.remove(modifier)
    else:
        if modifier is None:
            modifier = domain.modifiers.new(MODIFIER_NAME, "NODES")
        if not _has_scale_input(modifier):
            modifier.node_group = _node_group()
        set_input(modifier, SCALE_INPUT, float(scale))
    embers = domain.fire.domain.embers_object
    if embers is not None:
        embers.scale = (scale, scale, scale)
    domain.update_tag()
